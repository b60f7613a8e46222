//! The Robot section with an event-triggered controller that has no sample
//! period (issue 21 §2): the edit keeps it, and the editor shows it as such
//! and leaves it alone (the repair of edits, or a Ts slider clamping the 0
//! that marks it to its least value, would turn it into a sampled one
//! without a word).

use egui_kittest::kittest::Queryable;
use intertrack::sim::Trigger;
use intertrack::ui::model::Model;

#[test]
fn a_continuous_event_trigger_is_not_turned_into_a_sampled_one() {
    let mut model = Model::new(intertrack::scenario::Scenario::paper());
    model.load_shipped("gritsbot").expect("shipped preset");
    model.edit(|q| {
        if let Some(d) = &mut q.digital {
            d.sample_period = 0.0;
            d.delay = 2.5;
            d.trigger = Trigger::Event {
                sigma: 0.1,
                epsilon: 0.001,
                min_interval: 0.0,
            };
        }
    });
    let before = model.problem().digital;
    assert_eq!(before.map(|d| (d.sample_period, d.delay)), Some((0.0, 2.5)));
    let mut h = crate::common::kittest::panels_harness(model, 1280.0, 1600.0);
    h.run_steps(3);
    assert_eq!(h.state().problem().digital, before);
    assert!(h.query_by_label_contains("Ts: none").is_some());
}
