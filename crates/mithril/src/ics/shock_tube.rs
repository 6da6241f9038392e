//! `ics.kind = "shock_tube"`: two uniform states meeting at x = `interface`.
//!
//! All particles have (nearly) the same mass; the density ratio is set by the lattice spacing,
//! dx_R = dx_L (rho_L / rho_R)^(1/D). In 2D/3D this is a tube: the transverse box extent is
//! filled with the same lattice.

use serde::{Deserialize, Serialize};

use super::{FluidState, LatticeKind, box_volume, push_region, require_box, state_energy};
use crate::boundary;
use crate::config::{Invalid, check};
use crate::eos::Eos;
use crate::particles::Particles;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// x position of the discontinuity.
    #[serde(default)]
    pub interface: f64,
    /// Particles along x between box_min and the interface.
    pub particles_left: usize,
    pub left: FluidState,
    pub right: FluidState,
    #[serde(default)]
    pub lattice: LatticeKind,
}

impl Params {
    pub fn validate(&self, dim: usize, boundary: &boundary::Params) -> Result<(), Invalid> {
        self.left.validate("ics.left", dim)?;
        self.right.validate("ics.right", dim)?;
        check(self.particles_left >= 1, "ics.particles_left", || {
            "must be at least 1".into()
        })?;
        let (lo, hi) = require_box::<3>(boundary, "shock_tube")?;
        check(
            self.interface > lo[0] && self.interface < hi[0],
            "ics.interface",
            || {
                format!(
                    "x = {} must lie strictly inside the box ({}, {})",
                    self.interface, lo[0], hi[0]
                )
            },
        )?;
        // Each state must be resolved: at least MIN_PER_SIDE particles along x.
        let (n_left, n_right) = self.per_side(dim, lo[0], hi[0]);
        check(n_left >= MIN_PER_SIDE, "ics.particles_left", || {
            format!(
                "the left state has {n_left} particles along x: at least {MIN_PER_SIDE} are \
                 needed to resolve it"
            )
        })?;
        check(n_right >= MIN_PER_SIDE as f64, "ics.right.density", || {
            format!(
                "the right state gets {n_right:.1} particles along x (spacing dx_left \
                 (rho_left / rho_right)^(1/D)): at least {MIN_PER_SIDE} are needed to resolve \
                 it; raise ics.particles_left or bring the densities closer"
            )
        })
    }

    /// Particles along x on the left (as given) and on the right (equal masses: the spacing
    /// scales as (rho_left / rho_right)^(1/D)).
    fn per_side(&self, dim: usize, lo: f64, hi: f64) -> (usize, f64) {
        let dx_left = (self.interface - lo) / self.particles_left as f64;
        let dx_right = dx_left * (self.left.density / self.right.density).powf(1.0 / dim as f64);
        (self.particles_left, (hi - self.interface) / dx_right)
    }

    /// The particles of both states filling the box.
    pub fn estimated_particles(&self, dim: usize, boundary: &boundary::Params) -> f64 {
        let (Some(lo), Some(hi)) = (&boundary.box_min, &boundary.box_max) else {
            return self.particles_left as f64;
        };
        let (n_left, n_right) = self.per_side(dim, lo[0], hi[0]);
        let dx_left = (self.interface - lo[0]) / n_left as f64;
        let dx_right = (hi[0] - self.interface) / n_right;
        let across = |dx: f64| -> f64 { (1..dim).map(|k| (hi[k] - lo[k]) / dx).product() };
        n_left as f64 * across(dx_left) + n_right * across(dx_right)
    }
}

/// Fewer particles than this along x cannot resolve a state of a shock tube.
const MIN_PER_SIDE: usize = 10;

pub fn generate<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    let (lo, hi) = require_box::<D>(boundary, "shock_tube").map_err(super::invalid_to_error)?;
    let mut mid_hi = hi;
    mid_hi[0] = p.interface;
    let mut mid_lo = lo;
    mid_lo[0] = p.interface;

    let left = super::lattice::fill_box(lo, mid_hi, p.particles_left, p.lattice);
    let dx_left = (p.interface - lo[0]) / p.particles_left as f64;
    let dx_right = dx_left * (p.left.density / p.right.density).powf(1.0 / D as f64);
    let n_right = (((hi[0] - p.interface) / dx_right).round() as usize).max(1);
    let right = super::lattice::fill_box(mid_lo, hi, n_right, p.lattice);

    let mut parts = Particles::with_capacity(left.len() + right.len());
    let u_l = state_energy(eos, &p.left);
    let u_r = state_energy(eos, &p.right);
    push_region(
        &mut parts,
        &left,
        box_volume(&lo, &mid_hi),
        p.left.density,
        u_l,
        p.left.velocity(),
        eta,
    );
    push_region(
        &mut parts,
        &right,
        box_volume(&mid_lo, &hi),
        p.right.density,
        u_r,
        p.right.velocity(),
        eta,
    );
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sod() -> (Params, boundary::Params) {
        let p = Params {
            interface: 0.0,
            particles_left: 400,
            left: FluidState {
                density: 1.0,
                pressure: 1.0,
                velocity: vec![],
            },
            right: FluidState {
                density: 0.125,
                pressure: 0.1,
                velocity: vec![],
            },
            lattice: LatticeKind::Cubic,
        };
        let b = boundary::Params {
            box_min: Some(vec![-0.5]),
            box_max: Some(vec![0.5]),
            ..Default::default()
        };
        (p, b)
    }

    #[test]
    fn sod_1d_has_equal_masses_and_the_right_counts() {
        let (p, b) = sod();
        let eos = Eos::Adiabatic { gamma: 1.4 };
        let parts = generate::<1>(&p, &b, &eos, 1.2).unwrap();
        let n_left = parts.pos.iter().filter(|x| x[0] < 0.0).count();
        assert_eq!(n_left, 400);
        assert_eq!(parts.len() - n_left, 50);
        let m0 = parts.mass[0];
        assert!(parts.mass.iter().all(|m| (m - m0).abs() < 1e-15 * m0));
        assert!((parts.total_mass() - (0.5 + 0.125 * 0.5)).abs() < 1e-12);
        // u = P / ((gamma - 1) rho).
        let right = parts.pos.iter().position(|x| x[0] > 0.0).unwrap();
        assert!((parts.u[right] - 0.1 / (0.4 * 0.125)).abs() < 1e-12);
    }

    #[test]
    fn tube_in_3d_keeps_mass_per_particle_nearly_equal() {
        let (mut p, mut b) = sod();
        p.particles_left = 40;
        b.box_min = Some(vec![-0.5, 0.0, 0.0]);
        b.box_max = Some(vec![0.5, 0.1, 0.1]);
        let eos = Eos::Adiabatic { gamma: 1.4 };
        let parts = generate::<3>(&p, &b, &eos, 1.2).unwrap();
        let (mmin, mmax) = parts
            .mass
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), m| (a.min(*m), b.max(*m)));
        assert!(mmax / mmin < 1.05, "masses {mmin}..{mmax}");
        assert!((parts.total_mass() - 0.1 * 0.1 * (0.5 + 0.0625)).abs() < 1e-12);
    }
}
