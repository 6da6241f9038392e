//! TVD slope limiters of the grid's piecewise-linear reconstruction (Toro 2009 sec. 13.8 and
//! 14.4), applied to each primitive variable from the backward and forward differences.

use serde::{Deserialize, Serialize};

/// `grid.limiter`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum GridLimiter {
    /// minmod(a, b): the smallest slope of the two, zero at extrema (most diffusive).
    Minmod,
    /// Monotonized central (van Leer 1977): minmod((a + b)/2, 2a, 2b).
    #[default]
    MonotonizedCentral,
    /// van Leer's harmonic mean 2ab/(a + b) where a b > 0.
    VanLeer,
}

impl GridLimiter {
    /// The limited slope from the backward difference `a` and the forward difference `b`.
    #[inline(always)]
    pub fn slope(self, a: f64, b: f64) -> f64 {
        if a * b <= 0.0 {
            return 0.0;
        }
        match self {
            GridLimiter::Minmod => {
                if a.abs() < b.abs() {
                    a
                } else {
                    b
                }
            }
            GridLimiter::MonotonizedCentral => {
                let c = 0.5 * (a + b);
                let m = c.abs().min(2.0 * a.abs()).min(2.0 * b.abs());
                m.copysign(a)
            }
            GridLimiter::VanLeer => 2.0 * a * b / (a + b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limiters_vanish_at_extrema_and_keep_linear_slopes() {
        for l in [
            GridLimiter::Minmod,
            GridLimiter::MonotonizedCentral,
            GridLimiter::VanLeer,
        ] {
            assert_eq!(l.slope(1.0, -2.0), 0.0);
            assert_eq!(l.slope(0.0, 3.0), 0.0);
            assert!((l.slope(0.5, 0.5) - 0.5).abs() < 1e-15);
            assert!((l.slope(-0.5, -0.5) + 0.5).abs() < 1e-15);
        }
        assert_eq!(GridLimiter::Minmod.slope(1.0, 3.0), 1.0);
        assert_eq!(GridLimiter::MonotonizedCentral.slope(1.0, 3.0), 2.0);
        assert_eq!(GridLimiter::MonotonizedCentral.slope(1.0, 1.5), 1.25);
        assert!((GridLimiter::VanLeer.slope(1.0, 3.0) - 1.5).abs() < 1e-15);
    }
}
