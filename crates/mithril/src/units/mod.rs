//! Physical units: `[units]` defines the code units by the cgs values of a unit of length, mass
//! and time (or velocity). Snapshots carry them (GADGET-4 and SWIFT conventions), and when
//! gravity is on G is derived from them unless `gravity.constant` is given.
//!
//! Presets (`units.system`):
//! - `"dimensionless"` (default): the numbers are written as if cgs and G = 1 unless set; for
//!   the scale-free test problems.
//! - `"cgs"`: 1 cm, 1 g, 1 s.
//! - `"star_formation"`: 1 pc, 1 M_sun, 1 km/s (time unit pc / (km/s) = 0.978 Myr;
//!   G = 4.3009e-3 pc (km/s)^2 / M_sun).
//! - `"disc"`: 1 au, 1 M_sun, 1 yr (Julian; G = 39.48 au^3 / (M_sun yr^2), close to 4 pi^2).
//! - `"custom"`: `length_cm`, `mass_g` and one of `time_s` or `velocity_cm_per_s`.
//!
//! Constants in cgs: G = 6.67430e-8 (CODATA 2018); M_sun = 1.98841e33 g (the IAU 2015 nominal
//! solar mass parameter GM_sun = 1.3271244e26 cm^3 s^-2 divided by that G); pc = 648000/pi au;
//! au = 1.495978707e13 cm (IAU 2012); yr = 365.25 d (Julian).

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};
use crate::particles::field::Units;

/// Newton's constant, cm^3 g^-1 s^-2 (CODATA 2018).
pub const G_CGS: f64 = 6.674_30e-8;
/// Solar mass, g: GM_sun (IAU 2015 nominal, 1.3271244e26 cm^3 s^-2) / G.
pub const M_SUN_G: f64 = 1.3271244e26 / G_CGS;
/// Astronomical unit, cm (IAU 2012, exact).
pub const AU_CM: f64 = 1.495_978_707e13;
/// Parsec, cm: 648000 / pi au (IAU 2015).
pub const PC_CM: f64 = 648_000.0 / std::f64::consts::PI * AU_CM;
/// Julian year, s.
pub const YR_S: f64 = 365.25 * 86_400.0;
/// Kilometre per second, cm/s.
pub const KM_S_CM_S: f64 = 1e5;

/// `units.system`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum System {
    #[default]
    Dimensionless,
    Cgs,
    StarFormation,
    Disc,
    Custom,
}

/// `[units]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub system: System,
    /// Unit of length in cm (`system = "custom"` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length_cm: Option<f64>,
    /// Unit of mass in g (`system = "custom"` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_g: Option<f64>,
    /// Unit of time in s (`system = "custom"`; or give `velocity_cm_per_s`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time_s: Option<f64>,
    /// Unit of velocity in cm/s (`system = "custom"`; or give `time_s`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity_cm_per_s: Option<f64>,
}

impl Section for Params {
    const NAME: &'static str = "units";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        let given = [
            ("units.length_cm", self.length_cm),
            ("units.mass_g", self.mass_g),
            ("units.time_s", self.time_s),
            ("units.velocity_cm_per_s", self.velocity_cm_per_s),
        ];
        if self.system != System::Custom {
            for (key, value) in given {
                check(value.is_none(), key, || {
                    "is only read with units.system = \"custom\" (a preset fixes it)".into()
                })?;
            }
            return Ok(());
        }
        for (key, value) in given {
            if let Some(v) = value {
                check(v > 0.0 && v.is_finite(), key, || {
                    format!("must be a positive number, got {v}")
                })?;
            }
        }
        check(self.length_cm.is_some(), "units.length_cm", || {
            "is required with units.system = \"custom\"".into()
        })?;
        check(self.mass_g.is_some(), "units.mass_g", || {
            "is required with units.system = \"custom\"".into()
        })?;
        check(
            self.time_s.is_some() != self.velocity_cm_per_s.is_some(),
            "units.time_s",
            || "give exactly one of units.time_s and units.velocity_cm_per_s".into(),
        )
    }
}

impl Params {
    /// The code units these parameters define (call after `validate`).
    pub fn code_units(&self) -> CodeUnits {
        match self.system {
            System::Dimensionless => CodeUnits::CGS,
            System::Cgs => CodeUnits::CGS,
            System::StarFormation => CodeUnits::new(PC_CM, M_SUN_G, PC_CM / KM_S_CM_S),
            System::Disc => CodeUnits::new(AU_CM, M_SUN_G, YR_S),
            System::Custom => {
                let length = self.length_cm.unwrap_or(1.0);
                let time = match (self.time_s, self.velocity_cm_per_s) {
                    (Some(t), _) => t,
                    (None, Some(v)) => length / v,
                    (None, None) => 1.0,
                };
                CodeUnits::new(length, self.mass_g.unwrap_or(1.0), time)
            }
        }
    }

    /// G in code units when `gravity.constant` is not given: 1 for `dimensionless`, else
    /// G_cgs M T^2 / L^3.
    pub fn gravitational_constant(&self) -> f64 {
        match self.system {
            System::Dimensionless => 1.0,
            _ => self.code_units().gravitational_constant(),
        }
    }
}

/// The cgs values of the code's units of length, mass and time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CodeUnits {
    pub length_cm: f64,
    pub mass_g: f64,
    pub time_s: f64,
}

impl Default for CodeUnits {
    fn default() -> Self {
        Self::CGS
    }
}

impl CodeUnits {
    pub const CGS: Self = Self::new(1.0, 1.0, 1.0);

    pub const fn new(length_cm: f64, mass_g: f64, time_s: f64) -> Self {
        Self {
            length_cm,
            mass_g,
            time_s,
        }
    }

    pub fn velocity_cm_per_s(&self) -> f64 {
        self.length_cm / self.time_s
    }

    /// Unit of energy, erg: M L^2 / T^2.
    pub fn energy_erg(&self) -> f64 {
        self.mass_g * self.velocity_cm_per_s().powi(2)
    }

    /// G_cgs in these units: G_cgs M T^2 / L^3.
    pub fn gravitational_constant(&self) -> f64 {
        G_CGS * self.mass_g * self.time_s * self.time_s / self.length_cm.powi(3)
    }

    /// The factor that turns a quantity of dimension `u` in `dimension` dimensions into cgs.
    pub fn to_cgs(&self, u: Units, dimension: usize) -> f64 {
        self.length_cm.powi(u.length_exponent(dimension))
            * self.mass_g.powi(i32::from(u.mass))
            * self.time_s.powi(i32::from(u.time))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn preset(system: System) -> Params {
        Params {
            system,
            ..Params::default()
        }
    }

    #[test]
    fn presets_give_the_textbook_constants() {
        // G = 4.3009e-3 pc (km/s)^2 / M_sun; the time unit pc / (km/s) = 0.9778 Myr.
        let sf = preset(System::StarFormation);
        let g = sf.gravitational_constant();
        assert!((g / 4.300_917e-3 - 1.0).abs() < 1e-5, "{g}");
        let myr = sf.code_units().time_s / (1e6 * YR_S);
        assert!((myr / 0.977_79 - 1.0).abs() < 1e-4, "{myr}");
        // au^3 / (M_sun yr^2): G close to 4 pi^2 (Kepler's third law for the Earth).
        let g = preset(System::Disc).gravitational_constant();
        let four_pi2 = 4.0 * std::f64::consts::PI.powi(2);
        assert!((g / four_pi2 - 1.0).abs() < 1e-4, "{g}");
        assert_eq!(preset(System::Cgs).gravitational_constant(), G_CGS);
        assert_eq!(preset(System::Dimensionless).gravitational_constant(), 1.0);
    }

    #[test]
    fn custom_units_need_length_mass_and_one_of_time_or_velocity() {
        let mut p = preset(System::Custom);
        assert_eq!(p.validate(3).unwrap_err().key, "units.length_cm");
        p.length_cm = Some(PC_CM);
        p.mass_g = Some(M_SUN_G);
        assert_eq!(p.validate(3).unwrap_err().key, "units.time_s");
        p.velocity_cm_per_s = Some(1e5);
        p.validate(3).unwrap();
        assert_eq!(p.code_units(), preset(System::StarFormation).code_units());
        p.time_s = Some(1.0);
        assert_eq!(p.validate(3).unwrap_err().key, "units.time_s");
        let mut q = preset(System::Disc);
        q.mass_g = Some(1.0);
        assert_eq!(q.validate(3).unwrap_err().key, "units.mass_g");
    }

    #[test]
    fn conversion_factors_follow_the_dimension() {
        let u = preset(System::StarFormation).code_units();
        let rho3 = u.to_cgs(Units::DENSITY, 3);
        assert!((rho3 / (M_SUN_G / PC_CM.powi(3)) - 1.0).abs() < 1e-14);
        let sigma2 = u.to_cgs(Units::DENSITY, 2);
        assert!((sigma2 / (M_SUN_G / PC_CM.powi(2)) - 1.0).abs() < 1e-14);
        let v = u.to_cgs(Units::VELOCITY, 3);
        assert!((v / 1e5 - 1.0).abs() < 1e-14);
    }
}
