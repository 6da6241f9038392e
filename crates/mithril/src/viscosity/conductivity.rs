//! Artificial thermal conductivity: `[conductivity]`, a pairwise diffusion of the specific
//! internal energy that smooths u across contact discontinuities so that the pressure there
//! stays continuous (removing the "pressure blip" and the spurious surface tension of
//! density-energy SPH at contacts).
//!
//! `form = "price2008"` (Price 2008, J. Comput. Phys. 227, 10040, eqs. 28 and 30):
//!   (du_i/dt)_cond = sum_j m_j alpha_u v_sig^u (u_i - u_j) F_bar_ij / rho_bar_ij,
//!   v_sig^u = sqrt(|P_i - P_j| / rho_bar_ij),
//! with F_bar_ij = (F_ij(h_i) + F_ij(h_j)) / 2, F = dW/dr <= 0 (grad_i W_ij = r_hat_ij F_ij),
//! and rho_bar_ij = (rho_i + rho_j) / 2. Since F <= 0, heat flows from the hotter particle to
//! the cooler one; the signal speed vanishes where the pressure is smooth, so a contact in
//! pressure equilibrium is diffused only until its pressure jump has gone. The pair terms
//! m_i du_i and m_j du_j are equal and opposite (everything but u_i - u_j is symmetric in i,
//! j), so the total energy is conserved exactly.
//!
//! `form = "wadsley2008"`: the same pair term with the velocity-based signal speed
//!   v_sig^u = abs(v_ij . r_hat_ij)
//! of Wadsley, Veeravalli & Couchman (2008), in the form Price (2012, J. Comput. Phys. 231,
//! 759) and GANDALF (Hubber et al. 2018) write it: it does not conduct across the pressure
//! gradients of hydrostatic equilibrium (so suits self-gravitating gas), but neither across a
//! contact at rest.

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};
use crate::math::Real;

/// `[conductivity]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub form: ConductivityForm,
    /// alpha_u of Price (2008); he uses 1.
    pub alpha_u: f64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum ConductivityForm {
    /// No conductivity.
    #[default]
    None,
    /// Price (2008): signal speed sqrt(|P_i - P_j| / rho_bar).
    #[serde(rename = "price2008")]
    Price2008,
    /// Wadsley et al. (2008): signal speed abs(v_ij . r_hat_ij).
    #[serde(rename = "wadsley2008")]
    Wadsley2008,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            form: ConductivityForm::None,
            alpha_u: 1.0,
        }
    }
}

impl Section for Params {
    const NAME: &'static str = "conductivity";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        check(
            self.alpha_u >= 0.0 && self.alpha_u.is_finite(),
            "conductivity.alpha_u",
            || format!("must be non-negative, got {}", self.alpha_u),
        )
    }
}

/// The conductivity of a run, evaluated pairwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conductivity {
    pub form: ConductivityForm,
    pub alpha_u: f64,
}

impl Default for Conductivity {
    fn default() -> Self {
        Self::new(&Params::default())
    }
}

impl Conductivity {
    pub fn new(p: &Params) -> Self {
        Self {
            form: p.form,
            alpha_u: p.alpha_u,
        }
    }

    /// The pair's contribution to du_i/dt per unit neighbour mass m_j:
    /// alpha_u v_sig^u (u_i - u_j) F_bar / rho_bar (Price 2008, eq. 28), with v_sig^u =
    /// sqrt(abs(P_i - P_j) / rho_bar) (Price 2008) or abs(w) (Wadsley et al. 2008), zero for
    /// `form = "none"`. `f_bar` is the kernel-averaged dW/dr (<= 0), `w` = v_ij . r_hat_ij.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub fn du_dt<T: Real>(&self, u_i: T, u_j: T, p_i: T, p_j: T, w: T, rho_bar: T, f_bar: T) -> T {
        let v_sig = match self.form {
            ConductivityForm::None => return T::splat(0.0),
            ConductivityForm::Price2008 => ((p_i - p_j).abs() / rho_bar).sqrt(),
            ConductivityForm::Wadsley2008 => w.abs(),
        };
        T::splat(self.alpha_u) * v_sig * (u_i - u_j) * f_bar / rho_bar
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_flows_from_hot_to_cold_and_conserves_energy() {
        let c = Conductivity::new(&Params {
            form: ConductivityForm::Price2008,
            alpha_u: 1.0,
        });
        // A hot, low-density particle next to a cold, dense one (a contact out of pressure
        // balance): F < 0.
        let (mi, mj) = (0.7, 1.3);
        let (ui, uj, pi, pj, rho_bar, f) = (2.5, 0.4, 1.0, 0.3, 0.8, -1.7);
        let dui = c.du_dt(ui, uj, pi, pj, 0.3, rho_bar, f) * mj;
        let duj = c.du_dt(uj, ui, pj, pi, 0.3, rho_bar, f) * mi;
        assert!(dui < 0.0 && duj > 0.0);
        // Exact value: sqrt(0.7/0.8) (2.1) (-1.7) / 0.8 per unit m_j.
        let expect = (0.7f64 / 0.8).sqrt() * 2.1 * -1.7 / 0.8 * mj;
        assert!((dui - expect).abs() < 1e-14);
        // Energy: m_i du_i + m_j du_j = 0 to round-off.
        assert!((mi * dui + mj * duj).abs() < 1e-15 * (mi * dui).abs().max(1.0));
        // No pressure jump, no conduction; and "none" is zero.
        assert_eq!(c.du_dt(ui, uj, 1.0, 1.0, 0.3, rho_bar, f), 0.0);
        assert_eq!(
            Conductivity::default().du_dt(ui, uj, pi, pj, 0.3, rho_bar, f),
            0.0
        );
        // Wadsley et al. (2008): v_sig^u = abs(w), the same for w and -w, zero at rest.
        let wd = Conductivity::new(&Params {
            form: ConductivityForm::Wadsley2008,
            alpha_u: 0.5,
        });
        let a = wd.du_dt(ui, uj, pi, pj, -0.3, rho_bar, f);
        assert!((a - 0.5 * 0.3 * 2.1 * -1.7 / 0.8).abs() < 1e-14);
        assert_eq!(a, wd.du_dt(ui, uj, pi, pj, 0.3, rho_bar, f));
        assert_eq!(wd.du_dt(ui, uj, pi, pj, 0.0, rho_bar, f), 0.0);
        let b = wd.du_dt(uj, ui, pj, pi, -0.3, rho_bar, f);
        assert!((mi * mj * a + mj * mi * b).abs() < 1e-15);
    }

    #[test]
    fn validation_names_the_key() {
        let p = Params {
            alpha_u: -1.0,
            ..Default::default()
        };
        assert_eq!(p.validate(3).unwrap_err().key, "conductivity.alpha_u");
    }

    /// Through the grad-h scheme's pair hook, particles at rest (so only conduction changes u):
    /// sum over the pair of m du/dt vanishes to round-off, for pairs with unequal h, rho, m.
    /// (Price 2008; the Wadsley form needs w != 0, where pressure work enters du too, so it is
    /// checked through the pair function above.)
    #[test]
    fn gradh_pair_conserves_energy_to_round_off() {
        use crate::eos::Eos;
        use crate::hydro::Hydrodynamics;
        use crate::hydro::gradh_sph::GradhSph;
        use crate::hydro::sph_common::ForceAcc;
        use crate::kernel::M4;
        use crate::math::Vector;
        use crate::particles::Particles;
        use crate::viscosity::{Viscosity, ViscosityForm};
        let scheme = GradhSph::new(
            Eos::Adiabatic { gamma: 1.4 },
            Viscosity {
                form: ViscosityForm::None,
                beta: 0.0,
                switch: crate::viscosity::switch::Switch::new(&crate::viscosity::Params::default()),
            },
            0.2,
        )
        .with_conductivity(Conductivity::new(&Params {
            form: ConductivityForm::Price2008,
            alpha_u: 1.0,
        }));
        let mut parts = Particles::<2>::with_capacity(2);
        parts.push(0, 0.8, Vector([0.0, 0.0]), Vector::zero(), 2.5, 0.11);
        parts.push(1, 1.1, Vector([0.07, 0.05]), Vector::zero(), 0.3, 0.08);
        for (i, rho) in [(0, 0.9), (1, 2.7)] {
            parts.rho[i] = rho;
            parts.sph.omega[i] = 1.0 + 0.1 * i as f64;
            parts.pressure[i] = 0.4 * rho * parts.u[i];
            parts.sound_speed[i] = (1.4f64 * 0.4 * parts.u[i]).sqrt();
        }
        let (a, b) = (scheme.pack(&parts, 0), scheme.pack(&parts, 1));
        let dx = parts.pos[0] - parts.pos[1];
        let (mut acc_a, mut acc_b) = (ForceAcc::default(), ForceAcc::default());
        scheme.force_pair::<M4>(&mut acc_a, &a, &b, dx, dx.norm());
        scheme.force_pair::<M4>(&mut acc_b, &b, &a, -dx, dx.norm());
        let (ea, eb) = (0.8 * acc_a.du_dt, 1.1 * acc_b.du_dt);
        println!(
            "pair: m_i du_i = {ea:.6e}, m_j du_j = {eb:.6e}, sum {:.2e}",
            ea + eb
        );
        assert!(ea < 0.0, "the hot particle cools");
        assert!((ea + eb).abs() < 1e-14 * ea.abs());
    }
}
