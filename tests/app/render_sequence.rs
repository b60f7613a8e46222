//! GIF and APNG sequences written on a background thread while frames render.

use std::path::PathBuf;

use intertrack::render::demo::{demo_scene, DemoParams};
use intertrack::render::encode::{ApngWriter, GifWriter, SequenceWriter};
use intertrack::render::{FrameState, OffscreenRenderer, RenderError, ViewLayout};

#[test]
fn gif_and_apng_sequences() {
    let scene = demo_scene(&DemoParams {
        duration: 8.0,
        ..DemoParams::default()
    });
    let (w, h) = (241, 135);
    let mut off = match OffscreenRenderer::new(&scene, w, h) {
        Ok(r) => r,
        Err(e @ RenderError::NoAdapter(_)) => {
            panic!("these tests need a GPU adapter, never skipped (CI installs one): {e}")
        }
        Err(e) => panic!("{e}"),
    };
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/render_smoke");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let frames = 8u32;
    let gif_path = dir.join("sequence.gif");
    let apng_path = dir.join("sequence.png");
    let mut gif = SequenceWriter::spawn(
        Box::new(GifWriter::create(&gif_path, w, h, 10).expect("gif")),
        2,
    );
    let mut apng = SequenceWriter::spawn(
        Box::new(ApngWriter::create(&apng_path, w, h, frames, 10).expect("apng")),
        2,
    );
    for j in 0..frames {
        let sample = (j as usize * (scene.samples.len() - 1)) / (frames as usize - 1);
        let frame = FrameState::fit(&scene, [w, h], ViewLayout::World, sample);
        let image = off.render(&frame).expect("render");
        gif.push(image.clone()).expect("gif frame");
        apng.push(image).expect("apng frame");
    }
    gif.finish().expect("gif finish");
    apng.finish().expect("apng finish");
    let gif_bytes = std::fs::read(&gif_path).expect("read gif");
    assert!(gif_bytes.starts_with(b"GIF89a"));
    let apng_bytes = std::fs::read(&apng_path).expect("read apng");
    assert!(apng_bytes.windows(4).any(|w| w == b"acTL"), "animated PNG");
}

#[test]
fn export_helpers_write_files() {
    use intertrack::render::export::{export_animation, export_still, ExportOptions};
    let scene = demo_scene(&DemoParams {
        duration: 4.0,
        ..DemoParams::default()
    });
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/render_smoke");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let options = ExportOptions {
        width: 200,
        height: 120,
        msaa: 1,
        ..ExportOptions::default()
    };
    match export_still(&scene, &options, 200, dir.join("export_still.png")) {
        Err(e @ RenderError::NoAdapter(_)) => {
            panic!("these tests need a GPU adapter, never skipped (CI installs one): {e}")
        }
        other => other.expect("still"),
    }
    // 4 s at 2x speed and 5 fps: 10 frames (+ the last sample).
    let frames = export_animation(&scene, &options, 5, 2.0, dir.join("export.apng")).expect("apng");
    assert_eq!(frames, 11);
    let frames = export_animation(&scene, &options, 5, 2.0, dir.join("export.gif")).expect("gif");
    assert_eq!(frames, 11);
    let err = export_animation(&scene, &options, 5, 2.0, dir.join("export.mp4"));
    assert!(err.is_err());
}

/// `intertrack render --out dir/` renders pipelined (two readback buffers)
/// and encodes PNGs on worker threads; every file must be byte for byte what
/// the serial path (render, read back, encode, one frame at a time) writes.
/// Trail caches make frames depend on earlier ones, so the order matters.
#[test]
fn a_pipelined_frame_directory_is_byte_identical_to_serial_frames() {
    use intertrack::headless::{frame_times, render, FrameTimes, Overlay, RenderJob, SceneFrames};
    use intertrack::render::encode::encode_png;
    use intertrack::scenario::Scenario;

    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/theorem-fails.toml");
    let scenario = Scenario::load(&path, &["t_end=12".to_string()]).expect("scenario");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/render_smoke/pipelined");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.parent().expect("parent")).expect("mkdir");
    let times = FrameTimes::Range {
        from: 0.0,
        to: 12.0,
        fps: 2.0,
    };
    let job = RenderJob {
        times,
        size: [320, 180],
        view: ViewLayout::Both,
        overlay: Overlay::Full,
        dark: false,
        out: dir.clone(),
        quiet: true,
        msaa: 4,
    };
    let report = render(&scenario, &job).expect("render a directory");
    let ts = frame_times(times, scenario.options.t_end).expect("times");
    assert_eq!(report.frames, ts.len());
    // The serial reference: the same scene, one frame at a time.
    let mut frames = SceneFrames::new(&scenario, scenario.options.sample_dt, &job).expect("frames");
    for (k, &t) in ts.iter().enumerate() {
        let mut serial = Vec::new();
        encode_png(&mut serial, &frames.image_at(t).expect("frame")).expect("encode");
        let file = dir.join(format!("frame_{k:05}.png"));
        let written = std::fs::read(&file).expect("a frame file");
        assert!(
            written == serial,
            "{} differs from the serial frame",
            file.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 20, item 7: a `render` sequence must cost the same per frame
/// whatever the frame index (linear time in the frame count). The trails of
/// frame k hold k samples, so a frame that drew every past segment would
/// make the sequence quadratic. What each frame draws is bounded instead:
/// closed LOD chunks are simplified at the view's scale, and only the raw
/// samples of the open chunk (at most one chunk per trail) are drawn as
/// they are, so the segments of frame k repeat those of the frame at the
/// same place in an earlier chunk (a saw tooth, not a ramp). Counted with
/// the renderer's own tally of the segments a prepared frame submits, for
/// the default `--view both` with a fixed camera, as `render` sets it up.
#[test]
fn the_segments_a_sequence_draws_per_frame_do_not_grow_with_the_frame_index() {
    use intertrack::headless::scene_input;
    use intertrack::scenario::Scenario;
    use intertrack::sim::simulate;

    // One frame every `step` samples; `per_chunk` frames span one LOD chunk
    // (1024 raw samples), so frames k and k + per_chunk have the same number
    // of raw samples in their open chunk.
    let (step, per_chunk, frames) = (8, 128, 4 * 128);
    let t_end = (step * frames) as f64 * 0.01;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/sliding.toml");
    let sets = [format!("t_end={t_end}"), "sample_dt=0.01".to_string()];
    let scenario = Scenario::load(&path, &sets).expect("scenario");
    let run = simulate(&scenario.problem, &scenario.options).expect("simulates");
    let scene = scene_input(&scenario, &run);
    let first = FrameState::fit(&scene, [64, 64], ViewLayout::Both, 0);
    let finest = [
        first.world_camera.metres_per_px,
        first.phase_camera.metres_per_px,
    ];
    let mut off = match OffscreenRenderer::with_scene_at(scene, 64, 64, 1, Some(finest)) {
        Ok(off) => off,
        Err(e) => panic!("these tests need a GPU adapter, never skipped (CI installs one): {e}"),
    };
    let mut segments = Vec::with_capacity(frames);
    let mut draws = Vec::with_capacity(frames);
    for k in 0..frames {
        let frame = FrameState {
            sample: k * step,
            ..first.clone()
        };
        off.render(&frame).expect("render");
        segments.push(off.renderer.last_instances);
        draws.push(off.renderer.draw_calls());
    }
    // The trails do grow: the last frame holds four chunks' worth of samples.
    assert!(frames * step > 3 * 1024);
    // Draw calls: the first chunk has no simplified level yet; from the
    // second on, a trail is one level draw and one raw draw.
    let second_chunk_draws = *draws[per_chunk..2 * per_chunk]
        .iter()
        .max()
        .expect("frames");
    for k in per_chunk..frames {
        let same_phase = segments[k % per_chunk];
        // Closed chunks add a few simplified segments (and N a rest marker
        // now and then); a frame that redrew the history would add ~1000
        // a chunk (`step` a frame).
        assert!(
            segments[k] <= same_phase + 64,
            "frame {k} draws {} segments, frame {} (same place in the first chunk) {same_phase}",
            segments[k],
            k % per_chunk
        );
        assert!(
            draws[k] <= second_chunk_draws,
            "frame {k}: {} draw calls, at most {second_chunk_draws} in the second chunk",
            draws[k]
        );
    }
    eprintln!(
        "segments per frame: frame 10 {}, frame {} {}, max {}",
        segments[10],
        10 + 3 * per_chunk,
        segments[10 + 3 * per_chunk],
        segments.iter().max().expect("frames")
    );
}
