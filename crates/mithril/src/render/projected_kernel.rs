//! The kernel integrated along the line of sight,
//! F(q) = integral over s of W(sqrt(q^2 + s^2), h = 1) ds,
//! so that a particle's column density at projected distance R is m F(R/h) / h^2 (the
//! projected kernel of SPH images; e.g. Price 2007, SPLASH, sec. 3.2). F is normalised in 2D:
//! the integral of F(|q|) over the plane is 1. The same table holds the 2D kernel itself for
//! the images of 2D runs.

use crate::kernel::Kernel;

/// A radial image kernel G(q) (the projected kernel F of 3D runs, or the 2D kernel itself)
/// tabulated on a uniform grid in q^2 over [0, SUPPORT^2] and linearly interpolated in f64.
/// Each entry holds the value and the step to the next one, computed in f64 and stored as f32
/// (relative rounding 6e-8, below the interpolation error): one lookup reads one 8-byte pair,
/// so that four pixels' pairs come in one 64-bit gather (`render::row`).
pub struct ProjectedKernel {
    table: Box<[[f32; 2]; ENTRIES + 1]>,
    /// Table entries per unit of q^2.
    per_q2: f64,
}

/// Table size: the linear interpolation in q^2 is then good to ~1e-6 of F(0) for the
/// piecewise-polynomial kernels, far below pixel sampling errors.
const ENTRIES: usize = 4096;

/// Simpson panels per line-of-sight integral.
const PANELS: usize = 256;

impl ProjectedKernel {
    /// F(q), the line-of-sight integral of the 3D kernel (module doc).
    pub fn new<K: Kernel>() -> Self {
        Self::tabulate::<K>(line_integral::<K>)
    }

    /// The 2D kernel W(q, h = 1) = sigma_2 f(q) itself: a 2D run's image is its own plane.
    pub fn planar<K: Kernel>() -> Self {
        Self::tabulate::<K>(|q2| {
            if q2 >= K::SUPPORT * K::SUPPORT {
                0.0
            } else {
                K::f(q2.sqrt()) * K::sigma(2)
            }
        })
    }

    fn tabulate<K: Kernel>(g: impl Fn(f64) -> f64) -> Self {
        let support2 = K::SUPPORT * K::SUPPORT;
        // Entry ENTRIES is G(S) = 0 with a zero step, so the clamped index needs no branch.
        let value = |k: usize| {
            if k >= ENTRIES {
                0.0
            } else {
                g(support2 * k as f64 / ENTRIES as f64)
            }
        };
        let mut table = Box::new([[0.0; 2]; ENTRIES + 1]);
        for (k, entry) in table.iter_mut().enumerate() {
            let (a, b) = (value(k), value(k + 1));
            *entry = [a as f32, (b - a) as f32];
        }
        Self {
            table,
            per_q2: ENTRIES as f64 / support2,
        }
    }

    /// Table entries per unit of q^2: `f_of_index(q2 * per_q2())` is `f_of_q2(q2)`.
    #[inline(always)]
    pub fn per_q2(&self) -> f64 {
        self.per_q2
    }

    /// G at q^2 (zero beyond the support).
    #[inline(always)]
    pub fn f_of_q2(&self, q2: f64) -> f64 {
        self.f_of_index(q2 * self.per_q2)
    }

    /// G at the table coordinate x = q^2 per_q2 >= 0, linear between entries k = floor(x) and
    /// k + 1. Beyond the support x is clamped to the last entry, which is zero with a zero step,
    /// so there is no branch on the support. The vector rows of `render::row` do the same
    /// arithmetic lane by lane, so both give the same value to the last bit.
    #[inline(always)]
    pub fn f_of_index(&self, x: f64) -> f64 {
        // f64::min returns the number when one operand is NaN: a NaN x reads the zero entry.
        let x = x.min(ENTRIES as f64).max(0.0);
        // SAFETY: x is a number in [0, ENTRIES], so its truncation is a representable u32.
        let k = unsafe { x.to_int_unchecked::<u32>() } as usize;
        let [value, step] = self.table[k.min(ENTRIES)].map(f64::from);
        let frac = x - k as f64;
        if cfg!(target_feature = "fma") {
            step.mul_add(frac, value)
        } else {
            value + step * frac
        }
    }

    /// The table as (value, step to the next value) pairs, `ENTRIES + 1` of them, the last
    /// zero: the layout the vector lookups of `render::row` gather from.
    #[inline(always)]
    pub fn pairs(&self) -> &[[f32; 2]] {
        &self.table[..]
    }

    /// The largest table coordinate, at the support (`f_of_index` clamps to it).
    pub const LAST: f64 = ENTRIES as f64;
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
    /// kernel's normalisation) to 1e-6 for every kernel, and vanishes at the support; so does
    /// the tabulated 2D kernel.
    fn normalised<K: Kernel>() {
        for p in [ProjectedKernel::new::<K>(), ProjectedKernel::planar::<K>()] {
            normalised_table::<K>(&p);
        }
    }

    fn normalised_table<K: Kernel>(p: &ProjectedKernel) {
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

    /// F(0) of the M4 kernel, 2 * integral from 0 to 2 of W(s, 1) ds: the Simpson integral
    /// against a fine midpoint rule to 1e-8, and the table's f32 entry against it to its
    /// rounding (2^-24 relative).
    #[test]
    fn central_value_matches_direct_integration() {
        let n = 200000;
        let ds = 2.0 / n as f64;
        let direct: f64 = (0..n)
            .map(|k| 2.0 * M4::w::<3>((k as f64 + 0.5) * ds, 1.0) * ds)
            .sum();
        let simpson = line_integral::<M4>(0.0);
        assert!((simpson / direct - 1.0).abs() < 1e-8);
        let p = ProjectedKernel::new::<M4>();
        assert!((p.f_of_q2(0.0) / simpson - 1.0).abs() < 6e-8);
    }
}
