//! Pressure-energy SPH: the energy form of the pressure-entropy family of Saitoh & Makino
//! (2013, "density-independent SPH", sec. 2) and Hopkins (2013, sec. 2.4 and 2.5).
//!
//! The pressure is smoothed directly rather than derived from the smoothed density:
//!   P_i = (gamma - 1) y_i,   y_i = sum_j m_j u_j W(r_ij, h_i)
//! (Saitoh & Makino 2013 eq. 12 with the energy density as the weight; Hopkins 2013's
//! pressure-energy volume element dV_i = m_i u_i / y_i). Across a contact in pressure
//! equilibrium m_j u_j = P dV_j / (gamma - 1) is smooth even where rho and u jump, so P_i has no
//! blip. h is still set by the mass density, rho_i h_i^D = m_i eta^D.
//!
//! The equations follow from the Lagrangian with that volume element (Hopkins 2013 sec. 2.1,
//! eqs. 7-9 with x_i = m_i u_i; derived here for h fixed by the mass density):
//!   dv_i/dt = -sum_j m_j (gamma - 1)^2 u_i u_j [ f_ij / P_i grad_i W(h_i) + f_ji / P_j grad_i W(h_j) ]
//!   du_i/dt =  sum_j m_j (gamma - 1)^2 u_i u_j f_ij / P_i v_ij . grad_i W(h_i),
//! with the grad-h factor (Hopkins 2013 eq. 8 with x~_j = m_j)
//!   f_ij = 1 - q_i / u_j,   q_i = h_i (dy_i/dh_i) / (D rho_i Omega_i),
//!   Omega_i = 1 + h_i / (D rho_i) sum_j m_j dW_ij/dh_i.
//! For uniform u it reduces to grad-h density-energy SPH (f_ij = 1/Omega_i). The pressure
//! part of every pair term is antisymmetric, so momentum and total energy (kinetic plus
//! sum m u) are conserved; the energy equation evolves u (not the entropy). Artificial
//! viscosity, its switches and the artificial conductivity are those of `gradh_sph`.

use crate::eos::Eos;
use crate::hydro::sph_common::{ForceAcc, PairSide, PairTerms, sph_pair_terms};
use crate::hydro::{DensitySums, Hydrodynamics, SmoothingFrom};
use crate::kernel::{Kernel, KernelKind};
use crate::math::{LANES, Lanes, Real, Vector};
use crate::particles::Particles;
use crate::viscosity::Viscosity;
use crate::viscosity::conductivity::Conductivity;

pub struct PressureEntropySph {
    pub kernel: KernelKind,
    pub eos: Eos,
    pub viscosity: Viscosity,
    /// Courant factor of the hydro timestep.
    pub courant: f64,
    /// Artificial conductivity (`viscosity::conductivity`); none unless `with_conductivity`.
    pub conductivity: Conductivity,
    /// h from the mass density (x~ = m in Hopkins 2013 eq. 8) or from the smoothed pressure
    /// (x~ = m u; needs u > 0 everywhere).
    pub h_from: SmoothingFrom,
    gamma_minus_1: f64,
}

impl PressureEntropySph {
    /// The scheme for an ideal gas of adiabatic index `gamma`: the pressure-energy form needs
    /// P = (gamma - 1) rho u, so it takes no other equation of state
    /// (`hydro::Params::validate_with` refuses the others). The kernel is M4 unless
    /// `with_kernel`.
    pub fn new(gamma: f64, viscosity: Viscosity, courant: f64) -> Self {
        Self {
            kernel: KernelKind::M4,
            eos: Eos::Adiabatic { gamma },
            viscosity,
            courant,
            conductivity: Conductivity::default(),
            h_from: SmoothingFrom::Density,
            gamma_minus_1: gamma - 1.0,
        }
    }

    /// The same scheme with the kernel `kernel`.
    pub fn with_kernel(mut self, kernel: KernelKind) -> Self {
        self.kernel = kernel;
        self
    }

    /// The same scheme with artificial conductivity `c`.
    pub fn with_conductivity(mut self, c: Conductivity) -> Self {
        self.conductivity = c;
        self
    }

    /// The same scheme with h fixed by `from` (`hydro.h_from`).
    pub fn with_h_from(mut self, from: SmoothingFrom) -> Self {
        self.h_from = from;
        self
    }
}

/// A particle as the pair loop sees it (`f64`), or lanes of particles (`Lanes`).
#[derive(Clone, Copy, Debug)]
pub struct Packed<const D: usize, T = f64> {
    pub vel: [T; D],
    /// The pair coefficient of this particle is c_i(u_j) = a u_j - b = (gamma-1)^2 u_i u_j
    /// f_ij / P_i (Hopkins 2013 eqs. 8-9, pressure-energy weights), with pfac = (gamma-1)^2
    /// u / P and the grad-h factor of `finish_density`: a = pfac, b = pfac q for h from the
    /// density (f_ij = 1 - q_i / u_j); a = pfac / Omega_y, b = 0 for h from the pressure.
    pub a: T,
    pub b: T,
    /// What the dissipative terms read (`hydro::sph_common`); `side.u` is u_j above.
    pub side: PairSide<T>,
}

impl<const D: usize> Packed<D> {
    /// Lane l holds `p[l]`.
    #[inline(always)]
    fn lanes(p: [&Self; LANES]) -> Packed<D, Lanes> {
        Packed {
            vel: std::array::from_fn(|k| Lanes::from_fn(|l| p[l].vel[k])),
            a: Lanes::from_fn(|l| p[l].a),
            b: Lanes::from_fn(|l| p[l].b),
            side: PairSide::lanes(p.map(|p| &p.side)),
        }
    }
}

impl PressureEntropySph {
    /// The pair's terms (module docs), for one pair or lanes of pairs alike.
    #[inline(always)]
    fn pair_terms<K: Kernel, T: Real, const D: usize>(
        &self,
        pi: &Packed<D, T>,
        pj: &Packed<D, T>,
        dx: &[T; D],
        r: T,
    ) -> [PairTerms<T, D>; 2] {
        sph_pair_terms::<K, T, D>(
            &self.viscosity,
            &self.conductivity,
            (&pi.vel, &pi.side),
            (&pj.vel, &pj.side),
            dx,
            r,
            |gi, gj, w| {
                // (gamma-1)^2 u_i u_j f_ij / P_i (Hopkins 2013 eqs. 8-9): see `Packed::a`.
                let ci = pi.a * pj.side.u - pi.b;
                let cj = pj.a * pi.side.u - pj.b;
                (ci * gi + cj * gj, ci * w * gi, cj * w * gj)
            },
        )
    }
}

impl<const D: usize> Hydrodynamics<D> for PressureEntropySph {
    type Packed = Packed<D>;
    type ForceAcc = ForceAcc<D>;
    type GradientAcc = ();

    fn kernel(&self) -> KernelKind {
        self.kernel
    }
    const WEIGHTED_DENSITY: bool = true;

    /// w_j = m_j u_j: the weighted sum is the energy density y_i (Saitoh & Makino 2013 eq. 12).
    #[inline(always)]
    fn density_weight(&self, p: &Particles<D>, j: usize) -> f64 {
        p.mass[j] * p.u[j]
    }

    fn finish_density(&self, p: &mut Particles<D>, i: usize, s: &DensitySums<D>) {
        let omega = 1.0 + s.h / (D as f64 * s.rho) * s.dw_dh;
        p.sph.omega[i] = omega;
        p.div_v[i] = s.div_v_sum / (omega * s.rho);
        // P_i = (gamma - 1) sum_j m_j u_j W_ij (Saitoh & Makino 2013 eq. 12).
        p.pressure[i] = self.gamma_minus_1 * s.weighted;
        // q_i = h_i (dy_i/dh_i) / (D rho_i Omega_i): the h-dependence of y through the
        // mass-density constraint on h (Hopkins 2013 eq. 8).
        p.sph.hydro_aux[i] = match self.h_from {
            SmoothingFrom::Density => s.h * s.weighted_dh / (D as f64 * s.rho * omega),
            // With h fixed by y itself (x~ = x in Hopkins 2013 eq. 8) f_ij is independent of
            // j: f_ij = 1 / Omega_y,i, Omega_y = 1 + h_i / (D y_i) dy_i/dh_i (grad-h SPH with y
            // in place of rho). Stored here in place of q.
            SmoothingFrom::Pressure => 1.0 / (1.0 + s.h * s.weighted_dh / (D as f64 * s.weighted)),
        };
        p.sound_speed[i] = self.eos.sound_speed(p.rho[i], p.u[i]);
        self.viscosity.switch.finish_density(p, i, s);
    }

    #[inline(always)]
    fn pack(&self, p: &Particles<D>, j: usize) -> Packed<D> {
        let u = p.u[j];
        let g = self.gamma_minus_1;
        let pressure = p.pressure[j];
        let pfac = if pressure > 0.0 {
            g * g * u / pressure
        } else {
            0.0
        };
        let aux = p.sph.hydro_aux[j];
        let (a, b) = match self.h_from {
            SmoothingFrom::Density => (pfac, pfac * aux),
            SmoothingFrom::Pressure => (pfac * aux, 0.0),
        };
        Packed {
            vel: p.vel[j].0,
            a,
            b,
            side: PairSide {
                mass: p.mass[j],
                h: p.h[j],
                rho: p.rho[j],
                sound_speed: p.sound_speed[j],
                alpha: p.visc.alpha[j],
                u,
                pressure,
            },
        }
    }

    #[inline(always)]
    fn reflect(&self, packed: &mut Packed<D>, axis: usize) {
        packed.vel[axis] = -packed.vel[axis];
    }

    #[inline(always)]
    fn force_pair<K: Kernel>(
        &self,
        acc: &mut ForceAcc<D>,
        pi: &Packed<D>,
        pj: &Packed<D>,
        dx: Vector<D>,
        r: f64,
    ) {
        acc.add(&self.pair_terms::<K, f64, D>(pi, pj, &dx.0, r)[0]);
    }

    #[inline(always)]
    fn force_lanes<K: Kernel>(
        &self,
        acc: &mut ForceAcc<D>,
        pi: &Packed<D>,
        pj: [&Packed<D>; LANES],
        dx: &[Lanes; D],
        r: Lanes,
        n: usize,
    ) {
        let pi = Packed::lanes([pi; LANES]);
        let terms = self.pair_terms::<K, Lanes, D>(&pi, &Packed::lanes(pj), dx, r);
        acc.add_lanes(&terms[0], n);
    }

    #[inline(always)]
    fn force_pair_both<K: Kernel>(
        &self,
        acc_i: &mut ForceAcc<D>,
        acc_j: &mut ForceAcc<D>,
        pi: &Packed<D>,
        pj: &Packed<D>,
        dx: Vector<D>,
        r: f64,
    ) {
        let [ti, tj] = self.pair_terms::<K, f64, D>(pi, pj, &dx.0, r);
        acc_i.add(&ti);
        acc_j.add(&tj);
    }

    #[inline(always)]
    fn force_lanes_both<K: Kernel>(
        &self,
        acc_i: &mut ForceAcc<D>,
        accs: &mut [ForceAcc<D>],
        js: &[usize; LANES],
        pi: &Packed<D>,
        pj: [&Packed<D>; LANES],
        dx: &[Lanes; D],
        r: Lanes,
        n: usize,
    ) {
        let terms =
            self.pair_terms::<K, Lanes, D>(&Packed::lanes([pi; LANES]), &Packed::lanes(pj), dx, r);
        acc_i.add_lanes_both(accs, js, &terms, n);
    }

    /// A predicted (inactive, block-timestep) neighbour: its sound speed follows the predicted
    /// u; its smoothed pressure and q stay at their last density-pass values (no prediction of
    /// y = sum_j m_j u_j W_ij is made: a limitation under block timesteps).
    fn predicted(&self, p: &mut Particles<D>, i: usize) {
        p.sound_speed[i] = self.eos.sound_speed(p.rho[i], p.u[i]);
    }

    fn finish_force(&self, p: &mut Particles<D>, i: usize, acc: &ForceAcc<D>) {
        p.acc[i] = acc.acc;
        p.du_dt[i] = acc.du_dt;
        p.v_signal[i] = acc.v_signal;
    }

    /// The Courant condition (`hydro::courant_timestep`).
    fn timestep(&self, p: &Particles<D>, i: usize) -> f64 {
        crate::hydro::courant_timestep(self.courant, p, i)
    }

    fn velocity_gradient(&self) -> bool {
        self.viscosity.switch.needs_gradient()
    }

    fn h_from_weight(&self) -> bool {
        self.h_from == SmoothingFrom::Pressure
    }

    fn evolve_switch(&self, p: &mut Particles<D>, i: usize, dt: f64) {
        self.viscosity
            .switch
            .evolve(p, i, dt, self.kernel.support());
    }
}
