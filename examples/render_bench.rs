//! Frame time of the headless renderer at 1280x720 as the run grows (LOD check).
//!
//! `[MSAA=1|4] cargo run --example render_bench [--release]`
use std::time::Instant;

use intertrack::render::demo::{demo_scene, DemoParams};
use intertrack::render::{FrameState, OffscreenRenderer, RenderError, ViewLayout};

fn main() -> Result<(), RenderError> {
    let (w, h) = (1280, 720);
    for duration in [20.0, 200.0, 2000.0] {
        let scene = demo_scene(&DemoParams {
            duration,
            ..DemoParams::default()
        });
        let t0 = Instant::now();
        let msaa = std::env::var("MSAA")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(4);
        let mut off = OffscreenRenderer::with_samples(&scene, w, h, msaa)?;
        let setup = t0.elapsed();
        let frame = FrameState::fit(&scene, [w, h], ViewLayout::Both, scene.samples.len());
        // Warm-up (pipeline compilation, font atlas).
        off.render(&frame)?;
        let n = 10;
        let (device, queue) = (&off.gpu.device, &off.gpu.queue);
        let (mut prepare_s, mut gpu_s) = (0.0, 0.0);
        for _ in 0..n {
            let t = Instant::now();
            off.renderer.prepare(device, queue, &frame);
            prepare_s += t.elapsed().as_secs_f64();
            let t = Instant::now();
            off.renderer.render(device, queue, &off.target.view);
            device.poll(wgpu::PollType::wait_indefinitely())?;
            gpu_s += t.elapsed().as_secs_f64();
        }
        let prepare_ms = prepare_s * 1e3 / f64::from(n);
        let frame_ms = (prepare_s + gpu_s) * 1e3 / f64::from(n);
        let t2 = Instant::now();
        let image = off.render(&frame)?;
        let with_readback_ms = t2.elapsed().as_secs_f64() * 1e3;
        assert_eq!(image.width, w);
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/render_smoke");
        std::fs::create_dir_all(&dir)?;
        intertrack::render::encode::write_png(dir.join(format!("bench_{duration}s.png")), &image)?;
        println!(
            "MSAA {}x {duration:>6} s: {:>7} samples, {:>6} segment instances drawn, frame {frame_ms:6.1} ms (prepare {prepare_ms:4.1}), \
             frame+readback {with_readback_ms:6.1} ms, setup (device+upload+LOD) {:6.0} ms  [{}]",
            off.renderer.sample_count(),
            scene.samples.len(),
            off.renderer.last_instances,
            setup.as_secs_f64() * 1e3,
            off.gpu.describe()
        );
    }
    Ok(())
}
