//! The kernel integrated along the line of sight,
//! F(q) = integral over s of W(sqrt(q^2 + s^2), h = 1) ds,
//! so that a particle's column density at projected distance R is m F(R/h) / h^2 (the
//! projected kernel of SPH images; e.g. Price 2007, SPLASH, sec. 3.2). F is normalised in 2D:
//! the integral of F(|q|) over the plane is 1.

use crate::kernel::Kernel;

/// F tabulated on a uniform grid in q^2 over [0, SUPPORT^2], linearly interpolated.
pub struct ProjectedKernel {
    table: Vec<f64>,
    /// Table entries per unit of q^2.
    per_q2: f64,
}

/// Table size: the linear interpolation in q^2 is then good to ~1e-6 of F(0) for the
/// piecewise-polynomial kernels, far below pixel sampling errors.
const ENTRIES: usize = 4096;

/// Simpson panels per line-of-sight integral.
const PANELS: usize = 256;

impl ProjectedKernel {
    pub fn new<K: Kernel>() -> Self {
        let s = K::SUPPORT;
        let support2 = s * s;
        // Entry ENTRIES is F(S) = 0; one more zero lets the clamped index interpolate.
        let table = (0..=ENTRIES + 1)
            .map(|k| {
                let q2 = support2 * k as f64 / ENTRIES as f64;
                line_integral::<K>(q2)
            })
            .collect();
        Self {
            table,
            per_q2: ENTRIES as f64 / support2,
        }
    }

    /// F at q^2 (zero beyond the support: the table ends in two zeros and the index is
    /// clamped to them, so there is no branch).
    #[inline(always)]
    pub fn f_of_q2(&self, q2: f64) -> f64 {
        let x = (q2 * self.per_q2).min(ENTRIES as f64);
        let k = x as usize;
        let t = x - k as f64;
        self.table[k] * (1.0 - t) + self.table[k + 1] * t
    }
}

/// 2 * integral from 0 to sqrt(S^2 - q^2) of W(sqrt(q^2 + s^2), 1) ds by Simpson's rule in the
/// variable s = L sin(theta), which removes the square-root end point behaviour.
fn line_integral<K: Kernel>(q2: f64) -> f64 {
    let s2 = K::SUPPORT * K::SUPPORT;
    if q2 >= s2 {
        return 0.0;
    }
    let len = (s2 - q2).sqrt();
    let g = |theta: f64| {
        let s = len * theta.sin();
        K::w::<3>((q2 + s * s).sqrt(), 1.0) * len * theta.cos()
    };
    let (a, b) = (0.0, std::f64::consts::FRAC_PI_2);
    let h = (b - a) / PANELS as f64;
    let mut sum = g(a) + g(b);
    for k in 1..PANELS {
        let w = if k % 2 == 1 { 4.0 } else { 2.0 };
        sum += w * g(a + k as f64 * h);
    }
    2.0 * sum * h / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{M4, Quintic, WendlandC2, WendlandC4, WendlandC6};

    /// The projected kernel is normalised in 2D (integral of F over the plane = 1, the 3D
    /// kernel's normalisation) to 1e-6 for every kernel, and vanishes at the support.
    fn normalised<K: Kernel>() {
        let p = ProjectedKernel::new::<K>();
        let n = 20000;
        let s = K::SUPPORT;
        let dq = s / n as f64;
        let integral: f64 = (0..n)
            .map(|k| {
                let q = (k as f64 + 0.5) * dq;
                2.0 * std::f64::consts::PI * q * p.f_of_q2(q * q) * dq
            })
            .sum();
        assert!((integral - 1.0).abs() < 1e-6, "{}: {integral}", K::NAME);
        assert_eq!(p.f_of_q2(s * s), 0.0);
    }

    #[test]
    fn every_kernel_projects_to_a_normalised_2d_kernel() {
        normalised::<M4>();
        normalised::<Quintic>();
        normalised::<WendlandC2>();
        normalised::<WendlandC4>();
        normalised::<WendlandC6>();
    }

    /// F(0) of the M4 kernel, 2 * integral from 0 to 2 of W(s, 1) ds, against a fine midpoint
    /// rule.
    #[test]
    fn central_value_matches_direct_integration() {
        let p = ProjectedKernel::new::<M4>();
        let n = 200000;
        let ds = 2.0 / n as f64;
        let direct: f64 = (0..n)
            .map(|k| 2.0 * M4::w::<3>((k as f64 + 0.5) * ds, 1.0) * ds)
            .sum();
        assert!((p.f_of_q2(0.0) / direct - 1.0).abs() < 1e-8);
    }
}
