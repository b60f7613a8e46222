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
