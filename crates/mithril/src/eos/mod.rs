//! Equations of state: P(rho, u) and the sound speed.

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};

/// `[eos]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub kind: EosKind,
    /// Adiabatic index (ratio of specific heats).
    pub gamma: f64,
    /// Isothermal sound speed (used by `kind = "isothermal"` only).
    pub sound_speed: f64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum EosKind {
    /// P = (gamma - 1) rho u.
    Adiabatic,
    /// P = c_s^2 rho, u held fixed.
    Isothermal,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            kind: EosKind::Adiabatic,
            gamma: 5.0 / 3.0,
            sound_speed: 1.0,
        }
    }
}

impl Params {
    pub fn build(&self) -> Eos {
        match self.kind {
            EosKind::Adiabatic => Eos::Adiabatic { gamma: self.gamma },
            EosKind::Isothermal => Eos::Isothermal {
                sound_speed: self.sound_speed,
                gamma: self.gamma,
            },
        }
    }
}

impl Section for Params {
    const NAME: &'static str = "eos";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        check(
            self.gamma > 1.0 && self.gamma.is_finite(),
            "eos.gamma",
            || {
                format!(
                    "must be greater than 1 (an ideal gas has gamma > 1), got {}",
                    self.gamma
                )
            },
        )?;
        check(
            self.sound_speed > 0.0 && self.sound_speed.is_finite(),
            "eos.sound_speed",
            || format!("must be positive, got {}", self.sound_speed),
        )
    }
}

/// The equation of state in use. A closed enum: the match is hoisted out of pair loops, since
/// the EOS is evaluated once per particle, not per pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Eos {
    Adiabatic {
        gamma: f64,
    },
    /// `gamma` is kept only to convert between u and P for output and initial conditions.
    Isothermal {
        sound_speed: f64,
        gamma: f64,
    },
}

impl Eos {
    /// Pressure P(rho, u).
    #[inline]
    pub fn pressure(&self, rho: f64, u: f64) -> f64 {
        match *self {
            Eos::Adiabatic { gamma } => (gamma - 1.0) * rho * u,
            Eos::Isothermal { sound_speed, .. } => sound_speed * sound_speed * rho,
        }
    }

    /// Sound speed: sqrt(gamma P / rho) = sqrt(gamma (gamma - 1) u) for an ideal gas.
    #[inline]
    pub fn sound_speed(&self, u: f64) -> f64 {
        match *self {
            Eos::Adiabatic { gamma } => (gamma * (gamma - 1.0) * u).max(0.0).sqrt(),
            Eos::Isothermal { sound_speed, .. } => sound_speed,
        }
    }

    /// Specific internal energy that gives pressure `p` at density `rho`.
    pub fn internal_energy(&self, rho: f64, p: f64) -> f64 {
        match *self {
            Eos::Adiabatic { gamma } => p / ((gamma - 1.0) * rho),
            Eos::Isothermal { sound_speed, gamma } => {
                let _ = p;
                sound_speed * sound_speed / (gamma - 1.0)
            }
        }
    }

    /// Whether u evolves (adiabatic) or is held fixed (isothermal).
    pub fn evolves_energy(&self) -> bool {
        matches!(self, Eos::Adiabatic { .. })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_gas_round_trip() {
        let eos = Eos::Adiabatic { gamma: 1.4 };
        let u = eos.internal_energy(0.125, 0.1);
        assert!((eos.pressure(0.125, u) - 0.1).abs() < 1e-15);
        assert!((eos.sound_speed(u) - (1.4f64 * 0.1 / 0.125).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn isothermal_pressure_is_linear_in_density() {
        let eos = Eos::Isothermal {
            sound_speed: 2.0,
            gamma: 5.0 / 3.0,
        };
        assert_eq!(eos.pressure(3.0, 123.0), 12.0);
        assert_eq!(eos.sound_speed(0.0), 2.0);
    }
}
