//! The neighbour engine: for every leaf cell of the tree, gather the candidate neighbours once,
//! then run each particle's pair loop over a contiguous buffer of them.
//!
//! The engine knows geometry (the tree, periodic minimum images, mirror images) and the
//! smoothing-length solve, which every SPH-like scheme shares. It knows nothing of pressure,
//! viscosity or energy: the force loop calls the scheme's `pack` / `force_pair` /
//! `finish_force` hooks on data the scheme itself packed.

pub mod images;
mod local_list;
pub mod record;

use std::marker::PhantomData;

use rayon::prelude::*;

use crate::boundary::{Boundary, Periods};
use crate::error::{Error, Result};
use crate::hydro::{Accumulator, DensitySums, Hydrodynamics};
use crate::kernel::{Kernel, KernelKind};
use crate::math::{LANES, Lanes, Matrix, Real, Vector};
use crate::module::SampledFunction;
use crate::parallel::COSTLY_ITEMS;
use crate::particles::Particles;
use crate::tree::Tree;

use images::{Reflection, for_each_image};
use local_list::LocalList;
pub use record::NeighbourLists;

/// Settings of the h-rho solve.
#[derive(Clone, Copy, Debug)]
pub struct DensitySettings {
    pub eta: f64,
    pub tolerance: f64,
    pub max_iterations: u32,
    /// Also accumulate the velocity-gradient sums (`DensitySums::dv`, `dx`, `sign_div_rho`),
    /// as `Hydrodynamics::velocity_gradient` asks.
    pub velocity_gradient: bool,
    /// Solve for h with the scheme's weights instead of the masses,
    /// sum_j w_j W(r_ij, h_i) = w_i (eta / h_i)^D (`Hydrodynamics::h_from_weight`; needs
    /// `weights` in `density_loop`, all positive).
    pub h_from_weight: bool,
}

/// What the density solve needs of a candidate besides its position.
#[derive(Clone, Copy, Debug)]
struct DensityData<const D: usize> {
    vel: Vector<D>,
    mass: f64,
    /// sign(div v_j) of the stored (previous) divergence: -1, 0 or 1.
    div_sign: f64,
    /// The scheme's weight w_j for `DensitySums::weighted` (0 when not asked for).
    weight: f64,
}

/// The candidate neighbours of one leaf cell, positions in structure-of-arrays form so that
/// the distance pass over them (the bulk of the work: a cell's candidates outnumber any one
/// particle's neighbours several times) vectorises.
struct Candidates<const D: usize, P> {
    x: [Vec<f64>; D],
    support: Vec<f64>,
    data: Vec<P>,
    /// Slot numbers, kept only when a pass records its neighbour lists (`NOT_REAL` for a
    /// mirror image).
    index: Vec<u32>,
    /// Scratch: squared distances from the particle being summed.
    r2: Vec<f64>,
    /// Scratch: the candidates that are neighbours of the particle being summed.
    hits: Vec<u32>,
    /// Scratch: the slots one tree walk of the gather found.
    near: Vec<u32>,
    /// Scratch of `pair_sum_both`: its particle's neighbours by where their terms go, as
    /// (candidate, accumulator) pairs and, for mirror images, candidates.
    in_block: Vec<[u32; 2]>,
    beyond: Vec<[u32; 2]>,
    images: Vec<u32>,
}

/// The `Candidates::index` of a mirror image.
const NOT_REAL: u32 = u32::MAX;

/// Row m lists the positions of the set bits of the byte m in increasing order, padded with
/// zeros: the lookup of the branch-free compaction in `hits_within`.
const SET_BITS: [[u8; 8]; 256] = set_bits_table();

const fn set_bits_table() -> [[u8; 8]; 256] {
    let mut table = [[0u8; 8]; 256];
    let mut m = 0;
    while m < 256 {
        let (mut k, mut b) = (0, 0);
        while b < 8 {
            if m & (1 << b) != 0 {
                table[m][k] = b as u8;
                k += 1;
            }
            b += 1;
        }
        m += 1;
    }
    table
}

/// Appends at `hits[k..]` the candidates `base + l` whose bit l of `mask` is set (eight slots
/// are written whatever the mask, so `hits` holds eight spare entries) and returns the new
/// count.
#[inline(always)]
fn emit_hits(hits: &mut [u32], k: usize, base: usize, mask: usize) -> usize {
    for (slot, &l) in hits[k..k + 8].iter_mut().zip(&SET_BITS[mask]) {
        *slot = base as u32 + u32::from(l);
    }
    k + mask.count_ones() as usize
}

/// Bit l set where r2[l] < r2max, or with `support` also where r2[l] < support[l]^2
/// (at most eight entries).
#[inline(always)]
fn hit_mask(r2: &[f64], r2max: f64, support: Option<&[f64]>) -> usize {
    let mut mask = 0;
    match support {
        None => {
            for (l, &x) in r2.iter().enumerate() {
                mask |= usize::from(x < r2max) << l;
            }
        }
        Some(support) => {
            for (l, (&x, &s)) in r2.iter().zip(support).enumerate() {
                mask |= usize::from((x < r2max) | (x < s * s)) << l;
            }
        }
    }
    mask
}

/// Writes to `hits[..count]`, in increasing order, the candidates j with r2[j] < r2max, or
/// with `support` also those with r2[j] < support[j]^2 (the pairs inside either support), and
/// returns count. Eight candidates at a time form a byte mask of their comparisons whose row of
/// `SET_BITS` is stored whole and advanced by its number of set bits: no branch per candidate
/// (most candidates are not neighbours, and which are is hard to predict), and the comparisons
/// run in SIMD lanes.
#[inline(always)]
fn hits_within(r2: &[f64], r2max: f64, support: Option<&[f64]>, hits: &mut Vec<u32>) -> usize {
    const W: usize = 8;
    let n = r2.len();
    hits.resize(n + W, 0);
    let full = n - n % W;
    let mut k = 0;
    for base in (0..full).step_by(W) {
        // Fixed-length chunks, so that the comparisons unroll into lanes.
        let x: &[f64; W] = r2[base..base + W].try_into().unwrap();
        let s = support.map(|s| -> &[f64; W] { s[base..base + W].try_into().unwrap() });
        let mask = hit_mask(x, r2max, s.map(|s| &s[..]));
        k = emit_hits(hits, k, base, mask);
    }
    let mask = hit_mask(&r2[full..], r2max, support.map(|s| &s[full..n]));
    emit_hits(hits, k, full, mask)
}

impl<const D: usize, P: Copy> Candidates<D, P> {
    fn new() -> Self {
        Self {
            x: std::array::from_fn(|_| Vec::new()),
            support: Vec::new(),
            data: Vec::new(),
            index: Vec::new(),
            r2: Vec::new(),
            hits: Vec::new(),
            near: Vec::new(),
            in_block: Vec::new(),
            beyond: Vec::new(),
            images: Vec::new(),
        }
    }

    fn clear(&mut self) {
        for x in &mut self.x {
            x.clear();
        }
        self.support.clear();
        self.data.clear();
        self.index.clear();
    }

    /// Appends the candidates `slots`, `row(j)` giving each one's position, support and
    /// data: the columns are grown once and written in place (a push per column and candidate
    /// would re-check every column's capacity).
    #[inline(always)]
    fn append(&mut self, slots: &[u32], mut row: impl FnMut(usize) -> (Vector<D>, f64, P)) {
        let base = self.len();
        let n = base + slots.len();
        for x in &mut self.x {
            x.resize(n, 0.0);
        }
        self.support.resize(n, 0.0);
        let (x, support) = (&mut self.x, &mut self.support);
        self.data.extend(slots.iter().enumerate().map(|(t, &j)| {
            let (pos, s, data) = row(j as usize);
            for k in 0..D {
                x[k][base + t] = pos[k];
            }
            support[base + t] = s;
            data
        }));
    }

    fn len(&self) -> usize {
        self.data.len()
    }

    #[inline(always)]
    fn position(&self, j: usize) -> Vector<D> {
        Vector::from_fn(|k| self.x[k][j])
    }

    /// Fills `r2` with the squared separations of every candidate from `xi`.
    #[inline(always)]
    fn distances2<const WRAP: bool>(&mut self, xi: &Vector<D>, b: &Boundary<D>) {
        let n = self.len();
        // Resized, not cleared: the first axis overwrites every entry (0 + d^2 = d^2 exactly),
        // so only a growing buffer is zeroed.
        self.r2.resize(n, 0.0);
        for k in 0..D {
            let xk = &self.x[k][..n];
            let r2 = &mut self.r2[..n];
            let c = xi[k];
            let first = k == 0;
            if WRAP && b.is_periodic(k) {
                let l = b.hi[k] - b.lo[k];
                let linv = 1.0 / l;
                for (r2, x) in r2.iter_mut().zip(xk) {
                    let d = c - x;
                    let d = d - l * (d * linv).round();
                    *r2 = if first { d * d } else { *r2 + d * d };
                }
            } else {
                for (r2, x) in r2.iter_mut().zip(xk) {
                    let d = c - x;
                    *r2 = if first { d * d } else { *r2 + d * d };
                }
            }
        }
    }
}

/// Splits `out` into the slot ranges of the tree's leaves (which tile `0..n` in order).
fn leaf_chunks<'a, T, const D: usize>(
    tree: &Tree<D>,
    mut out: &'a mut [T],
) -> Vec<(u32, &'a mut [T])> {
    let mut chunks = Vec::with_capacity(tree.leaves.len());
    for &leaf in &tree.leaves {
        let count = tree.nodes[leaf as usize].count as usize;
        let (head, tail) = out.split_at_mut(count);
        chunks.push((leaf, head));
        out = tail;
    }
    chunks
}

/// Finds h_i and rho_i for every particle: rho_i = sum_j m_j W(r_ij, h_i) with
/// h_i = eta (m_i / rho_i)^(1/D), solved by Newton-Raphson on
/// F(h) = rho_sum(h) - m_i (eta / h)^D with a bisection safeguard (Price & Monaghan 2007 sec. 3).
/// Returns the per-particle sums the scheme finishes. With `module_sum` (a function f of
/// q = r/h that a physics module subscribes, e.g. gravity's softening derivative) the sums
/// also carry sum_j m_j f(r_ij / h_i) at the converged h_i. With
/// `weights` (one per particle, the scheme's `density_weight`) they also carry
/// sum_j w_j W_ij and sum_j w_j dW_ij/dh_i at the converged h.
///
/// With `active` (block timesteps) only the slots marked true are solved (their entries of
/// `out`; the others keep whatever an earlier call left there, so that a sub-step with few
/// active particles does not rewrite all N entries) and leaves without an active particle are
/// skipped, so the cost follows the active number; every particle is still a neighbour.
#[allow(clippy::too_many_arguments)]
pub fn density_loop<K: Kernel, const D: usize>(
    tree: &Tree<D>,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    settings: &DensitySettings,
    module_sum: Option<&SampledFunction>,
    weights: Option<&[f64]>,
    active: Option<&[bool]>,
    step: u64,
    time: f64,
    out: &mut Vec<DensitySums<D>>,
) -> Result<()> {
    if active.is_none() {
        out.clear();
    }
    out.resize(parts.len(), DensitySums::default());
    let support: Vec<f64> = parts.h.iter().map(|h| K::SUPPORT * h).collect();
    let is_active = |s: usize| active.is_none_or(|a| a[s]);
    let failures: Vec<Error> = leaf_chunks(tree, out)
        .into_par_iter()
        .with_min_len(COSTLY_ITEMS)
        .filter(|(leaf, _)| tree.nodes[*leaf as usize].range().any(is_active))
        .map_init(
            || (Candidates::<D, DensityData<D>>::new(), LocalList::default()),
            |(cands, local), (leaf, chunk)| {
                let node = &tree.nodes[leaf as usize];
                let (lo, hi) = active_box(node, &parts.pos, active);
                let mut radius = 1.05
                    * node
                        .range()
                        .filter(|&s| is_active(s))
                        .map(|s| support[s])
                        .fold(0.0, f64::max);
                let mut retries = 0;
                'retry: loop {
                    gather_density(
                        tree, lo, hi, radius, parts, &support, weights, boundary, cands,
                    );
                    let wrap = !images_are_local(boundary, &lo, &hi, radius);
                    for (k, s) in node.range().enumerate() {
                        if !is_active(s) {
                            continue;
                        }
                        let wi = weights.map_or(0.0, |w| w[s]);
                        let solved = if wrap {
                            solve_h::<K, D, true>(
                                s, wi, parts, boundary, settings, cands, local, radius,
                            )
                        } else {
                            solve_h::<K, D, false>(
                                s, wi, parts, boundary, settings, cands, local, radius,
                            )
                        };
                        match solved {
                            Ok(Some(mut sums)) => {
                                if let Some(f) = module_sum {
                                    let hinv = 1.0 / sums.h;
                                    sums.module_sum = local
                                        .r
                                        .iter()
                                        .zip(&local.mass)
                                        .map(|(&r, &m)| m * f.at(r * hinv))
                                        .sum::<f64>();
                                }
                                if weights.is_some() {
                                    let by_weight = local.sums::<K, D>(sums.h, true);
                                    sums.weighted = by_weight.value;
                                    sums.weighted_dh = by_weight.dh;
                                }
                                chunk[k] = sums;
                            }
                            Ok(None) if retries < MAX_GATHER_RETRIES => {
                                radius *= 1.5;
                                retries += 1;
                                continue 'retry;
                            }
                            Ok(None) => {
                                return Some(Error::Physics {
                                    message: format!(
                                        "smoothing length kept growing: no h up to {:.3e} \
                                         (1.5^{MAX_GATHER_RETRIES} times the first gather \
                                         radius) holds enough neighbours, so the particle is \
                                         isolated (far from all others, or alone in an open \
                                         box)",
                                        radius / K::SUPPORT
                                    ),
                                    id: parts.id[s],
                                    step,
                                    time,
                                    snapshot: String::new(),
                                });
                            }
                            Err(msg) => {
                                return Some(Error::Physics {
                                    message: msg,
                                    id: parts.id[s],
                                    step,
                                    time,
                                    snapshot: String::new(),
                                });
                            }
                        }
                    }
                    return None;
                }
            },
        )
        .flatten()
        .collect();
    match failures.into_iter().next() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

#[allow(clippy::too_many_arguments)]
fn gather_density<const D: usize>(
    tree: &Tree<D>,
    lo: Vector<D>,
    hi: Vector<D>,
    radius: f64,
    parts: &Particles<D>,
    support: &[f64],
    weights: Option<&[f64]>,
    boundary: &Boundary<D>,
    cands: &mut Candidates<D, DensityData<D>>,
) {
    cands.clear();
    let centre = (lo + hi) * 0.5;
    let periods = boundary.any_periodic().then(|| boundary.periods());
    let mut near = std::mem::take(&mut cands.near);
    for_each_image(
        boundary,
        &lo,
        &hi,
        radius,
        |refl: &Reflection<D>, ilo, ihi| {
            near.clear();
            tree.for_each_near_box(
                &ilo,
                &ihi,
                radius,
                false,
                &parts.pos,
                support,
                boundary,
                |j| near.push(j as u32),
            );
            cands.append(&near, |j| {
                let xj = unwrap_near(
                    &refl.position(&parts.pos[j], boundary),
                    &centre,
                    periods.as_ref(),
                );
                let d = parts.div_v[j];
                let data = DensityData {
                    vel: refl.velocity(&parts.vel[j]),
                    mass: parts.mass[j],
                    div_sign: if d > 0.0 {
                        1.0
                    } else if d < 0.0 {
                        -1.0
                    } else {
                        0.0
                    },
                    weight: weights.map_or(0.0, |w| w[j]),
                };
                (xj, support[j], data)
            });
        },
    );
    cands.near = near;
}

/// How often a leaf's gather radius grows by 1.5 before its particle counts as isolated.
const MAX_GATHER_RETRIES: u32 = 50;

/// Newton-Raphson for h_i over the candidates; `Ok(None)` if h outgrew the gathered radius.
/// With `WRAP`, separations take the minimum image; without, the candidates are already the
/// images nearest to the cell (see `images_are_local`) and a plain difference is exact.
/// With `settings.h_from_weight` the constraint sums the weights w_j (w_i = `wi`) instead of
/// the masses; the returned mass density and its h-derivative are then re-summed at that h.
#[allow(clippy::too_many_arguments)]
fn solve_h<K: Kernel, const D: usize, const WRAP: bool>(
    s: usize,
    wi: f64,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    settings: &DensitySettings,
    cands: &mut Candidates<D, DensityData<D>>,
    local: &mut LocalList,
    radius: f64,
) -> std::result::Result<Option<DensitySums<D>>, String> {
    let xi = parts.pos[s];
    let vi = parts.vel[s];
    let by_weight = settings.h_from_weight;
    // The quantity whose smoothed sum fixes h: the mass, or the scheme's weight.
    let mi = if by_weight { wi } else { parts.mass[s] };
    if by_weight && !(wi > 0.0 && wi.is_finite()) {
        return Err(format!(
            "h is set by the scheme's weight (hydro.h_from), which must be positive: got {wi:e}"
        ));
    }
    // Candidates within the gathered radius of this particle.
    let r2max = radius * radius;
    cands.distances2::<WRAP>(&xi, boundary);
    // Those within the radius first, without a branch per candidate (`hits_within`).
    let hits = hits_within(&cands.r2, r2max, None, &mut cands.hits);
    local.fill(hits, |k, list| {
        let j = cands.hits[k] as usize;
        let c = &cands.data[j];
        let dx = separation::<D, WRAP>(boundary, &xi, &cands.position(j));
        list.r[k] = cands.r2[j];
        list.mass[k] = c.mass;
        list.mass_vdot[k] = c.mass * (c.vel - vi).dot(&dx);
        list.weight[k] = c.weight;
    });
    let dim = D as f64;
    let eta_d = settings.eta.powi(D as i32);
    let h_cap = radius / K::SUPPORT;
    let mut h = parts.h[s].min(h_cap);
    let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
    for _ in 0..settings.max_iterations {
        // Sums at the current h; if h turns out converged they are the answer, so the
        // velocity divergence and neighbour count are accumulated in the same pass.
        let at_h = local.sums::<K, D>(h, by_weight);
        let (mut rho, mut dwdh) = (at_h.value, at_h.dh);
        let target = mi * eta_d / h.powi(D as i32);
        let f = rho - target;
        let df = dwdh + dim * target / h;
        if f < 0.0 {
            lo = lo.max(h);
        } else {
            hi = hi.min(h);
        }
        let mut h_new = if df > 0.0 { h - f / df } else { f64::NAN };
        if !(h_new > 0.0 && h_new >= lo && h_new <= hi && h_new.is_finite()) {
            h_new = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * h.max(lo)
            };
        }
        if h_new > h_cap {
            if h >= h_cap * (1.0 - 1e-12) {
                return Ok(None);
            }
            h_new = h_cap;
        }
        if (h_new - h).abs() < settings.tolerance * h {
            // Converged: h and the sums at h agree to the tolerance.
            if by_weight {
                // h is fixed; the mass density and its h-derivative at that h.
                let by_mass = local.sums::<K, D>(h, false);
                (rho, dwdh) = (by_mass.value, by_mass.dh);
            }
            if !(rho > 0.0) || !rho.is_finite() {
                return Err(format!("non-positive or non-finite density {rho:e}"));
            }
            let mut sums = DensitySums {
                h,
                rho,
                dw_dh: dwdh,
                div_v_sum: at_h.div,
                neighbours: at_h.neighbours,
                ..Default::default()
            };
            if settings.velocity_gradient {
                gradient_sums::<K, D, WRAP>(&mut sums, s, parts, boundary, cands, hits);
            }
            return Ok(Some(sums));
        }
        h = h_new;
    }
    Err(unconverged_h_message(
        settings.max_iterations,
        h,
        (lo, hi),
        local,
    ))
}

/// Why an h-rho solve failed, with what the candidates (r, ...) say about the likely cause:
/// particles on top of each other (the density at r = 0 then outgrows the target
/// m eta^D / h^D as h shrinks, so no h solves h = eta (m/rho)^(1/D)), or a box smaller than the
/// particle distribution, or too few `hydro.h_max_iterations`.
fn unconverged_h_message(
    iterations: u32,
    h: f64,
    (lo, hi): (f64, f64),
    local: &LocalList,
) -> String {
    // The particle itself is one candidate at r = 0.
    let on_top = local
        .r
        .iter()
        .filter(|&&r| r == 0.0)
        .count()
        .saturating_sub(1);
    let nearest = local
        .r
        .iter()
        .copied()
        .filter(|&r| r > 0.0)
        .fold(f64::INFINITY, f64::min);
    let mut text = format!(
        "smoothing length did not converge in {iterations} iterations (h = {h:.6e}, bracket \
         [{lo:.6e}, {hi:.6e}], {} candidates within the gathered radius, nearest other at \
         r = {nearest:.6e}); ",
        local.len()
    );
    if on_top > 0 {
        text += &format!(
            "{on_top} other particle(s) sit at exactly this particle's position: particles on \
             top of each other have no smoothing length that satisfies h = eta (m/rho)^(1/D) \
             (check the initial conditions for duplicated positions)"
        );
    } else {
        text += "likely causes: particles on top of each other or nearly so (the nearest \
                 separation is far below h), a box smaller than the particle distribution \
                 (particles outside the box or wrapped onto one another), or too few \
                 hydro.h_max_iterations";
    }
    text
}
/// The velocity-gradient sums of particle `s` at its converged h over the candidates within
/// the gathered radius (`cands.hits[..hits]`, with `r2` still holding the squared distances
/// from `s`; the support at a converged h lies inside that radius):
/// dv = sum_j m_j (v_j - v_i) (x) grad_i W, dx = sum_j m_j (x_j - x_i) (x) grad_i W and
/// sum_j m_j sign(div v_j) W_ij (Cullen & Dehnen 2010 sec. 5.1 and eq. 17).
#[inline(always)]
fn gradient_sums<K: Kernel, const D: usize, const WRAP: bool>(
    sums: &mut DensitySums<D>,
    s: usize,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    cands: &Candidates<D, DensityData<D>>,
    hits: usize,
) {
    let xi = parts.pos[s];
    let vi = parts.vel[s];
    let h = sums.h;
    let support2 = (K::SUPPORT * h) * (K::SUPPORT * h);
    let (mut dv, mut dxm) = (Matrix::<D>::zero(), Matrix::<D>::zero());
    let mut sign_rho = 0.0;
    for &j in &cands.hits[..hits] {
        let (j, r2) = (j as usize, cands.r2[j as usize]);
        if r2 < support2 {
            let c = &cands.data[j];
            let r = r2.sqrt();
            sign_rho += c.mass * c.div_sign * K::w::<D>(r, h);
            if r2 > 0.0 {
                // grad_i W = dW/dr (x_i - x_j) / r.
                let dx = separation::<D, WRAP>(boundary, &xi, &cands.position(j));
                let grad = dx * (K::dw_dr::<D>(r, h) / r);
                dv.add_outer(&(c.vel - vi), &grad, c.mass);
                dxm.add_outer(&(-dx), &grad, c.mass);
            }
        }
    }
    sums.dv = dv;
    sums.dx = dxm;
    sums.sign_div_rho = sign_rho;
}

/// One pass over the pairs that the engine runs for a scheme: what it packs of each particle
/// and what it sums over a particle's neighbours. The force loop is one (the scheme's `pack`
/// and `force_pair`); meshless schemes add a gradient pass before it.
pub trait PairPass<const D: usize>: Sync {
    type Packed: Copy + Send + Sync;
    type Acc: Accumulator;
    fn pack(&self, parts: &Particles<D>, j: usize) -> Self::Packed;
    fn reflect(&self, packed: &mut Self::Packed, axis: usize);
    /// Adds j's contribution to i; `dx` = r_i - r_j (minimum image), `r` = |dx| > 0.
    fn pair(
        &self,
        acc: &mut Self::Acc,
        pi: &Self::Packed,
        pj: &Self::Packed,
        dx: Vector<D>,
        r: f64,
    );
    /// `pair` for the neighbours `pj[..n]` at once (`Hydrodynamics::force_lanes`).
    #[inline(always)]
    fn pair_lanes(
        &self,
        acc: &mut Self::Acc,
        pi: &Self::Packed,
        pj: [&Self::Packed; LANES],
        dx: &[Lanes; D],
        r: Lanes,
        n: usize,
    ) {
        for (l, pj) in pj.iter().enumerate().take(n) {
            let dx = Vector::from_fn(|k| dx[k].0[l]);
            self.pair(acc, pi, pj, dx, r.0[l]);
        }
    }
    /// The pair's contributions to both particles (`Hydrodynamics::force_pair_both`): j's to
    /// i into `acc_i`, i's to j into `acc_j`.
    #[inline(always)]
    fn pair_both(
        &self,
        acc_i: &mut Self::Acc,
        acc_j: &mut Self::Acc,
        pi: &Self::Packed,
        pj: &Self::Packed,
        dx: Vector<D>,
        r: f64,
    ) {
        self.pair(acc_i, pi, pj, dx, r);
        self.pair(acc_j, pj, pi, -dx, r);
    }
    /// `pair_both` for the neighbours `pj[..n]` at once, lane l's term on the neighbour into
    /// `accs[js[l]]` (`Hydrodynamics::force_lanes_both`).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn pair_lanes_both(
        &self,
        acc_i: &mut Self::Acc,
        accs: &mut [Self::Acc],
        js: &[usize; LANES],
        pi: &Self::Packed,
        pj: [&Self::Packed; LANES],
        dx: &[Lanes; D],
        r: Lanes,
        n: usize,
    ) {
        for (l, pj) in pj.iter().enumerate().take(n) {
            let dx = Vector::from_fn(|k| dx[k].0[l]);
            self.pair_both(acc_i, &mut accs[js[l]], pi, pj, dx, r.0[l]);
        }
    }
}

/// The scheme's force loop with the kernel `K` as a pair pass.
struct ForcePass<'a, S, K>(&'a S, PhantomData<K>);

impl<S: Hydrodynamics<D>, K: Kernel, const D: usize> PairPass<D> for ForcePass<'_, S, K> {
    type Packed = S::Packed;
    type Acc = S::ForceAcc;
    #[inline(always)]
    fn pack(&self, parts: &Particles<D>, j: usize) -> S::Packed {
        self.0.pack(parts, j)
    }
    #[inline(always)]
    fn reflect(&self, packed: &mut S::Packed, axis: usize) {
        self.0.reflect(packed, axis)
    }
    #[inline(always)]
    fn pair(&self, acc: &mut S::ForceAcc, pi: &S::Packed, pj: &S::Packed, dx: Vector<D>, r: f64) {
        self.0.force_pair::<K>(acc, pi, pj, dx, r)
    }
    #[inline(always)]
    fn pair_lanes(
        &self,
        acc: &mut S::ForceAcc,
        pi: &S::Packed,
        pj: [&S::Packed; LANES],
        dx: &[Lanes; D],
        r: Lanes,
        n: usize,
    ) {
        self.0.force_lanes::<K>(acc, pi, pj, dx, r, n)
    }
    #[inline(always)]
    fn pair_both(
        &self,
        acc_i: &mut S::ForceAcc,
        acc_j: &mut S::ForceAcc,
        pi: &S::Packed,
        pj: &S::Packed,
        dx: Vector<D>,
        r: f64,
    ) {
        self.0.force_pair_both::<K>(acc_i, acc_j, pi, pj, dx, r)
    }
    #[inline(always)]
    fn pair_lanes_both(
        &self,
        acc_i: &mut S::ForceAcc,
        accs: &mut [S::ForceAcc],
        js: &[usize; LANES],
        pi: &S::Packed,
        pj: [&S::Packed; LANES],
        dx: &[Lanes; D],
        r: Lanes,
        n: usize,
    ) {
        self.0
            .force_lanes_both::<K>(acc_i, accs, js, pi, pj, dx, r, n)
    }
}

/// The scheme's gradient pass (`Hydrodynamics::GRADIENT_PASS`) with the kernel `K` as a pair
/// pass.
struct GradientPass<'a, S, K>(&'a S, PhantomData<K>);

impl<S: Hydrodynamics<D>, K: Kernel, const D: usize> PairPass<D> for GradientPass<'_, S, K> {
    type Packed = S::Packed;
    type Acc = S::GradientAcc;
    #[inline(always)]
    fn pack(&self, parts: &Particles<D>, j: usize) -> S::Packed {
        self.0.pack(parts, j)
    }
    #[inline(always)]
    fn reflect(&self, packed: &mut S::Packed, axis: usize) {
        self.0.reflect(packed, axis)
    }
    #[inline(always)]
    fn pair(
        &self,
        acc: &mut S::GradientAcc,
        pi: &S::Packed,
        pj: &S::Packed,
        dx: Vector<D>,
        r: f64,
    ) {
        self.0.gradient_pair::<K>(acc, pi, pj, dx, r)
    }
}

/// The force loop: for each particle i, sum the scheme's pair term over all j with
/// |r_ij| < max(support_i, support_j) (gather-scatter), so every pair is seen from both sides
/// with the same criterion and pair terms stay antisymmetric.
///
/// With `active` only the marked slots are summed (the others' entries of `out` keep what an
/// earlier call left, as in `density_loop`) and leaves without an active particle are
/// skipped; inactive particles still act as neighbours with whatever state (predicted by the
/// driver) the particle store holds.
pub fn force_loop<S: Hydrodynamics<D>, const D: usize>(
    scheme: &S,
    tree: &Tree<D>,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    active: Option<&[bool]>,
    record: Option<&mut NeighbourLists>,
    out: &mut PairSums<S::ForceAcc>,
) {
    crate::with_kernel!(scheme.kernel(), K => pair_loop::<K, _, D>(
        &ForcePass::<S, K>(scheme, PhantomData),
        tree,
        parts,
        boundary,
        active,
        record.map(|r| &*r),
        out,
    ));
}

/// The scheme's gradient pass (`Hydrodynamics::gradient_pair`) over the same pairs as the
/// force loop, with the same `active` handling.
pub fn gradient_loop<S: Hydrodynamics<D>, const D: usize>(
    scheme: &S,
    tree: &Tree<D>,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    active: Option<&[bool]>,
    out: &mut PairSums<S::GradientAcc>,
) {
    crate::with_kernel!(scheme.kernel(), K => pair_loop::<K, _, D>(
        &GradientPass::<S, K>(scheme, PhantomData),
        tree,
        parts,
        boundary,
        active,
        None,
        out,
    ));
}

/// A pair pass over every pair with |r_ij| < max(support_i, support_j), the supports being
/// `K::SUPPORT` h (see `force_loop`). With `record`, which must have been `start`ed, every
/// summed particle's neighbours are also written to it.
///
/// Without `active` or `record` each pair inside a block of consecutive leaves is evaluated
/// once for both particles (`pair_loop_both`); otherwise every particle's sum is taken over its
/// own neighbours, each pair evaluated from both sides.
pub fn pair_loop<K: Kernel, P: PairPass<D>, const D: usize>(
    pass: &P,
    tree: &Tree<D>,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    active: Option<&[bool]>,
    record: Option<&NeighbourLists>,
    out: &mut PairSums<P::Acc>,
) {
    if active.is_none() && record.is_none() {
        return pair_loop_both::<K, P, D>(pass, tree, parts, boundary, out);
    }
    let out = &mut out.sums;
    if active.is_none() {
        out.clear();
    }
    out.resize(parts.len(), P::Acc::default());
    let support: Vec<f64> = parts.h.iter().map(|h| K::SUPPORT * h).collect();
    let is_active = |s: usize| active.is_none_or(|a| a[s]);
    leaf_chunks(tree, out)
        .into_par_iter()
        .with_min_len(COSTLY_ITEMS)
        .filter(|(leaf, _)| tree.nodes[*leaf as usize].range().any(is_active))
        .for_each_init(Candidates::<D, P::Packed>::new, |cands, (leaf, chunk)| {
            let node = &tree.nodes[leaf as usize];
            let radius = node
                .range()
                .filter(|&s| is_active(s))
                .map(|s| support[s])
                .fold(0.0, f64::max);
            let (lo, hi) = active_box(node, &parts.pos, active);
            let wrap = gather_pairs(
                pass,
                tree,
                parts,
                boundary,
                &support,
                (lo, hi, radius),
                0,
                record.is_some(),
                cands,
            );
            let mut lists = record.map(NeighbourLists::buffer);
            let mut none = Vec::new();
            for (k, s) in node.range().enumerate() {
                if !is_active(s) {
                    continue;
                }
                let (si, b) = (support[s], boundary);
                chunk[k] = match (wrap, lists.as_deref_mut()) {
                    (true, Some(l)) => {
                        pair_sum::<P, D, true, true>(pass, parts, s, si, cands, b, l)
                    }
                    (false, Some(l)) => {
                        pair_sum::<P, D, false, true>(pass, parts, s, si, cands, b, l)
                    }
                    (true, None) => {
                        pair_sum::<P, D, true, false>(pass, parts, s, si, cands, b, &mut none)
                    }
                    (false, None) => {
                        pair_sum::<P, D, false, false>(pass, parts, s, si, cands, b, &mut none)
                    }
                };
            }
        });
}

/// Particles per block of `pair_loop_both` (at least; whole leaves): blocks spread the work
/// over the threads. A constant, so that the sums do not depend on the thread count.
const PAIR_BLOCK: usize = 4096;

/// What a block of `pair_loop_both` adds to particles of later blocks: one entry per pair.
struct Outbox<A> {
    slot: Vec<u32>,
    acc: Vec<A>,
}

/// A pair pass's sums, one per particle slot (read through `Deref` as a slice), with what
/// `pair_loop_both` keeps from one call to the next: each block's `Outbox`, emptied and
/// refilled by every call, so that a step allocates none of them anew once their capacity has
/// grown to fit (a million entries per step at 64^3).
pub struct PairSums<A> {
    sums: Vec<A>,
    outboxes: Vec<Outbox<A>>,
}

impl<A> Default for PairSums<A> {
    fn default() -> Self {
        Self {
            sums: Vec::new(),
            outboxes: Vec::new(),
        }
    }
}

impl<A> std::ops::Deref for PairSums<A> {
    type Target = [A];
    fn deref(&self) -> &[A] {
        &self.sums
    }
}

/// The pair pass of every particle with each pair evaluated once for both particles (Newton's
/// third law: `PairPass::pair_both`), over blocks of consecutive leaves in parallel. A pair is
/// found by the leaf of its lower slot, which gathers only the slots from its own first one on
/// (and all mirror images, whose pairs count for the gathering particle alone). A block adds
/// to its own particles' sums directly and lists what it adds to later blocks' particles
/// (`Outbox`), merged into their sums after all blocks, in block order. Every sum is thus
/// taken in an order fixed by the tree alone, whatever the number of threads.
fn pair_loop_both<K: Kernel, P: PairPass<D>, const D: usize>(
    pass: &P,
    tree: &Tree<D>,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    out: &mut PairSums<P::Acc>,
) {
    let PairSums {
        sums: out,
        outboxes,
    } = out;
    out.clear();
    out.resize(parts.len(), P::Acc::default());
    let support: Vec<f64> = parts.h.iter().map(|h| K::SUPPORT * h).collect();
    let mut blocks = Vec::new();
    let (mut rest, mut first, mut b0, mut count) = (&mut out[..], 0, 0, 0);
    for (k, &leaf) in tree.leaves.iter().enumerate() {
        count += tree.nodes[leaf as usize].count as usize;
        if count >= PAIR_BLOCK || k + 1 == tree.leaves.len() {
            let (block, tail) = std::mem::take(&mut rest).split_at_mut(count);
            blocks.push((b0, &tree.leaves[first..=k], block));
            (rest, first, b0, count) = (tail, k + 1, b0 + count, 0);
        }
    }
    outboxes.resize_with(blocks.len(), || Outbox {
        slot: Vec::new(),
        acc: Vec::new(),
    });
    blocks
        .into_par_iter()
        .zip(outboxes.par_iter_mut())
        .for_each_init(
            Candidates::<D, P::Packed>::new,
            |cands, ((b0, leaves, block), outbox)| {
                outbox.slot.clear();
                outbox.acc.clear();
                for &leaf in leaves {
                    let node = &tree.nodes[leaf as usize];
                    let radius = node.range().map(|s| support[s]).fold(0.0, f64::max);
                    let wrap = gather_pairs(
                        pass,
                        tree,
                        parts,
                        boundary,
                        &support,
                        (node.lo, node.hi, radius),
                        node.start as usize,
                        true,
                        cands,
                    );
                    for s in node.range() {
                        let (si, b, o) = (support[s], boundary, &mut *outbox);
                        if wrap {
                            pair_sum_both::<P, D, true>(pass, parts, s, si, cands, b, b0, block, o);
                        } else {
                            pair_sum_both::<P, D, false>(
                                pass, parts, s, si, cands, b, b0, block, o,
                            );
                        }
                    }
                }
            },
        );
    for o in outboxes.iter() {
        for (&t, a) in o.slot.iter().zip(&o.acc) {
            out[t as usize].merge(a);
        }
    }
}

/// Gathers a pair pass's candidates for the particles in the box (lo, hi) whose supports reach
/// at most `radius`: every particle, and mirror image, within `radius` of the box or whose own
/// support reaches it, packed by `pass` and moved to the periodic image nearest the box; of
/// the real particles only the slots from `first` on. With `index` the candidates' slots are kept
/// (`NOT_REAL` for mirror images). Returns whether the separations need the minimum-image
/// wrap (`images_are_local`).
#[allow(clippy::too_many_arguments)]
fn gather_pairs<P: PairPass<D>, const D: usize>(
    pass: &P,
    tree: &Tree<D>,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    support: &[f64],
    (lo, hi, radius): (Vector<D>, Vector<D>, f64),
    first: usize,
    index: bool,
    cands: &mut Candidates<D, P::Packed>,
) -> bool {
    cands.clear();
    let reach = radius.max(tree.nodes[0].r_max);
    let centre = (lo + hi) * 0.5;
    let periods = boundary.any_periodic().then(|| boundary.periods());
    let mut near = std::mem::take(&mut cands.near);
    for_each_image(boundary, &lo, &hi, reach, |refl, ilo, ihi| {
        let real = refl.side == [0; D];
        near.clear();
        tree.for_each_near_box_from(
            if real { first } else { 0 },
            &ilo,
            &ihi,
            radius,
            true,
            &parts.pos,
            support,
            boundary,
            |j| near.push(j as u32),
        );
        cands.append(&near, |j| {
            let mut packed = pass.pack(parts, j);
            refl.apply_to(|axis| pass.reflect(&mut packed, axis));
            let xj = unwrap_near(
                &refl.position(&parts.pos[j], boundary),
                &centre,
                periods.as_ref(),
            );
            (xj, support[j], packed)
        });
        if index {
            cands
                .index
                .extend(near.iter().map(|&j| if real { j } else { NOT_REAL }));
        }
    });
    cands.near = near;
    // Whether the nearest images are exact is decided by the supports actually gathered (a
    // leaf far from the few particles with the largest h needs no wrapping), not by `reach`,
    // the bound over the whole tree that the mirror images need before the gather.
    let gathered = cands.support.iter().fold(radius, |a, &b| a.max(b));
    !images_are_local(boundary, &lo, &hi, gathered)
}

/// The sum of a pass's pair terms on particle `s` from the gathered candidates: the pairs
/// with r_ij < max(support_i, support_j). With `REC`, s's record (`record` module) is appended
/// to `list`.
#[inline(always)]
fn pair_sum<P: PairPass<D>, const D: usize, const WRAP: bool, const REC: bool>(
    pass: &P,
    parts: &Particles<D>,
    s: usize,
    ri: f64,
    cands: &mut Candidates<D, P::Packed>,
    boundary: &Boundary<D>,
    list: &mut Vec<u32>,
) -> P::Acc {
    let xi = parts.pos[s];
    let pi = pass.pack(parts, s);
    let mut acc = P::Acc::default();
    cands.distances2::<WRAP>(&xi, boundary);
    let ri2 = ri * ri;
    let head = list.len() + 2;
    if REC {
        list.extend_from_slice(&[s as u32, 0]);
    }
    // The neighbours first, without a branch per candidate (`hits_within`), then the pair
    // terms over them alone, `LANES` at a time.
    let hits = hits_within(&cands.r2, ri2, Some(&cands.support), &mut cands.hits);
    let mut batch = [0usize; LANES];
    let mut n = 0;
    for &j in &cands.hits[..hits] {
        let j = j as usize;
        if REC {
            let k = cands.index[j];
            if k != NOT_REAL && k as usize != s {
                list.push(k);
            }
        }
        if cands.r2[j] > 0.0 {
            batch[n] = j;
            n += 1;
            if n == LANES {
                let (dx, r) = batch_lanes::<P, D, WRAP>(&xi, &batch, cands, boundary);
                pass.pair_lanes(&mut acc, &pi, batch.map(|j| &cands.data[j]), &dx, r, n);
                n = 0;
            }
        }
    }
    if n > 0 {
        // The unused lanes repeat the first neighbour; `pair_lanes` ignores them.
        for slot in n..LANES {
            batch[slot] = batch[0];
        }
        let (dx, r) = batch_lanes::<P, D, WRAP>(&xi, &batch, cands, boundary);
        pass.pair_lanes(&mut acc, &pi, batch.map(|j| &cands.data[j]), &dx, r, n);
    }
    if REC {
        list[head - 1] = (list.len() - head) as u32;
    }
    acc
}

/// `pair_sum` within a block of `pair_loop_both` whose sums `block` start at slot `b0`, with
/// the candidates of s's leaf: the pairs of s with later slots are evaluated for both
/// particles (the other's terms into `block`, or `outbox` beyond it), those with mirror
/// images for s alone, those with earlier slots of the leaf not at all (they already are in
/// s's sum).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pair_sum_both<P: PairPass<D>, const D: usize, const WRAP: bool>(
    pass: &P,
    parts: &Particles<D>,
    s: usize,
    ri: f64,
    cands: &mut Candidates<D, P::Packed>,
    boundary: &Boundary<D>,
    b0: usize,
    block: &mut [P::Acc],
    outbox: &mut Outbox<P::Acc>,
) {
    let xi = parts.pos[s];
    let pi = pass.pack(parts, s);
    cands.distances2::<WRAP>(&xi, boundary);
    let hits = hits_within(&cands.r2, ri * ri, Some(&cands.support), &mut cands.hits);
    let b1 = b0 + block.len();
    let (head, later) = block.split_at_mut(s + 1 - b0);
    let acc = &mut head[s - b0];
    let (mut in_block, mut beyond, mut images) = (
        std::mem::take(&mut cands.in_block),
        std::mem::take(&mut cands.beyond),
        std::mem::take(&mut cands.images),
    );
    in_block.clear();
    beyond.clear();
    images.clear();
    for &j in &cands.hits[..hits] {
        let t = cands.index[j as usize];
        if cands.r2[j as usize] == 0.0 || (t as usize) <= s {
            continue;
        }
        if t == NOT_REAL {
            images.push(j);
        } else if (t as usize) < b1 {
            in_block.push([j, (t as usize - s - 1) as u32]);
        } else {
            beyond.push([j, outbox.acc.len() as u32]);
            outbox.slot.push(t);
            outbox.acc.push(P::Acc::default());
        }
    }
    pair_batches_both::<P, D, WRAP>(pass, acc, later, &pi, &xi, &in_block, cands, boundary);
    pair_batches_both::<P, D, WRAP>(
        pass,
        acc,
        &mut outbox.acc,
        &pi,
        &xi,
        &beyond,
        cands,
        boundary,
    );
    pair_batches::<P, D, WRAP>(pass, acc, &pi, &xi, &images, cands, boundary);
    (cands.in_block, cands.beyond, cands.images) = (in_block, beyond, images);
}

/// The pass's pair terms on particle i (`pi` at `xi`) from the candidates `list`, `LANES` at a
/// time (not inlined: one copy of the pair terms serves every caller).
#[inline(never)]
fn pair_batches<P: PairPass<D>, const D: usize, const WRAP: bool>(
    pass: &P,
    acc: &mut P::Acc,
    pi: &P::Packed,
    xi: &Vector<D>,
    list: &[u32],
    cands: &Candidates<D, P::Packed>,
    boundary: &Boundary<D>,
) {
    for chunk in list.chunks(LANES) {
        // The unused lanes of a last, partial batch repeat its first neighbour; the pass
        // ignores them.
        let batch: [usize; LANES] =
            std::array::from_fn(|l| chunk.get(l).copied().unwrap_or(chunk[0]) as usize);
        let (dx, r) = batch_lanes::<P, D, WRAP>(xi, &batch, cands, boundary);
        let pj = batch.map(|j| &cands.data[j]);
        pass.pair_lanes(acc, pi, pj, &dx, r, chunk.len());
    }
}

/// The pass's pair terms on both particles of the pairs of i (`pi` at `xi`) with the
/// candidates `list`, (candidate, index in `accs` of its sums), `LANES` at a time.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn pair_batches_both<P: PairPass<D>, const D: usize, const WRAP: bool>(
    pass: &P,
    acc: &mut P::Acc,
    accs: &mut [P::Acc],
    pi: &P::Packed,
    xi: &Vector<D>,
    list: &[[u32; 2]],
    cands: &Candidates<D, P::Packed>,
    boundary: &Boundary<D>,
) {
    for chunk in list.chunks(LANES) {
        let entry = |l: usize| chunk.get(l).copied().unwrap_or(chunk[0]);
        let batch: [usize; LANES] = std::array::from_fn(|l| entry(l)[0] as usize);
        let at: [usize; LANES] = std::array::from_fn(|l| entry(l)[1] as usize);
        let (dx, r) = batch_lanes::<P, D, WRAP>(xi, &batch, cands, boundary);
        let pj = batch.map(|j| &cands.data[j]);
        pass.pair_lanes_both(acc, accs, &at, pi, pj, &dx, r, chunk.len());
    }
}

/// The separations x_i - x_j and distances of the candidates `batch`, in lanes.
#[inline(always)]
fn batch_lanes<P: PairPass<D>, const D: usize, const WRAP: bool>(
    xi: &Vector<D>,
    batch: &[usize; LANES],
    cands: &Candidates<D, P::Packed>,
    boundary: &Boundary<D>,
) -> ([Lanes; D], Lanes) {
    let dx: [Lanes; D] = if WRAP {
        let d: [Vector<D>; LANES] =
            std::array::from_fn(|l| boundary.separation(xi, &cands.position(batch[l])));
        std::array::from_fn(|k| Lanes::from_fn(|l| d[l][k]))
    } else {
        std::array::from_fn(|k| Lanes::from_fn(|l| xi[k] - cands.x[k][batch[l]]))
    };
    (dx, Lanes::from_fn(|l| cands.r2[batch[l]]).sqrt())
}

/// A pair pass that sums nothing, for `neighbour_lists`.
struct ListsOnly;

impl<const D: usize> PairPass<D> for ListsOnly {
    type Packed = ();
    type Acc = ();
    #[inline(always)]
    fn pack(&self, _: &Particles<D>, _: usize) {}
    #[inline(always)]
    fn reflect(&self, _: &mut (), _: usize) {}
    #[inline(always)]
    fn pair(&self, _: &mut (), _: &(), _: &(), _: Vector<D>, _: f64) {}
}

/// Records in `lists` (already `start`ed) the neighbours of every particle marked in `mask`,
/// the pairs with r_ij < max(support_i, support_j), supports `Kernel::SUPPORT` h of `kernel`:
/// the same lists, bit for bit, that `force_loop` records with the same mask, tree and
/// particles.
pub fn neighbour_lists<const D: usize>(
    kernel: KernelKind,
    tree: &Tree<D>,
    parts: &Particles<D>,
    boundary: &Boundary<D>,
    mask: &[bool],
    lists: &NeighbourLists,
) {
    let mut out = PairSums::<()>::default();
    crate::with_kernel!(kernel, K => pair_loop::<K, _, D>(
        &ListsOnly,
        tree,
        parts,
        boundary,
        Some(mask),
        Some(lists),
        &mut out,
    ));
}

/// The box the neighbours of a leaf are gathered around: the leaf's own bounding box, or with
/// an `active` mask the bounding box of its active particles only (a leaf with one active
/// particle then gathers one particle's neighbourhood, not the whole leaf's).
fn active_box<const D: usize>(
    node: &crate::tree::Node<D>,
    pos: &[Vector<D>],
    active: Option<&[bool]>,
) -> (Vector<D>, Vector<D>) {
    let Some(mask) = active else {
        return (node.lo, node.hi);
    };
    let mut lo = Vector::splat(f64::INFINITY);
    let mut hi = Vector::splat(f64::NEG_INFINITY);
    for s in node.range().filter(|&s| mask[s]) {
        lo = lo.min(&pos[s]);
        hi = hi.max(&pos[s]);
    }
    (lo, hi)
}

/// The image of `x` nearest to `centre` on periodic axes (x itself in a box without any).
#[inline(always)]
fn unwrap_near<const D: usize>(
    x: &Vector<D>,
    centre: &Vector<D>,
    p: Option<&Periods<D>>,
) -> Vector<D> {
    match p {
        Some(p) => p.nearest_image(x, centre),
        None => *x,
    }
}

/// Whether candidates unwrapped to the images nearest a cell's centre give every exact
/// minimum-image separation from the cell's particles within `reach`: true when on each
/// periodic axis half the cell's extent plus `reach` is below half the box length.
fn images_are_local<const D: usize>(
    b: &Boundary<D>,
    lo: &Vector<D>,
    hi: &Vector<D>,
    reach: f64,
) -> bool {
    (0..D).all(|k| !b.is_periodic(k) || 0.5 * (hi[k] - lo[k]) + reach < 0.5 * (b.hi[k] - b.lo[k]))
}

#[inline(always)]
fn separation<const D: usize, const WRAP: bool>(
    b: &Boundary<D>,
    xi: &Vector<D>,
    xj: &Vector<D>,
) -> Vector<D> {
    if WRAP {
        b.separation(xi, xj)
    } else {
        *xi - *xj
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::BoundaryKind;
    use crate::kernel::M4;
    use crate::math::random::Random;
    use crate::tree::{TreeKind, build};

    /// The recorded neighbour lists against the O(N^2) definition: random particles in a box
    /// periodic on one axis, mirror-walled on another (whose images must not be listed) and
    /// open on the third, supports from 0.02 to 0.2 of the box and a random half of the
    /// particles marked, on each kind of tree.
    #[test]
    fn recorded_lists_match_all_pairs() {
        let boundary = Boundary::<3> {
            lo: Vector::zero(),
            hi: Vector::splat(1.0),
            kind: [
                BoundaryKind::Periodic,
                BoundaryKind::Mirror,
                BoundaryKind::Open,
            ],
        };
        for kind in TreeKind::ALL {
            let mut rng = Random::new(7);
            let n = 1500;
            let raw: Vec<Vector<3>> = (0..n)
                .map(|_| Vector::from_slice(&[rng.uniform(), rng.uniform(), rng.uniform()]))
                .collect();
            let (mut tree, perm) = build(kind, &raw, 16);
            let mut parts = Particles::<3>::with_capacity(n);
            for (k, &p) in perm.iter().enumerate() {
                let h = rng.uniform_in(0.01, 0.1);
                parts.push(k as u64, 1.0, raw[p], Vector::zero(), 1.0, h);
            }
            let support: Vec<f64> = parts.h.iter().map(|h| 2.0 * h).collect();
            let mask: Vec<bool> = (0..n).map(|_| rng.next_u64() % 2 == 0).collect();
            tree.restock(&parts.pos, &support);
            let mut lists = NeighbourLists::default();
            lists.start((1, n));
            neighbour_lists::<3>(KernelKind::M4, &tree, &parts, &boundary, &mask, &lists);
            let mut got: Vec<Option<Vec<u32>>> = vec![None; n];
            let mut pairs = 0;
            assert!(
                !lists.for_each((2, n), |_, _| ()),
                "a stale stamp is refused"
            );
            assert!(lists.for_each((1, n), |i, nb| {
                assert!(got[i].is_none(), "{kind:?}: particle {i} recorded twice");
                let mut nb = nb.to_vec();
                nb.sort_unstable();
                pairs += nb.len();
                got[i] = Some(nb);
            }));
            for i in 0..n {
                let want = mask[i].then(|| {
                    (0..n)
                        .filter(|&j| {
                            let r2 = boundary.separation(&parts.pos[i], &parts.pos[j]).norm2();
                            let reach = support[i].max(support[j]);
                            j != i && r2 < reach * reach
                        })
                        .map(|j| j as u32)
                        .collect::<Vec<_>>()
                });
                assert_eq!(got[i], want, "{kind:?}: particle {i}");
            }
            assert!(pairs > 10 * n / 2, "{kind:?}: {pairs} pairs");
        }
    }

    /// Sums of a pair term that is not symmetric in i and j.
    #[derive(Clone, Copy, Debug, Default)]
    struct Moments {
        pairs: u32,
        sum: f64,
        first: Vector<3>,
        max: f64,
    }

    impl Accumulator for Moments {
        fn merge(&mut self, o: &Self) {
            self.pairs += o.pairs;
            self.sum += o.sum;
            self.first += o.first;
            self.max = self.max.max(o.max);
        }
    }

    /// Packs (q, v_x) of a particle; a mirror image reverses v_x on the x axis.
    struct MomentPass;

    impl PairPass<3> for MomentPass {
        type Packed = [f64; 2];
        type Acc = Moments;
        fn pack(&self, parts: &Particles<3>, j: usize) -> [f64; 2] {
            [parts.u[j], parts.vel[j][0]]
        }
        fn reflect(&self, packed: &mut [f64; 2], axis: usize) {
            if axis == 0 {
                packed[1] = -packed[1];
            }
        }
        fn pair(&self, acc: &mut Moments, pi: &[f64; 2], pj: &[f64; 2], dx: Vector<3>, r: f64) {
            acc.pairs += 1;
            acc.sum += pj[0] * r * r * (2.0 + pj[1]) + pi[0];
            acc.first += dx * (pj[0] - 0.3 * pi[1]);
            acc.max = acc.max.max(pi[0] + pj[0] * r);
        }
    }

    /// Each pair evaluated once for both particles (`pair_loop_both`, with several blocks and
    /// pairs across them) against every particle's own sum over its neighbours (the loop that
    /// `active` selects): the same pairs, and sums equal to round-off, in a box periodic on
    /// one axis, mirror-walled on another and open on the third, on each kind of tree. The
    /// sums of the loop evaluating each pair once are reused from one tree kind to the next,
    /// with fewer particles and so fewer blocks each time: what one call leaves in them must
    /// not reach the next.
    #[test]
    fn pairs_evaluated_once_give_each_particles_own_sums() {
        let boundary = Boundary::<3> {
            lo: Vector::zero(),
            hi: Vector::splat(1.0),
            kind: [
                BoundaryKind::Mirror,
                BoundaryKind::Periodic,
                BoundaryKind::Open,
            ],
        };
        let mut once = PairSums::default();
        for (round, kind) in TreeKind::ALL.into_iter().enumerate() {
            let mut rng = Random::new(3);
            let n = (4 - round) * PAIR_BLOCK;
            let raw: Vec<Vector<3>> = (0..n)
                .map(|_| Vector::from_slice(&[rng.uniform(), rng.uniform(), rng.uniform()]))
                .collect();
            let (mut tree, perm) = build(kind, &raw, 16);
            let mut parts = Particles::<3>::with_capacity(n);
            for (k, &p) in perm.iter().enumerate() {
                let h = rng.uniform_in(0.02, 0.05);
                let v = Vector::from_slice(&[rng.uniform_in(-1.0, 1.0), 0.0, 0.0]);
                parts.push(k as u64, 1.0, raw[p], v, rng.uniform_in(0.5, 2.0), h);
            }
            let support: Vec<f64> = parts.h.iter().map(|h| 2.0 * h).collect();
            tree.restock(&parts.pos, &support);
            let all = vec![true; n];
            let mut own = PairSums::default();
            pair_loop::<M4, _, 3>(&MomentPass, &tree, &parts, &boundary, None, None, &mut once);
            let active = Some(&all[..]);
            pair_loop::<M4, _, 3>(
                &MomentPass,
                &tree,
                &parts,
                &boundary,
                active,
                None,
                &mut own,
            );
            let mut pairs = 0;
            for (i, (a, b)) in once.iter().zip(own.iter()).enumerate() {
                assert_eq!(a.pairs, b.pairs, "{kind:?}: particle {i}");
                assert!((a.sum - b.sum).abs() <= 1e-12 * b.sum, "{kind:?}: {i}");
                assert!(
                    (a.first - b.first).norm() <= 1e-12 * (1.0 + b.first.norm()),
                    "{i}"
                );
                assert!((a.max - b.max).abs() <= 1e-12 * b.max, "{kind:?}: {i}");
                pairs += b.pairs;
            }
            assert!(pairs as usize > 10 * n, "{kind:?}: {pairs} pairs");
        }
    }
}
