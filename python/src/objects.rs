//! The Python classes (`Scenario`, `Run`, `Atlas`, `MonteCarlo`) and the
//! module's functions.

use std::path::PathBuf;
use std::sync::Arc;

use intertrack_core::atlas::{self, table, Axis, Cell, Shard, Sweep};
use intertrack_core::jobs::Progress;
use intertrack_core::montecarlo::{self, Config};
use intertrack_core::output::{self, CSV_HEADER};
use intertrack_core::scenario::{self, Template, PAPER_TOML, SHIPPED};
use intertrack_core::sim::{self, Mode, Sample, SampleSink, TheoremCheck};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::{PyImportError, PyKeyError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};

use crate::convert::{float_text, json_to_py, set_arg, toml_to_py};
use crate::errors::{chain, scenario_error, simulation_error};
use crate::work::{run_interruptible, Tracked};

/// A scenario: a validated experiment (problem and run settings), immutable.
///
/// Kept as the text it came from, where it came from, and the `--set`
/// overrides applied to it, so that it rebuilds (and pickles) exactly.
#[pyclass(frozen, module = "intertrack", eq)]
pub struct Scenario {
    text: String,
    origin: String,
    sets: Vec<String>,
    inner: scenario::Scenario,
}

impl PartialEq for Scenario {
    fn eq(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

impl Scenario {
    fn build(py: Python<'_>, text: &str, origin: &str, sets: Vec<String>) -> PyResult<Scenario> {
        let inner = scenario::Scenario::from_toml_str(text, origin, &sets)
            .map_err(|e| scenario_error(py, chain(&e)))?;
        Ok(Scenario {
            text: text.to_string(),
            origin: origin.to_string(),
            sets,
            inner,
        })
    }

    fn with_sets(&self, py: Python<'_>, more: Vec<String>) -> PyResult<Scenario> {
        if more.is_empty() {
            return Scenario::build(py, &self.text, &self.origin, self.sets.clone());
        }
        let mut sets = self.sets.clone();
        sets.extend(more);
        Scenario::build(py, &self.text, &self.origin, sets)
    }

    fn template(&self, py: Python<'_>) -> PyResult<Template> {
        Template::parse(&self.text, &self.origin, &self.sets)
            .map_err(|e| scenario_error(py, chain(&e)))
    }

    /// The scenario's TOML as a table (what `get` reads).
    fn table(&self) -> toml::Table {
        toml::from_str(&self.inner.to_toml()).unwrap_or_default()
    }
}

/// Flattens a TOML table to dotted keys.
fn flatten(table: &toml::Table) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    for (k, v) in table {
        match v {
            toml::Value::Table(inner) => {
                for (f, w) in inner {
                    out.push((format!("{k}.{f}"), w.clone()));
                }
            }
            other => out.push((k.clone(), other.clone())),
        }
    }
    out
}

#[pymethods]
impl Scenario {
    /// The paper's example (the built-in `paper.toml`; θ(0) = 0).
    #[staticmethod]
    fn paper(py: Python<'_>) -> PyResult<Scenario> {
        Scenario::build(py, PAPER_TOML, "<built-in paper.toml>", Vec::new())
    }

    /// Loads a scenario file (TOML); a bad file raises ScenarioError.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Scenario> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            scenario_error(
                py,
                format!("cannot read scenario file {}: {e}", path.display()),
            )
        })?;
        Scenario::build(py, &text, &path.display().to_string(), Vec::new())
    }

    /// Parses scenario text (TOML); messages name it `<string>`.
    #[staticmethod]
    fn from_toml(py: Python<'_>, text: &str) -> PyResult<Scenario> {
        Scenario::build(py, text, "<string>", Vec::new())
    }

    /// One of the scenarios shipped in `assets/scenarios` (built in), by
    /// name: see `intertrack.shipped_scenarios()`.
    #[staticmethod]
    fn shipped(py: Python<'_>, name: &str) -> PyResult<Scenario> {
        let Some((_, text)) = SHIPPED.iter().find(|(n, _)| *n == name) else {
            let known: Vec<&str> = SHIPPED.iter().map(|(n, _)| *n).collect();
            return Err(scenario_error(
                py,
                format!(
                    "no shipped scenario is called `{name}`; shipped: {}",
                    known.join(", ")
                ),
            ));
        };
        Scenario::build(py, text, &format!("<built-in {name}.toml>"), Vec::new())
    }

    /// A new Scenario with overrides, validated at once by the CLI's rules:
    /// `sc.set(rho=12, theta0=2)` or `sc.set({"digital.sample_period": 0.033})`.
    /// Keys are the CLI's `--set` keys (short or dotted); values numbers,
    /// strings, booleans or lists. A bad key or value raises ScenarioError.
    #[pyo3(signature = (overrides=None, /, **kv))]
    fn set(
        &self,
        py: Python<'_>,
        overrides: Option<&Bound<'_, PyDict>>,
        kv: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Scenario> {
        let mut sets = Vec::new();
        for dict in overrides.into_iter().chain(kv) {
            for (k, v) in dict.iter() {
                let key: String = k.extract().map_err(|_| {
                    scenario_error(py, format!("--set {k}: a key must be a string"))
                })?;
                sets.push(set_arg(&key, &v)?);
            }
        }
        self.with_sets(py, sets)
    }

    /// The value of a key (short or dotted, as for `set`); None when the
    /// scenario has no such value (an absent optional section).
    fn get<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let Some(dotted) = scenario::resolve_key(key) else {
            return Err(scenario_error(py, scenario::keys::unknown_key(key)));
        };
        let table = self.table();
        let value = match dotted.split_once('.') {
            Some((section, field)) => table.get(section).and_then(|s| s.get(field)),
            None => table.get(dotted),
        };
        match value {
            Some(v) => toml_to_py(py, v),
            None => Ok(py.None().into_bound(py)),
        }
    }

    /// The scenario as TOML (the format of the files).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// Writes the TOML to `path` atomically (a temporary file, then a
    /// rename), like the CLI; an OS failure raises OSError.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        output::write_atomic(&path, self.inner.to_toml().as_bytes())
            .map_err(|e| PyOSError::new_err(chain(&e)))
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Lists what differs from the paper's example.
    fn __repr__(&self) -> String {
        let paper = scenario::Scenario::paper();
        let base: toml::Table = toml::from_str(&paper.to_toml()).unwrap_or_default();
        let base = flatten(&base);
        let mine = flatten(&self.table());
        let mut diffs = Vec::new();
        for (k, v) in &mine {
            if k == "name" || k == "description" {
                continue;
            }
            if base.iter().find(|(b, _)| b == k).map(|(_, w)| w) != Some(v) {
                diffs.push(format!("{k}={v}"));
            }
        }
        for (k, _) in &base {
            if !mine.iter().any(|(m, _)| m == k) {
                diffs.push(format!("{k} unset"));
            }
        }
        let what = if diffs.is_empty() {
            "the paper's example".to_string()
        } else {
            format!("paper's example but {}", diffs.join(", "))
        };
        format!("<Scenario {:?}: {what}>", self.inner.name)
    }

    /// Pickles as the text, origin and overrides (rebuilt and validated).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.get();
        let restore = slf.get_type().getattr("_restore")?;
        let args = (me.text.clone(), me.origin.clone(), me.sets.clone());
        PyTuple::new(py, [restore, args.into_pyobject(py)?.into_any()])
    }

    /// Rebuilds a pickled Scenario.
    #[staticmethod]
    fn _restore(py: Python<'_>, text: &str, origin: &str, sets: Vec<String>) -> PyResult<Scenario> {
        Scenario::build(py, text, origin, sets)
    }
}

/// The names of the shipped scenarios (for `Scenario.shipped`).
#[pyfunction]
pub fn shipped_scenarios() -> Vec<&'static str> {
    SHIPPED.iter().map(|(n, _)| *n).collect()
}

/// The samples of a run, column by column, as the CSV's numbers (a
/// negative zero becomes 0, as the CSV prints it).
struct Columns {
    values: Vec<Vec<f64>>,
    mode: Vec<u8>,
}

impl SampleSink for Columns {
    fn accept(&mut self, s: &Sample) {
        for (column, v) in self.values.iter_mut().zip(output::row_values(s)) {
            column.push(v + 0.0);
        }
        self.mode.push(s.mode.index() as u8);
    }
    fn reserve(&mut self, count: usize) {
        for c in &mut self.values {
            c.reserve(count);
        }
        self.mode.reserve(count);
    }
}

/// A read-only numpy array (the objects are immutable).
fn frozen<'py>(a: Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    a.getattr("flags")?.setattr("writeable", false)?;
    Ok(a)
}

/// The mode names in index order.
fn mode_names() -> Vec<&'static str> {
    let mut names = vec![""; Mode::ALL.len()];
    for m in Mode::ALL {
        names[m.index()] = m.as_str();
    }
    names
}

/// A simulated run: the CSV's columns as numpy arrays, and the JSON
/// summary's sections as dicts.
#[pyclass(frozen, module = "intertrack")]
pub struct Run {
    columns: Vec<(String, Py<PyAny>)>,
    len: usize,
    summary: serde_json::Value,
}

impl Run {
    fn section<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.summary[name])
    }
    fn frame_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in &self.columns {
            d.set_item(k, v.bind(py))?;
        }
        Ok(d)
    }
}

/// Imports `module` for `what`, or a one-line ImportError naming the package.
fn import_for<'py>(py: Python<'py>, module: &str, what: &str) -> PyResult<Bound<'py, PyModule>> {
    py.import(module).map_err(|_| {
        PyImportError::new_err(format!(
            "{what} needs {module}, which is not installed: pip install {module}"
        ))
    })
}

#[pymethods]
impl Run {
    /// The CSV header's names, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.columns.iter().map(|(k, _)| k.clone()).collect()
    }

    /// A column: a float64 array equal bit for bit to the CSV's numbers
    /// (`mode`: an array of strings).
    fn __getitem__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        self.columns
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.clone_ref(py))
            .ok_or_else(|| {
                PyKeyError::new_err(format!(
                    "{name:?}: no such column; the columns are {}",
                    CSV_HEADER
                ))
            })
    }

    /// The number of samples.
    fn __len__(&self) -> usize {
        self.len
    }

    /// The `metrics` section of `simulate --json`.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.section(py, "metrics")
    }

    /// The `theorem` section of `simulate --json`.
    #[getter]
    fn theorem<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.section(py, "theorem")
    }

    /// The `solver` section of `simulate --json`.
    #[getter]
    fn solver<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.section(py, "solver")
    }

    /// The `contraction` section of `simulate --json`.
    #[getter]
    fn contraction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.section(py, "contraction")
    }

    /// The columns as a pandas DataFrame (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = import_for(py, "pandas", "Run.to_pandas()")?;
        pd.getattr("DataFrame")?.call1((self.frame_dict(py)?,))
    }

    /// The columns as a polars DataFrame (needs polars).
    fn to_polars<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pl = import_for(py, "polars", "Run.to_polars()")?;
        pl.getattr("DataFrame")?.call1((self.frame_dict(py)?,))
    }

    fn __repr__(&self) -> String {
        format!(
            "<Run: {} samples × {} columns>",
            self.len,
            self.columns.len()
        )
    }
}

/// `--set` arguments for the optional `t_end` and `sample_dt`.
fn horizon_sets(t_end: Option<f64>, sample_dt: Option<f64>) -> Vec<String> {
    let mut sets = Vec::new();
    if let Some(t) = t_end {
        sets.push(format!("t_end={}", float_text(t)));
    }
    if let Some(dt) = sample_dt {
        sets.push(format!("sample_dt={}", float_text(dt)));
    }
    sets
}

/// Simulates a scenario (optionally with another horizon or sample step):
/// the arrays `intertrack simulate --out` writes and the sections of
/// `--json`. Runs with the GIL released; a run that fails raises
/// SimulationError. Ctrl-C raises KeyboardInterrupt at once (the core has
/// no cancellation hook for one run: it finishes in the background and
/// its result is dropped).
#[pyfunction]
#[pyo3(signature = (scenario, *, t_end=None, sample_dt=None))]
pub fn simulate(
    py: Python<'_>,
    scenario: &Scenario,
    t_end: Option<f64>,
    sample_dt: Option<f64>,
) -> PyResult<Run> {
    let sc = scenario
        .with_sets(py, horizon_sets(t_end, sample_dt))?
        .inner;
    let name = sc.name.clone();
    let t_end_used = sc.options.t_end;
    let result = run_interruptible(py, None, move || {
        let mut columns = Columns {
            values: vec![Vec::new(); 13],
            mode: Vec::new(),
        };
        sim::simulate_into(&sc.problem, &sc.options, &mut columns).map(|run| (run, columns))
    })?;
    let (run, columns) =
        result.map_err(|e| simulation_error(py, format!("scenario {name}: {}", chain(&e))))?;
    let len = columns.mode.len();
    let names: Vec<&str> = CSV_HEADER.split(',').collect();
    let mut out = Vec::with_capacity(names.len());
    for (k, values) in columns.values.into_iter().enumerate() {
        let a = frozen(values.into_pyarray(py).into_any())?;
        out.push((names[k].to_string(), a.unbind()));
    }
    let codes = columns.mode.into_pyarray(py);
    let np = py.import("numpy")?;
    let mode = np
        .getattr("asarray")?
        .call1((PyList::new(py, mode_names())?,))?
        .call_method1("take", (codes,))?;
    out.push(("mode".to_string(), frozen(mode)?.unbind()));
    Ok(Run {
        columns: out,
        len,
        summary: output::summary_json(&run, t_end_used),
    })
}

/// The `theorem` section of `simulate --json`, without simulating.
#[pyfunction]
pub fn theorem<'py>(py: Python<'py>, scenario: &Scenario) -> PyResult<Bound<'py, PyAny>> {
    json_to_py(
        py,
        &output::theorem_json(&TheoremCheck::evaluate(&scenario.inner.problem)),
    )
}

/// An axis as given: `KEY=LO:HI:N` or `(key, lo, hi, n)`.
#[derive(FromPyObject)]
pub enum AxisArg {
    /// `KEY=LO:HI:N`, as the CLI's `--x`.
    Text(String),
    /// `(key, lo, hi, n)`.
    Tuple((String, f64, f64, i64)),
}

/// The default x axis of `sweep`.
const DEFAULT_X: &str = "period=0.02:0.5:64";

/// Parses an axis by the CLI's rules.
fn axis(py: Python<'_>, flag: &str, spec: &AxisArg, log: bool) -> PyResult<Axis> {
    let text = match spec {
        AxisArg::Text(s) => s.clone(),
        AxisArg::Tuple((key, lo, hi, n)) => {
            format!("{key}={}:{}:{n}", float_text(*lo), float_text(*hi))
        }
    };
    Axis::parse(flag, &text, log).map_err(|e| scenario_error(py, chain(&e)))
}

/// The worker count: `None` → every core; 0 or less is refused as the CLI
/// refuses `--threads 0`.
fn thread_count(py: Python<'_>, threads: Option<i64>) -> PyResult<usize> {
    match threads {
        None => Ok(0),
        Some(n) if n >= 1 => usize::try_from(n)
            .map_err(|_| scenario_error(py, format!("threads={n}: too many worker threads"))),
        Some(n) => Err(scenario_error(
            py,
            format!("threads={n}: must be ≥ 1 (leave it out, or None, for one per core)"),
        )),
    }
}

/// A parameter atlas: one row per cell of a sweep (or of one shard).
#[pyclass(frozen, module = "intertrack")]
pub struct Atlas {
    sweep: Arc<Sweep>,
    /// The cells `first..first + cells.len()`.
    cells: Vec<Cell>,
    first: usize,
    shard: Option<Shard>,
}

/// The metric columns, as the CSV names them (after `status`).
fn metric_names() -> Vec<&'static str> {
    table::METRIC_COLUMNS.split(',').skip(1).collect()
}

/// The CSV's numbers of a cell's row, after `status` (NaN: an empty field).
fn cell_values(cell: &Cell) -> [f64; 17] {
    let opt = |v: Option<f64>| v.map_or(f64::NAN, |v| v + 0.0);
    let mut row = [f64::NAN; 17];
    if let Some(s) = &cell.summary {
        row[..10].copy_from_slice(&[
            opt(s.first_entry_time),
            opt(s.settling_time),
            s.active_fraction + 0.0,
            s.effort_l2 + 0.0,
            s.effort_l1 + 0.0,
            s.peak_v + 0.0,
            s.peak_omega + 0.0,
            s.switches as f64,
            s.time_sliding + 0.0,
            opt(s.worst_ratio),
        ]);
    }
    if let Some([printed, proof]) = cell.holds {
        row[10] = f64::from(u8::from(printed));
        row[11] = f64::from(u8::from(proof));
    }
    if let Some(s) = &cell.summary {
        row[12..].copy_from_slice(&[
            opt(s.updates.map(|n| n as f64)),
            opt(s.update_rate),
            s.iae + 0.0,
            s.ise + 0.0,
            s.final_error + 0.0,
        ]);
    }
    row
}

impl Atlas {
    fn shape(&self) -> (usize, usize) {
        (self.sweep.ny(), self.sweep.nx())
    }

    /// A grid over every cell (cells outside a shard: `missing`).
    fn grid<T: Clone>(&self, missing: T, f: impl Fn(&Cell) -> T) -> Vec<T> {
        let mut out = vec![missing; self.sweep.cell_count()];
        for (k, cell) in self.cells.iter().enumerate() {
            out[self.first + k] = f(cell);
        }
        out
    }

    fn array<'py>(&self, py: Python<'py>, values: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
        let (ny, nx) = self.shape();
        if self.sweep.y.is_none() {
            return frozen(values.into_pyarray(py).into_any());
        }
        let a = Array2::from_shape_vec((ny, nx), values)
            .map_err(|e| simulation_error(py, format!("internal error: {e}")))?;
        let a: Bound<'py, PyArray2<f64>> = a.into_pyarray(py);
        frozen(a.into_any())
    }

    fn csv_bytes(&self) -> Vec<u8> {
        match self.shard {
            Some(s) => table::part(&self.sweep, s, &self.cells),
            None => table::csv(&self.sweep, &self.cells),
        }
    }
}

#[pymethods]
impl Atlas {
    /// The x axis's values.
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        frozen(self.sweep.x.values().into_pyarray(py).into_any())
    }

    /// The y axis's values (None for a one-axis sweep).
    #[getter]
    fn y<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.sweep
            .y
            .as_ref()
            .map(|y| frozen(y.values().into_pyarray(py).into_any()))
            .transpose()
    }

    /// The x axis's key, as typed.
    #[getter]
    fn x_key(&self) -> String {
        self.sweep.x.key.clone()
    }

    /// The y axis's key (None for a one-axis sweep).
    #[getter]
    fn y_key(&self) -> Option<String> {
        self.sweep.y.as_ref().map(|y| y.key.clone())
    }

    /// The metric names (the CSV's columns after `status`).
    #[getter]
    fn metrics(&self) -> Vec<&'static str> {
        metric_names()
    }

    /// `(i, n)` for a shard, else None.
    #[getter]
    fn shard(&self) -> Option<(usize, usize)> {
        self.shard.map(|s| (s.index, s.count))
    }

    /// The status of each cell, shape (len(y), len(x)) (one axis: (len(x),));
    /// `""` outside a shard.
    #[getter]
    fn status<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let names = self.grid("", |c| c.status.as_str());
        let np = py.import("numpy")?;
        let a = np.getattr("asarray")?.call1((PyList::new(py, names)?,))?;
        let a = match self.sweep.y {
            Some(_) => a.call_method1("reshape", self.shape())?,
            None => a,
        };
        frozen(a)
    }

    /// A metric over the plane: float64, shape (len(y), len(x)) (one axis:
    /// (len(x),)), NaN where the CSV's field is empty (and outside a shard);
    /// `holds_*` are 1.0 or 0.0.
    fn __getitem__<'py>(&self, py: Python<'py>, metric: &str) -> PyResult<Bound<'py, PyAny>> {
        let Some(k) = metric_names().iter().position(|m| *m == metric) else {
            return Err(PyKeyError::new_err(format!(
                "{metric:?}: no such metric; the metrics are {}",
                metric_names().join(", ")
            )));
        };
        let values = self.grid(f64::NAN, |c| cell_values(c)[k]);
        self.array(py, values)
    }

    /// Exactly the bytes `intertrack sweep --out` writes (with `--shard`:
    /// the part).
    fn to_csv<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.csv_bytes())
    }

    /// The (3.3) boundary as the heatmap draws it: a list of (k, 2) arrays
    /// of (x, y) points; reading "proof" (min) or "printed" (max).
    #[pyo3(signature = (reading="proof"))]
    fn boundary<'py>(&self, py: Python<'py>, reading: &str) -> PyResult<Bound<'py, PyList>> {
        let sweep = self.sweep.clone();
        let b = py.detach(move || atlas::boundary(&sweep, atlas::BOUNDARY_RESOLUTION));
        let curves = match reading {
            "proof" => b.proof,
            "printed" => b.printed,
            other => {
                return Err(PyValueError::new_err(format!(
                    "boundary({other:?}): the reading is \"proof\" or \"printed\""
                )))
            }
        };
        let list = PyList::empty(py);
        for line in curves.lines {
            let n = line.len();
            let flat: Vec<f64> = line.into_iter().flatten().collect();
            let a = Array2::from_shape_vec((n, 2), flat)
                .map_err(|e| simulation_error(py, format!("internal error: {e}")))?;
            list.append(a.into_pyarray(py))?;
        }
        Ok(list)
    }

    /// An `xarray.Dataset`: dims (y_key, x_key), one variable per metric and
    /// `status`, the base scenario's TOML in `attrs["scenario"]` (needs xarray).
    fn to_xarray<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let xr = import_for(py, "xarray", "Atlas.to_xarray()")?;
        let dims: Vec<String> = match &self.sweep.y {
            Some(y) => vec![y.key.clone(), self.sweep.x.key.clone()],
            None => vec![self.sweep.x.key.clone()],
        };
        let dims = PyTuple::new(py, dims)?;
        let vars = PyDict::new(py);
        for m in metric_names() {
            vars.set_item(m, (dims.clone(), self.__getitem__(py, m)?))?;
        }
        vars.set_item("status", (dims.clone(), self.status(py)?))?;
        let coords = PyDict::new(py);
        coords.set_item(&self.sweep.x.key, self.x(py)?)?;
        if let (Some(y), Some(values)) = (&self.sweep.y, self.y(py)?) {
            coords.set_item(&y.key, values)?;
        }
        let attrs = PyDict::new(py);
        attrs.set_item("scenario", self.sweep.base().to_toml())?;
        attrs.set_item("x_axis", self.sweep.x.spec())?;
        if let Some(y) = &self.sweep.y {
            attrs.set_item("y_axis", y.spec())?;
        }
        let kwargs = PyDict::new(py);
        kwargs.set_item("coords", coords)?;
        kwargs.set_item("attrs", attrs)?;
        xr.getattr("Dataset")?.call((vars,), Some(&kwargs))
    }

    fn __repr__(&self) -> String {
        let axes = match &self.sweep.y {
            Some(y) => format!("{} × {}", self.sweep.x.spec(), y.spec()),
            None => self.sweep.x.spec(),
        };
        let shard = self.shard.map_or(String::new(), |s| {
            format!(", shard {}/{}", s.index, s.count)
        });
        format!("<Atlas {axes}: {} cells{shard}>", self.cells.len())
    }
}

/// Sweeps one or two parameters (one simulation per cell on every core):
/// axes `KEY=LO:HI:N` or `(key, lo, hi, n)`, `shard=(i, n)` as `--shard
/// I/N`. The GIL is released; Ctrl-C cancels it (KeyboardInterrupt).
#[pyfunction]
#[pyo3(
    signature = (scenario, x=AxisArg::Text(DEFAULT_X.to_string()), y=None, *, log_x=false, log_y=false, threads=None, shard=None, progress=false),
    text_signature = "(scenario, x='period=0.02:0.5:64', y=None, *, log_x=False, log_y=False, threads=None, shard=None, progress=False)"
)]
#[allow(clippy::too_many_arguments)]
pub fn sweep(
    py: Python<'_>,
    scenario: &Scenario,
    x: AxisArg,
    y: Option<AxisArg>,
    log_x: bool,
    log_y: bool,
    threads: Option<i64>,
    shard: Option<(i64, i64)>,
    progress: bool,
) -> PyResult<Atlas> {
    let x = axis(py, "--x", &x, log_x)?;
    let y = match &y {
        Some(y) => Some(axis(py, "--y", y, log_y)?),
        None if log_y => return Err(scenario_error(py, "--log-y: there is no --y axis")),
        None => None,
    };
    let shard = shard
        .map(|(i, n)| Shard::parse(&format!("{i}/{n}")))
        .transpose()
        .map_err(|e| scenario_error(py, chain(&e)))?;
    let threads = thread_count(py, threads)?;
    let sweep =
        Sweep::new(scenario.template(py)?, x, y).map_err(|e| scenario_error(py, chain(&e)))?;
    if let Some(s) = shard {
        if s.count > sweep.cell_count() {
            return Err(scenario_error(
                py,
                format!(
                    "--shard {}/{}: more shards than the {} cells",
                    s.index,
                    s.count,
                    sweep.cell_count()
                ),
            ));
        }
    }
    let range = shard.map_or(0..sweep.cell_count(), |s| s.range(sweep.cell_count()));
    let indices: Vec<usize> = range.clone().collect();
    let sweep = Arc::new(sweep);
    let token = Arc::new(Progress::new());
    let tracked = Tracked {
        progress: token.clone(),
        total: indices.len(),
        bar: progress.then_some("sweeping"),
    };
    let work = sweep.clone();
    let cells = run_interruptible(py, Some(tracked), move || {
        atlas::run_cells(&work, &indices, threads, &token)
    })?;
    let cells = match cells {
        Ok(Some(cells)) => cells,
        Ok(None) => return Err(simulation_error(py, "the sweep was cancelled")),
        Err(e) => return Err(simulation_error(py, chain(&e))),
    };
    Ok(Atlas {
        sweep,
        cells,
        first: range.start,
        shard,
    })
}

/// Merges shard parts (any order) into the unsharded Atlas, exactly as
/// `intertrack sweep merge` does. A part is an Atlas from `sweep(...,
/// shard=...)`, the bytes of a part, or a path to a part file. Missing,
/// repeated or foreign parts raise ScenarioError.
#[pyfunction]
pub fn merge(py: Python<'_>, parts: &Bound<'_, PyAny>) -> PyResult<Atlas> {
    let mut named = Vec::new();
    for (k, part) in parts.try_iter()?.enumerate() {
        let part = part?;
        if let Ok(a) = part.cast::<Atlas>() {
            let a = a.get();
            let name = a.shard.map_or(format!("<atlas {}>", k + 1), |s| {
                format!("<atlas shard {}/{}>", s.index, s.count)
            });
            named.push((name, a.csv_bytes()));
        } else if let Ok(b) = part.cast::<PyBytes>() {
            named.push((format!("<part {}>", k + 1), b.as_bytes().to_vec()));
        } else if let Ok(path) = part.extract::<PathBuf>() {
            let bytes = std::fs::read(&path).map_err(|e| {
                scenario_error(py, format!("cannot read part {}: {e}", path.display()))
            })?;
            named.push((path.display().to_string(), bytes));
        } else {
            return Err(scenario_error(
                py,
                format!("merge: part {} is not an Atlas, bytes or a path", k + 1),
            ));
        }
    }
    let merged = run_interruptible(py, None, move || table::merge(&named))?
        .map_err(|e| scenario_error(py, chain(&e)))?;
    Ok(Atlas {
        sweep: Arc::new(merged.sweep),
        cells: merged.cells,
        first: 0,
        shard: None,
    })
}

/// A Monte Carlo study: percentile bands of |ẽ| over the runs.
#[pyclass(frozen, module = "intertrack")]
pub struct MonteCarlo {
    columns: Vec<(&'static str, Py<PyAny>)>,
    csv: Vec<u8>,
    summary: serde_json::Value,
}

#[pymethods]
impl MonteCarlo {
    /// The sample times.
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyAny> {
        self.columns[0].1.clone_ref(py)
    }

    /// The CSV's columns: t, err_p5, err_p50, err_p95, err_max, inside_fraction.
    #[getter]
    fn columns(&self) -> Vec<&'static str> {
        self.columns.iter().map(|(k, _)| *k).collect()
    }

    /// A band (`err_p5`, `err_p50`, `err_p95`, `err_max`, `inside_fraction`,
    /// or `t`): float64, equal to the CSV's numbers.
    fn __getitem__(&self, py: Python<'_>, name: &str) -> PyResult<Py<PyAny>> {
        self.columns
            .iter()
            .find(|(k, _)| *k == name)
            .map(|(_, v)| v.clone_ref(py))
            .ok_or_else(|| {
                PyKeyError::new_err(format!(
                    "{name:?}: no such column; the columns are {}",
                    montecarlo::table::MONTECARLO_HEADER
                ))
            })
    }

    /// The summary, as `intertrack montecarlo --json` writes it.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.summary)
    }

    /// Exactly the bytes `intertrack montecarlo --out` writes.
    fn to_csv<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.csv)
    }

    fn __repr__(&self) -> String {
        format!(
            "<MonteCarlo: {} runs, {} samples>",
            self.summary["runs"],
            self.csv.iter().filter(|b| **b == b'\n').count() - 1
        )
    }
}

/// Runs a digital controller `runs` times over its measurement noise (run i
/// uses seed `seed + i`) as `intertrack montecarlo` does. The GIL is
/// released; Ctrl-C cancels it (KeyboardInterrupt).
#[pyfunction(name = "montecarlo")]
#[pyo3(signature = (scenario, runs=1000, seed=1, *, threads=None, progress=false))]
pub fn run_montecarlo(
    py: Python<'_>,
    scenario: &Scenario,
    runs: i64,
    seed: i64,
    threads: Option<i64>,
    progress: bool,
) -> PyResult<MonteCarlo> {
    let Ok(runs) = usize::try_from(runs) else {
        return Err(scenario_error(py, format!("runs={runs}: must be ≥ 1")));
    };
    if runs == 0 {
        return Err(scenario_error(
            py,
            chain(&montecarlo::MonteCarloError::NoRuns),
        ));
    }
    let Ok(seed) = u64::try_from(seed) else {
        return Err(scenario_error(py, format!("seed={seed}: must be ≥ 0")));
    };
    let threads = thread_count(py, threads)?;
    let sc = scenario.inner.clone();
    if sc.problem.digital.is_none() {
        return Err(scenario_error(
            py,
            chain(&montecarlo::MonteCarloError::NotDigital),
        ));
    }
    let config = Config {
        runs,
        base_seed: seed,
        threads,
    };
    montecarlo::check(&sc.problem, &sc.options, &config)
        .map_err(|e| scenario_error(py, chain(&e)))?;
    let token = Arc::new(Progress::new());
    let tracked = Tracked {
        progress: token.clone(),
        total: runs,
        bar: progress.then_some("Monte Carlo"),
    };
    let result = run_interruptible(py, Some(tracked), move || {
        montecarlo::run(&sc.problem, &sc.options, &config, &token)
    })?;
    let mc = match result {
        Ok(Some(mc)) => mc,
        Ok(None) => return Err(simulation_error(py, "the study was cancelled")),
        Err(e) => return Err(simulation_error(py, chain(&e))),
    };
    let csv = montecarlo::table::bands_csv(&mc.bands);
    let summary = montecarlo::table::summary_json(&mc);
    let b = mc.bands;
    let mut columns = Vec::new();
    for (name, values) in [
        ("t", b.t),
        ("err_p5", b.p5),
        ("err_p50", b.p50),
        ("err_p95", b.p95),
        ("err_max", b.max),
        ("inside_fraction", b.inside_fraction),
    ] {
        let values: Vec<f64> = values.into_iter().map(|v| v + 0.0).collect();
        columns.push((name, frozen(values.into_pyarray(py).into_any())?.unbind()));
    }
    Ok(MonteCarlo {
        columns,
        csv,
        summary,
    })
}

/// For the tests only: panics on this thread (`"here"`: pyo3 raises its
/// PanicException) or on a worker of a long call (`"worker"`: raises
/// SimulationError, as any panic in the work does).
#[pyfunction]
#[pyo3(signature = (place="worker"))]
pub fn _panic_for_tests(py: Python<'_>, place: &str) -> PyResult<()> {
    match place {
        "here" => panic!("a test panic on the calling thread"),
        _ => run_interruptible(py, None, || -> () { panic!("a test panic in a worker") }),
    }
}

/// For the benchmarks only: the seconds each of `repeats` runs of the core's
/// own `simulate` (samples kept in Rust, no arrays) takes, with the GIL
/// released: the Rust side of `python/bench/bench.py`'s comparison.
#[pyfunction]
pub fn _simulate_native_seconds(
    py: Python<'_>,
    scenario: &Scenario,
    repeats: usize,
) -> PyResult<Vec<f64>> {
    let sc = scenario.inner.clone();
    py.detach(move || {
        let mut times = Vec::with_capacity(repeats);
        for _ in 0..repeats {
            let start = std::time::Instant::now();
            let run = sim::simulate(&sc.problem, &sc.options);
            times.push(start.elapsed().as_secs_f64());
            if let Err(e) = run {
                return Err(e.to_string());
            }
        }
        Ok(times)
    })
    .map_err(|e| simulation_error(py, e))
}
