//! `intertrack._core`: the Python extension of intertrack's exact simulator.
//!
//! Every computation is the core crate's own ([`intertrack_core`]): the
//! arrays, CSV bytes and JSON sections are those the CLI writes. Long calls
//! run on a worker thread with the GIL released; the calling thread polls
//! for Ctrl-C every [`POLL`] and cancels the work ([`work::run_interruptible`]).

mod convert;
mod errors;
mod objects;
mod work;

use pyo3::prelude::*;

pub use errors::IntertrackError;

/// How often a long call looks for Ctrl-C (and updates its progress bar).
pub(crate) const POLL: std::time::Duration = std::time::Duration::from_millis(20);

/// The module `intertrack._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("IntertrackError", py.get_type::<IntertrackError>())?;
    m.add("ScenarioError", errors::scenario_error_type(py)?)?;
    m.add("SimulationError", errors::simulation_error_type(py)?)?;
    m.add_class::<objects::Scenario>()?;
    m.add_class::<objects::Run>()?;
    m.add_class::<objects::Atlas>()?;
    m.add_class::<objects::MonteCarlo>()?;
    m.add_function(wrap_pyfunction!(objects::shipped_scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(objects::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(objects::theorem, m)?)?;
    m.add_function(wrap_pyfunction!(objects::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(objects::merge, m)?)?;
    m.add_function(wrap_pyfunction!(objects::run_montecarlo, m)?)?;
    m.add_function(wrap_pyfunction!(objects::_panic_for_tests, m)?)?;
    m.add_function(wrap_pyfunction!(objects::_simulate_native_seconds, m)?)?;
    Ok(())
}
