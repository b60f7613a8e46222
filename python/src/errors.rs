//! The exceptions: `IntertrackError(Exception)`, `ScenarioError(IntertrackError,
//! ValueError)` and `SimulationError(IntertrackError, RuntimeError)`.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

create_exception!(
    intertrack,
    IntertrackError,
    PyException,
    "The base of every error intertrack raises."
);

static SCENARIO_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();
static SIMULATION_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// A subclass of `IntertrackError` and of `also` (two bases, which
/// `create_exception!` cannot express): made with `type(name, bases, ns)`.
fn subclass<'py>(
    py: Python<'py>,
    cell: &'static PyOnceLock<Py<PyType>>,
    name: &str,
    also: Bound<'py, PyType>,
    doc: &str,
) -> PyResult<Bound<'py, PyType>> {
    let ty = cell.get_or_try_init(py, || -> PyResult<Py<PyType>> {
        let bases = PyTuple::new(py, [py.get_type::<IntertrackError>(), also])?;
        let ns = PyDict::new(py);
        ns.set_item("__module__", "intertrack")?;
        ns.set_item("__doc__", doc)?;
        let ty = py
            .import("builtins")?
            .getattr("type")?
            .call1((name, bases, ns))?
            .cast_into::<PyType>()?;
        Ok(ty.unbind())
    })?;
    Ok(ty.bind(py).clone())
}

/// The type `ScenarioError`.
pub fn scenario_error_type(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
    subclass(
        py,
        &SCENARIO_ERROR,
        "ScenarioError",
        py.get_type::<PyValueError>(),
        "A bad scenario file, key, value, axis, shard or part: the CLI's one-line message (key, value, rule).",
    )
}

/// The type `SimulationError`.
pub fn simulation_error_type(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
    subclass(
        py,
        &SIMULATION_ERROR,
        "SimulationError",
        py.get_type::<PyRuntimeError>(),
        "A run that could not finish through no fault of the input (or an internal error).",
    )
}

/// A `ScenarioError` with `message`.
pub fn scenario_error(py: Python<'_>, message: impl std::fmt::Display) -> PyErr {
    match scenario_error_type(py) {
        Ok(ty) => PyErr::from_type(ty, message.to_string()),
        Err(e) => e,
    }
}

/// A `SimulationError` with `message`.
pub fn simulation_error(py: Python<'_>, message: impl std::fmt::Display) -> PyErr {
    match simulation_error_type(py) {
        Ok(ty) => PyErr::from_type(ty, message.to_string()),
        Err(e) => e,
    }
}

/// An error and its sources, `a: b: c`, as the CLI prints it (`{:#}`).
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut source = e.source();
    while let Some(inner) = source {
        s.push_str(": ");
        s.push_str(&inner.to_string());
        source = inner.source();
    }
    s
}
