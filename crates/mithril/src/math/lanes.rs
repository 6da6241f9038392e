//! Fixed-width lanes of f64 for the pair loops, and the `Real` arithmetic that pair terms are
//! written in so that one text serves a single pair (`f64`) and `LANES` pairs at once
//! (`Lanes`).
//!
//! `Lanes` is a plain array whose operations are element-wise loops of fixed length: the
//! compiler maps them onto the machine's SIMD registers (one AVX-512 register, two AVX2
//! ones). Every operation is the IEEE operation of each lane, so a pair term evaluated in
//! lane l is bit for bit the same as the scalar evaluation of that pair.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Pairs evaluated at once.
pub const LANES: usize = 8;

/// `LANES` values, one per pair.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes(pub [f64; LANES]);

impl Lanes {
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }

    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self::from_fn(|l| f(self.0[l], o.0[l]))
    }
}

/// The arithmetic of pair terms: implemented by `f64` (one pair) and `Lanes`.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    fn max(self, o: Self) -> Self;
    fn min(self, o: Self) -> Self;
    fn powi(self, n: i32) -> Self;
    /// `f` of every lane.
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    /// Lane by lane: `then` where self < `bound`, else `otherwise`.
    fn select_below(self, bound: f64, then: Self, otherwise: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
    #[inline(always)]
    fn select_below(self, bound: f64, then: Self, otherwise: Self) -> Self {
        if self < bound { then } else { otherwise }
    }
}

impl Real for Lanes {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Self([x; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, f64::max)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, f64::min)
    }
    #[inline(always)]
    fn powi(self, n: i32) -> Self {
        self.map(|x| x.powi(n))
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self::from_fn(|l| f(self.0[l]))
    }
    #[inline(always)]
    fn select_below(self, bound: f64, then: Self, otherwise: Self) -> Self {
        Self::from_fn(|l| {
            if self.0[l] < bound {
                then.0[l]
            } else {
                otherwise.0[l]
            }
        })
    }
}

macro_rules! lane_ops {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl $tr for Lanes {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.zip(o, |a, b| a $op b)
            }
        }
        impl $tr<f64> for Lanes {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                self.map(|a| a $op o)
            }
        }
    )*};
}

lane_ops!(Add add +, Sub sub -, Mul mul *, Div div /);

impl Neg for Lanes {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|a| -a)
    }
}

/// a . b over D components, added in the order of `Vector::dot`.
#[inline(always)]
pub fn dot<T: Real, const D: usize>(a: &[T; D], b: &[T; D]) -> T {
    let mut s = T::splat(0.0);
    for k in 0..D {
        s = s + a[k] * b[k];
    }
    s
}

/// a - b, component by component.
#[inline(always)]
pub fn sub<T: Real, const D: usize>(a: &[T; D], b: &[T; D]) -> [T; D] {
    std::array::from_fn(|k| a[k] - b[k])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;

    /// Every lane of a `Real` expression is bit for bit the scalar expression.
    fn expression<T: Real>(x: T, y: T) -> T {
        let z = (x * y - x / y + x * 0.5 - (-y)).abs().sqrt();
        z.max(x).min(y * 3.0).powi(3) + x.select_below(0.3, y, z) + x.map(f64::exp) / 2.0
    }

    #[test]
    fn lanes_match_scalars_bit_for_bit() {
        let x = Lanes::from_fn(|l| 0.1 + 0.17 * l as f64);
        let y = Lanes::from_fn(|l| 1.3 - 0.11 * l as f64);
        let v = expression(x, y);
        for l in 0..LANES {
            assert_eq!(
                v.0[l].to_bits(),
                expression(x.0[l], y.0[l]).to_bits(),
                "lane {l}"
            );
        }
        let a = [x, y, x * y];
        let b = [y, x, y - x];
        let d = dot(&a, &b);
        for l in 0..LANES {
            let va = Vector::<3>::from_fn(|k| a[k].0[l]);
            let vb = Vector::<3>::from_fn(|k| b[k].0[l]);
            assert_eq!(d.0[l].to_bits(), va.dot(&vb).to_bits());
        }
    }
}
