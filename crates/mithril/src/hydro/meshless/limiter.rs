//! Slope limiters of the meshless reconstruction.

use serde::{Deserialize, Serialize};

use crate::math::Vector;

/// `hydro.slope_limiter`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum SlopeLimiter {
    /// The particle's gradients limited so that no face value leaves the range of its
    /// neighbours (Barth & Jespersen 1989), then each face value limited again by the pairwise
    /// limiter of Hopkins (2015) appendix B.
    #[default]
    Pairwise,
    /// The per-particle Barth-Jespersen limiter alone.
    BarthJespersen,
    /// No limiting (smooth problems only; overshoots at discontinuities).
    None,
}

/// The gradient `g` of a quantity with value `q` at the particle, scaled by
/// alpha = min(1, beta min(q_max - q, q - q_min) / (|g| d)) so that the reconstruction
/// q + g.dx at any face within distance `d` stays within [q_min, q_max], the range over the
/// particle and its neighbours (Barth & Jespersen 1989, in the form of Hopkins 2015 sec. 2.4).
#[inline(always)]
pub fn barth_jespersen<const D: usize>(
    g: Vector<D>,
    q: f64,
    q_min: f64,
    q_max: f64,
    d: f64,
    beta: f64,
) -> Vector<D> {
    let reach = g.norm() * d;
    if reach > 0.0 {
        let alpha = (beta * (q_max - q).min(q - q_min) / reach).clamp(0.0, 1.0);
        g * alpha
    } else {
        g
    }
}

/// The pairwise limiter of Hopkins (2015) eqs. B2-B4 with psi_1 = 1/2, psi_2 = 1/4: the face
/// value `q_face` reconstructed from the particle (value `q_own`) is kept between the mean
/// of `q_own` and the neighbour's `q_other` (at the mid-point face) and the two values widened
/// by half their difference, without crossing zero.
#[inline(always)]
pub fn pairwise(q_face: f64, q_own: f64, q_other: f64) -> f64 {
    let dq = (q_own - q_other).abs();
    let delta1 = 0.5 * dq;
    let delta2 = 0.25 * dq;
    let q_bar = 0.5 * (q_own + q_other);
    if q_own < q_other {
        let q_lo = q_own;
        let q_minus = if (q_lo - delta1) * q_lo > 0.0 {
            q_lo - delta1
        } else {
            q_lo / (1.0 + delta1 / q_lo.abs())
        };
        q_minus.max((q_bar + delta2).min(q_face))
    } else if q_own > q_other {
        let q_hi = q_own;
        let q_plus = if (q_hi + delta1) * q_hi > 0.0 {
            q_hi + delta1
        } else {
            q_hi / (1.0 + delta1 / q_hi.abs())
        };
        q_plus.min((q_bar - delta2).max(q_face))
    } else {
        q_own
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The limited linear reconstruction stays inside the neighbour range at the reach.
    #[test]
    fn barth_jespersen_keeps_faces_in_range() {
        let g = Vector::<2>([3.0, -4.0]);
        let limited = barth_jespersen(g, 1.0, 0.5, 2.0, 0.2, 1.0);
        // |g| d = 1; the tighter side is q - q_min = 0.5.
        assert!((limited.norm() - 2.5).abs() < 1e-12);
        let halved = barth_jespersen(g, 1.0, 0.5, 2.0, 0.2, 0.5);
        assert!((halved.norm() - 1.25).abs() < 1e-12);
        assert_eq!(barth_jespersen(g, 1.0, 0.0, 3.0, 0.1, 1.0), g);
        assert_eq!(barth_jespersen(g, 1.0, 1.0, 3.0, 0.1, 1.0).norm(), 0.0);
    }

    /// At a jump from 1 to 3 the face value from the low side lies in [1 - 1, 2 + 0.5]: an
    /// overshooting reconstruction is cut to the mean plus a quarter of the jump, and one that
    /// undershoots far below stays above the widened minimum.
    #[test]
    fn pairwise_limits_to_the_documented_bounds() {
        assert_eq!(pairwise(5.0, 1.0, 3.0), 2.5);
        assert_eq!(pairwise(1.5, 1.0, 3.0), 1.5);
        assert_eq!(pairwise(-4.0, 1.0, 3.0), 0.5);
        assert_eq!(pairwise(0.0, 3.0, 1.0), 1.5);
        assert_eq!(pairwise(7.0, 2.0, 2.0), 2.0);
        // A positive quantity never reaches zero: q_lo / (1 + delta1 / q_lo).
        let q = pairwise(-1.0, 0.1, 10.0);
        assert!(q > 0.0 && q < 0.1);
    }
}
