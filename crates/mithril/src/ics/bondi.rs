//! `ics.kind = "bondi"`: isothermal gas flowing onto a point mass M at the origin as the steady
//! transonic Bondi (1952) solution (`analysis::bondi`), out to a radius R: the set-up of the
//! Bondi accretion test of sink particles (GANDALF's `bondi` test; Hubber, Walch & Whitworth
//! 2013, sec. 4.1). The accretor is the one star of `[stars]` (kind "list", mass
//! `ics.point_mass`, at the origin), accreting with `[sinks]`. The gas has no self-gravity
//! (the solution is that of a fixed point mass), so its density `ics.density` at infinity is
//! only a scale; a small one keeps the accreted mass, and the change of M, small. 3D only.
//!
//! The particles start on a uniform lattice ball stretched radially by rank so that the count
//! inside r follows the enclosed mass of the solution (proportional to the integral of dx / w,
//! x = r / r_s), with velocity -w(x) c r_hat. The outer edge is free: a rarefaction runs in from
//! it at about the sound speed, so the flow stays steady inside R - c t.

use serde::{Deserialize, Serialize};

use super::LatticeKind;
use super::spherical::{lattice_ball_near, not_3d, require_3d, stretch_radially};
use crate::analysis::bondi::{Bondi, EnclosedMass, LAMBDA_S, mach};
use crate::config::{Invalid, check};
use crate::eos::{self, Eos};
use crate::math::Vector;
use crate::particles::Particles;

use std::f64::consts::PI;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Mass M of the accretor (the star of `[stars]` must have it).
    pub point_mass: f64,
    /// Gas density rho_inf at infinity.
    pub density: f64,
    /// Outer radius R of the gas.
    pub radius: f64,
    /// Approximate particle number.
    pub particles: usize,
    pub lattice: LatticeKind,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            point_mass: 1.0,
            density: 1e-4,
            radius: 4.0,
            particles: 50_000,
            lattice: LatticeKind::Cubic,
        }
    }
}

/// Nodes of the enclosed-mass table.
const TABLE: usize = 20_000;

impl Params {
    pub fn validate(&self, dim: usize, eos: &eos::Params) -> Result<(), Invalid> {
        require_3d(dim, "bondi")?;
        for (key, v) in [
            ("ics.point_mass", self.point_mass),
            ("ics.density", self.density),
            ("ics.radius", self.radius),
        ] {
            check(v > 0.0 && v.is_finite(), key, || {
                format!("must be positive, got {v}")
            })?;
        }
        check(self.particles >= 8, "ics.particles", || {
            format!("must be at least 8, got {}", self.particles)
        })?;
        check(eos.kind == eos::EosKind::Isothermal, "eos.kind", || {
            "ics.kind = \"bondi\" is the isothermal Bondi flow: it needs eos.kind = \"isothermal\""
                .into()
        })
    }

    /// The flow for gravitational constant `g` and sound speed `sound_speed`.
    pub fn flow(&self, g: f64, sound_speed: f64) -> Bondi {
        Bondi {
            gm: g * self.point_mass,
            sound_speed,
            rho_inf: self.density,
        }
    }
}

/// The gas (see the module doc), for gravitational constant `g`.
pub fn generate<const D: usize>(
    p: &Params,
    eos: &Eos,
    g: f64,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    if D != 3 {
        return Err(not_3d::<D>("bondi"));
    }
    let Eos::Isothermal { sound_speed, .. } = *eos else {
        return Err(super::invalid_to_error(Invalid::new(
            "eos.kind",
            "ics.kind = \"bondi\" needs eos.kind = \"isothermal\"",
        )));
    };
    let flow = p.flow(g, sound_speed);
    let rs = flow.sonic_radius();
    let x_max = p.radius / rs;
    let table = EnclosedMass::new(x_max, TABLE);
    // M(<r) = 4 pi r_s^3 rho_inf e^(3/2) I(r / r_s).
    let gas_mass = 4.0 * PI * rs.powi(3) * p.density * LAMBDA_S * table.total();
    let mut points = lattice_ball_near(p.radius, p.particles, p.lattice);
    stretch_radially(&mut points, p.radius, |f| {
        table.inverse(f * table.total()) / x_max
    });
    let m = gas_mass / points.len() as f64;
    let u = eos.internal_energy(p.density, eos.pressure(p.density, 0.0));
    let mut parts = Particles::with_capacity(points.len());
    for (id, point) in points.iter().enumerate() {
        let x = Vector::<D>::from_slice(&point.0);
        let r = x.norm();
        // A point left at the origin (r = 0) would sit on the accretor; it is taken in at
        // once, so any finite density does for its first h.
        let rho = flow.density(r.max(1e-3 * rs));
        let v = if r > 0.0 {
            x * (-sound_speed * mach(r / rs) / r)
        } else {
            Vector::zero()
        };
        parts.push(id as u64, m, x, v, u, eta * (m / rho).cbrt());
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eos(c: f64) -> Eos {
        eos::Params {
            kind: eos::EosKind::Isothermal,
            sound_speed: c,
            ..eos::Params::default()
        }
        .build()
    }

    /// The particles follow the solution: the count inside r matches N M(<r) / M_gas to a
    /// particle or two, speeds are -w c r_hat, the total mass is the solution's, and the
    /// kernel density matches rho(r) over 0.5-3 r_s within 4% on average and 8% in the worst
    /// of eight radial bins (measured 0.9% and 3.1% at 20000 particles; the stretched lattice
    /// is anisotropic, its radial spacing differing from the tangential one).
    #[test]
    fn gas_follows_the_transonic_solution() {
        let p = Params {
            particles: 20_000,
            ..Params::default()
        };
        let (g, c) = (1.0, 1.0);
        let parts = generate::<3>(&p, &eos(c), g, 1.2).unwrap();
        let flow = p.flow(g, c);
        let rs = flow.sonic_radius();
        assert!((rs - 0.5).abs() < 1e-15);
        let table = EnclosedMass::new(p.radius / rs, TABLE);
        let n = parts.len() as f64;
        for &r in &[0.25, 0.5, 1.0, 2.0, 3.0] {
            let inside = parts.pos.iter().filter(|x| x.norm() < r).count() as f64;
            let expected = n * table.at(r / rs) / table.total();
            assert!(
                (inside - expected).abs() < 2.0,
                "r = {r}: {inside} vs {expected}"
            );
        }
        let total: f64 = parts.mass.iter().sum();
        let exact = 4.0 * PI * rs.powi(3) * p.density * LAMBDA_S * table.total();
        assert!((total / exact - 1.0).abs() < 1e-12);
        for i in (0..parts.len()).step_by(97) {
            let r = parts.pos[i].norm();
            let v_r = parts.vel[i].dot(&parts.pos[i]) / r;
            assert!((v_r + flow.speed(r)).abs() < 1e-12 * flow.speed(r));
            assert!((parts.vel[i].norm() - flow.speed(r)).abs() < 1e-12 * flow.speed(r));
        }
        let (worst, mean) =
            crate::ics::spherical::tests::kernel_density_error(&parts, 0.25, 1.5, |r| {
                flow.density(r)
            });
        println!("kernel density vs Bondi rho: worst bin {worst:.3}, mean {mean:.3}");
        assert!(
            mean.abs() < 0.04 && worst < 0.08,
            "worst {worst}, mean {mean}"
        );
    }

    #[test]
    fn bad_keys_are_named() {
        let iso = eos::Params {
            kind: eos::EosKind::Isothermal,
            ..eos::Params::default()
        };
        let bad = Params {
            density: 0.0,
            ..Params::default()
        };
        assert_eq!(bad.validate(3, &iso).unwrap_err().key, "ics.density");
        let adiabatic = eos::Params::default();
        assert_eq!(
            Params::default().validate(3, &adiabatic).unwrap_err().key,
            "eos.kind"
        );
        assert_eq!(
            Params::default().validate(2, &iso).unwrap_err().key,
            "simulation.dimensions"
        );
    }
}
