//! Hydrodynamics schemes. Each scheme is a folder implementing the `Hydrodynamics` trait; the
//! engine in `neighbours` finds the pairs and calls the scheme's hooks.

pub use fields::SphFields;

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};
use crate::kernel::KernelKind;

/// `[hydro]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub scheme: SchemeKind,
    pub kernel: KernelKind,
    /// h = eta (m / rho)^(1/D) (lecture; Price & Monaghan 2004).
    pub eta: f64,
    /// Relative tolerance of the h-rho Newton-Raphson iteration.
    pub h_tolerance: f64,
    /// Iteration limit of the h-rho solve before the particle is reported.
    pub h_max_iterations: u32,
    /// What fixes h: the mass density (every scheme) or, for pressure-energy SPH, the smoothed
    /// pressure (its volume element).
    pub h_from: SmoothingFrom,
    /// The Riemann solver of the meshless schemes' faces.
    pub riemann_solver: riemann::RiemannSolverKind,
    /// The slope limiter of the meshless schemes' reconstruction.
    pub slope_limiter: meshless::limiter::SlopeLimiter,
    /// beta of the meshless schemes' per-particle limiter, in (0, 2]: 1 keeps every face value
    /// within the neighbours' range, smaller values limit harder. A trade-off measured with
    /// MFM: on the 400/50 Sod tube beta = 1/2 gives L1(rho) 3.45e-3 against 3.98e-3 at 1; on the
    /// 64^2 Gresho vortex beta = 1 gives L1(v_phi) 0.045 at t = 1 against 0.086 at 1/2.
    pub slope_beta: f64,
    /// eta of MFV's dual-energy switch, in [0, 1): where the thermal energy
    /// from the total-energy update is below eta of the specific total energy u + v^2/2
    /// (a flow at Mach ~ 40 or more for eta = 1e-3), u follows the adiabatic
    /// du/dt = -(P/rho) div v instead (Bryan et al. 1995). 0 turns it off.
    pub dual_energy_eta: f64,
}

/// `hydro.h_from`: the volume element dV_i whose D-th root sets h_i = eta dV_i^(1/D).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SmoothingFrom {
    /// dV_i = m_i / rho_i (Price & Monaghan 2004).
    #[default]
    Density,
    /// dV_i = (gamma - 1) m_i u_i / P_i with the smoothed pressure of pressure-energy SPH
    /// (Hopkins 2013 sec. 2.1 with x~_i = x_i = m_i u_i): every particle's kernel spans the
    /// same number of its own volumes on both sides of a contact.
    Pressure,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SchemeKind {
    /// Density-energy SPH with grad-h terms (Springel & Hernquist 2002; Price & Monaghan 2004).
    GradhSph,
    /// Pressure-energy ("pressure-entropy" family) SPH: the pressure from the smoothed
    /// energy density, P_i = (gamma - 1) sum_j m_j u_j W_ij (Saitoh & Makino 2013;
    /// Hopkins 2013), with its grad-h terms; no spurious pressure blip at contacts.
    PressureEntropySph,
    /// Meshless finite mass (Hopkins 2015): fixed-mass particles moving with the flow,
    /// exchanging momentum and energy through Riemann problems on effective faces.
    Mfm,
    /// Meshless finite volume (Hopkins 2015): as MFM on the same faces, but the faces move with
    /// the mean particle velocity and carry Godunov fluxes of mass as well.
    Mfv,
    /// No hydrodynamics: collisionless particles moved by gravity alone (N-body), with
    /// Plummer softening `gravity.softening`.
    None,
}

impl SchemeKind {
    /// The name `hydro.scheme` spells.
    pub fn name(self) -> &'static str {
        match self {
            SchemeKind::GradhSph => "gradh_sph",
            SchemeKind::PressureEntropySph => "pressure_entropy_sph",
            SchemeKind::Mfm => "mfm",
            SchemeKind::Mfv => "mfv",
            SchemeKind::None => "none",
        }
    }

    /// MFM or MFV.
    pub fn is_meshless(self) -> bool {
        matches!(self, SchemeKind::Mfm | SchemeKind::Mfv)
    }
}

impl Default for Params {
    fn default() -> Self {
        Self {
            scheme: SchemeKind::GradhSph,
            kernel: KernelKind::M4,
            eta: 1.2,
            h_tolerance: 1e-6,
            h_max_iterations: 50,
            h_from: SmoothingFrom::Density,
            riemann_solver: riemann::RiemannSolverKind::Hllc,
            slope_limiter: meshless::limiter::SlopeLimiter::Pairwise,
            slope_beta: 1.0,
            dual_energy_eta: 1e-3,
        }
    }
}

impl Params {
    /// The schemes' demands on other sections: collisionless particles need gravity, and
    /// pressure-energy SPH smooths u and so needs an ideal gas.
    pub fn validate_with(
        &self,
        eos: &crate::eos::Params,
        gravity_enabled: bool,
    ) -> Result<(), Invalid> {
        check(
            self.scheme != SchemeKind::None || gravity_enabled,
            "hydro.scheme",
            || "\"none\" (collisionless particles) needs gravity.enabled = true".into(),
        )?;
        check(
            !self.scheme.is_meshless()
                || matches!(
                    eos.kind,
                    crate::eos::EosKind::Adiabatic | crate::eos::EosKind::Isothermal
                ),
            "hydro.scheme",
            || {
                format!(
                    "\"{}\" solves Riemann problems of an ideal or an isothermal gas and needs \
                     eos.kind = \"adiabatic\" or \"isothermal\"",
                    self.scheme.name()
                )
            },
        )?;
        check(
            self.scheme != SchemeKind::PressureEntropySph
                || eos.kind == crate::eos::EosKind::Adiabatic,
            "hydro.scheme",
            || {
                "\"pressure_entropy_sph\" smooths the energy density and needs eos.kind = \"adiabatic\""
                    .into()
            },
        )
    }
}

impl Section for Params {
    const NAME: &'static str = "hydro";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        check(self.eta > 0.0 && self.eta.is_finite(), "hydro.eta", || {
            format!("must be positive, got {}", self.eta)
        })?;
        check(
            self.h_tolerance > 0.0 && self.h_tolerance < 0.1,
            "hydro.h_tolerance",
            || format!("must lie in (0, 0.1), got {}", self.h_tolerance),
        )?;
        check(
            self.slope_beta > 0.0 && self.slope_beta <= 2.0,
            "hydro.slope_beta",
            || format!("must lie in (0, 2], got {}", self.slope_beta),
        )?;
        check(
            (0.0..1.0).contains(&self.dual_energy_eta),
            "hydro.dual_energy_eta",
            || format!("must lie in [0, 1), got {}", self.dual_energy_eta),
        )?;
        check(self.h_max_iterations >= 1, "hydro.h_max_iterations", || {
            "must be at least 1".into()
        })?;
        check(
            self.h_from == SmoothingFrom::Density || self.scheme == SchemeKind::PressureEntropySph,
            "hydro.h_from",
            || {
                format!(
                    "\"pressure\" needs hydro.scheme = \"pressure_entropy_sph\", not \"{}\"",
                    self.scheme.name()
                )
            },
        )
    }
}

/// The Courant timestep of an SPH particle: dt = C h / max(c + h |div v|, v_sig_max / 2), the
/// lecture's condition with the pairwise signal velocity (Monaghan 1997) so that shocks are
/// resolved.
pub fn courant_timestep<const D: usize>(courant: f64, p: &Particles<D>, i: usize) -> f64 {
    let h = p.h[i];
    let s = (p.sound_speed[i] + h * p.div_v[i].abs()).max(0.5 * p.v_signal[i]);
    if s > 0.0 {
        courant * h / s
    } else {
        f64::INFINITY
    }
}

pub mod collisionless;
pub mod fields;
pub mod gradh_sph;
pub mod meshless;
pub mod pressure_entropy_sph;
pub mod riemann;
pub mod sph_common;

use crate::kernel::Kernel;
use crate::math::{LANES, Lanes, Matrix, Vector};
use crate::particles::Particles;

/// A particle's mass and velocity as a kick sees them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion<const D: usize> {
    pub mass: f64,
    pub vel: Vector<D>,
}

/// What the engine's density loop hands to a scheme for each particle, at the converged h.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DensitySums<const D: usize> {
    pub h: f64,
    /// rho_i = sum_j m_j W(r_ij, h_i).
    pub rho: f64,
    /// sum_j m_j dW(r_ij, h_i)/dh_i.
    pub dw_dh: f64,
    /// sum_j m_j (v_j - v_i) . grad_i W(r_ij, h_i).
    pub div_v_sum: f64,
    /// Number of neighbours within the support (self included).
    pub neighbours: u32,
    /// sum_j m_j f(r_ij / h_i) (self included) of the function a physics module subscribes to
    /// the density pass (`module::PhysicsModule::density_sum`); zero if none does.
    pub module_sum: f64,
    /// The velocity-gradient sums, filled only when the scheme asks for them
    /// (`Hydrodynamics::velocity_gradient`, else zero):
    /// `dv[a][b]` = sum_j m_j (v_j - v_i)^a (grad_i W(r_ij, h_i))^b.
    pub dv: Matrix<D>,
    /// The correction matrix `dx[a][b]` = sum_j m_j (x_j - x_i)^a (grad_i W(r_ij, h_i))^b
    /// (Cullen & Dehnen 2010 sec. 5.1): grad v = dv dx^(-1) is exact for a linear velocity
    /// field on any particle arrangement.
    pub dx: Matrix<D>,
    /// sum_j m_j sign(div v_j) W(r_ij, h_i) (self included) with each neighbour's `div_v` as
    /// stored before this density pass (the previous step's), for Cullen & Dehnen's R_i.
    pub sign_div_rho: f64,
    /// sum_j w_j W(r_ij, h_i) (self included) with the scheme's per-particle weight
    /// `Hydrodynamics::density_weight`, when the scheme asks for it (`WEIGHTED_DENSITY`);
    /// zero otherwise.
    pub weighted: f64,
    /// sum_j w_j dW(r_ij, h_i)/dh_i, likewise.
    pub weighted_dh: f64,
}

/// A hydrodynamics scheme as the engine sees it: per-particle and per-pair hooks.
///
/// The engine calls, each step: `finish_density` for every particle after the h-rho solve;
/// then `pack` for every particle and candidate neighbour, `force_pair` for every interacting
/// pair (i, j) with j in i's gather-scatter neighbourhood, and `finish_force` per particle.
/// The scheme never sees the tree, and the engine never sees pressure or viscosity.
/// A pair pass's per-particle sums (starting from `Default`): two partial sums of one particle,
/// over disjoint sets of its neighbours, `merge` into the sum over both sets.
pub trait Accumulator: Copy + Send + Sync + Default {
    fn merge(&mut self, other: &Self);
}

impl Accumulator for () {
    fn merge(&mut self, _: &()) {}
}

pub trait Hydrodynamics<const D: usize>: Sync + Send {
    /// A neighbour's data as the pair loop needs it, packed contiguously.
    type Packed: Copy + Send + Sync;
    /// Per-particle accumulator of the force loop.
    type ForceAcc: Accumulator;
    /// Per-particle accumulator of the gradient pass (`()` for schemes without one).
    type GradientAcc: Accumulator;
    /// False for the collisionless "scheme": the driver then skips the density and force
    /// loops and the particles feel gravity only.
    const ACTIVE: bool = true;
    /// Whether the density loop should also accumulate the weighted sums
    /// (`DensitySums::weighted`, `weighted_dh`) with the weights `density_weight`.
    const WEIGHTED_DENSITY: bool = false;

    /// Whether the driver runs a gradient pass between the density and force loops: the same
    /// pairs as the force loop, with `gradient_pair` and `finish_gradient` (meshless schemes:
    /// the least-squares gradients their face reconstruction needs).
    const GRADIENT_PASS: bool = false;

    /// The smoothing kernel: the engine's pair loops run with it as the type parameter `K`
    /// of `gradient_pair` and `force_pair`, and its support sets the neighbourhoods.
    fn kernel(&self) -> KernelKind;

    /// Adds j's contribution to i's gradient sums (`GRADIENT_PASS` only); as `force_pair`.
    fn gradient_pair<K: Kernel>(
        &self,
        _acc: &mut Self::GradientAcc,
        _pi: &Self::Packed,
        _pj: &Self::Packed,
        _dx: Vector<D>,
        _r: f64,
    ) {
    }

    /// Stores what the gradient pass found for particle `i` (`GRADIENT_PASS` only).
    fn finish_gradient(&self, _parts: &mut Particles<D>, _i: usize, _acc: &Self::GradientAcc) {}

    /// Adds the scheme's own field set to a particle store, before the store is filled from
    /// initial conditions or a checkpoint (a no-op for schemes whose fields are always there).
    fn add_fields(&self, _parts: &mut Particles<D>) {}

    /// Whether the scheme moves mass between particles (meshless finite volume): the leapfrog
    /// then carries each particle's mass through its kicks with `kick_momentum`.
    const MASS_FLUX: bool = false;

    /// Mass and velocity of particle `i` after a kick of length `dt` from `from`, with the
    /// rates of the last force evaluation: (m, v + a dt) for fixed masses. Schemes with
    /// `MASS_FLUX` kick the conserved mass and momentum, m' = m + (dm/dt) dt and
    /// m' v' = m v + m_r a dt, with m_r the mass the rates were evaluated at (which the scheme
    /// keeps).
    #[inline(always)]
    fn kick_momentum(
        &self,
        parts: &Particles<D>,
        i: usize,
        from: &Motion<D>,
        dt: f64,
    ) -> Motion<D> {
        Motion {
            mass: from.mass,
            vel: from.vel + parts.acc[i] * dt,
        }
    }

    /// The specific internal energy of particle `i` after a kick of length `dt` that takes its
    /// mass and velocity from `from` to `to` (`kick_momentum`), starting from `u`:
    /// u + (du/dt) dt for schemes that integrate u. Schemes that integrate the total energy
    /// (meshless) override it so that the sum of m (u + v^2/2) changes only by their
    /// antisymmetric pair fluxes.
    #[inline(always)]
    fn kick_energy(
        &self,
        parts: &Particles<D>,
        i: usize,
        u: f64,
        _from: &Motion<D>,
        _to: &Motion<D>,
        dt: f64,
    ) -> f64 {
        u + parts.du_dt[i] * dt
    }

    /// The weight w_j of particle `j` in the weighted density sum (read before the density
    /// loop, from the state at the start of it); only called when `WEIGHTED_DENSITY`.
    fn density_weight(&self, _parts: &Particles<D>, _j: usize) -> f64 {
        0.0
    }

    /// Sets the scheme's derived quantities of particle `i` from its density sums
    /// (the engine has already stored h and rho).
    fn finish_density(&self, parts: &mut Particles<D>, i: usize, sums: &DensitySums<D>);
    fn pack(&self, parts: &Particles<D>, j: usize) -> Self::Packed;
    /// Mirrors packed data in the wall normal to `axis` (for wall images).
    fn reflect(&self, packed: &mut Self::Packed, axis: usize);
    /// Adds the contribution of j to i with the kernel `K` (`kernel`); `dx` = r_i - r_j
    /// (minimum image), `r` = |dx| > 0.
    fn force_pair<K: Kernel>(
        &self,
        acc: &mut Self::ForceAcc,
        pi: &Self::Packed,
        pj: &Self::Packed,
        dx: Vector<D>,
        r: f64,
    );
    /// `force_pair` for the neighbours `pj[..n]` of one particle at once (1 <= n <= `LANES`;
    /// the entries from n on repeat earlier ones and must be ignored), their separations and
    /// distances in lanes. By default one pair at a time. A scheme whose pair terms are
    /// written in `math::Real` evaluates them in SIMD lanes instead, adding each lane's terms
    /// in lane order so that its sums are those of the one-at-a-time loop.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn force_lanes<K: Kernel>(
        &self,
        acc: &mut Self::ForceAcc,
        pi: &Self::Packed,
        pj: [&Self::Packed; LANES],
        dx: &[Lanes; D],
        r: Lanes,
        n: usize,
    ) {
        for (l, pj) in pj.iter().enumerate().take(n) {
            let dx = Vector::from_fn(|k| dx[k].0[l]);
            self.force_pair::<K>(acc, pi, pj, dx, r.0[l]);
        }
    }
    /// The contributions of one pair to both particles at once (Newton's third law): j's to
    /// i into `acc_i`, i's to j into `acc_j`, each the sum `force_pair` gives from that side
    /// (`dx` = r_i - r_j). By default `force_pair` twice; a scheme whose two sides share
    /// kernel gradients and dissipative terms computes them once, to the same bits.
    #[inline(always)]
    fn force_pair_both<K: Kernel>(
        &self,
        acc_i: &mut Self::ForceAcc,
        acc_j: &mut Self::ForceAcc,
        pi: &Self::Packed,
        pj: &Self::Packed,
        dx: Vector<D>,
        r: f64,
    ) {
        self.force_pair::<K>(acc_i, pi, pj, dx, r);
        self.force_pair::<K>(acc_j, pj, pi, -dx, r);
    }
    /// `force_pair_both` for the neighbours `pj[..n]` of one particle at once, as
    /// `force_lanes`: lane l's term on neighbour l goes to `accs[js[l]]` (distinct for
    /// l < n).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn force_lanes_both<K: Kernel>(
        &self,
        acc_i: &mut Self::ForceAcc,
        accs: &mut [Self::ForceAcc],
        js: &[usize; LANES],
        pi: &Self::Packed,
        pj: [&Self::Packed; LANES],
        dx: &[Lanes; D],
        r: Lanes,
        n: usize,
    ) {
        for (l, pj) in pj.iter().enumerate().take(n) {
            let dx = Vector::from_fn(|k| dx[k].0[l]);
            self.force_pair_both::<K>(acc_i, &mut accs[js[l]], pi, pj, dx, r.0[l]);
        }
    }
    /// Stores the accumulated hydro acceleration and heating of particle `i`.
    fn finish_force(&self, parts: &mut Particles<D>, i: usize, acc: &Self::ForceAcc);
    /// The scheme's timestep limit for particle `i` (after `finish_force`).
    fn timestep(&self, parts: &Particles<D>, i: usize) -> f64;

    /// Whether the density loop should also accumulate the velocity-gradient sums
    /// (`DensitySums::dv`, `dx`, `sign_div_rho`); they cost an extra pass over the neighbours.
    fn velocity_gradient(&self) -> bool {
        false
    }

    /// Whether h is fixed by the weighted sum instead of the mass density:
    /// sum_j w_j W(r_ij, h_i) = w_i (eta / h_i)^D, i.e. h_i = eta dV_i^(1/D) with the
    /// scheme's volume element dV_i = w_i / sum_j w_j W_ij (Hopkins 2013 sec. 2.1, x~ = x).
    /// Only for schemes with `WEIGHTED_DENSITY`.
    fn h_from_weight(&self) -> bool {
        false
    }

    /// Advances the scheme's per-particle switches (e.g. a time-dependent viscosity alpha) of
    /// particle `i` over its own timestep `dt`, just completed; called by the driver for each
    /// particle after the step's final kick.
    fn evolve_switch(&self, _parts: &mut Particles<D>, _i: usize, _dt: f64) {}

    /// The driver has predicted rho and u of particle `i` forward in time without a density
    /// or force evaluation (a neighbour of an active particle under block timesteps): refresh
    /// the quantities derived from them that `pack` reads (pressure, sound speed).
    fn predicted(&self, _parts: &mut Particles<D>, _i: usize) {}

    /// Whether the scheme exchanges conserved quantities through antisymmetric pair fluxes
    /// that must stay antisymmetric under block timesteps (meshless). The block driver then
    /// (1) tells every particle its clock before each evaluation (`set_clock`), so that the
    /// pair terms of an active particle are weighted by the time since the pair last
    /// exchanged; (2) runs the force pass a second time over the inactive particles next to
    /// active ones, which `finish_force` then stores as impulses for `take_deposit`; (3)
    /// kicks with `block_kick` and `opening_hydro_half`. See `simulation::block_step`.
    const PAIR_EXCHANGE: bool = false;

    /// Block timesteps (`PAIR_EXCHANGE`): whether particle `i` is evaluated at this sub-step
    /// and the time `since` its last evaluation (its step, when active).
    fn set_clock(&self, _parts: &mut Particles<D>, _i: usize, _active: bool, _since: f64) {}

    /// Block timesteps (`PAIR_EXCHANGE`): whether some particle has never been evaluated on
    /// the block clock (a run's first cycle), so that the driver must set the clocks and
    /// evaluate once more before the first opening kick.
    fn clock_unset(&self, _parts: &Particles<D>) -> bool {
        false
    }

    /// A block-timestep kick of particle `i` from the state `from`, `u`: the hydrodynamic
    /// rates over `dt_hydro` and the other forces over `dt_other`. The default (schemes
    /// without `PAIR_EXCHANGE`, which ignore `dt_hydro`) is v + a dt_other, u + (du/dt)
    /// dt_other.
    #[inline(always)]
    fn block_kick(
        &self,
        parts: &Particles<D>,
        i: usize,
        from: &Motion<D>,
        u: f64,
        _dt_hydro: f64,
        dt_other: f64,
    ) -> (Motion<D>, f64) {
        let to = Motion {
            mass: from.mass,
            vel: from.vel + parts.acc[i] * dt_other,
        };
        (to, u + parts.du_dt[i] * dt_other)
    }

    /// The length of the hydrodynamic part of particle `i`'s opening half kick when its new
    /// step is 2 `dt_half`: `dt_half` unless the scheme (`PAIR_EXCHANGE`) applies each
    /// evaluation's impulse over the step that ended at it.
    #[inline(always)]
    fn opening_hydro_half(&self, _parts: &Particles<D>, _i: usize, dt_half: f64) -> f64 {
        dt_half
    }

    /// Block timesteps (`PAIR_EXCHANGE`): the half-step state of inactive particle `i`
    /// after the impulses its active neighbours' fluxes gave it at this sub-step
    /// (stored by `finish_force`), which are then cleared.
    fn take_deposit(
        &self,
        _parts: &mut Particles<D>,
        _i: usize,
        half: &Motion<D>,
        u: f64,
    ) -> (Motion<D>, f64) {
        (*half, u)
    }
}
