//! The Ewald correction of every particle in O(N + M^3 log M): a local (Taylor) expansion of
//! the correction potential about the centre of each cell of a uniform M^3 grid over the
//! periodic cube, all of them at once by a discrete convolution (FFT) of the cells' multipole
//! moments with the derivatives of chi.
//!
//! # The expansion
//!
//! With chi the correction of `ewald.rs` (G = 1, masses outside), a target at x in the grid cell
//! centred on G feels from the particles j the correction potential
//!
//! ```text
//! Phi(x) = sum_j m_j chi(x - x_j^G),
//! ```
//!
//! each x_j taken at its image nearest G. For M odd the grid's own minimum image is unique: a
//! source cell centred on c sits at the displacement Delta = G - c with every component in
//! [-(M-1)/2, (M-1)/2] cells, so each of its members is within L/2 of G on every axis and the
//! cell's image is its members' images nearest G. With y_j = x_j^G - c, t = x - G and the
//! multipole moments Q_c^b = sum_(j in c) m_j y_j^b / b! (multi-indices b, b! = b_x! b_y! b_z!),
//! the double Taylor series of chi about Delta gives (e.g. Dehnen 2002, J. Comput. Phys. 179,
//! 27, eq. 10, for 1/r; the same algebra for any smooth kernel)
//!
//! ```text
//! Phi(G + t) = sum_a t^a / a! L_G^a,    L_G^a = sum_c sum_(|b| <= P) (-1)^|b| Q_c^b D^(a+b) chi(G - c),
//! ```
//!
//! for |a| <= P. L_G is a circular convolution over the periodic grid, so its Fourier transform
//! is the product of the transforms: L^_a(k) = sum_b (-1)^|b| T^_(a+b)(k) Q^_b(k), with
//! T_g(Delta) = D^g chi(Delta) tabulated once per box.
//!
//! chi is smooth in the fundamental cube (its nearest singularity, the nearest other image of
//! the source, is at least L/2 from every minimum-image separation, and at least
//! (M+1)/(2M) L from a grid displacement), and |t|, |y| <= sqrt(3)/2 L/M, so the truncation at
//! order P errs by about (sqrt(3) / (M+1))^(P+1) in the potential and one power less in the
//! acceleration (whose series stops at order P - 1). Measured against the direct sums for
//! P = 4: 1.7e-5 of the largest correction acceleration at M = 21, 7e-6 at M = 27 (the
//! default), potential 3e-8 and 6e-9 (`grid_expansion_matches_the_direct_sum_of_chi`).
//!
//! Cost per evaluation: the moments and the field, O(N) with 35 terms each; 35 forward and 35
//! inverse FFTs of M^3 and 35^2 products per wave vector of the half spectrum (the other half
//! is their conjugate), about 0.02 s at M = 27 on two threads;
//! once per box, chi's derivatives to order 8 at the octant's grid displacements and their
//! 165 transforms, 0.4 s.
//!
//! # Images
//!
//! The sum above takes each source at its image nearest the target's grid centre G, not
//! nearest the target itself. The tree walk must take the same image for the pair's Newtonian
//! part (`Gravity::anchor_boxes`): then the pair's total, Newtonian plus correction, is the
//! periodic interaction whichever image it is, and no pair needs a per-particle fix.

use rayon::prelude::*;
use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

use super::ewald::{ALPHA_EXACT, comp, direct_sums, exponents, n_upto};
use super::local::factorial3;
use crate::math::Vector;

/// Cells per side of the grid (odd, so that grid displacements have a unique minimum image):
/// the smallest that keeps the octupole walk's periodic p99 force error at its open-box level
/// (6.0e-5 on the clumped 4096-particle box; 6.4e-5 at 21).
pub const DEFAULT_CELLS: usize = 27;

/// Order P of the source moments and of the local expansion.
pub const ORDER: usize = 4;

/// Components of the moments and of the local coefficients, orders 0..=P.
const N_P: usize = n_upto(ORDER);

/// Components of chi's derivatives used, orders 0..=2P.
const N_2P: usize = n_upto(2 * ORDER);

/// The grid, the transformed derivatives of chi and the FFT plans of one periodic cube.
pub struct EwaldGrid {
    cells: usize,
    box_lo: Vector<3>,
    box_len: f64,
    /// Fourier transforms of T_g(Delta) = D^g chi(Delta) over the grid displacements, one array
    /// per component g of orders 0..=2P, on the half spectrum k_z <= M/2 that `compute` reads.
    kernel_hat: Vec<Vec<Complex<f64>>>,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    /// Per moment b: its exponents, and (-1)^|b|.
    moment_exps: Vec<[usize; 3]>,
    moment_sign: Vec<f64>,
    /// Per local coefficient a and moment b: the position of D^(a+b) in `kernel_hat`.
    sum_index: Vec<[u16; N_P]>,
    /// Local coefficients of every grid cell, cell-major ((iz M + iy) M + ix), N_P each.
    local: Vec<[f64; N_P]>,
}

/// Exponents of all components of orders 0..=m, in storage order.
fn all_exponents(m: usize) -> Vec<[usize; 3]> {
    (0..=m).flat_map(exponents).collect()
}

impl EwaldGrid {
    /// The grid of `cells`^3 (odd, >= 3) over the cube [box_lo, box_lo + box_len)^3.
    pub fn new(box_lo: Vector<3>, box_len: f64, cells: usize) -> Self {
        assert!(
            cells >= 3 && cells % 2 == 1,
            "the Ewald grid needs an odd size"
        );
        let m = cells;
        let mut planner = FftPlanner::new();
        let forward = planner.plan_fft_forward(m);
        let inverse = planner.plan_fft_inverse(m);
        let spacing = box_len / m as f64;
        let half = (m / 2) as i64;
        // D^g chi at the displacements of one octant, by the direct Ewald sums; the others by
        // chi's evenness in each coordinate: D^g chi changes sign with g_k odd when x_k does.
        let octant: Vec<Vec<f64>> = (0..(half as usize + 1).pow(3))
            .into_par_iter()
            .map(|n| {
                let h1 = half as usize + 1;
                let (i, j, k) = (n % h1, (n / h1) % h1, n / (h1 * h1));
                let r = [i as f64 * spacing, j as f64 * spacing, k as f64 * spacing];
                direct_sums(r, box_len, ALPHA_EXACT / box_len, 2 * ORDER)
            })
            .collect();
        let gexps = all_exponents(2 * ORDER);
        let kernel_hat: Vec<Vec<Complex<f64>>> = gexps
            .par_iter()
            .enumerate()
            .map(|(g, e)| {
                let mut data = vec![Complex::new(0.0, 0.0); m * m * m];
                for (n, v) in data.iter_mut().enumerate() {
                    let idx = [n % m, (n / m) % m, n / (m * m)];
                    let mut off = [0usize; 3];
                    let mut sign = 1.0;
                    for k in 0..3 {
                        // Displacement in cells, in [-half, half].
                        let d = if idx[k] as i64 > half {
                            idx[k] as i64 - m as i64
                        } else {
                            idx[k] as i64
                        };
                        off[k] = d.unsigned_abs() as usize;
                        if d < 0 && e[k] % 2 == 1 {
                            sign = -sign;
                        }
                    }
                    let h1 = half as usize + 1;
                    let row = &octant[(off[2] * h1 + off[1]) * h1 + off[0]];
                    *v = Complex::new(sign * row[g], 0.0);
                }
                fft3(&mut data, m, &*forward);
                // The product reads the half spectrum k_z <= M/2 only (`compute`).
                data.truncate(m.div_ceil(2) * m * m);
                data
            })
            .collect();
        let moment_exps = all_exponents(ORDER);
        let moment_sign = moment_exps
            .iter()
            .map(|e| {
                if (e[0] + e[1] + e[2]) % 2 == 0 {
                    1.0
                } else {
                    -1.0
                }
            })
            .collect();
        let sum_index = moment_exps
            .iter()
            .map(|a| {
                let mut row = [0u16; N_P];
                for (slot, b) in row.iter_mut().zip(&moment_exps) {
                    *slot = comp(a[0] + b[0], a[1] + b[1], a[2] + b[2]) as u16;
                }
                row
            })
            .collect();
        debug_assert_eq!(gexps.len(), N_2P);
        Self {
            cells,
            box_lo,
            box_len,
            kernel_hat,
            forward,
            inverse,
            moment_exps,
            moment_sign,
            sum_index,
            local: vec![[0.0; N_P]; m * m * m],
        }
    }

    /// Whether this grid was built for the cube [box_lo, box_lo + box_len)^3 with `cells`.
    pub fn fits(&self, box_lo: &Vector<3>, box_len: f64, cells: usize) -> bool {
        self.box_len == box_len && self.box_lo == *box_lo && self.cells == cells
    }

    /// Grid index (per axis) of the cell holding `x`.
    #[inline(always)]
    pub fn cell_of(&self, x: &Vector<3>) -> [usize; 3] {
        let m = self.cells;
        let inv = m as f64 / self.box_len;
        let mut idx = [0usize; 3];
        for k in 0..3 {
            let s = ((x[k] - self.box_lo[k]) * inv).floor();
            idx[k] = (s.max(0.0) as usize).min(m - 1);
        }
        idx
    }

    /// Centre of the grid cell with per-axis index `idx`.
    #[inline(always)]
    fn cell_centre(&self, idx: &[usize; 3]) -> Vector<3> {
        let h = self.box_len / self.cells as f64;
        Vector(std::array::from_fn(|k| {
            self.box_lo[k] + (idx[k] as f64 + 0.5) * h
        }))
    }

    /// Centre of the grid cell holding `x`: the point its Ewald images are taken about.
    #[inline(always)]
    pub fn centre_of(&self, x: &Vector<3>) -> Vector<3> {
        self.cell_centre(&self.cell_of(x))
    }

    /// Computes the local coefficients of every cell from the sources (position inside the
    /// cube, mass): moments about the cell centres, FFT, product with T^, inverse FFT.
    pub fn compute(&mut self, sources: impl Iterator<Item = (Vector<3>, f64)>) {
        let m = self.cells;
        let n3 = m * m * m;
        let inv_fact: Vec<f64> = self
            .moment_exps
            .iter()
            .map(|e| 1.0 / factorial3(e[0], e[1], e[2]))
            .collect();
        // Q_c^b = sum m y^b / b!, moment-major for the transforms.
        let mut moments = vec![vec![Complex::new(0.0, 0.0); n3]; N_P];
        for (x, mass) in sources {
            let idx = self.cell_of(&x);
            let cell = (idx[2] * m + idx[1]) * m + idx[0];
            let y = x - self.cell_centre(&idx);
            let mut pw = [[1.0; ORDER + 1]; 3];
            for (k, p) in pw.iter_mut().enumerate() {
                for a in 1..=ORDER {
                    p[a] = p[a - 1] * y[k];
                }
            }
            for (b, e) in self.moment_exps.iter().enumerate() {
                moments[b][cell].re += mass * inv_fact[b] * pw[0][e[0]] * pw[1][e[1]] * pw[2][e[2]];
            }
        }
        let forward = &*self.forward;
        moments.par_iter_mut().for_each(|q| fft3(q, m, forward));
        // L^_a(k) = sum_b (-1)^|b| T^_(a+b)(k) Q^_b(k), on the wave vectors with k_z <= M/2:
        // L_a is real, so L^_a(-k) is the complex conjugate of L^_a(k).
        let kernel = &self.kernel_hat;
        let sign = &self.moment_sign;
        let half = m.div_ceil(2) * m * m;
        let mut locals: Vec<Vec<Complex<f64>>> = self
            .sum_index
            .par_iter()
            .map(|row| {
                let mut out = vec![Complex::new(0.0, 0.0); n3];
                for (b, (&g, q)) in row.iter().zip(&moments).enumerate() {
                    let t = &kernel[g as usize];
                    let s = sign[b];
                    for ((o, tk), qk) in out[..half].iter_mut().zip(t).zip(&q[..half]) {
                        *o += tk * qk * s;
                    }
                }
                for n in half..n3 {
                    let (kx, ky, kz) = (n % m, (n / m) % m, n / (m * m));
                    let mirror = (((m - kz) % m * m) + (m - ky) % m) * m + (m - kx) % m;
                    out[n] = out[mirror].conj();
                }
                out
            })
            .collect();
        let inverse = &*self.inverse;
        locals.par_iter_mut().for_each(|l| fft3(l, m, inverse));
        let norm = 1.0 / n3 as f64;
        for (cell, coef) in self.local.iter_mut().enumerate() {
            for (a, l) in locals.iter().enumerate() {
                coef[a] = l[cell].re * norm;
            }
        }
    }

    /// The correction (acceleration, potential) per unit G at `x`, from the last `compute`:
    /// Phi = sum_a L^a t^a / a!, a = -grad Phi, t = x - G.
    #[inline]
    pub fn field(&self, x: &Vector<3>) -> (Vector<3>, f64) {
        let m = self.cells;
        let idx = self.cell_of(x);
        let coef = &self.local[(idx[2] * m + idx[1]) * m + idx[0]];
        let t = *x - self.cell_centre(&idx);
        // t^a / a! per axis.
        let mut pw = [[1.0; ORDER + 1]; 3];
        for (k, p) in pw.iter_mut().enumerate() {
            for a in 1..=ORDER {
                p[a] = p[a - 1] * t[k] / a as f64;
            }
        }
        let mut pot = 0.0;
        let mut grad = [0.0; 3];
        for (a, e) in self.moment_exps.iter().enumerate() {
            let mono = pw[0][e[0]] * pw[1][e[1]] * pw[2][e[2]];
            pot += coef[a] * mono;
            // d/dt_k of t^a / a! is t^(a - e_k) / (a - e_k)!: coefficient a + e_k multiplies
            // the monomial of a, for |a| < P.
            if e[0] + e[1] + e[2] < ORDER {
                grad[0] += coef[comp(e[0] + 1, e[1], e[2])] * mono;
                grad[1] += coef[comp(e[0], e[1] + 1, e[2])] * mono;
                grad[2] += coef[comp(e[0], e[1], e[2] + 1)] * mono;
            }
        }
        (Vector([-grad[0], -grad[1], -grad[2]]), pot)
    }
}

/// In-place 3D FFT of an m^3 array stored x fastest, by 1D transforms along each axis.
fn fft3(data: &mut [Complex<f64>], m: usize, fft: &dyn Fft<f64>) {
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];
    // x: contiguous rows.
    fft.process_with_scratch(data, &mut scratch);
    let mut line = vec![Complex::new(0.0, 0.0); m];
    for stride in [m, m * m] {
        for base in 0..m * m {
            // The line's first element: index with the strided axis at 0.
            let start = if stride == m {
                (base / m) * m * m + base % m
            } else {
                base
            };
            for (k, v) in line.iter_mut().enumerate() {
                *v = data[start + k * stride];
            }
            fft.process_with_scratch(&mut line, &mut scratch);
            for (k, v) in line.iter().enumerate() {
                data[start + k * stride] = *v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A few clumped and uniform particles in a unit cube offset from the origin.
    fn sample(n: usize, seed: u64) -> Vec<(Vector<3>, f64)> {
        let mut s = seed;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|i| {
                let x = if i % 3 == 0 {
                    // A clump near a corner, so that images straddle the faces.
                    Vector([
                        0.05 * next() - 0.5,
                        0.05 * next() - 0.5,
                        0.5 - 0.05 * next(),
                    ])
                } else {
                    Vector([next() - 0.5, next() - 0.5, next() - 0.5])
                };
                (x, 0.5 + next())
            })
            .collect()
    }

    /// The grid's correction at each particle equals the direct sum of chi over the sources
    /// taken at their images nearest the particle's grid centre (the exact Ewald sums), to 1e-5
    /// of the largest correction acceleration.
    #[test]
    fn grid_expansion_matches_the_direct_sum_of_chi() {
        let lo = Vector([-0.5; 3]);
        let pts = sample(300, 7);
        let t0 = std::time::Instant::now();
        let mut grid = EwaldGrid::new(lo, 1.0, DEFAULT_CELLS);
        let t1 = std::time::Instant::now();
        grid.compute(pts.iter().copied());
        println!(
            "build {:.3} s, compute {:.3} s",
            (t1 - t0).as_secs_f64(),
            t1.elapsed().as_secs_f64()
        );
        let (mut worst_a, mut scale_a, mut worst_p, mut scale_p) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (x, _) in pts.iter().step_by(7) {
            let g = grid.centre_of(x);
            let (mut acc, mut pot) = (Vector::<3>::zero(), 0.0);
            for (xj, mj) in &pts {
                // Image of x_j nearest g, then the separation from x.
                let mut d = g - *xj;
                for k in 0..3 {
                    d[k] -= d[k].round();
                }
                let sep = (*x - g) + d;
                // chi continued past the faces: the sums take sep itself as the primary image.
                let t = direct_sums(sep.0, 1.0, ALPHA_EXACT, 1);
                acc -= Vector([t[1], t[2], t[3]]) * *mj;
                pot += mj * t[0];
            }
            let (a, p) = grid.field(x);
            worst_a = worst_a.max((a - acc).norm());
            scale_a = scale_a.max(acc.norm());
            worst_p = worst_p.max((p - pot).abs());
            scale_p = scale_p.max(pot.abs());
        }
        println!(
            "grid {}^3, order {ORDER}: acceleration error {:.2e}, potential {:.2e} (relative to the largest)",
            DEFAULT_CELLS,
            worst_a / scale_a,
            worst_p / scale_p
        );
        assert!(
            worst_a < 1e-5 * scale_a,
            "acceleration error {worst_a:.3e} of {scale_a:.3e}"
        );
        assert!(
            worst_p < 1e-6 * scale_p,
            "potential error {worst_p:.3e} of {scale_p:.3e}"
        );
    }

    /// The grid's minimum image is unique only for an odd size.
    #[test]
    #[should_panic(expected = "odd")]
    fn even_grids_are_refused() {
        EwaldGrid::new(Vector([0.0; 3]), 1.0, 16);
    }
}
