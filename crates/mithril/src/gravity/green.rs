//! Cartesian derivatives of the Newtonian Green's function, Plummer-softened,
//!
//! ```text
//! G(r) = -1 / sqrt(r^2 + eps^2)        (eps = 0: Newtonian),
//! ```
//!
//! to order [`MAX_ORDER`], in the component order of `ewald::comp`: the kernel derivatives
//! D_b = d^b G (r0) of the cell-cell (M2L) interactions of the fast multipole walk (`local.rs`).
//!
//! G depends on r only through u = (r^2 + eps^2)/2, and d/dx F(u) = x F'(u); expanding the
//! x-derivatives of F(u) as for Hermite polynomials gives, for a multi-index a,
//!
//! ```text
//! d^a G = sum_{k: 2 k_i <= a_i} prod_i [a_i! / (2^k_i k_i! (a_i - 2 k_i)!) x_i^(a_i - 2 k_i)]
//!         F^(|a| - |k|)(u),
//! F^(m)(u) = d^m G / du^m = -(-1)^m (2m - 1)!! (r^2 + eps^2)^(-(2m + 1)/2)
//! ```
//!
//! (each pair of derivatives along one axis that falls on the same x_i gives one factor 1
//! instead of x_i^2; e.g. d_xx G = F' + x^2 F''). The table of (coefficient, powers, m) terms
//! is built once.

use super::ewald::{MAX_ORDER, comp, exponents, n_upto};
use crate::math::Vector;

/// One term coef x^px y^py z^pz F^(m) of a derivative component.
#[derive(Clone, Copy, Debug)]
struct Term {
    component: u8,
    powers: [u8; 3],
    m: u8,
    coef: f64,
}

/// The derivative tensors of G to a fixed order.
#[derive(Clone, Debug)]
pub struct Green {
    order: usize,
    terms: Vec<Term>,
}

impl Green {
    /// Derivatives of orders 0..=`order` (at most [`MAX_ORDER`]).
    pub fn new(order: usize) -> Self {
        assert!(
            order <= MAX_ORDER,
            "Green's function derivatives are tabulated to order {MAX_ORDER}, asked for {order}"
        );
        let fact = |n: usize| (1..=n).product::<usize>() as f64;
        // Coefficient of x^(a - 2k) F^(.) in the a-th x-derivative: a! / (2^k k! (a - 2k)!).
        let hermite =
            |a: usize, k: usize| fact(a) / (2f64.powi(k as i32) * fact(k) * fact(a - 2 * k));
        let mut terms = Vec::new();
        for n in 0..=order {
            for [a, b, c] in exponents(n) {
                for kx in 0..=a / 2 {
                    for ky in 0..=b / 2 {
                        for kz in 0..=c / 2 {
                            terms.push(Term {
                                component: comp(a, b, c) as u8,
                                powers: [
                                    (a - 2 * kx) as u8,
                                    (b - 2 * ky) as u8,
                                    (c - 2 * kz) as u8,
                                ],
                                m: (n - kx - ky - kz) as u8,
                                coef: hermite(a, kx) * hermite(b, ky) * hermite(c, kz),
                            });
                        }
                    }
                }
            }
        }
        Self { order, terms }
    }

    /// d^b G at `r` for |b| <= order, squared softening `eps2`; entries of higher orders are 0.
    #[inline]
    pub fn derivatives(&self, r: Vector<3>, eps2: f64) -> [f64; n_upto(MAX_ORDER)] {
        let s2 = r.norm2() + eps2;
        let inv_s2 = 1.0 / s2;
        // F^(m) = -(-1)^m (2m - 1)!! s^-(2m+1).
        let mut f = [0.0; MAX_ORDER + 1];
        f[0] = -inv_s2.sqrt();
        for m in 1..=self.order {
            f[m] = -f[m - 1] * (2 * m - 1) as f64 * inv_s2;
        }
        let mut pows = [[1.0; MAX_ORDER + 1]; 3];
        for axis in 0..3 {
            for p in 1..=self.order {
                pows[axis][p] = pows[axis][p - 1] * r[axis];
            }
        }
        let mut out = [0.0; n_upto(MAX_ORDER)];
        for t in &self.terms {
            let [px, py, pz] = t.powers;
            out[t.component as usize] += t.coef
                * pows[0][px as usize]
                * pows[1][py as usize]
                * pows[2][pz as usize]
                * f[t.m as usize];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every derivative against central differences of the next lower order (the potential
    /// itself at order 0), for Newtonian and softened G.
    #[test]
    fn derivatives_match_finite_differences() {
        let green = Green::new(MAX_ORDER);
        let r = Vector([0.7, -0.4, 1.1]);
        for eps2 in [0.0, 0.09] {
            let d = green.derivatives(r, eps2);
            let g0 = -1.0 / (r.norm2() + eps2).sqrt();
            assert!((d[0] - g0).abs() < 1e-15);
            let h = 1e-5;
            for n in 1..=MAX_ORDER {
                for [a, b, c] in exponents(n) {
                    // Lower one index: differentiate d^(a - 1_k) along the axis k of a nonzero.
                    let (k, lower) = if a > 0 {
                        (0, comp(a - 1, b, c))
                    } else if b > 0 {
                        (1, comp(a, b - 1, c))
                    } else {
                        (2, comp(a, b, c - 1))
                    };
                    let (mut rp, mut rm) = (r, r);
                    rp[k] += h;
                    rm[k] -= h;
                    let fd = (green.derivatives(rp, eps2)[lower]
                        - green.derivatives(rm, eps2)[lower])
                        / (2.0 * h);
                    let want = d[comp(a, b, c)];
                    assert!(
                        (fd - want).abs() < 1e-7 * (1.0 + want.abs()),
                        "eps2 {eps2}, d^({a},{b},{c}): {want} vs finite difference {fd}"
                    );
                }
            }
        }
    }

    /// The Laplacian of G vanishes away from the origin (Newtonian): every trace
    /// d_xx + d_yy + d_zz of a higher derivative is zero too.
    #[test]
    fn newtonian_derivatives_are_traceless() {
        let green = Green::new(MAX_ORDER);
        let d = green.derivatives(Vector([0.3, 0.5, -0.2]), 0.0);
        for n in 0..=MAX_ORDER - 2 {
            for [a, b, c] in exponents(n) {
                let lap = d[comp(a + 2, b, c)] + d[comp(a, b + 2, c)] + d[comp(a, b, c + 2)];
                let scale = d[comp(a + 2, b, c)].abs().max(1.0);
                assert!(lap.abs() < 1e-12 * scale, "trace of d^({a},{b},{c}): {lap}");
            }
        }
    }
}
