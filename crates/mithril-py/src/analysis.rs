//! `mithril.analysis`: the exact solutions Mithril's tests compare against, for scripts that
//! compare a run with them.

use mithril::analysis::sedov::Sedov;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The Sedov-Taylor blast wave (Sedov 1959; the solver of `analysis::sedov`) at time `t` and
/// radii `r`: a dict with `rho`, `v` (radial), `p` arrays and `shock_radius`.
#[pyfunction]
#[pyo3(signature = (r, t, *, gamma, dimensions = 3, energy = 1.0, rho0 = 1.0))]
pub fn sedov<'py>(
    py: Python<'py>,
    r: PyReadonlyArray1<'_, f64>,
    t: f64,
    gamma: f64,
    dimensions: usize,
    energy: f64,
    rho0: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let s = Sedov::new(gamma, dimensions, energy, rho0)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let profile: Vec<(f64, f64, f64)> = r.as_array().iter().map(|&r| s.profile(r, t)).collect();
    let out = PyDict::new(py);
    out.set_item("rho", PyArray1::from_iter(py, profile.iter().map(|p| p.0)))?;
    out.set_item("v", PyArray1::from_iter(py, profile.iter().map(|p| p.1)))?;
    out.set_item("p", PyArray1::from_iter(py, profile.iter().map(|p| p.2)))?;
    out.set_item("shock_radius", s.shock_radius(t))?;
    Ok(out)
}
