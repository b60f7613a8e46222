//! Where a headless frame's time goes: CPU prepare, GPU draw, readback and
//! PNG encoding, for several sizes, views, overlays and MSAA settings.
//!
//! `cargo run --release --example render_profile` (needs an adapter;
//! lavapipe is fine). Medians over `N` frames (default 15).
use std::time::Instant;

use intertrack::headless::scene_input;
use intertrack::render::{encode, FrameState, OffscreenRenderer, ViewLayout};
use intertrack::scenario::Scenario;
use intertrack::sim::simulate;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> anyhow::Result<()> {
    let n: usize = std::env::var("N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper.toml");
    // T_END=2000 for a long history.
    let sets: Vec<String> = std::env::var("T_END")
        .map(|t| vec![format!("t_end={t}")])
        .unwrap_or_default();
    let scenario = Scenario::load(&path, &sets)?;
    let run = simulate(&scenario.problem, &scenario.options)?;
    let scene = scene_input(&scenario, &run);
    println!(
        "{:>9} {:>5} {:>5} {:>4} | {:>8} {:>8} {:>8} {:>8} | ms (median of {n})",
        "size", "view", "ovl", "msaa", "prepare", "draw", "readback", "png"
    );
    {
        // The floor: an empty submission and a wait for it.
        let off = OffscreenRenderer::with_samples(&scene, 64, 64, 1)?;
        let (device, queue) = (&off.gpu.device, &off.gpu.queue);
        let mut empty = vec![];
        for _ in 0..n {
            let t = Instant::now();
            let encoder = device.create_command_encoder(&Default::default());
            queue.submit(Some(encoder.finish()));
            device.poll(wgpu::PollType::wait_indefinitely())?;
            empty.push(t.elapsed().as_secs_f64() * 1e3);
        }
        println!(
            "empty submit + wait: {:.2} ms  [{}]",
            median(empty),
            off.gpu.describe()
        );
    }
    {
        // Scene upload (what one slider step in the app costs on the GPU side).
        let mut off = OffscreenRenderer::with_samples(&scene, 1280, 720, 1)?;
        let mut times = vec![];
        for _ in 0..n {
            let t = Instant::now();
            off.renderer
                .set_scene(&off.gpu.device, &off.gpu.queue, &scene);
            times.push(t.elapsed().as_secs_f64() * 1e3);
        }
        println!("set_scene: {:.2} ms", median(times));
    }
    // ONLY=k runs the k-th configuration alone (for a profiler).
    let only: Option<usize> = std::env::var("ONLY").ok().and_then(|v| v.parse().ok());
    for (k, (size, layout, overlay, msaa)) in [
        ([64, 64], ViewLayout::World, false, 1),
        ([1280, 720], ViewLayout::World, false, 1),
        ([1280, 720], ViewLayout::World, true, 1),
        ([1280, 720], ViewLayout::Both, false, 1),
        ([1280, 720], ViewLayout::Both, true, 1),
        ([1280, 720], ViewLayout::Both, true, 4),
    ]
    .into_iter()
    .enumerate()
    {
        if only.is_some_and(|o| o != k) {
            continue;
        }
        let mut off = OffscreenRenderer::with_samples(&scene, size[0], size[1], msaa)?;
        let mut frame = FrameState::fit(&scene, size, layout, scene.samples.len() - 1);
        frame.show_grid = overlay;
        frame.show_legend = overlay;
        off.render(&frame)?; // warm-up: pipelines, font atlas
        let (mut prep, mut draw, mut read, mut png) = (vec![], vec![], vec![], vec![]);
        let mut png_bytes = 0;
        for _ in 0..n {
            let (device, queue) = (&off.gpu.device, &off.gpu.queue);
            let t = Instant::now();
            off.renderer.prepare(device, queue, &frame);
            prep.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            off.renderer.render(device, queue, &off.target.view);
            device.poll(wgpu::PollType::wait_indefinitely())?;
            draw.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let image = off.target.read_rgba8(device, queue)?;
            read.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            let mut bytes = Vec::new();
            encode::encode_png(&mut bytes, &image)?;
            png.push(t.elapsed().as_secs_f64() * 1e3);
            png_bytes = bytes.len();
        }
        println!(
            "{:>9} {:>5} {:>5} {:>4} | {:8.2} {:8.2} {:8.2} {:8.2} | {} draws, {} segments, PNG {} kB",
            format!("{}x{}", size[0], size[1]),
            format!("{layout:?}"),
            overlay,
            off.renderer.sample_count(),
            median(prep),
            median(draw),
            median(read),
            median(png),
            off.renderer.draw_calls(),
            off.renderer.last_instances,
            png_bytes / 1000
        );
    }
    Ok(())
}
