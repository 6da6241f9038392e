//! `Matrix<D>`: a small dense D x D matrix (velocity-gradient tensors, the gradient correction
//! matrix of Cullen & Dehnen 2010 sec. 5.1), stored row-major on the stack.

use std::ops::{Add, AddAssign, Index, IndexMut, Mul};

use super::Vector;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matrix<const D: usize>(pub [[f64; D]; D]);

impl<const D: usize> Default for Matrix<D> {
    fn default() -> Self {
        Self::zero()
    }
}

impl<const D: usize> Matrix<D> {
    #[inline(always)]
    pub const fn zero() -> Self {
        Self([[0.0; D]; D])
    }

    pub fn identity() -> Self {
        let mut m = Self::zero();
        for k in 0..D {
            m.0[k][k] = 1.0;
        }
        m
    }

    /// self += s a (x) b, i.e. self[r][c] += s a[r] b[c].
    #[inline(always)]
    pub fn add_outer(&mut self, a: &Vector<D>, b: &Vector<D>, s: f64) {
        for r in 0..D {
            let ar = s * a[r];
            for c in 0..D {
                self.0[r][c] += ar * b[c];
            }
        }
    }

    /// The matrix-vector product M v.
    #[inline(always)]
    pub fn mul_vec(&self, v: &Vector<D>) -> Vector<D> {
        Vector::from_fn(|r| {
            let mut s = 0.0;
            for c in 0..D {
                s += self.0[r][c] * v[c];
            }
            s
        })
    }

    /// Every entry times `s`.
    pub fn scaled(mut self, s: f64) -> Self {
        for x in self.0.iter_mut().flatten() {
            *x *= s;
        }
        self
    }

    pub fn trace(&self) -> f64 {
        (0..D).map(|k| self.0[k][k]).sum()
    }

    pub fn transpose(&self) -> Self {
        let mut t = Self::zero();
        for r in 0..D {
            for c in 0..D {
                t.0[c][r] = self.0[r][c];
            }
        }
        t
    }

    /// sum_rc M_rc^2 = tr(M M^T).
    pub fn norm2(&self) -> f64 {
        self.0.iter().flatten().map(|x| x * x).sum()
    }

    /// The inverse by Gauss-Jordan elimination with partial pivoting; `None` if a pivot falls
    /// below `1e-12` of the largest entry (singular to working precision).
    pub fn inverse(&self) -> Option<Self> {
        let scale = self.0.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        if !(scale > 0.0) || !scale.is_finite() {
            return None;
        }
        let mut a = *self;
        let mut inv = Self::identity();
        for col in 0..D {
            let mut piv = col;
            for r in col + 1..D {
                if a.0[r][col].abs() > a.0[piv][col].abs() {
                    piv = r;
                }
            }
            if a.0[piv][col].abs() < 1e-12 * scale {
                return None;
            }
            a.0.swap(col, piv);
            inv.0.swap(col, piv);
            let d = 1.0 / a.0[col][col];
            for c in 0..D {
                a.0[col][c] *= d;
                inv.0[col][c] *= d;
            }
            for r in 0..D {
                if r != col {
                    let f = a.0[r][col];
                    if f != 0.0 {
                        for c in 0..D {
                            a.0[r][c] -= f * a.0[col][c];
                            inv.0[r][c] -= f * inv.0[col][c];
                        }
                    }
                }
            }
        }
        Some(inv)
    }
}

impl<const D: usize> Index<(usize, usize)> for Matrix<D> {
    type Output = f64;
    #[inline(always)]
    fn index(&self, (r, c): (usize, usize)) -> &f64 {
        &self.0[r][c]
    }
}

impl<const D: usize> IndexMut<(usize, usize)> for Matrix<D> {
    #[inline(always)]
    fn index_mut(&mut self, (r, c): (usize, usize)) -> &mut f64 {
        &mut self.0[r][c]
    }
}

impl<const D: usize> Mul for Matrix<D> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut m = Self::zero();
        for r in 0..D {
            for c in 0..D {
                m.0[r][c] = (0..D).map(|k| self.0[r][k] * o.0[k][c]).sum();
            }
        }
        m
    }
}

impl<const D: usize> Add for Matrix<D> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self += o;
        self
    }
}

impl<const D: usize> AddAssign for Matrix<D> {
    fn add_assign(&mut self, o: Self) {
        for r in 0..D {
            for c in 0..D {
                self.0[r][c] += o.0[r][c];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_a_3x3_times_itself_is_the_identity() {
        let m = Matrix::<3>([[2.0, 1.0, 0.5], [0.3, 3.0, -1.0], [0.0, 0.7, 1.5]]);
        let p = m * m.inverse().unwrap();
        for r in 0..3 {
            for c in 0..3 {
                let e = if r == c { 1.0 } else { 0.0 };
                assert!((p[(r, c)] - e).abs() < 1e-14, "{p:?}");
            }
        }
        // A pivot of zero on the diagonal needs the row swap.
        let m = Matrix::<2>([[0.0, 2.0], [4.0, 1.0]]);
        let p = m * m.inverse().unwrap();
        assert!((p[(0, 0)] - 1.0).abs() < 1e-15 && p[(0, 1)].abs() < 1e-15);
        assert!(Matrix::<2>([[1.0, 2.0], [2.0, 4.0]]).inverse().is_none());
        assert!(Matrix::<1>::zero().inverse().is_none());
    }

    #[test]
    fn outer_product_and_trace() {
        let mut m = Matrix::<2>::zero();
        m.add_outer(&Vector([1.0, 2.0]), &Vector([3.0, -1.0]), 0.5);
        assert_eq!(m.0, [[1.5, -0.5], [3.0, -1.0]]);
        assert_eq!(m.trace(), 0.5);
        assert_eq!(m.transpose().0, [[1.5, 3.0], [-0.5, -1.0]]);
        assert_eq!(m.norm2(), 1.5 * 1.5 + 0.25 + 9.0 + 1.0);
    }
}
