//! `ics.kind = "plummer"`: a Plummer (1911) sphere of equal-mass collisionless particles in
//! virial equilibrium, sampled as in Aarseth, Henon & Wielen (1974, A&A 37, 183; "AHW"),
//! G = 1, 3D only.
//!
//! Units: the scale radius a (`scale_radius`, default 1) and the mass M are free, so the
//! defaults give G = M = a = 1. The Henon (AHW) standard units with total energy E = -1/4 are
//! a = 3 pi / 16 (the Plummer energy is E = -3 pi G M^2 / (64 a); AHW 1974, appendix).
//!
//! The model is truncated at r_max (`r_max`, in units of a): positions follow a Plummer
//! sphere of mass M_P = M / mu(r_max), mu(x) = x^3 / (1 + x^2)^(3/2), cut at r_max, so the N
//! particles weigh M in total and the density and forces inside r_max are exactly Plummer's
//! (the removed outer shells exert no force inside). Sampling the enclosed-mass fraction
//! uniformly in [0, mu(r_max)) is the same as resampling every radius beyond r_max.
//! Velocities come from the isotropic distribution function f(E) ~ (-E)^(7/2) of the M_P
//! model. The result is shifted to the centre-of-mass frame in position and velocity.
//!
//! These particles are collisionless: u = 0, rho is the model density at the particle and h
//! the matching spacing eta (m / rho)^(1/3). The IC is meant for gravity-only runs
//! (`hydro.scheme = "none"`), not for SPH.

use serde::{Deserialize, Serialize};

use super::spherical::{not_3d, require_3d};
use crate::config::{Invalid, check};
use crate::math::{Random, Vector};
use crate::particles::Particles;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Number of particles N.
    pub particles: usize,
    /// Total mass M of the particles.
    pub mass: f64,
    /// Plummer scale radius a.
    pub scale_radius: f64,
    /// Truncation radius in units of a (inf = no truncation).
    pub r_max: f64,
    /// Seed of the random generator.
    pub seed: u64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            particles: 10_000,
            mass: 1.0,
            scale_radius: 1.0,
            r_max: 10.0,
            seed: 1,
        }
    }
}

impl Params {
    pub fn validate(&self, dim: usize) -> Result<(), Invalid> {
        require_3d(dim, "plummer")?;
        check(self.particles >= 2, "ics.particles", || {
            format!("must be at least 2, got {}", self.particles)
        })?;
        check(self.mass > 0.0 && self.mass.is_finite(), "ics.mass", || {
            format!("must be positive, got {}", self.mass)
        })?;
        check(
            self.scale_radius > 0.0 && self.scale_radius.is_finite(),
            "ics.scale_radius",
            || format!("must be positive, got {}", self.scale_radius),
        )?;
        check(self.r_max > 0.0, "ics.r_max", || {
            format!(
                "must be positive (in units of ics.scale_radius; inf = no truncation), got {}",
                self.r_max
            )
        })
    }
}

/// Enclosed-mass fraction M(r)/M of a Plummer sphere at x = r/a (Plummer 1911; AHW 1974, appendix).
pub fn mass_fraction(x: f64) -> f64 {
    if x.is_infinite() {
        return 1.0;
    }
    x * x * x / (1.0 + x * x).powf(1.5)
}

/// Plummer density rho(r) = 3 M / (4 pi a^3) (1 + r^2/a^2)^(-5/2) (Plummer 1911).
pub fn density(mass: f64, a: f64, r: f64) -> f64 {
    let x2 = (r / a).powi(2);
    3.0 * mass / (4.0 * std::f64::consts::PI * a.powi(3)) * (1.0 + x2).powf(-2.5)
}

/// Escape speed sqrt(-2 Phi) with Phi = -G M / sqrt(r^2 + a^2), G = 1 (AHW 1974, appendix).
pub fn escape_speed(mass: f64, a: f64, r: f64) -> f64 {
    (2.0 * mass).sqrt() * (r * r + a * a).powf(-0.25)
}

/// q = v / v_esc drawn from g(q) = q^2 (1 - q^2)^(7/2) by von Neumann rejection: accept X4
/// when 0.1 X5 < g(X4), since max g = g(sqrt(2/9)) = 0.092 < 0.1 (AHW 1974, appendix).
fn speed_fraction(rng: &mut Random) -> f64 {
    loop {
        let q = rng.uniform();
        let y = 0.1 * rng.uniform();
        if y < q * q * (1.0 - q * q).powf(3.5) {
            return q;
        }
    }
}

pub fn generate<const D: usize>(p: &Params, eta: f64) -> crate::error::Result<Particles<D>> {
    if D != 3 {
        return Err(not_3d::<D>("plummer"));
    }
    let n = p.particles;
    let a = p.scale_radius;
    let mu_max = mass_fraction(p.r_max);
    let model_mass = p.mass / mu_max;
    let m = p.mass / n as f64;
    let mut rng = Random::new(p.seed);
    let mut pos = Vec::with_capacity(n);
    let mut vel = Vec::with_capacity(n);
    for _ in 0..n {
        // Radius from the enclosed-mass fraction X1: r = a (X1^(-2/3) - 1)^(-1/2)
        // (AHW 1974, appendix).
        let x1 = mu_max * rng.uniform();
        let r = a / (x1.powf(-2.0 / 3.0) - 1.0).sqrt();
        let dir = rng.unit_vector_3d();
        let v = speed_fraction(&mut rng) * escape_speed(model_mass, a, r);
        let vdir = rng.unit_vector_3d();
        pos.push(Vector(dir) * r);
        vel.push(Vector(vdir) * v);
    }
    // Centre-of-mass frame (equal masses: plain means).
    let inv = 1.0 / n as f64;
    let x_cm = pos.iter().fold(Vector::<3>::zero(), |s, x| s + *x) * inv;
    let v_cm = vel.iter().fold(Vector::<3>::zero(), |s, v| s + *v) * inv;
    let mut parts = Particles::with_capacity(n);
    for (id, (x, v)) in pos.iter().zip(&vel).enumerate() {
        let x = *x - x_cm;
        let v = *v - v_cm;
        let rho = density(model_mass, a, x.norm());
        let h = eta * (m / rho).cbrt();
        parts.push(
            id as u64,
            m,
            Vector::from_slice(&x.0),
            Vector::from_slice(&v.0),
            0.0,
            h,
        );
        parts.rho[id] = rho;
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Particles<3> {
        generate::<3>(&Params::default(), 1.2).unwrap()
    }

    #[test]
    fn radii_follow_the_plummer_mass_profile() {
        let parts = sample();
        let n = parts.len();
        assert_eq!(n, 10_000);
        let mut r: Vec<f64> = parts.pos.iter().map(|x| x.norm()).collect();
        r.sort_by(f64::total_cmp);
        // Kolmogorov-Smirnov distance to the truncated profile mu(r) / mu(r_max).
        let mu_max = mass_fraction(10.0);
        let mut d: f64 = 0.0;
        for (k, rk) in r.iter().enumerate() {
            let model = mass_fraction(*rk) / mu_max;
            d = d.max((model - k as f64 / n as f64).abs());
            d = d.max((model - (k + 1) as f64 / n as f64).abs());
        }
        println!(
            "Plummer KS distance {d:.5} (limit {:.5})",
            1.5 / (n as f64).sqrt()
        );
        assert!(d < 1.5 / (n as f64).sqrt(), "KS distance {d}");
        // The truncation holds (up to the centre-of-mass shift).
        assert!(r[n - 1] < 10.0 + 0.1);
    }

    /// Kinetic energy T and the direct unsoftened pair sum W (G = 1).
    fn energies(parts: &Particles<3>) -> (f64, f64) {
        let n = parts.len();
        let kinetic: f64 = (0..n)
            .map(|i| 0.5 * parts.mass[i] * parts.vel[i].norm2())
            .sum();
        let potential: f64 = (0..n)
            .map(|i| {
                let xi = parts.pos[i];
                let mut w = 0.0;
                for j in i + 1..n {
                    w -= parts.mass[i] * parts.mass[j] / (parts.pos[j] - xi).norm();
                }
                w
            })
            .sum();
        (kinetic, potential)
    }

    #[test]
    fn sphere_is_in_virial_equilibrium() {
        let (kinetic, potential) = energies(&sample());
        let ratio = 2.0 * kinetic / potential.abs();
        // The truncated model's W = -G int_0^r_max M(<r) dM / r (midpoint rule), with the
        // profile of mass M_P = M / mu(r_max); untruncated it would be -3 pi G M^2 / (32 a)
        // (Plummer 1911).
        let model_mass = 1.0 / mass_fraction(10.0);
        let steps = 100_000;
        let dr = 10.0 / steps as f64;
        let w_model: f64 = (0..steps)
            .map(|k| {
                let r = (k as f64 + 0.5) * dr;
                let dm = 4.0 * std::f64::consts::PI * r * r * density(model_mass, 1.0, r) * dr;
                -model_mass * mass_fraction(r) * dm / r
            })
            .sum();
        let w_untruncated = -3.0 * std::f64::consts::PI / 32.0;
        println!(
            "Plummer 2T/|W| = {ratio:.4}, W = {potential:.4} (model {w_model:.4}, untruncated {w_untruncated:.4})"
        );
        assert!((ratio - 1.0).abs() < 0.05, "virial ratio {ratio}");
        assert!(
            (potential / w_model - 1.0).abs() < 0.03,
            "W = {potential} vs {w_model}"
        );
    }

    #[test]
    fn henon_units_have_energy_minus_a_quarter() {
        // a = 3 pi / 16 without truncation: E = -3 pi G M^2 / (64 a) = -1/4 (AHW standard units).
        let p = Params {
            scale_radius: 3.0 * std::f64::consts::PI / 16.0,
            r_max: f64::INFINITY,
            seed: 5,
            ..Default::default()
        };
        let (kinetic, potential) = energies(&generate::<3>(&p, 1.2).unwrap());
        let e = kinetic + potential;
        println!(
            "Plummer in Henon units: E = {e:.4}, 2T/|W| = {:.4}",
            2.0 * kinetic / potential.abs()
        );
        assert!((e + 0.25).abs() < 0.05 * 0.25, "E = {e}");
        assert!(generate::<2>(&Params::default(), 1.2).is_err());
    }

    #[test]
    fn centre_of_mass_is_at_rest_at_the_origin() {
        let parts = sample();
        let m: f64 = parts.total_mass();
        assert!((m - 1.0).abs() < 1e-12);
        let mut x = Vector::<3>::zero();
        let mut v = Vector::<3>::zero();
        for i in 0..parts.len() {
            x += parts.pos[i] * parts.mass[i];
            v += parts.vel[i] * parts.mass[i];
        }
        assert!(x.norm() < 1e-12 && v.norm() < 1e-12, "{x:?} {v:?}");
        assert!(parts.u.iter().all(|u| *u == 0.0));
        assert!(
            parts
                .rho
                .iter()
                .zip(&parts.h)
                .all(|(r, h)| *r > 0.0 && *h > 0.0)
        );
    }

    #[test]
    fn speeds_are_bound_and_seeds_reproduce() {
        let a = sample();
        // Bound in the model potential (before the tiny centre-of-mass shift: 1% slack).
        let model_mass = 1.0 / mass_fraction(10.0);
        for i in 0..a.len() {
            let r = a.pos[i].norm();
            assert!(a.vel[i].norm() < 1.01 * escape_speed(model_mass, 1.0, r) + 0.01);
        }
        let b = sample();
        assert_eq!(a.pos, b.pos);
        let c = generate::<3>(
            &Params {
                seed: 2,
                ..Default::default()
            },
            1.2,
        )
        .unwrap();
        assert_ne!(a.pos[0], c.pos[0]);
    }
}
