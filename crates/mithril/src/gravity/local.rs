//! Local (Taylor) expansions about a target centre of the potential of multipole sources, for
//! a smooth kernel given by its Cartesian derivatives: the Newtonian Green's function
//! (`green.rs`) in the cell-cell walk. (The periodic correction has its own grid of expansions,
//! `ewald_grid.rs`, whose sources carry dipoles about the cell centres.)
//!
//! With Cartesian multi-indices a, e (a = (a_x, a_y, a_z), |a| = a_x + a_y + a_z,
//! a! = a_x! a_y! a_z!, y^e = y_x^e_x y_y^e_y y_z^e_z), a source of moments M_e = sum_j m_j y_j^e
//! about its centre s, and the derivatives D_b = d^b chi at r0 = x0 - s, Taylor expansion in
//! both the source offsets y and the target offset d = x - x0 gives (e.g. Dehnen 2014,
//! Comput. Astrophys. Cosmol. 1:1, eqs. 8-10)
//!
//! ```text
//! Phi(x0 + d) = sum_a C_a d^a / a!,      C_a = sum_e (-1)^|e| (M_e / e!) D_{a+e}(r0),
//! a_k(x0 + d) = -sum_a C_{a + 1_k} d^a / a!.
//! ```
//!
//! Moving the centre to x1 = x0 + t (Dehnen 2014, eq. 11; the L2L step of a fast multipole
//! method) re-expands the same polynomial: C'_a = sum_{b >= a} C_b t^(b - a) / (b - a)!.
//!
//! The dipole vanishes about the centre of mass, so e runs over |e| = 0, 2, 3 (monopole,
//! quadrupole, octupole sources). Terms are kept with |a| + |e| <= K: the truncation error in
//! the source offsets is then that of the order-|e| multipole for targets at the centre, and
//! each power of the target offset adds one power of |d| / R, R the distance to chi's nearest
//! singularity. Coefficients and derivatives are stored in the Ewald table's component order
//! (`ewald::comp`).

use super::ewald::{MAX_ORDER, comp, exponents, n_upto, order_offset};
use super::multipole::{Moments, Order};
use crate::math::Vector;

/// Components of all orders up to [`MAX_ORDER`].
pub const N_COMP: usize = n_upto(MAX_ORDER);

/// Source weights (-1)^|e| M_e / e! of orders 0..=3.
pub type Weights = [f64; n_upto(3)];

/// The local coefficients C_a of one target, orders 0..=K.
pub type Coefficients = [f64; N_COMP];

/// Which products of source weights and kernel derivatives build the coefficients of an
/// expansion of order K, and which coefficients its field at a target takes.
#[derive(Clone, Debug)]
pub struct LocalPlan {
    k: usize,
    /// (a, e, a + e) component triples with |e| in the source orders and |a| + |e| <= K,
    /// those of one a consecutive; `term_runs` gives each a and the end of its run.
    terms: Vec<[u8; 3]>,
    term_runs: Vec<(u8, u16)>,
    /// Exponents of the monomials d^a / a!, |a| <= K, in storage order.
    monomials: Vec<[u8; 3]>,
    /// For axis k and monomial a with |a| <= K - 1: the coefficient index of a + 1_k.
    gradient: [Vec<u8>; 3],
    /// (a, b, exponents of b - a) for b >= a componentwise, |b| <= K: the terms of `shift`,
    /// those of one a consecutive, with the runs as for `terms`.
    shifts: Vec<[u8; 5]>,
    shift_runs: Vec<(u8, u16)>,
}

/// The runs of equal values in `targets`: (value, end of its run). A table loop then sums each
/// run into a register and stores it once, instead of adding every term to memory (where each
/// add waits for the previous store of the same entry).
fn runs(targets: impl Iterator<Item = u8>) -> Vec<(u8, u16)> {
    let mut out: Vec<(u8, u16)> = Vec::new();
    for (j, t) in targets.enumerate() {
        match out.last_mut() {
            Some((last, end)) if *last == t => *end = j as u16 + 1,
            _ => out.push((t, j as u16 + 1)),
        }
    }
    out
}

impl LocalPlan {
    /// The plan for expansion order `k` (at most [`MAX_ORDER`]) and sources of multipole
    /// `order`.
    pub fn new(k: usize, order: Order) -> Self {
        assert!(
            (1..=MAX_ORDER).contains(&k),
            "local expansion order must lie in 1..={MAX_ORDER}, got {k}"
        );
        let source_orders: &[usize] = match order {
            Order::Monopole => &[0],
            Order::Quadrupole => &[0, 2],
            Order::Octupole => &[0, 2, 3],
        };
        let mut terms = Vec::new();
        for m in 0..=k {
            for [a0, a1, a2] in exponents(m) {
                for &n in source_orders.iter().filter(|&&n| m + n <= k) {
                    for [e0, e1, e2] in exponents(n) {
                        terms.push([
                            comp(a0, a1, a2) as u8,
                            comp(e0, e1, e2) as u8,
                            comp(a0 + e0, a1 + e1, a2 + e2) as u8,
                        ]);
                    }
                }
            }
        }
        let monomials: Vec<[u8; 3]> = (0..=k)
            .flat_map(exponents)
            .map(|[a, b, c]| [a as u8, b as u8, c as u8])
            .collect();
        let gradient = std::array::from_fn(|axis| {
            (0..k)
                .flat_map(exponents)
                .map(|mut a| {
                    a[axis] += 1;
                    comp(a[0], a[1], a[2]) as u8
                })
                .collect()
        });
        let mut shifts = Vec::new();
        for &[a0, a1, a2] in &monomials {
            for &[b0, b1, b2] in &monomials {
                if b0 >= a0 && b1 >= a1 && b2 >= a2 {
                    let (a, b) = (
                        comp(a0 as usize, a1 as usize, a2 as usize),
                        comp(b0 as usize, b1 as usize, b2 as usize),
                    );
                    shifts.push([a as u8, b as u8, b0 - a0, b1 - a1, b2 - a2]);
                }
            }
        }
        Self {
            k,
            term_runs: runs(terms.iter().map(|t| t[0])),
            terms,
            monomials,
            gradient,
            shift_runs: runs(shifts.iter().map(|t| t[0])),
            shifts,
        }
    }

    /// The coefficients of the same expansion about a centre moved by `t`.
    #[inline]
    pub fn shift(&self, c: &Coefficients, t: Vector<3>) -> Coefficients {
        let pows = self.scaled_powers(t);
        let mut out = [0.0; N_COMP];
        let mut j = 0;
        for &(a, end) in &self.shift_runs {
            let mut sum = 0.0;
            for &[_, b, p0, p1, p2] in &self.shifts[j..end as usize] {
                sum += c[b as usize]
                    * pows[0][p0 as usize]
                    * pows[1][p1 as usize]
                    * pows[2][p2 as usize];
            }
            out[a as usize] = sum;
            j = end as usize;
        }
        out
    }

    /// d_axis^p / p! for p = 0..=K.
    #[inline(always)]
    fn scaled_powers(&self, d: Vector<3>) -> [[f64; MAX_ORDER + 1]; 3] {
        let mut pows = [[0.0; MAX_ORDER + 1]; 3];
        for axis in 0..3 {
            pows[axis][0] = 1.0;
            for p in 1..=self.k {
                pows[axis][p] = pows[axis][p - 1] * d[axis] / p as f64;
            }
        }
        pows
    }

    /// Source weights (-1)^|e| M_e / e! of a cell's moments, to the multipole `order`.
    pub fn weights(mo: &Moments, order: Order) -> Weights {
        let mut w = [0.0; n_upto(3)];
        w[0] = mo.mass;
        if order != Order::Monopole {
            // The second moments are stored in the same order as the order-2 components.
            for (p, [a, b, c]) in exponents(2).enumerate() {
                w[order_offset(2) + p] = mo.quad[p] / factorial3(a, b, c);
            }
        }
        if order == Order::Octupole {
            for (p, [a, b, c]) in exponents(3).enumerate() {
                w[order_offset(3) + p] = -mo.oct[p] / factorial3(a, b, c);
            }
        }
        w
    }

    /// Adds a source of weights `w` whose kernel derivatives at r0 = x0 - s are `d`.
    #[inline]
    pub fn add(&self, c: &mut Coefficients, w: &Weights, d: &[f64; N_COMP]) {
        let mut j = 0;
        for &(a, end) in &self.term_runs {
            // The same additions in the same order as term by term into c[a].
            let mut sum = c[a as usize];
            for &[_, e, ae] in &self.terms[j..end as usize] {
                sum += w[e as usize] * d[ae as usize];
            }
            c[a as usize] = sum;
            j = end as usize;
        }
    }

    /// Acceleration and potential of the expansion at offset `d` from its centre.
    #[inline]
    pub fn field(&self, c: &Coefficients, d: Vector<3>) -> (Vector<3>, f64) {
        let pows = self.scaled_powers(d);
        let mut pot = 0.0;
        let mut acc = Vector::<3>::zero();
        let n_grad = self.gradient[0].len();
        for (j, &[a, b, e]) in self.monomials.iter().enumerate() {
            let mono = pows[0][a as usize] * pows[1][b as usize] * pows[2][e as usize];
            pot += c[j] * mono;
            if j < n_grad {
                for axis in 0..3 {
                    acc[axis] -= c[self.gradient[axis][j] as usize] * mono;
                }
            }
        }
        (acc, pot)
    }
}

/// a! b! c!.
pub(crate) fn factorial3(a: usize, b: usize, c: usize) -> f64 {
    let f = |n: usize| (1..=n).product::<usize>() as f64;
    f(a) * f(b) * f(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// chi(r) = 1/|r| has closed-form derivatives only case by case, so the plan is checked
    /// on a polynomial kernel, for which every truncated Taylor series is exact once K covers
    /// its degree: chi(r) = x^3 y + 2 y^2 z^2 - x z + 3 (degree 4).
    fn chi(r: [f64; 3]) -> f64 {
        let [x, y, z] = r;
        x.powi(3) * y + 2.0 * y * y * z * z - x * z + 3.0
    }

    /// Its derivatives d^(a,b,c) chi at r, in storage order, by finite polynomial rules.
    fn derivs(r: [f64; 3]) -> [f64; N_COMP] {
        // Monomials c x^p y^q z^s of chi.
        let terms: [(f64, [i32; 3]); 4] = [
            (1.0, [3, 1, 0]),
            (2.0, [0, 2, 2]),
            (-1.0, [1, 0, 1]),
            (3.0, [0, 0, 0]),
        ];
        let mut out = [0.0; N_COMP];
        for m in 0..=MAX_ORDER {
            for [a, b, c] in exponents(m) {
                let mut v = 0.0;
                for &(coef, p) in &terms {
                    let d = [a as i32, b as i32, c as i32];
                    let mut t = coef;
                    for k in 0..3 {
                        if d[k] > p[k] {
                            t = 0.0;
                            break;
                        }
                        for j in 0..d[k] {
                            t *= (p[k] - j) as f64;
                        }
                        t *= r[k].powi(p[k] - d[k]);
                    }
                    v += t;
                }
                out[comp(a, b, c)] = v;
            }
        }
        out
    }

    /// Four point masses (position, mass) in a cell of extent ~0.3.
    const CLUSTER: [([f64; 3], f64); 4] = [
        ([0.1, -0.2, 0.05], 1.0),
        ([-0.15, 0.1, 0.2], 2.0),
        ([0.05, 0.12, -0.3], 0.5),
        ([0.0, 0.0, 0.1], 1.5),
    ];

    #[test]
    fn expansion_reproduces_a_polynomial_kernel() {
        // Four point masses about their centre of mass s: the exact potential sum_j m_j
        // chi(x - x_j) against the local expansion at x0 of the cell's moments. The kernel has
        // degree 4, so an octupole cell leaves the hexadecapole term (|e| = 4) out and K = 5
        // keeps every other term: the difference is exactly the |e| = 4 part.
        let pts = CLUSTER;
        let mo = Moments::of_points(pts.iter().map(|&(x, m)| (Vector(x), m)));
        let s = mo.com;
        let x0 = Vector([1.3, -0.7, 0.4]);
        let plan = LocalPlan::new(5, Order::Octupole);
        let mut c = [0.0; N_COMP];
        plan.add(
            &mut c,
            &LocalPlan::weights(&mo, Order::Octupole),
            &derivs((x0 - s).0),
        );
        // The hexadecapole part: sum_j m_j sum_{|e|=4} y^e/e! D_e, constant for a degree-4
        // kernel.
        let d0 = derivs([0.0; 3]);
        let hexa: f64 = pts
            .iter()
            .map(|&(x, m)| {
                let y = Vector(x) - s;
                exponents(4)
                    .map(|[a, b, e]| {
                        m * y[0].powi(a as i32) * y[1].powi(b as i32) * y[2].powi(e as i32)
                            / factorial3(a, b, e)
                            * d0[comp(a, b, e)]
                    })
                    .sum::<f64>()
            })
            .sum();
        for d in [[0.0, 0.0, 0.0], [0.2, -0.1, 0.3], [-0.25, 0.15, -0.05]] {
            let x = x0 + Vector(d);
            let exact: f64 = pts.iter().map(|&(p, m)| m * chi((x - Vector(p)).0)).sum();
            let (acc, pot) = plan.field(&c, Vector(d));
            assert!(
                (pot + hexa - exact).abs() < 1e-12 * exact.abs().max(1.0),
                "offset {d:?}: {pot} + {hexa} vs {exact}"
            );
            // The gradient, by central differences of the exact sum (a cubic's are exact to
            // round-off up to the quartic's fourth-derivative term, which is constant).
            let h = 1e-4;
            for k in 0..3 {
                let mut xp = x;
                let mut xm = x;
                xp[k] += h;
                xm[k] -= h;
                let f = |x: Vector<3>| -> f64 {
                    pts.iter().map(|&(p, m)| m * chi((x - Vector(p)).0)).sum()
                };
                let g = (f(xp) - f(xm)) / (2.0 * h);
                assert!((acc[k] + g).abs() < 1e-6, "axis {k}: {} vs {}", acc[k], -g);
            }
        }
    }

    /// M2L with the Newtonian Green's function: a cluster's moments expanded about a distant
    /// centre reproduce its direct field there, the force's relative error below rho^K for
    /// rho = (b + |d|) / |r0| (b the cluster's extent, d the target offset) and falling with K.
    #[test]
    fn newtonian_local_expansion_matches_the_direct_field() {
        let green = crate::gravity::green::Green::new(MAX_ORDER);
        let pts = CLUSTER;
        let mo = Moments::of_points(pts.iter().map(|&(x, m)| (Vector(x), m)));
        let x0 = Vector([3.0, -2.0, 1.5]);
        let d = Vector([0.2, 0.1, -0.15]);
        let rho = (mo.b_max + d.norm()) / (x0 - mo.com).norm();
        let mut last = f64::INFINITY;
        for (k, order) in [
            (2, Order::Monopole),
            (3, Order::Quadrupole),
            (4, Order::Octupole),
            (5, Order::Octupole),
        ] {
            let plan = LocalPlan::new(k, order);
            let mut c = [0.0; N_COMP];
            plan.add(
                &mut c,
                &LocalPlan::weights(&mo, order),
                &green.derivatives(x0 - mo.com, 0.0),
            );
            let x = x0 + d;
            let (mut exact, mut pot) = (Vector::<3>::zero(), 0.0);
            for &(p, m) in &pts {
                let r = x - Vector(p);
                exact -= r * (m / r.norm().powi(3));
                pot -= m / r.norm();
            }
            let (acc, phi) = plan.field(&c, d);
            let err = (acc - exact).norm() / exact.norm();
            // Measured 7.1e-3, 6.8e-4, 7.7e-5, 3.1e-5.
            assert!(
                err < rho.powi(k as i32),
                "K = {k}: force error {err:.3e}, rho {rho:.3}"
            );
            assert!(
                err < last,
                "K = {k}: {err:.3e} not below the lower order's {last:.3e}"
            );
            assert!((phi - pot).abs() < rho.powi(k as i32 + 1) * pot.abs());
            last = err;
        }
    }

    /// Moving the centre re-expands the same polynomial: the field at every point is
    /// unchanged to round-off, for every order.
    #[test]
    fn shifted_expansion_is_the_same_polynomial() {
        for k in 1..=MAX_ORDER {
            let plan = LocalPlan::new(k, Order::Octupole);
            let mut c = [0.0; N_COMP];
            for (j, cj) in c[..n_upto(k)].iter_mut().enumerate() {
                *cj = ((j * 7919) % 113) as f64 / 50.0 - 1.1;
            }
            let t = Vector([0.3, -0.2, 0.15]);
            let moved = plan.shift(&c, t);
            for d in [[0.0, 0.0, 0.0], [0.1, 0.25, -0.3], [-0.4, 0.05, 0.2]] {
                let d = Vector(d);
                let (a0, p0) = plan.field(&c, d);
                let (a1, p1) = plan.field(&moved, d - t);
                assert!(
                    (p0 - p1).abs() < 1e-13 * (1.0 + p0.abs()),
                    "K = {k}: {p0} vs {p1}"
                );
                assert!((a0 - a1).norm() < 1e-13 * (1.0 + a0.norm()), "K = {k}");
            }
        }
    }

    /// The cost of the cell-cell walk's steps for octupole cells (K = 5): Green's function
    /// derivatives, M2L, L2P and L2L. `cargo test --release --lib m2l_timing -- --ignored
    /// --nocapture`.
    #[test]
    #[ignore = "timing"]
    fn m2l_timing() {
        let green = crate::gravity::green::Green::new(5);
        let plan = LocalPlan::new(5, Order::Octupole);
        let mo = Moments::of_points(
            [
                (Vector([0.1, 0.2, 0.0]), 1.0),
                (Vector([-0.1, 0.0, 0.3]), 2.0),
            ]
            .into_iter(),
        );
        let w = LocalPlan::weights(&mo, Order::Octupole);
        let mut c = [0.0; N_COMP];
        let n = 1_000_000;
        let t0 = std::time::Instant::now();
        for i in 0..n {
            let r = Vector([1.0 + i as f64 * 1e-7, 0.5, -0.3]);
            let d = green.derivatives(r, 0.0);
            std::hint::black_box(&d);
        }
        let t1 = std::time::Instant::now();
        let d = green.derivatives(Vector([1.0, 0.5, -0.3]), 0.0);
        for _ in 0..n {
            plan.add(&mut c, std::hint::black_box(&w), &d);
        }
        let t2 = std::time::Instant::now();
        for i in 0..n {
            let x = plan.field(&c, Vector([i as f64 * 1e-7, 0.1, 0.2]));
            std::hint::black_box(x);
        }
        let t3 = std::time::Instant::now();
        for _ in 0..n {
            c = plan.shift(std::hint::black_box(&c), Vector([1e-9, 0.0, 0.0]));
        }
        let t4 = std::time::Instant::now();
        println!(
            "green {:.1} ns, add {:.1} ns, field {:.1} ns, shift {:.1} ns, {}",
            (t1 - t0).as_secs_f64() * 1e3,
            (t2 - t1).as_secs_f64() * 1e3,
            (t3 - t2).as_secs_f64() * 1e3,
            (t4 - t3).as_secs_f64() * 1e3,
            c[0]
        );
    }

    #[test]
    fn truncation_drops_the_orders_above_k() {
        // K = 2 with a quadrupole source keeps (|a|, |e|) = (0, 0..2), (1, 0), (2, 0).
        let plan = LocalPlan::new(2, Order::Quadrupole);
        assert_eq!(plan.terms.len(), 1 + 6 + 3 + 6);
        assert_eq!(plan.monomials.len(), n_upto(2));
        assert_eq!(plan.gradient[0].len(), n_upto(1));
    }
}
