//! `mithril._native`: the Rust half of the `mithril` Python package. The simulation, the
//! initial-condition writer and the images run here, through the same library calls as the
//! command line (`simulation::build`, `ics::file`, `render::snapshot`); the Python half
//! (`python/mithril`) turns paths and dictionaries into their arguments and reads snapshots.
//!
//! Errors keep the command line's wording: a parameter error raises `ParameterError` (a
//! `ValueError`) and any other failure `MithrilError` (a `RuntimeError`), each with the message
//! `mithril run` prints after `error:`.

// `!(x > 0.0)` is the house idiom for "not positive, or NaN": it must stay negated.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod analysis;
mod arrays;
mod ics;
mod render;
mod simulation;

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    _native,
    ParameterError,
    PyValueError,
    "A parameter file (or dictionary) that does not pass Mithril's checks."
);
create_exception!(
    _native,
    MithrilError,
    PyRuntimeError,
    "A run, a file or an image that failed."
);

/// An error with its chain of causes, as `mithril` prints it (`a: b: c`).
pub(crate) fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let next = c.to_string();
        // `#[error(transparent)]` variants repeat their source's text.
        if !text.ends_with(&next) {
            text.push_str(": ");
            text.push_str(&next);
        }
        cause = c.source();
    }
    text
}

/// The Python exception for a library error.
pub(crate) fn to_py(e: mithril::error::Error) -> PyErr {
    match &e {
        mithril::error::Error::Param(_) => ParameterError::new_err(chain(&e)),
        _ => MithrilError::new_err(chain(&e)),
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("MithrilError", py.get_type::<MithrilError>())?;
    m.add_class::<simulation::Simulation>()?;
    m.add_function(wrap_pyfunction!(ics::write_ic, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_snapshot, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_particles, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::check_parameters, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::sedov, m)?)?;
    m.add("FIELDS", mithril::render::snapshot::FIELDS.to_vec())?;
    Ok(())
}
