//! M4 cubic B-spline kernel (Monaghan & Lattanzio 1985, A&A 149, 135), support 2h.
//!
//! ```text
//! f(q) = 1 - 3/2 q^2 + 3/4 q^3   0 <= q <= 1
//!        1/4 (2 - q)^3           1 <  q <= 2
//!        0                       q >  2
//! ```
//!
//! Normalisation (integrating the two polynomial pieces over D-space):
//! sigma_1 = 2/3, sigma_2 = 10/(7 pi), sigma_3 = 1/pi.

use std::f64::consts::PI;

use super::Kernel;

/// The M4 cubic spline with support 2h.
#[derive(Clone, Copy, Debug, Default)]
pub struct M4;

impl Kernel for M4 {
    const NAME: &'static str = "m4";
    const SUPPORT: f64 = 2.0;

    /// Written without branches, as the sum of the two truncated cubes
    /// f = (2 - q)_+^3 / 4 - (1 - q)_+^3 with (x)_+ = max(x, 0), which equals the piecewise
    /// form above on every interval: which piece a neighbour falls in is hard to predict, and
    /// a select-free form vectorises.
    #[inline(always)]
    fn f(q: f64) -> f64 {
        let t = (2.0 - q).max(0.0);
        let s = (1.0 - q).max(0.0);
        0.25 * t * t * t - s * s * s
    }

    /// df/dq = -3/4 (2 - q)_+^2 + 3 (1 - q)_+^2, branch-free as `f`.
    #[inline(always)]
    fn df(q: f64) -> f64 {
        let t = (2.0 - q).max(0.0);
        let s = (1.0 - q).max(0.0);
        3.0 * s * s - 0.75 * t * t
    }

    #[inline(always)]
    fn sigma(dim: usize) -> f64 {
        match dim {
            1 => 2.0 / 3.0,
            2 => 10.0 / (7.0 * PI),
            3 => 1.0 / PI,
            _ => panic!("M4 kernel: dimension {dim} not supported (1, 2 or 3)"),
        }
    }
}
