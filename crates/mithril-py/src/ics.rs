//! `mithril.write_ic`: an initial-conditions file for `ics.kind = "file"` from numpy arrays,
//! checked by the loader's own checks (`ics::file::check_particles`) before it is written, and
//! written by the snapshot writer (atomically), so that what the run reads is what was checked.

use std::path::{Path, PathBuf};

use mithril::boundary;
use mithril::ics::file::check_particles;
use mithril::io::snapshot::{SnapshotMeta, write_snapshot};
use mithril::particles::{ParticleKind, Particles};
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays::{read_scalars, read_vectors};
use crate::{MithrilError, chain, to_py};

/// The arrays of one `write_ic` call.
struct Arrays<'a, 'py> {
    pos: &'a PyReadonlyArray2<'py, f64>,
    vel: &'a PyReadonlyArray2<'py, f64>,
    mass: &'a PyReadonlyArray1<'py, f64>,
    u: Option<&'a PyReadonlyArray1<'py, f64>>,
    h: Option<&'a PyReadonlyArray1<'py, f64>>,
    ids: Option<&'a PyReadonlyArray1<'py, u64>>,
}

/// What the header says besides the particles.
struct Header {
    time: f64,
    box_min: Option<Vec<f64>>,
    box_max: Option<Vec<f64>>,
    periodic: [bool; 3],
    bodies: bool,
}

/// Writes `pos` (N, D), `vel` (N, D), `mass` (N) and, for gas, `u` (N) to `path` in the
/// snapshot layout; `ids` default to 1..N, `h` (optional) starts the density solve; `box_min`
/// and `box_max` (D values each) and `periodic` (D booleans) describe the box, `bodies` writes
/// collisionless bodies (PartType1) instead of gas.
#[pyfunction]
#[pyo3(signature = (path, pos, vel, mass, u = None, *, h = None, ids = None, time = 0.0,
                    box_min = None, box_max = None, periodic = None, bodies = false))]
#[allow(clippy::too_many_arguments)]
pub fn write_ic(
    py: Python<'_>,
    path: PathBuf,
    pos: PyReadonlyArray2<'_, f64>,
    vel: PyReadonlyArray2<'_, f64>,
    mass: PyReadonlyArray1<'_, f64>,
    u: Option<PyReadonlyArray1<'_, f64>>,
    h: Option<PyReadonlyArray1<'_, f64>>,
    ids: Option<PyReadonlyArray1<'_, u64>>,
    time: f64,
    box_min: Option<Vec<f64>>,
    box_max: Option<Vec<f64>>,
    periodic: Option<Vec<bool>>,
    bodies: bool,
) -> PyResult<()> {
    let d = pos.shape()[1];
    if !(1..=3).contains(&d) {
        return Err(PyValueError::new_err(format!(
            "pos: expected shape (N, D) with D = 1, 2 or 3, got {:?}",
            pos.shape()
        )));
    }
    if u.is_none() && !bodies {
        return Err(PyValueError::new_err(
            "u: gas needs its specific internal energy (or pass bodies=True)",
        ));
    }
    let mut flags = [false; 3];
    if let Some(p) = &periodic {
        if p.len() != d {
            return Err(PyValueError::new_err(format!(
                "periodic: expected {d} values, got {}",
                p.len()
            )));
        }
        flags[..d].copy_from_slice(p);
    }
    let arrays = Arrays {
        pos: &pos,
        vel: &vel,
        mass: &mass,
        u: u.as_ref(),
        h: h.as_ref(),
        ids: ids.as_ref(),
    };
    let header = Header {
        time,
        box_min,
        box_max,
        periodic: flags,
        bodies,
    };
    match d {
        1 => write::<1>(py, &path, &arrays, &header),
        2 => write::<2>(py, &path, &arrays, &header),
        _ => write::<3>(py, &path, &arrays, &header),
    }
}

fn write<const D: usize>(
    py: Python<'_>,
    path: &Path,
    a: &Arrays<'_, '_>,
    header: &Header,
) -> PyResult<()> {
    let n = a.mass.as_array().len();
    let pos = read_vectors::<D>(a.pos, "pos", n)?;
    let vel = read_vectors::<D>(a.vel, "vel", n)?;
    let mass = read_scalars(a.mass, "mass", n)?;
    let u = match a.u {
        Some(u) if !header.bodies => read_scalars(u, "u", n)?,
        _ => vec![0.0; n],
    };
    let h = match a.h {
        Some(h) => read_scalars(h, "h", n)?,
        None => vec![0.0; n],
    };
    let ids: Vec<u64> = match a.ids {
        Some(ids) => {
            let v: Vec<u64> = ids.as_array().iter().copied().collect();
            if v.len() != n {
                return Err(PyValueError::new_err(format!(
                    "ids: expected {n} values, got {}",
                    v.len()
                )));
            }
            v
        }
        None => (1..=n as u64).collect(),
    };
    let (box_min, box_max) = box_corners::<D>(header)?;
    let mut parts = Particles::<D>::with_capacity(n);
    for i in 0..n {
        parts.push(ids[i], mass[i], pos[i], vel[i], u[i], h[i]);
    }
    let kind = if header.bodies {
        ParticleKind::Body
    } else {
        ParticleKind::Gas
    };
    check_particles(&parts, &boundary::Params::default(), path, kind).map_err(to_py)?;
    if let (Some(lo), Some(hi)) = (box_min, box_max) {
        for (i, x) in parts.pos.iter().enumerate() {
            if let Some(k) = (0..D).find(|&k| x[k] < lo[k] || x[k] > hi[k]) {
                return Err(PyValueError::new_err(format!(
                    "pos: particle id {} (entry {i}) at {:?} lies outside the box on axis {} \
                     ([{}, {}])",
                    parts.id[i],
                    x.0,
                    ["x", "y", "z"][k],
                    lo[k],
                    hi[k]
                )));
            }
        }
    }
    let mut meta = SnapshotMeta {
        time: header.time,
        dimension: D,
        kind,
        periodic: header.periodic,
        ..Default::default()
    };
    if let (Some(lo), Some(hi)) = (box_min, box_max) {
        meta.box_min[..D].copy_from_slice(&lo);
        meta.box_max[..D].copy_from_slice(&hi);
    }
    py.detach(|| write_snapshot(path, &parts, &meta))
        .map_err(|e| MithrilError::new_err(chain(&e)))
}

/// The box corners, both or neither, D values each, lo < hi.
#[allow(clippy::type_complexity)]
fn box_corners<const D: usize>(h: &Header) -> PyResult<(Option<[f64; D]>, Option<[f64; D]>)> {
    match (&h.box_min, &h.box_max) {
        (None, None) => Ok((None, None)),
        (Some(lo), Some(hi)) => {
            if lo.len() != D || hi.len() != D {
                return Err(PyValueError::new_err(format!(
                    "box_min, box_max: expected {D} values each, got {} and {}",
                    lo.len(),
                    hi.len()
                )));
            }
            if let Some(k) = (0..D).find(|&k| !(lo[k] < hi[k])) {
                return Err(PyValueError::new_err(format!(
                    "box_min, box_max: need box_min < box_max on every axis, axis {k} has \
                     {} and {}",
                    lo[k], hi[k]
                )));
            }
            Ok((
                Some(std::array::from_fn(|k| lo[k])),
                Some(std::array::from_fn(|k| hi[k])),
            ))
        }
        _ => Err(PyValueError::new_err(
            "box_min, box_max: give both corners or neither",
        )),
    }
}
