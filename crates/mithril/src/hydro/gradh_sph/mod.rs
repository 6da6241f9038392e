//! Density-energy SPH with grad-h terms: the scheme of the lecture.
//!
//! Momentum (Springel & Hernquist 2002 eq. 12; Price & Monaghan 2004):
//!   dv_i/dt = -sum_j m_j [ P_i/(Omega_i rho_i^2) grad_i W(h_i) + P_j/(Omega_j rho_j^2) grad_i W(h_j) ]
//!             - sum_j m_j Pi_ij grad_i W_bar,
//! energy:
//!   du_i/dt = P_i/(Omega_i rho_i^2) sum_j m_j v_ij . grad_i W(h_i) + 1/2 sum_j m_j Pi_ij v_ij . grad_i W_bar,
//! with Omega_i = 1 + h_i/(D rho_i) sum_j m_j dW_ij/dh_i and W_bar the mean of the two kernels.
//! Every pair term is antisymmetric in (i, j), so momentum and total energy are conserved.

use crate::eos::Eos;
use crate::hydro::sph_common::{ForceAcc, PairSide, PairTerms, sph_pair_terms};
use crate::hydro::{DensitySums, Hydrodynamics};
use crate::kernel::{Kernel, KernelKind};
use crate::math::{LANES, Lanes, Real, Vector};
use crate::particles::Particles;
use crate::viscosity::Viscosity;
use crate::viscosity::conductivity::Conductivity;

pub struct GradhSph {
    pub kernel: KernelKind,
    pub eos: Eos,
    pub viscosity: Viscosity,
    /// Courant factor of the hydro timestep.
    pub courant: f64,
    /// Artificial conductivity (`viscosity::conductivity`); none unless `with_conductivity`.
    pub conductivity: Conductivity,
}

impl GradhSph {
    /// The scheme with the M4 kernel (`with_kernel` for another).
    pub fn new(eos: Eos, viscosity: Viscosity, courant: f64) -> Self {
        Self {
            kernel: KernelKind::M4,
            eos,
            viscosity,
            courant,
            conductivity: Conductivity::default(),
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
}

/// A particle as the pair loop sees it (`f64`), or lanes of particles (`Lanes`).
#[derive(Clone, Copy, Debug)]
pub struct Packed<const D: usize, T = f64> {
    pub vel: [T; D],
    /// P / (Omega rho^2).
    pub pfac: T,
    /// What the dissipative terms read (`hydro::sph_common`).
    pub side: PairSide<T>,
}

impl<const D: usize> Packed<D> {
    /// Lane l holds `p[l]`.
    #[inline(always)]
    fn lanes(p: [&Self; LANES]) -> Packed<D, Lanes> {
        Packed {
            vel: std::array::from_fn(|k| Lanes::from_fn(|l| p[l].vel[k])),
            pfac: Lanes::from_fn(|l| p[l].pfac),
            side: PairSide::lanes(p.map(|p| &p.side)),
        }
    }

    /// This particle in every lane.
    #[inline(always)]
    fn splat(&self) -> Packed<D, Lanes> {
        Self::lanes([self; LANES])
    }
}

impl GradhSph {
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
            // The grad-h pressure terms, with the Omega factors in pfac.
            |gi, gj, w| {
                (
                    pi.pfac * gi + pj.pfac * gj,
                    pi.pfac * w * gi,
                    pj.pfac * w * gj,
                )
            },
        )
    }
}

impl<const D: usize> Hydrodynamics<D> for GradhSph {
    type Packed = Packed<D>;
    type ForceAcc = ForceAcc<D>;
    type GradientAcc = ();

    fn kernel(&self) -> KernelKind {
        self.kernel
    }

    fn finish_density(&self, p: &mut Particles<D>, i: usize, s: &DensitySums<D>) {
        let omega = 1.0 + s.h / (D as f64 * s.rho) * s.dw_dh;
        p.sph.omega[i] = omega;
        p.div_v[i] = s.div_v_sum / (omega * s.rho);
        if let Some(u) = self.eos.u_of_density(s.rho) {
            p.u[i] = u;
        }
        p.pressure[i] = self.eos.pressure(s.rho, p.u[i]);
        p.sound_speed[i] = self.eos.sound_speed(s.rho, p.u[i]);
        // The viscosity switch (Balsara alpha, corrected div v and curl v, CD limiter).
        self.viscosity.switch.finish_density(p, i, s);
    }

    #[inline(always)]
    fn pack(&self, p: &Particles<D>, j: usize) -> Packed<D> {
        let rho = p.rho[j];
        Packed {
            vel: p.vel[j].0,
            pfac: p.pressure[j] / (p.sph.omega[j] * rho * rho),
            side: PairSide {
                mass: p.mass[j],
                h: p.h[j],
                rho,
                sound_speed: p.sound_speed[j],
                alpha: p.visc.alpha[j],
                u: p.u[j],
                pressure: p.pressure[j],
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
        let terms = self.pair_terms::<K, Lanes, D>(&pi.splat(), &Packed::lanes(pj), dx, r);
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
        let terms = self.pair_terms::<K, Lanes, D>(&pi.splat(), &Packed::lanes(pj), dx, r);
        acc_i.add_lanes_both(accs, js, &terms, n);
    }

    fn predicted(&self, p: &mut Particles<D>, i: usize) {
        if let Some(u) = self.eos.u_of_density(p.rho[i]) {
            p.u[i] = u;
        }
        p.pressure[i] = self.eos.pressure(p.rho[i], p.u[i]);
        p.sound_speed[i] = self.eos.sound_speed(p.rho[i], p.u[i]);
    }

    fn finish_force(&self, p: &mut Particles<D>, i: usize, acc: &ForceAcc<D>) {
        p.acc[i] = acc.acc;
        p.du_dt[i] = if self.eos.evolves_energy() {
            acc.du_dt
        } else {
            0.0
        };
        p.v_signal[i] = acc.v_signal;
    }

    /// The Courant condition (`hydro::courant_timestep`).
    fn timestep(&self, p: &Particles<D>, i: usize) -> f64 {
        crate::hydro::courant_timestep(self.courant, p, i)
    }

    fn velocity_gradient(&self) -> bool {
        self.viscosity.switch.needs_gradient()
    }

    fn evolve_switch(&self, p: &mut Particles<D>, i: usize, dt: f64) {
        self.viscosity
            .switch
            .evolve(p, i, dt, self.kernel.support());
    }
}
