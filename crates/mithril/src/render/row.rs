//! The renderer's innermost loop: one image row of one particle's kernel. Pixel k of the row
//! receives scale G(q_k) with the table coordinate q_k^2 per_q2 = x2c[k] + y2c (the column's
//! and the row's squared distances from the particle, pre-scaled by c = per_q2 / h^2).
//!
//! With AVX2 and FMA (the x86-64 builds for the compiling machine, `.cargo/config.toml`) four
//! pixels go at once: their table indices by one truncating conversion and their (value, step)
//! pairs by one gather. Other builds, and the last pixels of a row, use the scalar lookup
//! `ProjectedKernel::f_of_index`, which does the same arithmetic, so both give the same bits.

use super::projected_kernel::ProjectedKernel;

/// cells[k] += scale G(x2c[k] + y2c).
#[inline(always)]
pub fn add(table: &ProjectedKernel, cells: &mut [f64], x2c: &[f64], y2c: f64, scale: f64) {
    let n = cells.len().min(x2c.len());
    #[cfg(all(
        target_arch = "x86_64",
        target_feature = "avx2",
        target_feature = "fma"
    ))]
    let done = {
        // SAFETY: the target has AVX2 and FMA (compile-time), and both slices hold n values.
        unsafe { avx2::add(table.pairs(), &mut cells[..n], &x2c[..n], y2c, scale) }
    };
    #[cfg(not(all(
        target_arch = "x86_64",
        target_feature = "avx2",
        target_feature = "fma"
    )))]
    let done = 0;
    for (cell, &x) in cells[done..n].iter_mut().zip(&x2c[done..n]) {
        *cell += scale * table.f_of_index(x + y2c);
    }
}

/// As `add`, and `value` times each weight into `field`: the numerator of a density-weighted
/// mean.
#[inline(always)]
pub fn add_weighted(
    table: &ProjectedKernel,
    (cells, field): (&mut [f64], &mut [f64]),
    x2c: &[f64],
    y2c: f64,
    (scale, value): (f64, f64),
) {
    let n = cells.len().min(field.len()).min(x2c.len());
    #[cfg(all(
        target_arch = "x86_64",
        target_feature = "avx2",
        target_feature = "fma"
    ))]
    let done = {
        // SAFETY: as in `add`.
        unsafe {
            avx2::add_weighted(
                table.pairs(),
                (&mut cells[..n], &mut field[..n]),
                &x2c[..n],
                y2c,
                (scale, value),
            )
        }
    };
    #[cfg(not(all(
        target_arch = "x86_64",
        target_feature = "avx2",
        target_feature = "fma"
    )))]
    let done = 0;
    for ((cell, f), &x) in cells[done..n]
        .iter_mut()
        .zip(field[done..n].iter_mut())
        .zip(&x2c[done..n])
    {
        let w = scale * table.f_of_index(x + y2c);
        *cell += w;
        *f += w * value;
    }
}

#[cfg(all(
    target_arch = "x86_64",
    target_feature = "avx2",
    target_feature = "fma"
))]
mod avx2 {
    use super::ProjectedKernel;

    /// Pixels per vector step.
    const LANES: usize = 4;
    use std::arch::x86_64::*;

    /// G at four table coordinates: clamped to [0, LAST] (a NaN lane to LAST, as the scalar
    /// lookup), k = trunc(x), G = value_k + step_k (x - k), the four (value, step) f32 pairs
    /// read by one 64-bit gather and widened to f64.
    #[inline(always)]
    unsafe fn lookup(pairs: *const i64, x: __m256d) -> __m256d {
        // SAFETY: the caller's target has AVX2 and FMA; every index is in [0, LAST], a pair of
        // the table.
        unsafe {
            let x = _mm256_max_pd(
                _mm256_min_pd(x, _mm256_set1_pd(ProjectedKernel::LAST)),
                _mm256_setzero_pd(),
            );
            let k = _mm256_cvttpd_epi32(x);
            let frac = _mm256_sub_pd(x, _mm256_cvtepi32_pd(k));
            let gathered = _mm256_castsi256_ps(_mm256_i32gather_epi64::<8>(pairs, k));
            // (v0 s0 v1 s1 v2 s2 v3 s3) -> (v0 v1 v2 v3 | s0 s1 s2 s3).
            let split =
                _mm256_permutevar8x32_ps(gathered, _mm256_setr_epi32(0, 2, 4, 6, 1, 3, 5, 7));
            let value = _mm256_cvtps_pd(_mm256_castps256_ps128(split));
            let step = _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(split));
            _mm256_fmadd_pd(step, frac, value)
        }
    }

    /// The vector part of `super::add`; returns how many pixels it did (a multiple of 4).
    #[inline(always)]
    pub unsafe fn add(
        pairs: &[[f32; 2]],
        cells: &mut [f64],
        x2c: &[f64],
        y2c: f64,
        scale: f64,
    ) -> usize {
        let n = cells.len() / LANES * LANES;
        let base = pairs.as_ptr() as *const i64;
        // SAFETY: AVX2 and FMA (the caller); x2c holds at least the n values read.
        unsafe {
            let (y, s) = (_mm256_set1_pd(y2c), _mm256_set1_pd(scale));
            let (c, x) = (cells.as_mut_ptr(), x2c.as_ptr());
            for k in (0..n).step_by(LANES) {
                let g = lookup(base, _mm256_add_pd(_mm256_loadu_pd(x.add(k)), y));
                let cell = _mm256_loadu_pd(c.add(k));
                _mm256_storeu_pd(c.add(k), _mm256_add_pd(cell, _mm256_mul_pd(s, g)));
            }
        }
        n
    }

    /// The vector part of `super::add_weighted`.
    #[inline(always)]
    pub unsafe fn add_weighted(
        pairs: &[[f32; 2]],
        (cells, field): (&mut [f64], &mut [f64]),
        x2c: &[f64],
        y2c: f64,
        (scale, value): (f64, f64),
    ) -> usize {
        let n = cells.len() / LANES * LANES;
        let base = pairs.as_ptr() as *const i64;
        // SAFETY: as in `add`; field holds n values too.
        unsafe {
            let (y, s, v) = (
                _mm256_set1_pd(y2c),
                _mm256_set1_pd(scale),
                _mm256_set1_pd(value),
            );
            let (c, f, x) = (cells.as_mut_ptr(), field.as_mut_ptr(), x2c.as_ptr());
            for k in (0..n).step_by(LANES) {
                let w = _mm256_mul_pd(s, lookup(base, _mm256_add_pd(_mm256_loadu_pd(x.add(k)), y)));
                _mm256_storeu_pd(c.add(k), _mm256_add_pd(_mm256_loadu_pd(c.add(k)), w));
                let wv = _mm256_mul_pd(w, v);
                _mm256_storeu_pd(f.add(k), _mm256_add_pd(_mm256_loadu_pd(f.add(k)), wv));
            }
        }
        n
    }
}
