//! Regression images of the real scenes, drawn exactly as `intertrack render`
//! draws them (simulation → headless::SceneFrames → the shared Renderer).
//!
//! Goldens live in `tests/snapshots/`; on mismatch `NAME.new.png` and
//! `NAME.diff.png` are written beside them. `UPDATE_SNAPSHOTS=1 cargo test`
//! accepts new ones. These tests need a GPU adapter (a software one is fine:
//! `apt-get install mesa-vulkan-drivers`); without one they fail, never skip.

use std::path::{Path, PathBuf};

use intertrack::headless::{FrameTimes, Overlay, RenderJob, SceneFrames};
use intertrack::render::snapshot::{assert_snapshot, diff, Tolerance};
use intertrack::render::{RgbaImage, ViewLayout};
use intertrack::scenario::Scenario;

const SIZE: [u32; 2] = [480, 270];

fn snapshots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

fn scenario(file: &str, sets: &[&str]) -> Scenario {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets/scenarios")
        .join(file);
    Scenario::load(&path, &sets).expect("shipped scenario")
}

fn frame(s: &Scenario, t: f64, view: ViewLayout, overlay: Overlay, dark: bool) -> RgbaImage {
    let job = RenderJob {
        times: FrameTimes::At(t),
        size: SIZE,
        view,
        overlay,
        dark,
        out: PathBuf::from("unused.png"),
        quiet: true,
        msaa: 4,
    };
    let mut frames = match SceneFrames::new(s, s.options.sample_dt, &job) {
        Ok(f) => f,
        Err(e) => panic!(
            "cannot render (install a software GPU: apt-get install mesa-vulkan-drivers): {e}"
        ),
    };
    frames.image_at(t).expect("frame renders")
}

/// A golden must exist unless we are accepting new ones: a missing file is a
/// failure, not a silent pass.
fn golden(name: &str, image: &RgbaImage) {
    let path = snapshots().join(format!("{name}.png"));
    let updating = std::env::var("UPDATE_SNAPSHOTS").is_ok_and(|v| v == "1");
    assert!(
        updating || path.exists(),
        "missing golden {}; run UPDATE_SNAPSHOTS=1 cargo test --test golden and look at it",
        path.display()
    );
    assert_snapshot(snapshots(), name, image, Tolerance::default());
}

#[test]
fn intermittent_phase() {
    let s = scenario("intermittent.toml", &[]);
    golden(
        "paper_intermittent_t0.55_both",
        &frame(&s, 0.55, ViewLayout::Both, Overlay::Full, false),
    );
}

#[test]
fn continuous_phase() {
    let s = scenario("intermittent.toml", &[]);
    golden(
        "paper_continuous_t12_world",
        &frame(&s, 12.0, ViewLayout::World, Overlay::Hud, false),
    );
}

#[test]
fn sliding_on_the_boundary() {
    let s = scenario("sliding.toml", &[]);
    golden(
        "paper_sliding_t1.25_both",
        &frame(&s, 1.25, ViewLayout::Both, Overlay::Full, false),
    );
}

#[test]
fn phase_plane_dark() {
    let s = scenario("sliding.toml", &[]);
    golden(
        "paper_sliding_t2_phase_dark",
        &frame(&s, 2.0, ViewLayout::Phase, Overlay::Full, true),
    );
}

#[test]
fn scene_without_overlay() {
    let s = scenario("sliding.toml", &[]);
    golden(
        "paper_sliding_t1.25_world_bare",
        &frame(&s, 1.25, ViewLayout::World, Overlay::None, false),
    );
}

/// The comparison can fail: a different ρ (a smaller Ωρ box, other modes)
/// must not match the sliding golden.
#[test]
fn a_changed_scene_does_not_match() {
    let reference = frame(
        &scenario("sliding.toml", &[]),
        1.25,
        ViewLayout::Both,
        Overlay::Full,
        false,
    );
    let changed = frame(
        &scenario("sliding.toml", &["rho=14"]),
        1.25,
        ViewLayout::Both,
        Overlay::Full,
        false,
    );
    let (differing, _) = diff(&reference, &changed, Tolerance::default().threshold);
    let fraction = differing as f64 / (SIZE[0] * SIZE[1]) as f64;
    assert!(
        fraction > 10.0 * Tolerance::default().max_diff_fraction,
        "ρ = 14 differs in only {:.3}% of the pixels",
        100.0 * fraction
    );
}

/// Same command, same bytes.
#[test]
fn rendering_is_deterministic() {
    let s = scenario("aperiodic.toml", &[]);
    let a = frame(&s, 0.8, ViewLayout::Both, Overlay::Full, false);
    let b = frame(&s, 0.8, ViewLayout::Both, Overlay::Full, false);
    assert!(a.pixels == b.pixels);
}
