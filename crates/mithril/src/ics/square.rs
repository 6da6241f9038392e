//! `ics.kind = "square"`: the square (2D) / cube (3D) test of a static contact discontinuity
//! (Saitoh & Makino 2013, sec. 4.1; Hopkins 2015, sec. 4.1.4): a dense square of density
//! contrast x rho0 and side `width` x the box side, centred in a periodic box of density rho0,
//! at one uniform pressure and at rest (or moving with `velocity`). The exact solution is the
//! initial state at all times (advected with `velocity`); the test measures the spurious
//! pressure blip and surface tension at the square's edges.
//!
//! `particles = "equal_mass"` (the default): the square is a lattice with spacing
//! dx / contrast^(1/D), dx = box side / `resolution` outside. When `resolution` x `width` x
//! contrast^(1/D) is a whole number (2D contrast 4: a factor 2) the masses are exactly equal;
//! otherwise the inner count is rounded and each region's mass is its rho V / N.
//! `particles = "equal_spacing"`: one lattice of spacing dx fills the box and the square's
//! particles are `contrast` times heavier (the density jump is in the masses, the particle
//! volumes are uniform).

use serde::{Deserialize, Serialize};

use super::{LatticeKind, box_volume, push_region, require_box, require_periodic};
use crate::boundary;
use crate::config::{Invalid, check};
use crate::eos::{self, Eos};
use crate::math::Vector;
use crate::particles::Particles;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Density rho0 outside the square.
    pub density: f64,
    /// Density of the square over rho0.
    pub contrast: f64,
    /// Uniform pressure.
    pub pressure: f64,
    /// Side of the square as a fraction of the box side, in (0, 1).
    pub width: f64,
    /// Bulk velocity of everything (one entry per dimension; empty = at rest).
    pub velocity: Vec<f64>,
    /// Particles along x across the box outside the square.
    pub resolution: usize,
    pub lattice: LatticeKind,
    /// How the density jump is made: equal masses on two lattices, or one lattice with
    /// heavier particles in the square.
    pub particles: Sampling,
}

/// `ics.particles` of the square test.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    #[default]
    EqualMass,
    EqualSpacing,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 1.0,
            contrast: 4.0,
            pressure: 2.5,
            width: 0.5,
            velocity: Vec::new(),
            resolution: 64,
            lattice: LatticeKind::Cubic,
            particles: Sampling::EqualMass,
        }
    }
}

impl Params {
    /// The square [a, b] inside the box [lo, hi].
    pub fn square<const D: usize>(&self, lo: Vector<D>, hi: Vector<D>) -> (Vector<D>, Vector<D>) {
        let c = (lo + hi) * 0.5;
        let half = (hi - lo) * (0.5 * self.width);
        (c - half, c + half)
    }

    pub fn validate(
        &self,
        dim: usize,
        boundary: &boundary::Params,
        eos: &eos::Params,
    ) -> Result<(), Invalid> {
        check(dim >= 2, "simulation.dimensions", || {
            format!("ics.kind = \"square\" is 2D or 3D, got dimensions = {dim}")
        })?;
        check(eos.kind == eos::EosKind::Adiabatic, "eos.kind", || {
            "ics.kind = \"square\" needs an adiabatic EOS (an isothermal one has no pressure equilibrium across a density jump)".into()
        })?;
        for (key, v) in [
            ("ics.density", self.density),
            ("ics.contrast", self.contrast),
            ("ics.pressure", self.pressure),
        ] {
            check(v > 0.0 && v.is_finite(), key, || {
                format!("must be positive, got {v}")
            })?;
        }
        check(self.width > 0.0 && self.width < 1.0, "ics.width", || {
            format!("must lie in (0, 1), got {}", self.width)
        })?;
        check(
            self.velocity.is_empty() || self.velocity.len() == dim,
            "ics.velocity",
            || {
                format!(
                    "has {} entries but simulation.dimensions = {dim}",
                    self.velocity.len()
                )
            },
        )?;
        check(
            !(self.particles == Sampling::EqualSpacing && self.lattice == LatticeKind::Glass),
            "ics.particles",
            || {
                "\"equal_spacing\" needs a cubic or hcp lattice (a glass cut at the square's edge does not continue across it)".into()
            },
        )?;
        check(self.resolution >= 8, "ics.resolution", || {
            format!("must be at least 8, got {}", self.resolution)
        })?;
        require_box::<3>(boundary, "square")?;
        require_periodic(boundary, dim, "square")
    }
}

pub fn generate<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    let (lo, hi) = require_box::<D>(boundary, "square").map_err(super::invalid_to_error)?;
    let (a, b) = p.square(lo, hi);
    let inside = |x: &Vector<D>| (0..D).all(|k| x[k] > a[k] && x[k] < b[k]);
    let outer: Vec<Vector<D>> = super::lattice::fill_box(lo, hi, p.resolution, p.lattice)
        .into_iter()
        .filter(|x| !inside(x))
        .collect();
    let refine = match p.particles {
        Sampling::EqualMass => p.contrast.powf(1.0 / D as f64),
        Sampling::EqualSpacing => 1.0,
    };
    let n_in = (p.resolution as f64 * p.width * refine).round() as usize;
    let inner = super::lattice::fill_box(a, b, n_in.max(1), p.lattice);
    let (v_box, v_sq) = (box_volume(&lo, &hi), box_volume(&a, &b));
    let vel = Vector::from_slice(&p.velocity);
    let rho_in = p.density * p.contrast;
    let mut parts = Particles::with_capacity(outer.len() + inner.len());
    let u_out = eos.internal_energy(p.density, p.pressure);
    let u_in = eos.internal_energy(rho_in, p.pressure);
    push_region(&mut parts, &outer, v_box - v_sq, p.density, u_out, vel, eta);
    push_region(&mut parts, &inner, v_sq, rho_in, u_in, vel, eta);
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::BoundaryKind;

    fn unit_box(dim: usize) -> boundary::Params {
        boundary::Params {
            box_min: Some(vec![0.0; dim]),
            box_max: Some(vec![1.0; dim]),
            x: BoundaryKind::Periodic,
            y: BoundaryKind::Periodic,
            z: BoundaryKind::Periodic,
        }
    }

    fn check_square<const D: usize>(resolution: usize, mass_spread: f64) {
        let eos = Eos::Adiabatic { gamma: 5.0 / 3.0 };
        let b = unit_box(D);
        let p = Params {
            resolution,
            ..Default::default()
        };
        p.validate(D, &b, &eos::Params::default()).unwrap();
        let parts = generate::<D>(&p, &b, &eos, 1.2).unwrap();
        // Total mass: rho0 (1 - w^D) + 4 rho0 w^D.
        let w = 0.5f64.powi(D as i32);
        assert!((parts.total_mass() - (1.0 - w + 4.0 * w)).abs() < 1e-10);
        // Number densities: N_region m / V_region = rho_region.
        let (mut n_in, mut m_in, mut n_out, mut m_out) = (0, 0.0, 0, 0.0);
        for i in 0..parts.len() {
            let x = parts.pos[i];
            if (0..D).all(|k| x[k] > 0.25 && x[k] < 0.75) {
                n_in += 1;
                m_in += parts.mass[i];
                assert!((eos.pressure(4.0, parts.u[i]) - 2.5).abs() < 1e-12);
            } else {
                n_out += 1;
                m_out += parts.mass[i];
                assert!((eos.pressure(1.0, parts.u[i]) - 2.5).abs() < 1e-12);
            }
            assert_eq!(parts.vel[i].norm(), 0.0);
        }
        assert!((m_in / w - 4.0).abs() < 1e-10, "inner density {}", m_in / w);
        assert!((m_out / (1.0 - w) - 1.0).abs() < 1e-10);
        // Equal masses (exactly in 2D, to the rounding of 4^(1/3) x 32 in 3D).
        let ratio = (m_in / n_in as f64) / (m_out / n_out as f64);
        println!("square {D}D: {n_in} inside, {n_out} outside, mass ratio {ratio:.6}");
        assert!((ratio - 1.0).abs() <= mass_spread, "mass ratio {ratio}");
        // Inner spacing dx / contrast^(1/D): the nearest neighbour inside is that far.
        let dx_in = 1.0 / resolution as f64 / 4f64.powf(1.0 / D as f64);
        let c = parts
            .pos
            .iter()
            .position(|x| (0..D).all(|k| (x[k] - 0.5).abs() < dx_in))
            .unwrap();
        let dmin = parts
            .pos
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != c)
            .map(|(_, x)| (*x - parts.pos[c]).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            (dmin / dx_in - 1.0).abs() < 0.03,
            "spacing {dmin} vs {dx_in}"
        );
    }

    #[test]
    fn densities_pressure_and_masses() {
        check_square::<2>(64, 1e-12);
        // 3D: 4^(1/3) x 12 = 19.05 -> 19 points across the cube: masses within 1%.
        check_square::<3>(24, 0.01);
    }

    #[test]
    fn validation_names_the_key() {
        let b = unit_box(2);
        let e = eos::Params::default();
        let bad = Params {
            width: 1.0,
            ..Default::default()
        };
        assert_eq!(bad.validate(2, &b, &e).unwrap_err().key, "ics.width");
        assert_eq!(
            Params::default().validate(1, &b, &e).unwrap_err().key,
            "simulation.dimensions"
        );
        let mut open = b.clone();
        open.y = BoundaryKind::Open;
        assert_eq!(
            Params::default().validate(2, &open, &e).unwrap_err().key,
            "boundary.y"
        );
    }
}
