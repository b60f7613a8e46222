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
    frame_sized(s, t, view, overlay, dark, SIZE)
}

fn frame_sized(
    s: &Scenario,
    t: f64,
    view: ViewLayout,
    overlay: Overlay,
    dark: bool,
    size: [u32; 2],
) -> RgbaImage {
    let job = RenderJob {
        times: FrameTimes::At(t),
        size,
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

/// Pixels of one of N's mode colours (within 24 per channel) with the
/// chassis fill on both sides within 3 px (horizontally, vertically or
/// diagonally): N's trail drawn across the robot's body. The top 80 rows
/// (the HUD's mode badge sits on a grey box there) are not counted.
fn trail_over_chassis(image: &RgbaImage, theme: &intertrack::render::Theme) -> usize {
    let to8 = |c: intertrack::render::Rgba| c.0.map(|x| (x * 255.0).round() as i32);
    let near = |px: &[u8], c: [i32; 4]| (0..3).all(|k| (i32::from(px[k]) - c[k]).abs() <= 24);
    let fill = to8(theme.chassis_fill);
    let modes: Vec<[i32; 4]> = theme.modes.iter().map(|&c| to8(c)).collect();
    let (w, h) = (i64::from(image.width), i64::from(image.height));
    let at = |x: i64, y: i64| {
        let j = ((y * w + x) * 4) as usize;
        &image.pixels[j..j + 4]
    };
    let fill_along =
        |x: i64, y: i64, dx: i64, dy: i64| (1..=3).any(|k| near(at(x + k * dx, y + k * dy), fill));
    let mut count = 0;
    for y in 80..h - 3 {
        for x in 3..w - 3 {
            if !modes.iter().any(|&c| near(at(x, y), c)) {
                continue;
            }
            let across = [(1, 0), (0, 1), (1, 1), (1, -1)]
                .iter()
                .any(|&(dx, dy)| fill_along(x, y, dx, dy) && fill_along(x, y, -dx, -dy));
            count += usize::from(across);
        }
    }
    count
}

/// theorem-fails.toml at t = 4 s: N's whole path so far lies under the
/// robot's body. Trails and rest markers are drawn above the chassis, so the
/// path stays visible there (it was hidden when the chassis was drawn last).
#[test]
fn trails_stay_visible_over_the_chassis() {
    let s = scenario("theorem-fails.toml", &[]);
    let image = frame_sized(&s, 4.0, ViewLayout::World, Overlay::None, false, [960, 540]);
    let over = trail_over_chassis(&image, &intertrack::render::Theme::light());
    eprintln!("N's trail over the chassis: {over} px");
    assert!(
        over > 70,
        "only {over} pixels of N's trail show across the chassis: the body hides the trails"
    );
    golden("theorem_fails_t4_world_trails_over_chassis", &image);
}

/// The bounding box (x0, y0, x1, y1) of the pixels where `a` and `b` differ.
fn diff_box(a: &RgbaImage, b: &RgbaImage) -> Option<[u32; 4]> {
    let mut found: Option<[u32; 4]> = None;
    for y in 0..a.height {
        for x in 0..a.width {
            let j = ((y * a.width + x) * 4) as usize;
            let differs = (0..3).any(|k| a.pixels[j + k].abs_diff(b.pixels[j + k]) > 8);
            if differs {
                let r = found.get_or_insert([x, y, x, y]);
                *r = [r[0].min(x), r[1].min(y), r[2].max(x), r[3].max(y)];
            }
        }
    }
    found
}

/// Pixels of N's mode colours (within 24 per channel) inside `bbox`.
fn n_pixels_in(image: &RgbaImage, bbox: [u32; 4], theme: &intertrack::render::Theme) -> usize {
    let modes: Vec<[u8; 4]> = theme.modes.iter().map(|c| c.to_rgba8()).collect();
    let mut count = 0;
    for y in bbox[1]..=bbox[3] {
        for x in bbox[0]..=bbox[2] {
            let j = ((y * image.width + x) * 4) as usize;
            let px = &image.pixels[j..j + 3];
            count += usize::from(
                modes
                    .iter()
                    .any(|c| (0..3).all(|k| px[k].abs_diff(c[k]) <= 24)),
            );
        }
    }
    count
}

/// At the sizes the app's world view has at 1280×800 (about 300 × 440 px;
/// 640 × 760 in presentation mode) the legend is a compact strip of the
/// colour key: it covers a small corner (it covered about a quarter), and
/// none of N's trail. The legend is what differs between `Full` and `Hud`.
#[test]
fn the_legend_is_compact_and_off_the_paths_in_app_sized_views() {
    let s = scenario("paper.toml", &["theta0=2"]);
    let theme = intertrack::render::Theme::light();
    for (size, t) in [([300, 440], 6.0), ([640, 760], 6.0), ([300, 440], 20.0)] {
        let full = frame_sized(&s, t, ViewLayout::World, Overlay::Full, false, size);
        let hud = frame_sized(&s, t, ViewLayout::World, Overlay::Hud, false, size);
        let b = diff_box(&full, &hud).expect("a legend is drawn");
        let fraction =
            f64::from((b[2] - b[0] + 1) * (b[3] - b[1] + 1)) / f64::from(size[0] * size[1]);
        let covered = n_pixels_in(&hud, b, &theme);
        eprintln!(
            "{size:?} t = {t}: legend {b:?}, {:.1}% of the view, over {covered} px of N",
            100.0 * fraction
        );
        assert!(
            fraction <= 0.07,
            "{size:?}: the legend covers {:.1}% of the view",
            100.0 * fraction
        );
        assert!(
            covered <= 20,
            "{size:?}: the legend lies over {covered} px of N's trail"
        );
        if size == [300, 440] && t == 6.0 {
            golden("paper_theta2_t6_world_300x440_legend_strip", &full);
        }
    }
}
