//! Periodic gravity in a cubic box of side `L` by Ewald summation (Hernquist, Bouchet & Suto
//! 1991, ApJS 75, 231, "HBS91" below).
//!
//! # What is computed
//!
//! With G = 1, a unit point mass at the origin of a periodic cube together with a uniform
//! neutralising background of density -1/L^3 has the periodic potential (HBS91 §2; the last term
//! is the k -> 0 limit of the Fourier sum that the background removes)
//!
//! ```text
//! phi_P(r) = -[ sum_n erfc(alpha |r - nL|) / |r - nL|
//!               + (4 pi / L^3) sum_{k != 0} exp(-k^2 / (4 alpha^2)) / k^2 cos(k.r)
//!               - pi / (alpha^2 L^3) ],                k = 2 pi m / L, n and m integer,
//! ```
//!
//! whatever the splitting parameter alpha. The tree code computes the nearest-image Newtonian
//! interaction -1/|r| itself and adds the *correction*
//!
//! ```text
//! chi(r) = phi_P(r) + 1/|r|        (r the minimum image, |r_i| <= L/2),
//! ```
//!
//! which is even in each coordinate, has chi(0) = 2.8372975/L for a cube ([`CUBE_CHI0`]) and is
//! smooth everywhere except at the images nL, n != 0, which lie at distance >= L/2 from every
//! point of the cell (beyond the face centres). Unwrapped, the same formula continues smoothly a
//! little across the faces, so a Taylor expansion of chi about a cell's centre at `dx` holds for
//! members whose separation `dx - y` leaves the cell, as long as |y| is less than the distance
//! from `dx` to the nearest image point.
//!
//! # Conventions
//!
//! Units G = 1; masses multiply outside. `dx = x_target - x_source` is the separation, taken as
//! the minimum image (a component outside [-L/2, L/2] is wrapped; one inside, including exactly
//! +-L/2, is left alone, so the caller's own minimum image stays consistent with ours).
//! [`EwaldTerms`] holds chi and its Cartesian derivatives with respect to `dx` (that is, with
//! respect to the target's position):
//!
//! - `phi = chi(dx)`;
//! - `d1[i] = d chi / d dx_i`;
//! - `d2`, `d3`, `d4`: the 2nd, 3rd, 4th derivative tensors, symmetric components only.
//!
//! A target at `x` feels from a mass `m` at `x - dx` the periodic potential and acceleration
//!
//! ```text
//! Phi = m (-1/|dx| + phi),          a = -grad Phi = -m (dx/|dx|^3 + d1),
//! ```
//!
//! i.e. `-m dx/|dx|^3` is the nearest-image Newtonian pull and `-m d1` the periodic correction.
//!
//! For a cell with mass moments `M^(n) = sum_j m_j y_j^n` about its centre of mass `s`
//! (`y_j = x_j - s`, dipole zero) and `dx = x - s`, Taylor expansion of chi gives the correction
//! potential `sum_n (-1)^n/n! M^(n) . d_n` and acceleration
//!
//! ```text
//! a_i = -[ M d1_i + 1/2 M^(2)_jk d3_ijk - 1/6 M^(3)_jkl d4_ijkl + ... ],
//! ```
//!
//! so monopole forces need `max_order` 1, quadrupole forces 3 and octupole forces 4.
//!
//! # Component order
//!
//! The components of an order-m tensor are stored in lexicographic order of the sorted index
//! tuples (x = 0, y = 1, z = 2): `d2` = (xx, xy, xz, yy, yz, zz); `d3` = (xxx, xxy, xxz, xyy,
//! xyz, xzz, yyy, yyz, yzz, zzz); `d4` = (xxxx, xxxy, xxxz, xxyy, xxyz, xxzz, xyyy, xyyz, xyzz,
//! xzzz, yyyy, yyyz, yyzz, yzzz, zzzz). A component with b indices equal to y and c equal to z
//! sits at `(b+c)(b+c+1)/2 + c` ([`sym_index`]); [`EwaldTerms::d2`], [`EwaldTerms::d3`] and
//! [`EwaldTerms::d4`] take the indices in any order.
//!
//! # Table and interpolation
//!
//! [`Ewald::new`] tabulates chi and all its derivatives up to order `max_order + taylor` on a
//! regular grid of `nodes^3` points over the octant [0, L/2]^3, computed analytically from the
//! real- and Fourier-space sums (the radial functions `erfc(alpha r)/r` differentiated by a
//! recursion, the Fourier sum factorised into products of cosines). Other octants follow by
//! reflection: chi is even in each coordinate, so a component changes sign with the parity of
//! the number of its indices along each reflected axis. [`Ewald::eval`] takes the nearest node
//! and corrects each returned derivative by a Taylor series of degree `taylor` in the offset,
//! using the tabulated higher derivatives. With the defaults (21 nodes per side, Taylor degree
//! 3) the worst-case error of the correction force is 4e-6 of its maximum over the cell; see
//! [`Ewald::with_grid`] for the error model and [`Ewald::eval_exact`] for the direct sums.

use std::f64::consts::PI;

use rayon::prelude::*;

use crate::math::Vector;

/// chi(0) L for a cube: the potential at a site of a simple cubic lattice of unit masses in a
/// neutralising background, less the site's own -1/r. This module's direct sums give it to
/// 1e-12; the literature value is 2.8372975.
pub const CUBE_CHI0: f64 = 2.837_297_479_48;

/// Highest derivative order a table can return: [`Ewald::eval_all`] up to this order,
/// [`Ewald::eval`] (whose [`EwaldTerms`] stop at the fourth derivative) up to 4.
pub const MAX_ORDER: usize = 5;

/// Highest Taylor degree of the interpolation.
pub const MAX_TAYLOR: usize = 4;

/// Default nodes per side of the octant table (spacing L/40).
pub const DEFAULT_NODES: usize = 21;

/// Default Taylor degree of the interpolation from the nearest node.
pub const DEFAULT_TAYLOR: usize = 3;

/// Splitting parameter of the table build, in units of 1/L: large, so that the real-space sum
/// needs only the nearest images while the (factorised, cheap) Fourier sum takes the rest.
const ALPHA_TABLE: f64 = 6.0;

/// Splitting parameter of [`Ewald::eval_exact`], in units of 1/L: a different split from the
/// table's, so that comparing the two also checks that the result does not depend on alpha.
pub(crate) const ALPHA_EXACT: f64 = 2.0;

/// Both sums are cut where the Gaussian factor falls to exp(-SPLIT_CUT^2) ~ 5e-19: real space at
/// alpha |r - nL| = SPLIT_CUT, Fourier space at k / (2 alpha) = SPLIT_CUT. This leaves terms well
/// below 1e-10 of each derivative up to order 8 (checked by `split_parameter_does_not_matter`).
const SPLIT_CUT: f64 = 6.5;

/// Number of symmetric components of all orders 0..=m.
pub(crate) const fn n_upto(m: usize) -> usize {
    (m + 1) * (m + 2) * (m + 3) / 6
}

/// Offset of order m in a list of all orders (the components of orders below m).
pub(crate) const fn order_offset(m: usize) -> usize {
    m * (m + 1) * (m + 2) / 6
}

/// Position, within its order, of the component with b indices y and c indices z.
const fn sym_pos(b: usize, c: usize) -> usize {
    (b + c) * (b + c + 1) / 2 + c
}

/// Position in a list of all orders of the component d^(a+b+c) / dx^a dy^b dz^c.
pub(crate) const fn comp(a: usize, b: usize, c: usize) -> usize {
    order_offset(a + b + c) + sym_pos(b, c)
}

/// The exponents [a, b, c] of the order-m components, in storage order.
pub(crate) fn exponents(m: usize) -> impl Iterator<Item = [usize; 3]> {
    (0..=m).flat_map(move |p| (0..=p).map(move |c| [m - p, p - c, c]))
}

/// Position within its order of the symmetric tensor component with the given indices (each
/// 0, 1 or 2, in any order): `(b+c)(b+c+1)/2 + c` with b the number of 1s and c the number of 2s.
pub fn sym_index(indices: &[usize]) -> usize {
    let mut b = 0;
    let mut c = 0;
    for &i in indices {
        match i {
            0 => {}
            1 => b += 1,
            2 => c += 1,
            _ => panic!("tensor index {i} out of range 0..3"),
        }
    }
    sym_pos(b, c)
}

/// chi and its derivatives at one separation; see the module doc for conventions and order.
/// Orders above the [`Ewald`]'s `max_order` are zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EwaldTerms {
    /// chi(dx).
    pub phi: f64,
    /// d chi / d dx_i: the periodic correction acceleration from a unit mass is `-d1`.
    pub d1: [f64; 3],
    /// Second derivatives (xx, xy, xz, yy, yz, zz).
    pub d2: [f64; 6],
    /// Third derivatives, lexicographic over sorted index triples.
    pub d3: [f64; 10],
    /// Fourth derivatives, lexicographic over sorted index quadruples.
    pub d4: [f64; 15],
}

impl EwaldTerms {
    /// d^2 chi / dx_i dx_j.
    pub fn d2(&self, i: usize, j: usize) -> f64 {
        self.d2[sym_index(&[i, j])]
    }

    /// d^3 chi / dx_i dx_j dx_k.
    pub fn d3(&self, i: usize, j: usize, k: usize) -> f64 {
        self.d3[sym_index(&[i, j, k])]
    }

    /// d^4 chi / dx_i dx_j dx_k dx_l.
    pub fn d4(&self, i: usize, j: usize, k: usize, l: usize) -> f64 {
        self.d4[sym_index(&[i, j, k, l])]
    }

    /// Fills the orders present in `all` (a list of all orders from 0, in storage order).
    fn from_components(all: &[f64]) -> Self {
        let mut t = Self::default();
        let parts: [&mut [f64]; 5] = [
            std::slice::from_mut(&mut t.phi),
            &mut t.d1,
            &mut t.d2,
            &mut t.d3,
            &mut t.d4,
        ];
        for (m, part) in parts.into_iter().enumerate() {
            let off = order_offset(m);
            if off >= all.len() {
                break;
            }
            part.copy_from_slice(&all[off..off + part.len()]);
        }
        t
    }
}

/// Complementary error function for x >= 0, relative error ~1e-15 (1e-14 near x = 1.5).
fn erfc(x: f64) -> f64 {
    debug_assert!(x >= 0.0);
    if x < 1.5 {
        // erf x = (2/sqrt(pi)) exp(-x^2) sum_n 2^n x^(2n+1) / (1.3...(2n+1)): all terms positive
        // (Abramowitz & Stegun 1964, Eq. 7.1.6).
        let x2 = 2.0 * x * x;
        let mut term = x;
        let mut sum = x;
        let mut n = 0.0;
        while term > 1e-17 * sum {
            n += 1.0;
            term *= x2 / (2.0 * n + 1.0);
            sum += term;
        }
        1.0 - 2.0 / PI.sqrt() * (-x * x).exp() * sum
    } else {
        // Laplace's continued fraction sqrt(pi) exp(x^2) erfc x = 1/(x + (1/2)/(x + 1/(x +
        // (3/2)/(x + ...)))) (A&S 1964, Eq. 7.1.14), evaluated bottom-up; the depth is enough for
        // 1e-15 from x = 1.5 on (fewer levels are needed as x grows).
        let depth = (12.0 + 170.0 / (x * x)).ceil() as usize;
        let mut t = x;
        for j in (1..=depth).rev() {
            t = x + 0.5 * j as f64 / t;
        }
        (-x * x).exp() / (PI.sqrt() * t)
    }
}

/// `f[n] = ((1/r) d/dr)^n [erfc(alpha r)/r]` for n = 0..f.len(), r > 0.
///
/// With B_0 = erfc(alpha r)/r and g = exp(-alpha^2 r^2), applying -(1/r) d/dr gives (derived
/// here by induction) B_n = [(2n - 1) B_(n-1) + (2 alpha^2)^n g / (alpha sqrt(pi))] / r^2, a
/// recursion of positive terms (stable), and f[n] = (-1)^n B_n.
fn erfc_over_r_derivs(r: f64, alpha: f64, f: &mut [f64]) {
    let inv_r2 = 1.0 / (r * r);
    let mut b = erfc(alpha * r) / r;
    let mut g = (-(alpha * r).powi(2)).exp() / (alpha * PI.sqrt());
    f[0] = b;
    for (n, fv) in f.iter_mut().enumerate().skip(1) {
        g *= 2.0 * alpha * alpha;
        b = ((2 * n - 1) as f64 * b + g) * inv_r2;
        *fv = if n % 2 == 0 { b } else { -b };
    }
}

/// `f[n] = ((1/r) d/dr)^n [erf(alpha r)/r]` by its power series in s = alpha r, good for s < ~2.
///
/// erf(s)/s = (2/sqrt(pi)) sum_i (-s^2)^i / (i! (2i+1)) (A&S 1964, Eq. 7.1.5); with
/// (1/r) d/dr = d/du for u = r^2/2, term by term:
/// f[n] = (2 alpha/sqrt(pi)) (-2 alpha^2)^n sum_i (-s^2)^i / (i! (2i + 2n + 1)).
fn erf_over_r_derivs_series(r: f64, alpha: f64, f: &mut [f64]) {
    let s2 = (alpha * r).powi(2);
    f.fill(0.0);
    let mut term: f64 = 1.0;
    let mut i = 0;
    while term.abs() > 1e-19 {
        for (n, fv) in f.iter_mut().enumerate() {
            *fv += term / (2 * i + 2 * n + 1) as f64;
        }
        i += 1;
        term *= -s2 / i as f64;
    }
    let mut pre = 2.0 * alpha / PI.sqrt();
    for fv in f.iter_mut() {
        *fv *= pre;
        pre *= -2.0 * alpha * alpha;
    }
}

/// The same as 1/r less erfc(alpha r)/r, for s = alpha r > ~1: ((1/r) d/dr)^n (1/r) =
/// (-1)^n (2n-1)!! / r^(2n+1).
fn erf_over_r_derivs_direct(r: f64, alpha: f64, f: &mut [f64]) {
    erfc_over_r_derivs(r, alpha, f);
    let inv_r2 = 1.0 / (r * r);
    let mut p = 1.0 / r;
    for (n, fv) in f.iter_mut().enumerate() {
        *fv = p - *fv;
        p *= -((2 * n + 1) as f64) * inv_r2;
    }
}

/// `f[n] = ((1/r) d/dr)^n [erf(alpha r)/r]`, smooth through r = 0.
fn erf_over_r_derivs(r: f64, alpha: f64, f: &mut [f64]) {
    if alpha * r < 1.5 {
        erf_over_r_derivs_series(r, alpha, f);
    } else {
        erf_over_r_derivs_direct(r, alpha, f);
    }
}

/// Adds `scale` times all Cartesian derivatives d^(a+b+c) F / dx^a dy^b dz^c, a+b+c <= t, of a
/// radial function F(u), u = |p|^2/2, at `p` to `out` (all orders, storage order), given
/// `f[n] = F^(n)(u) = ((1/r) d/dr)^n F`, n = 0..=t, t = f.len() - 1.
///
/// Since d/dx F^(n)(u) = x F^(n+1)(u), the Leibniz rule gives (derived here; the same form as
/// the Hermite-Gaussian recursion of McMurchie & Davidson 1978, J. Comput. Phys. 26, 218)
/// R^(n)_(a+1,b,c) = x R^(n+1)_(a,b,c) + a R^(n+1)_(a-1,b,c) and likewise in y and z, from
/// R^(n)_(0,0,0) = F^(n); the derivative is R^(0)_(a,b,c). `work` needs (t+1)^4 entries.
fn add_radial_tensors(f: &[f64], p: [f64; 3], scale: f64, out: &mut [f64], work: &mut [f64]) {
    let t = f.len() - 1;
    let t1 = t + 1;
    let at = |a: usize, b: usize, c: usize| ((a * t1 + b) * t1 + c) * t1;
    work[..t1].copy_from_slice(f);
    for a in 1..=t {
        let (cur, m1, m2) = (at(a, 0, 0), at(a - 1, 0, 0), at(a.saturating_sub(2), 0, 0));
        let k = (a - 1) as f64;
        for n in 0..=t - a {
            let lower = if a >= 2 { work[m2 + n + 1] } else { 0.0 };
            work[cur + n] = p[0] * work[m1 + n + 1] + k * lower;
        }
    }
    for a in 0..=t {
        for b in 1..=t - a {
            let (cur, m1, m2) = (at(a, b, 0), at(a, b - 1, 0), at(a, b.saturating_sub(2), 0));
            let k = (b - 1) as f64;
            for n in 0..=t - a - b {
                let lower = if b >= 2 { work[m2 + n + 1] } else { 0.0 };
                work[cur + n] = p[1] * work[m1 + n + 1] + k * lower;
            }
        }
    }
    for a in 0..=t {
        for b in 0..=t - a {
            for c in 1..=t - a - b {
                let (cur, m1, m2) = (at(a, b, c), at(a, b, c - 1), at(a, b, c.saturating_sub(2)));
                let k = (c - 1) as f64;
                for n in 0..=t - a - b - c {
                    let lower = if c >= 2 { work[m2 + n + 1] } else { 0.0 };
                    work[cur + n] = p[2] * work[m1 + n + 1] + k * lower;
                }
            }
        }
    }
    for m in 0..=t {
        for [a, b, c] in exponents(m) {
            out[comp(a, b, c)] += scale * work[at(a, b, c)];
        }
    }
}

/// Real-space part of chi and its derivatives to order t at `r` (|r_i| <= L/2): the smooth
/// erf(alpha r)/r = 1/r - erfc(alpha r)/r of the nearest image, less erfc(alpha s)/s of every
/// other image at distance s < SPLIT_CUT/alpha. Adds to `out`.
fn add_real_space(r: [f64; 3], l: f64, alpha: f64, t: usize, out: &mut [f64], work: &mut [f64]) {
    let mut f = [0.0; 2 * MAX_ORDER + 1];
    let f = &mut f[..=t];
    let r_cut = SPLIT_CUT / alpha;
    let nmax = (r_cut / l + 0.5).ceil() as i64;
    for nx in -nmax..=nmax {
        for ny in -nmax..=nmax {
            for nz in -nmax..=nmax {
                let p = [
                    r[0] - nx as f64 * l,
                    r[1] - ny as f64 * l,
                    r[2] - nz as f64 * l,
                ];
                let s2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
                if nx == 0 && ny == 0 && nz == 0 {
                    erf_over_r_derivs(s2.sqrt(), alpha, f);
                    add_radial_tensors(f, p, 1.0, out, work);
                } else if s2 < r_cut * r_cut {
                    erfc_over_r_derivs(s2.sqrt(), alpha, f);
                    add_radial_tensors(f, p, -1.0, out, work);
                }
            }
        }
    }
}

/// Fourier coefficient of chi for wave vector k = 2 pi h / L (|k| = k):
/// -(4 pi / L^3) exp(-k^2 / (4 alpha^2)) / k^2 (HBS91 §2, see the module doc).
fn fourier_weight(k2: f64, l: f64, alpha: f64) -> f64 {
    -4.0 * PI / l.powi(3) * (-k2 / (4.0 * alpha * alpha)).exp() / k2
}

/// Largest |h| (h = k L / 2 pi) kept in the Fourier sum.
fn fourier_h_cut(l: f64, alpha: f64) -> f64 {
    SPLIT_CUT * 2.0 * alpha * l / (2.0 * PI)
}

/// chi and all its derivatives to order t at `r` (|r_i| <= L/2) by the direct Ewald sums with
/// splitting parameter `alpha`: real space, the Fourier sum over half of k-space (k and -k
/// together), and the background constant pi / (alpha^2 L^3).
pub(crate) fn direct_sums(r: [f64; 3], l: f64, alpha: f64, t: usize) -> Vec<f64> {
    let mut out = vec![0.0; n_upto(t)];
    let mut work = vec![0.0; (t + 1).pow(4)];
    add_real_space(r, l, alpha, t, &mut out, &mut work);
    let h_cut = fourier_h_cut(l, alpha);
    let hm = h_cut.floor() as i64;
    let kf = 2.0 * PI / l;
    let mut pw = [[0.0; 2 * MAX_ORDER + 1]; 3];
    for hx in 0..=hm {
        for hy in -hm..=hm {
            for hz in -hm..=hm {
                let h2 = (hx * hx + hy * hy + hz * hz) as f64;
                let upper = hx > 0 || (hx == 0 && (hy > 0 || (hy == 0 && hz > 0)));
                if !upper || h2 > h_cut * h_cut {
                    continue;
                }
                let k = [hx as f64 * kf, hy as f64 * kf, hz as f64 * kf];
                let w = 2.0 * fourier_weight(h2 * kf * kf, l, alpha);
                let (sn, cs) = (k[0] * r[0] + k[1] * r[1] + k[2] * r[2]).sin_cos();
                // d^m/dtheta^m cos(theta), m mod 4.
                let trig = [cs, -sn, -cs, sn];
                for d in 0..3 {
                    pw[d][0] = 1.0;
                    for a in 1..=t {
                        pw[d][a] = pw[d][a - 1] * k[d];
                    }
                }
                for m in 0..=t {
                    let wm = w * trig[m % 4];
                    for [a, b, c] in exponents(m) {
                        out[comp(a, b, c)] += wm * pw[0][a] * pw[1][b] * pw[2][c];
                    }
                }
            }
        }
    }
    out[0] += PI / (alpha * alpha * l.powi(3));
    out
}

/// The periodic correction chi(r) = phi_P(r) + 1/|r| and its derivatives, tabulated over one
/// octant and interpolated by Taylor series from the nearest node (see the module doc).
/// Immutable once built: share one table between threads.
#[derive(Clone, Debug)]
pub struct Ewald {
    box_len: f64,
    max_order: usize,
    taylor: usize,
    nodes: usize,
    /// Node spacing (L/2) / (nodes - 1) and its inverse.
    h: f64,
    inv_h: f64,
    /// Entries per node row: the components of all orders 0..=max_order + taylor, rounded up
    /// to a power of two (at least 64), so that a row is a fixed-size array whose index mask
    /// needs no bounds check and no copy.
    stride: usize,
    /// Node (i, j, k) at x = (i, j, k) h starts at ((k nodes + j) nodes + i) stride.
    table: Vec<f64>,
    /// Number of Taylor monomials, n_upto(taylor).
    nmono: usize,
    /// Exponents of the Taylor monomials.
    mono: Vec<[u8; 3]>,
    /// For monomial j and output component o, the table component multiplying it, at
    /// j n_out + o (outputs innermost, so that their sums are independent chains).
    plan: Vec<u8>,
    /// Parity bits (a & 1) | (b & 1) << 1 | (c & 1) << 2 of output component o.
    parity: Vec<u8>,
}

impl Ewald {
    /// Table for a cube of side `box_len`, derivatives up to `max_order` (1..=4), with the
    /// default grid ([`DEFAULT_NODES`] per side) and Taylor degree ([`DEFAULT_TAYLOR`]).
    pub fn new(box_len: f64, max_order: usize) -> Self {
        Self::with_grid(box_len, max_order, DEFAULT_NODES, DEFAULT_TAYLOR)
    }

    /// Table with `nodes` per side over [0, L/2] (spacing L / (2 (nodes - 1))) and Taylor
    /// degree `taylor` (0..=4); derivatives up to order `max_order + taylor` are tabulated.
    ///
    /// Error model: the nearest singularity of chi is an image at distance R >= L/2 (beyond a
    /// face centre), and the offset from the nearest node is at most h/2 per axis. Truncating
    /// the Taylor series of an order-m derivative after degree p then leaves, relative to the
    /// largest order-m value over the cell, about C(m+p+1, p+1) (h/L)^(p+1) for an offset
    /// along the face normal, and twice that at worst for oblique offsets (measured). For the
    /// defaults (h = L/40, p = 3): 4e-6 for the force (m = 1), 1.2e-5 for d2, 2.7e-5 for d3
    /// and 5.5e-5 for d4. Memory is 8 nodes^3 times C(max_order + taylor + 3, 3) bytes, the
    /// latter rounded up to a power of two (at least 64).
    pub fn with_grid(box_len: f64, max_order: usize, nodes: usize, taylor: usize) -> Self {
        assert!(
            box_len.is_finite() && box_len > 0.0,
            "box length must be positive and finite, got {box_len}"
        );
        assert!(
            (1..=MAX_ORDER).contains(&max_order),
            "max_order must lie in 1..={MAX_ORDER}, got {max_order}"
        );
        assert!(nodes >= 2, "need at least 2 nodes per side, got {nodes}");
        assert!(
            taylor <= MAX_TAYLOR,
            "taylor degree must lie in 0..={MAX_TAYLOR}, got {taylor}"
        );
        let t = max_order + taylor;
        let ncomp = n_upto(t);
        let h = 0.5 * box_len / (nodes - 1) as f64;
        let stride = ncomp.next_power_of_two().max(64);
        let mut table = vec![0.0; nodes.pow(3) * stride];
        for (padded, row) in table
            .chunks_exact_mut(stride)
            .zip(build_table(box_len, nodes, h, t).chunks_exact(ncomp))
        {
            padded[..ncomp].copy_from_slice(row);
        }

        let nmono = n_upto(taylor);
        let mono: Vec<[u8; 3]> = (0..=taylor)
            .flat_map(exponents)
            .map(|[p, q, s]| [p as u8, q as u8, s as u8])
            .collect();
        let outs: Vec<[usize; 3]> = (0..=max_order).flat_map(exponents).collect();
        let mut plan = Vec::with_capacity(outs.len() * nmono);
        for &[p, q, s] in &mono {
            for &[a, b, c] in &outs {
                plan.push(comp(a + p as usize, b + q as usize, c + s as usize) as u8);
            }
        }
        let parity = outs
            .iter()
            .map(|&[a, b, c]| ((a & 1) | (b & 1) << 1 | (c & 1) << 2) as u8)
            .collect();
        Self {
            box_len,
            max_order,
            taylor,
            nodes,
            h,
            inv_h: 1.0 / h,
            stride,
            table,
            nmono,
            mono,
            plan,
            parity,
        }
    }

    pub fn box_len(&self) -> f64 {
        self.box_len
    }

    pub fn max_order(&self) -> usize {
        self.max_order
    }

    pub fn nodes(&self) -> usize {
        self.nodes
    }

    pub fn taylor(&self) -> usize {
        self.taylor
    }

    /// Size of the table in bytes.
    pub fn table_bytes(&self) -> usize {
        self.table.len() * std::mem::size_of::<f64>()
    }

    /// The minimum image of `dx`: components outside [-L/2, L/2] are wrapped, those inside
    /// (including exactly +-L/2) are returned unchanged.
    #[inline]
    pub fn wrap(&self, dx: Vector<3>) -> Vector<3> {
        let l = self.box_len;
        dx.map(|x| {
            if x.abs() <= 0.5 * l {
                x
            } else {
                x - l * (x / l).round()
            }
        })
    }

    /// The table row of the node nearest to `dx` (reflected into the first octant), the
    /// Taylor monomials q^p / p! of the offset from it, and the mask of reflected axes.
    #[inline(always)]
    fn locate(&self, dx: Vector<3>) -> (&[f64], [f64; n_upto(MAX_TAYLOR)], u8) {
        debug_assert!(dx.is_finite(), "non-finite separation {dx:?}");
        let d = self.wrap(dx);
        let n = self.nodes;
        let mut node = [0usize; 3];
        let mut pows = [[0.0; MAX_TAYLOR + 1]; 3];
        let mut neg = 0u8;
        for k in 0..3 {
            let x = d[k];
            if x < 0.0 {
                neg |= 1 << k;
            }
            let ax = x.abs();
            let i = ((ax * self.inv_h + 0.5) as usize).min(n - 1);
            node[k] = i;
            let q = ax - i as f64 * self.h;
            pows[k][0] = 1.0;
            for p in 1..=self.taylor {
                pows[k][p] = pows[k][p - 1] * q * INV_INT[p];
            }
        }
        let start = ((node[2] * n + node[1]) * n + node[0]) * self.stride;
        let row = &self.table[start..start + self.stride];
        let mut mono = [0.0; n_upto(MAX_TAYLOR)];
        for (m, &[p, q, s]) in mono.iter_mut().zip(&self.mono) {
            *m = pows[0][p as usize] * pows[1][q as usize] * pows[2][s as usize];
        }
        (row, mono, neg)
    }

    /// chi and its derivatives up to `max_order` (at most 4) at separation `dx` (target minus
    /// source), interpolated from the table.
    pub fn eval(&self, dx: Vector<3>) -> EwaldTerms {
        self.eval_upto(dx, self.max_order.min(4))
    }

    /// As [`Ewald::eval`], computing only the orders up to `m` (at most `max_order` and 4);
    /// higher orders are zero. The same sums as [`Ewald::eval_all`], restricted.
    pub fn eval_upto(&self, dx: Vector<3>, m: usize) -> EwaldTerms {
        assert!(
            m <= self.max_order.min(4),
            "order {m} above the table's {}",
            self.max_order
        );
        let (row, mono, neg) = self.locate(dx);
        let mono = &mono[..self.nmono];
        let mut out = [0.0; n_upto(4)];
        match m {
            0 | 1 => self.sums::<{ n_upto(1) }>(row, mono, &mut out),
            2 => self.sums::<{ n_upto(2) }>(row, mono, &mut out),
            3 => self.sums::<{ n_upto(3) }>(row, mono, &mut out),
            _ => self.sums::<{ n_upto(4) }>(row, mono, &mut out),
        }
        let n = n_upto(m.max(1));
        self.reflect(&mut out[..n], neg);
        EwaldTerms::from_components(&out[..n])
    }

    /// chi and all its derivatives of orders 0..=`max_order` at `dx`, in storage order (order
    /// m from [`order_offset`]`(m)`, component d^(a+b+c)/dx^a dy^b dz^c at [`comp`]`(a, b, c)`);
    /// higher entries are zero. What local (Taylor) expansions about a target centre need.
    pub fn eval_all(&self, dx: Vector<3>) -> [f64; n_upto(MAX_ORDER)] {
        let (row, mono, neg) = self.locate(dx);
        let mono = &mono[..self.nmono];
        let mut out = [0.0; n_upto(MAX_ORDER)];
        match self.max_order {
            1 => self.sums::<{ n_upto(1) }>(row, mono, &mut out),
            2 => self.sums::<{ n_upto(2) }>(row, mono, &mut out),
            3 => self.sums::<{ n_upto(3) }>(row, mono, &mut out),
            4 => self.sums::<{ n_upto(4) }>(row, mono, &mut out),
            _ => self.sums::<{ n_upto(5) }>(row, mono, &mut out),
        }
        self.reflect(&mut out, neg);
        out
    }

    /// Undoes the reflection into the first octant (`neg`, the mask of reflected axes): it
    /// flips the sign of a component with an odd number of indices along an odd number of
    /// the reflected axes.
    #[inline(always)]
    fn reflect(&self, out: &mut [f64], neg: u8) {
        for (o, &par) in out.iter_mut().zip(&self.parity) {
            if (par & neg).count_ones() % 2 == 1 {
                *o = -*o;
            }
        }
    }

    /// chi and its gradient only, (chi, d chi / d dx), at `dx`: what a point mass needs, the
    /// same interpolation as [`Ewald::eval`] restricted to its first four outputs (about a fifth
    /// of the work of a quadrupole table's full `eval`).
    pub fn eval_monopole(&self, dx: Vector<3>) -> (f64, [f64; 3]) {
        let (row, mono, neg) = self.locate(dx);
        let mono = &mono[..self.nmono];
        let mut out = [0.0; n_upto(1)];
        self.sums::<{ n_upto(1) }>(row, mono, &mut out);
        // d1_k is odd along axis k only.
        let mut d1 = [out[1], out[2], out[3]];
        for (k, d) in d1.iter_mut().enumerate() {
            if neg & (1 << k) != 0 {
                *d = -*d;
            }
        }
        (out[0], d1)
    }

    /// The first N outputs' Taylor sums from a table row, with the output count and the row
    /// length fixed at compile time so that the sums unroll into registers.
    #[inline(always)]
    fn sums<const N: usize>(&self, row: &[f64], mono: &[f64], out: &mut [f64]) {
        let (p, all) = (&self.plan[..], n_upto(self.max_order));
        match self.stride {
            64 => taylor_sums::<N, 64>(row, p, all, mono, out),
            128 => taylor_sums::<N, 128>(row, p, all, mono, out),
            _ => taylor_sums::<N, 256>(row, p, all, mono, out),
        }
    }

    /// chi and its derivatives up to `max_order` at `dx` by the direct Ewald sums (slow: about
    /// 150 images and 150 wave vectors, tens of microseconds; for tests). It uses a different splitting parameter
    /// (alpha = 2/L) from the table build (6/L).
    pub fn eval_exact(&self, dx: Vector<3>) -> EwaldTerms {
        let d = self.wrap(dx);
        let all = direct_sums(
            d.0,
            self.box_len,
            ALPHA_EXACT / self.box_len,
            self.max_order,
        );
        EwaldTerms::from_components(&all)
    }
}

/// 1/p for the Taylor factorials.
const INV_INT: [f64; MAX_TAYLOR + 1] = [1.0, 1.0, 0.5, 1.0 / 3.0, 0.25];

/// out[o] = sum_j row[plan[j all + o]] mono[j] for the first N outputs (of `all` per plan row),
/// on a row of B (a power of two) entries so that the index mask removes bounds checks.
#[inline(always)]
fn taylor_sums<const N: usize, const B: usize>(
    row: &[f64],
    plan: &[u8],
    all: usize,
    mono: &[f64],
    out: &mut [f64],
) {
    let buf: &[f64; B] = row.try_into().expect("table rows are B entries long");
    let mut acc = [0.0; N];
    for (pl, &mj) in plan.chunks_exact(all).zip(mono) {
        let pl: &[u8; N] = pl[..N]
            .try_into()
            .expect("plan rows have at least N entries");
        for o in 0..N {
            acc[o] += buf[pl[o] as usize & (B - 1)] * mj;
        }
    }
    out[..N].copy_from_slice(&acc);
}

/// Tabulates chi and its derivatives to order t at the nodes (i, j, k) h, i, j, k < n.
///
/// Real space directly (add_real_space, alpha = ALPHA_TABLE / L). Fourier space: chi is even in
/// each coordinate, so the sum over k folds onto h >= 0 (componentwise) as
/// sum_h w_h 2^(nonzero components of h) cos(kx x) cos(ky y) cos(kz z), and a derivative
/// d^(a+b+c)/dx^a dy^b dz^c is the same sum over C_a(hx, x) C_b(hy, y) C_c(hz, z) with
/// C_a(h, x) = d^a/dx^a cos(2 pi h x / L). The triple sum is done one axis at a time:
/// G(z; hx, hy, c) = sum_hz w C_c(hz, z), then per (y, z) node pair H(hx, b, c) =
/// sum_hy C_b(hy, y) G, then per node sum_hx C_a(hx, x) H.
fn build_table(l: f64, n: usize, h: f64, t: usize) -> Vec<f64> {
    let alpha = ALPHA_TABLE / l;
    let t1 = t + 1;
    let ncomp = n_upto(t);
    let h_cut = fourier_h_cut(l, alpha);
    let nh = h_cut.floor() as usize + 1;
    let kf = 2.0 * PI / l;

    // axis[(hh t1 + a) n + i] = C_a(hh, x_i) = kappa^a d^a/dtheta^a cos(theta), theta = kappa x_i.
    let mut axis = vec![0.0; nh * t1 * n];
    for hh in 0..nh {
        let kappa = hh as f64 * kf;
        for i in 0..n {
            let (sn, cs) = (kappa * i as f64 * h).sin_cos();
            let trig = [cs, -sn, -cs, sn];
            let mut kp = 1.0;
            for a in 0..t1 {
                axis[(hh * t1 + a) * n + i] = kp * trig[a % 4];
                kp *= kappa;
            }
        }
    }
    let ax = |hh: usize, a: usize, i: usize| axis[(hh * t1 + a) * n + i];

    // Folded weights w[(hx nh + hy) nh + hz].
    let mut w = vec![0.0; nh * nh * nh];
    for hx in 0..nh {
        for hy in 0..nh {
            for hz in 0..nh {
                let h2 = (hx * hx + hy * hy + hz * hz) as f64;
                if h2 == 0.0 || h2 > h_cut * h_cut {
                    continue;
                }
                let mult = [hx, hy, hz].iter().filter(|&&v| v > 0).count();
                w[(hx * nh + hy) * nh + hz] =
                    fourier_weight(h2 * kf * kf, l, alpha) * (1 << mult) as f64;
            }
        }
    }

    // g[((k nh + hx) nh + hy) t1 + c] = sum_hz w C_c(hz, z_k).
    let mut g = vec![0.0; n * nh * nh * t1];
    for k in 0..n {
        for hx in 0..nh {
            for hy in 0..nh {
                for c in 0..t1 {
                    let mut s = 0.0;
                    for hz in 0..nh {
                        s += w[(hx * nh + hy) * nh + hz] * ax(hz, c, k);
                    }
                    g[((k * nh + hx) * nh + hy) * t1 + c] = s;
                }
            }
        }
    }

    let comps: Vec<[usize; 3]> = (0..=t).flat_map(exponents).collect();
    let background = PI / (alpha * alpha * l.powi(3));
    let mut table = vec![0.0; n * n * n * ncomp];
    table
        .par_chunks_mut(n * ncomp)
        .enumerate()
        .for_each(|(jk, rows)| {
            let (j, k) = (jk % n, jk / n);
            let mut hbuf = vec![0.0; nh * t1 * t1];
            for hx in 0..nh {
                for b in 0..t1 {
                    for c in 0..t1 - b {
                        let mut s = 0.0;
                        for hy in 0..nh {
                            s += ax(hy, b, j) * g[((k * nh + hx) * nh + hy) * t1 + c];
                        }
                        hbuf[(hx * t1 + b) * t1 + c] = s;
                    }
                }
            }
            let mut work = vec![0.0; t1.pow(4)];
            for (i, row) in rows.chunks_exact_mut(ncomp).enumerate() {
                for (o, &[a, b, c]) in row.iter_mut().zip(&comps) {
                    let mut s = 0.0;
                    for hx in 0..nh {
                        s += ax(hx, a, i) * hbuf[(hx * t1 + b) * t1 + c];
                    }
                    *o = s;
                }
                row[0] += background;
                let r = [i as f64 * h, j as f64 * h, k as f64 * h];
                add_real_space(r, l, alpha, t, row, &mut work);
            }
        });
    table
}

#[cfg(test)]
mod tests {
    use super::*;

    /// splitmix64 (Steele, Lea & Flood 2014): deterministic uniform numbers for sampling.
    struct Rng(u64);

    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }

        /// Uniform in [-a, a]^3.
        fn cube(&mut self, a: f64) -> Vector<3> {
            Vector::from_fn(|_| a * (2.0 * self.uniform() - 1.0))
        }
    }

    fn all_components(t: &EwaldTerms) -> Vec<f64> {
        let mut v = vec![t.phi];
        v.extend_from_slice(&t.d1);
        v.extend_from_slice(&t.d2);
        v.extend_from_slice(&t.d3);
        v.extend_from_slice(&t.d4);
        v
    }

    /// Order-m components of an EwaldTerms.
    fn order(t: &EwaldTerms, m: usize) -> &[f64] {
        match m {
            0 => std::slice::from_ref(&t.phi),
            1 => &t.d1,
            2 => &t.d2,
            3 => &t.d3,
            _ => &t.d4,
        }
    }

    fn max_abs(v: &[f64]) -> f64 {
        v.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Nearest-image Newtonian acceleration -dx/|dx|^3 from a unit mass.
    fn newton(dx: Vector<3>) -> Vector<3> {
        -(dx / dx.norm().powi(3))
    }

    #[test]
    fn erfc_matches_reference_values() {
        // Values from an arbitrary-precision library (30 digits), rounded to double.
        let reference = [
            (0.1, 0.887_537_083_981_715_2),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (1.4999, 0.033_906_748_337_704_73),
            (1.5, 0.033_894_853_524_689_274),
            (2.0, 0.004_677_734_981_047_266),
            (3.0, 2.209_049_699_858_544e-5),
            (4.5, 1.966_160_441_542_887_6e-10),
            (6.0, 2.151_973_671_249_891_3e-17),
            (8.0, 1.122_429_717_298_292_7e-29),
        ];
        for (x, want) in reference {
            let got = erfc(x);
            assert!(
                ((got - want) / want).abs() < 2e-14,
                "erfc({x}) = {got:e}, want {want:e}"
            );
        }
    }

    #[test]
    fn erf_radial_series_and_direct_forms_agree() {
        // The two forms are independent (power series vs. 1/r - erfc recursion); they must
        // agree where both are accurate, around the switch at alpha r = 1.5.
        let alpha = 2.0;
        for s in [1.2, 1.5, 1.8, 2.1] {
            let r = s / alpha;
            let mut a = [0.0; 9];
            let mut b = [0.0; 9];
            erf_over_r_derivs_series(r, alpha, &mut a);
            erf_over_r_derivs_direct(r, alpha, &mut b);
            for n in 0..9 {
                let scale = alpha.powi(2 * n as i32 + 1);
                assert!(
                    (a[n] - b[n]).abs() < 1e-10 * scale,
                    "s = {s}, n = {n}: series {} direct {}",
                    a[n],
                    b[n]
                );
            }
        }
    }

    #[test]
    fn split_parameter_does_not_matter() {
        // The Ewald sum is independent of alpha; the split moves weight between the real and
        // Fourier sums by orders of magnitude between alpha L = 2 and 7, so agreement checks
        // the normalisations, the background constant and the cut-offs, to order 8.
        let t = 8;
        let mut rng = Rng(11);
        let points: Vec<Vector<3>> = (0..12).map(|_| rng.cube(0.5)).collect();
        let base: Vec<Vec<f64>> = points
            .iter()
            .map(|p| direct_sums(p.0, 1.0, 2.0, t))
            .collect();
        for alpha in [3.5, 5.0, 7.0] {
            for m in 0..=t {
                let range = order_offset(m)..order_offset(m + 1);
                let scale = base
                    .iter()
                    .map(|v| max_abs(&v[range.clone()]))
                    .fold(0.0, f64::max);
                let mut err: f64 = 0.0;
                for (p, b) in points.iter().zip(&base) {
                    let v = direct_sums(p.0, 1.0, alpha, t);
                    for c in range.clone() {
                        err = err.max((v[c] - b[c]).abs());
                    }
                }
                // Orders above 4 only enter the Taylor corrections, times small offsets.
                let tol = if m <= MAX_ORDER { 1e-11 } else { 1e-10 };
                assert!(
                    err < tol * scale,
                    "alpha L = {alpha}, order {m}: error {err:e} of scale {scale:e}"
                );
            }
        }
    }

    #[test]
    fn chi_at_origin_is_the_cube_constant() {
        for box_len in [1.0, 2.5] {
            let ewald = Ewald::new(box_len, 2);
            for t in [ewald.eval_exact(Vector::zero()), ewald.eval(Vector::zero())] {
                let c = t.phi * box_len;
                assert!(
                    ((c - 2.837_297_5) / 2.837_297_5).abs() < 1e-6,
                    "chi(0) L = {c}"
                );
                assert!(
                    ((c - CUBE_CHI0) / CUBE_CHI0).abs() < 1e-12,
                    "chi(0) L = {c}"
                );
                assert!(max_abs(&t.d1) < 1e-12 / box_len.powi(2));
            }
        }
    }

    #[test]
    fn periodic_force_vanishes_at_symmetry_points() {
        for box_len in [1.0, 3.0] {
            let ewald = Ewald::new(box_len, 1);
            let hl = 0.5 * box_len;
            let tol = 1e-8 / box_len.powi(2);
            for p in [[hl, 0.0, 0.0], [hl, hl, 0.0], [hl, hl, hl], [0.0, -hl, hl]] {
                let dx = Vector(p);
                for t in [ewald.eval_exact(dx), ewald.eval(dx)] {
                    let total = newton(dx) - Vector(t.d1);
                    assert!(total.norm() < tol, "force at {p:?}: {total:?}");
                    // The correction itself is not small there: it cancels the nearest image.
                    assert!(Vector(t.d1).norm() > 0.5 / box_len.powi(2));
                }
            }
        }
    }

    #[test]
    fn table_nodes_match_direct_sums() {
        // Every tabulated order, including those only used for the Taylor correction, against
        // the direct sums with a different alpha (and the plain, unfactorised Fourier sum).
        let ewald = Ewald::with_grid(1.0, 4, 9, 4);
        let t = ewald.max_order + ewald.taylor;
        let n = ewald.nodes;
        let mut rng = Rng(5);
        let mut scale = vec![0.0f64; t + 1];
        let mut err = vec![0.0f64; t + 1];
        for _ in 0..60 {
            let idx: [usize; 3] = std::array::from_fn(|_| (rng.uniform() * n as f64) as usize);
            let r = idx.map(|i| i as f64 * ewald.h);
            let start = ((idx[2] * n + idx[1]) * n + idx[0]) * ewald.stride;
            let row = &ewald.table[start..start + n_upto(t)];
            let want = direct_sums(r, 1.0, ALPHA_EXACT, t);
            for m in 0..=t {
                for c in order_offset(m)..order_offset(m + 1) {
                    scale[m] = scale[m].max(want[c].abs());
                    err[m] = err[m].max((row[c] - want[c]).abs());
                }
            }
        }
        for m in 0..=t {
            assert!(
                err[m] < 1e-11 * scale[m],
                "order {m}: error {:e} of {:e}",
                err[m],
                scale[m]
            );
        }
    }

    /// Largest error of `ewald.eval` against `eval_exact` at `npts` random points, per order,
    /// relative to the largest magnitude of that order at the points (and the face centre).
    fn interpolation_errors(ewald: &Ewald, npts: usize, seed: u64) -> Vec<f64> {
        let l = ewald.box_len;
        let mut rng = Rng(seed);
        // The face centre is where the correction force peaks (4/L^2, the nearest image's).
        let mut points = vec![Vector([0.5 * l, 0.0, 0.0])];
        // Some points outside the cell exercise the wrapping.
        points.extend((0..npts).map(|_| rng.cube(0.6 * l)));
        let m_max = ewald.max_order;
        let mut scale = vec![0.0f64; m_max + 1];
        let mut err = vec![0.0f64; m_max + 1];
        for p in points {
            let (a, b) = (ewald.eval(p), ewald.eval_exact(p));
            for m in 0..=m_max {
                scale[m] = scale[m].max(max_abs(order(&b, m)));
                for (x, y) in order(&a, m).iter().zip(order(&b, m)) {
                    err[m] = err[m].max((x - y).abs());
                }
            }
            if m_max < MAX_ORDER {
                // Orders above max_order stay zero.
                let all = all_components(&a);
                assert!(all[n_upto(m_max)..].iter().all(|&x| x == 0.0));
            }
        }
        err.iter().zip(&scale).map(|(e, s)| e / s).collect()
    }

    /// Largest relative error per order over points concentrated where the error model puts
    /// the worst case: within one node spacing of the faces, edges and corners.
    fn worst_case_errors(ewald: &Ewald, npts: usize, seed: u64) -> Vec<f64> {
        let l = ewald.box_len;
        let h = ewald.h;
        let mut rng = Rng(seed);
        let m_max = ewald.max_order;
        let mut scale = vec![0.0f64; m_max + 1];
        let mut err = vec![0.0f64; m_max + 1];
        for i in 0..npts {
            let mut p = rng.cube(0.5 * l);
            // Push 1, 2 or 3 coordinates to within h of +-L/2.
            for k in 0..=(i % 3) {
                p[k] = (0.5 * l - h * rng.uniform()).copysign(p[k]);
            }
            let (a, b) = (ewald.eval(p), ewald.eval_exact(p));
            for m in 0..=m_max {
                scale[m] = scale[m].max(max_abs(order(&b, m)));
                for (x, y) in order(&a, m).iter().zip(order(&b, m)) {
                    err[m] = err[m].max((x - y).abs());
                }
            }
        }
        err.iter().zip(&scale).map(|(e, s)| e / s).collect()
    }

    /// The error model of `Ewald::with_grid` at its worst (oblique offsets):
    /// 2 C(m+p+1, p+1) (h/L)^(p+1).
    fn model_error(ewald: &Ewald, m: usize) -> f64 {
        let p = ewald.taylor;
        let binom = (1..=p + 1).fold(1.0, |acc, i| acc * (m + i) as f64 / i as f64);
        2.0 * binom * (ewald.h / ewald.box_len).powi(p as i32 + 1)
    }

    #[test]
    fn interpolation_matches_direct_sums() {
        // Thresholds: the error model's worst case (Ewald::with_grid), for the defaults
        // 7.8e-7 (phi), 3.9e-6 (force), 1.2e-5 (d2), 2.7e-5 (d3), 5.5e-5 (d4). Without the
        // Taylor correction the force error would be ~5e-2, at degree 2 ~1e-4.
        for max_order in [1, 4] {
            let ewald = Ewald::new(1.0, max_order);
            let random = interpolation_errors(&ewald, 1000, 7 + max_order as u64);
            let worst = worst_case_errors(&ewald, 1500, 70 + max_order as u64);
            for m in 0..=max_order {
                let tol = model_error(&ewald, m);
                assert!(
                    random[m] < tol && worst[m] < tol,
                    "max_order {max_order}, order {m}: relative errors {:e} (random), {:e} \
                     (near faces), model {tol:e}",
                    random[m],
                    worst[m]
                );
            }
            assert!(random[1] < 1e-5, "force error {:e}", random[1]);
        }
        // Scaling with L, and a coarser grid with a lower degree against the same model.
        for ewald in [Ewald::new(7.0, 2), Ewald::with_grid(1.0, 2, 13, 2)] {
            let rel = interpolation_errors(&ewald, 300, 3);
            for (m, e) in rel.iter().enumerate() {
                let tol = model_error(&ewald, m);
                assert!(
                    *e < tol,
                    "L = {}, {} nodes: order {m} error {e:e}, model {tol:e}",
                    ewald.box_len,
                    ewald.nodes
                );
            }
        }
    }

    #[test]
    fn derivatives_are_consistent_with_finite_differences() {
        // Fourth-order central differences of order m along each axis against order m + 1,
        // from the direct sums; truncation ~eps^4 d^(m+5) / 30 ~ 1e-9 relative.
        let ewald = Ewald::new(1.0, 4);
        let eps = 1e-3;
        let mut rng = Rng(99);
        let points: Vec<Vector<3>> = (0..12).map(|_| rng.cube(0.42)).collect();
        let mut scale = [0.0f64; 5];
        let mut err = [0.0f64; 5];
        for p in &points {
            let centre = all_components(&ewald.eval_exact(*p));
            for axis in 0..3 {
                let at = |s: f64| {
                    let mut q = *p;
                    q[axis] += s * eps;
                    all_components(&ewald.eval_exact(q))
                };
                let (m2, m1, p1, p2) = (at(-2.0), at(-1.0), at(1.0), at(2.0));
                for m in 0..4 {
                    for [a, b, c] in exponents(m) {
                        let i = comp(a, b, c);
                        let fd = (m2[i] - 8.0 * m1[i] + 8.0 * p1[i] - p2[i]) / (12.0 * eps);
                        let e = [a, b, c];
                        let mut up = e;
                        up[axis] += 1;
                        let want = centre[comp(up[0], up[1], up[2])];
                        scale[m + 1] = scale[m + 1].max(want.abs());
                        err[m + 1] = err[m + 1].max((fd - want).abs());
                    }
                }
            }
        }
        for m in 1..=4 {
            assert!(
                err[m] < 1e-6 * scale[m],
                "order {m}: finite-difference mismatch {:e} of {:e}",
                err[m],
                scale[m]
            );
        }
    }

    /// Every order of `eval_all` on the highest-order table against the direct sums, within
    /// the interpolation's error model (order 5: 9.8e-5 of its largest magnitude).
    #[test]
    fn all_orders_match_direct_sums() {
        let ewald = Ewald::new(1.0, MAX_ORDER);
        let mut rng = Rng(19);
        let mut points = vec![Vector([0.5, 0.0, 0.0]), Vector([0.5, 0.5, -0.5])];
        points.extend((0..300).map(|_| rng.cube(0.5)));
        let mut scale = [0.0f64; MAX_ORDER + 1];
        let mut err = [0.0f64; MAX_ORDER + 1];
        for p in points {
            let got = ewald.eval_all(p);
            let want = direct_sums(p.0, 1.0, ALPHA_EXACT, MAX_ORDER);
            for m in 0..=MAX_ORDER {
                for c in order_offset(m)..order_offset(m + 1) {
                    scale[m] = scale[m].max(want[c].abs());
                    err[m] = err[m].max((got[c] - want[c]).abs());
                }
            }
        }
        for m in 0..=MAX_ORDER {
            let tol = model_error(&ewald, m);
            assert!(
                err[m] < tol * scale[m],
                "order {m}: error {:e} of {:e}, model {tol:e}",
                err[m],
                scale[m]
            );
        }
        // `eval` is the same sum restricted to the orders EwaldTerms holds.
        let dx = Vector([0.21, -0.4, 0.05]);
        let (all, t) = (ewald.eval_all(dx), ewald.eval(dx));
        assert_eq!(all_components(&t), all[..n_upto(4)].to_vec());
    }

    /// The point-mass evaluation is the full one's first four outputs, to the last bit, in
    /// every octant and for every table order (it is the same sum over the same monomials).
    #[test]
    fn monopole_evaluation_is_the_full_one_restricted() {
        let l = 1.3;
        for order in 1..=MAX_ORDER {
            let e = Ewald::with_grid(l, order, 9, DEFAULT_TAYLOR);
            let mut rng = Rng(order as u64);
            for _ in 0..200 {
                let dx = Vector([0; 3].map(|_| (rng.uniform() - 0.5) * l));
                let full = e.eval(dx);
                let (phi, d1) = e.eval_monopole(dx);
                assert_eq!(
                    phi.to_bits(),
                    full.phi.to_bits(),
                    "order {order}, dx {dx:?}"
                );
                for (a, b) in d1.iter().zip(&full.d1) {
                    assert_eq!(a.to_bits(), b.to_bits(), "order {order}, {dx:?}");
                }
            }
        }
    }

    #[test]
    fn accessors_take_any_index_order() {
        let ewald = Ewald::new(1.0, 4);
        let t = ewald.eval(Vector([0.13, -0.31, 0.22]));
        assert_eq!(sym_index(&[1, 2]), 4);
        assert_eq!(sym_index(&[0, 0, 1]), 1);
        assert_eq!(sym_index(&[0, 2, 2]), 5);
        assert_eq!(sym_index(&[1, 1, 2, 2]), 12);
        assert_eq!(t.d2(2, 0), t.d2[2]);
        assert_eq!(t.d2(1, 1), t.d2[3]);
        for (i, j, k) in [(0, 1, 2), (2, 1, 0), (1, 0, 2)] {
            assert_eq!(t.d3(i, j, k), t.d3[4]);
        }
        assert_eq!(t.d3(2, 2, 1), t.d3[8]);
        assert_eq!(t.d4(2, 0, 1, 0), t.d4[4]);
        assert_eq!(t.d4(2, 1, 2, 1), t.d4[12]);
        // The Laplacian of chi is -4 pi / L^3 (the background density) everywhere in the cell.
        let lap = t.d2(0, 0) + t.d2(1, 1) + t.d2(2, 2);
        assert!((lap + 4.0 * PI).abs() < 1e-5 * 4.0 * PI, "laplacian {lap}");
    }

    /// Periodic acceleration on particle `target` from all the others, nearest image Newtonian
    /// plus the Ewald correction, with `terms` giving chi's derivatives.
    fn ewald_accel(
        ewald: &Ewald,
        pos: &[Vector<3>],
        target: usize,
        terms: impl Fn(Vector<3>) -> EwaldTerms,
    ) -> (Vector<3>, Vector<3>) {
        let mut newt = Vector::zero();
        let mut corr = Vector::zero();
        for (j, p) in pos.iter().enumerate() {
            if j != target {
                let dx = ewald.wrap(pos[target] - *p);
                newt += newton(dx);
                corr -= Vector(terms(dx).d1);
            }
        }
        (newt, corr)
    }

    #[test]
    fn matches_brute_force_image_sum() {
        // Independent reference: unit masses summed over all images n with |n| <= 20 (a
        // cubic-symmetric set of cells centred on the target), no Ewald at all. Cells centred
        // on the target make the field of their uniform background vanish there, and the
        // spherical (vacuum) sum differs from the Ewald (tin-foil) one by the surface term
        // (4 pi / 3 L^3) p, p = sum_j m_j y_j the cell's dipole about the target (de Leeuw,
        // Perram & Smith 1980, Proc. R. Soc. A 373, 27), which is subtracted.
        let l = 1.0;
        let ewald = Ewald::new(l, 1);
        let mut rng = Rng(2024);
        let pos: Vec<Vector<3>> = (0..50)
            .map(|_| Vector::from_fn(|_| l * rng.uniform()))
            .collect();
        let n_max: i64 = 20;
        for target in [0, 17, 33] {
            let mut direct = Vector::zero();
            let mut dipole = Vector::zero();
            let mut nearest = Vector::zero();
            for (j, p) in pos.iter().enumerate() {
                if j == target {
                    continue;
                }
                let y = ewald.wrap(*p - pos[target]);
                dipole += y;
                nearest -= newton(y);
                for nx in -n_max..=n_max {
                    for ny in -n_max..=n_max {
                        for nz in -n_max..=n_max {
                            if nx * nx + ny * ny + nz * nz > n_max * n_max {
                                continue;
                            }
                            let d = y + Vector([nx as f64, ny as f64, nz as f64]) * l;
                            direct += d / d.norm().powi(3);
                        }
                    }
                }
            }
            let reference = direct - dipole * (4.0 * PI / (3.0 * l.powi(3)));
            let ref_corr = reference - nearest;
            for exact in [true, false] {
                let (newt, corr) = if exact {
                    ewald_accel(&ewald, &pos, target, |d| ewald.eval_exact(d))
                } else {
                    ewald_accel(&ewald, &pos, target, |d| ewald.eval(d))
                };
                assert!((newt - nearest).norm() < 1e-9 * nearest.norm());
                let total = newt + corr;
                let rel = (total - reference).norm() / reference.norm();
                let rel_corr = (corr - ref_corr).norm() / ref_corr.norm();
                // Measured: total 6e-8..3e-7, correction 8e-7..4e-6 (the image sum's truncation
                // and, for `eval`, the interpolation).
                assert!(
                    rel < 1e-6 && rel_corr < 2e-5,
                    "target {target} (exact {exact}): total {total:?} vs {reference:?} \
                     (rel {rel:e}), correction rel {rel_corr:e}"
                );
            }
        }
    }

    #[test]
    fn simple_cubic_lattice_feels_no_force() {
        // k^3 unit masses on a simple cubic lattice of spacing a = L/k: every particle sits at
        // a centre of symmetry, so feels no force. For even k the neighbours at exactly L/2
        // have no partner to cancel them: there the correction must cancel their pull.
        // The lattice is also the periodic system of one unit mass in a box of side a, so the
        // potential at a site less its own -1/r, summed over the box-L pairs, must be
        // CUBE_CHI0 / a: this checks chi at many separations, not only its oddness.
        let l = 1.0;
        let ewald = Ewald::new(l, 1);
        for k in [2usize, 3, 4, 5] {
            let a = l / k as f64;
            let pos: Vec<Vector<3>> = (0..k * k * k)
                .map(|i| {
                    let idx = [i % k, (i / k) % k, i / (k * k)];
                    Vector::from_fn(|d| (idx[d] as f64 + 0.3) * a)
                })
                .collect();
            for target in [0, k * k * k / 2, k * k * k - 1] {
                for exact in [true, false] {
                    let terms = |d: Vector<3>| {
                        if exact {
                            ewald.eval_exact(d)
                        } else {
                            ewald.eval(d)
                        }
                    };
                    let (newt, corr) = ewald_accel(&ewald, &pos, target, terms);
                    // Scale: the pull of one neighbour at L/2, which must be cancelled.
                    assert!(
                        (newt + corr).norm() < 1e-10 * 4.0 / (l * l),
                        "k = {k} (exact {exact}): total force {:?}",
                        newt + corr
                    );
                    let mut pot = terms(Vector::zero()).phi;
                    for (j, p) in pos.iter().enumerate() {
                        if j != target {
                            let dx = ewald.wrap(pos[target] - *p);
                            pot += -1.0 / dx.norm() + terms(dx).phi;
                        }
                    }
                    let want = CUBE_CHI0 / a;
                    // Interpolated: k^3 terms, each within the phi error model (8e-7 of |chi|
                    // <= 3/L), mostly of random sign.
                    let tol = if exact { 1e-10 } else { 3e-6 };
                    assert!(
                        (pot - want).abs() < tol * want,
                        "k = {k} (exact {exact}): site potential {pot} want {want}"
                    );
                }
            }
        }
    }

    fn l_cell(p: &Vector<3>) -> f64 {
        2.0 * p.0.iter().fold(0.0, |m: f64, x| m.max(x.abs())).max(1e-3)
    }

    #[test]
    #[ignore = "timing; run with --ignored --nocapture"]
    fn timing() {
        for (max_order, nodes, taylor) in [
            (1, 21, 3),
            (3, 21, 3),
            (3, 11, 4),
            (3, 15, 4),
            (4, 17, 3),
            (4, 21, 3),
            (4, 25, 3),
            (4, 33, 3),
            (4, 11, 4),
        ] {
            let t0 = std::time::Instant::now();
            let ewald = Ewald::with_grid(1.0, max_order, nodes, taylor);
            let build = t0.elapsed();
            let mut rng = Rng(1);
            let pts: Vec<Vector<3>> = (0..1 << 16).map(|_| rng.cube(0.5)).collect();
            let reps = 20;
            let t0 = std::time::Instant::now();
            let mut acc = 0.0;
            for _ in 0..reps {
                for p in &pts {
                    let t = ewald.eval(std::hint::black_box(*p));
                    acc += t.d1[0] + t.d4[3];
                }
            }
            let per = t0.elapsed().as_secs_f64() / (reps * pts.len()) as f64;
            // The same points within one node cell: no cache misses, the arithmetic alone.
            let near: Vec<Vector<3>> = pts.iter().map(|p| *p * (ewald.h / l_cell(p))).collect();
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                for p in &near {
                    let t = ewald.eval(std::hint::black_box(*p));
                    acc += t.d1[0] + t.d4[3];
                }
            }
            let per_near = t0.elapsed().as_secs_f64() / (reps * pts.len()) as f64;
            let t0 = std::time::Instant::now();
            for _ in 0..reps {
                for p in &pts {
                    let (phi, d1) = ewald.eval_monopole(std::hint::black_box(*p));
                    acc += phi + d1[0];
                }
            }
            let per_mono = t0.elapsed().as_secs_f64() / (reps * pts.len()) as f64;
            let fmt = |v: Vec<f64>| v.iter().map(|e| format!("{e:.1e}")).collect::<Vec<_>>();
            println!(
                "max_order {max_order}, nodes {nodes}, taylor {taylor}: table {:.1} MB, build \
                 {:.3} s, eval {:.1} ns random, {:.1} ns cached, monopole {:.1} ns random \
                 ({acc:.3})\n  random errors {:?}\n  worst-case search {:?}",
                ewald.table_bytes() as f64 / 1e6,
                build.as_secs_f64(),
                per * 1e9,
                per_near * 1e9,
                per_mono * 1e9,
                fmt(interpolation_errors(&ewald, 1000, 7)),
                fmt(worst_case_errors(&ewald, 6000, 9)),
            );
        }
    }
}
