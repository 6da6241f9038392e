//! The driver's own sections: `[simulation]` and `[relaxation]`.

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};

/// `[simulation]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationParams {
    /// Number of spatial dimensions: 1, 2 or 3.
    pub dimensions: usize,
    /// Start time of the run; when not given, the IC file's `Time` (`ics.kind = "file"`), else 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_begin: Option<f64>,
    /// End time of the run.
    pub t_end: f64,
    /// A run that needs more steps than this to reach t_end stops with an error naming the
    /// particle that sets the timestep (0 = no limit): the guard against runaway timesteps.
    pub max_steps: u64,
}

impl Default for SimulationParams {
    fn default() -> Self {
        Self {
            dimensions: 3,
            t_begin: None,
            t_end: 1.0,
            max_steps: 100_000_000,
        }
    }
}

impl Section for SimulationParams {
    const NAME: &'static str = "simulation";

    fn validate(&self, _dimensions: usize) -> std::result::Result<(), Invalid> {
        check(
            (1..=3).contains(&self.dimensions),
            "simulation.dimensions",
            || format!("must be 1, 2 or 3, got {}", self.dimensions),
        )?;
        check(
            self.t_end >= 0.0 && self.t_end.is_finite(),
            "simulation.t_end",
            || format!("must be a non-negative time, got {}", self.t_end),
        )?;
        if let Some(t0) = self.t_begin {
            check(t0.is_finite() && t0 >= 0.0, "simulation.t_begin", || {
                format!("must be a non-negative time, got {t0}")
            })?;
            check(self.t_end >= t0, "simulation.t_end", || {
                format!(
                    "must not be before simulation.t_begin = {t0}, got {}",
                    self.t_end
                )
            })?;
        }
        Ok(())
    }
}

/// `[relaxation]`: an optional damped phase that settles the initial conditions into the
/// scheme's own equilibrium before the run starts (a stretched lattice is close to, but not
/// exactly in, SPH hydrostatic equilibrium).
///
/// For `duration` the system is stepped with the global timestep and every velocity is damped
/// after each step by exp(-dt / damping_time), i.e. a drag dv/dt = -v / damping_time integrated
/// exactly over the step (operator split from the kick-drift-kick); u evolves as in the run.
/// At the end velocities are zeroed, the forces recomputed, and time and step reset to the
/// start: the relaxed state is the run's initial state (the first snapshot and the first
/// `conserved.csv` row).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct RelaxationParams {
    /// Length of the damped phase (0 = none).
    pub duration: f64,
    /// e-folding time of the velocity damping.
    pub damping_time: f64,
}

impl Default for RelaxationParams {
    fn default() -> Self {
        Self {
            duration: 0.0,
            damping_time: 0.1,
        }
    }
}

impl Section for RelaxationParams {
    const NAME: &'static str = "relaxation";

    fn validate(&self, _dimensions: usize) -> std::result::Result<(), Invalid> {
        check(
            self.duration >= 0.0 && self.duration.is_finite(),
            "relaxation.duration",
            || format!("must be a non-negative time, got {}", self.duration),
        )?;
        check(
            self.damping_time > 0.0 && self.damping_time.is_finite(),
            "relaxation.damping_time",
            || format!("must be a positive time, got {}", self.damping_time),
        )
    }
}
