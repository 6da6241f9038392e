//! `ics.kind = "file"`: initial conditions from an HDF5 file in the snapshot layout (a Mithril
//! snapshot, or a GADGET-format IC file; the format is in docs/initial_conditions.md).
//!
//! Everything is checked as it is loaded, so that a bad file fails here with the particle and
//! the field named, not steps later as an unconverged smoothing length: positions, velocities
//! and internal energies must be finite (energies >= 0), masses positive, `ParticleIDs`
//! unique, and no particle may lie outside a mirror-walled side of the box.

use std::collections::HashMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::boundary::{self, BoundaryKind};
use crate::error::{Error, Result};
use crate::io::snapshot::{SnapshotMeta, read_snapshot};
use crate::particles::{ParticleKind, Particles};

/// `[ics] kind = "file"`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(deny_unknown_fields)]
pub struct Params {
    pub path: String,
}

/// The particles of the file, checked, with what its header says.
pub fn load<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    expected: ParticleKind,
) -> Result<(Particles<D>, SnapshotMeta)> {
    let path = Path::new(&p.path);
    let (mut parts, meta) = read_snapshot::<D>(path)?;
    let what = |kind: ParticleKind| match kind {
        ParticleKind::Gas => "gas (PartType0)",
        ParticleKind::Body => "collisionless bodies (PartType1)",
    };
    if !parts.is_empty() && meta.kind != expected {
        let fix = match meta.kind {
            ParticleKind::Body => "set hydro.scheme = \"none\" to run them",
            ParticleKind::Gas => "choose a hydro scheme (hydro.scheme) to run them",
        };
        return Err(Error::Ics(format!(
            "ics.path: {} holds {}, but this run's particles are {}: {fix}",
            path.display(),
            what(meta.kind),
            what(expected)
        )));
    }
    if meta.h_is_support_radius {
        // A GADGET-convention SmoothingLength (support radius) of an unnamed kernel: h = H / 2
        // as the start of the density solve, which sets the final h.
        parts.h.iter_mut().for_each(|h| *h *= 0.5);
    }
    check_particles(&parts, boundary, path, meta.kind)?;
    Ok((parts, meta))
}

/// The load-time checks of the module doc; the first problem found is the error, which names
/// `path`. (The Python module's `write_ic` runs them before it writes a file.)
pub fn check_particles<const D: usize>(
    parts: &Particles<D>,
    boundary: &boundary::Params,
    path: &Path,
    kind: ParticleKind,
) -> Result<()> {
    let bad = |i: usize, field: &str, value: String, why: &str| {
        Error::Ics(format!(
            "ics.path: {}: particle id {} (entry {i}): {field} = {value} {why}",
            path.display(),
            parts.id[i]
        ))
    };
    let mut seen: HashMap<u64, usize> = HashMap::with_capacity(parts.len());
    for i in 0..parts.len() {
        if let Some(first) = seen.insert(parts.id[i], i) {
            return Err(Error::Ics(format!(
                "ics.path: {}: ParticleIDs {} appears twice (entries {first} and {i}); \
                 every particle needs its own id",
                path.display(),
                parts.id[i]
            )));
        }
        if !parts.pos[i].0.iter().all(|x| x.is_finite()) {
            return Err(bad(
                i,
                "Coordinates",
                format!("{:?}", parts.pos[i].0),
                "is not finite",
            ));
        }
        if !parts.vel[i].0.iter().all(|x| x.is_finite()) {
            return Err(bad(
                i,
                "Velocities",
                format!("{:?}", parts.vel[i].0),
                "is not finite",
            ));
        }
        let m = parts.mass[i];
        if !(m > 0.0 && m.is_finite()) {
            return Err(bad(
                i,
                "Masses",
                format!("{m}"),
                "must be positive and finite",
            ));
        }
        let u = parts.u[i];
        if kind == ParticleKind::Gas && !(u >= 0.0 && u.is_finite()) {
            return Err(bad(
                i,
                "InternalEnergy",
                format!("{u}"),
                "must be finite and not negative",
            ));
        }
    }
    let (Some(lo), Some(hi)) = (&boundary.box_min, &boundary.box_max) else {
        return Ok(());
    };
    for (k, kind) in boundary.kinds().into_iter().enumerate().take(D) {
        if kind != BoundaryKind::Mirror {
            continue;
        }
        let axis = ["x", "y", "z"][k];
        for i in 0..parts.len() {
            let x = parts.pos[i][k];
            if x < lo[k] || x > hi[k] {
                return Err(bad(
                    i,
                    "Coordinates",
                    format!("{:?}", parts.pos[i].0),
                    &format!(
                        "lies outside the mirror walls of boundary.{axis} at [{}, {}]",
                        lo[k], hi[k]
                    ),
                ));
            }
        }
    }
    Ok(())
}
