//! The Controller section's law selector under egui_kittest: clicking a
//! variant writes its fields into the problem (and the selector follows the
//! problem), and the event trigger's sliders edit σ, ε and the min interval
//! within the repair rules; the run's update instants are marked on the
//! timeline and on N's trail.

use crate::common::kittest::drag;
use egui::accesskit::Role;
use egui::Vec2;
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use intertrack::scenario::Scenario;
use intertrack::sim::{ControllerKind, InsideLaw, Schedule, Trigger};
use intertrack::ui::model::Model;
use intertrack::ui::variant::{
    Variant, DEFAULT_DIGITAL, DEFAULT_EPSILON, DEFAULT_EVENT, EPSILON_MIN, RESTORED_DUTY, ZENO_NOTE,
};

/// A tall window, so that the whole Controller section is on screen.
fn harness(model: Model) -> Harness<'static, Model> {
    crate::common::kittest::panels_harness(model, 1280.0, 1600.0)
}

/// The selector's button for `v`: the first button so named (the Reference
/// section below has a "paper" button too).
fn button<'h>(h: &'h Harness<'static, Model>, v: Variant) -> egui_kittest::Node<'h> {
    h.query_all_by_role_and_label(Role::Button, v.label())
        .next()
        .unwrap_or_else(|| panic!("no button {:?}", v.label()))
}

fn click_variant(h: &mut Harness<'static, Model>, v: Variant) {
    button(h, v).click();
    h.run_steps(2);
}

/// Whether the selector shows `v` as the current variant.
fn selected(h: &Harness<'static, Model>, v: Variant) -> bool {
    button(h, v).accesskit_node().toggled() == Some(egui::accesskit::Toggled::True)
}

fn trigger(model: &Model) -> Option<Trigger> {
    model.problem().digital.map(|d| d.trigger)
}

#[test]
fn clicking_each_variant_sets_the_problems_fields() {
    let mut h = harness(Model::new(Scenario::paper()));
    h.run_steps(2);
    assert_eq!(Variant::of(h.state().problem()), Variant::Paper);
    let revision = h.state().revision;

    click_variant(&mut h, Variant::Continuous);
    let p = h.state().problem();
    assert_eq!(p.controller.kind, ControllerKind::Continuous);
    assert_eq!(p.digital, None);
    assert!(h.state().revision > revision, "the click re-simulated");

    click_variant(&mut h, Variant::Sampled);
    let p = h.state().problem();
    assert_eq!(p.controller.kind, ControllerKind::Intermittent);
    assert_eq!(p.controller.inside, InsideLaw::Continuous);
    assert_eq!(p.digital, Some(DEFAULT_DIGITAL));

    click_variant(&mut h, Variant::EventTriggered);
    let p = h.state().problem();
    assert_eq!(p.controller.kind, ControllerKind::Intermittent);
    assert_eq!(trigger(h.state()), Some(DEFAULT_EVENT));
    let ts = p.digital.map(|d| d.sample_period);
    assert_eq!(ts, Some(DEFAULT_DIGITAL.sample_period), "Ts stays");

    click_variant(&mut h, Variant::IntermittentEverywhere);
    let p = h.state().problem();
    assert_eq!(p.controller.kind, ControllerKind::Intermittent);
    assert_eq!(p.controller.inside, InsideLaw::Intermittent);
    assert_eq!(trigger(h.state()), Some(Trigger::Periodic));

    click_variant(&mut h, Variant::Continuous);
    let p = h.state().problem();
    assert_eq!(p.controller.kind, ControllerKind::Continuous);
    assert_eq!(p.controller.inside, InsideLaw::Continuous);
    assert_eq!(
        trigger(h.state()),
        Some(Trigger::Periodic),
        "the digital stays"
    );

    click_variant(&mut h, Variant::Paper);
    let p = h.state().problem();
    assert_eq!(p.controller.kind, ControllerKind::Intermittent);
    assert_eq!(p.controller.inside, InsideLaw::Continuous);
    assert_eq!(p.digital, None);

    // Impulsive: the impulsive limit at the same period; leaving it
    // restores a periodic schedule at the paper's duty.
    let period = h.state().problem().schedule.period();
    click_variant(&mut h, Variant::Impulsive);
    let p = h.state().problem();
    assert_eq!(p.schedule, Schedule::Impulsive { period });
    assert_eq!(p.controller.kind, ControllerKind::Intermittent);
    assert_eq!(p.controller.inside, InsideLaw::Continuous);
    click_variant(&mut h, Variant::Paper);
    assert_eq!(
        h.state().problem().schedule,
        Schedule::Periodic {
            period,
            width: RESTORED_DUTY * period
        }
    );
}

#[test]
fn the_selector_follows_the_problem() {
    let mut model = Model::new(Scenario::paper());
    model.edit(|p| p.controller.kind = ControllerKind::Continuous);
    let mut h = harness(model);
    h.run_steps(2);
    assert!(selected(&h, Variant::Continuous));
    assert!(!selected(&h, Variant::Paper));
    h.state_mut().edit(|p| {
        p.controller.kind = ControllerKind::Intermittent;
        p.digital = Some(DEFAULT_DIGITAL);
    });
    h.run_steps(2);
    assert!(selected(&h, Variant::Sampled), "the paper's law, sampled");
    assert!(!selected(&h, Variant::Continuous));
}

#[test]
fn the_event_sliders_edit_the_trigger_and_refuse_zeno() {
    let mut h = harness(Model::new(Scenario::paper()));
    h.run_steps(2);
    assert!(
        h.query_by_role_and_label(Role::Slider, "σ").is_none(),
        "no event sliders before the event trigger is chosen"
    );
    click_variant(&mut h, Variant::EventTriggered);
    let event = |h: &Harness<'static, Model>| match trigger(h.state()) {
        Some(Trigger::Event {
            sigma,
            epsilon,
            min_interval,
        }) => (sigma, epsilon, min_interval),
        other => panic!("an event trigger expected, got {other:?}"),
    };

    let rect = h.get_by_role_and_label(Role::Slider, "σ").rect();
    drag(
        &mut h,
        rect.center(),
        rect.center() + Vec2::new(0.3 * rect.width(), 0.0),
    );
    let (sigma, epsilon, _) = event(&h);
    assert!(sigma > 0.5 && sigma < 1.0, "σ went up, stays < 1: {sigma}");
    assert_eq!(epsilon, DEFAULT_EPSILON);

    // ε dragged to 0 with no min interval: held at its floor, and the panel says why.
    assert!(h.query_by_label(ZENO_NOTE).is_none());
    let rect = h.get_by_role_and_label(Role::Slider, "ε").rect();
    drag(
        &mut h,
        rect.center(),
        rect.left_center() - Vec2::new(20.0, 0.0),
    );
    let (_, epsilon, min_interval) = event(&h);
    assert_eq!((epsilon, min_interval), (EPSILON_MIN, 0.0));
    assert!(h.query_by_label(ZENO_NOTE).is_some(), "the Zeno note shows");

    // With a least interval, ε may be 0.
    let rect = h.get_by_role_and_label(Role::Slider, "min interval").rect();
    drag(
        &mut h,
        rect.center(),
        rect.center() + Vec2::new(0.1 * rect.width(), 0.0),
    );
    let (_, _, min_interval) = event(&h);
    assert!(
        min_interval > 0.5,
        "the min interval went up: {min_interval}"
    );
    let rect = h.get_by_role_and_label(Role::Slider, "ε").rect();
    drag(
        &mut h,
        rect.center(),
        rect.left_center() - Vec2::new(20.0, 0.0),
    );
    let (_, epsilon, _) = event(&h);
    assert_eq!(epsilon, 0.0);
    assert!(h.query_by_label(ZENO_NOTE).is_none());
}

/// Update instants (set by hand here: no integrator reports them yet) are
/// ticks on the timeline with their legend, and dots on N's trail in the
/// scene the app and `render` draw.
#[test]
fn update_instants_are_marked_on_the_timeline_and_the_trail() {
    let mut h = harness(Model::new(Scenario::paper()));
    h.run_steps(2);
    assert!(h.query_by_label_contains("update instants").is_none());
    let model = h.state_mut();
    let run = model.run.as_mut().expect("a run");
    run.update_times = vec![1.0, 2.5, 4.0];
    let run = run.clone();
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("update instants (3,").is_some(),
        "the timeline's legend counts the ticks"
    );
    let scene = intertrack::headless::scene_input(&h.state().scenario, &run);
    let at = |t: f64| {
        let s = run
            .samples
            .iter()
            .find(|s| (s.t - t).abs() < 1e-9)
            .expect("a sample at t");
        s.n.to_array()
    };
    let marked: Vec<(f64, [f64; 2])> = scene.update_markers.iter().map(|m| (m.t, m.n)).collect();
    assert_eq!(marked, [(1.0, at(1.0)), (2.5, at(2.5)), (4.0, at(4.0))]);
}
