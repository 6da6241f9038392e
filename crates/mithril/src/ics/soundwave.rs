//! `ics.kind = "soundwave"`: a small-amplitude adiabatic (or isothermal) sound wave travelling
//! along +x through a uniform periodic medium, in 1, 2 or 3 dimensions.
//!
//! The box is filled with a lattice of density rho0 and each particle is moved along x so that
//! the density is exactly rho0 (1 + A cos(k s)), s = x - x_lo, k = 2 pi / lambda: the enclosed
//! mass per unit cross-section s + (A / k) sin(k s) of the perturbed medium is matched to the
//! unperturbed s0 (solved by bisection; |s - s0| <= A / k). The velocity is that of a wave
//! moving in +x, v_x = c delta (linearised continuity, Landau & Lifshitz 1987 sec. 64), and u
//! follows the isentrope u = u0 (rho / rho0)^(gamma - 1), u0 = c^2 / (gamma (gamma - 1)), or is
//! uniform for an isothermal EOS. The linear solution at any time is
//! [`crate::analysis::SoundWave`], built by [`Params::analytic`].

use serde::{Deserialize, Serialize};

use super::spherical::invert_increasing;
use super::{LatticeKind, box_volume, require_box, require_periodic};
use crate::analysis::SoundWave;
use crate::boundary;
use crate::config::{Invalid, check};
use crate::eos::{self, Eos};
use crate::math::Vector;
use crate::particles::Particles;

use std::f64::consts::PI;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Mean density rho0.
    pub density: f64,
    /// Sound speed c of the unperturbed medium (adiabatic c = sqrt(gamma P0 / rho0), or the
    /// isothermal c_s, which must then equal `eos.sound_speed`).
    pub sound_speed: f64,
    /// Relative density amplitude A, in (0, 1).
    pub amplitude: f64,
    /// Wavelength lambda along x; 0 = the box length along x.
    pub wavelength: f64,
    /// Particles along x across the box.
    pub resolution: usize,
    pub lattice: LatticeKind,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 1.0,
            sound_speed: 1.0,
            amplitude: 1e-3,
            wavelength: 0.0,
            resolution: 64,
            lattice: LatticeKind::Cubic,
        }
    }
}

impl Params {
    /// The wavelength in use: `wavelength`, or the box length `lx` along x when it is 0.
    pub fn lambda(&self, lx: f64) -> f64 {
        if self.wavelength > 0.0 {
            self.wavelength
        } else {
            lx
        }
    }

    /// The linear solution this initial state starts (phase zero at x = box_min_x, t = 0).
    /// `gamma` is the adiabatic index, 1 for an isothermal gas.
    pub fn analytic(&self, box_min_x: f64, box_max_x: f64, gamma: f64) -> SoundWave {
        SoundWave {
            density: self.density,
            sound_speed: self.sound_speed,
            amplitude: self.amplitude,
            wavelength: self.lambda(box_max_x - box_min_x),
            x0: box_min_x,
            gamma,
        }
    }

    pub fn validate(
        &self,
        dim: usize,
        boundary: &boundary::Params,
        eos: &eos::Params,
    ) -> Result<(), Invalid> {
        check(
            self.density > 0.0 && self.density.is_finite(),
            "ics.density",
            || format!("must be positive, got {}", self.density),
        )?;
        check(
            self.sound_speed > 0.0 && self.sound_speed.is_finite(),
            "ics.sound_speed",
            || format!("must be positive, got {}", self.sound_speed),
        )?;
        check(
            self.amplitude > 0.0 && self.amplitude < 1.0,
            "ics.amplitude",
            || format!("must lie in (0, 1), got {}", self.amplitude),
        )?;
        check(self.resolution >= 4, "ics.resolution", || {
            format!("must be at least 4, got {}", self.resolution)
        })?;
        check(
            self.wavelength >= 0.0 && self.wavelength.is_finite(),
            "ics.wavelength",
            || {
                format!(
                    "must be positive (or 0 = the box length), got {}",
                    self.wavelength
                )
            },
        )?;
        let (lo, hi) = require_box::<3>(boundary, "soundwave")?;
        require_periodic(boundary, dim, "soundwave")?;
        let lx = hi[0] - lo[0];
        super::check_periodic_wave(lx, self.lambda(lx), self.density, self.sound_speed, eos)?;
        Ok(())
    }
}

pub fn generate<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    let (lo, hi) = require_box::<D>(boundary, "soundwave").map_err(super::invalid_to_error)?;
    let lx = hi[0] - lo[0];
    let k = 2.0 * PI / p.lambda(lx);
    let (a, rho0, c) = (p.amplitude, p.density, p.sound_speed);
    let points = super::lattice::fill_box(lo, hi, p.resolution, p.lattice);
    let m = rho0 * box_volume(&lo, &hi) / points.len() as f64;
    let mut parts = Particles::with_capacity(points.len());
    for (id, x0) in points.iter().enumerate() {
        let s0 = x0[0] - lo[0];
        let s = invert_increasing(|s| s + a / k * (k * s).sin(), s0, s0 - a / k, s0 + a / k);
        let delta = a * (k * s).cos();
        let rho = rho0 * (1.0 + delta);
        let u = match *eos {
            // Isentropic: u = u0 (rho / rho0)^(gamma - 1), u0 = c^2 / (gamma (gamma - 1)).
            Eos::Adiabatic { gamma } => {
                c * c / (gamma * (gamma - 1.0)) * (1.0 + delta).powf(gamma - 1.0)
            }
            // u fixed, or set by the density.
            _ => eos.internal_energy(rho, rho * c * c),
        };
        let mut x = *x0;
        x[0] = lo[0] + s;
        let mut v = Vector::<D>::zero();
        // Travelling in +x: v_x = c delta.
        v[0] = c * delta;
        let h = eta * (m / rho).powf(1.0 / D as f64);
        parts.push(id as u64, m, x, v, u, h);
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::BoundaryKind;

    fn periodic_box(dim: usize, lo: f64, hi: f64) -> boundary::Params {
        boundary::Params {
            box_min: Some(vec![lo; dim]),
            box_max: Some(vec![hi; dim]),
            x: BoundaryKind::Periodic,
            y: BoundaryKind::Periodic,
            z: BoundaryKind::Periodic,
        }
    }

    /// (2/N) sum cos(k s), (2/N) sum sin(k s) over the particles: the density contrast of k.
    fn mode<const D: usize>(parts: &Particles<D>, lo: f64, k: f64) -> (f64, f64) {
        let n = parts.len() as f64;
        let c: f64 = parts.pos.iter().map(|x| (k * (x[0] - lo)).cos()).sum();
        let s: f64 = parts.pos.iter().map(|x| (k * (x[0] - lo)).sin()).sum();
        (2.0 * c / n, 2.0 * s / n)
    }

    fn check_state<const D: usize>(p: &Params, eos: &Eos, gamma: f64) {
        let b = periodic_box(D, -0.5, 0.5);
        p.validate(D, &b, &eos::Params::default()).unwrap();
        let parts = generate::<D>(p, &b, eos, 1.2).unwrap();
        let wave = p.analytic(-0.5, 0.5, gamma);
        let k = wave.wavenumber();
        let (a_cos, a_sin) = mode(&parts, -0.5, k);
        println!(
            "soundwave {D}D {:?} A = {}: measured mode {a_cos:.6e} (rel {:.2e}), sin {a_sin:.1e}",
            p.lattice,
            p.amplitude,
            a_cos / p.amplitude - 1.0
        );
        // The particle number density carries the mode A cos(k s) (to the lattice's
        // sampling of the displacement, O((k dx)^2)) and nothing in sin(k s) or at 2k.
        assert!((a_cos / p.amplitude - 1.0).abs() < 0.02, "mode {a_cos}");
        assert!(a_sin.abs() < 1e-3 * p.amplitude, "sin part {a_sin}");
        let (a2, _) = mode(&parts, -0.5, 2.0 * k);
        assert!(a2.abs() < 0.05 * p.amplitude, "2k mode {a2}");
        assert!((parts.total_mass() - p.density).abs() < 1e-12);
        assert!(parts.pos.iter().all(|x| x[0] >= -0.5 && x[0] < 0.5));
        let m = parts.mass[0];
        for i in 0..parts.len() {
            let x = parts.pos[i][0];
            // v_x = c delta at the particle; the transverse components are zero.
            assert!((parts.vel[i][0] - wave.velocity_at(x, 0.0)).abs() < 1e-12);
            assert!((1..D).all(|j| parts.vel[i][j] == 0.0));
            // P from u and the analytic density is the linear pressure to O(A^2).
            let rho = wave.density_at(x, 0.0);
            let pressure = eos.pressure(rho, parts.u[i]);
            let dp = (pressure - wave.pressure_at(x, 0.0)).abs();
            assert!(dp < 2.0 * p.amplitude.powi(2) * rho * p.sound_speed.powi(2));
            assert!((parts.h[i] - 1.2 * (m / rho).powf(1.0 / D as f64)).abs() < 1e-12);
        }
    }

    #[test]
    fn density_velocity_and_pressure_follow_the_linear_wave() {
        let gamma = 5.0 / 3.0;
        let adiabatic = Eos::Adiabatic { gamma };
        let p = Params {
            amplitude: 1e-2,
            resolution: 64,
            ..Default::default()
        };
        check_state::<1>(&p, &adiabatic, gamma);
        let p2 = Params {
            resolution: 32,
            lattice: LatticeKind::Hcp,
            amplitude: 1e-2,
            ..Default::default()
        };
        check_state::<2>(&p2, &adiabatic, gamma);
        let p3 = Params {
            resolution: 16,
            wavelength: 0.5,
            amplitude: 1e-3,
            sound_speed: 2.0,
            ..Default::default()
        };
        check_state::<3>(&p3, &adiabatic, gamma);
        let iso = Eos::Isothermal {
            sound_speed: 1.0,
            gamma,
        };
        check_state::<1>(&p, &iso, 1.0);
    }

    #[test]
    fn validation_names_the_key() {
        let b = periodic_box(2, 0.0, 1.0);
        let e = eos::Params::default();
        let bad = Params {
            wavelength: 0.3,
            ..Default::default()
        };
        assert_eq!(bad.validate(2, &b, &e).unwrap_err().key, "ics.wavelength");
        let bad = Params {
            amplitude: 0.0,
            ..Default::default()
        };
        assert_eq!(bad.validate(2, &b, &e).unwrap_err().key, "ics.amplitude");
        let mut open = b.clone();
        open.y = BoundaryKind::Open;
        let err = Params::default().validate(2, &open, &e).unwrap_err();
        assert_eq!(err.key, "boundary.y");
        // The z axis does not matter in 2D.
        let mut b2 = b.clone();
        b2.z = BoundaryKind::Open;
        Params::default().validate(2, &b2, &e).unwrap();
    }
}
