//! The candidates within one particle's gathered radius, as the h-rho solve iterates over
//! them: in structure-of-arrays form, and summed in independent lanes so that the kernel sums
//! of every Newton-Raphson step run in SIMD registers (a single running sum would chain every
//! addition to the one before).

use crate::kernel::Kernel;

/// Lanes of the sums; four f64 fill one AVX2 register.
const LANES: usize = 4;

/// The candidates of one particle within its gathered radius.
#[derive(Default)]
pub(super) struct LocalList {
    /// r_ij.
    pub r: Vec<f64>,
    /// m_j.
    pub mass: Vec<f64>,
    /// m_j (v_j - v_i) . r_ij / r_ij, zero at r_ij = 0.
    pub mass_vdot: Vec<f64>,
    /// The scheme's weight w_j (`DensitySums::weighted`), 0 when none is asked for.
    pub weight: Vec<f64>,
}

/// The kernel sums of one particle at one h.
#[derive(Clone, Copy, Debug)]
pub(super) struct KernelSums {
    /// sum_j c_j W(r_ij, h), c_j the mass or the weight.
    pub value: f64,
    /// sum_j c_j dW(r_ij, h)/dh.
    pub dh: f64,
    /// sum_j m_j (v_j - v_i) . grad_i W(r_ij, h).
    pub div: f64,
    /// The number of j with r_ij inside the support.
    pub neighbours: u32,
}

impl LocalList {
    /// Fills the list with `n` candidates: `entry(k, self)` writes entry k with r_ij^2 in
    /// `r` and m_j (v_j - v_i) . r_ij in `mass_vdot`; a second pass over the contiguous
    /// entries then takes the square roots and divides by r_ij, in SIMD lanes.
    #[inline(always)]
    pub fn fill(&mut self, n: usize, mut entry: impl FnMut(usize, &mut Self)) {
        for v in [
            &mut self.r,
            &mut self.mass,
            &mut self.mass_vdot,
            &mut self.weight,
        ] {
            v.resize(n, 0.0);
        }
        for k in 0..n {
            entry(k, self);
        }
        for (r, mv) in self.r.iter_mut().zip(self.mass_vdot.iter_mut()) {
            *r = r.sqrt();
            *mv = if *r > 0.0 { *mv / *r } else { 0.0 };
        }
    }

    #[cfg(test)]
    fn push(&mut self, r: f64, mass: f64, mass_vdot: f64, weight: f64) {
        self.r.push(r);
        self.mass.push(mass);
        self.mass_vdot.push(mass_vdot);
        self.weight.push(weight);
    }

    pub fn len(&self) -> usize {
        self.r.len()
    }

    /// The sums at h with c_j the weights (`by_weight`) or the masses. With
    /// W = sigma_D h^-D f(q) and dW/dh = -sigma_D h^-(D+1) (D f + q f'), q = r/h, the shape
    /// sums are formed first and scaled once; f and f' vanish outside the support
    /// (`Kernel::f`), so no candidate needs a test.
    #[inline(always)]
    pub fn sums<K: Kernel, const D: usize>(&self, h: f64, by_weight: bool) -> KernelSums {
        let c = if by_weight { &self.weight } else { &self.mass };
        let n = self.len();
        let (r, c, mv) = (&self.r[..n], &c[..n], &self.mass_vdot[..n]);
        let hinv = 1.0 / h;
        let dim = D as f64;
        let mut f = [0.0; LANES];
        let mut g = [0.0; LANES];
        let mut dv = [0.0; LANES];
        let mut count = [0.0; LANES];
        let mut add = |l: usize, r: f64, c: f64, mv: f64| {
            let q = r * hinv;
            let (fq, dfq) = (K::f(q), K::df(q));
            f[l] += c * fq;
            g[l] += c * (dim * fq + q * dfq);
            dv[l] += mv * dfq;
            count[l] += if q < K::SUPPORT { 1.0 } else { 0.0 };
        };
        let full = n - n % LANES;
        for base in (0..full).step_by(LANES) {
            // Fixed-length chunks, so that the lanes unroll into registers.
            let rr: &[f64; LANES] = r[base..base + LANES].try_into().unwrap();
            let cc: &[f64; LANES] = c[base..base + LANES].try_into().unwrap();
            let mm: &[f64; LANES] = mv[base..base + LANES].try_into().unwrap();
            for l in 0..LANES {
                add(l, rr[l], cc[l], mm[l]);
            }
        }
        for j in full..n {
            add(j - full, r[j], c[j], mv[j]);
        }
        let total = |x: [f64; LANES]| (x[0] + x[1]) + (x[2] + x[3]);
        let norm = K::sigma(D) * hinv.powi(D as i32);
        KernelSums {
            value: norm * total(f),
            dh: -norm * hinv * total(g),
            div: norm * hinv * total(dv),
            neighbours: total(count) as u32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{M4, WendlandC4};
    use crate::math::random::Random;

    /// The lane sums against the kernel's own W, dW/dh and dW/dr summed one pair at a time,
    /// for list lengths that do and do not fill the lanes, with candidates inside and outside
    /// the support.
    fn matches_pairwise<K: Kernel>() {
        let mut rng = Random::new(3);
        for n in [0, 1, 3, 4, 7, 61] {
            let mut list = LocalList::default();
            for _ in 0..n {
                let (r, m) = (rng.uniform_in(0.0, 2.6), rng.uniform_in(0.5, 1.5));
                list.push(
                    r,
                    m,
                    m * rng.uniform_in(-1.0, 1.0),
                    rng.uniform_in(0.1, 2.0),
                );
            }
            let h = 1.1;
            for by_weight in [false, true] {
                let s = list.sums::<K, 3>(h, by_weight);
                let (mut value, mut dh, mut div, mut count) = (0.0, 0.0, 0.0, 0);
                for j in 0..n {
                    let r = list.r[j];
                    if r < K::SUPPORT * h {
                        let c = if by_weight {
                            list.weight[j]
                        } else {
                            list.mass[j]
                        };
                        value += c * K::w::<3>(r, h);
                        dh += c * K::dw_dh::<3>(r, h);
                        div += list.mass_vdot[j] * K::dw_dr::<3>(r, h);
                        count += 1;
                    }
                }
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-13 * (1.0 + b.abs());
                assert!(close(s.value, value), "{n}: {} vs {value}", s.value);
                assert!(close(s.dh, dh), "{n}: {} vs {dh}", s.dh);
                assert!(close(s.div, div), "{n}: {} vs {div}", s.div);
                assert_eq!(s.neighbours, count, "{n}");
            }
        }
    }

    #[test]
    fn lane_sums_match_pairwise_sums() {
        matches_pairwise::<M4>();
        matches_pairwise::<WendlandC4>();
    }
}
