//! `ics.kind = "sedov"`: a point explosion of energy E in a uniform cold medium.
//!
//! The blast energy goes to the particles around the centre with weights w_i = m_i W(r_i, h_b)
//! / sum_j m_j W(r_j, h_b) (M4 kernel, support 2 h_b), so sum_i m_i u_i = E exactly. The
//! ambient medium holds a fixed small fraction of E as thermal energy, independent of the
//! resolution (GANDALF's background pressure depends on the particle number instead).

use serde::{Deserialize, Serialize};

use super::{LatticeKind, box_volume, push_region, require_box};
use crate::boundary;
use crate::config::{Invalid, check};
use crate::eos::Eos;
use crate::kernel::{Kernel, M4};
use crate::math::Vector;
use crate::particles::Particles;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Blast energy E.
    pub energy: f64,
    /// Ambient density.
    pub density: f64,
    /// Ambient thermal energy as a fraction of E (sets the background pressure).
    pub ambient_fraction: f64,
    /// Particles along x across the box.
    pub resolution: usize,
    pub lattice: LatticeKind,
    /// Support radius 2 h_b of the injection kernel; 0 = two lattice spacings times eta.
    pub injection_radius: f64,
    /// Blast centre; empty = box centre.
    pub centre: Vec<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            energy: 1.0,
            density: 1.0,
            ambient_fraction: 1e-6,
            resolution: 32,
            lattice: LatticeKind::Cubic,
            injection_radius: 0.0,
            centre: Vec::new(),
        }
    }
}

impl Params {
    pub fn validate(&self, dim: usize, boundary: &boundary::Params) -> Result<(), Invalid> {
        check(self.energy > 0.0, "ics.energy", || {
            format!("must be positive, got {}", self.energy)
        })?;
        check(self.density > 0.0, "ics.density", || {
            format!("must be positive, got {}", self.density)
        })?;
        check(
            self.ambient_fraction > 0.0 && self.ambient_fraction < 1.0,
            "ics.ambient_fraction",
            || format!("must lie in (0, 1), got {}", self.ambient_fraction),
        )?;
        check(self.resolution >= 4, "ics.resolution", || {
            "must be at least 4".into()
        })?;
        check(self.injection_radius >= 0.0, "ics.injection_radius", || {
            "must be non-negative".into()
        })?;
        check(
            self.centre.is_empty() || self.centre.len() == dim,
            "ics.centre",
            || {
                format!(
                    "has {} entries but simulation.dimensions = {dim}",
                    self.centre.len()
                )
            },
        )?;
        require_box::<3>(boundary, "sedov").map(|_| ())
    }
}

pub fn generate<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    _eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    let (lo, hi) = require_box::<D>(boundary, "sedov").map_err(super::invalid_to_error)?;
    let points = super::lattice::fill_box(lo, hi, p.resolution, p.lattice);
    let volume = box_volume(&lo, &hi);
    let mass_total = p.density * volume;
    let u_ambient = p.ambient_fraction * p.energy / mass_total;
    let mut parts = Particles::with_capacity(points.len());
    push_region(
        &mut parts,
        &points,
        volume,
        p.density,
        u_ambient,
        Vector::zero(),
        eta,
    );

    let centre = if p.centre.is_empty() {
        (lo + hi) * 0.5
    } else {
        Vector::from_slice(&p.centre)
    };
    let dx = (hi[0] - lo[0]) / p.resolution as f64;
    let support = if p.injection_radius > 0.0 {
        p.injection_radius
    } else {
        2.0 * eta * dx
    };
    let hb = support / M4::SUPPORT;
    let weights: Vec<f64> = (0..parts.len())
        .map(|k| parts.mass[k] * M4::w::<D>((parts.pos[k] - centre).norm(), hb))
        .collect();
    let wsum: f64 = weights.iter().sum();
    if wsum <= 0.0 {
        return Err(crate::error::Error::Ics(format!(
            "ics.injection_radius: no particle lies within {support} of the blast centre"
        )));
    }
    for ((u, m), w) in parts.u.iter_mut().zip(&parts.mass).zip(&weights) {
        *u += p.energy * w / wsum / m;
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blast_energy_is_exactly_e_plus_ambient() {
        let p = Params {
            resolution: 16,
            ..Default::default()
        };
        let b = boundary::Params {
            box_min: Some(vec![-0.5, -0.5, -0.5]),
            box_max: Some(vec![0.5, 0.5, 0.5]),
            ..Default::default()
        };
        let parts = generate::<3>(&p, &b, &Eos::Adiabatic { gamma: 5.0 / 3.0 }, 1.2).unwrap();
        let e: f64 = (0..parts.len()).map(|k| parts.mass[k] * parts.u[k]).sum();
        assert!((e - (1.0 + 1e-6)).abs() < 1e-12, "thermal energy {e}");
        // The hottest particles sit next to the centre.
        let hottest = (0..parts.len())
            .max_by(|&a, &b| parts.u[a].total_cmp(&parts.u[b]))
            .unwrap();
        assert!(parts.pos[hottest].norm() < 0.06);
    }
}
