//! Time integration and timestep criteria.
//!
//! - `time.integrator`: the four global-step integrators (leapfrog KDK and DKD, Heun's RK2,
//!   predictor-corrector); the driver applies them (`simulation::integrators`), each one
//!   function over all particles per step, with the half-step state of `HalfStep`.
//! - `block`: hierarchical power-of-two (block) timesteps with the Saitoh & Makino (2009)
//!   limiter, for the KDK leapfrog (applied by `simulation::block_step`).
//!
//! Timestep criteria (per particle, the minimum of):
//! - Courant: dt = C h / max(c + h |div v|, v_sig / 2) (the lecture's Delta t_1, with the pairwise
//!   signal velocity of Monaghan 1997), supplied by the scheme;
//! - acceleration: dt = C_a sqrt(h / |a|) (the lecture's Delta t_2);
//! - energy change: dt = C_u u / |du/dt|, so u changes by at most a fraction C_u in one step.

pub mod block;

/// The step to take towards an output time `target` away when the criteria allow `dt`: all of
/// `target` when `dt` reaches it (within round-off), half of it when `dt` would leave a sliver
/// of less than a step before the output, else `dt`. Steps then land exactly on output times.
pub fn land_on_output(dt: f64, target: f64) -> f64 {
    if dt >= target * (1.0 - 1e-9) {
        target
    } else if dt > 0.5 * target {
        0.5 * target
    } else {
        dt
    }
}

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};
use crate::math::Vector;
use crate::particles::field::Units;

crate::field_set! {
    /// The leapfrogs' half-step state, per slot: written at the opening kick, read at the
    /// closing one (within a global step; across sub-steps under block timesteps).
    pub struct HalfStep<const D: usize> {
        /// v_{n+1/2} (KDK; v_n for DKD).
        vel_half: Vector<D> = Vector::zero() => units(Units::VELOCITY);
        /// u_{n+1/2} (KDK; u_n for DKD).
        u_half: f64 = 0.0 => units(Units::SPECIFIC_ENERGY);
        /// m_{n+1/2} under mass fluxes (`Hydrodynamics::MASS_FLUX`; else unused).
        mass_half: f64 = 0.0 => units(Units::MASS);
    }
}

/// `[time]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub integrator: IntegratorKind,
    /// Courant factor of dt = C h / (c + h |div v|) (lecture, "Integration methods").
    pub courant: f64,
    /// Factor of the acceleration criterion dt = C_a sqrt(h / |a|).
    pub accel: f64,
    /// Factor of the energy criterion dt = C_u u / |du/dt|.
    pub energy: f64,
    /// Upper bound on the timestep.
    pub dt_max: f64,
    /// Number of power-of-two timestep levels (1 = one global timestep).
    pub block_levels: u32,
    /// Saitoh & Makino (2009) limiter on or off (block timesteps only).
    pub limiter: bool,
    /// Largest level difference allowed between neighbours when the limiter is on (2 = a
    /// factor 4 in dt, Saitoh & Makino's choice).
    pub level_difference_max: u32,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Kick-drift-kick leapfrog (one force evaluation per step, symplectic).
    LeapfrogKdk,
    /// Drift-kick-drift leapfrog (one force evaluation per step, at the mid-point).
    LeapfrogDkd,
    /// Second-order Runge-Kutta, Heun's method (two force evaluations per step).
    Rk2,
    /// Second-order predictor-corrector (one force evaluation per step).
    PredictorCorrector,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            integrator: IntegratorKind::LeapfrogKdk,
            courant: 0.2,
            accel: 0.3,
            energy: 0.3,
            dt_max: f64::INFINITY,
            block_levels: 1,
            limiter: true,
            level_difference_max: 2,
        }
    }
}

/// Most timestep levels: the ticks of a cycle, 2^(levels - 1), must fit comfortably in a u64.
pub const MAX_LEVELS: u32 = 40;

impl Section for Params {
    const NAME: &'static str = "time";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        for (key, v) in [
            ("time.courant", self.courant),
            ("time.accel", self.accel),
            ("time.energy", self.energy),
        ] {
            check(v > 0.0 && v <= 1.0, key, || {
                format!("must lie in (0, 1], got {v}")
            })?;
        }
        check(self.dt_max > 0.0, "time.dt_max", || {
            format!("must be positive, got {}", self.dt_max)
        })?;
        check(
            (1..=MAX_LEVELS).contains(&self.block_levels),
            "time.block_levels",
            || format!("must lie in 1..={MAX_LEVELS}, got {}", self.block_levels),
        )?;
        check(
            self.block_levels == 1 || self.integrator == IntegratorKind::LeapfrogKdk,
            "time.block_levels",
            || {
                format!(
                    "block timesteps (block_levels = {}) need time.integrator = \"leapfrog_kdk\"",
                    self.block_levels
                )
            },
        )?;
        check(
            self.level_difference_max >= 1,
            "time.level_difference_max",
            || "must be at least 1".into(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_timesteps_need_the_kdk_leapfrog() {
        let mut p = Params {
            block_levels: 4,
            ..Params::default()
        };
        assert!(p.validate(3).is_ok());
        p.integrator = IntegratorKind::Rk2;
        let e = p.validate(3).unwrap_err();
        assert_eq!(e.key, "time.block_levels");
        p.block_levels = 0;
        assert!(p.validate(3).is_err());
        p = Params {
            level_difference_max: 0,
            ..Params::default()
        };
        let e = p.validate(3).unwrap_err();
        assert_eq!(e.key, "time.level_difference_max");
    }
}
