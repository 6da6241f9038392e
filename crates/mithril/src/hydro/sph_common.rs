//! What the two SPH schemes share in their force loop: the per-particle accumulator and the
//! dissipative pair terms (artificial viscosity and conductivity) with the pair's contribution
//! to a_i, du_i/dt and the signal velocity. Each scheme supplies only its own pressure term.

use crate::hydro::Accumulator;
use crate::kernel::Kernel;
use crate::math::lanes::{dot, sub};
use crate::math::{LANES, Lanes, Real, Vector};
use crate::viscosity::Viscosity;
use crate::viscosity::conductivity::Conductivity;

/// Force-loop sums of one particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct ForceAcc<const D: usize> {
    pub acc: Vector<D>,
    pub du_dt: f64,
    pub v_signal: f64,
}

/// The neighbour-side quantities the shared terms read, of one particle (`f64`) or of lanes
/// of particles (`Lanes`).
#[derive(Clone, Copy, Debug)]
pub struct PairSide<T = f64> {
    pub mass: T,
    pub h: T,
    pub rho: T,
    pub sound_speed: T,
    pub alpha: T,
    pub u: T,
    pub pressure: T,
}

impl PairSide {
    /// Lane l holds `sides[l]`.
    #[inline(always)]
    pub fn lanes(sides: [&PairSide; LANES]) -> PairSide<Lanes> {
        let lane = |f: fn(&PairSide) -> f64| Lanes::from_fn(|l| f(sides[l]));
        PairSide {
            mass: lane(|s| s.mass),
            h: lane(|s| s.h),
            rho: lane(|s| s.rho),
            sound_speed: lane(|s| s.sound_speed),
            alpha: lane(|s| s.alpha),
            u: lane(|s| s.u),
            pressure: lane(|s| s.pressure),
        }
    }
}

/// What one pair adds to particle i's force sums.
#[derive(Clone, Copy, Debug)]
pub struct PairTerms<T, const D: usize> {
    pub dv_dt: [T; D],
    pub du_dt: T,
    pub v_signal: T,
}

/// The pair's terms on both particles from its force factor `f` (the same from both sides)
/// and the energy terms `du_i`, `du_j` (holding the scheme's pressure terms) with the
/// artificial viscosity Pi_ij at the mean kernel gradient g_bar = (g_i + g_j)/2 added:
/// f += Pi_ij g_bar, du += Pi_ij w g_bar / 2 (Monaghan 1997; Price 2012 eq. 101), and the
/// artificial conductivity (Price 2008 eq. 28; Wadsley et al. 2008): dv_i/dt = -m_j f dx / r,
/// du_i/dt = m_j du_i, dv_j/dt = m_i f dx / r, du_j/dt = m_i du_j, and the signal velocity.
/// `w` = (v_i - v_j) . dx / r. One pair (`T = f64`) or lanes of pairs (`Lanes`), by the same
/// operations; each side's terms are bit for bit those computed from that side alone (every
/// shared factor is symmetric in i and j, the conductivity antisymmetric, in IEEE
/// arithmetic).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn pair_terms<T: Real, const D: usize>(
    viscosity: &Viscosity,
    conductivity: &Conductivity,
    i: &PairSide<T>,
    j: &PairSide<T>,
    dx: &[T; D],
    r: T,
    w: T,
    g_bar: T,
    (f, du_i, du_j): (T, T, T),
) -> [PairTerms<T, D>; 2] {
    let rinv = T::splat(1.0) / r;
    let rho_bar = T::splat(0.5) * (i.rho + j.rho);
    let pi_ij = viscosity.pi_ij(
        T::splat(0.5) * (i.alpha + j.alpha),
        w,
        r,
        i.sound_speed,
        j.sound_speed,
        rho_bar,
        T::splat(0.5) * (i.h + j.h),
    );
    let f = f + pi_ij * g_bar;
    let viscous = T::splat(0.5) * pi_ij * w * g_bar;
    let heat = conductivity.du_dt(i.u, j.u, i.pressure, j.pressure, w, rho_bar, g_bar);
    let v_signal = viscosity.signal_velocity(w, i.sound_speed, j.sound_speed);
    let (kick_i, kick_j) = (j.mass * f * rinv, i.mass * f * rinv);
    [
        PairTerms {
            dv_dt: std::array::from_fn(|k| -(dx[k] * kick_i)),
            du_dt: j.mass * (du_i + viscous + heat),
            v_signal,
        },
        PairTerms {
            dv_dt: std::array::from_fn(|k| dx[k] * kick_j),
            du_dt: i.mass * (du_j + viscous - heat),
            v_signal,
        },
    ]
}

/// The pair terms on both particles of an SPH scheme whose own part is
/// `pressure(g_i, g_j, w) -> (f, du_i, du_j)` (`pair_terms`), with g_i = dW/dr(r, h_i),
/// g_j = dW/dr(r, h_j) and w = v_ij . r_ij / r: the kernel gradients, w and the dissipative
/// terms that both SPH schemes share. A caller that needs only i's terms takes the first;
/// the other's arithmetic is then dead code and compiled away.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn sph_pair_terms<K: Kernel, T: Real, const D: usize>(
    viscosity: &Viscosity,
    conductivity: &Conductivity,
    (vel_i, i): (&[T; D], &PairSide<T>),
    (vel_j, j): (&[T; D], &PairSide<T>),
    dx: &[T; D],
    r: T,
    pressure: impl FnOnce(T, T, T) -> (T, T, T),
) -> [PairTerms<T, D>; 2] {
    let gi = K::dw_dr_lanes::<D, T>(r, i.h);
    let gj = K::dw_dr_lanes::<D, T>(r, j.h);
    let rinv = T::splat(1.0) / r;
    let w = dot(&sub(vel_i, vel_j), dx) * rinv;
    pair_terms(
        viscosity,
        conductivity,
        i,
        j,
        dx,
        r,
        w,
        T::splat(0.5) * (gi + gj),
        pressure(gi, gj, w),
    )
}

impl<const D: usize> Accumulator for ForceAcc<D> {
    #[inline(always)]
    fn merge(&mut self, o: &Self) {
        self.acc += o.acc;
        self.du_dt += o.du_dt;
        self.v_signal = self.v_signal.max(o.v_signal);
    }
}

impl<const D: usize> ForceAcc<D> {
    /// Adds one pair's terms.
    #[inline(always)]
    pub fn add(&mut self, t: &PairTerms<f64, D>) {
        for k in 0..D {
            self.acc[k] += t.dv_dt[k];
        }
        self.du_dt += t.du_dt;
        self.v_signal = self.v_signal.max(t.v_signal);
    }

    /// Adds the terms of lanes 0..n, in lane order: the sums of adding the pairs one at a
    /// time.
    #[inline(always)]
    pub fn add_lanes(&mut self, t: &PairTerms<Lanes, D>, n: usize) {
        for l in 0..n {
            for k in 0..D {
                self.acc[k] += t.dv_dt[k].0[l];
            }
            self.du_dt += t.du_dt.0[l];
            self.v_signal = self.v_signal.max(t.v_signal.0[l]);
        }
    }

    /// Adds the terms of lane `l` alone.
    #[inline(always)]
    fn add_lane(&mut self, t: &PairTerms<Lanes, D>, l: usize) {
        for k in 0..D {
            self.acc[k] += t.dv_dt[k].0[l];
        }
        self.du_dt += t.du_dt.0[l];
        self.v_signal = self.v_signal.max(t.v_signal.0[l]);
    }

    /// Adds lanes 0..n of both sides' terms (`pair_terms`): i's to `self` in lane order,
    /// lane l's of the neighbours to `accs[js[l]]` (`Hydrodynamics::force_lanes_both`).
    #[inline(always)]
    pub fn add_lanes_both(
        &mut self,
        accs: &mut [ForceAcc<D>],
        js: &[usize; LANES],
        [ti, tj]: &[PairTerms<Lanes, D>; 2],
        n: usize,
    ) {
        self.add_lanes(ti, n);
        for (l, &j) in js.iter().enumerate().take(n) {
            accs[j].add_lane(tj, l);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eos::Eos;
    use crate::hydro::Hydrodynamics;
    use crate::hydro::gradh_sph::GradhSph;
    use crate::hydro::pressure_entropy_sph::PressureEntropySph;
    use crate::kernel::{M4, WendlandC4};
    use crate::math::Random;
    use crate::particles::Particles;
    use crate::viscosity::conductivity::{ConductivityForm, Params as CondParams};
    use crate::viscosity::switch::Switch;
    use crate::viscosity::{Params, ViscosityForm};

    /// 14 particles with random states around particle 0, some approaching it and some not.
    fn particles() -> Particles<3> {
        let mut rng = Random::new(11);
        let mut p = Particles::<3>::with_capacity(14);
        for id in 0..14 {
            let pos = Vector::from_fn(|_| rng.uniform_in(-0.15, 0.15));
            let vel = Vector::from_fn(|_| rng.uniform_in(-1.0, 1.0));
            let (m, u, h) = (
                rng.uniform_in(0.5, 1.5),
                rng.uniform_in(0.1, 3.0),
                rng.uniform_in(0.08, 0.12),
            );
            p.push(id, m, pos, vel, u, h);
            let i = id as usize;
            p.rho[i] = rng.uniform_in(0.5, 2.0);
            p.sph.omega[i] = rng.uniform_in(0.9, 1.1);
            p.sph.hydro_aux[i] = rng.uniform_in(-0.1, 0.1);
            p.pressure[i] = 0.4 * p.rho[i] * u;
            p.sound_speed[i] = (1.4 * 0.4 * u).sqrt();
            p.visc.alpha[i] = rng.uniform_in(0.1, 1.0);
        }
        p
    }

    /// The force sums on particle 0 from its 13 neighbours, one pair at a time and in lanes
    /// (a full batch of `LANES`, then a partial one): the same bits.
    fn lanes_match<S: Hydrodynamics<3, ForceAcc = ForceAcc<3>>, K: Kernel>(scheme: &S) {
        let p = particles();
        let pi = scheme.pack(&p, 0);
        let packed: Vec<S::Packed> = (1..14).map(|j| scheme.pack(&p, j)).collect();
        let dx: Vec<Vector<3>> = (1..14).map(|j| p.pos[0] - p.pos[j]).collect();
        let mut one = ForceAcc::default();
        for (pj, dx) in packed.iter().zip(&dx) {
            scheme.force_pair::<K>(&mut one, &pi, pj, *dx, dx.norm());
        }
        let mut lanes = ForceAcc::default();
        for first in (0..13).step_by(LANES) {
            let n = (13 - first).min(LANES);
            let at = |l: usize| first + if l < n { l } else { 0 };
            let d: [Lanes; 3] = std::array::from_fn(|k| Lanes::from_fn(|l| dx[at(l)][k]));
            let r = Lanes::from_fn(|l| dx[at(l)].norm());
            let pj = std::array::from_fn(|l| &packed[at(l)]);
            scheme.force_lanes::<K>(&mut lanes, &pi, pj, &d, r, n);
        }
        assert!(one.du_dt != 0.0 && one.v_signal > 0.0);
        for k in 0..3 {
            assert_eq!(one.acc[k].to_bits(), lanes.acc[k].to_bits(), "a[{k}]");
        }
        assert_eq!(one.du_dt.to_bits(), lanes.du_dt.to_bits(), "du/dt");
        assert_eq!(one.v_signal.to_bits(), lanes.v_signal.to_bits(), "v_signal");
    }

    /// Both sides of every pair of particle 0 with its 13 neighbours at once
    /// (`force_pair_both`, `force_lanes_both`) against `force_pair` from each side: the same
    /// bits on both particles.
    fn both_sides_match<S: Hydrodynamics<3, ForceAcc = ForceAcc<3>>, K: Kernel>(scheme: &S) {
        let p = particles();
        let packed: Vec<S::Packed> = (0..14).map(|j| scheme.pack(&p, j)).collect();
        let dx: Vec<Vector<3>> = (0..14).map(|j| p.pos[0] - p.pos[j]).collect();
        let mut one = [ForceAcc::default(); 14];
        for j in 1..14 {
            let (a, b) = one.split_at_mut(j);
            scheme.force_pair::<K>(&mut a[0], &packed[0], &packed[j], dx[j], dx[j].norm());
            scheme.force_pair::<K>(&mut b[0], &packed[j], &packed[0], -dx[j], dx[j].norm());
        }
        let mut pair = [ForceAcc::default(); 14];
        for j in 1..14 {
            let (a, b) = pair.split_at_mut(j);
            let (pi, pj, r) = (&packed[0], &packed[j], dx[j].norm());
            scheme.force_pair_both::<K>(&mut a[0], &mut b[0], pi, pj, dx[j], r);
        }
        let mut lanes = [ForceAcc::default(); 14];
        for first in (1..14).step_by(LANES) {
            let n = (14 - first).min(LANES);
            let at = |l: usize| first + if l < n { l } else { 0 };
            let d: [Lanes; 3] = std::array::from_fn(|k| Lanes::from_fn(|l| dx[at(l)][k]));
            let r = Lanes::from_fn(|l| dx[at(l)].norm());
            let pj = std::array::from_fn(|l| &packed[at(l)]);
            let js = std::array::from_fn(|l| at(l) - 1);
            let (a, b) = lanes.split_at_mut(1);
            scheme.force_lanes_both::<K>(&mut a[0], b, &js, &packed[0], pj, &d, r, n);
        }
        for (name, got) in [("force_pair_both", &pair), ("force_lanes_both", &lanes)] {
            let heated = one.iter().filter(|o| o.du_dt != 0.0).count();
            assert!(
                heated > 7 && one.iter().all(|o| o.v_signal > 0.0),
                "{heated}"
            );
            for (i, (o, g)) in one.iter().zip(got.iter()).enumerate() {
                for k in 0..3 {
                    assert_eq!(
                        o.acc[k].to_bits(),
                        g.acc[k].to_bits(),
                        "{name}: a[{k}] of {i}"
                    );
                }
                assert_eq!(o.du_dt.to_bits(), g.du_dt.to_bits(), "{name}: du/dt of {i}");
                assert_eq!(
                    o.v_signal.to_bits(),
                    g.v_signal.to_bits(),
                    "{name}: v_sig of {i}"
                );
            }
        }
    }

    /// Both SPH schemes with each viscosity form and each conductivity.
    fn configurations() -> Vec<(GradhSph, PressureEntropySph)> {
        let mut all = Vec::new();
        for form in [ViscosityForm::Monaghan97, ViscosityForm::LattanzioMonaghan] {
            for cond in [ConductivityForm::Price2008, ConductivityForm::Wadsley2008] {
                let viscosity = Viscosity {
                    form,
                    beta: 2.0,
                    switch: Switch::new(&Params::default()),
                };
                let conductivity = Conductivity::new(&CondParams {
                    form: cond,
                    alpha_u: 1.0,
                });
                let gradh = GradhSph::new(Eos::Adiabatic { gamma: 1.4 }, viscosity, 0.2)
                    .with_conductivity(conductivity);
                let entropy =
                    PressureEntropySph::new(1.4, viscosity, 0.2).with_conductivity(conductivity);
                all.push((gradh, entropy));
            }
        }
        all
    }

    #[test]
    fn both_sides_at_once_give_each_sides_terms() {
        for (gradh, entropy) in configurations() {
            both_sides_match::<_, M4>(&gradh);
            both_sides_match::<_, WendlandC4>(&gradh);
            both_sides_match::<_, M4>(&entropy);
            both_sides_match::<_, WendlandC4>(&entropy);
        }
    }

    #[test]
    fn lanes_give_the_sums_of_one_pair_at_a_time() {
        for (gradh, entropy) in configurations() {
            lanes_match::<_, M4>(&gradh);
            lanes_match::<_, WendlandC4>(&gradh);
            lanes_match::<_, M4>(&entropy);
            lanes_match::<_, WendlandC4>(&entropy);
        }
    }
}
