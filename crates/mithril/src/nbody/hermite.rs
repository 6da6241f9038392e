//! The fourth-order Hermite scheme with block timesteps (Makino 1991; Makino & Aarseth 1992):
//! each star carries a and its time derivative (the jerk) from the last evaluation; a step
//! predicts every star to the new time by its Taylor series, evaluates a and jerk for the stars
//! due (`direct`), and corrects those with the Hermite interpolation of a over the step.
//!
//! Predictor (Makino & Aarseth 1992, sec. 2), for a star last corrected a time dt ago:
//!   x_p = x + v dt + a dt^2/2 + j dt^3/6,    v_p = v + a dt + j dt^2/2.
//! Corrector: from a_0, j_0 at the start and a_1, j_1 at the end of the step, in the
//! time-symmetric form of Hut, Makino & McMillan (1995)
//!   v_1 = v_0 + (a_0 + a_1) dt/2 + (j_0 - j_1) dt^2/12,
//!   x_1 = x_0 + (v_0 + v_1) dt/2 + (a_0 - a_1) dt^2/12,
//! which is Makino & Aarseth's Taylor corrector (x_p and v_p plus the a''_0 and a'''_0 terms of
//! the Hermite interpolant, `derivatives`) exactly for v and to O(dt^5) for x. The local error
//! is O(dt^5), the global O(dt^4).
//!
//! Timesteps: the criterion of Aarseth (1985; Makino & Aarseth 1992) at the end of the
//! step, with a'' = a''_0 + a''' dt,
//!   dt = eta sqrt[(|a| |a''| + |j|^2) / (|j| |a'''| + |a''|^2)],
//! here written with eta outside the root so that halving `eta` halves every step (Aarseth's
//! dimensionless parameter is eta^2; eta = 0.14 is his customary 0.02). The first step of a
//! star is 0.1 eta times the shorter of |a| / |j| and its pairwise free-fall time. Steps are
//! powers of two of the span that `evolve` covers; a star's step halves as often as the
//! criterion asks, and doubles (one level at a time) only where the new time is a multiple of
//! the doubled step, so the blocks stay synchronised.

use super::direct::{AccJerk, Sources};
use super::stars::Stars;
use crate::math::Vector;

/// The finest level: a span is divided into 2^MAX_LEVEL ticks.
pub const MAX_LEVEL: u32 = 52;
const TICKS: u64 = 1 << MAX_LEVEL;

/// The integrator's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hermite {
    /// Accuracy parameter of the Aarseth criterion (linear in dt).
    pub eta: f64,
    /// Gravitational constant G.
    pub g: f64,
    /// Plummer softening length squared (0 for point masses).
    pub eps2: f64,
    /// Evaluations per step: 1 is the predictor-corrector P(EC); 2 iterates the corrector
    /// once more with the field at the corrected state, P(EC)^2, which makes the scheme
    /// nearly time-symmetric and removes most of the secular energy drift of periodic orbits
    /// (Kokubo, Yoshinaga & Makino 1998) at twice the cost.
    pub corrections: u32,
}

/// A star whose step fell below 2^-MAX_LEVEL of the span (a collision of unsoftened point
/// masses, or a span far longer than the orbits it holds).
#[derive(Clone, Debug, PartialEq)]
pub struct StepCollapse {
    pub id: u64,
    /// The step the criterion asked for.
    pub dt: f64,
    /// Time since the start of the span.
    pub at: f64,
}

/// What one `evolve` did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EvolveStats {
    /// Block steps (distinct times at which some stars were corrected).
    pub block_steps: u64,
    /// Star steps (corrections), the integrator's unit of work.
    pub star_steps: u64,
    /// Finest level used: the smallest step was span / 2^level.
    pub finest_level: u32,
}

/// Working arrays of `evolve`, kept between calls so that no step allocates.
#[derive(Clone, Debug, Default)]
pub struct Scratch<const D: usize> {
    tick: Vec<u64>,
    level: Vec<u32>,
    pred_pos: Vec<Vector<D>>,
    pred_vel: Vec<Vector<D>>,
    active: Vec<usize>,
    fields: Vec<AccJerk<D>>,
}

impl Hermite {
    fn sources<'a, const D: usize>(
        &self,
        pos: &'a [Vector<D>],
        vel: &'a [Vector<D>],
        mass: &'a [f64],
    ) -> Sources<'a, D> {
        Sources {
            pos,
            vel,
            mass,
            g: self.g,
            eps2: self.eps2,
        }
    }

    /// Evaluates a, jerk and potential of every star at the current state (before the first
    /// step, and after stars were added, removed or kicked).
    pub fn initialise<const D: usize>(&self, stars: &mut Stars<D>, scratch: &mut Scratch<D>) {
        let n = stars.len();
        scratch.active.clear();
        scratch.active.extend(0..n);
        scratch.fields.resize(n, AccJerk::default());
        self.sources(&stars.pos, &stars.vel, &stars.mass)
            .at_each(&scratch.active, &mut scratch.fields);
        for i in 0..n {
            let f = scratch.fields[i];
            stars.acc[i] = f.acc;
            stars.jerk[i] = f.jerk;
            stars.potential[i] = f.potential;
        }
    }

    /// The first step of a star, before a'' and a''' are known: 0.1 eta times the shorter of
    /// |a| / |j| and the pairwise free-fall time sqrt(s^3 / (G (m_i + m_j))) to its nearest
    /// (softened) star. The second term serves a star that starts where the forces cancel
    /// (the middle star of the figure-eight: a = 0, j != 0). Infinite for a lone star.
    fn start_step<const D: usize>(&self, stars: &Stars<D>, i: usize) -> f64 {
        let (a, j) = (stars.acc[i].norm(), stars.jerk[i].norm());
        let mut t = if a > 0.0 && j > 0.0 {
            a / j
        } else {
            f64::INFINITY
        };
        for k in 0..stars.len() {
            let gm = self.g * (stars.mass[i] + stars.mass[k]);
            if k != i && gm > 0.0 {
                let s2 = (stars.pos[k] - stars.pos[i]).norm2() + self.eps2;
                t = t.min((s2 * s2.sqrt() / gm).sqrt());
            }
        }
        0.1 * self.eta * t
    }

    /// Moves every star from its state at time t to t + `span` (all synchronised at both
    /// ends); `initialise` must have been called on this state once.
    pub fn evolve<const D: usize>(
        &self,
        stars: &mut Stars<D>,
        span: f64,
        scratch: &mut Scratch<D>,
    ) -> Result<EvolveStats, StepCollapse> {
        let n = stars.len();
        let mut stats = EvolveStats::default();
        if n == 0 || !(span > 0.0) {
            return Ok(stats);
        }
        let tick_len = span / TICKS as f64;
        scratch.tick.clear();
        scratch.tick.resize(n, 0);
        scratch.level.clear();
        for i in 0..n {
            if stars.dt_wanted[i] == 0.0 {
                stars.dt_wanted[i] = self.start_step(stars, i);
            }
            let level = level_for(span, stars.dt_wanted[i]).ok_or_else(|| StepCollapse {
                id: stars.id[i],
                dt: stars.dt_wanted[i],
                at: 0.0,
            })?;
            scratch.level.push(level);
        }
        scratch.pred_pos.resize(n, Vector::zero());
        scratch.pred_vel.resize(n, Vector::zero());
        loop {
            let t_next = (0..n)
                .map(|i| scratch.tick[i] + step_ticks(scratch.level[i]))
                .min()
                .expect("n > 0");
            // Everyone's prediction to t_next; the due stars are the active ones.
            scratch.active.clear();
            for i in 0..n {
                let dt = (t_next - scratch.tick[i]) as f64 * tick_len;
                let (x, v, a, j) = (stars.pos[i], stars.vel[i], stars.acc[i], stars.jerk[i]);
                scratch.pred_pos[i] = x + (v + (a * 0.5 + j * (dt / 6.0)) * dt) * dt;
                scratch.pred_vel[i] = v + (a + j * (0.5 * dt)) * dt;
                if scratch.tick[i] + step_ticks(scratch.level[i]) == t_next {
                    scratch.active.push(i);
                }
            }
            scratch
                .fields
                .resize(scratch.active.len(), AccJerk::default());
            let corrections = self.corrections.max(1);
            for pass in 1..=corrections {
                self.sources(&scratch.pred_pos, &scratch.pred_vel, &stars.mass)
                    .at_each(&scratch.active, &mut scratch.fields);
                for (k, &i) in scratch.active.iter().enumerate() {
                    let dt = step_ticks(scratch.level[i]) as f64 * tick_len;
                    let (x1, v1) = correct(stars, i, &scratch.fields[k], dt);
                    scratch.pred_pos[i] = x1;
                    scratch.pred_vel[i] = v1;
                    if pass < corrections {
                        continue;
                    }
                    let f = scratch.fields[k];
                    let (snap, crackle) = derivatives(stars, i, &f, dt);
                    stars.pos[i] = x1;
                    stars.vel[i] = v1;
                    stars.acc[i] = f.acc;
                    stars.jerk[i] = f.jerk;
                    stars.potential[i] = f.potential;
                    stars.dt_wanted[i] =
                        aarseth(self.eta, f.acc, f.jerk, snap + crackle * dt, crackle);
                    scratch.tick[i] = t_next;
                    let want = level_for(span, stars.dt_wanted[i]).ok_or_else(|| StepCollapse {
                        id: stars.id[i],
                        dt: stars.dt_wanted[i],
                        at: t_next as f64 * tick_len,
                    })?;
                    let level = scratch.level[i];
                    scratch.level[i] = if want > level {
                        want
                    } else if want < level && level > 0 && t_next % step_ticks(level - 1) == 0 {
                        level - 1
                    } else {
                        level
                    };
                    stats.finest_level = stats.finest_level.max(level);
                }
            }
            stats.block_steps += 1;
            stats.star_steps += scratch.active.len() as u64;
            if t_next == TICKS {
                break;
            }
        }
        Ok(stats)
    }
}

/// a''_0 and a'''_0 of star `i` over a step dt from its stored a_0, j_0 to the field `f` at the
/// end (the Hermite interpolant's a'' and a''' at the start, Makino & Aarseth 1992).
#[inline]
fn derivatives<const D: usize>(
    stars: &Stars<D>,
    i: usize,
    f: &AccJerk<D>,
    dt: f64,
) -> (Vector<D>, Vector<D>) {
    let (a0, j0) = (stars.acc[i], stars.jerk[i]);
    let da = a0 - f.acc;
    let snap = (da * -6.0 - (j0 * 4.0 + f.jerk * 2.0) * dt) / (dt * dt);
    let crackle = (da * 12.0 + (j0 + f.jerk) * (6.0 * dt)) / (dt * dt * dt);
    (snap, crackle)
}

/// The corrected position and velocity of star `i` after a step dt that ends with field `f`,
/// in the time-symmetric form of Hut, Makino & McMillan (1995):
///   v_1 = v_0 + (a_0 + a_1) dt/2 + (j_0 - j_1) dt^2/12,
///   x_1 = x_0 + (v_0 + v_1) dt/2 + (a_0 - a_1) dt^2/12.
#[inline]
fn correct<const D: usize>(
    stars: &Stars<D>,
    i: usize,
    f: &AccJerk<D>,
    dt: f64,
) -> (Vector<D>, Vector<D>) {
    let (x0, v0, a0, j0) = (stars.pos[i], stars.vel[i], stars.acc[i], stars.jerk[i]);
    let v1 = v0 + (a0 + f.acc) * (0.5 * dt) + (j0 - f.jerk) * (dt * dt / 12.0);
    let x1 = x0 + (v0 + v1) * (0.5 * dt) + (a0 - f.acc) * (dt * dt / 12.0);
    (x1, v1)
}

/// Ticks in a step of level `level`.
#[inline]
fn step_ticks(level: u32) -> u64 {
    1 << (MAX_LEVEL - level)
}

/// The coarsest level whose step span / 2^level is at most `dt` (`None` below the finest).
fn level_for(span: f64, dt: f64) -> Option<u32> {
    if !(dt > 0.0) {
        return None;
    }
    let mut level = 0;
    let mut step = span;
    while step > dt {
        level += 1;
        step *= 0.5;
        if level > MAX_LEVEL {
            return None;
        }
    }
    Some(level)
}

/// The Aarseth criterion eta sqrt[(|a| |a''| + |j|^2) / (|j| |a'''| + |a''|^2)].
fn aarseth<const D: usize>(
    eta: f64,
    acc: Vector<D>,
    jerk: Vector<D>,
    snap: Vector<D>,
    crackle: Vector<D>,
) -> f64 {
    let (a, j, s, c) = (acc.norm(), jerk.norm(), snap.norm(), crackle.norm());
    let den = j * c + s * s;
    if den > 0.0 {
        eta * ((a * s + j * j) / den).sqrt()
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_are_powers_of_two_of_the_span() {
        assert_eq!(level_for(1.0, 2.0), Some(0));
        assert_eq!(level_for(1.0, 1.0), Some(0));
        assert_eq!(level_for(1.0, 0.3), Some(2));
        assert_eq!(level_for(1.0, f64::INFINITY), Some(0));
        assert_eq!(level_for(1.0, 0.0), None);
        assert_eq!(level_for(1.0, 1e-300), None);
    }
}
