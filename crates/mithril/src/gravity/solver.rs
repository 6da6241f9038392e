//! The gravity solver: cell moments on the shared tree, the group tree walk, and direct
//! summation, generic over the pair law (kernel-softened gas or Plummer-softened bodies).
//!
//! Walk (Barnes & Hut 1986, with groups as in Barnes 1990, made hierarchical): the tree's own
//! nodes are the targets; a cell accepted for a node's bounding box serves every leaf below it,
//! and each leaf ends with lists valid for all its particles: cells accepted by the opening
//! criterion and the particles of opened leaves. Each particle then sums the lists in
//! contiguous loops (see `walk_order`).

use rayon::prelude::*;

use super::Params;
use super::ewald::Ewald;
use super::ewald_grid::EwaldGrid;
use super::green::Green;
use super::local::{Coefficients, LocalPlan, N_COMP, Weights};
use super::mac::Criterion;
use super::multipole::{Moments, Order, field};
use super::softening::KernelGravity;
use crate::boundary::Boundary;
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::parallel::COSTLY_ITEMS;
use crate::particles::Particles;
use crate::tree::{NONE, Tree, box_box_distance2, point_box_distance2};

/// How two particles attract: the softened pair force and potential.
pub trait PairLaw: Sync + Send {
    /// Squared Plummer softening applied to accepted cells (0 for compact kernel softening,
    /// whose cells are only accepted beyond every kernel support).
    fn cell_eps2(&self) -> f64;
    /// The support radius within which a particle's softening differs from Newtonian
    /// (cells overlapping it are opened).
    fn reach(&self, h: f64) -> f64;
    /// For a pair at separation r^2 = `r2` returns (f, phi) such that the acceleration of i is
    /// -G m_j f dx and its potential G m_j phi; `zi`, `zj` are the zeta/Omega corrections.
    fn pair(&self, r2: f64, hi: f64, hj: f64, zi: f64, zj: f64) -> (f64, f64);

    /// Sum over the direct (particle-particle) list of a group at particle `si`: (a, phi)
    /// per unit G. Laws with a branch-free pair may override this with a lane-vectorised loop.
    #[inline(always)]
    fn sum_direct<const WRAP: bool, const D: usize>(
        &self,
        si: &Source,
        list: &DirectList,
        b: &Boundary<D>,
    ) -> (Vector<3>, f64)
    where
        Self: Sized,
    {
        sum_direct_scalar::<Self, WRAP, D>(self, si, list, 0..list.len(), b)
    }
}

/// The totals of per-lane partial sums of an acceleration and a potential, lane 0 first.
#[inline(always)]
fn lane_totals(
    ax: &[f64; LANES],
    ay: &[f64; LANES],
    az: &[f64; LANES],
    pt: &[f64; LANES],
) -> (Vector<3>, f64) {
    let mut acc = Vector::<3>::zero();
    let mut pot = 0.0;
    for l in 0..LANES {
        acc += Vector([ax[l], ay[l], az[l]]);
        pot += pt[l];
    }
    (acc, pot)
}

/// The plain per-pair direct sum, for any law.
#[inline(always)]
fn sum_direct_scalar<L: PairLaw, const WRAP: bool, const D: usize>(
    law: &L,
    si: &Source,
    list: &DirectList,
    range: std::ops::Range<usize>,
    b: &Boundary<D>,
) -> (Vector<3>, f64) {
    let (mut acc, mut pot) = (Vector::<3>::zero(), 0.0);
    for j in range {
        let sj = list.source(j);
        let mut dx = si.pos - sj.pos;
        if WRAP {
            dx = min_image(dx, b);
        }
        let (f, phi) = law.pair(dx.norm2(), si.h, sj.h, si.zeta, sj.zeta);
        acc -= dx * (sj.mass * f);
        pot += sj.mass * phi;
    }
    (acc, pot)
}

/// Kernel softening with the grad-h correction (Price & Monaghan 2007, eq. 30):
///   a_i = -G sum_j m_j [phi'(h_i) + phi'(h_j)]/2 r_hat
///         - G/2 sum_j m_j [zeta_i/Omega_i grad W(h_i) + zeta_j/Omega_j grad W(h_j)].
pub struct KernelLaw<K: Kernel> {
    pub table: KernelGravity,
    _k: std::marker::PhantomData<K>,
}

impl<K: Kernel> KernelLaw<K> {
    pub fn new() -> Self {
        Self {
            table: KernelGravity::new::<K>(),
            _k: std::marker::PhantomData,
        }
    }
}

impl<K: Kernel> Default for KernelLaw<K> {
    fn default() -> Self {
        Self::new()
    }
}

impl<K: Kernel> PairLaw for KernelLaw<K> {
    fn cell_eps2(&self) -> f64 {
        0.0
    }

    fn reach(&self, h: f64) -> f64 {
        K::SUPPORT * h
    }

    #[inline(always)]
    fn pair(&self, r2: f64, hi: f64, hj: f64, zi: f64, zj: f64) -> (f64, f64) {
        let r = r2.sqrt();
        let (hi_inv, hj_inv) = (1.0 / hi, 1.0 / hj);
        let si = self.table.at(r * hi_inv);
        let sj = self.table.at(r * hj_inv);
        let mut f = 0.5 * (si.force * hi_inv.powi(3) + sj.force * hj_inv.powi(3));
        let phi = -0.5 * (si.potential * hi_inv + sj.potential * hj_inv);
        if r > 0.0 && r < K::SUPPORT * hi.max(hj) {
            // -G/2 m_j [z_i dW/dr(h_i) + z_j dW/dr(h_j)] dx / r, folded into f.
            let g = 0.5 * (zi * K::dw_dr::<3>(r, hi) + zj * K::dw_dr::<3>(r, hj));
            f += g / r;
        }
        (f, phi)
    }

    /// Pairs beyond both kernel supports (r >= SUPPORT max(h_i, h_j)) are Newtonian, and in a
    /// leaf's direct list they are most pairs (the list holds whole leaves near the target,
    /// farther than a kernel support from most of its particles): they are summed in SIMD
    /// lanes with 1/r^3, the rest (and the remainder of the lanes) by `pair` in a second pass.
    #[inline(always)]
    fn sum_direct<const WRAP: bool, const D: usize>(
        &self,
        si: &Source,
        list: &DirectList,
        b: &Boundary<D>,
    ) -> (Vector<3>, f64) {
        let n = list.len();
        if WRAP {
            return sum_direct_scalar::<Self, true, D>(self, si, list, 0..n, b);
        }
        let reach_i = K::SUPPORT * si.h;
        let mut ax = [0.0; LANES];
        let mut ay = [0.0; LANES];
        let mut az = [0.0; LANES];
        let mut pt = [0.0; LANES];
        let full = n / LANES * LANES;
        let mut j0 = 0;
        while j0 < full {
            let xs = &list.x[0][j0..j0 + LANES];
            let ys = &list.x[1][j0..j0 + LANES];
            let zs = &list.x[2][j0..j0 + LANES];
            let ms = &list.mass[j0..j0 + LANES];
            let hs = &list.h[j0..j0 + LANES];
            j0 += LANES;
            for l in 0..LANES {
                let (dx, dy, dz) = (si.pos[0] - xs[l], si.pos[1] - ys[l], si.pos[2] - zs[l]);
                let r2 = dx * dx + dy * dy + dz * dz;
                let reach = reach_i.max(K::SUPPORT * hs[l]);
                let far = r2 >= reach * reach;
                // Near pairs (and i itself) take no part here; 1 stands in for their r^2.
                let m = if far { ms[l] } else { 0.0 };
                let inv = 1.0 / (if far { r2 } else { 1.0 }).sqrt();
                let f = -m * inv * inv * inv;
                ax[l] += f * dx;
                ay[l] += f * dy;
                az[l] += f * dz;
                pt[l] += -m * inv;
            }
        }
        let (mut acc, mut pot) = lane_totals(&ax, &ay, &az, &pt);
        for j in 0..n {
            let sj = list.source(j);
            let dx = si.pos - sj.pos;
            let r2 = dx.norm2();
            let reach = reach_i.max(K::SUPPORT * sj.h);
            if j < full && r2 >= reach * reach {
                continue;
            }
            let (f, phi) = self.pair(r2, si.h, sj.h, si.zeta, sj.zeta);
            acc -= dx * (sj.mass * f);
            pot += sj.mass * phi;
        }
        (acc, pot)
    }
}

/// Plummer softening: phi = -G m / sqrt(r^2 + eps^2) (Plummer 1911; Aarseth 1963).
pub struct PlummerLaw {
    pub eps2: f64,
}

impl PairLaw for PlummerLaw {
    fn cell_eps2(&self) -> f64 {
        self.eps2
    }

    fn reach(&self, _h: f64) -> f64 {
        0.0
    }

    #[inline(always)]
    fn pair(&self, r2: f64, _hi: f64, _hj: f64, _zi: f64, _zj: f64) -> (f64, f64) {
        // A particle does not attract itself (r = 0 only for i = j or exact coincidence).
        let s2 = r2 + self.eps2;
        if r2 > 0.0 {
            let inv = 1.0 / s2.sqrt();
            (inv * inv * inv, -inv)
        } else {
            (0.0, 0.0)
        }
    }

    #[inline(always)]
    fn sum_direct<const WRAP: bool, const D: usize>(
        &self,
        si: &Source,
        list: &DirectList,
        b: &Boundary<D>,
    ) -> (Vector<3>, f64) {
        let n = list.len();
        if WRAP {
            return sum_direct_scalar::<Self, true, D>(self, si, list, 0..n, b);
        }
        let mut ax = [0.0; LANES];
        let mut ay = [0.0; LANES];
        let mut az = [0.0; LANES];
        let mut pt = [0.0; LANES];
        let full = n / LANES * LANES;
        let mut j0 = 0;
        while j0 < full {
            // Fixed-length slices: no bounds checks in the lane loop, so it vectorises.
            let xs = &list.x[0][j0..j0 + LANES];
            let ys = &list.x[1][j0..j0 + LANES];
            let zs = &list.x[2][j0..j0 + LANES];
            let ms = &list.mass[j0..j0 + LANES];
            j0 += LANES;
            for l in 0..LANES {
                let (dx, dy, dz) = (si.pos[0] - xs[l], si.pos[1] - ys[l], si.pos[2] - zs[l]);
                let r2 = dx * dx + dy * dy + dz * dz;
                let inv = 1.0 / (r2 + self.eps2).sqrt();
                // Self (r = 0) contributes nothing.
                let m = if r2 > 0.0 { ms[l] } else { 0.0 };
                // Written as sums of negated terms (the same numbers): the compiler vectorises
                // `x += -y` across the lanes here, but not `x -= y`.
                let f = -m * inv * inv * inv;
                ax[l] += f * dx;
                ay[l] += f * dy;
                az[l] += f * dz;
                pt[l] += -m * inv;
            }
        }
        let (acc, pot) = lane_totals(&ax, &ay, &az, &pt);
        let (ar, pr) = sum_direct_scalar::<Self, false, D>(self, si, list, full..n, b);
        (acc + ar, pot + pr)
    }
}

/// A particle as a source of gravity.
#[derive(Clone, Copy, Debug, Default)]
pub struct Source {
    pos: Vector<3>,
    mass: f64,
    h: f64,
    zeta: f64,
}

/// The direct (particle-particle) list of a leaf, structure of arrays so that pair laws can
/// sum it in SIMD lanes. Positions are the images the target sees (in a periodic box).
#[derive(Default)]
pub struct DirectList {
    x: [Vec<f64>; 3],
    mass: Vec<f64>,
    h: Vec<f64>,
    zeta: Vec<f64>,
}

impl DirectList {
    fn clear(&mut self) {
        self.x.iter_mut().for_each(Vec::clear);
        self.mass.clear();
        self.h.clear();
        self.zeta.clear();
    }

    pub fn len(&self) -> usize {
        self.mass.len()
    }

    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// Appends source `s`, taken at position `pos`.
    #[inline(always)]
    fn push(&mut self, pos: Vector<3>, s: &Source) {
        for k in 0..3 {
            self.x[k].push(pos[k]);
        }
        self.mass.push(s.mass);
        self.h.push(s.h);
        self.zeta.push(s.zeta);
    }

    /// `from` with each position moved to its image nearest `g`.
    fn image_about<const D: usize>(&mut self, from: &DirectList, g: &Vector<3>, b: &Boundary<D>) {
        self.clear();
        for j in 0..from.len() {
            let s = from.source(j);
            self.push(*g - min_image(*g - s.pos, b), &s);
        }
    }

    /// Entry `j` as a source.
    #[inline(always)]
    fn source(&self, j: usize) -> Source {
        Source {
            pos: Vector([self.x[0][j], self.x[1][j], self.x[2][j]]),
            mass: self.mass[j],
            h: self.h[j],
            zeta: self.zeta[j],
        }
    }
}

/// Work done by one evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Cell (multipole) interactions summed over particles.
    pub cell_interactions: u64,
    /// Particle-particle interactions summed over particles.
    pub particle_interactions: u64,
    /// Wall time of the cell moments, the walk with its sums, and the Ewald correction.
    pub seconds_moments: f64,
    pub seconds_walk: f64,
    pub seconds_ewald: f64,
    /// Target particles whose Ewald correction came from the Ewald grid's local expansions
    /// (every active particle in a periodic cube under the tree walks).
    pub ewald_expanded: u64,
    /// Cell-cell interactions of the `fmm` walk: one per target node and cell, each added to
    /// the node's local expansion.
    pub local_interactions: u64,
}

impl Stats {
    pub fn per_particle(&self, n: usize) -> f64 {
        (self.cell_interactions + self.particle_interactions) as f64 / n.max(1) as f64
    }
}

/// Gravity for one particle set: settings, the pair law and the per-node moments.
pub struct Gravity<L: PairLaw> {
    pub params: Params,
    pub law: L,
    moments: Vec<Moments>,
    /// What the walk reads of each node, packed in tree order (see `WalkCell`).
    cells: Vec<WalkCell>,
    sources: Vec<Source>,
    /// Ewald correction table (the `direct` method's per-pair sums) and grid (the tree walks'
    /// expansions, `ewald_grid.rs`), built on the first evaluation in a periodic cube.
    ewald: Option<Ewald>,
    ewald_grid: Option<EwaldGrid>,
    /// The `fmm` walk's expansions, and each node's source weights for them.
    fmm: Option<Fmm>,
    weights: Vec<Weights>,
    /// Per node, in a periodic cube under the tree walks: the box spanned by the Ewald grid
    /// centres of the cells its members lie in (`EwaldGrid::centre_of`); empty otherwise. Every
    /// particle takes each source at its image nearest its own grid centre, in the walk and in
    /// the correction alike (see `ewald_grid.rs`).
    anchor_boxes: Vec<(Vector<3>, Vector<3>)>,
}

/// What the cell-cell interactions of the `fmm` walk need: the local expansion's plan, the
/// Green's function derivatives and the squared opening angle of the cell-cell criterion.
struct Fmm {
    plan: LocalPlan,
    green: Green,
    theta2: f64,
}

impl Fmm {
    /// The local expansion of order K = the multipole's error power plus one (3, 4, 5 for
    /// monopole, quadrupole, octupole). With K = the error power alone the target offset's
    /// truncation, whose ratio (b_t / d) is as large as the sources', dominated the force error
    /// (Plummer N = 1e4, quadrupole, theta = 0.3: worst relative error 1.5e-3 against 2.7e-4).
    fn new(params: &Params) -> Self {
        let k = params.multipole.error_power() + FMM_EXTRA_ORDER;
        Self {
            plan: LocalPlan::new(k, params.multipole),
            green: Green::new(k),
            theta2: params.theta * params.theta,
        }
    }
}

/// Orders of the `fmm` local expansion beyond the multipole's error power.
const FMM_EXTRA_ORDER: usize = 1;

/// Cells per side of the Ewald grid (`ewald_grid.rs`).
const EWALD_CELLS: usize = super::ewald_grid::DEFAULT_CELLS;

fn pad<const D: usize>(v: &Vector<D>) -> Vector<3> {
    Vector(v.to_3d())
}

impl<L: PairLaw> Gravity<L> {
    pub fn new(params: Params, law: L) -> Self {
        Self {
            params,
            law,
            moments: Vec::new(),
            cells: Vec::new(),
            sources: Vec::new(),
            ewald: None,
            ewald_grid: None,
            fmm: None,
            weights: Vec::new(),
            anchor_boxes: Vec::new(),
        }
    }

    /// Cell moments bottom-up over the tree (children before parents in reverse DFS order),
    /// and the packed walk cells.
    fn build_moments<const D: usize>(&mut self, tree: &Tree<D>) {
        let n = tree.nodes.len();
        self.moments.clear();
        self.moments.resize(n, Moments::default());
        let mut children: Vec<Moments> = Vec::with_capacity(8);
        for k in (0..n).rev() {
            let node = &tree.nodes[k];
            self.moments[k] = if node.is_leaf() {
                let src = &self.sources[node.range()];
                Moments::of_points(src.iter().map(|s| (s.pos, s.mass)))
            } else {
                children.clear();
                let mut c = node.first_child;
                while c != node.next && c != NONE {
                    children.push(self.moments[c as usize]);
                    c = tree.nodes[c as usize].next;
                }
                Moments::combine(&children)
            };
        }
        let n_err = self.params.multipole.error_power();
        self.cells.clear();
        self.cells.extend(
            tree.nodes
                .iter()
                .zip(&self.moments)
                .map(|(node, mo)| WalkCell::new(node, mo, n_err)),
        );
        self.weights.clear();
        if self.fmm.is_some() {
            let order = self.params.multipole;
            self.weights
                .extend(self.moments.iter().map(|mo| LocalPlan::weights(mo, order)));
        }
    }

    fn load_sources<const D: usize>(&mut self, parts: &Particles<D>) {
        self.sources.clear();
        self.sources.extend((0..parts.len()).map(|i| Source {
            pos: pad(&parts.pos[i]),
            mass: parts.mass[i],
            h: parts.h[i],
            zeta: parts.gravity.zeta[i],
        }));
    }

    /// Adds the gravitational acceleration to `parts.acc` and sets `parts.gravity.potential` and
    /// `parts.gravity.gravity_accel`. The tree must be built over the current slot order with its
    /// `r_max` set from the kernel supports (or zero for collisionless particles).
    pub fn compute<const D: usize>(
        &mut self,
        tree: &Tree<D>,
        parts: &mut Particles<D>,
        boundary: &Boundary<D>,
    ) -> Stats {
        self.compute_active(tree, parts, boundary, None)
    }

    /// As `compute`, for the slots marked in `active` only (block timesteps): every particle is
    /// a source at its current (drifted) position, but the walk visits only groups holding an
    /// active particle and only active particles' accelerations and potentials change.
    pub fn compute_active<const D: usize>(
        &mut self,
        tree: &Tree<D>,
        parts: &mut Particles<D>,
        boundary: &Boundary<D>,
        active: Option<&[bool]>,
    ) -> Stats {
        self.load_sources(parts);
        let n = parts.len();
        let mut out = vec![(Vector::<3>::zero(), 0.0); n];
        let periodic = periodic_cube(boundary);
        if let Some(l) = periodic {
            if self.params.method == super::Method::Direct {
                if self.ewald.as_ref().is_none_or(|e| e.box_len() != l) {
                    self.ewald = Some(Ewald::new(l, 1));
                }
            } else {
                let lo = pad(&boundary.lo);
                if self
                    .ewald_grid
                    .as_ref()
                    .is_none_or(|g| !g.fits(&lo, l, EWALD_CELLS))
                {
                    self.ewald_grid = Some(EwaldGrid::new(lo, l, EWALD_CELLS));
                }
            }
        }
        let stats = match self.params.method {
            super::Method::Direct => self.direct(boundary, active, &mut out),
            super::Method::Tree | super::Method::Fmm => {
                if self.params.method == super::Method::Fmm {
                    self.fmm.get_or_insert_with(|| Fmm::new(&self.params));
                }
                let t0 = std::time::Instant::now();
                self.build_moments(tree);
                let t1 = std::time::Instant::now();
                self.anchor_boxes.clear();
                if let Some(grid) = self.ewald_grid.as_ref().filter(|_| periodic.is_some()) {
                    self.anchor_boxes.extend(tree.nodes.iter().map(|node| {
                        (
                            grid.centre_of(&pad(&node.lo)),
                            grid.centre_of(&pad(&node.hi)),
                        )
                    }));
                }
                let mut stats = self.walk(tree, parts, boundary, active, &mut out);
                let t2 = std::time::Instant::now();
                if periodic.is_some() {
                    stats.ewald_expanded = self.ewald_correction(active, &mut out);
                }
                stats.seconds_moments = (t1 - t0).as_secs_f64();
                stats.seconds_walk = (t2 - t1).as_secs_f64();
                stats.seconds_ewald = t2.elapsed().as_secs_f64();
                stats
            }
        };
        let g = self.params.g();
        for (i, (a, phi)) in out.iter().enumerate() {
            if active.is_some_and(|m| !m[i]) {
                continue;
            }
            let a = *a * g;
            parts.gravity.gravity_accel[i] = a.norm();
            for k in 0..D {
                parts.acc[i][k] += a[k];
            }
            parts.gravity.potential[i] = g * phi;
        }
        stats
    }

    /// Direct-summation accelerations (G included) at the given slots, from all particles with
    /// the same softening: the reference for checking the tree on a sample of a large N.
    pub fn direct_at<const D: usize>(
        &mut self,
        parts: &Particles<D>,
        slots: &[usize],
    ) -> Vec<Vector<3>> {
        self.load_sources(parts);
        let src = &self.sources;
        slots
            .par_iter()
            .with_min_len(COSTLY_ITEMS)
            .map(|&i| {
                let si = src[i];
                let mut acc = Vector::<3>::zero();
                for sj in src.iter() {
                    let dx = si.pos - sj.pos;
                    let (f, _) = self.law.pair(dx.norm2(), si.h, sj.h, si.zeta, sj.zeta);
                    acc -= dx * (sj.mass * f);
                }
                acc * self.params.g()
            })
            .collect()
    }

    /// O(N^2) summation over every pair with the same softening: the reference. In a
    /// periodic cube each pair takes its minimum image plus the exact Ewald correction.
    fn direct<const D: usize>(
        &self,
        b: &Boundary<D>,
        active: Option<&[bool]>,
        out: &mut [(Vector<3>, f64)],
    ) -> Stats {
        let src = &self.sources;
        let ewald = self.ewald.as_ref();
        out.par_iter_mut()
            .with_min_len(COSTLY_ITEMS)
            .enumerate()
            .for_each(|(i, o)| {
                if active.is_some_and(|m| !m[i]) {
                    return;
                }
                let si = src[i];
                let (mut acc, mut pot) = (Vector::<3>::zero(), 0.0);
                for sj in src.iter() {
                    let mut dx = si.pos - sj.pos;
                    if let Some(e) = ewald {
                        dx = e.wrap(min_image(dx, b));
                        let t = e.eval(dx);
                        acc -= Vector(t.d1) * sj.mass;
                        pot += sj.mass * t.phi;
                    }
                    let (f, phi) = self.law.pair(dx.norm2(), si.h, sj.h, si.zeta, sj.zeta);
                    acc -= dx * (sj.mass * f);
                    pot += sj.mass * phi;
                }
                *o = (acc, pot);
            });
        let n = src.len() as u64;
        let targets = active.map_or(n, |m| m.iter().filter(|&&a| a).count() as u64);
        Stats {
            cell_interactions: 0,
            particle_interactions: targets * n,
            ..Default::default()
        }
    }

    /// Adds the periodic (Ewald) correction to every active particle: the local expansion of
    /// its grid cell (`ewald_grid.rs`, Hernquist, Bouchet & Suto 1991 for chi), all cells'
    /// expansions at once by FFT, so O(N + M^3 log M). The walk has taken each source at its
    /// image nearest the particle's grid centre, as the expansion does. Returns the number of
    /// particles served.
    fn ewald_correction(&mut self, active: Option<&[bool]>, out: &mut [(Vector<3>, f64)]) -> u64 {
        let sources = &self.sources;
        let Some(grid) = self.ewald_grid.as_mut() else {
            return 0;
        };
        grid.compute(sources.iter().map(|s| (s.pos, s.mass)));
        let grid = &*grid;
        out.par_iter_mut()
            .zip(sources.par_iter())
            .enumerate()
            .with_min_len(1024)
            .map(|(i, (o, s))| {
                if active.is_some_and(|m| !m[i]) {
                    return 0;
                }
                let (a, p) = grid.field(&s.pos);
                o.0 += a;
                o.1 += p;
                1
            })
            .sum()
    }

    fn walk<const D: usize>(
        &self,
        tree: &Tree<D>,
        parts: &Particles<D>,
        boundary: &Boundary<D>,
        active: Option<&[bool]>,
        out: &mut [(Vector<3>, f64)],
    ) -> Stats {
        match self.params.multipole {
            Order::Monopole => self.walk_order::<D, 0>(tree, parts, boundary, active, out),
            Order::Quadrupole => self.walk_order::<D, 2>(tree, parts, boundary, active, out),
            Order::Octupole => self.walk_order::<D, 3>(tree, parts, boundary, active, out),
        }
    }

    /// The hierarchical walk for expansion order `P` (0, 2 or 3), monomorphised so the cell
    /// loop has no order branches.
    ///
    /// The walk descends the tree's own nodes as targets, carrying a check list (Barnes 1990's
    /// grouping, applied at every level as in dual-tree walks, e.g. Dehnen 2000). At a target
    /// node t each checked cell c is
    /// - accepted if the criterion holds for t's whole box; then it holds for every
    ///   sub-box (every criterion is monotone in the box; a node holding a particle without a
    ///   previous acceleration uses the geometric criterion, which then bounds that cell's
    ///   error instead), and the expansion is added once to the list of accepted cells,
    ///   which all leaves below t sum;
    /// - opened now if it is larger than t, since its children may be accepted at t;
    /// - otherwise deferred to t's children.
    ///
    /// At a leaf, rejected cells are opened down to particles, which form the direct list. The
    /// cells that end up in a leaf's lists all satisfy the criterion for that leaf, so the error
    /// bound of the per-leaf walk holds, while the top of the tree is tested once per target
    /// node instead of once per leaf.
    fn walk_order<const D: usize, const P: usize>(
        &self,
        tree: &Tree<D>,
        parts: &Particles<D>,
        boundary: &Boundary<D>,
        active: Option<&[bool]>,
        out: &mut [(Vector<3>, f64)],
    ) -> Stats {
        let is_active = |s: usize| active.is_none_or(|m| m[s]);
        let crit = Criterion {
            mac: self.params.mac,
            order: self.params.multipole,
            theta2: self.params.theta * self.params.theta,
            tolerance: self.params.tolerance,
            g: self.params.g(),
        };
        let n = parts.len();
        if n == 0 {
            return Stats::default();
        }
        // Smallest previous |a| below every node (for the relative criteria), and whether a
        // node holds an active particle (block timesteps: other subtrees are not walked).
        let mut a_min = vec![f64::INFINITY; tree.nodes.len()];
        let mut any_active = vec![false; tree.nodes.len()];
        for k in (0..tree.nodes.len()).rev() {
            let node = &tree.nodes[k];
            if node.is_leaf() {
                a_min[k] = node
                    .range()
                    .map(|s| parts.gravity.gravity_accel[s])
                    .fold(f64::INFINITY, f64::min);
                any_active[k] = node.range().any(is_active);
            } else {
                for c in children(tree, k as u32) {
                    a_min[k] = a_min[k].min(a_min[c as usize]);
                    any_active[k] |= any_active[c as usize];
                }
            }
        }
        let ctx = WalkCtx {
            tree,
            cells: &self.cells,
            moments: &self.moments,
            sources: &self.sources,
            law: &self.law,
            crit,
            a_min: &a_min,
            any_active: &any_active,
            active,
            eps2: self.law.cell_eps2(),
            boundary,
            periodic: boundary.any_periodic(),
            fmm: self.fmm.as_ref(),
            weights: &self.weights,
            anchor_boxes: &self.anchor_boxes,
            grid: self
                .ewald_grid
                .as_ref()
                .filter(|_| !self.anchor_boxes.is_empty()),
        };
        // Tasks: the subtrees met first below a size of n / (32 threads); each task re-walks
        // the path from the root to its subtree (cheap: a few nodes) so tasks are independent.
        let task_size = (n / (32 * rayon::current_num_threads())).max(1);
        let mut tasks: Vec<(Vec<u32>, &mut [Field])> = Vec::new();
        {
            let mut rest = out;
            let mut path = vec![0u32];
            let mut k = 0u32;
            // Depth-first over the nodes; a task node's slots are the next contiguous range.
            while k != NONE {
                let node = &tree.nodes[k as usize];
                // Keep `path` the chain of ancestors of k.
                while let Some(&top) = path.last() {
                    let t = &tree.nodes[top as usize];
                    if top == k || (k > top && (t.next == NONE || k < t.next)) {
                        break;
                    }
                    path.pop();
                }
                if path.last() != Some(&k) {
                    path.push(k);
                }
                if node.count as usize <= task_size || node.is_leaf() {
                    let (head, tail) = rest.split_at_mut(node.count as usize);
                    tasks.push((path.clone(), head));
                    rest = tail;
                    k = node.next;
                } else {
                    k = node.first_child;
                }
            }
        }
        let (c, p, l) = tasks
            .into_par_iter()
            .filter(|(path, _)| any_active[*path.last().unwrap() as usize])
            .map_init(TaskScratch::<D>::default, |scratch, (path, chunk)| {
                scratch.start = tree.nodes[*path.last().unwrap() as usize].start as usize;
                let depth = path.len() + 64;
                scratch.checks.resize_with(depth, Vec::new);
                scratch.defers.resize_with(depth, Vec::new);
                scratch.locals.resize(depth, None);
                scratch.cells.clear();
                scratch.checks[0].clear();
                scratch.checks[0].push(0);
                ctx.visit::<P>(0, 0, &path, scratch, chunk)
            })
            .reduce(|| (0, 0, 0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
        Stats {
            cell_interactions: c,
            particle_interactions: p,
            local_interactions: l,
            ..Default::default()
        }
    }

    /// The multipole order in use.
    pub fn order(&self) -> Order {
        self.params.multipole
    }
}

/// Acceleration and potential of one particle, per unit G.
type Field = (Vector<3>, f64);

/// The children of node `k`.
fn children<const D: usize>(tree: &Tree<D>, k: u32) -> impl Iterator<Item = u32> + '_ {
    let node = &tree.nodes[k as usize];
    let end = node.next;
    let mut c = node.first_child;
    std::iter::from_fn(move || {
        if c == NONE || c == end {
            return None;
        }
        let this = c;
        c = tree.nodes[c as usize].next;
        Some(this)
    })
}

/// Per-task scratch of the hierarchical walk: a check list per depth, the accepted cells of the
/// current target and its ancestors, the work queue and the direct list of the current leaf.
#[derive(Default)]
struct TaskScratch<const D: usize> {
    /// Input check list of the target at each depth, and the cells it defers to its children.
    checks: Vec<Vec<u32>>,
    defers: Vec<Vec<u32>>,
    /// The cells accepted at the current target and at each of its ancestors, ancestors first:
    /// the walk is depth-first, so every target appends to what its parent left and removes
    /// its own cells again when done, and a leaf finds all its cells in one list.
    cells: CellList,
    queue: Vec<u32>,
    direct: DirectList,
    /// The direct list imaged about one grid centre (`imaged_about`), for leaves whose
    /// particles lie in several cells of the Ewald grid.
    imaged: DirectList,
    imaged_about: Option<Vector<3>>,
    /// First slot of the task's output chunk.
    start: usize,
    /// `fmm`: the local expansion of the target at each depth, about its centre of mass (the
    /// second member), if any cell has entered it or an ancestor's.
    locals: Vec<Option<(Coefficients, Vector<3>)>>,
}

/// What the hierarchical walk reads, shared by all tasks.
struct WalkCtx<'a, L: PairLaw, const D: usize> {
    tree: &'a Tree<D>,
    cells: &'a [WalkCell],
    moments: &'a [Moments],
    sources: &'a [Source],
    law: &'a L,
    crit: Criterion,
    a_min: &'a [f64],
    any_active: &'a [bool],
    /// Active slots under block timesteps (None: all).
    active: Option<&'a [bool]>,
    eps2: f64,
    boundary: &'a Boundary<D>,
    periodic: bool,
    /// The cell-cell interactions of the `fmm` walk (None: the particle-cell walk).
    fmm: Option<&'a Fmm>,
    /// Source weights per node (`fmm` only).
    weights: &'a [Weights],
    /// Per node, the box of Ewald grid centres its particles image their sources about
    /// (`Gravity::anchor_boxes`; empty: none), and the grid.
    anchor_boxes: &'a [(Vector<3>, Vector<3>)],
    grid: Option<&'a EwaldGrid>,
}

impl<L: PairLaw, const D: usize> WalkCtx<'_, L, D> {
    /// Whether every pair of a particle of target `t` and one of cell `c` lies beyond both
    /// kernel supports (so the pair law is Newtonian or Plummer, as the cell expansions are)
    /// and, in a periodic box, takes one and the same image.
    #[inline(always)]
    fn separated(&self, t: u32, c: u32) -> bool {
        let (tn, tc) = (&self.tree.nodes[t as usize], &self.cells[t as usize]);
        let cc = &self.cells[c as usize];
        let reach = tc.r_max.max(cc.r_max);
        let b = self.boundary;
        if let Some((glo, ghi)) = self.anchor(t) {
            // One image for all of c, the one nearest every grid centre of t's particles.
            let s = self.image(t, cc) - cc.com;
            let d2_box = open_box_distance2::<D>(&tc.lo, &tc.hi, &(cc.lo + s), &(cc.hi + s));
            return d2_box > reach * reach
                && !boxes_straddle(glo, ghi, &cc.lo, &cc.hi, b)
                && !straddles(tn, &self.tree.nodes[c as usize], b);
        }
        let d2_box = if self.periodic {
            let cn = &self.tree.nodes[c as usize];
            box_box_distance2(&tn.lo, &tn.hi, &cn.lo, &cn.hi, b)
        } else {
            open_box_distance2::<D>(&tc.lo, &tc.hi, &cc.lo, &cc.hi)
        };
        if !(d2_box > reach * reach) {
            return false;
        }
        !(self.periodic && straddles(tn, &self.tree.nodes[c as usize], b))
    }

    /// The box of Ewald grid centres target `t`'s particles image their sources about, if any.
    #[inline(always)]
    fn anchor(&self, t: u32) -> Option<&(Vector<3>, Vector<3>)> {
        self.anchor_boxes.get(t as usize)
    }

    /// Where target `t` sees the centre of mass of cell `cc`: in a periodic box, at the image
    /// nearest t's anchor, or else nearest t's centre of mass (the image of every member of a
    /// cell that does not straddle t's faces).
    #[inline(always)]
    fn image(&self, t: u32, cc: &WalkCell) -> Vector<3> {
        if !self.periodic {
            return cc.com;
        }
        let g = self
            .anchor(t)
            .map_or(self.cells[t as usize].com, |(lo, hi)| (*lo + *hi) * 0.5);
        g - min_image(g - cc.com, self.boundary)
    }

    /// Whether cell `c` may enter the local expansion of target `t` (`fmm`): with z the
    /// centres of mass and b the extents about them, (b_t + b_c) < theta |z_t - z_c| keeps both
    /// the multipole and the local series convergent with error ~ theta^p (Dehnen 2002, J.
    /// Comput. Phys. 179, 27, eq. 13, one theta for all cells). Geometric whatever `mac` says:
    /// the relative criteria apply to the particle-cell interactions at the leaves.
    #[inline(always)]
    fn accepts_local(&self, t: u32, c: u32, theta2: f64) -> bool {
        let (tc, cc) = (&self.cells[t as usize], &self.cells[c as usize]);
        let r = tc.com - self.image(t, cc);
        let b = tc.b_max + cc.b_max;
        b * b < theta2 * r.norm2() && self.separated(t, c)
    }

    /// Whether cell `c` may stand in for its particles for every particle of target `t`.
    #[inline(always)]
    fn accepts(&self, t: u32, c: u32) -> bool {
        if !self.separated(t, c) {
            return false;
        }
        let (tn, cc) = (&self.tree.nodes[t as usize], &self.cells[c as usize]);
        let b = self.boundary;
        let d2 = if self.anchor(t).is_some() {
            let com = self.image(t, cc);
            let tc = &self.cells[t as usize];
            open_box_distance2::<D>(&com, &com, &tc.lo, &tc.hi)
        } else if self.periodic {
            let com = Vector::<D>::from_fn(|a| cc.com[a]);
            point_box_distance2(&com, &tn.lo, &tn.hi, b)
        } else {
            let tc = &self.cells[t as usize];
            open_box_distance2::<D>(&cc.com, &cc.com, &tc.lo, &tc.hi)
        };
        // The criteria compare G-scaled cell terms with the physical |a_old| (G included).
        let a = self.a_min[t as usize];
        let a_old = (a > 0.0 && a.is_finite()).then_some(a);
        self.crit
            .accepts(cc.mass, cc.b_n, cc.b_max, cc.size, d2, a_old)
    }

    /// Processes target `t` at `depth` with the check list `scratch.checks[depth]`; below the
    /// task root (`path` ends there) every child is visited, above it only the path's.
    /// Returns the (cell, particle) interactions summed over the particles reached.
    fn visit<const P: usize>(
        &self,
        t: u32,
        depth: usize,
        path: &[u32],
        scratch: &mut TaskScratch<D>,
        out: &mut [(Vector<3>, f64)],
    ) -> (u64, u64, u64) {
        let tree = self.tree;
        let tc = self.cells[t as usize];
        let is_leaf = tc.first_child == NONE;
        if scratch.checks.len() <= depth + 1 {
            scratch.checks.resize_with(depth + 2, Vec::new);
            scratch.defers.resize_with(depth + 2, Vec::new);
            scratch.locals.resize(depth + 2, None);
        }
        // The local expansion inherited from the parent, moved to t's centre of mass (L2L).
        let fmm = self.fmm;
        scratch.locals[depth] = match (fmm, depth.checked_sub(1)) {
            (Some(f), Some(up)) => scratch.locals[up]
                .as_ref()
                .map(|(c, z)| (f.plan.shift(c, tc.com - *z), tc.com)),
            _ => None,
        };
        let mut n_local = 0u64;
        let mut check = std::mem::take(&mut scratch.checks[depth]);
        let mut defer = std::mem::take(&mut scratch.defers[depth]);
        defer.clear();
        let inherited = scratch.cells.len();
        scratch.direct.clear();
        scratch.imaged_about = None;
        scratch.queue.clear();
        scratch.queue.append(&mut check);
        while let Some(c) = scratch.queue.pop() {
            if let Some(f) = fmm.filter(|f| self.accepts_local(t, c, f.theta2)) {
                // M2L: the cell's multipoles into t's local expansion.
                let r = tc.com - self.image(t, &self.cells[c as usize]);
                let d = f.green.derivatives(r, self.eps2);
                let (coef, _) = scratch.locals[depth].get_or_insert(([0.0; N_COMP], tc.com));
                f.plan.add(coef, &self.weights[c as usize], &d);
                n_local += 1;
                continue;
            }
            // Under `fmm`, a cell that fails the cell-cell criterion at an internal target is
            // passed to its children (which may take it into their expansions) rather than
            // summed by every particle below.
            if (is_leaf || fmm.is_none()) && self.accepts(t, c) {
                let com = self.image(t, &self.cells[c as usize]);
                scratch.cells.push::<P>(&self.moments[c as usize], com);
                continue;
            }
            let cc = &self.cells[c as usize];
            if cc.first_child == NONE {
                if is_leaf {
                    let r = cc.start as usize..(cc.start + cc.count) as usize;
                    let direct = &mut scratch.direct;
                    match self.anchor(t) {
                        Some((g, ghi)) if g == ghi => self.sources[r].iter().for_each(|s| {
                            direct.push(*g - min_image(*g - s.pos, self.boundary), s)
                        }),
                        _ => self.sources[r].iter().for_each(|s| direct.push(s.pos, s)),
                    }
                } else {
                    defer.push(c);
                }
            } else if is_leaf || cc.size > tc.size {
                scratch.queue.extend(children(tree, c));
            } else {
                defer.push(c);
            }
        }
        scratch.checks[depth] = check;
        let stats = if is_leaf {
            let mut targets = 0u64;
            let n_cells = scratch.cells.len() as u64;
            let b = self.boundary;
            for s in tc.start as usize..(tc.start + tc.count) as usize {
                if self.active.is_some_and(|m| !m[s]) {
                    continue;
                }
                targets += 1;
                let si = self.sources[s];
                let (mut acc, mut pot) = match (fmm, &scratch.locals[depth]) {
                    (Some(f), Some((coef, z))) => f.plan.field(coef, si.pos - *z),
                    _ => (Vector::<3>::zero(), 0.0),
                };
                let (a, p) = scratch.cells.field::<P>(&si.pos, self.eps2);
                acc += a;
                pot += p;
                let (ad, pd) = match (self.anchor(t), self.grid) {
                    // All of the leaf in one grid cell: the list holds the images already.
                    (Some((glo, ghi)), _) if glo == ghi => {
                        self.law.sum_direct::<false, D>(&si, &scratch.direct, b)
                    }
                    // Several: the images nearest this particle's own grid centre.
                    (Some(_), Some(grid)) => {
                        let g = grid.centre_of(&si.pos);
                        if scratch.imaged_about != Some(g) {
                            scratch.imaged.image_about(&scratch.direct, &g, b);
                            scratch.imaged_about = Some(g);
                        }
                        self.law.sum_direct::<false, D>(&si, &scratch.imaged, b)
                    }
                    _ if self.periodic => self.law.sum_direct::<true, D>(&si, &scratch.direct, b),
                    _ => self.law.sum_direct::<false, D>(&si, &scratch.direct, b),
                };
                out[s - scratch.start] = (acc + ad, pot + pd);
            }
            (
                targets * n_cells,
                targets * scratch.direct.len() as u64,
                n_local,
            )
        } else {
            let mut total = (0, 0, n_local);
            let on_path = depth + 1 < path.len();
            for child in children(tree, t) {
                if (on_path && child != path[depth + 1]) || !self.any_active[child as usize] {
                    continue;
                }
                // Each child starts from the same deferred list.
                scratch.checks[depth + 1].clear();
                scratch.checks[depth + 1].extend_from_slice(&defer);
                let r = self.visit::<P>(child, depth + 1, path, scratch, out);
                total = (total.0 + r.0, total.1 + r.1, total.2 + r.2);
            }
            total
        };
        scratch.defers[depth] = defer;
        scratch.cells.truncate(inherited);
        stats
    }
}

/// Minimum image of a 3D separation on the periodic axes of a `D`-dimensional box.
#[inline(always)]
fn min_image<const D: usize>(mut r: Vector<3>, b: &Boundary<D>) -> Vector<3> {
    for k in 0..D {
        if b.is_periodic(k) {
            let l = b.hi[k] - b.lo[k];
            r[k] -= l * (r[k] / l).round();
        }
    }
    r
}

/// Squared distance between two boxes without periodic axes, over the first `D` axes of
/// (padded) 3-vectors.
#[inline(always)]
fn open_box_distance2<const D: usize>(
    alo: &Vector<3>,
    ahi: &Vector<3>,
    blo: &Vector<3>,
    bhi: &Vector<3>,
) -> f64 {
    let mut d2 = 0.0;
    for k in 0..D {
        let a = blo[k] - ahi[k];
        let b = alo[k] - bhi[k];
        let g = if a > b { a } else { b };
        let g = if g > 0.0 { g } else { 0.0 };
        d2 += g * g;
    }
    d2
}

/// What the walk reads of one tree node, in one 128-byte record (two cache lines, aligned)
/// so that visiting a node touches one place in memory rather than three arrays: the node's
/// box and links, and the scalars of its moments the opening criteria use. The expansion
/// itself is read from `Moments` only when the cell is accepted.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(128))]
struct WalkCell {
    lo: Vector<3>,
    hi: Vector<3>,
    com: Vector<3>,
    mass: f64,
    /// Largest side of the bounding box.
    size: f64,
    b_max: f64,
    /// Largest kernel support of the node's particles.
    r_max: f64,
    /// B_n at the power of the first neglected term (Salmon & Warren 1994).
    b_n: f64,
    first_child: u32,
    next: u32,
    start: u32,
    count: u32,
}

impl WalkCell {
    fn new<const D: usize>(node: &crate::tree::Node<D>, mo: &Moments, n_err: usize) -> Self {
        let ext = node.hi - node.lo;
        Self {
            lo: pad(&node.lo),
            hi: pad(&node.hi),
            com: mo.com,
            mass: mo.mass,
            size: (0..D).map(|a| ext[a]).fold(0.0, f64::max),
            b_max: mo.b_max,
            r_max: node.r_max,
            b_n: mo.b[n_err],
            first_child: node.first_child,
            next: node.next,
            start: node.start,
            count: node.count,
        }
    }
}

/// Lanes of the vectorised cell loop.
const LANES: usize = 8;

/// Accepted cells of one group walk, structure of arrays so the per-particle sum over them
/// runs in SIMD lanes. Positions are the images the target sees (in a periodic box).
#[derive(Default)]
struct CellList {
    x: [Vec<f64>; 3],
    mass: Vec<f64>,
    quad: [Vec<f64>; 6],
    /// Trace of Q.
    trace: Vec<f64>,
    /// O in `sym3` order, and its traces t_a = O_ajj.
    oct: [Vec<f64>; 10],
    oct_trace: [Vec<f64>; 3],
    /// Octupole cells also keep their full moments, for the scalar loops.
    full: Vec<Moments>,
}

impl CellList {
    fn clear(&mut self) {
        self.truncate(0);
    }

    /// Keeps the first `n` cells (the lists an order does not use stay empty).
    fn truncate(&mut self, n: usize) {
        self.x.iter_mut().for_each(|v| v.truncate(n));
        self.mass.truncate(n);
        self.quad.iter_mut().for_each(|v| v.truncate(n));
        self.trace.truncate(n);
        self.oct.iter_mut().for_each(|v| v.truncate(n));
        self.oct_trace.iter_mut().for_each(|v| v.truncate(n));
        self.full.truncate(n);
    }

    fn len(&self) -> usize {
        self.mass.len()
    }

    /// Appends cell `mo`, its centre of mass taken at `com` (the image the target sees).
    #[inline(always)]
    fn push<const P: usize>(&mut self, mo: &Moments, com: Vector<3>) {
        for k in 0..3 {
            self.x[k].push(com[k]);
        }
        self.mass.push(mo.mass);
        if P >= 2 {
            for k in 0..6 {
                self.quad[k].push(mo.quad[k]);
            }
            self.trace.push(mo.quad[0] + mo.quad[3] + mo.quad[5]);
        }
        if P == 3 {
            let o = &mo.oct;
            for (list, &v) in self.oct.iter_mut().zip(o) {
                list.push(v);
            }
            self.oct_trace[0].push(o[0] + o[3] + o[5]);
            self.oct_trace[1].push(o[1] + o[6] + o[8]);
            self.oct_trace[2].push(o[2] + o[7] + o[9]);
            self.full.push(*mo);
        }
    }

    /// The moments of cell `j` as far as order `P` uses them (the centre is not needed).
    #[inline(always)]
    fn moments_at<const P: usize>(&self, j: usize) -> Moments {
        if P == 3 {
            return self.full[j];
        }
        Moments {
            mass: self.mass[j],
            quad: if P == 2 {
                std::array::from_fn(|k| self.quad[k][j])
            } else {
                [0.0; 6]
            },
            ..Default::default()
        }
    }

    /// Sum of the cells' fields (per unit G) at `xi`, to order `P` (formulae of
    /// `multipole::field`), `LANES` cells at a time with one accumulator per lane so the
    /// compiler can vectorise without reordering any sum.
    #[inline(always)]
    fn field<const P: usize>(&self, xi: &Vector<3>, eps2: f64) -> (Vector<3>, f64) {
        let n = self.len();
        let mut ax = [0.0; LANES];
        let mut ay = [0.0; LANES];
        let mut az = [0.0; LANES];
        let mut pot = [0.0; LANES];
        let full = n / LANES * LANES;
        let mut j0 = 0;
        while j0 < full {
            let xs = &self.x[0][j0..j0 + LANES];
            let ys = &self.x[1][j0..j0 + LANES];
            let zs = &self.x[2][j0..j0 + LANES];
            let ms = &self.mass[j0..j0 + LANES];
            // Fixed-length slices: no bounds checks in the lane loop, so it vectorises.
            let (qs, ts): ([&[f64]; 6], &[f64]) = if P >= 2 {
                (
                    std::array::from_fn(|k| &self.quad[k][j0..j0 + LANES]),
                    &self.trace[j0..j0 + LANES],
                )
            } else {
                ([ms; 6], ms)
            };
            let (os, ots): ([&[f64]; 10], [&[f64]; 3]) = if P == 3 {
                (
                    std::array::from_fn(|k| &self.oct[k][j0..j0 + LANES]),
                    std::array::from_fn(|k| &self.oct_trace[k][j0..j0 + LANES]),
                )
            } else {
                ([ms; 10], [ms; 3])
            };
            for l in 0..LANES {
                let (rx, ry, rz) = (xi[0] - xs[l], xi[1] - ys[l], xi[2] - zs[l]);
                let s2 = rx * rx + ry * ry + rz * rz + eps2;
                let inv = 1.0 / s2.sqrt();
                let inv2 = inv * inv;
                let inv3 = inv * inv2;
                let m = ms[l];
                let mut fx = -m * inv3 * rx;
                let mut fy = -m * inv3 * ry;
                let mut fz = -m * inv3 * rz;
                let mut ph = -m * inv;
                if P >= 2 {
                    let q = [qs[0][l], qs[1][l], qs[2][l], qs[3][l], qs[4][l], qs[5][l]];
                    let tr = ts[l];
                    let qx = q[0] * rx + q[1] * ry + q[2] * rz;
                    let qy = q[1] * rx + q[3] * ry + q[4] * rz;
                    let qz = q[2] * rx + q[4] * ry + q[5] * rz;
                    let rqr = qx * rx + qy * ry + qz * rz;
                    let inv5 = inv3 * inv2;
                    let inv7 = inv5 * inv2;
                    let c = (15.0 * rqr - 3.0 * s2 * tr) * (0.5 * inv7);
                    let e = 3.0 * s2 * inv7;
                    fx -= c * rx - e * qx;
                    fy -= c * ry - e * qy;
                    fz -= c * rz - e * qz;
                    ph -= 0.5 * (3.0 * rqr - s2 * tr) * inv5;
                    if P == 3 {
                        // multipole::field's octupole terms, O2_a = O_aij r_i r_j written out.
                        let o: [f64; 10] = std::array::from_fn(|k| os[k][l]);
                        let (xx, yy, zz) = (rx * rx, ry * ry, rz * rz);
                        let (xy, xz, yz) = (2.0 * rx * ry, 2.0 * rx * rz, 2.0 * ry * rz);
                        let o2x =
                            o[0] * xx + o[3] * yy + o[5] * zz + o[1] * xy + o[2] * xz + o[4] * yz;
                        let o2y =
                            o[1] * xx + o[6] * yy + o[8] * zz + o[3] * xy + o[4] * xz + o[7] * yz;
                        let o2z =
                            o[2] * xx + o[7] * yy + o[9] * zz + o[4] * xy + o[5] * xz + o[8] * yz;
                        let o3 = o2x * rx + o2y * ry + o2z * rz;
                        let (tx, ty, tz) = (ots[0][l], ots[1][l], ots[2][l]);
                        let tr_r = tx * rx + ty * ry + tz * rz;
                        let inv9 = inv7 * inv2;
                        let radial = (105.0 * o3 - 45.0 * s2 * tr_r) * inv9;
                        let (c2, c4) = (45.0 * s2 * inv9, 9.0 * s2 * s2 * inv9);
                        let sixth = 1.0 / 6.0;
                        fx -= (radial * rx - c2 * o2x + c4 * tx) * sixth;
                        fy -= (radial * ry - c2 * o2y + c4 * ty) * sixth;
                        fz -= (radial * rz - c2 * o2z + c4 * tz) * sixth;
                        ph -= (15.0 * o3 - 9.0 * s2 * tr_r) * inv7 * sixth;
                    }
                }
                ax[l] += fx;
                ay[l] += fy;
                az[l] += fz;
                pot[l] += ph;
            }
            j0 += LANES;
        }
        let mut a = Vector::<3>::zero();
        let mut p = 0.0;
        for l in 0..LANES {
            a += Vector([ax[l], ay[l], az[l]]);
            p += pot[l];
        }
        for j in full..n {
            let r = Vector([
                xi[0] - self.x[0][j],
                xi[1] - self.x[1][j],
                xi[2] - self.x[2][j],
            ]);
            let (aj, pj) = field(&self.moments_at::<P>(j), r, eps2, order_of(P));
            a += aj;
            p += pj;
        }
        (a, p)
    }
}

/// The side of a periodic cube, if every axis of a 3D box is periodic with equal sides.
fn periodic_cube<const D: usize>(b: &Boundary<D>) -> Option<f64> {
    if D != 3 || !(0..D).all(|k| b.is_periodic(k)) {
        return None;
    }
    Some(b.hi[0] - b.lo[0])
}

/// Whether some separation between a point of the box [glo, ghi] and a point of the box
/// [lo, hi] (3-vectors, the first D axes used) crosses a minimum-image face (|dx_k| >= L/2 on a
/// periodic axis k) when the second box is placed at the image nearest the first: then the
/// second box's members do not all share one image.
fn boxes_straddle<const D: usize>(
    glo: &Vector<3>,
    ghi: &Vector<3>,
    lo: &Vector<3>,
    hi: &Vector<3>,
    b: &Boundary<D>,
) -> bool {
    (0..D).any(|k| {
        if !b.is_periodic(k) {
            return false;
        }
        let l = b.hi[k] - b.lo[k];
        let d = 0.5 * (lo[k] + hi[k]) - 0.5 * (glo[k] + ghi[k]);
        let d = d - l * (d / l).round();
        d.abs() + 0.5 * (hi[k] - lo[k]) + 0.5 * (ghi[k] - glo[k]) >= 0.5 * l
    })
}

/// `boxes_straddle` for two tree nodes.
fn straddles<const D: usize>(
    group: &crate::tree::Node<D>,
    node: &crate::tree::Node<D>,
    b: &Boundary<D>,
) -> bool {
    boxes_straddle(
        &pad(&group.lo),
        &pad(&group.hi),
        &pad(&node.lo),
        &pad(&node.hi),
        b,
    )
}

/// The expansion order of the walk's const parameter P (0, 2 or 3).
const fn order_of(p: usize) -> Order {
    match p {
        0 => Order::Monopole,
        2 => Order::Quadrupole,
        _ => Order::Octupole,
    }
}
