//! `lwa4.Sweep`: a sweep of `lwa4-sim` (a base scenario and its axes) and the runs of any
//! of its indices, the unit every backend of `lwa4.sweep` executes.
//!
//! [`PySweep::run`] runs the given indices with the GIL released on rayon's pool and
//! returns their rows as columns (`index`, one per axis, one per metric, `error`). Every
//! row is a function of the sweep and its index ([`lwa4_sim::sweep`]), so columns computed
//! here, in another process or on another machine, in any batches and order, are the
//! same bits (the timing columns aside). A `Sweep` pickles as its self-contained JSON.

use std::path::PathBuf;

use lwa4_sim::sweep::{METRICS, Sweep, TIMING};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::conversion::{json_value, to_py};
use crate::error::{self, sim_err};
use crate::sim::PyScenario;

/// A sweep: a base scenario and its axes (grid values or random draws with a seed) over
/// any scenario field by its dotted path — the data ``lwa4 sweep FILE`` runs.
///
/// ``Sweep(spec)``: ``spec`` is the sweep's dict (its JSON form), or the path of a
/// ``.json``/``.toml`` sweep file. Run ``i`` is a function of the sweep and ``i`` alone.
///
/// >>> import lwa4
/// >>> s = lwa4.Sweep({"base": "free_motion", "axes": [
/// ...     {"path": "controller.gains.kn", "values": [50, 100]},
/// ...     {"path": "sim.duration", "values": [0.02]}]})
/// >>> len(s), s.columns
/// (2, ['controller.gains.kn', 'sim.duration'])
/// >>> s.run([1])["controller.gains.kn"]
/// [100]
#[pyclass(module = "lwa4", name = "Sweep", frozen)]
pub struct PySweep {
    inner: Sweep,
}

#[pymethods]
impl PySweep {
    /// The metric columns of every sweep table, in order.
    #[classattr]
    #[allow(non_snake_case)]
    fn METRICS() -> Vec<&'static str> {
        METRICS.iter().map(|(n, _)| *n).collect()
    }

    /// The metric columns that are wall-clock times (the only ones that differ between
    /// two executions of a sweep).
    #[classattr]
    #[allow(non_snake_case)]
    fn TIMING() -> Vec<&'static str> {
        TIMING.to_vec()
    }

    #[new]
    fn new(spec: &Bound<'_, PyAny>) -> PyResult<Self> {
        if let Ok(d) = spec.cast::<PyDict>() {
            let value = json_value(d.as_any(), "sweep", 0)?;
            return Ok(PySweep { inner: Sweep::from_value(value, None).map_err(sim_err)? });
        }
        if spec.cast::<PyString>().is_ok() || spec.extract::<PathBuf>().is_ok() {
            let path: PathBuf = spec.extract()?;
            let shown = path.display().to_string();
            let text = std::fs::read_to_string(&path).map_err(|e| error::io(&shown, &e))?;
            let dir = path.parent();
            let sweep = match path.extension().and_then(|e| e.to_str()) {
                Some("toml") => Sweep::from_toml(&text, dir),
                _ => Sweep::from_json(&text, dir),
            };
            return Ok(PySweep { inner: sweep.map_err(sim_err)? });
        }
        let kind = spec.get_type().name().map(|n| n.to_string()).unwrap_or_default();
        Err(error::input(format!("sweep: expected a dict or the path of a sweep file, got {kind}")))
    }

    /// The sweep of JSON text (``to_json()``'s, or a sweep file's).
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(PySweep { inner: Sweep::from_json(text, None).map_err(sim_err)? })
    }

    /// The sweep as self-contained JSON text: the base scenario inline, URDF paths absolute.
    fn to_json(&self) -> PyResult<String> {
        self.inner.to_json().map_err(sim_err)
    }

    /// The sweep's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.spec().name.clone()
    }

    /// The input columns: one per axis (its ``name``, or its path).
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.inner.columns()
    }

    /// Random draws per grid point (1 without a random axis).
    #[getter]
    fn samples(&self) -> usize {
        self.inner.samples()
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    /// The value of every axis in run ``index``.
    fn inputs<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.inputs(index).map_err(sim_err)?, "inputs")
    }

    /// The scenario of run ``index`` (``lwa4.run(sweep.scenario(i))`` is its run).
    fn scenario(&self, index: usize) -> PyResult<PyScenario> {
        Ok(PyScenario { inner: self.inner.scenario(index).map_err(sim_err)? })
    }

    /// Runs ``indices`` (default: every run) in parallel with the GIL released and returns
    /// their rows as a dict of lists: ``index``, one column per axis, one per metric
    /// (``Sweep.METRICS``; NaN where a run defines none or failed) and ``error`` (None, or
    /// why the run failed: failure is data). Rows are in the order of ``indices``.
    /// ``jobs``: worker threads (default: rayon's pool, every core; 1: this thread only).
    #[pyo3(signature = (indices=None, jobs=None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        indices: Option<Vec<usize>>,
        jobs: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let indices = indices.unwrap_or_else(|| (0..self.inner.len()).collect());
        if let Some(&bad) = indices.iter().find(|&&i| i >= self.inner.len()) {
            return Err(error::input(format!("index {bad} is out of range: the sweep has {} runs", self.inner.len())));
        }
        let sweep = &self.inner;
        let rows = match jobs {
            Some(0) => return Err(error::input("jobs: must be at least 1".into())),
            Some(1) => py.detach(|| indices.iter().map(|&i| sweep.run_one(i)).collect::<Vec<_>>()),
            Some(n) => {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| error::input(format!("jobs: {e}")))?;
                py.detach(|| pool.install(|| sweep.run_indices(&indices)))
            }
            None => py.detach(|| sweep.run_indices(&indices)),
        };
        let d = PyDict::new(py);
        d.set_item("index", indices)?;
        for (k, col) in self.inner.columns().iter().enumerate() {
            let values: Vec<serde_json::Value> = rows.iter().map(|r| r.inputs[k].clone()).collect();
            d.set_item(col, to_py(py, &values, "inputs")?)?;
        }
        for (k, (name, _)) in METRICS.iter().enumerate() {
            d.set_item(*name, PyList::new(py, rows.iter().map(|r| r.metrics[k]))?)?;
        }
        d.set_item("error", rows.iter().map(|r| r.error.clone()).collect::<Vec<_>>())?;
        Ok(d)
    }

    /// Pickles as ``Sweep.from_json(self.to_json())``.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PySweep>().getattr("from_json")?;
        PyTuple::new(py, [ctor, PyTuple::new(py, [self.to_json()?])?.into_any()])
    }

    fn __repr__(&self) -> String {
        format!(
            "Sweep(name={:?}, runs={}, columns={:?})",
            self.inner.spec().name,
            self.inner.len(),
            self.inner.columns()
        )
    }
}
