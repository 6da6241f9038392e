//! Hierarchical (block) timesteps for the kick-drift-kick leapfrog, with the timestep limiter
//! of Saitoh & Makino (2009).
//!
//! Levels. A *cycle* of length dt_top is cut into 2^(L-1) ticks (L = `time.block_levels`); a
//! particle on level l takes steps of dt_top / 2^l = 2^(L-1-l) ticks that start on multiples of
//! their own length (the block scheme of McMillan 1986 and Makino 1991; Springel 2005 sec. 4).
//! When all particles are synchronised a new cycle begins with
//!   dt_top = min(2^(L-1) min_i dt_i, max_i dt_i, time.dt_max, time to the next output),
//! so the smallest step asked for fits the deepest level. A particle takes the largest level
//! step not above its own dt_i (criteria in `time`); it moves to a smaller step at once, and to
//! a larger one only by one level per step and only when its step ends on a boundary of the
//! larger level (synchronised). If a particle mid-cycle asks for less than the deepest level's
//! step, a deeper level is added (the tick is halved, `BlockState::deepened`): no particle ever
//! steps beyond its criteria, and the next cycle starts again with `block_levels` levels.
//!
//! A sub-step goes to the next tick at which any step ends: every particle is drifted
//! (x += v_{1/2} dt, h and rho predicted from div v) and has v and u predicted to that time
//! (v = v_{1/2} + a (t - t_mid), the KDK velocity at t for a step centred on t_mid), so that
//! inactive neighbours enter the density and force sums at the right time; the particles whose
//! steps end there (the *active* ones) get new densities and forces, their closing half kick
//! and a new step with its opening half kick. Only active particles are evaluated: the cost of
//! a sub-step follows their number.
//!
//! Limiter (Saitoh & Makino 2009, with their factor A = 2^`level_difference_max`):
//! - a particle starting a step takes a level no coarser than (largest neighbour level) - Δ;
//! - an inactive particle with a starting neighbour on level l > its own + Δ (its neighbour's
//!   signal velocity demands a shorter step: a shock is arriving) is woken up: its step is cut
//!   to end at the next tick of level l - Δ. Its opening half kick was a dt_old/2 for the old
//!   step; the kick correction v_{1/2} -= a (dt_old - dt_new)/2 (and u_{1/2} likewise) turns it
//!   into the half kick of the shortened step, and x -= a (dt_old - dt_new)/2 (t - t_begin)
//!   moves it to where the shortened step's drift would have put it, so the particle has made
//!   an exact KDK step of length dt_new (the consistency requirement discussed by Durier &
//!   Dalla Vecchia 2012 for woken-up particles).
//!
//! Reproducibility: the level, tick and wake-up decisions use integer ticks and
//! order-independent maxima; every floating-point sum runs in a fixed order.

use crate::particles::field::{FieldSet, Units};

crate::field_set! {
    /// Each particle's block-timestep state.
    pub struct BlockSlots {
        /// Level of the particle's current step (0 = dt_top).
        level: u8 = 0 => ;
        /// Tick at which the particle's current step began.
        t_begin: u64 = 0 => ;
        /// Tick at which the particle's current step ends.
        t_end: u64 = 0 => ;
        /// Whether its step ends at the current tick.
        active: bool = true => ;
        /// Timestep the particle asked for at the end of its last step.
        dt_want: f64 = 0.0 => units(Units::TIME);
    }
}

/// The block-timestep state: per particle (`slots`) and of the current cycle.
#[derive(Debug, Clone, Default)]
pub struct BlockState {
    pub slots: BlockSlots,
    /// Limiter scratch.
    pub(crate) gathered: Vec<u8>,
    pub(crate) scattered: Vec<u8>,
    pub(crate) starting: Vec<bool>,
    /// Pair-exchange scratch: the inactive particles next to active ones.
    pub(crate) deposit_targets: Vec<bool>,
    pub(crate) in_cycle: bool,
    pub(crate) updates_since_rebuild: u64,
    pub(crate) tick: u64,
    pub(crate) cycle_len: u64,
    pub(crate) tick_dt: f64,
    pub(crate) cycle_start: f64,
    pub(crate) lands_on_end: bool,
    /// Particles woken up by the limiter so far.
    pub woken: u64,
    /// Levels added mid-cycle because a particle asked for less than the deepest step.
    pub deepened: u64,
}

impl BlockState {
    /// Re-orders the per-slot arrays with the particles (slot k takes old slot perm[k]).
    pub fn permute(&mut self, perm: &[usize]) {
        let n = perm.len();
        if FieldSet::<1>::len(&self.slots) == n {
            FieldSet::<1>::permute(&mut self.slots, perm);
        }
    }

    /// The cycle's integers (in_cycle, updates since the last rebuild, tick, cycle length,
    /// lands_on_end, woken, deepened) and reals (tick length, cycle start): with `slots`, all
    /// the state a restart needs.
    pub fn cycle_state(&self) -> ([u64; 7], [f64; 2]) {
        (
            [
                u64::from(self.in_cycle),
                self.updates_since_rebuild,
                self.tick,
                self.cycle_len,
                u64::from(self.lands_on_end),
                self.woken,
                self.deepened,
            ],
            [self.tick_dt, self.cycle_start],
        )
    }

    /// Restores what `cycle_state` returned.
    pub fn set_cycle_state(&mut self, ints: [u64; 7], reals: [f64; 2]) {
        self.in_cycle = ints[0] != 0;
        self.updates_since_rebuild = ints[1];
        self.tick = ints[2];
        self.cycle_len = ints[3];
        self.lands_on_end = ints[4] != 0;
        self.woken = ints[5];
        self.deepened = ints[6];
        [self.tick_dt, self.cycle_start] = reals;
    }

    /// Whether every particle is at the end of a step (between cycles).
    pub fn synchronised(&self) -> bool {
        !self.in_cycle
    }

    /// Length of a level-`l` step in ticks.
    #[inline]
    pub(crate) fn ticks(&self, l: u8) -> u64 {
        self.cycle_len >> l
    }

    /// Adds a level below the deepest one mid-cycle: every tick count doubles and the tick
    /// halves (both exact), so times and step boundaries are unchanged. False (and nothing
    /// changes) once the ticks of a cycle would overflow.
    pub(crate) fn refine(&mut self) -> bool {
        if self.cycle_len >= 1 << 62 {
            return false;
        }
        self.cycle_len *= 2;
        self.tick *= 2;
        self.tick_dt *= 0.5;
        self.slots.t_begin.iter_mut().for_each(|t| *t *= 2);
        self.slots.t_end.iter_mut().for_each(|t| *t *= 2);
        self.deepened += 1;
        true
    }
}

/// What one block sub-step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockStep {
    /// Time advanced.
    pub dt: f64,
    /// Particles evaluated (whose steps ended).
    pub active: usize,
    /// The sub-step ended a cycle: every particle is synchronised.
    pub synchronised: bool,
    /// The cycle that ended here was planned to end at t_end.
    pub lands_on_end: bool,
}
