//! Golden-image snapshots and determinism of the headless renderer.
//!
//! Goldens live in `tests/snapshots/`. On mismatch `NAME.new.png` and
//! `NAME.diff.png` are written next to them; `UPDATE_SNAPSHOTS=1` accepts.

use std::path::PathBuf;

use intertrack::render::demo::{demo_scene, DemoParams};
use intertrack::render::snapshot::{assert_snapshot, diff, Tolerance};
use intertrack::render::{
    FrameState, OffscreenRenderer, RenderError, SceneInput, SwitchSet, Theme, ViewLayout,
};

fn snapshots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

fn offscreen(scene: &SceneInput, w: u32, h: u32) -> OffscreenRenderer {
    match OffscreenRenderer::new(scene, w, h) {
        Ok(r) => r,
        Err(e @ RenderError::NoAdapter(_)) => {
            panic!("these tests need a GPU adapter, never skipped (CI installs one): {e}")
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn golden_world_and_phase() {
    let scene = demo_scene(&DemoParams::default());
    let mut off = offscreen(&scene, 480, 270);
    let at = scene.samples.len() / 3;
    for (name, layout) in [
        ("world_480x270", ViewLayout::World),
        ("both_480x270", ViewLayout::Both),
    ] {
        let frame = FrameState::fit(&scene, [480, 270], layout, at);
        let image = off.render(&frame).expect("render");
        assert_snapshot(snapshots(), name, &image, Tolerance::default());
    }
}

#[test]
fn golden_disc_dark_negative_d() {
    let scene = demo_scene(&DemoParams {
        d: -0.3,
        set: SwitchSet::Disc,
        ..DemoParams::default()
    });
    let mut off = offscreen(&scene, 481, 271);
    let mut frame = FrameState::fit(
        &scene,
        [481, 271],
        ViewLayout::World,
        scene.samples.len() / 4,
    );
    frame.theme = Theme::dark();
    let image = off.render(&frame).expect("render");
    assert_snapshot(
        snapshots(),
        "disc_dark_481x271",
        &image,
        Tolerance::default(),
    );
}

#[test]
fn output_is_deterministic() {
    let scene = demo_scene(&DemoParams::default());
    let mut off = offscreen(&scene, 320, 200);
    let frame = FrameState::fit(&scene, [320, 200], ViewLayout::Both, 1500);
    let a = off.render(&frame).expect("render");
    let b = off.render(&frame).expect("render");
    assert_eq!(a, b, "same frame twice");
    let mut other = offscreen(&scene, 320, 200);
    let c = other.render(&frame).expect("render");
    assert_eq!(a, c, "fresh renderer");
}

#[test]
fn appended_samples_render_like_a_full_upload() {
    let scene = demo_scene(&DemoParams::default());
    let mut start = scene.clone();
    start.samples.truncate(700);
    let mut full = offscreen(&scene, 400, 300);
    let mut live = offscreen(&start, 400, 300);
    for chunk in scene.samples[700..].chunks(333) {
        let (device, queue) = (&live.gpu.device, &live.gpu.queue);
        live.renderer.append_samples(device, queue, chunk);
    }
    let frame = FrameState::fit(&scene, [400, 300], ViewLayout::Both, 2600);
    let a = full.render(&frame).expect("render");
    let b = live.render(&frame).expect("render");
    // LOD levels may differ (their ladder follows the first upload), but stay within
    // 0.25 px of the raw curve: only anti-aliased edge pixels can change, by < 25 %.
    let (differing, diff_image) = diff(&a, &b, 72);
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/render_smoke");
    std::fs::create_dir_all(&out).expect("mkdir");
    intertrack::render::encode::write_png(out.join("append.diff.png"), &diff_image).expect("png");
    assert!(differing < 40, "{differing} pixels differ");
}
