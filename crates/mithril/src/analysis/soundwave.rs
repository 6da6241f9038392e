//! Linear adiabatic (or isothermal) sound wave travelling along +x in a uniform medium.
//!
//! Linearised Euler equations (Landau & Lifshitz 1987, Fluid Mechanics, sec. 64): a travelling
//! wave of relative amplitude A,
//!   delta(x, t) = A cos(k (x - x0) - omega t),   omega = c k,
//!   rho = rho0 (1 + delta),  v_x = c delta,  P = P0 + c^2 rho0 delta,
//! with c^2 = gamma P0 / rho0 (adiabatic) or c^2 = P0 / rho0 (isothermal). For an adiabatic gas
//! the specific internal energy follows the isentrope, u = u0 (1 + (gamma - 1) delta) to first
//! order. Errors of the linear solution are O(A^2).

use std::f64::consts::PI;

/// A travelling linear sound wave; `x0` is where the phase is zero at t = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoundWave {
    pub density: f64,
    pub sound_speed: f64,
    pub amplitude: f64,
    pub wavelength: f64,
    pub x0: f64,
    /// Adiabatic index; 1 for an isothermal gas (u then stays uniform).
    pub gamma: f64,
}

impl SoundWave {
    /// Wavenumber k = 2 pi / lambda.
    pub fn wavenumber(&self) -> f64 {
        2.0 * PI / self.wavelength
    }

    /// Period lambda / c.
    pub fn period(&self) -> f64 {
        self.wavelength / self.sound_speed
    }

    /// delta(x, t) = A cos(k (x - x0) - c k t).
    pub fn delta(&self, x: f64, t: f64) -> f64 {
        let k = self.wavenumber();
        self.amplitude * (k * (x - self.x0) - self.sound_speed * k * t).cos()
    }

    /// rho0 (1 + delta).
    pub fn density_at(&self, x: f64, t: f64) -> f64 {
        self.density * (1.0 + self.delta(x, t))
    }

    /// v_x = c delta.
    pub fn velocity_at(&self, x: f64, t: f64) -> f64 {
        self.sound_speed * self.delta(x, t)
    }

    /// P0 + c^2 rho0 delta, with P0 = rho0 c^2 / gamma.
    pub fn pressure_at(&self, x: f64, t: f64) -> f64 {
        let c2 = self.sound_speed * self.sound_speed;
        self.density * c2 * (1.0 / self.gamma + self.delta(x, t))
    }

    /// The mean of abs(v_x - c delta) over particles at positions `pos` with velocities `vel`
    /// at time t, in units of the velocity amplitude c A.
    pub fn l1_velocity<const D: usize>(
        &self,
        pos: &[crate::math::Vector<D>],
        vel: &[crate::math::Vector<D>],
        t: f64,
    ) -> f64 {
        let sum: f64 = pos
            .iter()
            .zip(vel)
            .map(|(x, v)| (v[0] - self.velocity_at(x[0], t)).abs())
            .sum();
        sum / pos.len() as f64 / (self.sound_speed * self.amplitude)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The linear solution satisfies the linearised continuity and momentum equations
    /// d(rho)/dt + rho0 dv/dx = 0 and rho0 dv/dt + dP/dx = 0 (checked by finite differences).
    #[test]
    fn satisfies_the_linearised_equations() {
        let w = SoundWave {
            density: 2.0,
            sound_speed: 1.3,
            amplitude: 1e-3,
            wavelength: 0.7,
            x0: 0.1,
            gamma: 1.4,
        };
        let e = 1e-5;
        for &(x, t) in &[(0.0, 0.0), (0.33, 0.2), (-0.4, 1.7)] {
            let drho_dt = (w.density_at(x, t + e) - w.density_at(x, t - e)) / (2.0 * e);
            let dv_dx = (w.velocity_at(x + e, t) - w.velocity_at(x - e, t)) / (2.0 * e);
            let dv_dt = (w.velocity_at(x, t + e) - w.velocity_at(x, t - e)) / (2.0 * e);
            let dp_dx = (w.pressure_at(x + e, t) - w.pressure_at(x - e, t)) / (2.0 * e);
            let scale = w.density * w.amplitude * w.wavenumber() * w.sound_speed;
            assert!((drho_dt + w.density * dv_dx).abs() < 1e-6 * scale);
            assert!((w.density * dv_dt + dp_dx).abs() < 1e-6 * scale * w.sound_speed);
        }
        // After one period the wave is back where it started.
        let t = w.period();
        assert!((w.delta(0.25, t) - w.delta(0.25, 0.0)).abs() < 1e-15);
        // The background pressure gives the sound speed back: c^2 = gamma P0 / rho0.
        let p0 = w.pressure_at(0.0, 0.0) - w.density * 1.69 * w.delta(0.0, 0.0);
        assert!((w.gamma * p0 / w.density - 1.69).abs() < 1e-12);
    }
}
