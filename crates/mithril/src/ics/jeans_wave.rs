//! `ics.kind = "jeans_wave"`: a small plane density wave in a uniform periodic medium, the
//! Jeans (1902) instability test. G = 1, 3D only, periodic on every axis.
//!
//! The box is filled with a lattice of density rho0 and every particle is moved along x so that
//! the density is exactly rho0 (1 + A cos(k (x - x_lo))), k = 2 pi / lambda: the enclosed mass
//! rho0 [s + (A / k) sin(k s)], s = x - x_lo, of the perturbed medium is matched to the
//! unperturbed rho0 s0 (solved for s by bisection). lambda must divide the box length along x.
//!
//! Linear theory (Jeans 1902) gives
//! delta ~ exp(+-i omega t) with omega^2 = c_s^2 k^2 - 4 pi G rho0: oscillation for k above the
//! Jeans wavenumber k_J = sqrt(4 pi G rho0) / c_s, exponential growth at the rate
//! sqrt(4 pi G rho0 - c_s^2 k^2) below it (`jeans_growth_rate`). `sound_speed` is the speed
//! of the linear waves: with `eos.kind = "isothermal"` it must equal `eos.sound_speed`; with an
//! adiabatic EOS it is the adiabatic c = sqrt(gamma P0 / rho0), u0 = c^2 / (gamma (gamma - 1)),
//! and u follows the wave isentropically, u = u0 (rho / rho0)^(gamma - 1).
//!
//! The gas starts at rest (a standing wave delta = A cos(omega t) cos(k x), or A cosh(...) when
//! unstable), or with `growing_mode = true` in the pure growing mode of an unstable wave,
//! v_x = -(Gamma A / k) sin(k (x - x_lo)) from continuity, d(delta)/dt = -dv_x/dx.

use serde::{Deserialize, Serialize};

use super::spherical::{invert_increasing, not_3d, require_3d};
use super::{LatticeKind, box_volume, require_box};
use crate::boundary::{self, BoundaryKind};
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
    /// Sound speed of the linear waves (isothermal c_s, or adiabatic c).
    pub sound_speed: f64,
    /// Relative density amplitude A, in [0, 1).
    pub amplitude: f64,
    /// Wavelength lambda along x; 0 = the box length along x.
    pub wavelength: f64,
    /// Particles along x across the box.
    pub resolution: usize,
    pub lattice: LatticeKind,
    /// Start in the growing mode (Jeans-unstable waves only) instead of at rest.
    pub growing_mode: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 1.0,
            sound_speed: 1.0,
            amplitude: 0.01,
            wavelength: 0.0,
            resolution: 32,
            lattice: LatticeKind::Cubic,
            growing_mode: false,
        }
    }
}

/// omega^2 = 4 pi G rho0 - c_s^2 k^2 (Jeans 1902), G = 1, in the sign convention where a
/// positive value is a growth rate squared and a negative one minus an oscillation frequency
/// squared.
pub fn jeans_omega_squared(rho0: f64, cs: f64, k: f64) -> f64 {
    4.0 * PI * rho0 - cs * cs * k * k
}

/// Growth rate sqrt(4 pi G rho0 - c_s^2 k^2) of a Jeans-unstable wave (G = 1); `None` when
/// the wave is stable (it then oscillates at sqrt(c_s^2 k^2 - 4 pi G rho0)).
pub fn jeans_growth_rate(rho0: f64, cs: f64, k: f64) -> Option<f64> {
    let w2 = jeans_omega_squared(rho0, cs, k);
    (w2 > 0.0).then(|| w2.sqrt())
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

    pub fn validate(
        &self,
        dim: usize,
        boundary: &boundary::Params,
        eos: &eos::Params,
    ) -> Result<(), Invalid> {
        require_3d(dim, "jeans_wave")?;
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
            (0.0..1.0).contains(&self.amplitude),
            "ics.amplitude",
            || format!("must lie in [0, 1), got {}", self.amplitude),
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
        let (lo, hi) = require_box::<3>(boundary, "jeans_wave")?;
        for (axis, kind) in ["x", "y", "z"].iter().zip(boundary.kinds()) {
            check(
                kind == BoundaryKind::Periodic,
                &format!("boundary.{axis}"),
                || {
                    format!(
                        "ics.kind = \"jeans_wave\" needs a periodic box: set boundary.{axis} = \"periodic\""
                    )
                },
            )?;
        }
        let lx = hi[0] - lo[0];
        super::check_periodic_wave(lx, self.lambda(lx), self.density, self.sound_speed, eos)?;
        if self.growing_mode {
            let k = 2.0 * PI / self.lambda(lx);
            check(
                jeans_growth_rate(self.density, self.sound_speed, k).is_some(),
                "ics.growing_mode",
                || {
                    format!(
                        "the wave is Jeans-stable (c_s^2 k^2 = {:.4} >= 4 pi G rho0 = {:.4}), so it has no growing mode",
                        (self.sound_speed * k).powi(2),
                        4.0 * PI * self.density
                    )
                },
            )?;
        }
        Ok(())
    }
}

pub fn generate<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    if D != 3 {
        return Err(not_3d::<D>("jeans_wave"));
    }
    let (lo, hi) = require_box::<3>(boundary, "jeans_wave").map_err(super::invalid_to_error)?;
    let lx = hi[0] - lo[0];
    let k = 2.0 * PI / p.lambda(lx);
    let a = p.amplitude;
    let rho0 = p.density;
    let c = p.sound_speed;
    let points = super::lattice::fill_box(lo, hi, p.resolution, p.lattice);
    let m = rho0 * box_volume(&lo, &hi) / points.len() as f64;
    let growth = if p.growing_mode {
        jeans_growth_rate(rho0, c, k).unwrap_or(0.0)
    } else {
        0.0
    };
    let mut parts = Particles::with_capacity(points.len());
    for (id, x0) in points.iter().enumerate() {
        // Enclosed mass per unit area: s + (A/k) sin(k s) = s0, and |s - s0| <= A/k.
        let s0 = x0[0] - lo[0];
        let s = invert_increasing(|s| s + a / k * (k * s).sin(), s0, s0 - a / k, s0 + a / k);
        let delta = a * (k * s).cos();
        let rho = rho0 * (1.0 + delta);
        let u = match *eos {
            // Isentropic: u = u0 (rho/rho0)^(gamma-1), u0 = c^2 / (gamma (gamma - 1)).
            Eos::Adiabatic { gamma } => {
                c * c / (gamma * (gamma - 1.0)) * (1.0 + delta).powf(gamma - 1.0)
            }
            // u fixed, or set by the density.
            _ => eos.internal_energy(rho, rho * c * c),
        };
        let mut x = *x0;
        x[0] = lo[0] + s;
        let mut v = Vector::<3>::zero();
        // Growing mode: v_x = -(Gamma A / k) sin(k s).
        v[0] = -growth * a / k * (k * s).sin();
        let h = eta * (m / rho).cbrt();
        parts.push(
            id as u64,
            m,
            Vector::from_slice(&x.0),
            Vector::from_slice(&v.0),
            u,
            h,
        );
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn periodic_box(lo: f64, hi: f64) -> boundary::Params {
        boundary::Params {
            box_min: Some(vec![lo; 3]),
            box_max: Some(vec![hi; 3]),
            x: BoundaryKind::Periodic,
            y: BoundaryKind::Periodic,
            z: BoundaryKind::Periodic,
        }
    }

    /// The cos and sin Fourier amplitudes (2/N) sum cos(k s), (2/N) sum sin(k s) of the
    /// particle positions, s = x - x_lo: the density contrast of the mode k.
    fn mode(parts: &Particles<3>, lo: f64, k: f64) -> (f64, f64) {
        let n = parts.len() as f64;
        let c: f64 = parts.pos.iter().map(|x| (k * (x[0] - lo)).cos()).sum();
        let s: f64 = parts.pos.iter().map(|x| (k * (x[0] - lo)).sin()).sum();
        (2.0 * c / n, 2.0 * s / n)
    }

    #[test]
    fn fourier_mode_of_the_positions_is_the_amplitude() {
        let eos = Eos::Isothermal {
            sound_speed: 1.0,
            gamma: 5.0 / 3.0,
        };
        let cases = [
            (LatticeKind::Cubic, 0.0, 0.01, 32),
            (LatticeKind::Hcp, 0.0, 0.01, 24),
            (LatticeKind::Cubic, 0.5, 0.1, 32),
        ];
        for (lattice, wavelength, amplitude, resolution) in cases {
            let p = Params {
                lattice,
                wavelength,
                amplitude,
                resolution,
                ..Default::default()
            };
            let b = periodic_box(-0.5, 0.5);
            p.validate(3, &b, &eos::Params::default()).unwrap();
            let parts = generate::<3>(&p, &b, &eos, 1.2).unwrap();
            let k = 2.0 * PI / p.lambda(1.0);
            let (a_cos, a_sin) = mode(&parts, -0.5, k);
            println!(
                "Jeans {lattice:?} lambda = {}, A = {amplitude}: measured {a_cos:.6e} (rel {:.2e}), sin part {a_sin:.1e}",
                p.lambda(1.0),
                a_cos / amplitude - 1.0
            );
            assert!((a_cos / amplitude - 1.0).abs() < 0.05, "measured {a_cos}");
            assert!(a_sin.abs() < 1e-3 * amplitude, "sin part {a_sin}");
            // Mass rho0 V, particles inside the box, other modes absent.
            assert!((parts.total_mass() - 1.0).abs() < 1e-12);
            assert!(parts.pos.iter().all(|x| x[0] >= -0.5 && x[0] < 0.5));
            let (other, _) = mode(&parts, -0.5, 3.0 * k);
            assert!(other.abs() < 0.05 * amplitude, "3k mode {other}");
        }
    }

    #[test]
    fn growth_rate_and_growing_mode() {
        // rho0 = 1, c_s = 0.25, k = 2 pi: Gamma^2 = 4 pi - pi^2 / 4.
        let k = 2.0 * PI;
        let g = jeans_growth_rate(1.0, 0.25, k).unwrap();
        assert!((g * g - (4.0 * PI - PI * PI / 4.0)).abs() < 1e-12);
        assert!(jeans_growth_rate(1.0, 1.0, k).is_none());
        // The Jeans length: marginal at c_s k = sqrt(4 pi G rho0).
        assert!(jeans_omega_squared(1.0, (4.0 * PI).sqrt() / k, k).abs() < 1e-12);

        let p = Params {
            sound_speed: 0.25,
            growing_mode: true,
            ..Default::default()
        };
        let b = periodic_box(0.0, 1.0);
        let eos = Eos::Adiabatic { gamma: 5.0 / 3.0 };
        let parts = generate::<3>(&p, &b, &eos, 1.2).unwrap();
        // v_x = -(Gamma A / k) sin(k x): its sin amplitude, and continuity at t = 0.
        let n = parts.len() as f64;
        let vs: f64 = (0..parts.len())
            .map(|i| parts.vel[i][0] * (k * parts.pos[i][0]).sin())
            .sum::<f64>()
            * 2.0
            / n;
        let expect = -g * p.amplitude / k;
        assert!(
            (vs / expect - 1.0).abs() < 0.01,
            "velocity amplitude {vs} vs {expect}"
        );
        // Isentropic u: P / rho^gamma = (gamma - 1) u / rho^(gamma - 1) is uniform, and the
        // mean sound speed is c.
        let gamma = 5.0 / 3.0;
        let m = parts.mass[0];
        let dx: f64 = 1.0 / 32.0;
        for i in 0..parts.len() {
            let s = parts.pos[i][0];
            let rho = 1.0 + p.amplitude * (k * s).cos();
            let entropy = (gamma - 1.0) * parts.u[i] / rho.powf(gamma - 1.0);
            assert!((entropy - 0.0625 / gamma).abs() < 1e-12, "{entropy}");
            assert!((parts.h[i] - 1.2 * (m / rho).cbrt()).abs() < 1e-12);
        }
        assert!((m - dx.powi(3)).abs() < 1e-15);
    }
}
