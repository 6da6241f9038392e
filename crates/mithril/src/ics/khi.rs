//! `ics.kind = "khi"`: the Kelvin-Helmholtz instability with a smoothed interface, the setup of
//! McNally, Lyra & Passy (2012), in a 2D periodic box.
//!
//! Density and x-velocity follow McNally et al. (2012), eqs. 1-4, with y measured from the box
//! bottom, Ly the box height, L the smoothing length of the layers and q_m = (q1 - q2) / 2:
//!   q = q1 - q_m exp((y - Ly/4) / L)      for y < Ly/4
//!   q = q2 + q_m exp((Ly/4 - y) / L)      for Ly/4 <= y < Ly/2
//!   q = q2 + q_m exp((y - 3Ly/4) / L)     for Ly/2 <= y < 3Ly/4
//!   q = q1 - q_m exp((3Ly/4 - y) / L)     for y >= 3Ly/4
//! for q = rho (rho1 outside, rho2 = contrast rho1 in the middle band) and q = v_x (U1, U2);
//! uniform pressure P, and the seed v_y = A sin(2 pi n x / Lx) (McNally: A = 0.01, n = 2).
//!
//! Particles sit in rows along x. The rows are spaced in y as rho^(-1/2) and each row holds
//! round(rho^(1/2) ...) particles, so the spacing is close to isotropic at every density; the
//! particles of a row share the mass of its band of the exact profile (masses differ between
//! rows only by the rounding of the row counts, a fraction of a per cent at 128 particles).

use serde::{Deserialize, Serialize};

use super::require_box;
use super::require_periodic;
use crate::boundary;
use crate::config::{Invalid, check};
use crate::eos::{self, Eos};
use crate::math::Vector;
use crate::particles::Particles;

use std::f64::consts::PI;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Density rho1 of the outer fluid (the two bands near y = 0 and y = Ly).
    pub density: f64,
    /// rho2 / rho1, the density of the middle band over the outer one.
    pub contrast: f64,
    /// x-velocity U1 of the outer fluid.
    pub velocity_outer: f64,
    /// x-velocity U2 of the middle band.
    pub velocity_inner: f64,
    /// Uniform pressure.
    pub pressure: f64,
    /// Smoothing length L of the interface layers.
    pub smoothing: f64,
    /// Amplitude A of the v_y seed.
    pub perturbation: f64,
    /// Number n of wavelengths of the seed across the box (k = 2 pi n / Lx).
    pub mode: usize,
    /// Particles along x in the outer fluid (the middle band has sqrt(contrast) times more).
    pub resolution: usize,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 1.0,
            contrast: 2.0,
            velocity_outer: 0.5,
            velocity_inner: -0.5,
            pressure: 2.5,
            smoothing: 0.025,
            perturbation: 0.01,
            mode: 2,
            resolution: 128,
        }
    }
}

/// McNally et al. (2012) eqs. 1-4: the smoothed profile of q (q1 outside, q2 in the middle
/// band) at height y above the box bottom, box height ly, layer smoothing l.
pub fn profile(y: f64, ly: f64, q1: f64, q2: f64, l: f64) -> f64 {
    let qm = 0.5 * (q1 - q2);
    let (a, b) = (0.25 * ly, 0.75 * ly);
    if y < a {
        q1 - qm * ((y - a) / l).exp()
    } else if y < 0.5 * ly {
        q2 + qm * ((a - y) / l).exp()
    } else if y < b {
        q2 + qm * ((y - b) / l).exp()
    } else {
        q1 - qm * ((b - y) / l).exp()
    }
}

impl Params {
    pub fn rho(&self, y: f64, ly: f64) -> f64 {
        profile(
            y,
            ly,
            self.density,
            self.density * self.contrast,
            self.smoothing,
        )
    }

    pub fn v_x(&self, y: f64, ly: f64) -> f64 {
        profile(
            y,
            ly,
            self.velocity_outer,
            self.velocity_inner,
            self.smoothing,
        )
    }

    pub fn validate(
        &self,
        dim: usize,
        boundary: &boundary::Params,
        eos: &eos::Params,
    ) -> Result<(), Invalid> {
        check(dim == 2, "simulation.dimensions", || {
            format!("ics.kind = \"khi\" is a 2D problem, got dimensions = {dim}")
        })?;
        check(eos.kind == eos::EosKind::Adiabatic, "eos.kind", || {
            "ics.kind = \"khi\" needs an adiabatic EOS".into()
        })?;
        for (key, v) in [
            ("ics.density", self.density),
            ("ics.contrast", self.contrast),
            ("ics.pressure", self.pressure),
            ("ics.smoothing", self.smoothing),
        ] {
            check(v > 0.0 && v.is_finite(), key, || {
                format!("must be positive, got {v}")
            })?;
        }
        for (key, v) in [
            ("ics.velocity_outer", self.velocity_outer),
            ("ics.velocity_inner", self.velocity_inner),
            ("ics.perturbation", self.perturbation),
        ] {
            check(v.is_finite(), key, || format!("must be finite, got {v}"))?;
        }
        check(self.mode >= 1, "ics.mode", || "must be at least 1".into())?;
        check(self.resolution >= 8, "ics.resolution", || {
            format!("must be at least 8, got {}", self.resolution)
        })?;
        let (lo, hi) = require_box::<2>(boundary, "khi")?;
        require_periodic(boundary, dim, "khi")?;
        let ly = hi[1] - lo[1];
        check(self.smoothing <= ly / 16.0, "ics.smoothing", || {
            format!(
                "must be at most Ly/16 = {} so the layers stay apart, got {}",
                ly / 16.0,
                self.smoothing
            )
        })
    }
}

pub fn generate<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    if D != 2 {
        return Err(crate::error::Error::Ics(format!(
            "ics.kind = \"khi\" is 2D, the run is {D}D"
        )));
    }
    let (lo, hi) = require_box::<D>(boundary, "khi").map_err(super::invalid_to_error)?;
    let (lx, ly) = (hi[0] - lo[0], hi[1] - lo[1]);
    // Tabulate phi(y) = int_0^y sqrt(rho) dy and mu(y) = int_0^y rho dy (trapezoid rule, fine
    // enough to resolve L by hundreds of points).
    let n_tab = ((ly / p.smoothing) * 400.0).ceil().max(4000.0) as usize;
    let dy = ly / n_tab as f64;
    let mut phi = vec![0.0; n_tab + 1];
    let mut mu = vec![0.0; n_tab + 1];
    for j in 0..n_tab {
        let (r0, r1) = (p.rho(j as f64 * dy, ly), p.rho((j + 1) as f64 * dy, ly));
        phi[j + 1] = phi[j] + 0.5 * (r0.sqrt() + r1.sqrt()) * dy;
        mu[j + 1] = mu[j] + 0.5 * (r0 + r1) * dy;
    }
    // y where the tabulated, increasing `f` reaches `target` (linear interpolation).
    let invert = |f: &[f64], target: f64| -> f64 {
        let j = f.partition_point(|v| *v < target).clamp(1, n_tab);
        let t = (target - f[j - 1]) / (f[j] - f[j - 1]);
        (j as f64 - 1.0 + t) * dy
    };
    let at = |f: &[f64], y: f64| -> f64 {
        let x = (y / dy).clamp(0.0, n_tab as f64);
        let j = (x.floor() as usize).min(n_tab - 1);
        f[j] + (x - j as f64) * (f[j + 1] - f[j])
    };
    // Rows per unit of phi: s = resolution / (Lx sqrt(rho1)), so that the outer fluid has
    // `resolution` particles per row and rows one x-spacing apart. An even count keeps the
    // alternate-row offset periodic.
    let s = p.resolution as f64 / (lx * p.density.sqrt());
    let rows = (((s * phi[n_tab]) / 2.0).round() as usize * 2).max(2);
    let mut parts = Particles::with_capacity((rows as f64 * s * lx * 2.0) as usize);
    let k = 2.0 * PI * p.mode as f64 / lx;
    for j in 0..rows {
        let y = invert(&phi, (j as f64 + 0.5) / rows as f64 * phi[n_tab]);
        let (y_a, y_b) = (
            invert(&phi, j as f64 / rows as f64 * phi[n_tab]),
            invert(&phi, (j + 1) as f64 / rows as f64 * phi[n_tab]),
        );
        let rho = p.rho(y, ly);
        let nx = ((s * rho.sqrt() * lx).round() as usize).max(1);
        // The row carries the exact mass of its band [y_a, y_b].
        let m = (at(&mu, y_b) - at(&mu, y_a)) * lx / nx as f64;
        let h = eta * (m / rho).sqrt();
        let u = eos.internal_energy(rho, p.pressure);
        let shift = if j % 2 == 1 { 0.5 } else { 0.0 };
        for i in 0..nx {
            let x = (i as f64 + 0.25 + shift) * lx / nx as f64;
            let mut pos = Vector::<D>::zero();
            pos[0] = lo[0] + x;
            pos[1] = lo[1] + y;
            let mut v = Vector::<D>::zero();
            v[0] = p.v_x(y, ly);
            // The seed, McNally et al. (2012) eq. 5 with k = 2 pi n / Lx.
            v[1] = p.perturbation * (k * x).sin();
            let id = parts.len() as u64;
            parts.push(id, m, pos, v, u, h);
        }
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::khi::khi_mode_amplitude;
    use crate::boundary::BoundaryKind;

    fn unit_box() -> boundary::Params {
        boundary::Params {
            box_min: Some(vec![0.0, 0.0]),
            box_max: Some(vec![1.0, 1.0]),
            x: BoundaryKind::Periodic,
            y: BoundaryKind::Periodic,
            z: BoundaryKind::Open,
        }
    }

    fn check_contrast(contrast: f64, resolution: usize) {
        let gamma = 5.0 / 3.0;
        let eos = Eos::Adiabatic { gamma };
        let b = unit_box();
        let p = Params {
            contrast,
            resolution,
            ..Default::default()
        };
        p.validate(2, &b, &eos::Params::default()).unwrap();
        let parts = generate::<2>(&p, &b, &eos, 1.2).unwrap();
        // Total mass is the integral of the profile: (1 + contrast) / 2 up to e^(-10) terms.
        let total = parts.total_mass();
        assert!(
            (total - 0.5 * (1.0 + contrast)).abs() < 1e-3,
            "mass {total}"
        );
        // Mass below height y against the profile's integral Lx int_0^y rho: each row carries
        // its band's exact mass, so they differ by at most one row's mass (at most
        // resolution sqrt(contrast) particles of mass ~1/resolution^2) at any y.
        let mut ys: Vec<(f64, f64)> = (0..parts.len())
            .map(|i| (parts.pos[i][1], parts.mass[i]))
            .collect();
        ys.sort_by(|a, b| a.0.total_cmp(&b.0));
        let row_mass = contrast.sqrt() / resolution as f64;
        let (mut below, mut exact, mut worst, mut k) = (0.0, 0.0, 0.0f64, 0usize);
        let nq = 2000;
        for q in 0..nq {
            let y = (q + 1) as f64 / nq as f64;
            while k < ys.len() && ys[k].0 < y {
                below += ys[k].1;
                k += 1;
            }
            let ym = (q as f64 + 0.5) / nq as f64;
            exact += p.rho(ym, 1.0) / nq as f64;
            worst = worst.max((below - exact).abs());
        }
        println!(
            "KHI contrast {contrast}, resolution {resolution}: {} particles, worst cumulative mass error {worst:.2e} (row mass {row_mass:.2e})",
            parts.len()
        );
        assert!(worst < 1.1 * row_mass, "cumulative mass error {worst}");
        // Masses equal to the rounding of the row counts; isotropic spacing at both densities.
        let (mmin, mmax) = parts
            .mass
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), m| (a.min(*m), b.max(*m)));
        assert!(mmax / mmin - 1.0 < 2.0 / resolution as f64 * contrast.sqrt() + 1e-3);
        for i in 0..parts.len() {
            let (x, y) = (parts.pos[i][0], parts.pos[i][1]);
            assert!((parts.vel[i][0] - p.v_x(y, 1.0)).abs() < 1e-14);
            assert!((parts.vel[i][1] - 0.01 * (4.0 * PI * x).sin()).abs() < 1e-14);
            assert!((eos.pressure(p.rho(y, 1.0), parts.u[i]) - 2.5).abs() < 1e-12);
        }
        // The seeded mode, measured as McNally et al. do, is the amplitude A.
        let vol: Vec<f64> = (0..parts.len())
            .map(|i| parts.mass[i] / p.rho(parts.pos[i][1], 1.0))
            .collect();
        let m = khi_mode_amplitude(
            &parts.pos,
            &parts.vel,
            &vol,
            Vector([0.0, 0.0]),
            Vector([1.0, 1.0]),
            2,
        );
        assert!((m / 0.01 - 1.0).abs() < 0.02, "mode amplitude {m}");
    }

    #[test]
    fn density_velocity_and_seed_follow_mcnally_2012() {
        // The profile itself: rho1 far outside, rho2 in the middle, the mean at y = Ly/4.
        let p = Params::default();
        assert!((p.rho(0.0, 1.0) - 1.0).abs() < 1e-4);
        assert!((p.rho(0.5, 1.0) - 2.0).abs() < 1e-4);
        assert!((p.rho(0.25, 1.0) - 1.5).abs() < 1e-15);
        assert!((p.rho(0.75, 1.0) - 1.5).abs() < 1e-15);
        assert!((p.v_x(0.25, 1.0)).abs() < 1e-15);
        assert!((p.rho(0.25 + 0.025, 1.0) - (2.0 - 0.5 * (-1f64).exp())).abs() < 1e-14);
        check_contrast(2.0, 128);
        check_contrast(8.0, 64);
    }

    #[test]
    fn validation_names_the_key() {
        let b = unit_box();
        let e = eos::Params::default();
        let bad = Params {
            contrast: 0.0,
            ..Default::default()
        };
        assert_eq!(bad.validate(2, &b, &e).unwrap_err().key, "ics.contrast");
        let bad = Params {
            smoothing: 0.1,
            ..Default::default()
        };
        assert_eq!(bad.validate(2, &b, &e).unwrap_err().key, "ics.smoothing");
        assert_eq!(
            Params::default().validate(3, &b, &e).unwrap_err().key,
            "simulation.dimensions"
        );
    }
}
