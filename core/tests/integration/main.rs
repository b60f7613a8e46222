//! The core's integration tests, one test binary (`cargo test -p
//! intertrack-core --test integration`): a change to the core relinks one
//! binary instead of eleven. They use only `intertrack_core` (no GPU,
//! window or binary), so `scripts/mutants.sh` runs them on the core alone.
//! Files of the repository (assets, the fuzz corpus) are found from
//! [`repo`].

mod accuracy;
mod closed_form;
mod digital_metrics;
mod disturbance_rate;
mod error_metrics;
mod event_location;
mod event_trigger;
mod fuzz_corpus;
mod impulsive;
mod inside_law;
mod limits;
mod montecarlo;
mod properties;
// The independent reference integrator; not every test uses every item.
#[allow(dead_code)]
mod reference;
mod reference_event;
mod reference_impulsive;
mod reference_selftest;
mod robot;
mod solver_stats;

/// The repository's root (the core crate lives in `core/`).
fn repo() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}
