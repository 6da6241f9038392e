//! numpy arrays to and from the particle store's fields.

use mithril::math::Vector;
use mithril::particles::Particles;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// An N x D array of vectors as numpy (N, D).
pub fn vectors<'py, const D: usize>(py: Python<'py>, v: &[Vector<D>]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = v.iter().flat_map(|x| x.0).collect();
    let arr = Array2::from_shape_vec((v.len(), D), flat).expect("N x D elements");
    PyArray2::from_owned_array(py, arr)
}

/// The (N, D) array `name` as vectors, checked for its shape.
pub fn read_vectors<const D: usize>(
    a: &PyReadonlyArray2<'_, f64>,
    name: &str,
    n: usize,
) -> PyResult<Vec<Vector<D>>> {
    let shape = a.shape();
    if shape != [n, D] {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape ({n}, {D}), got {shape:?}"
        )));
    }
    let view = a.as_array();
    Ok((0..n)
        .map(|i| Vector(std::array::from_fn(|k| view[(i, k)])))
        .collect())
}

/// The length-N array `name`, checked for its length.
pub fn read_scalars(a: &PyReadonlyArray1<'_, f64>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let view = a.as_array();
    if view.len() != n {
        return Err(PyValueError::new_err(format!(
            "{name}: expected {n} values, got {}",
            view.len()
        )));
    }
    Ok(view.iter().copied().collect())
}

/// The particles' fields as a dict of new numpy arrays (copies: the run goes on without them).
pub fn particles_dict<'py, const D: usize>(
    py: Python<'py>,
    p: &Particles<D>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("id", PyArray1::from_slice(py, &p.id))?;
    d.set_item("pos", vectors(py, &p.pos))?;
    d.set_item("vel", vectors(py, &p.vel))?;
    d.set_item("acc", vectors(py, &p.acc))?;
    d.set_item("mass", PyArray1::from_slice(py, &p.mass))?;
    d.set_item("h", PyArray1::from_slice(py, &p.h))?;
    d.set_item("rho", PyArray1::from_slice(py, &p.rho))?;
    d.set_item("u", PyArray1::from_slice(py, &p.u))?;
    d.set_item("pressure", PyArray1::from_slice(py, &p.pressure))?;
    d.set_item("sound_speed", PyArray1::from_slice(py, &p.sound_speed))?;
    d.set_item("du_dt", PyArray1::from_slice(py, &p.du_dt))?;
    Ok(d)
}
