//! Tree gravity against direct summation on a Plummer sphere: median and 99th-percentile
//! relative force errors and interactions per particle for every order and opening criterion.

use mithril::boundary::Boundary;
use mithril::gravity::solver::{Gravity, PlummerLaw};
use mithril::gravity::{Mac, Method, Order, Params};
use mithril::math::Vector;
use mithril::particles::Particles;
use mithril::tree::{self, Tree, TreeKind};

/// Plummer sphere positions, scale radius 1, by inverting M(r) = r^3 / (1 + r^2)^(3/2)
/// (Aarseth, Henon & Wielen 1974), truncated at r = 10; equal masses summing to 1.
fn plummer(n: usize, seed: u64) -> Particles<3> {
    let mut s = seed;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut p = Particles::with_capacity(n);
    while p.len() < n {
        let x = next().max(1e-12);
        let r = 1.0 / (x.powf(-2.0 / 3.0) - 1.0).sqrt();
        if r > 10.0 {
            continue;
        }
        let cos_t = 2.0 * next() - 1.0;
        let phi = 2.0 * std::f64::consts::PI * next();
        let sin_t = (1.0 - cos_t * cos_t).sqrt();
        let pos = Vector([r * sin_t * phi.cos(), r * sin_t * phi.sin(), r * cos_t]);
        p.push(
            p.len() as u64,
            1.0 / n as f64,
            pos,
            Vector::zero(),
            0.0,
            0.0,
        );
    }
    p
}

struct Setup {
    parts: Particles<3>,
    tree: Tree<3>,
    reference: Vec<Vector<3>>,
}

const EPS: f64 = 1e-3;

fn setup(n: usize, kind: TreeKind) -> Setup {
    let mut parts = plummer(n, 42);
    let (mut tree, perm) = tree::build(kind, &parts.pos, 32);
    parts.permute(&perm);
    tree.restock(&parts.pos, &vec![0.0; n]);
    let params = Params {
        enabled: true,
        method: Method::Direct,
        ..Params::default()
    };
    let mut direct = Gravity::new(params, PlummerLaw { eps2: EPS * EPS });
    direct.compute(&tree, &mut parts, &Boundary::open());
    let reference = parts.acc.clone();
    Setup {
        parts,
        tree,
        reference,
    }
}

/// (median, p99, interactions per particle) of the tree force.
fn measure(s: &Setup, order: Order, mac: Mac, theta: f64, tolerance: f64) -> (f64, f64, f64) {
    measure_with(s, Method::Tree, order, mac, theta, tolerance)
}

/// `measure` for a given method (`tree` or `fmm`); cell-cell interactions count as 1/N
/// interactions per particle each.
fn measure_with(
    s: &Setup,
    method: Method,
    order: Order,
    mac: Mac,
    theta: f64,
    tolerance: f64,
) -> (f64, f64, f64) {
    let mut parts = s.parts.clone();
    // The relative criteria use the previous |a|: the direct result's, as after a step.
    for a in parts.acc.iter_mut() {
        *a = Vector::zero();
    }
    let params = Params {
        enabled: true,
        method,
        multipole: order,
        mac,
        theta,
        tolerance,
        ..Params::default()
    };
    let mut g = Gravity::new(params, PlummerLaw { eps2: EPS * EPS });
    let t0 = std::time::Instant::now();
    let stats = g.compute(&s.tree, &mut parts, &Boundary::open());
    let secs = t0.elapsed().as_secs_f64();
    if std::env::var("MITHRIL_TIMING").is_ok() {
        println!(
            "  {:.3e} particles/s; per particle: {:.0} cell, {:.0} direct, {:.1} cell-cell",
            parts.len() as f64 / secs,
            stats.cell_interactions as f64 / parts.len() as f64,
            stats.particle_interactions as f64 / parts.len() as f64,
            stats.local_interactions as f64 / parts.len() as f64
        );
    }
    let mut err: Vec<f64> = (0..parts.len())
        .map(|i| (parts.acc[i] - s.reference[i]).norm() / s.reference[i].norm())
        .collect();
    err.sort_by(f64::total_cmp);
    let q = |f: f64| err[((err.len() - 1) as f64 * f) as usize];
    let n = parts.len();
    let per_particle = stats.per_particle(n) + stats.local_interactions as f64 / n as f64;
    (q(0.5), q(0.99), per_particle)
}

fn sweep(n: usize) {
    let s = setup(n, TreeKind::Kd);
    println!("N = {n}; order, mac, parameter, median error, p99 error, interactions/particle");
    let orders = [Order::Monopole, Order::Quadrupole, Order::Octupole];
    let mut table = Vec::new();
    for order in orders {
        for theta in [0.3, 0.4, 0.5, 0.6, 0.7, 0.8] {
            let (m, p, i) = measure(&s, order, Mac::Geometric, theta, 0.0);
            println!("{order:?} geometric theta={theta}: {m:.2e} {p:.2e} {i:.0}");
            table.push((order, Mac::Geometric, theta, m, p, i));
        }
        for mac in [Mac::SalmonWarren, Mac::Gadget] {
            for tol in [1e-5, 1e-4, 1e-3, 1e-2] {
                let (m, p, i) = measure(&s, order, mac, 0.5, tol);
                println!("{order:?} {mac:?} tol={tol:e}: {m:.2e} {p:.2e} {i:.0}");
                table.push((order, mac, tol, m, p, i));
            }
        }
    }
    // Requirement: quadrupole, geometric, theta = 0.5 reaches p99 <= 2e-3.
    let q05 = table
        .iter()
        .find(|t| t.0 == Order::Quadrupole && t.1 == Mac::Geometric && t.2 == 0.5)
        .unwrap();
    assert!(q05.4 <= 2e-3, "quadrupole theta = 0.5: p99 = {:.3e}", q05.4);
    // The GADGET criterion bounds each accepted cell's error relative to |a_old| by the
    // tolerance (Springel 2005, eq. 18): for tol = 1e-4 and 1e-3 the 99th percentile of the
    // total error stays within twice the tolerance for every order (measured at N = 1e4:
    // 5.2e-5 / 1.4e-3 monopole, 8.6e-6 / 2.7e-4 quadrupole, 5.7e-6 / 1.7e-4 octupole).
    for t in table
        .iter()
        .filter(|t| t.1 == Mac::Gadget && (t.2 == 1e-4 || t.2 == 1e-3))
    {
        assert!(
            t.4 <= 2.0 * t.2,
            "{:?} GADGET tol {:e}: p99 = {:.3e}",
            t.0,
            t.2,
            t.4
        );
    }
    // At equal accuracy, higher orders need fewer interactions: the cheapest geometric
    // setting reaching p99 <= 1e-3 for each order.
    let cheapest = |order: Order| {
        table
            .iter()
            .filter(|t| t.0 == order && t.1 == Mac::Geometric && t.4 <= 1e-3)
            .map(|t| t.5)
            .fold(f64::INFINITY, f64::min)
    };
    let (mono, quad, oct) = (
        cheapest(Order::Monopole),
        cheapest(Order::Quadrupole),
        cheapest(Order::Octupole),
    );
    println!(
        "interactions at p99 <= 1e-3: monopole {mono:.0}, quadrupole {quad:.0}, octupole {oct:.0}"
    );
    assert!(
        quad.min(oct) < mono,
        "higher orders should be cheaper at equal accuracy"
    );
}

/// The octree and the nearest-neighbour tree serve the same walk: quadrupole, theta = 0.5
/// meets the same p99 bound on each.
#[test]
fn every_tree_kind_gives_accurate_forces() {
    for kind in [TreeKind::Octree, TreeKind::NearestNeighbour] {
        let s = setup(10_000, kind);
        let (m, p, i) = measure(&s, Order::Quadrupole, Mac::Geometric, 0.5, 0.0);
        println!("{kind:?}: median {m:.2e}, p99 {p:.2e}, {i:.0} interactions/particle");
        assert!(p <= 2e-3, "{kind:?}: p99 = {p:.3e}");
    }
}

/// The cell-cell walk (`fmm`) against direct summation, beside the particle-cell walk at the
/// same opening angle: its errors fall with theta as the expansion orders say, and stay within
/// a few times the particle-cell walk's (whose targets are points, not boxes).
#[test]
fn fmm_forces_match_direct_summation() {
    let s = setup(10_000, TreeKind::Kd);
    for order in [Order::Monopole, Order::Quadrupole, Order::Octupole] {
        let mut p99 = Vec::new();
        for theta in [0.3, 0.5] {
            let (m, p, i) = measure_with(&s, Method::Fmm, order, Mac::Geometric, theta, 0.0);
            let (mt, pt, it) = measure(&s, order, Mac::Geometric, theta, 0.0);
            println!(
                "{order:?} theta = {theta}: fmm median {m:.2e} p99 {p:.2e} ({i:.0} interactions), \
                 tree {mt:.2e} {pt:.2e} ({it:.0})"
            );
            assert!(
                p <= 2.0 * pt,
                "{order:?} theta = {theta}: fmm p99 {p:.3e} vs tree {pt:.3e}"
            );
            p99.push(p);
        }
        assert!(
            p99[0] < p99[1] / 5.0,
            "{order:?}: p99 should fall steeply with theta: {p99:?}"
        );
        if order == Order::Quadrupole {
            assert!(
                p99[1] <= 2e-3,
                "quadrupole theta = 0.5: p99 = {:.3e}",
                p99[1]
            );
        }
    }
}

#[test]
fn tree_force_accuracy_plummer_1e4() {
    sweep(10_000);
}

/// Long tier: `cargo test --release -- --ignored`.
#[test]
#[ignore = "long tier: N = 1e5 force accuracy sweep"]
fn tree_force_accuracy_plummer_1e5() {
    sweep(100_000);
}

/// The unit cube, periodic on every axis.
fn unit_periodic_box() -> Boundary<3> {
    use mithril::boundary::BoundaryKind;
    let mut b = Boundary::<3>::open();
    b.lo = Vector([0.0; 3]);
    b.hi = Vector([1.0; 3]);
    b.kind = [BoundaryKind::Periodic; 3];
    b
}

/// Half the particles uniform in the unit cube, half in a Gaussian clump (sigma 0.08 about
/// (0.3, 0.6, 0.5)) wrapped into it; equal masses summing to 1.
fn clumped_box(n: usize, seed: u64) -> Particles<3> {
    let mut s = seed;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut parts = Particles::<3>::with_capacity(n);
    for i in 0..n {
        let pos = if i % 2 == 0 {
            Vector([next(), next(), next()])
        } else {
            let g = |u: f64, v: f64| {
                (-2.0 * u.max(1e-300).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            };
            Vector([
                (0.3 + 0.08 * g(next(), next())).rem_euclid(1.0),
                (0.6 + 0.08 * g(next(), next())).rem_euclid(1.0),
                (0.5 + 0.08 * g(next(), next())).rem_euclid(1.0),
            ])
        };
        parts.push(i as u64, 1.0 / n as f64, pos, Vector::zero(), 0.0, 0.0);
    }
    parts
}

/// Periodic gravity: the tree (multipoles at each source's image nearest the target's Ewald grid
/// centre, plus the correction from the grid's local expansions) against direct summation with
/// the exact per-pair Ewald correction, on a clustered distribution in a periodic unit cube.
#[test]
fn periodic_tree_matches_periodic_direct() {
    let n = 4096;
    let b = unit_periodic_box();
    let mut parts = clumped_box(n, 7);
    let (mut tree, perm) = tree::build(TreeKind::Kd, &parts.pos, 16);
    parts.permute(&perm);
    tree.restock(&parts.pos, &vec![0.0; n]);
    let base = Params {
        enabled: true,
        ..Params::default()
    };
    let mut reference = parts.clone();
    let mut direct = Gravity::new(
        Params {
            method: Method::Direct,
            ..base.clone()
        },
        PlummerLaw { eps2: EPS * EPS },
    );
    direct.compute(&tree, &mut reference, &b);
    // The cell-cell walk (`fmm`) takes the same minimum images and the same correction; it
    // needs a smaller opening angle for the same error (its targets are boxes, not points).
    for (method, theta) in [(Method::Tree, 0.4), (Method::Fmm, 0.3)] {
        let mut p99s = Vec::new();
        for order in [Order::Monopole, Order::Quadrupole, Order::Octupole] {
            let mut p = parts.clone();
            let mut g = Gravity::new(
                Params {
                    method,
                    multipole: order,
                    theta,
                    ..base.clone()
                },
                PlummerLaw { eps2: EPS * EPS },
            );
            g.compute(&tree, &mut p, &b);
            let mut err: Vec<f64> = (0..n)
                .map(|i| (p.acc[i] - reference.acc[i]).norm() / reference.acc[i].norm())
                .collect();
            err.sort_by(f64::total_cmp);
            let (med, p99) = (err[n / 2], err[n * 99 / 100]);
            let dphi = (0..n)
                .map(|i| (p.gravity.potential[i] - reference.gravity.potential[i]).abs())
                .fold(0.0, f64::max);
            println!(
                "periodic {method:?} {order:?}: median {med:.2e}, p99 {p99:.2e}, max |dphi| {dphi:.2e}"
            );
            // Measured 2.3e-3, 2.4e-4, 6.0e-5 (the walk; fmm 1.3e-3, 1.05e-4, 2.4e-5), with the
            // grid's own error about 7e-6 of the largest correction: each order gains as in
            // open boxes, which needs
            // the correction expanded to the same order (a monopole-only Ewald term, as in
            // GANDALF, would cap the octupole at the quadrupole's error).
            let bound = match order {
                Order::Monopole => 5e-3,
                Order::Quadrupole => 1e-3,
                Order::Octupole => 2.5e-4,
            };
            assert!(
                p99 < bound,
                "{method:?} {order:?}: p99 {p99:.3e} >= {bound:e}"
            );
            p99s.push(p99);
        }
        assert!(p99s[2] < 0.5 * p99s[1] && p99s[1] < 0.5 * p99s[0]);
    }
    // Without the correction the minimum-image force alone is far off.
    let mut p = parts.clone();
    let mut g = Gravity::new(base.clone(), PlummerLaw { eps2: EPS * EPS });
    g.compute(&tree, &mut p, &Boundary::open());
    let mut wrong = 0;
    for i in 0..n {
        if (p.acc[i] - reference.acc[i]).norm() > 0.05 * reference.acc[i].norm() {
            wrong += 1;
        }
    }
    assert!(
        wrong > n / 4,
        "an open-box evaluation should miss the periodic force"
    );
}

/// Periodic gravity at N = 65536 on the clumped distribution, against direct summation with the
/// table's Ewald correction per pair at a sample of 400 particles, with the bounds of the
/// N = 4096 test. Measured: quadrupole p99 5.6e-4, octupole 1.3e-4; the correction takes 0.04-0.05
/// s (and 0.3-0.5 s once to set up the grid) against the walk's 5-6 s on two threads, where the
/// per-group expansions it replaced took 20-30 s (5.7e-4 and 1.3e-4). Long tier, about 20 s
/// on two threads: `cargo test --release -- --ignored periodic_tree_with`.
#[test]
#[ignore = "long tier: N = 65536 periodic gravity, about 20 seconds"]
fn periodic_tree_with_expanded_correction_matches_sampled_direct_sum() {
    use mithril::gravity::ewald::Ewald;
    let n = 65536;
    let b = unit_periodic_box();
    let mut parts = clumped_box(n, 11);
    let (mut tree, perm) = tree::build(TreeKind::Kd, &parts.pos, 16);
    parts.permute(&perm);
    tree.restock(&parts.pos, &vec![0.0; n]);
    let sample: Vec<usize> = (0..400).map(|k| (k * 7919 * 13) % n).collect();
    let ewald = Ewald::new(1.0, 1);
    let reference: Vec<Vector<3>> = sample
        .iter()
        .map(|&i| {
            let xi = parts.pos[i];
            let mut acc = Vector::<3>::zero();
            for j in 0..n {
                if j == i {
                    continue;
                }
                let dx = ewald.wrap(xi - parts.pos[j]);
                let r2 = dx.norm2() + EPS * EPS;
                let t = ewald.eval(dx);
                acc -= (dx / (r2 * r2.sqrt()) + Vector(t.d1)) * parts.mass[j];
            }
            acc
        })
        .collect();
    for (order, bound) in [(Order::Quadrupole, 1e-3), (Order::Octupole, 2.5e-4)] {
        let mut p = parts.clone();
        let mut g = Gravity::new(
            Params {
                enabled: true,
                multipole: order,
                theta: 0.4,
                ..Params::default()
            },
            PlummerLaw { eps2: EPS * EPS },
        );
        let stats = g.compute(&tree, &mut p, &b);
        let mut err: Vec<f64> = sample
            .iter()
            .zip(&reference)
            .map(|(&i, r)| (p.acc[i] - *r).norm() / r.norm())
            .collect();
        err.sort_by(f64::total_cmp);
        let (med, p99) = (err[err.len() / 2], err[err.len() * 99 / 100]);
        println!(
            "periodic {order:?}, N = {n}: median {med:.2e}, p99 {p99:.2e}; Ewald {:.3} s of \
             walk {:.3} s, {} of {n} particles from the grid's expansions",
            stats.seconds_ewald, stats.seconds_walk, stats.ewald_expanded
        );
        assert!(p99 < bound, "{order:?}: p99 {p99:.3e} >= {bound:e}");
        assert!(
            stats.ewald_expanded as usize > n / 2,
            "only {} particles took the expansion",
            stats.ewald_expanded
        );
    }
}

/// Newton's third law: direct summation conserves momentum to round-off (sum_i m_i a_i = 0);
/// the tree does not (cell-particle interactions are not pairwise symmetric) and its net
/// force is reported against the sum of |m_i a_i|.
#[test]
fn momentum_direct_exact_tree_reported() {
    let s = setup(10_000, TreeKind::Kd);
    let net = |acc: &[Vector<3>], p: &Particles<3>| {
        let mut sum = Vector::<3>::zero();
        let mut scale = 0.0;
        for (a, m) in acc.iter().zip(&p.mass) {
            sum += *a * *m;
            scale += m * a.norm();
        }
        sum.norm() / scale
    };
    let direct = net(&s.reference, &s.parts);
    println!("net force / sum |m a|: direct {direct:.2e}");
    assert!(direct < 1e-13, "direct summation: {direct:e}");
    for order in [Order::Monopole, Order::Quadrupole, Order::Octupole] {
        let mut parts = s.parts.clone();
        parts.acc.iter_mut().for_each(|a| *a = Vector::zero());
        let params = Params {
            enabled: true,
            multipole: order,
            theta: 0.5,
            ..Params::default()
        };
        let mut g = Gravity::new(params, PlummerLaw { eps2: EPS * EPS });
        g.compute(&s.tree, &mut parts, &Boundary::open());
        let tree = net(&parts.acc, &parts);
        println!("net force / sum |m a|: tree {order:?} theta 0.5 {tree:.2e}");
        // Bounded by the force error itself (median ~1e-4 .. 1e-3 here).
        assert!(tree < 1e-3, "{order:?}: {tree:e}");
    }
}

/// Block timesteps evaluate gravity for the active particles only (`Gravity::compute_active`):
/// every particle stays a source, active ones get exactly what a full evaluation gives them
/// (the hierarchical walk visits only subtrees holding an active particle, and a skipped
/// subtree cannot change an active particle's lists), inactive ones keep their old state.
/// Checked bit for bit with a scattered third of the particles active, for the geometric and
/// the GADGET criteria, and in a periodic cube with the Ewald correction.
#[test]
fn active_subset_matches_the_full_evaluation() {
    for (periodic, mac) in [
        (false, Mac::Geometric),
        (false, Mac::Gadget),
        (true, Mac::Geometric),
    ] {
        let n = 3000;
        let mut parts = plummer(n, 7);
        let boundary = if periodic {
            // The sphere's inner part wrapped into a periodic cube of side 4.
            for x in parts.pos.iter_mut() {
                for k in 0..3 {
                    x[k] = x[k].clamp(-1.999, 1.999);
                }
            }
            use mithril::boundary::BoundaryKind::Periodic;
            let b = mithril::boundary::Params {
                box_min: Some(vec![-2.0; 3]),
                box_max: Some(vec![2.0; 3]),
                x: Periodic,
                y: Periodic,
                z: Periodic,
            };
            b.build::<3>()
        } else {
            Boundary::open()
        };
        let (mut tree, perm) = tree::build(TreeKind::Kd, &parts.pos, 16);
        parts.permute(&perm);
        tree.restock(&parts.pos, &vec![0.0; n]);
        let params = Params {
            enabled: true,
            multipole: Order::Quadrupole,
            mac,
            theta: 0.5,
            tolerance: 1e-3,
            ..Params::default()
        };
        // A first full evaluation supplies |a_old| for the relative criterion.
        let mut g = Gravity::new(params.clone(), PlummerLaw { eps2: EPS * EPS });
        g.compute(&tree, &mut parts, &boundary);
        let mut full = parts.clone();
        full.acc.iter_mut().for_each(|a| *a = Vector::zero());
        g.compute(&tree, &mut full, &boundary);
        let active: Vec<bool> = (0..n).map(|i| (i * 7919) % 3 == 0).collect();
        let mut part = parts.clone();
        let marker = Vector([1.0, 2.0, 3.0]);
        part.acc.iter_mut().for_each(|a| *a = Vector::zero());
        for (a, &on) in part.acc.iter_mut().zip(&active) {
            if !on {
                *a = marker;
            }
        }
        let stats = g.compute_active(&tree, &mut part, &boundary, Some(&active));
        for (i, &on) in active.iter().enumerate() {
            if on {
                assert_eq!(
                    part.acc[i], full.acc[i],
                    "active slot {i} ({mac:?}, periodic {periodic})"
                );
                assert_eq!(
                    part.gravity.potential[i], full.gravity.potential[i],
                    "potential of slot {i}"
                );
            } else {
                assert_eq!(part.acc[i], marker, "inactive slot {i} was written");
                assert_eq!(
                    part.gravity.potential[i], parts.gravity.potential[i],
                    "inactive potential {i}"
                );
            }
        }
        let n_active = active.iter().filter(|&&a| a).count();
        println!(
            "{mac:?} periodic {periodic}: {n_active} active, {:.0} interactions per active particle",
            stats.per_particle(n_active)
        );
    }
}
