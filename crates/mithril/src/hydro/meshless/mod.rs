//! The meshless schemes of Hopkins (2015, GIZMO; Lanson & Vila 2008): particles that move with
//! the flow and exchange conserved quantities through effective faces with the pair's Riemann
//! solution instead of SPH's pressure and viscosity terms. Meshless finite mass (MFM) keeps the
//! masses fixed; meshless finite volume (MFV) also moves mass through the faces.
//!
//! Each step, after the engine's density loop (h from the number density, h_i = eta V_i^(1/D)):
//!
//! * volumes: omega_i = sum_j W(x_ij, h_i), V_i = 1/omega_i, rho_i = m_i / V_i
//!   (Hopkins 2015 eqs. 6-7, 27);
//! * gradient pass: E_i = sum_j (x_j - x_i)(x_j - x_i)^T psi_j(x_i) with
//!   psi_j(x_i) = W(x_ij, h_i) / omega_i, B_i = E_i^(-1) (eq. 14), and the second-order
//!   least-squares gradient of each primitive (rho, v, P),
//!   (grad q)_i = sum_j (q_j - q_i) B_i (x_j - x_i) psi_j(x_i) (eqs. 12-13), slope limited;
//! * flux pass: the effective face A_ij = V_i psi~_j(x_i) - V_j psi~_i(x_j) with
//!   psi~_j(x_i) = B_i (x_j - x_i) psi_j(x_i) (eq. 18), the primitives reconstructed linearly to
//!   the mid-point face, the Riemann problem along A_ij in the frame of the face velocity
//!   w = (v_i + v_j)/2, and then
//!   - MFM: the fluxes of a face that moves with the contact (no mass flux),
//!     dp_i/dt = -sum_j p* A_ij, dE_i/dt = -sum_j p* (w . A_ij + u* |A_ij|) (sec. 2.5);
//!   - MFV: the Godunov flux F' sampled at the face in its own frame, boosted to the lab frame
//!     (F_m = F'_m, F_p = F'_p + w F'_m, F_E = F'_E + w . F'_p + |w|^2 F'_m / 2; Hopkins 2015
//!     sec. 2.4), with dQ_i/dt = -sum_j F_Q |A_ij| for Q = m, p, E.
//!
//! A_ji = -A_ij and the Riemann solution is mirror-symmetric, so mass, momentum and total
//! energy change only by antisymmetric pair terms. The driver's leapfrog kicks the total energy
//! (`kick_energy`) and, for MFV, the mass and momentum (`kick_momentum`), so the sums of m,
//! m v and m (u + v^2/2) are conserved to round-off, not only in the semi-discrete equations.
//! The leapfrog's kicks are time-centred about the flux evaluation, as MUSCL-Hancock's
//! half-step prediction is for a forward Euler update, so no separate half-step prediction of
//! the face states is made. MFV's dual-energy switch (`cold`) gives up exact conservation
//! where the thermal energy is too small a part of the total to be resolved by it. With
//! gravity, MFV's energy kick adds the work done on the mass that moves through the faces
//! (`kick_energy`), without which mass falling from particle to particle would release
//! potential energy that no particle gains.

pub mod fields;
pub mod limiter;

use crate::eos::Eos;
use crate::hydro::riemann::{FaceState, Primitive, RiemannSolverKind};
use crate::hydro::{Accumulator, DensitySums, Hydrodynamics, Motion};
use crate::kernel::{Kernel, KernelKind};
use crate::math::{Matrix, Vector};
use crate::particles::Particles;

use fields::MeshlessFields;
use limiter::{SlopeLimiter, barth_jespersen, pairwise};

/// Which of the two meshless methods (Hopkins 2015 sec. 2.4-2.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Meshless finite mass: faces move with the contact, no mass flux.
    FiniteMass,
    /// Meshless finite volume: faces move with the mean particle velocity, and mass flows.
    FiniteVolume,
}

/// A meshless scheme. The kernel and the method are run-time choices: the kernel becomes a type
/// in each pair loop (`with_kernel!`), and the method selects one of two flux formulas per
/// pair (a branch that never changes within a run) rather than doubling the number of
/// monomorphised simulations.
pub struct Meshless {
    pub kernel: KernelKind,
    pub method: Method,
    pub eos: Eos,
    /// Adiabatic index of the Riemann problem (the ideal gas of `eos`).
    pub gamma: f64,
    pub courant: f64,
    pub solver: RiemannSolverKind,
    pub limiter: SlopeLimiter,
    /// beta of the per-particle limiter (`hydro.slope_beta`).
    pub beta: f64,
    /// eta of the dual-energy switch (`hydro.dual_energy_eta`; 0: off).
    pub dual_energy: f64,
    /// Block timesteps (`time.block_levels` > 1): pair terms weighted by the pair's clock
    /// (`Hydrodynamics::PAIR_EXCHANGE`).
    pub block: bool,
    /// The sound speed of an isothermal gas (`eos.kind = "isothermal"`): the faces then carry
    /// P = c^2 rho and the isothermal Riemann problem, and no energy.
    pub isothermal: Option<f64>,
}

impl Meshless {
    /// The scheme with the M4 kernel (`with_kernel` for another).
    pub fn new(
        method: Method,
        eos: Eos,
        gamma: f64,
        courant: f64,
        solver: RiemannSolverKind,
        limiter: SlopeLimiter,
        beta: f64,
    ) -> Self {
        Self {
            kernel: KernelKind::M4,
            method,
            eos,
            gamma,
            courant,
            solver,
            limiter,
            beta,
            dual_energy: 0.0,
            block: false,
            isothermal: match eos {
                Eos::Isothermal { sound_speed, .. } => Some(sound_speed),
                _ => None,
            },
        }
    }

    /// The same scheme with the kernel `kernel`.
    pub fn with_kernel(mut self, kernel: KernelKind) -> Self {
        self.kernel = kernel;
        self
    }

    /// With the dual-energy switch of parameter `eta` (`hydro.dual_energy_eta`).
    pub fn with_dual_energy(mut self, eta: f64) -> Self {
        self.dual_energy = eta;
        self
    }

    /// On block timesteps (`time.block_levels` > 1).
    pub fn with_block_timesteps(mut self, block: bool) -> Self {
        self.block = block;
        self
    }

    /// Whether a particle with specific thermal energy `u` and velocity `v` is in the
    /// dual-energy regime: u < eta (u + v^2/2), where the total-energy update can no longer
    /// resolve u (the dual-energy test of Bryan et al. 1995). MFV only: MFM's energy kick works
    /// on u itself (its rates cancel at O(dt), not at the size of v^2) and keeps the thermal
    /// energy of cold inflows without it (Noh 2D, 60 across: energy to 4e-14 without the
    /// switch, 7e-3 with it), so MFM keeps total energy to round-off.
    #[inline(always)]
    fn cold<const D: usize>(&self, u: f64, v: &Vector<D>) -> bool {
        self.method == Method::FiniteVolume && u < self.dual_energy * (u + 0.5 * v.norm2())
    }

    /// The adiabatic rate du/dt = -(P/rho) div v of particle `i` (no shock heating), from the
    /// stored state of its last evaluation.
    #[inline(always)]
    fn adiabatic_rate<const D: usize>(p: &Particles<D>, i: usize) -> f64 {
        -p.pressure[i] / p.rho[i] * p.div_v[i]
    }
}

/// A particle as both pair passes see it.
#[derive(Clone, Copy, Debug)]
pub struct Packed<const D: usize> {
    vel: Vector<D>,
    rho: f64,
    pressure: f64,
    sound_speed: f64,
    h: f64,
    /// V^2 = (m / rho)^2: A_ij's weight of B_i (x_j - x_i) W(x_ij, h_i).
    vol2: f64,
    b: Matrix<D>,
    grad_rho: Vector<D>,
    grad_p: Vector<D>,
    grad_v: Matrix<D>,
    /// Block timesteps: the time since its last evaluation, and whether it is evaluated now.
    since: f64,
    active: bool,
}

/// The gradient pass's sums over i's neighbours within its own support.
#[derive(Clone, Copy, Debug)]
pub struct GradientSums<const D: usize> {
    /// sum_j (x_j - x_i)(x_j - x_i)^T W_ij.
    e: Matrix<D>,
    /// sum_j (q_j - q_i)(x_j - x_i) W_ij for rho and P, and row a of `v` for v_a.
    rho: Vector<D>,
    p: Vector<D>,
    v: Matrix<D>,
    rho_range: (f64, f64),
    p_range: (f64, f64),
    v_lo: Vector<D>,
    v_hi: Vector<D>,
    /// The largest neighbour separation: faces lie within half of it.
    r_max: f64,
}

impl<const D: usize> Default for GradientSums<D> {
    fn default() -> Self {
        Self {
            e: Matrix::zero(),
            rho: Vector::zero(),
            p: Vector::zero(),
            v: Matrix::zero(),
            rho_range: (f64::INFINITY, f64::NEG_INFINITY),
            p_range: (f64::INFINITY, f64::NEG_INFINITY),
            v_lo: Vector::splat(f64::INFINITY),
            v_hi: Vector::splat(f64::NEG_INFINITY),
            r_max: 0.0,
        }
    }
}

/// The flux pass's sums: the rates of mass (MFV only), momentum and total energy (for an
/// inactive particle under block timesteps: the impulses, rates times the pair's time).
#[derive(Clone, Copy, Debug, Default)]
pub struct FluxSums<const D: usize> {
    mass: f64,
    /// MFV: sum_j (dm/dt)_(j->i) (x_i - x_j) / 2 (`MeshlessFields::mass_lever`).
    mass_lever: Vector<D>,
    momentum: Vector<D>,
    energy: f64,
    v_signal: f64,
}

impl<const D: usize> FluxSums<D> {
    /// Adds one face's terms `d`.
    #[inline(always)]
    fn add(&mut self, d: &Self) {
        self.mass += d.mass;
        self.mass_lever += d.mass_lever;
        self.momentum += d.momentum;
        self.energy += d.energy;
    }

    /// Adds one face's terms `d` with weight `w`.
    #[inline(always)]
    fn add_weighted(&mut self, d: &Self, w: f64) {
        self.mass += d.mass * w;
        self.mass_lever += d.mass_lever * w;
        self.momentum += d.momentum * w;
        self.energy += d.energy * w;
    }
}

impl<const D: usize> Accumulator for FluxSums<D> {
    fn merge(&mut self, o: &Self) {
        self.add(o);
        self.v_signal = self.v_signal.max(o.v_signal);
    }
}

impl<const D: usize> Accumulator for GradientSums<D> {
    fn merge(&mut self, o: &Self) {
        self.e += o.e;
        self.rho += o.rho;
        self.p += o.p;
        self.v += o.v;
        for (range, other) in [
            (&mut self.rho_range, o.rho_range),
            (&mut self.p_range, o.p_range),
        ] {
            range.0 = range.0.min(other.0);
            range.1 = range.1.max(other.1);
        }
        self.v_lo = self.v_lo.min(&o.v_lo);
        self.v_hi = self.v_hi.max(&o.v_hi);
        self.r_max = self.r_max.max(o.r_max);
    }
}

fn fields<const D: usize>(p: &Particles<D>) -> &MeshlessFields<D> {
    p.meshless
        .as_ref()
        .expect("the meshless scheme adds its fields when the simulation is assembled")
}

fn fields_mut<const D: usize>(p: &mut Particles<D>) -> &mut MeshlessFields<D> {
    p.meshless
        .as_mut()
        .expect("the meshless scheme adds its fields when the simulation is assembled")
}

fn extend(range: &mut (f64, f64), q: f64) {
    range.0 = range.0.min(q);
    range.1 = range.1.max(q);
}

impl Meshless {
    /// The primitives reconstructed from particle `own` to the mid-point face at offset
    /// `half` = x_face - x_own, limited against the neighbour's values, and the flag whether
    /// they are physical (positive density and pressure).
    #[inline(always)]
    fn face<const D: usize>(
        &self,
        own: &Packed<D>,
        other: &Packed<D>,
        half: &Vector<D>,
    ) -> (f64, Vector<D>, f64) {
        let mut rho = own.rho + own.grad_rho.dot(half);
        let mut p = own.pressure + own.grad_p.dot(half);
        let mut v = own.vel + own.grad_v.mul_vec(half);
        if self.limiter == SlopeLimiter::Pairwise {
            rho = pairwise(rho, own.rho, other.rho);
            p = pairwise(p, own.pressure, other.pressure);
            for a in 0..D {
                v[a] = pairwise(v[a], own.vel[a], other.vel[a]);
            }
        }
        if let Some(c) = self.isothermal {
            p = c * c * rho;
        }
        if rho > 0.0 && p > 0.0 {
            (rho, v, p)
        } else {
            // A first-order face where the linear reconstruction is unphysical.
            (own.rho, own.vel, own.pressure)
        }
    }
}

impl<const D: usize> Hydrodynamics<D> for Meshless {
    type Packed = Packed<D>;
    type ForceAcc = FluxSums<D>;
    type GradientAcc = GradientSums<D>;
    const WEIGHTED_DENSITY: bool = true;
    const GRADIENT_PASS: bool = true;
    /// For MFV; MFM's kicks leave the mass as it is.
    const MASS_FLUX: bool = true;

    fn kernel(&self) -> KernelKind {
        self.kernel
    }

    /// Unit weights: the weighted density sum is the number density omega_i.
    fn density_weight(&self, _parts: &Particles<D>, _j: usize) -> f64 {
        1.0
    }

    fn h_from_weight(&self) -> bool {
        true
    }

    fn add_fields(&self, parts: &mut Particles<D>) {
        if parts.meshless.is_none() {
            let mut f = MeshlessFields::<D>::default();
            crate::particles::FieldSet::<D>::resize(&mut f, parts.len());
            parts.meshless = Some(f);
        }
    }

    fn finish_density(&self, p: &mut Particles<D>, i: usize, s: &DensitySums<D>) {
        // rho_i = m_i / V_i = m_i omega_i (Hopkins 2015 eq. 27).
        let rho = p.mass[i] * s.weighted;
        p.rho[i] = rho;
        p.pressure[i] = self.eos.pressure(rho, p.u[i]);
        p.sound_speed[i] = self.eos.sound_speed(rho, p.u[i]);
    }

    #[inline(always)]
    fn pack(&self, p: &Particles<D>, j: usize) -> Packed<D> {
        let f = fields(p);
        let vol = p.mass[j] / p.rho[j];
        Packed {
            vel: p.vel[j],
            rho: p.rho[j],
            pressure: p.pressure[j],
            sound_speed: p.sound_speed[j],
            h: p.h[j],
            vol2: vol * vol,
            b: f.b_matrix[j],
            grad_rho: f.grad_rho[j],
            grad_p: f.grad_pressure[j],
            grad_v: f.grad_vel[j],
            since: f.since[j],
            active: f.active[j],
        }
    }

    /// A mirror image: vectors flip their `axis` component, tensors the entries with one index
    /// on `axis`.
    #[inline(always)]
    fn reflect(&self, q: &mut Packed<D>, axis: usize) {
        q.vel[axis] = -q.vel[axis];
        q.grad_rho[axis] = -q.grad_rho[axis];
        q.grad_p[axis] = -q.grad_p[axis];
        for k in (0..D).filter(|&k| k != axis) {
            q.b.0[axis][k] = -q.b.0[axis][k];
            q.b.0[k][axis] = -q.b.0[k][axis];
            q.grad_v.0[axis][k] = -q.grad_v.0[axis][k];
            q.grad_v.0[k][axis] = -q.grad_v.0[k][axis];
        }
    }

    #[inline(always)]
    fn gradient_pair<K: Kernel>(
        &self,
        acc: &mut GradientSums<D>,
        pi: &Packed<D>,
        pj: &Packed<D>,
        dx: Vector<D>,
        r: f64,
    ) {
        if r >= K::SUPPORT * pi.h {
            return;
        }
        let w = K::w::<D>(r, pi.h);
        let xji = -dx;
        acc.e.add_outer(&xji, &xji, w);
        acc.rho += xji * ((pj.rho - pi.rho) * w);
        acc.p += xji * ((pj.pressure - pi.pressure) * w);
        acc.v.add_outer(&(pj.vel - pi.vel), &xji, w);
        extend(&mut acc.rho_range, pj.rho);
        extend(&mut acc.p_range, pj.pressure);
        acc.v_lo = acc.v_lo.min(&pj.vel);
        acc.v_hi = acc.v_hi.max(&pj.vel);
        acc.r_max = acc.r_max.max(r);
    }

    fn finish_gradient(&self, p: &mut Particles<D>, i: usize, g: &GradientSums<D>) {
        let omega = p.rho[i] / p.mass[i];
        // (sum_j x_ji x_ji^T W_ij)^(-1); where the neighbours are degenerate (all on a line
        // in 2D or 3D) the isotropic estimate D / tr(...) stands in.
        let inv = g.e.inverse().unwrap_or_else(|| {
            let t = g.e.trace();
            Matrix::identity().scaled(if t > 0.0 { D as f64 / t } else { 0.0 })
        });
        let (rho, pr, vel) = (p.rho[i], p.pressure[i], p.vel[i]);
        let mut grad_rho = inv.mul_vec(&g.rho);
        let mut grad_p = inv.mul_vec(&g.p);
        let mut grad_v = g.v * inv;
        if self.limiter != SlopeLimiter::None {
            let d = 0.5 * g.r_max;
            let range = |r: (f64, f64), q: f64| (r.0.min(q), r.1.max(q));
            let (lo, hi) = range(g.rho_range, rho);
            grad_rho = barth_jespersen(grad_rho, rho, lo, hi, d, self.beta);
            let (lo, hi) = range(g.p_range, pr);
            grad_p = barth_jespersen(grad_p, pr, lo, hi, d, self.beta);
            for a in 0..D {
                let row = Vector::from_slice(&grad_v.0[a]);
                let (lo, hi) = range((g.v_lo[a], g.v_hi[a]), vel[a]);
                let limited = barth_jespersen(row, vel[a], lo, hi, d, self.beta);
                grad_v.0[a] = limited.0;
            }
        }
        p.div_v[i] = grad_v.trace();
        let f = fields_mut(p);
        // B_i = E_i^(-1) with E_i normalised by omega_i (psi_j = W_ij / omega_i).
        f.b_matrix[i] = inv.scaled(omega);
        f.grad_rho[i] = grad_rho;
        f.grad_pressure[i] = grad_p;
        f.grad_vel[i] = grad_v;
    }

    #[inline(always)]
    fn force_pair<K: Kernel>(
        &self,
        acc: &mut FluxSums<D>,
        pi: &Packed<D>,
        pj: &Packed<D>,
        dx: Vector<D>,
        r: f64,
    ) {
        // Block timesteps: an active particle weighs each face by the time since the pair
        // last exchanged, min(since_i, since_j), over its own since_i (its rate then carries
        // exactly the pair's impulse over its step); an inactive one collects the impulses
        // of its faces with active neighbours. Each pair's impulses are then antisymmetric
        // whatever the two particles' steps (`Hydrodynamics::PAIR_EXCHANGE`).
        let weight = if !self.block {
            1.0
        } else if pi.active {
            if pj.since < pi.since {
                pj.since / pi.since
            } else {
                1.0
            }
        } else if pj.active {
            pi.since.min(pj.since)
        } else {
            return;
        };
        let xji = -dx;
        let wi = if r < K::SUPPORT * pi.h {
            K::w::<D>(r, pi.h)
        } else {
            0.0
        };
        let wj = if r < K::SUPPORT * pj.h {
            K::w::<D>(r, pj.h)
        } else {
            0.0
        };
        // A_ij = V_i^2 W_ij(h_i) B_i x_ji + V_j^2 W_ij(h_j) B_j x_ji (Hopkins 2015 eq. 18).
        let area_vec = pi.b.mul_vec(&xji) * (wi * pi.vol2) + pj.b.mul_vec(&xji) * (wj * pj.vol2);
        let area = area_vec.norm();
        if !(area > 0.0) {
            return;
        }
        let n = area_vec / area;
        let half = xji * 0.5;
        let (rho_l, v_l, p_l) = self.face(pi, pj, &half);
        let (rho_r, v_r, p_r) = self.face(pj, pi, &(-half));
        let v_face = (pi.vel + pj.vel) * 0.5;
        // The isothermal gas is the ideal gas's gamma -> 1 limit at its faces (c^2 = P/rho).
        let g = if self.isothermal.is_some() {
            1.0
        } else {
            self.gamma
        };
        let left = FaceState {
            rho: rho_l,
            u: (v_l - v_face).dot(&n),
            p: p_l,
            c: (g * p_l / rho_l).sqrt(),
        };
        let right = FaceState {
            rho: rho_r,
            u: (v_r - v_face).dot(&n),
            p: p_r,
            c: (g * p_r / rho_r).sqrt(),
        };
        let mut d = FluxSums::<D>::default();
        match self.method {
            Method::FiniteMass => {
                let star = match self.isothermal {
                    Some(c) => self.solver.isothermal_star(&left, &right, c),
                    None => self.solver.star(&left, &right, g),
                };
                d.momentum = -(area_vec * star.pressure);
                d.energy = -(star.pressure * (v_face.dot(&area_vec) + star.velocity * area));
            }
            Method::FiniteVolume => {
                let prim = |rho: f64, v: Vector<D>, p: f64| Primitive {
                    rho,
                    v: v - v_face,
                    p,
                };
                let (l, r) = (prim(rho_l, v_l, p_l), prim(rho_r, v_r, p_r));
                let f = match self.isothermal {
                    Some(c) => self.solver.isothermal_flux(&l, &r, &n, c),
                    None => self.solver.flux(&l, &r, &n, g),
                };
                let energy = f.energy + v_face.dot(&f.momentum) + 0.5 * v_face.norm2() * f.mass;
                d.mass = -(f.mass * area);
                // (dm/dt)_(j->i) = -F_m |A_ij| flows in from x_j: times (x_i - x_j)/2.
                d.mass_lever = half * (f.mass * area);
                d.momentum = -((f.momentum + v_face * f.mass) * area);
                d.energy = -(energy * area);
            }
        }
        if self.block {
            acc.add_weighted(&d, weight);
        } else {
            acc.add(&d);
        }
        // Signal velocity c_i + c_j - min(0, v_ij . x_ij / r) (Monaghan 1997 form).
        let approach = ((pi.vel - pj.vel).dot(&dx) / r).min(0.0);
        acc.v_signal = acc.v_signal.max(pi.sound_speed + pj.sound_speed - approach);
    }

    /// Stores the rates: a = (dp/dt)/m and de/dt = (dE/dt)/m per unit of the mass at which
    /// they were evaluated, dm/dt, and du/dt = de/dt - v . a + (v^2/2 - u) (dm/dt)/m (from
    /// m u = E - |m v|^2 / 2m) for the leapfrog's prediction of u.
    fn finish_force(&self, p: &mut Particles<D>, i: usize, acc: &FluxSums<D>) {
        if !fields(p).active[i] {
            // Block timesteps: an inactive particle's impulses, for `take_deposit`.
            let f = fields_mut(p);
            f.pending_mass[i] = acc.mass;
            f.pending_momentum[i] = acc.momentum;
            f.pending_energy[i] = acc.energy;
            f.pending_lever[i] = acc.mass_lever;
            return;
        }
        let m = p.mass[i];
        let a = acc.momentum / m;
        let de_dt = acc.energy / m;
        let v = p.vel[i];
        p.acc[i] = a;
        p.du_dt[i] = if self.cold(p.u[i], &v) {
            Self::adiabatic_rate(p, i)
        } else {
            de_dt - v.dot(&a) + (0.5 * v.norm2() - p.u[i]) * acc.mass / m
        };
        p.v_signal[i] = acc.v_signal;
        let f = fields_mut(p);
        f.hydro_acc[i] = a;
        f.de_dt[i] = de_dt;
        f.dm_dt[i] = acc.mass;
        f.rate_mass[i] = m;
        f.mass_lever[i] = acc.mass_lever;
    }

    /// MFV: m' = m + (dm/dt) dt and m' v' = m v + m_r a dt, with m_r the mass the rates were
    /// evaluated at (`rate_mass`; a may include other forces). MFM: v' = v + a dt.
    #[inline(always)]
    fn kick_momentum(&self, p: &Particles<D>, i: usize, from: &Motion<D>, dt: f64) -> Motion<D> {
        match self.method {
            Method::FiniteMass => Motion {
                mass: from.mass,
                vel: from.vel + p.acc[i] * dt,
            },
            Method::FiniteVolume => {
                let f = fields(p);
                let mass = from.mass + f.dm_dt[i] * dt;
                let momentum = from.vel * from.mass + p.acc[i] * (f.rate_mass[i] * dt);
                Motion {
                    mass,
                    vel: momentum / mass,
                }
            }
        }
    }

    /// MFM: u' = u + (de/dt - v_mean . a_hydro) dt, with v_mean the kick's mean velocity: then
    /// m (u' + v1^2/2) - m (u + v0^2/2) = m (de/dt) dt for a kick by the hydro acceleration
    /// alone (v1 - v0 = a_hydro dt), and other forces' work does not enter u.
    /// MFV: m' u' = m u + [m_r (de/dt + v_mean . g) + L . g] dt - [m' v'^2 - m v^2]/2 with
    /// g = a - a_hydro the other forces and L = `mass_lever` (the work on the mass that moved
    /// through the faces, below), the kinetic change written as dm v^2/2 + m' dv . v_mean with
    /// dv = (m_r a dt - dm v)/m' from the kick itself: every term is O(dt), so a cold fast
    /// flow keeps its small u instead of losing it to the cancellation of E/m - v^2/2.
    /// MFV, where the result is in the dual-energy regime (`cold`): u' = u - (P/rho) div v dt
    /// instead; total energy is then conserved only to the truncation error of that flow.
    ///
    /// The work on moving mass: mass dm crossing from particle j to particle i changes the
    /// potential energy by dm (phi_i - phi_j) ~ -dm (x_i - x_j) . (g_i + g_j)/2 to leading
    /// order in the separation, which the flux update alone does not see. Each side of the
    /// face takes half of that as its own g . dm (x_i - x_j)/2 (Hopkins 2015, sec. 2.9), so
    /// that the pair's kinetic and thermal energy gain what potential energy the transfer
    /// released.
    #[inline(always)]
    fn kick_energy(
        &self,
        p: &Particles<D>,
        i: usize,
        u: f64,
        from: &Motion<D>,
        to: &Motion<D>,
        dt: f64,
    ) -> f64 {
        let f = fields(p);
        let v_mean = (from.vel + to.vel) * 0.5;
        let u_total = match self.method {
            Method::FiniteMass => u + (f.de_dt[i] - v_mean.dot(&f.hydro_acc[i])) * dt,
            Method::FiniteVolume => {
                let dm = f.dm_dt[i] * dt;
                let dv = (p.acc[i] * (f.rate_mass[i] * dt) - from.vel * dm) / to.mass;
                let other = p.acc[i] - f.hydro_acc[i];
                let work = (f.rate_mass[i] * (f.de_dt[i] + v_mean.dot(&other))
                    + f.mass_lever[i].dot(&other))
                    * dt;
                let kinetic = 0.5 * dm * from.vel.norm2() + to.mass * dv.dot(&v_mean);
                (from.mass * u + work - kinetic) / to.mass
            }
        };
        if self.cold(u_total, &to.vel) {
            u + Self::adiabatic_rate(p, i) * dt
        } else {
            u_total
        }
    }

    /// The Courant condition (`hydro::courant_timestep`), and for MFV no more than a quarter
    /// of the mass lost in one step.
    fn timestep(&self, p: &Particles<D>, i: usize) -> f64 {
        let dt = crate::hydro::courant_timestep(self.courant, p, i);
        let dm_dt = fields(p).dm_dt[i];
        if dm_dt < 0.0 {
            dt.min(0.25 * p.mass[i] / -dm_dt)
        } else {
            dt
        }
    }

    fn predicted(&self, p: &mut Particles<D>, i: usize) {
        p.pressure[i] = self.eos.pressure(p.rho[i], p.u[i]);
        p.sound_speed[i] = self.eos.sound_speed(p.rho[i], p.u[i]);
    }

    /// Block timesteps. A pair exchanges at every evaluation of either particle, over the
    /// time since it last did, min(since_i, since_j): the impulses of each pair then sum,
    /// over any sequence of steps, to exactly the pair's rate times the time elapsed, with
    /// opposite signs on the two sides (round-off apart). An evaluation's impulse on an
    /// active particle is applied half in its closing kick and half in its next opening kick
    /// (`opening_hydro_half`); an inactive neighbour's goes into its half-step state at once
    /// (`take_deposit`). On a constant step this is the kick-drift-kick leapfrog itself; where
    /// a particle changes level the hydrodynamic half kicks are first-order in time, the
    /// price of exact conservation (an inactive neighbour's share is applied at once, as in
    /// GIZMO).
    const PAIR_EXCHANGE: bool = true;

    fn set_clock(&self, p: &mut Particles<D>, i: usize, active: bool, since: f64) {
        let f = fields_mut(p);
        f.since[i] = since;
        f.active[i] = active;
    }

    fn clock_unset(&self, p: &Particles<D>) -> bool {
        fields(p).since.contains(&0.0)
    }

    /// The hydrodynamic rates over `dt_hydro`, the other forces (gravity) over `dt_other`:
    /// MFM v' = v + a_hydro dt_h + g dt_o, u' = u + (de/dt - v_mean . a_hydro) dt_h; MFV
    /// m' = m + (dm/dt) dt_h, m' v' = m v + m_r (a_hydro dt_h + g dt_o) and the energy of
    /// `kick_energy` with each term over its own time. Equal times are `kick_momentum` and
    /// `kick_energy` themselves.
    #[inline(always)]
    fn block_kick(
        &self,
        p: &Particles<D>,
        i: usize,
        from: &Motion<D>,
        u: f64,
        dt_hydro: f64,
        dt_other: f64,
    ) -> (Motion<D>, f64) {
        if dt_hydro == dt_other {
            let to = self.kick_momentum(p, i, from, dt_hydro);
            let u = self.kick_energy(p, i, u, from, &to, dt_hydro);
            return (to, u);
        }
        let f = fields(p);
        let a_hydro = f.hydro_acc[i];
        let other = p.acc[i] - a_hydro;
        match self.method {
            Method::FiniteMass => {
                let vel = from.vel + a_hydro * dt_hydro + other * dt_other;
                let v_mean = (from.vel + vel) * 0.5;
                let to = Motion {
                    mass: from.mass,
                    vel,
                };
                (to, u + (f.de_dt[i] - v_mean.dot(&a_hydro)) * dt_hydro)
            }
            Method::FiniteVolume => {
                let dm = f.dm_dt[i] * dt_hydro;
                let mass = from.mass + dm;
                let impulse = (a_hydro * dt_hydro + other * dt_other) * f.rate_mass[i];
                let dv = (impulse - from.vel * dm) / mass;
                let vel = from.vel + dv;
                let v_mean = (from.vel + vel) * 0.5;
                let work = f.rate_mass[i] * (f.de_dt[i] * dt_hydro + v_mean.dot(&other) * dt_other)
                    + f.mass_lever[i].dot(&other) * dt_hydro;
                let kinetic = 0.5 * dm * from.vel.norm2() + mass * dv.dot(&v_mean);
                let u_total = (from.mass * u + work - kinetic) / mass;
                let u = if self.cold(u_total, &vel) {
                    u + Self::adiabatic_rate(p, i) * dt_hydro
                } else {
                    u_total
                };
                (Motion { mass, vel }, u)
            }
        }
    }

    /// Half of the step that ended at the last evaluation (`since`), on block timesteps.
    #[inline(always)]
    fn opening_hydro_half(&self, p: &Particles<D>, i: usize, dt_half: f64) -> f64 {
        if self.block {
            0.5 * fields(p).since[i]
        } else {
            dt_half
        }
    }

    /// m' = m + dm, m' v' = m v + dp, m' u' = m u + dE + dL . g - [m' v'^2 - m v^2]/2 (the
    /// kinetic change written as in `kick_energy`), with g the non-hydrodynamic acceleration
    /// and dL the impulse of the mass lever. Where u' would be in the dual-energy regime or
    /// not positive, u is kept (and energy conserved only to that amount).
    fn take_deposit(
        &self,
        p: &mut Particles<D>,
        i: usize,
        half: &Motion<D>,
        u: f64,
    ) -> (Motion<D>, f64) {
        let other = p.acc[i] - fields(p).hydro_acc[i];
        let f = fields_mut(p);
        let dm = std::mem::take(&mut f.pending_mass[i]);
        let dp = std::mem::take(&mut f.pending_momentum[i]);
        let de = std::mem::take(&mut f.pending_energy[i]);
        let dl = std::mem::take(&mut f.pending_lever[i]);
        let mass = half.mass + dm;
        let dv = (dp - half.vel * dm) / mass;
        let vel = half.vel + dv;
        let v_mean = (half.vel + vel) * 0.5;
        let kinetic = 0.5 * dm * half.vel.norm2() + mass * dv.dot(&v_mean);
        let u_total = (half.mass * u + de + dl.dot(&other) - kinetic) / mass;
        let u = if u_total > 0.0 && !self.cold(u_total, &vel) {
            u_total
        } else {
            u
        };
        (Motion { mass, vel }, u)
    }
}
