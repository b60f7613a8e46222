//! The Compare window under egui_kittest: opened from the menu bar it runs
//! every variant of `intertrack compare` on the scenario in the background,
//! draws one point per variant made, lists the others with why, and a click
//! on a point loads that variant into the editor; Cancel stops the runs.

use std::time::Duration;

use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;
use intertrack::scenario::Scenario;
use intertrack::sim::ControllerKind;
use intertrack::ui::compare::ParetoAxis;
use intertrack::ui::model::Model;
use intertrack::ui::variant::Variant;

fn scenario(t_end: &str) -> Scenario {
    Scenario::from_toml_str(
        intertrack::scenario::PAPER_TOML,
        "paper.toml",
        &["theta0=2".into(), format!("t_end={t_end}")],
    )
    .expect("scenario")
}

fn harness(model: Model) -> Harness<'static, Model> {
    crate::common::kittest::panels_harness(model, 1600.0, 1000.0)
}

fn click_at(h: &mut Harness<'static, Model>, at: egui::Pos2) {
    h.hover_at(at);
    h.step();
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: Default::default(),
        });
        h.step();
    }
    h.step();
}

#[test]
fn the_compare_window_plots_every_variant_and_a_click_loads_one() {
    let mut h = harness(Model::new(scenario("5")));
    h.run_steps(2);
    h.get_by_label("Compare").click();
    h.step();
    assert!(
        h.state().compare.open,
        "the Compare toggle opens the window"
    );
    {
        let c = &mut h.state_mut().compare;
        assert!(c.wait(Duration::from_secs(120)), "the runs did not finish");
        // Updates are not counted by every build: plot against the effort,
        // where the variants' markers lie apart.
        c.x = ParetoAxis::EffortL2;
    }
    h.run_steps(3);
    let c = &h.state().compare;
    assert_eq!(
        c.points().len() + c.unavailable().len(),
        Variant::ALL.len(),
        "every variant is a point or listed"
    );
    assert_eq!(
        c.points().len(),
        Variant::ALL.len(),
        "every law is made on the paper's example"
    );
    for p in c.points() {
        assert!(
            matches!(p.result, Some(Ok(_))),
            "{}: {:?}",
            p.label,
            p.result
        );
    }
    assert_eq!(c.plotted().len(), c.points().len(), "one point per variant");
    assert_eq!(c.hit_targets.len(), c.points().len(), "each one drawn");
    for (name, _) in c.unavailable() {
        let line = format!("{name}: not available");
        assert!(h.query_by_label_contains(&line).is_some(), "{line}");
    }
    let progress = format!("{0}/{0} runs in", c.points().len());
    assert!(h.query_by_label_contains(&progress).is_some(), "{progress}");

    // Click the continuous variant's marker: the editor gets its scenario.
    let c = &h.state().compare;
    let k = c
        .points()
        .iter()
        .position(|p| p.variant == Variant::Continuous)
        .expect("a continuous point");
    let &(_, [x, y]) = c.hit_targets.iter().find(|(i, _)| *i == k).expect("drawn");
    let nearest_other = c
        .hit_targets
        .iter()
        .filter(|(i, _)| *i != k)
        .map(|(_, [u, v])| (u - x).hypot(v - y))
        .fold(f32::INFINITY, f32::min);
    assert!(
        nearest_other > 3.0,
        "the markers lie apart: {nearest_other} pt"
    );
    let loaded = c.points()[k].scenario.problem.clone();
    let before = h.state().revision;
    assert_eq!(Variant::of(h.state().problem()), Variant::Paper);
    click_at(&mut h, egui::pos2(x, y));
    let m = h.state();
    assert!(m.revision > before, "the click re-simulated");
    assert_eq!(m.problem().controller.kind, ControllerKind::Continuous);
    assert_eq!(*m.problem(), loaded);
    assert_eq!(
        m.problem().digital.map(|d| d.sample_period),
        m.compare.sample_period(),
        "on the comparison's digital controller"
    );
    assert_eq!(Variant::of(m.problem()), Variant::Continuous);
    assert_eq!(m.status, "loaded compare variant continuous");
    assert!(!m.compare.stale(m.revision), "loading keeps the comparison");
}

#[test]
fn cancel_stops_the_comparison() {
    let mut model = Model::new(scenario("60"));
    model.compare.threads = 1;
    let (s, revision) = (model.scenario.clone(), model.revision);
    model.compare.open_for(&s, revision);
    assert!(model.compare.busy());
    model.compare.cancel();
    assert!(!model.compare.wait(Duration::from_secs(60)));
    std::thread::sleep(Duration::from_millis(50));
    model.compare.update();
    let (done, total, finished) = model.compare.progress().expect("a comparison");
    assert!(model.compare.cancelled());
    assert!(done < total, "{done} of {total} ran after cancel");
    assert_eq!(finished, None);
}
