//! `ics.kind = "noh"`: the Noh (1987) implosion in 2D or 3D. A uniform ball of cold gas
//! (density rho0, pressure P0 ~ 0) of radius R about `centre`, every particle moving towards
//! the centre at unit speed, v = -r / |r|. The exact solution (an accretion shock moving out at
//! (gamma - 1) / 2, density ((gamma + 1) / (gamma - 1))^D rho0 behind it) is
//! [`crate::analysis::Noh`]; it holds inside R - t (the edge of the ball is a free surface
//! streaming inwards). Boundaries are open; no box is needed.

use serde::{Deserialize, Serialize};

use super::{LatticeKind, push_region};
use crate::config::{Invalid, check};
use crate::eos::{self, Eos};
use crate::math::Vector;
use crate::particles::Particles;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Density rho0 of the inflowing gas.
    pub density: f64,
    /// Its (small) pressure P0.
    pub pressure: f64,
    /// Inflow speed.
    pub speed: f64,
    /// Radius R of the ball of gas.
    pub radius: f64,
    /// Centre of the implosion; empty = origin.
    pub centre: Vec<f64>,
    /// Lattice points across the diameter 2R.
    pub resolution: usize,
    pub lattice: LatticeKind,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 1.0,
            pressure: 1e-6,
            speed: 1.0,
            radius: 1.0,
            centre: Vec::new(),
            resolution: 64,
            lattice: LatticeKind::Cubic,
        }
    }
}

impl Params {
    pub fn validate(&self, dim: usize, eos: &eos::Params) -> Result<(), Invalid> {
        check(dim >= 2, "simulation.dimensions", || {
            format!("ics.kind = \"noh\" is 2D or 3D, got dimensions = {dim}")
        })?;
        check(eos.kind == eos::EosKind::Adiabatic, "eos.kind", || {
            "ics.kind = \"noh\" needs an adiabatic EOS".into()
        })?;
        for (key, v) in [
            ("ics.density", self.density),
            ("ics.speed", self.speed),
            ("ics.radius", self.radius),
        ] {
            check(v > 0.0 && v.is_finite(), key, || {
                format!("must be positive, got {v}")
            })?;
        }
        check(
            self.pressure >= 0.0 && self.pressure.is_finite(),
            "ics.pressure",
            || format!("must be non-negative, got {}", self.pressure),
        )?;
        check(self.resolution >= 4, "ics.resolution", || {
            format!("must be at least 4, got {}", self.resolution)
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
        )
    }
}

pub fn generate<const D: usize>(
    p: &Params,
    eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    let centre = Vector::<D>::from_slice(&p.centre);
    // The lattice over the cube [centre - R, centre + R], cut to the ball: each particle
    // carries the cube's volume per lattice point, so the density is rho0 inside.
    let half = Vector::<D>::splat(p.radius);
    let cube = super::lattice::fill_box(centre - half, centre + half, p.resolution, p.lattice);
    let cell = (2.0 * p.radius).powi(D as i32) / cube.len() as f64;
    let points: Vec<Vector<D>> = cube
        .into_iter()
        .filter(|x| (*x - centre).norm() < p.radius)
        .collect();
    let volume = cell * points.len() as f64;
    let u = eos.internal_energy(p.density, p.pressure);
    let mut parts = Particles::with_capacity(points.len());
    push_region(
        &mut parts,
        &points,
        volume,
        p.density,
        u,
        Vector::zero(),
        eta,
    );
    for i in 0..parts.len() {
        let d = parts.pos[i] - centre;
        let r = d.norm();
        if r > 0.0 {
            parts.vel[i] = d * (-p.speed / r);
        }
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_inflow_towards_the_centre_at_density_rho0() {
        let eos = Eos::Adiabatic { gamma: 5.0 / 3.0 };
        for lattice in [LatticeKind::Cubic, LatticeKind::Hcp] {
            let p = Params {
                resolution: 40,
                lattice,
                ..Default::default()
            };
            p.validate(2, &eos::Params::default()).unwrap();
            let parts = generate::<2>(&p, &eos, 1.2).unwrap();
            // Mass per particle = rho0 x the lattice cell: the number density inside is
            // 1 / cell, so the mass within r < 0.8 is rho0 pi 0.8^2 to the lattice's
            // boundary noise.
            let m_in: f64 = (0..parts.len())
                .filter(|&i| parts.pos[i].norm() < 0.8)
                .map(|i| parts.mass[i])
                .sum();
            let exact = std::f64::consts::PI * 0.64;
            println!("Noh 2D {lattice:?}: mass within 0.8 = {m_in:.5} vs {exact:.5}");
            assert!((m_in / exact - 1.0).abs() < 0.02, "{m_in}");
            for i in 0..parts.len() {
                let x = parts.pos[i];
                assert!(x.norm() < 1.0);
                let v = parts.vel[i];
                assert!((v.norm() - 1.0).abs() < 1e-14);
                // Radially inwards: v = -x / |x|.
                assert!((v + x * (1.0 / x.norm())).norm() < 1e-14);
                assert!((eos.pressure(1.0, parts.u[i]) - 1e-6).abs() < 1e-18);
            }
        }
        let p3 = Params {
            resolution: 20,
            ..Default::default()
        };
        let parts = generate::<3>(&p3, &eos, 1.2).unwrap();
        let m_in: f64 = (0..parts.len())
            .filter(|&i| parts.pos[i].norm() < 0.8)
            .map(|i| parts.mass[i])
            .sum();
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 0.512;
        assert!(
            (m_in / exact - 1.0).abs() < 0.03,
            "3D mass {m_in} vs {exact}"
        );
        assert!(parts.vel.iter().all(|v| (v.norm() - 1.0).abs() < 1e-14));
    }

    #[test]
    fn validation_names_the_key() {
        let e = eos::Params::default();
        assert_eq!(
            Params::default().validate(1, &e).unwrap_err().key,
            "simulation.dimensions"
        );
        let bad = Params {
            pressure: -1.0,
            ..Default::default()
        };
        assert_eq!(bad.validate(3, &e).unwrap_err().key, "ics.pressure");
    }
}
