//! Rendering speed at 1280×720 through the headless path (the same renderer
//! as the window), on the paper's example with the full overlay: one frame
//! rendered and read back, with 20 s and 2000 s of history, and a whole PNG
//! sequence written to disk; the world view alone and both views, MSAA 1×
//! (the default on software rasterizers) and 4×.
//!
//! `cargo bench --bench render` (needs a GPU adapter; lavapipe is fine).

use std::hint::black_box;
use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use intertrack::headless::{self, FrameTimes, Overlay, RenderJob, SceneFrames};
use intertrack::render::ViewLayout;
use intertrack::scenario::Scenario;

fn scenario(t_end: f64) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/paper.toml");
    match Scenario::load(&path, &[format!("t_end={t_end}")]) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn job(times: FrameTimes, out: PathBuf, view: ViewLayout, msaa: u32) -> RenderJob {
    RenderJob {
        times,
        size: [1280, 720],
        view,
        overlay: Overlay::Full,
        dark: false,
        out,
        quiet: true,
        msaa,
    }
}

fn frames(c: &mut Criterion) {
    let mut group = c.benchmark_group("frame_1280x720_render_readback");
    group.sample_size(20);
    for (view, name) in [(ViewLayout::World, "world"), (ViewLayout::Both, "both")] {
        for msaa in [1, 4] {
            for t_end in [20.0, 2000.0] {
                let s = scenario(t_end);
                let j = job(FrameTimes::At(t_end), "x.png".into(), view, msaa);
                let mut frames = match SceneFrames::new(&s, 0.01, &j) {
                    Ok(f) => f,
                    Err(e) => panic!("{e}"),
                };
                let id = BenchmarkId::new(format!("{name}_msaa{msaa}_history_s"), t_end);
                group.bench_with_input(id, &t_end, |b, &t| {
                    b.iter(|| black_box(frames.image_at(t).expect("frame")))
                });
            }
        }
    }
    group.finish();

    // A whole `intertrack render --out DIR` of 60 frames: simulation, upload,
    // render, readback, PNG encoding on the writer thread, files on disk.
    let mut group = c.benchmark_group("png_sequence_1280x720");
    group.sample_size(10);
    group.throughput(Throughput::Elements(60));
    let s = scenario(20.0);
    let dir = std::env::temp_dir().join(format!("intertrack-bench-{}", std::process::id()));
    for (view, name) in [(ViewLayout::World, "world"), (ViewLayout::Both, "both")] {
        for msaa in [1, 4] {
            let id = format!("{name}_msaa{msaa}_60_frames_full_20s_trails");
            group.bench_function(id, |b| {
                b.iter(|| {
                    let _ = std::fs::remove_dir_all(&dir);
                    let times = FrameTimes::Range {
                        from: 18.0,
                        to: 19.99,
                        fps: 30.0,
                    };
                    headless::render(&s, &job(times, dir.clone(), view, msaa)).expect("render")
                })
            });
        }
    }
    // The same at the end of a 2000 s run: the trail caches keep the frame
    // cost near that of a 20 s run although M's rosette has 3x the segments.
    let s = scenario(2000.0);
    for (view, name) in [(ViewLayout::World, "world"), (ViewLayout::Both, "both")] {
        let id = format!("{name}_msaa1_60_frames_2000s_trails");
        group.bench_function(id, |b| {
            b.iter(|| {
                let _ = std::fs::remove_dir_all(&dir);
                let times = FrameTimes::Range {
                    from: 1998.0,
                    to: 1999.99,
                    fps: 30.0,
                };
                headless::render(&s, &job(times, dir.clone(), view, 1)).expect("render")
            })
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
    group.finish();
}

criterion_group!(benches, frames);
criterion_main!(benches);
