//! The tuning app's logic and panels without a window: the model as plain
//! Rust, and the real egui panels driven by egui_kittest (pointer drags on
//! the real sliders).

use crate::common::kittest::drag;
use egui::accesskit::Role;
use egui::{Pos2, Vec2};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use intertrack::scenario::Scenario;
use intertrack::sim::{Reference, Schedule};
use intertrack::ui::model::{sanitize, theorem_text, Clock, Model};
use intertrack::ui::panels::{self, SceneImage};

fn intermittent() -> Model {
    let mut model = Model::new(Scenario::paper());
    model
        .load_shipped("intermittent")
        .expect("shipped scenario");
    model
}

fn harness(model: Model) -> Harness<'static, Model> {
    crate::common::kittest::panels_harness(model, 1280.0, 800.0)
}

fn n_path(model: &Model) -> Vec<[f64; 2]> {
    let run = model.run.as_ref().expect("a run");
    run.samples.iter().map(|s| s.n.to_array()).collect()
}

fn width(model: &Model) -> f64 {
    match model.problem().schedule {
        Schedule::Periodic { width, .. } => width,
        _ => panic!("periodic schedule expected"),
    }
}

#[test]
fn dragging_the_delta_slider_resimulates_the_trajectory() {
    let model = intermittent();
    let before = n_path(&model);
    let width_before = width(&model);
    let revision = model.revision;
    let mut h = harness(model);
    h.run_steps(2);
    let rect = h.get_by_role_and_label(Role::Slider, "Δ").rect();
    drag(
        &mut h,
        rect.center(),
        rect.left_center() + Vec2::new(4.0, 0.0),
    );
    let model = h.state();
    let width_after = width(model);
    assert!(
        width_after < 0.5 * width_before,
        "Δ should have dropped: {width_before} → {width_after}"
    );
    assert!(model.revision > revision, "the drag re-simulated");
    let after = n_path(model);
    assert_eq!(before.len(), after.len());
    let moved = before
        .iter()
        .zip(&after)
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
        .fold(0.0, f64::max);
    assert!(moved > 1e-3, "trajectory unchanged (max |ΔN| = {moved})");
}

#[test]
fn pushing_the_period_up_breaks_the_theorem_in_the_panel() {
    let mut h = harness(Model::new(Scenario::paper()));
    h.run_steps(2);
    assert!(h.query_by_label("as the proof needs: held").is_some());
    assert!(h.query_by_label("as printed: held").is_some());
    let rect = h.get_by_role_and_label(Role::Slider, "T").rect();
    drag(
        &mut h,
        rect.center(),
        rect.right_center() - Vec2::new(2.0, 0.0),
    );
    let period = h.state().problem().schedule.period();
    assert!(period > 0.5, "T should have gone up, is {period}");
    assert!(
        h.query_by_label("as the proof needs: broken").is_some(),
        "the panel shows the broken condition"
    );
    assert!(h.query_by_label("as printed: broken").is_some());
    assert!(h
        .query_by_label_contains("σ ≤ 0: the proof guarantees no decay")
        .is_some());
}

#[test]
fn theorem_text_flips_with_the_period_and_counts_periods() {
    let mut model = Model::new(Scenario::paper());
    let held = theorem_text(model.problem(), model.run.as_ref());
    assert!(held.printed_holds && held.proof_holds);
    model.edit(|p| {
        if let Schedule::Periodic { period, .. } = &mut p.schedule {
            *period = 0.2;
        }
    });
    // Δ = 0.07 still < T: T alone moved.
    assert!((width(&model) - 0.07).abs() < 1e-15);
    let broken = theorem_text(model.problem(), model.run.as_ref());
    assert!(!broken.printed_holds && !broken.proof_holds);
    assert!(broken.lines.iter().any(|(_, l)| l.contains("BROKEN")));

    let mut model = Model::new(Scenario::paper());
    model.load_shipped("printed-only").expect("shipped");
    let t = theorem_text(model.problem(), model.run.as_ref());
    assert!(t.printed_holds && !t.proof_holds);
    assert!(t
        .lines
        .iter()
        .any(|(_, l)| l.contains("break the printed bound") && !l.starts_with("0 of")));
}

/// The theorem panel says plainly that Theorem 1 does not cover
/// `controller.inside = "intermittent"`, and only then.
#[test]
fn theorem_text_says_the_intermittent_inside_law_is_not_covered() {
    let says = |model: &Model| {
        theorem_text(model.problem(), model.run.as_ref())
            .lines
            .iter()
            .any(|(_, l)| l.contains("Theorem 1 does not cover controller.inside"))
    };
    let mut model = Model::new(Scenario::paper());
    assert!(!says(&model));
    model.edit(|p| p.controller.inside = intertrack::sim::InsideLaw::Intermittent);
    assert!(says(&model));
}

#[test]
fn retuning_keeps_the_playback_time() {
    let mut model = intermittent();
    model.clock.seek(3.21);
    model.edit(|p| p.controller.k1 = 0.4);
    assert!((model.clock.t - 3.21).abs() < 1e-12);
    assert_eq!(model.sample_index(), 321);
}

#[test]
fn shrinking_the_period_below_delta_clamps_delta() {
    let mut model = Model::new(Scenario::paper());
    model.edit(|p| {
        if let Schedule::Periodic { period, .. } = &mut p.schedule {
            *period = 0.05;
        }
    });
    let w = width(&model);
    assert!(w > 0.0 && w < 0.05, "Δ = {w} must lie in (0, T)");
    assert!(model.run.is_some());
}

#[test]
fn sanitized_garbage_is_a_valid_scenario() {
    let garbage = [f64::NAN, 0.0, -0.0, -5.0, 1e-9, f64::INFINITY];
    for (i, &g) in garbage.iter().enumerate() {
        let mut scenario = Scenario::paper();
        let p = &mut scenario.problem;
        p.controller.k1 = g;
        p.controller.k2 = g;
        p.controller.rho = g;
        p.robot.d = g;
        p.robot.initial.theta = g;
        p.schedule = if i % 2 == 0 {
            Schedule::Periodic {
                period: g,
                width: -g,
            }
        } else {
            Schedule::Random {
                period: 0.1,
                min: g,
                max: 0.5 * g,
                seed: 3,
            }
        };
        p.reference = Reference::Circle {
            center: glam::DVec2::new(g, 0.0),
            radius: g,
            rate: g,
            phase: 0.0,
        };
        sanitize(&mut scenario.problem);
        let text = scenario.to_toml();
        let back = Scenario::from_toml_str(&text, "<sanitized>", &[]);
        assert!(back.is_ok(), "garbage {g}: {:?}\n{text}", back.err());
        assert!(scenario.problem.robot.d != 0.0);
    }
}

#[test]
fn clock_is_deterministic_on_the_sample_grid() {
    let mut a = Clock::new(20.0);
    a.toggle();
    for _ in 0..100 {
        a.advance(0.016);
    }
    let mut b = Clock::new(20.0);
    b.seek(a.t);
    assert_eq!(a.sample_index(0.01, 2001), b.sample_index(0.01, 2001));
}

#[test]
fn keyboard_space_plays_and_r_resets() {
    let mut h = harness(intermittent());
    h.run_steps(1);
    h.key_press(egui::Key::Space);
    h.step();
    assert!(h.state().clock.playing);
    h.state_mut().clock.seek(5.0);
    h.key_press(egui::Key::R);
    h.step();
    assert_eq!(h.state().clock.t, 0.0);
}

/// Screen position (points) of world point `world` in the world view of a
/// scene image at `image` (the kittest harness has 1 pixel per point).
fn world_on_screen(model: &Model, image: egui::Rect, world: glam::DVec2) -> Pos2 {
    use intertrack::render::{view_rects, ViewKind};
    let size_px = [image.width().round() as u32, image.height().round() as u32];
    let view = view_rects(model.view.layout, size_px)
        .into_iter()
        .find(|r| r.kind == ViewKind::World)
        .expect("a world view");
    let px = model.cameras.world.px_from_world(world, view.size());
    Pos2::new(
        image.left() + view.x as f32 + px.x as f32,
        image.top() + view.y as f32 + px.y as f32,
    )
}

#[test]
fn dragging_the_robot_sets_the_start_and_dragging_elsewhere_pans() {
    let model = intermittent();
    let start = model.problem().robot.initial;
    let mut h = harness(model);
    h.run_steps(2);
    let image = h.get_by_label("scene view").rect();
    let m0 = world_on_screen(h.state(), image, start.m);
    assert!(
        image.contains(m0),
        "the start handle {m0:?} is on screen {image:?}"
    );
    let mpp = h.state().cameras.world.metres_per_px;
    drag(&mut h, m0, m0 + Vec2::new(50.0, -30.0));
    let moved = h.state().problem().robot.initial.m;
    let image_after = h.get_by_label("scene view").rect();
    assert_eq!(image, image_after, "the scene view kept its place");
    assert!(
        (moved.x - (start.m.x + 50.0 * mpp)).abs() < 3.0 * mpp
            && (moved.y - (start.m.y + 30.0 * mpp)).abs() < 3.0 * mpp,
        "M(0) {start:?} → {moved:?}"
    );
    assert_eq!(h.state().problem().robot.initial.theta, start.theta);

    // The heading handle: 42 points ahead along θ0; drag it straight up.
    let m0 = world_on_screen(h.state(), image, moved);
    let dir = Vec2::new(start.theta.cos() as f32, -(start.theta.sin() as f32));
    let tip = m0 + dir * 42.0;
    drag(&mut h, tip, m0 + Vec2::new(0.0, -42.0));
    let theta = h.state().problem().robot.initial.theta;
    assert!(
        (theta - std::f64::consts::FRAC_PI_2).abs() < 0.05,
        "θ0 = {theta}"
    );

    // Elsewhere: pan, parameters untouched.
    let before = h.state().cameras.world.center;
    let p = h.state().problem().clone();
    let empty = image.left_top() + Vec2::new(40.0, image.height() - 40.0);
    drag(&mut h, empty, empty + Vec2::new(20.0, 0.0));
    let after = h.state().cameras.world.center;
    assert!(after.x < before.x, "panned right → camera moves left");
    assert_eq!(h.state().problem(), &p);
}

#[test]
fn the_baseline_ignores_the_schedule_but_follows_the_start() {
    let mut model = intermittent();
    let base = model.baseline.clone().expect("ghost on by default");
    model.edit(|p| {
        if let Schedule::Periodic { width, .. } = &mut p.schedule {
            *width = 0.03;
        }
    });
    assert_eq!(
        model.baseline.as_ref(),
        Some(&base),
        "Δ does not change the baseline"
    );
    model.edit(|p| p.robot.initial.m.x += 0.1);
    assert_ne!(model.baseline.as_ref(), Some(&base), "the start does");
    let fresh = intertrack::ui::model::baseline_run(&model.scenario).expect("baseline");
    assert_eq!(model.baseline.as_ref(), Some(&fresh));
    model.set_ghost(false);
    assert!(model.baseline.is_none());
}

#[test]
fn help_overlay_and_presentation_mode_toggle_from_the_keyboard() {
    let mut h = harness(intermittent());
    h.run_steps(1);
    h.key_press(egui::Key::Questionmark);
    h.run_steps(2);
    assert!(h.state().view.help);
    assert!(
        h.query_by_label("step one period T").is_some(),
        "help lists the keys"
    );
    h.key_press(egui::Key::Escape);
    h.step();
    assert!(!h.state().view.help);
    h.key_press(egui::Key::P);
    h.run_steps(2);
    assert!(h.state().view.presentation);
    assert!(
        h.query_by_label("Theorem 1, condition (3.3)").is_none(),
        "panels hidden"
    );
    h.key_press(egui::Key::P);
    h.run_steps(2);
    assert!(h.query_by_label("Theorem 1, condition (3.3)").is_some());
}

#[test]
fn save_then_open_round_trips_the_tuned_scenario() {
    let dir = std::env::temp_dir().join(format!("intertrack-gui-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("tuned.toml");
    let mut model = intermittent();
    model.edit(|p| p.controller.k1 = 0.37);
    model.save(&path).expect("save");
    let mut other = Model::new(Scenario::paper());
    other.open(&path).expect("open");
    assert_eq!(other.problem(), model.problem());
    assert_eq!(other.path.as_deref(), Some(path.as_path()));
    assert!(other.open(&dir.join("missing.toml")).is_err());
    assert!(other.load_shipped("no-such").is_err());
    let _ = std::fs::remove_dir_all(dir);
}

/// Counts pixels of `image` inside `rect` (points; 1 px per point) close to `rgb`.
fn pixels_like(h: &mut Harness<'_, Model>, rect: egui::Rect, rgb: [u8; 3]) -> usize {
    let image = h.render().expect("kittest renders with wgpu (lavapipe)");
    let mut n = 0;
    for y in rect.top() as u32..rect.bottom() as u32 {
        for x in rect.left() as u32..rect.right() as u32 {
            if x >= image.width() || y >= image.height() {
                continue;
            }
            let p = image.get_pixel(x, y).0;
            let close = (0..3).all(|i| (i32::from(p[i]) - i32::from(rgb[i])).abs() < 12);
            n += usize::from(close);
        }
    }
    n
}

#[test]
fn the_rendered_theorem_badge_turns_from_green_to_red() {
    let green = [46, 125, 50];
    let red = [198, 40, 40];
    let mut h = harness(Model::new(Scenario::paper()));
    h.run_steps(2);
    let badge = h
        .get_by_label("as the proof needs: held")
        .rect()
        .expand(4.0);
    assert!(pixels_like(&mut h, badge, green) > 100, "a green badge");
    assert_eq!(pixels_like(&mut h, badge, red), 0);
    let rect = h.get_by_role_and_label(Role::Slider, "T").rect();
    drag(
        &mut h,
        rect.center(),
        rect.right_center() - Vec2::new(2.0, 0.0),
    );
    h.run_steps(2);
    let badge = h
        .get_by_label("as the proof needs: broken")
        .rect()
        .expand(4.0);
    assert!(pixels_like(&mut h, badge, red) > 100, "a red badge");
}

/// The panels as a user sees them, against `tests/snapshots/gui_paper_panels.png`
/// (egui_kittest's own comparison: on failure it writes `.new.png` and
/// `.diff.png` beside it; `UPDATE_SNAPSHOTS=1 cargo test` accepts a change).
/// The scene area is a placeholder here: the scene itself has its own
/// golden images (`tests/golden.rs`).
#[test]
fn the_panels_look_as_they_did() {
    let mut h = harness(Model::new(Scenario::paper()));
    h.run_steps(3);
    h.snapshot("gui_paper_panels");
}

/// The Atlas panel: open it from the menu bar, let it fill, click a cell:
/// the model's parameters become that cell's (a full re-simulation).
#[test]
fn clicking_an_atlas_cell_loads_its_parameters() {
    use intertrack::render::heatmap::heatmap_cell_at;
    use std::time::Duration;
    let scenario = paper_from_theta0_2_for_5_s();
    let mut h = harness(Model::new(scenario));
    h.get_by_label("Atlas").click();
    h.step();
    assert!(h.state().atlas.open, "the Atlas toggle opens the panel");
    {
        let m = h.state_mut();
        m.atlas.x.lo = 0.2;
        m.atlas.x.hi = 1.0;
        m.atlas.x.n = 6;
        m.atlas.y.lo = 0.2;
        m.atlas.y.hi = 0.8;
        m.atlas.y.n = 5;
        m.atlas.restart_now();
        let (scenario, revision) = (m.scenario.clone(), m.revision);
        assert!(
            m.atlas.wait(&scenario, revision, Duration::from_secs(120)),
            "the atlas did not fill"
        );
    }
    h.step();
    h.step();
    let rect = h.get_by_label("atlas heatmap").rect();
    let input = h.state().atlas.input().expect("a heatmap").clone();
    let size = [rect.width() as u32, rect.height() as u32];
    // The centre of cell (4, 1): the mean of the points the hit test puts in it.
    let (mut sum, mut count) = (Vec2::ZERO, 0.0);
    for y in (0..size[1]).step_by(2) {
        for x in (0..size[0]).step_by(2) {
            let p = [x as f32 + 0.5, y as f32 + 0.5];
            if heatmap_cell_at(&input, size, p) == Some((4, 1)) {
                sum += Vec2::new(p[0], p[1]);
                count += 1.0;
            }
        }
    }
    assert!(count > 10.0, "cell (4, 1) is on screen");
    let at = rect.min + sum / count;
    let period = |m: &Model| m.problem().schedule.period();
    let before = h.state().revision;
    assert!((period(h.state()) - 0.84).abs() > 1e-3);
    h.hover_at(at);
    h.step();
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: Default::default(),
    });
    h.step();
    h.event(egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: Default::default(),
    });
    h.step();
    h.step();
    let m = h.state();
    // x: period 0.2 + 0.8·4/5; y: duty 0.2 + 0.6·1/4, so Δ = duty·T.
    assert!((period(m) - 0.84).abs() < 1e-12, "period {}", period(m));
    assert!((width(m) - 0.35 * 0.84).abs() < 1e-12, "width {}", width(m));
    assert!(m.revision > before, "the click re-simulated");
    assert!(m.status.starts_with("loaded atlas cell"), "{}", m.status);
}

/// Loading a cell changes only the swept keys: the atlas stays (its
/// crosshair moves to the cell); changing a base parameter restarts it after
/// the debounce, from the new base.
#[test]
fn the_atlas_restarts_when_the_base_changes_not_when_a_cell_is_loaded() {
    use intertrack::ui::atlas::{view::load_cell, DEBOUNCE};
    use std::time::{Duration, Instant};
    let scenario = Scenario::from_toml_str(
        intertrack::scenario::PAPER_TOML,
        "paper.toml",
        &["theta0=2".into(), "t_end=2".into()],
    )
    .expect("scenario");
    let mut m = Model::new(scenario);
    let base = m.scenario.clone();
    m.atlas.open_around(&base);
    m.atlas.x.n = 4;
    m.atlas.y.n = 3;
    m.atlas.restart_now();
    let wait = |m: &mut Model| {
        let (s, r) = (m.scenario.clone(), m.revision);
        m.atlas.wait(&s, r, Duration::from_secs(120))
    };
    assert!(wait(&mut m), "the atlas did not fill");
    load_cell(&mut m, 2, 1);
    let (xv, yv) = {
        let (sweep, i, _) = m.atlas.cell(2, 1).expect("cell");
        sweep.values(i)
    };
    m.atlas.update(&m.scenario, m.revision, Instant::now());
    assert!(!m.atlas.busy(), "loading a cell restarted the atlas");
    let marker = m.atlas.input().and_then(|i| i.marker).expect("marker");
    assert!((marker[0] - xv).abs() < 1e-12 && (marker[1] - yv.expect("y")).abs() < 1e-12);

    m.edit(|p| p.controller.k1 = 0.3);
    let now = Instant::now();
    m.atlas.update(&m.scenario, m.revision, now);
    assert!(m.atlas.busy(), "a base change schedules a restart");
    let k1_of_sweep = |m: &Model| {
        m.atlas
            .cell(0, 0)
            .expect("cell")
            .0
            .base()
            .problem
            .controller
            .k1
    };
    assert_eq!(k1_of_sweep(&m), 0.2, "not before the debounce");
    // A second change 200 ms later (a slider drag) postpones the restart.
    let later = now + Duration::from_millis(200);
    m.edit(|p| p.controller.k1 = 0.4);
    m.atlas.update(&m.scenario, m.revision, later);
    let ms = Duration::from_millis(1);
    m.atlas.update(&m.scenario, m.revision, now + DEBOUNCE + ms);
    assert_eq!(
        k1_of_sweep(&m),
        0.2,
        "the debounce runs from the last change"
    );
    m.atlas
        .update(&m.scenario, m.revision, later + DEBOUNCE + ms);
    assert_eq!(k1_of_sweep(&m), 0.4, "restarted from the new base");
    assert!(wait(&mut m));
}

/// The panel's CSV export is byte for byte the CSV `intertrack sweep` makes
/// of the same sweep (same cells, same code), though the panel builds its
/// base from the model's scenario.
#[test]
fn the_atlas_csv_equals_the_sweep_commands() {
    use intertrack::atlas::{run_cells, table, Axis, Progress, Sweep};
    use intertrack::scenario::{Template, PAPER_TOML};
    use std::time::Duration;
    let sets = ["theta0=2".to_string(), "t_end=2".to_string()];
    let scenario = Scenario::from_toml_str(PAPER_TOML, "paper.toml", &sets).expect("scenario");
    let mut m = Model::new(scenario);
    let base = m.scenario.clone();
    m.atlas.open_around(&base);
    m.atlas.x.n = 5;
    m.atlas.y.n = 4;
    m.atlas.restart_now();
    let (s, r) = (m.scenario.clone(), m.revision);
    assert!(m.atlas.wait(&s, r, Duration::from_secs(120)));
    let panel = m.atlas.csv().expect("csv");

    let template = Template::parse(PAPER_TOML, "paper.toml", &sets).expect("template");
    let x = Axis::parse(
        "--x",
        &format!("period={:?}:{:?}:5", m.atlas.x.lo, m.atlas.x.hi),
        false,
    )
    .expect("x");
    let y = Axis::parse("--y", "duty=0.05:0.95:4", false).expect("y");
    let sweep = Sweep::new(template, x, Some(y)).expect("sweep");
    let all: Vec<usize> = (0..sweep.cell_count()).collect();
    let cells = run_cells(&sweep, &all, 1, &Progress::new())
        .expect("threads")
        .expect("not cancelled");
    assert_eq!(
        String::from_utf8_lossy(&panel),
        String::from_utf8_lossy(&table::csv(&sweep, &cells))
    );
}

/// The panel's CSV and PNG buttons write the atlas (atomically) where the
/// export field says.
#[test]
fn the_atlas_exports_csv_and_png() {
    use std::time::Duration;
    let dir = std::env::temp_dir().join(format!("intertrack-atlas-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let scenario = Scenario::from_toml_str(
        intertrack::scenario::PAPER_TOML,
        "paper.toml",
        &["theta0=2".into(), "t_end=2".into()],
    )
    .expect("scenario");
    let mut m = Model::new(scenario);
    let base = m.scenario.clone();
    m.atlas.open_around(&base);
    m.atlas.x.n = 4;
    m.atlas.y.n = 3;
    m.atlas.export_stem = dir.join("atlas").display().to_string();
    m.atlas.restart_now();
    let (s, r) = (m.scenario.clone(), m.revision);
    assert!(m.atlas.wait(&s, r, Duration::from_secs(120)));
    let mut h = harness(m);
    h.step();
    h.get_by_label("CSV").click();
    h.step();
    h.get_by_label("PNG").click();
    h.step();
    let csv = std::fs::read_to_string(dir.join("atlas.csv")).expect("atlas.csv");
    assert_eq!(csv.lines().count(), 1 + 12, "header and 12 cells:\n{csv}");
    assert!(csv.starts_with("period,duty,status,"), "{csv}");
    let png = intertrack::render::encode::read_png(dir.join("atlas.png")).expect("atlas.png");
    assert_eq!((png.width, png.height), (1000, 800));
    assert!(h
        .state()
        .atlas
        .message
        .as_deref()
        .is_some_and(|m| m.starts_with("saved")));
    let _ = std::fs::remove_dir_all(dir);
}

/// The app opens on the paper's example with θ0 = 0, where the error never
/// leaves Ωρ and T, Δ change nothing: the schedule section says so, and one
/// click starts at θ0 = 2, where the schedule acts (and the note goes).
#[test]
fn an_idle_schedule_says_why_and_one_click_makes_it_act() {
    let mut h = harness(Model::new(Scenario::paper()));
    h.run_steps(2);
    assert!(h.state().schedule_never_acts());
    let note = "the error stays in Ωρ: the schedule never acts — try θ0 = 2 or a far start";
    assert!(h.query_by_label(note).is_some(), "the note is shown");
    h.get_by_label("start at θ0 = 2").click();
    h.run_steps(2);
    let model = h.state();
    assert_eq!(model.problem().robot.initial.theta, 2.0);
    let run = model.run.as_ref().expect("a run");
    assert!(
        run.samples
            .iter()
            .any(|s| s.mode != intertrack::sim::Mode::Inside),
        "θ0 = 2 leaves Ωρ"
    );
    assert!(!model.schedule_never_acts());
    assert!(h.query_by_label(note).is_none(), "the note is gone");

    // The other button: a far start leaves Ωρ too.
    let mut h = harness(Model::new(Scenario::paper()));
    h.run_steps(2);
    h.get_by_label("far start").click();
    h.run_steps(2);
    assert!(!h.state().schedule_never_acts());
}

/// The window redraws only what changed (`ui::damage` finds it,
/// `ui::canvas` redraws it). Frame after frame of the real panels — Δ
/// edited, time advancing, the scene texture redrawn or not, a resize — the
/// canvas must hold exactly the bytes of drawing the whole window.
#[test]
fn redrawing_only_the_damage_gives_the_whole_window() {
    use intertrack::ui::canvas::Canvas;
    use intertrack::ui::capture::{read_texture_rgba, ColorTarget};
    use intertrack::ui::damage::Damage;
    use intertrack::ui::panels::AtlasImage;

    let gpu = intertrack::render::Headless::new()
        .expect("these tests need a GPU adapter, never skipped (CI installs one)");
    let (device, queue) = (&gpu.device, &gpu.queue);
    let format = wgpu::TextureFormat::Rgba8UnormSrgb;
    let mut egui_renderer =
        egui_wgpu::Renderer::new(device, format, egui_wgpu::RendererOptions::default());
    let scene = ColorTarget::new(device, format, [300, 200], true).expect("scene target");
    let scene_id =
        egui_renderer.register_native_texture(device, &scene.egui_view, wgpu::FilterMode::Linear);
    let clear = wgpu::Color {
        r: 0.9,
        g: 0.9,
        b: 0.9,
        a: 1.0,
    };
    let ctx = egui::Context::default();
    let mut model = intermittent();
    let mut canvas: Option<Canvas> = None;
    let mut partial = 0;
    let mut unchanged = 0;
    for step in 0..14 {
        let size = if (10..12).contains(&step) {
            [1000, 700]
        } else {
            [1280, 800]
        };
        match step {
            3 | 4 => model.edit(|q| {
                if let Schedule::Periodic { period, width } = &mut q.schedule {
                    *width = *period * if step == 3 { 0.3 } else { 0.6 };
                }
            }),
            6 | 7 | 12 => model.clock.seek(model.clock.t + 0.5),
            _ => {}
        }
        let mut encoder = device.create_command_encoder(&Default::default());
        // The scene texture gets new content on some frames.
        let scene_changed = [0, 5, 8, 12].contains(&step);
        if scene_changed {
            let grey = 0.1 * f64::from(step % 7);
            let clear = wgpu::Color {
                r: grey,
                g: 0.5,
                b: 1.0 - grey,
                a: 1.0,
            };
            let pass = intertrack::render::begin_pass(
                &mut encoder,
                "scene",
                &scene.view,
                None,
                wgpu::LoadOp::Clear(clear),
            );
            drop(pass);
        }
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                Pos2::ZERO,
                Vec2::new(size[0] as f32, size[1] as f32),
            )),
            ..Default::default()
        };
        let mut out = ctx.run_ui(input, |ui| {
            let scene = SceneImage {
                texture: Some(scene_id),
                size_px: [300, 200],
            };
            let atlas = AtlasImage {
                texture: None,
                size_px: [1, 1],
            };
            let _ = panels::show_with_atlas(ui, &mut model, scene, atlas);
        });
        let mut deltas = std::mem::take(&mut out.textures_delta);
        let redraw_all = !deltas.set.is_empty();
        for (id, list) in deltas.set.drain() {
            for delta in list {
                egui_renderer.update_texture(device, queue, id, &delta);
            }
        }
        let canvas = match canvas.as_mut().filter(|c| c.fits(size, format, clear)) {
            Some(c) => c,
            None => canvas.insert(Canvas::new(device, format, size, clear)),
        };
        let ppp = out.pixels_per_point;
        let damage = canvas.tracker.update(
            &out.shapes,
            size,
            ppp,
            |id| scene_changed && id == scene_id,
            redraw_all,
        );
        match &damage {
            Damage::Rects(r) if r.is_empty() => unchanged += 1,
            Damage::Rects(_) => partial += 1,
            Damage::Full => {}
        }
        let mut jobs = ctx.tessellate(out.shapes, ppp);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: size,
            pixels_per_point: ppp,
        };
        let extra = egui_renderer.update_buffers(device, queue, &mut encoder, &jobs, &screen);
        let shown = ColorTarget::new(device, format, size, false).expect("target");
        let whole = ColorTarget::new(device, format, size, false).expect("target");
        canvas.paint(&mut encoder, &egui_renderer, &mut jobs, &screen, &damage);
        canvas.copy_to(&mut encoder, &shown.texture);
        {
            let mut pass = intertrack::render::begin_pass(
                &mut encoder,
                "whole window",
                &whole.view,
                None,
                wgpu::LoadOp::Clear(clear),
            );
            egui_renderer.render(&mut pass, &jobs, &screen);
        }
        queue.submit(extra.into_iter().chain([encoder.finish()]));
        let a = read_texture_rgba(device, queue, &shown).expect("read");
        let b = read_texture_rgba(device, queue, &whole).expect("read");
        let differ = a
            .pixels
            .chunks_exact(4)
            .zip(b.pixels.chunks_exact(4))
            .filter(|(p, q)| p != q)
            .count();
        assert_eq!(differ, 0, "step {step} ({damage:?}): pixels differ");
        for id in deltas.free.drain() {
            egui_renderer.free_texture(&id);
        }
    }
    // The frames above must have taken the partial paths, not only Full.
    assert!(partial >= 4, "{partial} partial frames");
    assert!(unchanged >= 1, "{unchanged} unchanged frames");
}

/// The v/ω plot with the robot's limits on (six legend entries), at the
/// 1600×1000 of the issue: the legend in small text keeps the curves in
/// view, against `tests/snapshots/gui_limits_legend_1600x1000.png`.
#[test]
fn the_input_plot_legend_leaves_the_curves_visible() {
    let scenario =
        Scenario::shipped("paper", &["v_limit=0.08", "omega_limit=0.4"]).expect("scenario");
    let mut h = crate::common::kittest::panels_harness(Model::new(scenario), 1600.0, 1000.0);
    h.run_steps(3);
    h.snapshot("gui_limits_legend_1600x1000");
}

/// The Atlas opens against the window's right edge, over the theorem panel
/// and the phase plane: the world view's half of the scene stays in sight
/// at 1600×1000. (No snapshot: the Atlas's status line shows its fill time.)
#[test]
fn the_atlas_opens_beside_the_world_view() {
    let scenario = paper_from_theta0_2_for_5_s();
    let mut h = crate::common::kittest::panels_harness(Model::new(scenario), 1600.0, 1000.0);
    h.run_steps(2);
    h.get_by_label("Atlas").click();
    h.step();
    {
        // A small grid, filled before the picture: the snapshot is stable.
        let m = h.state_mut();
        (m.atlas.x.n, m.atlas.y.n) = (4, 3);
        m.atlas.restart_now();
        let (scenario, revision) = (m.scenario.clone(), m.revision);
        assert!(
            m.atlas
                .wait(&scenario, revision, std::time::Duration::from_secs(120)),
            "the atlas did not fill"
        );
    }
    h.run_steps(3);
    let atlas = h.get_by_label("atlas heatmap").rect();
    // The left side panel ends near x = 270; the world view is the left half
    // of the scene between it and the right panel (x ≈ 1100).
    let world_right = 270.0 + (1100.0 - 270.0) / 2.0;
    assert!(
        atlas.left() >= world_right,
        "the Atlas ({atlas:?}) covers the world view (left of x = {world_right})"
    );
}

/// The paper's example from θ0 = 2 over 5 s: quick to sweep in the Atlas.
fn paper_from_theta0_2_for_5_s() -> Scenario {
    Scenario::from_toml_str(
        intertrack::scenario::PAPER_TOML,
        "paper.toml",
        &["theta0=2".into(), "t_end=5".into()],
    )
    .expect("scenario")
}
