//! Neighbour search: the three trees (k-d, octree, nearest-neighbour) and their shared
//! skip-pointer walk against brute force, tree invariants, and the density loop (h-rho solve, periodic minimum images, mirror images)
//! against independent lattice sums and brute-force kernel sums.
//!
//! Every check compares the engine with an independent computation written here: a distance
//! with periodic images found by trying the shifts -L, 0, +L explicitly, kernel sums over every
//! mirror image, and the self-consistent lattice density solved by bisection.

use mithril::boundary::{Boundary, BoundaryKind};
use mithril::hydro::DensitySums;
use mithril::ics::lattice::{LatticeKind, fill_box};
use mithril::kernel::{Kernel, M4};
use mithril::math::Vector;
use mithril::neighbours::{DensitySettings, density_loop};
use mithril::particles::Particles;
use mithril::tree::{self, NONE, Tree, TreeKind, box_box_distance2, point_box_distance2};

use BoundaryKind::{Mirror, Open, Periodic};

// ------------------------------------------------------------------------------------------
// Deterministic random numbers (splitmix64).
// ------------------------------------------------------------------------------------------

struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Self(seed)
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

// ------------------------------------------------------------------------------------------
// Geometry helpers, independent of the library's distance functions.
// ------------------------------------------------------------------------------------------

/// The region particles live in: deliberately not the unit cube, with a different length per
/// axis, so that a wrong period (or an origin assumed at zero) shows.
fn region<const D: usize>() -> (Vector<D>, Vector<D>) {
    let lo3 = [-0.3, 0.2, 1.0];
    let size3 = [1.0, 0.8, 1.2];
    let mut lo = Vector::zero();
    let mut hi = Vector::zero();
    for k in 0..D {
        lo[k] = lo3[k];
        hi[k] = lo3[k] + size3[k];
    }
    (lo, hi)
}

fn boxed<const D: usize>(kind: [BoundaryKind; D]) -> Boundary<D> {
    let (lo, hi) = region::<D>();
    Boundary { lo, hi, kind }
}

/// The boundary variants of the gather tests: open (infinite box), all periodic, and mixed.
fn boundary_variants<const D: usize>() -> Vec<(String, Boundary<D>)> {
    let mut v = vec![
        ("open".to_string(), Boundary::<D>::open()),
        ("periodic".to_string(), boxed([Periodic; D])),
    ];
    if D >= 2 {
        let mut even = [Open; D];
        let mut odd = [Open; D];
        for k in 0..D {
            if k % 2 == 0 {
                even[k] = Periodic;
            } else {
                odd[k] = Periodic;
            }
        }
        v.push((format!("{even:?}"), boxed(even)));
        v.push((format!("{odd:?}"), boxed(odd)));
    }
    if D == 3 {
        // Mirror axes are plain Euclidean for the tree (images are the caller's business).
        let mut kinds = [Open; D];
        kinds[0] = Mirror;
        kinds[1] = Periodic;
        v.push((format!("{kinds:?}"), boxed(kinds)));
    }
    v
}

/// Squared distance from `p` to the box [lo, hi], trying the images p - L, p, p + L on every
/// periodic axis (enough for points and boxes inside the periodic box).
fn brute_dist2<const D: usize>(
    p: &Vector<D>,
    lo: &Vector<D>,
    hi: &Vector<D>,
    b: &Boundary<D>,
) -> f64 {
    let mut d2 = 0.0;
    for k in 0..D {
        let l = b.hi[k] - b.lo[k];
        let shifts: &[f64] = if b.kind[k] == Periodic {
            &[-l, 0.0, l]
        } else {
            &[0.0]
        };
        let mut best = f64::INFINITY;
        for &s in shifts {
            let x = p[k] + s;
            let g = if x < lo[k] {
                lo[k] - x
            } else if x > hi[k] {
                x - hi[k]
            } else {
                0.0
            };
            best = best.min(g);
        }
        d2 += best * best;
    }
    d2
}

/// Minimum-image separation written independently of `Boundary::separation`.
fn brute_sep<const D: usize>(a: &Vector<D>, c: &Vector<D>, b: &Boundary<D>) -> Vector<D> {
    let mut d = *a - *c;
    for k in 0..D {
        if b.kind[k] == Periodic {
            let l = b.hi[k] - b.lo[k];
            let mut best = d[k];
            for cand in [d[k] - l, d[k] + l] {
                if cand.abs() < best.abs() {
                    best = cand;
                }
            }
            d[k] = best;
        }
    }
    d
}

/// Puts `x` into [lo, hi) on periodic axes.
fn wrap<const D: usize>(x: &mut Vector<D>, b: &Boundary<D>) {
    for k in 0..D {
        if b.kind[k] == Periodic {
            let l = b.hi[k] - b.lo[k];
            x[k] = b.lo[k] + (x[k] - b.lo[k]).rem_euclid(l);
            if x[k] >= b.hi[k] {
                x[k] = b.lo[k];
            }
        }
    }
}

fn min_size<const D: usize>() -> f64 {
    let (lo, hi) = region::<D>();
    (0..D).map(|k| hi[k] - lo[k]).fold(f64::INFINITY, f64::min)
}

// ------------------------------------------------------------------------------------------
// Particle sets.
// ------------------------------------------------------------------------------------------

fn uniform_points<const D: usize>(rng: &mut Rng, n: usize) -> Vec<Vector<D>> {
    let (lo, hi) = region::<D>();
    (0..n)
        .map(|_| {
            let mut p = Vector::zero();
            for k in 0..D {
                p[k] = rng.range(lo[k], hi[k]);
            }
            p
        })
        .collect()
}

/// Half the points in a few tight clumps (some straddling the periodic faces), half uniform.
fn clustered_points<const D: usize>(rng: &mut Rng, n: usize) -> Vec<Vector<D>> {
    let (lo, hi) = region::<D>();
    let b = boxed([Periodic; D]);
    let mut centres = uniform_points::<D>(rng, 4);
    centres.push(lo); // a clump around the corner, wrapped onto all faces
    let mut out = uniform_points::<D>(rng, n / 2);
    while out.len() < n {
        let c = centres[rng.below(centres.len())];
        let mut p = c;
        for k in 0..D {
            let w = 0.03 * (hi[k] - lo[k]);
            p[k] += w * (rng.uniform() + rng.uniform() + rng.uniform() - 1.5);
        }
        wrap(&mut p, &b);
        out.push(p);
    }
    out
}

/// Uniform points snapped to a coarse grid, so many coordinates tie (including points exactly
/// on the low faces of the box) and some points coincide.
fn snapped_points<const D: usize>(rng: &mut Rng, n: usize) -> Vec<Vector<D>> {
    let (lo, hi) = region::<D>();
    let cells = [1500.0, 40.0, 12.0][D - 1];
    (0..n)
        .map(|_| {
            let mut p = Vector::zero();
            for k in 0..D {
                let l = hi[k] - lo[k];
                p[k] = lo[k] + (rng.uniform() * cells).floor() / cells * l;
            }
            p
        })
        .collect()
}

fn particle_sets<const D: usize>(rng: &mut Rng) -> Vec<(&'static str, Vec<Vector<D>>)> {
    let (lo, hi) = region::<D>();
    let mut sets = vec![
        ("uniform", uniform_points::<D>(rng, 2000)),
        ("clustered", clustered_points::<D>(rng, 2000)),
        ("snapped", snapped_points::<D>(rng, 2000)),
        (
            "cubic lattice",
            fill_box(lo, hi, [2000, 45, 13][D - 1], LatticeKind::Cubic),
        ),
    ];
    if D >= 2 {
        sets.push((
            "hcp lattice",
            fill_box(lo, hi, [0, 40, 12][D - 1], LatticeKind::Hcp),
        ));
    }
    sets
}

/// Builds the tree, re-orders positions and supports by its permutation and re-stocks it.
fn build_tree<const D: usize>(
    kind: TreeKind,
    pos: &[Vector<D>],
    support: &[f64],
    leaf_size: usize,
) -> (Tree<D>, Vec<Vector<D>>, Vec<f64>) {
    let (mut tree, perm) = tree::build(kind, pos, leaf_size);
    let p: Vec<Vector<D>> = perm.iter().map(|&k| pos[k]).collect();
    let s: Vec<f64> = perm.iter().map(|&k| support[k]).collect();
    tree.restock(&p, &s);
    (tree, p, s)
}

// ------------------------------------------------------------------------------------------
// Gather / gather-scatter queries against brute force.
// ------------------------------------------------------------------------------------------

#[derive(Default)]
struct Tally {
    /// (slot, query) pairs compared.
    checked: usize,
    /// Pairs within rounding of the criterion, not compared.
    ambiguous: usize,
    /// Pairs that should be (and were) visited.
    inside: usize,
    queries: usize,
}

/// A query box: a point, a box around a particle, a random box, a box flat on one axis, or one
/// spanning the whole region along an axis. On periodic axes it stays inside the periodic box;
/// on other axes it may stick out of the region.
fn random_query<const D: usize>(
    rng: &mut Rng,
    b: &Boundary<D>,
    pos: &[Vector<D>],
) -> (Vector<D>, Vector<D>) {
    let (rlo, rhi) = region::<D>();
    let kind = rng.below(10);
    let mut lo = Vector::zero();
    let mut hi = Vector::zero();
    for k in 0..D {
        let l = rhi[k] - rlo[k];
        let (a, z) = if b.kind[k] == Periodic {
            (rlo[k], rhi[k])
        } else {
            (rlo[k] - 0.2 * l, rhi[k] + 0.2 * l)
        };
        lo[k] = rng.range(a, z);
        hi[k] = lo[k];
        if kind >= 5 {
            hi[k] = (lo[k] + 0.3 * l * rng.uniform()).min(z);
        }
    }
    match kind {
        4 => {
            // A point box exactly at a particle.
            lo = pos[rng.below(pos.len())];
            hi = lo;
        }
        8 => {
            let k = rng.below(D);
            hi[k] = lo[k];
        }
        9 => {
            let k = rng.below(D);
            lo[k] = rlo[k];
            hi[k] = rhi[k];
        }
        _ => {}
    }
    (lo, hi)
}

fn random_radius(rng: &mut Rng, lmin: f64) -> f64 {
    match rng.below(10) {
        0 => 0.0,
        1 => 1e-3 * lmin * rng.uniform(),
        _ => 0.45 * lmin * rng.uniform().powi(2),
    }
}

/// Compares the slots `for_each_near_box` visits with brute force for one query.
#[allow(clippy::too_many_arguments)]
fn check_query<const D: usize>(
    tree: &Tree<D>,
    pos: &[Vector<D>],
    support: &[f64],
    b: &Boundary<D>,
    query: (Vector<D>, Vector<D>, f64, bool),
    seen: &mut [u32],
    tally: &mut Tally,
    ctx: &str,
) {
    let (lo, hi, radius, use_support) = query;
    seen.iter_mut().for_each(|c| *c = 0);
    tree.for_each_near_box(&lo, &hi, radius, use_support, pos, support, b, |s| {
        seen[s] += 1
    });
    tally.queries += 1;
    for (j, &count) in seen.iter().enumerate() {
        assert!(
            count <= 1,
            "{ctx}: slot {j} visited {count} times for box {lo:?}..{hi:?}, radius {radius}"
        );
        let r = if use_support {
            radius.max(support[j])
        } else {
            radius
        };
        let r2 = r * r;
        let d2 = brute_dist2(&pos[j], &lo, &hi, b);
        if (d2 - r2).abs() < 1e-12 * r2 {
            tally.ambiguous += 1;
            continue;
        }
        tally.checked += 1;
        let expected = d2 < r2;
        if expected {
            tally.inside += 1;
        }
        assert_eq!(
            count == 1,
            expected,
            "{ctx}: slot {j} at {:?}: distance {} to box {lo:?}..{hi:?}, criterion {r} \
             (use_support = {use_support}); visited = {}",
            pos[j],
            d2.sqrt(),
            count == 1
        );
    }
}

/// Random queries plus the tree's own leaf boxes (as the density and force loops query).
#[allow(clippy::too_many_arguments)]
fn run_queries<const D: usize>(
    rng: &mut Rng,
    tree: &Tree<D>,
    pos: &[Vector<D>],
    support: &[f64],
    b: &Boundary<D>,
    use_support: bool,
    tally: &mut Tally,
    ctx: &str,
) {
    let lmin = min_size::<D>();
    let mut seen = vec![0u32; pos.len()];
    for q in 0..160 {
        let (lo, hi) = random_query(rng, b, pos);
        let radius = random_radius(rng, lmin);
        let ctx = format!("{ctx}, query {q}");
        check_query(
            tree,
            pos,
            support,
            b,
            (lo, hi, radius, use_support),
            &mut seen,
            tally,
            &ctx,
        );
    }
    let stride = (tree.leaves.len() / 25).max(1);
    for (i, &leaf) in tree.leaves.iter().enumerate().step_by(stride) {
        let node = &tree.nodes[leaf as usize];
        let radius = random_radius(rng, lmin);
        let ctx = format!("{ctx}, leaf box {i}");
        check_query(
            tree,
            pos,
            support,
            b,
            (node.lo, node.hi, radius, use_support),
            &mut seen,
            tally,
            &ctx,
        );
    }
}

fn assert_tally_meaningful(tally: &Tally, what: &str) {
    // The comparison must not be vacuous: plenty of pairs inside and outside, few ties.
    assert!(
        tally.ambiguous * 10_000 < tally.checked,
        "{what}: {} ambiguous of {} pairs",
        tally.ambiguous,
        tally.checked
    );
    let frac = tally.inside as f64 / tally.checked as f64;
    assert!(
        (0.005..0.7).contains(&frac),
        "{what}: fraction of pairs inside = {frac}"
    );
}

fn gather_matches_brute_force<const D: usize>(seed: u64) {
    let mut rng = Rng::new(seed);
    let mut tally = Tally::default();
    for (set, pos) in particle_sets::<D>(&mut rng) {
        let support = vec![0.0; pos.len()];
        for kind in TreeKind::ALL {
            for leaf_size in [1, 8, 16, 64] {
                let (tree, p, s) = build_tree(kind, &pos, &support, leaf_size);
                for (bname, b) in boundary_variants::<D>() {
                    let ctx = format!("{kind:?} D = {D}, {set}, leaf {leaf_size}, {bname}");
                    run_queries(&mut rng, &tree, &p, &s, &b, false, &mut tally, &ctx);
                }
            }
        }
    }
    assert_tally_meaningful(&tally, &format!("gather D = {D}"));
}

#[test]
fn gather_matches_brute_force_1d() {
    gather_matches_brute_force::<1>(11);
}

#[test]
fn gather_matches_brute_force_2d() {
    gather_matches_brute_force::<2>(12);
}

#[test]
fn gather_matches_brute_force_3d() {
    gather_matches_brute_force::<3>(13);
}

/// Random supports: most small, some large (as in a strongly varying density field).
fn random_supports(rng: &mut Rng, n: usize, lmin: f64) -> Vec<f64> {
    (0..n)
        .map(|_| {
            if rng.below(10) < 7 {
                lmin * rng.range(0.005, 0.05)
            } else {
                lmin * 0.3 * rng.uniform().powi(2)
            }
        })
        .collect()
}

fn gather_scatter_matches_brute_force<const D: usize>(seed: u64) {
    let mut rng = Rng::new(seed);
    let lmin = min_size::<D>();
    let mut tally = Tally::default();
    for (set, pos) in particle_sets::<D>(&mut rng) {
        let support = random_supports(&mut rng, pos.len(), lmin);
        for kind in TreeKind::ALL {
            for leaf_size in [1, 16, 64] {
                let (tree, p, s) = build_tree(kind, &pos, &support, leaf_size);
                for (bname, b) in boundary_variants::<D>() {
                    let ctx = format!(
                        "gather-scatter {kind:?} D = {D}, {set}, leaf {leaf_size}, {bname}"
                    );
                    run_queries(&mut rng, &tree, &p, &s, &b, true, &mut tally, &ctx);
                }
            }
        }
    }
    assert_tally_meaningful(&tally, &format!("gather-scatter D = {D}"));
}

#[test]
fn gather_scatter_matches_brute_force_1d() {
    gather_scatter_matches_brute_force::<1>(21);
}

#[test]
fn gather_scatter_matches_brute_force_2d() {
    gather_scatter_matches_brute_force::<2>(22);
}

#[test]
fn gather_scatter_matches_brute_force_3d() {
    gather_scatter_matches_brute_force::<3>(23);
}

/// Between rebuilds the tree is only re-stocked: after particles drift (and wrap) and their
/// supports change, the queries must still be exact with the old structure.
fn gather_exact_after_restock<const D: usize>(kind: TreeKind, seed: u64) {
    let mut rng = Rng::new(seed);
    let lmin = min_size::<D>();
    for (bname, b) in boundary_variants::<D>() {
        let pos = uniform_points::<D>(&mut rng, 1500);
        let support = random_supports(&mut rng, pos.len(), lmin);
        let (mut tree, mut p, mut s) = build_tree(kind, &pos, &support, 8);
        for x in p.iter_mut() {
            for k in 0..D {
                x[k] += 0.05 * lmin * rng.range(-1.0, 1.0);
            }
            wrap(x, &b);
        }
        for r in s.iter_mut() {
            *r *= rng.range(0.5, 2.0);
        }
        tree.restock(&p, &s);
        let mut tally = Tally::default();
        for use_support in [false, true] {
            let ctx = format!("restocked {kind:?} D = {D}, {bname}");
            run_queries(&mut rng, &tree, &p, &s, &b, use_support, &mut tally, &ctx);
        }
        assert_tally_meaningful(&tally, &format!("restocked {kind:?} D = {D}, {bname}"));
    }
}

#[test]
fn gather_exact_after_restock_all_dimensions() {
    for kind in TreeKind::ALL {
        gather_exact_after_restock::<1>(kind, 31);
        gather_exact_after_restock::<2>(kind, 32);
        gather_exact_after_restock::<3>(kind, 33);
    }
}

#[test]
fn empty_tree_visits_nothing() {
    for kind in TreeKind::ALL {
        let (tree, perm) = tree::build::<2>(kind, &[], 16);
        assert!(tree.nodes.is_empty() && tree.leaves.is_empty() && perm.is_empty());
        let b = boxed([Periodic; 2]);
        let mut visited = 0;
        tree.for_each_near_box(
            &Vector([0.0, 0.5]),
            &Vector([0.1, 0.6]),
            10.0,
            true,
            &[],
            &[],
            &b,
            |_| visited += 1,
        );
        assert_eq!(visited, 0, "{kind:?}");
    }
}

// ------------------------------------------------------------------------------------------
// Periodic wrap across opposite faces.
// ------------------------------------------------------------------------------------------

/// Slots (mapped back to the original particle indices) visited around the point `x`; every
/// tree kind must visit the same set.
fn near_point<const D: usize>(
    pos: &[Vector<D>],
    x: Vector<D>,
    radius: f64,
    b: &Boundary<D>,
) -> Vec<usize> {
    let support = vec![0.0; pos.len()];
    let mut found: Vec<Vec<usize>> = Vec::new();
    for kind in TreeKind::ALL {
        let (mut tree, perm) = tree::build(kind, pos, 1);
        let p: Vec<Vector<D>> = perm.iter().map(|&k| pos[k]).collect();
        tree.restock(&p, &support);
        let mut out = Vec::new();
        tree.for_each_near_box(&x, &x, radius, false, &p, &support, b, |s| {
            out.push(perm[s])
        });
        out.sort_unstable();
        if let Some(first) = found.first() {
            assert_eq!(&out, first, "{kind:?} differs from {:?}", TreeKind::ALL[0]);
        }
        found.push(out);
    }
    found.swap_remove(0)
}

#[test]
fn periodic_wrap_finds_particles_across_opposite_faces() {
    // 1D, unit box.
    let unit1 = |kind| Boundary {
        lo: Vector([0.0]),
        hi: Vector([1.0]),
        kind: [kind],
    };
    let pos1: Vec<Vector<1>> = [0.01, 0.99, 0.5, 0.3, 0.7, 0.2]
        .iter()
        .map(|&x| Vector([x]))
        .collect();
    let per = unit1(Periodic);
    assert_eq!(near_point(&pos1, Vector([0.01]), 0.05, &per), vec![0, 1]);
    assert_eq!(near_point(&pos1, Vector([0.99]), 0.05, &per), vec![0, 1]);
    // Exactly on the faces of the box.
    assert_eq!(near_point(&pos1, Vector([0.0]), 0.05, &per), vec![0, 1]);
    assert_eq!(near_point(&pos1, Vector([1.0]), 0.05, &per), vec![0, 1]);
    for kind in [Open, Mirror] {
        assert_eq!(
            near_point(&pos1, Vector([0.01]), 0.05, &unit1(kind)),
            vec![0]
        );
        assert_eq!(
            near_point(&pos1, Vector([0.99]), 0.05, &unit1(kind)),
            vec![1]
        );
    }
    assert_eq!(
        near_point(&pos1, Vector([0.01]), 0.05, &Boundary::open()),
        vec![0]
    );

    // 1D, a box not starting at zero: -0.98 and 2.98 are 0.04 apart across the faces.
    let shifted = Boundary {
        lo: Vector([-1.0]),
        hi: Vector([3.0]),
        kind: [Periodic],
    };
    let pos_s: Vec<Vector<1>> = [-0.98, 2.98, 1.0, 0.0, 2.0]
        .iter()
        .map(|&x| Vector([x]))
        .collect();
    assert_eq!(
        near_point(&pos_s, Vector([-0.98]), 0.05, &shifted),
        vec![0, 1]
    );
    assert_eq!(
        near_point(&pos_s, Vector([-0.98]), 0.039, &shifted),
        vec![0]
    );

    // 3D: opposite corners, edges and faces of the unit cube.
    let cube = |kind: [BoundaryKind; 3]| Boundary {
        lo: Vector([0.0; 3]),
        hi: Vector([1.0; 3]),
        kind,
    };
    let pos3 = vec![
        Vector([0.01, 0.01, 0.01]), // 0: corner
        Vector([0.99, 0.99, 0.99]), // 1: opposite corner, 0.0346 away through the wrap
        Vector([0.99, 0.01, 0.99]), // 2: wraps in x and z only
        Vector([0.01, 0.99, 0.01]), // 3: wraps in y only
        Vector([0.5, 0.5, 0.5]),
        Vector([0.5, 0.01, 0.01]),
        Vector([0.2, 0.7, 0.9]),
        Vector([0.97, 0.5, 0.02]),
    ];
    let c = Vector([0.01, 0.01, 0.01]);
    assert_eq!(
        near_point(&pos3, c, 0.05, &cube([Periodic; 3])),
        vec![0, 1, 2, 3]
    );
    assert_eq!(
        near_point(&pos3, c, 0.05, &cube([Periodic, Open, Periodic])),
        vec![0, 2]
    );
    assert_eq!(
        near_point(&pos3, c, 0.05, &cube([Open, Periodic, Open])),
        vec![0, 3]
    );
    assert_eq!(near_point(&pos3, c, 0.05, &cube([Open; 3])), vec![0]);
    assert_eq!(near_point(&pos3, c, 0.05, &Boundary::open()), vec![0]);
    // Radius just below the corner-to-corner distance sqrt(3) * 0.02.
    assert_eq!(
        near_point(&pos3, c, 0.034, &cube([Periodic; 3])),
        vec![0, 2, 3]
    );
}

#[test]
fn distance_functions_use_the_minimum_image() {
    let per = Boundary {
        lo: Vector([0.0]),
        hi: Vector([1.0]),
        kind: [Periodic],
    };
    let open = Boundary {
        kind: [Open],
        ..per
    };
    let close = |a: f64, b: f64| (a - b).abs() < 1e-14;
    // Point 0.01 to the box [0.9, 0.95]: 0.06 through the wrap, 0.89 directly.
    let p = Vector([0.01]);
    let (lo, hi) = (Vector([0.9]), Vector([0.95]));
    assert!(close(point_box_distance2(&p, &lo, &hi, &per), 0.06 * 0.06));
    assert!(close(point_box_distance2(&p, &lo, &hi, &open), 0.89 * 0.89));
    // Point 0.97 to the box [0.02, 0.1]: 0.05 through the wrap.
    let p = Vector([0.97]);
    let (lo, hi) = (Vector([0.02]), Vector([0.1]));
    assert!(close(point_box_distance2(&p, &lo, &hi, &per), 0.05 * 0.05));
    // Boxes [0, 0.02] and [0.97, 0.99]: 0.01 apart through the wrap, either order.
    let (alo, ahi) = (Vector([0.0]), Vector([0.02]));
    let (blo, bhi) = (Vector([0.97]), Vector([0.99]));
    assert!(close(box_box_distance2(&alo, &ahi, &blo, &bhi, &per), 1e-4));
    assert!(close(box_box_distance2(&blo, &bhi, &alo, &ahi, &per), 1e-4));
    assert!(close(
        box_box_distance2(&alo, &ahi, &blo, &bhi, &open),
        0.95 * 0.95
    ));
    // Overlapping boxes are at distance zero.
    let (clo, chi) = (Vector([0.01]), Vector([0.5]));
    assert_eq!(box_box_distance2(&alo, &ahi, &clo, &chi, &per), 0.0);
    // 2D with one periodic axis: the squared distance adds up per axis.
    let mixed = Boundary {
        lo: Vector([0.0, 0.0]),
        hi: Vector([1.0, 2.0]),
        kind: [Open, Periodic],
    };
    let d2 = point_box_distance2(
        &Vector([0.1, 1.95]),
        &Vector([0.3, 0.0]),
        &Vector([0.4, 0.02]),
        &mixed,
    );
    assert!(close(d2, 0.2 * 0.2 + 0.05 * 0.05), "d2 = {d2}");
}

// ------------------------------------------------------------------------------------------
// Tree invariants.
// ------------------------------------------------------------------------------------------

struct Shape {
    min_leaf_depth: usize,
    max_leaf_depth: usize,
}

/// Checks node `n`'s subtree; returns its node count. Common to all kinds: non-empty nodes,
/// leaves within the leaf size, first child right after its parent, 2+ children tiling the
/// parent's slots and linked by `next`, skip pointers past the subtree. Per kind: k-d and
/// octree cells are only split above the leaf size and their children are separated by an
/// axis plane (in storage order); k-d and nearest-neighbour trees are binary; octree nodes
/// have at most 2^D children.
fn check_subtree<const D: usize>(
    kind: TreeKind,
    tree: &Tree<D>,
    n: usize,
    depth: usize,
    leaf_size: usize,
    shape: &mut Shape,
    ctx: &str,
) -> usize {
    let node = tree.nodes[n];
    assert!(node.count >= 1, "{ctx}: node {n} is empty");
    let size = if node.is_leaf() {
        assert!(
            node.count as usize <= leaf_size,
            "{ctx}: leaf {n} holds {} > {leaf_size}",
            node.count
        );
        shape.min_leaf_depth = shape.min_leaf_depth.min(depth);
        shape.max_leaf_depth = shape.max_leaf_depth.max(depth);
        1
    } else {
        if kind != TreeKind::NearestNeighbour {
            assert!(
                node.count as usize > leaf_size,
                "{ctx}: node {n} was split with only {} particles",
                node.count
            );
        }
        // Depth-first storage: the first child follows its parent.
        assert_eq!(node.first_child as usize, n + 1, "{ctx}: node {n}");
        let mut size = 1;
        let mut c = node.first_child as usize;
        let mut slot = node.start;
        let mut children = Vec::new();
        loop {
            let child = tree.nodes[c];
            assert_eq!(child.start, slot, "{ctx}: children of {n} do not tile it");
            slot += child.count;
            let sub = check_subtree(kind, tree, c, depth + 1, leaf_size, shape, ctx);
            size += sub;
            children.push(c);
            if slot == node.start + node.count {
                break;
            }
            assert!(
                slot < node.start + node.count,
                "{ctx}: children overrun {n}"
            );
            c += sub;
        }
        assert!(children.len() >= 2, "{ctx}: node {n} has one child");
        match kind {
            TreeKind::Kd | TreeKind::NearestNeighbour => {
                assert_eq!(children.len(), 2, "{ctx}: node {n} not binary")
            }
            TreeKind::Octree => assert!(children.len() <= 1 << D, "{ctx}: node {n}"),
        }
        // A k-d split, or octants in order: some axis plane separates any two children.
        if kind != TreeKind::NearestNeighbour {
            for (i, &ca) in children.iter().enumerate() {
                for &cz in &children[i + 1..] {
                    let (a, z) = (tree.nodes[ca], tree.nodes[cz]);
                    assert!(
                        (0..D).any(|k| a.hi[k] <= z.lo[k]),
                        "{ctx}: children {ca} and {cz} of {n} are not separated by a plane"
                    );
                }
            }
        }
        // Each child's skip pointer leads to its next sibling, the last one's past the parent.
        for w in children.windows(2) {
            assert_eq!(tree.nodes[w[0]].next as usize, w[1], "{ctx}: sibling link");
        }
        let last = tree.nodes[*children.last().unwrap()];
        assert_eq!(last.next, node.next, "{ctx}: last child of {n}");
        size
    };
    // The skip pointer jumps exactly past the subtree.
    let after = n + size;
    let expected = if after == tree.nodes.len() {
        NONE
    } else {
        after as u32
    };
    assert_eq!(node.next, expected, "{ctx}: skip pointer of node {n}");
    size
}

fn check_tree_invariants<const D: usize>(
    kind: TreeKind,
    rng: &mut Rng,
    pos: &[Vector<D>],
    leaf_size: usize,
) {
    let n = pos.len();
    let ctx = format!("{kind:?} D = {D}, N = {n}, leaf {leaf_size}");
    let support: Vec<f64> = (0..n).map(|_| rng.range(0.0, 0.1)).collect();
    let (mut tree, perm) = tree::build(kind, pos, leaf_size);
    let leaf_size = leaf_size.max(1);

    // The permutation is a permutation.
    assert_eq!(perm.len(), n, "{ctx}");
    let mut hit = vec![false; n];
    for &k in &perm {
        assert!(!hit[k], "{ctx}: {k} twice in perm");
        hit[k] = true;
    }
    let p: Vec<Vector<D>> = perm.iter().map(|&k| pos[k]).collect();
    let s: Vec<f64> = perm.iter().map(|&k| support[k]).collect();
    tree.restock(&p, &s);
    if n == 0 {
        assert!(tree.nodes.is_empty() && tree.leaves.is_empty(), "{ctx}");
        return;
    }
    let root = tree.nodes[0];
    assert_eq!((root.start, root.count), (0, n as u32), "{ctx}: root");

    // The stackless walk (descend into every node) visits every node once, in storage order.
    let mut order = Vec::new();
    let mut k = 0u32;
    while k != NONE {
        order.push(k as usize);
        assert!(order.len() <= tree.nodes.len(), "{ctx}: walk does not end");
        let node = &tree.nodes[k as usize];
        k = if node.is_leaf() {
            node.next
        } else {
            node.first_child
        };
    }
    assert_eq!(order, (0..tree.nodes.len()).collect::<Vec<_>>(), "{ctx}");

    // Structure, skip pointers, leaf sizes, balance.
    let mut shape = Shape {
        min_leaf_depth: usize::MAX,
        max_leaf_depth: 0,
    };
    let total = check_subtree(kind, &tree, 0, 0, leaf_size, &mut shape, &ctx);
    assert_eq!(total, tree.nodes.len(), "{ctx}: unreachable nodes");
    // Smallest k with N <= leaf_size * 2^k, i.e. ceil(log2(N / leaf_size)) (0 if N <= leaf).
    let mut kmin = 0;
    while leaf_size << kmin < n {
        kmin += 1;
    }
    match kind {
        TreeKind::Kd => {
            assert!(
                shape.max_leaf_depth <= kmin + 2,
                "{ctx}: depth {} > ceil(log2(N/leaf)) + 2 = {}",
                shape.max_leaf_depth,
                kmin + 2
            );
            // Median splits: all leaves within one level of each other.
            assert!(
                shape.max_leaf_depth - shape.min_leaf_depth <= 1,
                "{ctx}: leaf depths {}..{}",
                shape.min_leaf_depth,
                shape.max_leaf_depth
            );
        }
        TreeKind::NearestNeighbour => assert!(
            shape.max_leaf_depth <= 3 * kmin,
            "{ctx}: depth {} > 3 ceil(log2(N/leaf)) = {}",
            shape.max_leaf_depth,
            3 * kmin
        ),
        // The octree's depth follows the clustering, not N (checked in its unit tests).
        TreeKind::Octree => {}
    }

    // Leaves: exactly the leaf nodes, in slot order, tiling 0..N; every slot in one leaf.
    let leaf_nodes: Vec<u32> = (0..tree.nodes.len() as u32)
        .filter(|&i| tree.nodes[i as usize].is_leaf())
        .collect();
    assert_eq!(tree.leaves, leaf_nodes, "{ctx}: leaf list");
    let mut owner = vec![usize::MAX; n];
    let mut next_slot = 0;
    for &l in &tree.leaves {
        let node = tree.nodes[l as usize];
        assert_eq!(node.start as usize, next_slot, "{ctx}: leaves out of order");
        next_slot += node.count as usize;
        for slot in node.range() {
            assert_eq!(owner[slot], usize::MAX, "{ctx}: slot {slot} in two leaves");
            owner[slot] = l as usize;
        }
        // The k-d groups (also the nearest-neighbour tree's leaves) are balanced.
        if n > leaf_size && kind != TreeKind::Octree {
            assert!(
                node.count as usize >= leaf_size.div_ceil(2),
                "{ctx}: unbalanced leaf of {}",
                node.count
            );
        }
    }
    assert_eq!(next_slot, n, "{ctx}: leaves do not cover all slots");
    assert!(owner.iter().all(|&o| o != usize::MAX), "{ctx}");

    // Bounding boxes are the tight boxes of their particles; r_max is the largest support.
    for (i, node) in tree.nodes.iter().enumerate() {
        let mut lo = Vector::splat(f64::INFINITY);
        let mut hi = Vector::splat(f64::NEG_INFINITY);
        let mut r_max: f64 = 0.0;
        for slot in node.range() {
            assert!(
                (0..D).all(|k| node.lo[k] <= p[slot][k] && p[slot][k] <= node.hi[k]),
                "{ctx}: slot {slot} outside node {i}"
            );
            lo = lo.min(&p[slot]);
            hi = hi.max(&p[slot]);
            r_max = r_max.max(s[slot]);
        }
        assert_eq!(
            (node.lo, node.hi),
            (lo, hi),
            "{ctx}: node {i} box not tight"
        );
        assert_eq!(node.r_max, r_max, "{ctx}: node {i} r_max");
    }
}

fn tree_invariants<const D: usize>(seed: u64) {
    let mut rng = Rng::new(seed);
    let (lo, hi) = region::<D>();
    for kind in TreeKind::ALL {
        for n in [0, 1, 2, 3, 17, 100, 1000, 2000, 2049] {
            let sets = [
                uniform_points::<D>(&mut rng, n),
                clustered_points::<D>(&mut rng, n),
            ];
            for pos in &sets {
                for leaf_size in [0, 1, 8, 16, 64] {
                    check_tree_invariants(kind, &mut rng, pos, leaf_size);
                }
            }
        }
        for lattice in [LatticeKind::Cubic, LatticeKind::Hcp] {
            let pos = fill_box(lo, hi, [1000, 30, 10][D - 1], lattice);
            for leaf_size in [1, 8, 16, 64] {
                check_tree_invariants(kind, &mut rng, &pos, leaf_size);
            }
        }
    }
}

#[test]
fn tree_invariants_1d() {
    tree_invariants::<1>(41);
}

#[test]
fn tree_invariants_2d() {
    tree_invariants::<2>(42);
}

#[test]
fn tree_invariants_3d() {
    tree_invariants::<3>(43);
}

// ------------------------------------------------------------------------------------------
// Density loop.
// ------------------------------------------------------------------------------------------

/// The solver returns h accurate to its tolerance; 1e-12 leaves room under the 1e-10 checks.
const SETTINGS: DensitySettings = DensitySettings {
    eta: 1.2,
    tolerance: 1e-12,
    max_iterations: 100,
    velocity_gradient: false,
    h_from_weight: false,
};

/// Builds the particle store, the tree (leaf size 16) and runs the density loop. The store is
/// left in tree order; the returned sums are per slot.
fn run_density<K: Kernel, const D: usize>(
    kind: TreeKind,
    pos: &[Vector<D>],
    vel: &[Vector<D>],
    mass: &[f64],
    h0: &[f64],
    b: &Boundary<D>,
) -> (Particles<D>, Vec<DensitySums<D>>) {
    let mut parts = Particles::<D>::with_capacity(pos.len());
    for i in 0..pos.len() {
        parts.push(i as u64, mass[i], pos[i], vel[i], 1.0, h0[i]);
    }
    let (mut tree, perm) = tree::build(kind, &parts.pos, 16);
    parts.permute(&perm);
    let supports: Vec<f64> = parts.h.iter().map(|h| K::SUPPORT * h).collect();
    tree.restock(&parts.pos, &supports);
    let mut out = Vec::new();
    density_loop::<K, D>(
        &tree, &parts, b, &SETTINGS, None, None, None, 0, 0.0, &mut out,
    )
    .expect("density loop failed");
    assert_eq!(out.len(), parts.len());
    (parts, out)
}

/// rho(h) / m on an infinite cubic lattice of spacing dx: sum over lattice vectors of W.
fn lattice_sum<K: Kernel, const D: usize>(h: f64, dx: f64) -> f64 {
    let kmax = (K::SUPPORT * h / dx).ceil() as i64 + 1;
    let mut sum = 0.0;
    let mut idx = [-kmax; D];
    loop {
        let r2: f64 = idx.iter().map(|&i| (i as f64 * dx).powi(2)).sum();
        sum += K::w::<D>(r2.sqrt(), h);
        // Odometer over [-kmax, kmax]^D.
        let mut k = 0;
        loop {
            if k == D {
                return sum;
            }
            idx[k] += 1;
            if idx[k] <= kmax {
                break;
            }
            idx[k] = -kmax;
            k += 1;
        }
    }
}

/// The self-consistent (h, rho) of an infinite cubic lattice, by bisection on
/// rho(h) = m (eta / h)^D.
fn lattice_solution<K: Kernel, const D: usize>(dx: f64, m: f64, eta: f64) -> (f64, f64) {
    let f = |h: f64| m * lattice_sum::<K, D>(h, dx) - m * (eta / h).powi(D as i32);
    let (mut a, mut z) = (0.5 * dx, 4.0 * dx);
    assert!(f(a) < 0.0 && f(z) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (a + z);
        if f(mid) < 0.0 {
            a = mid;
        } else {
            z = mid;
        }
    }
    let h = 0.5 * (a + z);
    (h, m * lattice_sum::<K, D>(h, dx))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A cubic lattice of spacing 1/nx filling the box [lo, lo + size] exactly.
fn lattice_case<const D: usize>(size: [f64; D], nx: usize) -> (Vec<Vector<D>>, Boundary<D>, f64) {
    let (lo, _) = region::<D>();
    let hi = lo + Vector(size);
    let pos = fill_box(lo, hi, nx, LatticeKind::Cubic);
    let dx = size[0] / nx as f64;
    // Equal spacing on every axis (fill_box rounds the counts on the other axes).
    for (k, len) in size.iter().enumerate() {
        let cells = len / dx;
        assert!(
            (cells - cells.round()).abs() < 1e-9,
            "axis {k}: {cells} cells"
        );
    }
    let expected_n: usize = (0..D).map(|k| (size[k] / dx).round() as usize).product();
    assert_eq!(pos.len(), expected_n);
    (
        pos,
        Boundary {
            lo,
            hi,
            kind: [Periodic; D],
        },
        dx,
    )
}

fn periodic_lattice_density<const D: usize>(
    kind: TreeKind,
    size: [f64; D],
    nx: usize,
    max_dev: f64,
) {
    let (pos, b, dx) = lattice_case(size, nx);
    let n = pos.len();
    let rho0 = 1.0;
    let m = rho0 * dx.powi(D as i32);
    let (h_lat, rho_lat) = lattice_solution::<M4, D>(dx, m, SETTINGS.eta);
    let dev = rho_lat / rho0 - 1.0;
    println!(
        "D = {D}: lattice rho / rho0 - 1 = {dev:.3e}, h / dx = {:.6}",
        h_lat / dx
    );
    assert!(dev.abs() < max_dev, "lattice deviation {dev}");

    let vel = vec![Vector::zero(); n];
    let mass = vec![m; n];
    let mut rng = Rng::new(51);
    // Initial guesses: too small (the gather radius must grow), too large, and scattered.
    let guesses: [Vec<f64>; 3] = [
        vec![0.6 * dx; n],
        vec![2.5 * dx; n],
        (0..n).map(|_| rng.range(0.5, 3.0) * dx).collect(),
    ];
    for h0 in guesses.iter() {
        let (parts, sums) = run_density::<M4, D>(kind, &pos, &vel, &mass, h0, &b);
        let (h_ref, rho_ref) = (sums[0].h, sums[0].rho);
        for (i, d) in sums.iter().enumerate() {
            // Uniform across the lattice, including across the periodic faces.
            assert!(rel(d.h, h_ref) < 1e-10, "slot {i}: h {} vs {h_ref}", d.h);
            assert!(
                rel(d.rho, rho_ref) < 1e-10,
                "slot {i}: rho {} vs {rho_ref}",
                d.rho
            );
            // The lattice solution computed independently, and the h-rho relation.
            assert!(
                rel(d.rho, rho_lat) < 1e-9,
                "slot {i}: rho {} vs {rho_lat}",
                d.rho
            );
            assert!(rel(d.h, h_lat) < 1e-9, "slot {i}: h {} vs {h_lat}", d.h);
            let h_of_rho = SETTINGS.eta * (m / d.rho).powf(1.0 / D as f64);
            assert!(
                rel(d.h, h_of_rho) < 1e-9,
                "slot {i}: h {} vs {h_of_rho}",
                d.h
            );
            assert!(rel(d.rho, rho0) < max_dev, "slot {i}: rho {}", d.rho);
            assert_eq!(d.div_v_sum, 0.0);
        }
        // Neighbour counts against brute force (minimum image), for a sample of particles.
        for i in (0..n).step_by(7) {
            let support = M4::SUPPORT * sums[i].h;
            let count = (0..n)
                .filter(|&j| brute_sep(&parts.pos[i], &parts.pos[j], &b).norm() < support)
                .count();
            assert_eq!(sums[i].neighbours as usize, count, "slot {i}");
        }
    }
}

#[test]
fn density_on_periodic_lattice_2d() {
    // The M4 lattice sum at h = 1.2 dx differs from the continuum density by -0.06% in 2D and
    // +0.04% in 3D (printed); the engine must reproduce the lattice value itself to 1e-9.
    for kind in TreeKind::ALL {
        periodic_lattice_density::<2>(kind, [1.0, 1.5], 24, 0.01);
    }
}

#[test]
fn density_on_periodic_lattice_3d() {
    for kind in TreeKind::ALL {
        periodic_lattice_density::<3>(kind, [1.0, 1.0, 1.25], 12, 0.01);
    }
}

// ------------------------------------------------------------------------------------------
// Mirror images.
// ------------------------------------------------------------------------------------------

/// On a cubic lattice whose first and last points are half a spacing from the walls, mirror
/// images continue the lattice exactly: every particle, at walls, edges and corners alike,
/// must get the density of the infinite lattice. With open walls instead, the particles on the
/// wall face must be clearly short of it.
fn mirror_lattice<const D: usize>(
    tree_kind: TreeKind,
    size: [f64; D],
    nx: usize,
    mirror: [BoundaryKind; D],
) {
    let (pos, mut b, dx) = lattice_case(size, nx);
    let n = pos.len();
    let m = dx.powi(D as i32);
    let (_, rho_lat) = lattice_solution::<M4, D>(dx, m, SETTINGS.eta);
    let vel = vec![Vector::zero(); n];
    let mass = vec![m; n];
    let h0 = vec![1.2 * dx; n];

    b.kind = mirror;
    let (parts, sums) = run_density::<M4, D>(tree_kind, &pos, &vel, &mass, &h0, &b);
    for (i, d) in sums.iter().enumerate() {
        assert!(
            rel(d.rho, rho_lat) < 1e-6,
            "{tree_kind:?} {mirror:?}: particle at {:?} has rho {} vs lattice {rho_lat}",
            parts.pos[i],
            d.rho
        );
    }

    // The same with the mirror walls open: particles in the first layer along x lose
    // neighbours.
    let mut open = mirror;
    for kind in open.iter_mut() {
        if *kind == Mirror {
            *kind = Open;
        }
    }
    b.kind = open;
    let (parts, sums) = run_density::<M4, D>(tree_kind, &pos, &vel, &mass, &h0, &b);
    let mut edge = 0;
    for (i, d) in sums.iter().enumerate() {
        let x = parts.pos[i];
        let near_wall = (0..D).any(|k| mirror[k] == Mirror && x[k] - b.lo[k] < dx);
        if near_wall {
            edge += 1;
            let deficit = 1.0 - d.rho / rho_lat;
            assert!(
                deficit > 0.1,
                "{tree_kind:?} {open:?}: edge particle at {x:?} has rho {} vs {rho_lat}",
                d.rho
            );
        }
    }
    assert!(edge > 0);
}

#[test]
fn mirror_images_continue_the_lattice_1d() {
    for kind in TreeKind::ALL {
        mirror_lattice::<1>(kind, [1.0], 40, [Mirror]);
    }
}

#[test]
fn mirror_images_continue_the_lattice_2d() {
    for kind in TreeKind::ALL {
        mirror_lattice::<2>(kind, [1.0, 1.5], 20, [Mirror, Periodic]);
        // Corners need the double reflection.
        mirror_lattice::<2>(kind, [1.0, 1.5], 20, [Mirror, Mirror]);
    }
}

#[test]
fn mirror_images_continue_the_lattice_3d() {
    // Corners need the triple reflection.
    for kind in TreeKind::ALL {
        mirror_lattice::<3>(kind, [1.0, 1.0, 1.2], 10, [Mirror; 3]);
        mirror_lattice::<3>(kind, [1.0, 1.0, 1.2], 10, [Mirror, Periodic, Mirror]);
    }
}

// ------------------------------------------------------------------------------------------
// Density loop on random particles against brute-force kernel sums over all images.
// ------------------------------------------------------------------------------------------

/// All mirror images of `x` (itself included) with their velocities.
fn images<const D: usize>(
    x: &Vector<D>,
    v: &Vector<D>,
    b: &Boundary<D>,
) -> Vec<(Vector<D>, Vector<D>)> {
    let mut out = vec![(*x, *v)];
    for k in 0..D {
        if b.kind[k] != Mirror {
            continue;
        }
        let mut more = Vec::new();
        for (y, w) in &out {
            for wall in [b.lo[k], b.hi[k]] {
                let (mut y2, mut w2) = (*y, *w);
                y2[k] = 2.0 * wall - y[k];
                w2[k] = -w[k];
                more.push((y2, w2));
            }
        }
        out.extend(more);
    }
    out
}

/// Returns the number of (particle, mirror image) pairs within a support, which the caller
/// checks so that the walls are really exercised.
fn density_matches_brute_force<const D: usize>(
    tree_kind: TreeKind,
    kinds: [BoundaryKind; D],
    n: usize,
    seed: u64,
) -> usize {
    let mut rng = Rng::new(seed);
    let b = boxed(kinds);
    let mut pos = uniform_points::<D>(&mut rng, n);
    // A denser layer at every mirror wall (h then varies, and the walls see many pairs).
    for x in pos.iter_mut().step_by(5) {
        for k in 0..D {
            if kinds[k] == Mirror && rng.below(2) == 0 {
                let l = b.hi[k] - b.lo[k];
                let depth = 0.03 * l * rng.uniform();
                x[k] = if rng.below(2) == 0 {
                    b.lo[k] + depth
                } else {
                    b.hi[k] - depth
                };
            }
        }
    }
    let vel: Vec<Vector<D>> = (0..n)
        .map(|_| {
            let mut v = Vector::zero();
            for k in 0..D {
                v[k] = rng.range(-1.0, 1.0);
            }
            v
        })
        .collect();
    let volume: f64 = (0..D).map(|k| b.hi[k] - b.lo[k]).product();
    let m_mean = volume / n as f64;
    let mass: Vec<f64> = (0..n).map(|_| m_mean * rng.range(0.5, 1.5)).collect();
    let h0: Vec<f64> = (0..n)
        .map(|_| rng.range(0.7, 1.5) * SETTINGS.eta * m_mean.powf(1.0 / D as f64))
        .collect();
    let (parts, sums) = run_density::<M4, D>(tree_kind, &pos, &vel, &mass, &h0, &b);

    let all_images: Vec<Vec<(Vector<D>, Vector<D>)>> = (0..n)
        .map(|j| images(&parts.pos[j], &parts.vel[j], &b))
        .collect();
    let mut wall_pairs = 0;
    for (i, d) in sums.iter().enumerate() {
        let (xi, vi, h) = (parts.pos[i], parts.vel[i], d.h);
        let (mut rho, mut dwdh, mut div, mut count) = (0.0, 0.0, 0.0, 0u32);
        for (j, imgs) in all_images.iter().enumerate() {
            for (k, (xj, vj)) in imgs.iter().enumerate() {
                let dx = brute_sep(&xi, xj, &b);
                let r = dx.norm();
                if r < M4::SUPPORT * h {
                    count += 1;
                    if k > 0 {
                        wall_pairs += 1;
                    }
                    rho += parts.mass[j] * M4::w::<D>(r, h);
                    dwdh += parts.mass[j] * M4::dw_dh::<D>(r, h);
                    if r > 0.0 {
                        div += parts.mass[j] * (*vj - vi).dot(&dx) * M4::dw_dr::<D>(r, h) / r;
                    }
                }
            }
        }
        let ctx = format!("{tree_kind:?} {kinds:?}, slot {i} at {xi:?}");
        assert_eq!(d.neighbours, count, "{ctx}: neighbour count");
        assert!(rel(d.rho, rho) < 1e-10, "{ctx}: rho {} vs {rho}", d.rho);
        assert!(
            (d.dw_dh - dwdh).abs() < 1e-9 * dwdh.abs().max(rho / h),
            "{ctx}: dW/dh {} vs {dwdh}",
            d.dw_dh
        );
        let div_scale: f64 = rho / h;
        assert!(
            (d.div_v_sum - div).abs() < 1e-9 * div_scale,
            "{ctx}: div {} vs {div}",
            d.div_v_sum
        );
        let h_of_rho = SETTINGS.eta * (parts.mass[i] / d.rho).powf(1.0 / D as f64);
        assert!(rel(h, h_of_rho) < 1e-8, "{ctx}: h {h} vs {h_of_rho}");
    }
    let h_min = sums.iter().map(|d| d.h).fold(f64::INFINITY, f64::min);
    let h_max = sums.iter().map(|d| d.h).fold(0.0, f64::max);
    println!("{tree_kind:?} {kinds:?}: {wall_pairs} image pairs, h in {h_min:.3e}..{h_max:.3e}");
    wall_pairs
}

#[test]
fn density_matches_brute_force_with_images() {
    for kind in TreeKind::ALL {
        // In 1D only ~2 eta particles lie within a support of a wall whatever N: several seeds.
        let pairs: usize = (600..606)
            .map(|seed| density_matches_brute_force::<1>(kind, [Mirror], 300, seed))
            .sum();
        assert!(pairs >= 10, "1D: only {pairs} image pairs");
        density_matches_brute_force::<1>(kind, [Periodic], 300, 62);
        let pairs = density_matches_brute_force::<2>(kind, [Mirror, Periodic], 700, 63);
        assert!(pairs >= 300, "2D: only {pairs} image pairs");
        let pairs = density_matches_brute_force::<2>(kind, [Mirror, Mirror], 700, 64);
        assert!(pairs >= 300, "2D: only {pairs} image pairs");
        density_matches_brute_force::<2>(kind, [Open, Periodic], 700, 65);
        let pairs = density_matches_brute_force::<3>(kind, [Mirror, Periodic, Mirror], 900, 66);
        assert!(pairs >= 300, "3D: only {pairs} image pairs");
        density_matches_brute_force::<3>(kind, [Periodic; 3], 900, 67);
    }
}

/// The velocity-gradient sums (`DensitySettings::velocity_gradient`) against brute force over
/// every periodic and mirror image: dv = sum_j m_j (v_j - v_i) (x) grad_i W,
/// dx = sum_j m_j (x_j - x_i) (x) grad_i W and sum_j m_j sign(div v_j) W_ij; and, on an open
/// random distribution, dv dx^-1 recovers a linear velocity field v = A x exactly at every
/// particle (edge particles included: the correction holds for any neighbour set).
fn gradient_sums_match_brute_force<const D: usize>(kinds: [BoundaryKind; D], n: usize, seed: u64) {
    let mut rng = Rng::new(seed);
    let settings = DensitySettings {
        velocity_gradient: true,
        ..SETTINGS
    };
    for linear in [false, true] {
        let b = if linear {
            Boundary::<D>::open()
        } else {
            boxed(kinds)
        };
        let pos = uniform_points::<D>(&mut rng, n);
        let mut a = [[0.0; D]; D];
        for row in a.iter_mut() {
            for x in row.iter_mut() {
                *x = rng.range(-1.0, 1.0);
            }
        }
        let volume: f64 = {
            let (lo, hi) = region::<D>();
            (0..D).map(|k| hi[k] - lo[k]).product()
        };
        let m_mean = volume / n as f64;
        let mut parts = Particles::<D>::with_capacity(n);
        for (i, x) in pos.iter().enumerate() {
            let v = if linear {
                Vector::from_fn(|r| (0..D).map(|c| a[r][c] * x[c]).sum())
            } else {
                Vector::from_fn(|_| rng.range(-1.0, 1.0))
            };
            let h = rng.range(0.7, 1.5) * SETTINGS.eta * m_mean.powf(1.0 / D as f64);
            parts.push(i as u64, m_mean * rng.range(0.5, 1.5), *x, v, 1.0, h);
            parts.div_v[i] = [-1.0, 0.0, 2.0][rng.below(3)];
        }
        let (mut tree, perm) = tree::build(TreeKind::Kd, &parts.pos, 16);
        parts.permute(&perm);
        let supports: Vec<f64> = parts.h.iter().map(|h| M4::SUPPORT * h).collect();
        tree.restock(&parts.pos, &supports);
        let mut sums = Vec::new();
        density_loop::<M4, D>(
            &tree, &parts, &b, &settings, None, None, None, 0, 0.0, &mut sums,
        )
        .expect("density loop");
        let all_images: Vec<Vec<(Vector<D>, Vector<D>)>> = (0..n)
            .map(|j| images(&parts.pos[j], &parts.vel[j], &b))
            .collect();
        let mut singular = 0;
        for (i, d) in sums.iter().enumerate() {
            let (xi, vi, h) = (parts.pos[i], parts.vel[i], d.h);
            let ctx = format!("{kinds:?} linear {linear}, slot {i}");
            if linear {
                // A Poisson distribution has the odd isolated close pair whose h-rho solution
                // has one neighbour: its correction matrix is singular (the switches then
                // fall back to the plain estimate).
                let Some(inv) = d.dx.inverse() else {
                    singular += 1;
                    continue;
                };
                let g = d.dv * inv;
                for r in 0..D {
                    for c in 0..D {
                        assert!((g[(r, c)] - a[r][c]).abs() < 1e-9, "{ctx}: {g:?} vs {a:?}");
                    }
                }
                continue;
            }
            let mut dv = [[0.0; D]; D];
            let mut dx = [[0.0; D]; D];
            let mut sign = 0.0;
            for (j, imgs) in all_images.iter().enumerate() {
                let sj = parts.div_v[j].signum() * (parts.div_v[j] != 0.0) as i32 as f64;
                for (xj, vj) in imgs {
                    let sep = brute_sep(&xi, xj, &b);
                    let r = sep.norm();
                    if r < M4::SUPPORT * h {
                        sign += parts.mass[j] * sj * M4::w::<D>(r, h);
                        if r > 0.0 {
                            let g = M4::dw_dr::<D>(r, h) / r;
                            for p in 0..D {
                                for q in 0..D {
                                    dv[p][q] += parts.mass[j] * (vj[p] - vi[p]) * sep[q] * g;
                                    dx[p][q] -= parts.mass[j] * sep[p] * sep[q] * g;
                                }
                            }
                        }
                    }
                }
            }
            let scale = d.rho / h;
            for p in 0..D {
                for q in 0..D {
                    assert!((d.dv[(p, q)] - dv[p][q]).abs() < 1e-9 * scale, "{ctx}: dv");
                    assert!((d.dx[(p, q)] - dx[p][q]).abs() < 1e-9 * d.rho, "{ctx}: dx");
                }
            }
            assert!(
                (d.sign_div_rho - sign).abs() < 1e-10 * d.rho,
                "{ctx}: sign sum"
            );
        }
        assert!(
            singular * 100 <= n,
            "{singular} of {n} singular correction matrices"
        );
    }
}

#[test]
fn velocity_gradient_sums_match_brute_force() {
    gradient_sums_match_brute_force::<1>([Mirror], 300, 70);
    gradient_sums_match_brute_force::<2>([Mirror, Periodic], 700, 71);
    gradient_sums_match_brute_force::<3>([Periodic, Mirror, Periodic], 900, 72);
}

// ------------------------------------------------------------------------------------------
// Build times (run by hand: cargo test --release --test integration neighbour_search:: -- --ignored).
// ------------------------------------------------------------------------------------------

/// Prints the build time of each tree kind for 1e5 and 1e6 uniform random 3D points at the
/// default leaf size and at leaf size 1 (best of three, single thread).
#[test]
#[ignore = "benchmark: tree build times at 1e5 and 1e6 points"]
fn tree_build_times() {
    let mut rng = Rng::new(99);
    for n in [100_000, 1_000_000] {
        let pos = uniform_points::<3>(&mut rng, n);
        for leaf_size in [tree::Params::default().leaf_size, 1] {
            for kind in TreeKind::ALL {
                let mut best = f64::INFINITY;
                let mut nodes = 0;
                for _ in 0..3 {
                    let t = std::time::Instant::now();
                    let (tree, perm) = tree::build(kind, &pos, leaf_size);
                    best = best.min(t.elapsed().as_secs_f64());
                    nodes = tree.nodes.len();
                    assert_eq!(perm.len(), n);
                }
                println!("N = {n:>8}, leaf {leaf_size:>2}: {kind:?} {best:.3} s ({nodes} nodes)");
            }
        }
    }
}
