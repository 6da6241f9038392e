//! Artificial viscosity: the pairwise Pi_ij of the chosen form, and the switches that set each
//! particle's alpha (`switch`).

pub mod balsara;
pub mod cullen_dehnen;
pub mod fields;
pub mod morris_monaghan;
pub mod switch;
pub mod velocity_gradient;

pub mod conductivity;

pub use fields::ViscosityFields;

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};
use crate::math::Real;

pub use switch::{Switch, SwitchKind};

/// `[viscosity]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub form: ViscosityForm,
    /// The constant alpha (`switch = "none"`), or the alpha the Balsara factor multiplies.
    pub alpha: f64,
    pub beta: f64,
    /// How each particle's alpha is set: none | balsara | morris_monaghan | cullen_dehnen.
    pub switch: SwitchKind,
    /// Floor of the time-dependent switches (and their initial alpha).
    pub alpha_min: f64,
    /// Ceiling of the time-dependent switches.
    pub alpha_max: f64,
    /// Morris & Monaghan decay constant l: tau = h / (l c).
    pub mm_decay: f64,
    /// Cullen & Dehnen decay constant l: tau = h / (2 l v_sig).
    pub cd_decay: f64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ViscosityForm {
    /// Signal-velocity form (Monaghan 1997).
    Monaghan97,
    /// alpha/beta form with mu_ij (Lattanzio & Monaghan; Monaghan 1992).
    LattanzioMonaghan,
    None,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            form: ViscosityForm::Monaghan97,
            alpha: 1.0,
            beta: 2.0,
            switch: SwitchKind::None,
            alpha_min: 0.1,
            alpha_max: 1.0,
            mm_decay: 0.1,
            cd_decay: 0.05,
        }
    }
}

impl Params {
    /// Every particle's alpha at the start: `alpha` for a constant or Balsara-scaled alpha,
    /// `alpha_min` for the time-dependent switches (they raise it where shocks form).
    pub fn initial_alpha(&self) -> f64 {
        match self.switch {
            SwitchKind::None | SwitchKind::Balsara => self.alpha,
            SwitchKind::MorrisMonaghan | SwitchKind::CullenDehnen => self.alpha_min,
        }
    }
}

impl Section for Params {
    const NAME: &'static str = "viscosity";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        check(
            self.alpha >= 0.0 && self.alpha.is_finite(),
            "viscosity.alpha",
            || format!("must be non-negative, got {}", self.alpha),
        )?;
        check(
            self.beta >= 0.0 && self.beta.is_finite(),
            "viscosity.beta",
            || format!("must be non-negative, got {}", self.beta),
        )?;
        check(
            self.alpha_min >= 0.0 && self.alpha_min.is_finite(),
            "viscosity.alpha_min",
            || format!("must be non-negative, got {}", self.alpha_min),
        )?;
        check(
            self.alpha_max.is_finite() && self.alpha_max >= self.alpha_min,
            "viscosity.alpha_max",
            || {
                format!(
                    "must be finite and at least viscosity.alpha_min = {}, got {}",
                    self.alpha_min, self.alpha_max
                )
            },
        )?;
        check(
            self.mm_decay > 0.0 && self.mm_decay.is_finite(),
            "viscosity.mm_decay",
            || format!("must be positive, got {}", self.mm_decay),
        )?;
        check(
            self.cd_decay > 0.0 && self.cd_decay.is_finite(),
            "viscosity.cd_decay",
            || format!("must be positive, got {}", self.cd_decay),
        )
    }
}

/// The viscosity of a run, evaluated pairwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viscosity {
    pub form: ViscosityForm,
    pub beta: f64,
    /// How the per-particle alpha evolves.
    pub switch: Switch,
}

impl Viscosity {
    pub fn new(p: &Params) -> Self {
        Self {
            form: p.form,
            beta: p.beta,
            switch: Switch::new(p),
        }
    }

    /// Pi_ij for a pair with w = v_ij . r_ij / |r_ij|, zero unless the pair approaches (w < 0).
    ///
    /// - Monaghan 1997 (signal velocity): Pi = -alpha v_sig w / (2 rho_bar),
    ///   v_sig = c_i + c_j - beta w (Monaghan 1997 eq. 4.9; Springel 2005 eq. 14 with beta = 3).
    /// - Lattanzio & Monaghan: Pi = (-alpha c_bar mu + beta mu^2) / rho_bar,
    ///   mu = h_bar v_ij . r_ij / (r^2 + 0.01 h_bar^2) (Monaghan 1992 eq. 4.2; the lecture).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn pi_ij<T: Real>(&self, alpha: T, w: T, r: T, ci: T, cj: T, rho_bar: T, h_bar: T) -> T {
        let zero = T::splat(0.0);
        let pi = match self.form {
            ViscosityForm::Monaghan97 => {
                let v_sig = ci + cj - T::splat(self.beta) * w;
                T::splat(-0.5) * alpha * v_sig * w / rho_bar
            }
            ViscosityForm::LattanzioMonaghan => {
                let mu = h_bar * w * r / (r * r + T::splat(0.01) * h_bar * h_bar);
                (-alpha * 0.5 * (ci + cj) * mu + T::splat(self.beta) * mu * mu) / rho_bar
            }
            ViscosityForm::None => return zero,
        };
        // Evaluated for every pair and then selected, so that lanes of pairs need no branch.
        w.select_below(0.0, pi, zero)
    }

    /// Signal velocity of a pair for the timestep: c_i + c_j - beta min(w, 0).
    #[inline(always)]
    pub fn signal_velocity<T: Real>(&self, w: T, ci: T, cj: T) -> T {
        ci + cj - T::splat(self.beta) * w.min(T::splat(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_approaching_pairs_are_viscous() {
        for form in [ViscosityForm::Monaghan97, ViscosityForm::LattanzioMonaghan] {
            let v = Viscosity {
                form,
                beta: 2.0,
                switch: Switch::new(&Params::default()),
            };
            assert_eq!(v.pi_ij(1.0, 0.3, 0.1, 1.0, 1.0, 1.0, 0.1), 0.0);
            assert!(v.pi_ij(1.0, -0.3, 0.1, 1.0, 1.0, 1.0, 0.1) > 0.0);
        }
    }

    #[test]
    fn switch_parameters_are_validated_by_key() {
        let ok = Params {
            switch: SwitchKind::CullenDehnen,
            alpha_min: 0.0,
            alpha_max: 2.0,
            ..Params::default()
        };
        assert!(ok.validate(3).is_ok());
        assert_eq!(ok.initial_alpha(), 0.0);
        assert_eq!(Params::default().initial_alpha(), 1.0);
        let bad = |p: Params| format!("{:?}", p.validate(3).unwrap_err());
        let e = bad(Params {
            alpha_min: 0.5,
            alpha_max: 0.2,
            ..ok.clone()
        });
        assert!(e.contains("viscosity.alpha_max"), "{e}");
        let e = bad(Params {
            alpha_min: -0.1,
            ..ok.clone()
        });
        assert!(e.contains("viscosity.alpha_min"), "{e}");
        let e = bad(Params {
            mm_decay: 0.0,
            ..ok.clone()
        });
        assert!(e.contains("viscosity.mm_decay"), "{e}");
        let e = bad(Params {
            cd_decay: f64::NAN,
            ..ok.clone()
        });
        assert!(e.contains("viscosity.cd_decay"), "{e}");
    }

    #[test]
    fn monaghan97_matches_its_formula() {
        let v = Viscosity {
            form: ViscosityForm::Monaghan97,
            beta: 2.0,
            switch: Switch::new(&Params::default()),
        };
        // v_sig = 1 + 2 + 2 * 0.5 = 4; Pi = -1 * 4 * (-0.5) / (2 * 0.5) = 2.
        assert!((v.pi_ij(1.0, -0.5, 0.2, 1.0, 2.0, 0.5, 0.1) - 2.0).abs() < 1e-15);
    }
}
