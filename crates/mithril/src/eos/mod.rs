//! Equations of state: P(rho, u) and the sound speed c = sqrt(dP/drho) at fixed entropy.

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};

/// `[eos]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub kind: EosKind,
    /// Adiabatic index (ratio of specific heats).
    pub gamma: f64,
    /// Isothermal sound speed: of `kind = "isothermal"`, and c_0 of `"barotropic"`.
    pub sound_speed: f64,
    /// The density where a barotropic gas turns from isothermal to adiabatic.
    pub rho_crit: f64,
    /// K of `kind = "polytropic"`, P = K rho^gamma.
    pub polytropic_constant: f64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum EosKind {
    /// P = (gamma - 1) rho u.
    Adiabatic,
    /// P = c_s^2 rho, u held fixed.
    Isothermal,
    /// P = c_0^2 rho [1 + (rho/rho_crit)^(gamma - 1)]: isothermal below rho_crit, adiabatic
    /// with index gamma above (Bate, Bonnell & Price 1995).
    Barotropic,
    /// P = K rho^gamma.
    Polytropic,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            kind: EosKind::Adiabatic,
            gamma: 5.0 / 3.0,
            sound_speed: 1.0,
            rho_crit: 1.0,
            polytropic_constant: 1.0,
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
            EosKind::Barotropic => Eos::Barotropic {
                sound_speed: self.sound_speed,
                rho_crit: self.rho_crit,
                gamma: self.gamma,
            },
            EosKind::Polytropic => Eos::Polytropic {
                k: self.polytropic_constant,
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
        )?;
        check(
            self.rho_crit > 0.0 && self.rho_crit.is_finite(),
            "eos.rho_crit",
            || format!("must be a positive density, got {}", self.rho_crit),
        )?;
        check(
            self.polytropic_constant > 0.0 && self.polytropic_constant.is_finite(),
            "eos.polytropic_constant",
            || format!("must be positive, got {}", self.polytropic_constant),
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
    Barotropic {
        sound_speed: f64,
        rho_crit: f64,
        gamma: f64,
    },
    Polytropic {
        k: f64,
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
            Eos::Barotropic {
                sound_speed,
                rho_crit,
                gamma,
            } => sound_speed * sound_speed * rho * (1.0 + (rho / rho_crit).powf(gamma - 1.0)),
            Eos::Polytropic { k, gamma } => k * rho.powf(gamma),
        }
    }

    /// Sound speed c = sqrt(dP/drho) along the gas's own P(rho): sqrt(gamma P / rho) =
    /// sqrt(gamma (gamma - 1) u) for an ideal gas, c_0 sqrt(1 + gamma (rho/rho_crit)^(gamma-1))
    /// for the barotropic law, sqrt(gamma K rho^(gamma - 1)) for a polytrope.
    #[inline]
    pub fn sound_speed(&self, rho: f64, u: f64) -> f64 {
        match *self {
            Eos::Adiabatic { gamma } => (gamma * (gamma - 1.0) * u).max(0.0).sqrt(),
            Eos::Isothermal { sound_speed, .. } => sound_speed,
            Eos::Barotropic {
                sound_speed,
                rho_crit,
                gamma,
            } => sound_speed * (1.0 + gamma * (rho / rho_crit).powf(gamma - 1.0)).sqrt(),
            Eos::Polytropic { k, gamma } => (gamma * k * rho.powf(gamma - 1.0)).sqrt(),
        }
    }

    /// For a gas whose pressure depends on density alone and whose u is not evolved, the
    /// specific internal energy at density `rho`, written back after every density
    /// evaluation: for a polytrope u = int P/rho^2 drho = K rho^(gamma-1) / (gamma - 1), so the
    /// total energy (kinetic + thermal + potential) is conserved as for an adiabatic gas; for
    /// the barotropic law u = P / ((gamma - 1) rho), the thermal energy at the local
    /// temperature (its isothermal part has no finite int P/rho^2). `None` for the adiabatic
    /// gas (u evolves) and the isothermal one (u fixed).
    #[inline]
    pub fn u_of_density(&self, rho: f64) -> Option<f64> {
        match *self {
            Eos::Adiabatic { .. } | Eos::Isothermal { .. } => None,
            Eos::Barotropic { gamma, .. } | Eos::Polytropic { gamma, .. } => {
                Some(self.pressure(rho, 0.0) / ((gamma - 1.0) * rho))
            }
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
            Eos::Barotropic { .. } | Eos::Polytropic { .. } => {
                let _ = p;
                self.u_of_density(rho).unwrap_or(0.0)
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
        assert!((eos.sound_speed(0.125, u) - (1.4f64 * 0.1 / 0.125).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn isothermal_pressure_is_linear_in_density() {
        let eos = Eos::Isothermal {
            sound_speed: 2.0,
            gamma: 5.0 / 3.0,
        };
        assert_eq!(eos.pressure(3.0, 123.0), 12.0);
        assert_eq!(eos.sound_speed(3.0, 0.0), 2.0);
    }

    /// dP/drho by central differences against the sound speed, and the limits of the
    /// barotropic law: isothermal with c_0 far below rho_crit, P = c_0^2 rho^gamma /
    /// rho_crit^(gamma-1) far above.
    #[test]
    fn density_laws_have_their_sound_speeds_and_limits() {
        let baro = Eos::Barotropic {
            sound_speed: 0.2,
            rho_crit: 1e-3,
            gamma: 1.4,
        };
        let poly = Eos::Polytropic {
            k: 0.6,
            gamma: 5.0 / 3.0,
        };
        for eos in [baro, poly] {
            for rho in [1e-6, 1e-4, 1e-3, 0.1, 10.0] {
                let d = 1e-6 * rho;
                let dp = (eos.pressure(rho + d, 0.0) - eos.pressure(rho - d, 0.0)) / (2.0 * d);
                let c = eos.sound_speed(rho, 0.0);
                assert!(
                    (c * c / dp - 1.0).abs() < 1e-8,
                    "{eos:?} at {rho}: {c} vs {dp}"
                );
                let u = eos.u_of_density(rho).unwrap();
                assert!(u > 0.0 && eos.internal_energy(rho, 0.0) == u);
            }
            assert!(!eos.evolves_energy());
        }
        let low = baro.pressure(1e-15, 0.0) / (0.04 * 1e-15);
        assert!((low - 1.0).abs() < 1e-4, "{low}");
        let rho: f64 = 1e6;
        let high = baro.pressure(rho, 0.0) / (0.04 * rho.powf(1.4) / 1e-3f64.powf(0.4));
        assert!((high - 1.0).abs() < 1e-3, "{high}");
        // The polytrope's u is its thermal energy: du/drho = P / rho^2 (the first law at
        // fixed entropy), so kinetic + thermal energy is conserved.
        let rho = 2.0;
        let d = 1e-6;
        let du =
            (poly.u_of_density(rho + d).unwrap() - poly.u_of_density(rho - d).unwrap()) / (2.0 * d);
        assert!((du / (poly.pressure(rho, 0.0) / (rho * rho)) - 1.0).abs() < 1e-8);
    }
}
