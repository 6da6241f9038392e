//! Shared by the spherical initial conditions (`plummer`, `cold_sphere`, `evrard`, `polytrope`,
//! `rotating_cloud`, `bondi`, and `jeans_wave`'s checks; 3D only): the dimension and EOS
//! checks, a lattice ball of about N points, and the radial stretch that maps a uniform ball
//! onto a spherical profile.

use super::LatticeKind;
use super::lattice::fill_sphere;
use crate::config::{Invalid, check};
use crate::eos;
use crate::math::Vector;
use crate::particles::Particles;

/// These ICs exist in 3D only: the error names `simulation.dimensions` and the kind.
pub(crate) fn require_3d(dim: usize, kind: &str) -> Result<(), Invalid> {
    check(dim == 3, "simulation.dimensions", || {
        format!("ics.kind = \"{kind}\" is 3D only: set simulation.dimensions = 3 (got {dim})")
    })
}

/// The gas ICs whose u sets the pressure through P = (gamma - 1) rho u need that EOS.
pub(crate) fn require_adiabatic(eos: &eos::Params, kind: &str) -> Result<(), Invalid> {
    check(eos.kind == eos::EosKind::Adiabatic, "eos.kind", || {
        format!(
            "ics.kind = \"{kind}\" sets the pressure through u, so it needs eos.kind = \"adiabatic\""
        )
    })
}

/// The checks every sphere of these ICs shares: a positive, finite `ics.mass` and `ics.radius`.
pub(crate) fn check_mass_radius(mass: f64, radius: f64) -> Result<(), Invalid> {
    check(mass > 0.0 && mass.is_finite(), "ics.mass", || {
        format!("must be positive, got {mass}")
    })?;
    check(radius > 0.0 && radius.is_finite(), "ics.radius", || {
        format!("must be positive, got {radius}")
    })
}

/// The same failure in `generate`, for a caller that skipped validation.
pub(crate) fn not_3d<const D: usize>(kind: &str) -> crate::error::Error {
    super::invalid_to_error(require_3d(D, kind).unwrap_err())
}

/// Lattice points in the ball |r| < radius about the origin, `n` points across the diameter.
pub fn lattice_ball(radius: f64, n: usize, kind: LatticeKind) -> Vec<Vector<3>> {
    fill_sphere(Vector::zero(), radius, 2.0 * radius / n as f64, kind)
}

/// Lattice points with spacing `dx` in the ball |r| < radius about the origin: a cube of
/// ceil(2 radius / dx) cells of exactly `dx` (centred on the origin) cut to the ball.
pub fn lattice_ball_spacing(radius: f64, dx: f64, kind: LatticeKind) -> Vec<Vector<3>> {
    let n = ((2.0 * radius / dx).ceil() as usize).max(1);
    let half = Vector::splat(0.5 * n as f64 * dx);
    super::lattice::fill_box(-half, half, n, kind)
        .into_iter()
        .filter(|p| p.norm() < radius)
        .collect()
}

/// A lattice ball of about `target` points: the spacing starts from the number density
/// (1/dx^3 cubic, sqrt(2)/dx^3 HCP, so N ~ (4 pi / 3) R^3 / dx^3 times that factor), then is
/// bisected between a spacing with too many points and one with too few; the count closest to
/// `target` wins (counts jump by whole lattice shells, so an exact hit is not guaranteed).
pub fn lattice_ball_near(radius: f64, target: usize, kind: LatticeKind) -> Vec<Vector<3>> {
    let per_cell = match kind {
        LatticeKind::Cubic | LatticeKind::Glass => 1.0,
        LatticeKind::Hcp => std::f64::consts::SQRT_2,
    };
    let volume = 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    let dx0 = (per_cell * volume / target as f64).cbrt();
    // The count falls as dx grows: 0.8 dx0 has too many points, 1.25 dx0 too few.
    let (mut dense, mut sparse) = (0.8 * dx0, 1.25 * dx0);
    let mut best = lattice_ball_spacing(radius, dx0, kind);
    for _ in 0..40 {
        if best.len() == target {
            break;
        }
        let dx = 0.5 * (dense + sparse);
        let pts = lattice_ball_spacing(radius, dx, kind);
        if pts.len() > target {
            dense = dx;
        } else {
            sparse = dx;
        }
        if pts.len().abs_diff(target) < best.len().abs_diff(target) {
            best = pts;
        }
    }
    best
}

/// Moves every point of a ball of radius `radius` along its own radius so that the enclosed
/// mass fraction follows a target profile m(x), x = r/radius. The points are ranked by
/// distance from the origin; point k (0-based) of N is given the fraction f = (k + 1/2)/N and
/// moved to x = `inverse_mass_fraction(f)` (points at one radius are ranked in a fixed
/// scrambled order). The particle count inside any radius then matches
/// N m(x) to half a particle, whatever the lattice's own radial irregularity; directions are
/// kept. A point at the origin stays there.
pub fn stretch_radially(
    points: &mut [Vector<3>],
    radius: f64,
    inverse_mass_fraction: impl Fn(f64) -> f64,
) {
    let n = points.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| points[a].norm2().total_cmp(&points[b].norm2()));
    // A lattice shell is a group of points at one radius; ranking it by index would put its
    // low-z points systematically inside, so within a group the order is a fixed scramble.
    let tie = 1e-10 * radius * radius;
    let mut start = 0;
    while start < n {
        let r2 = points[order[start]].norm2();
        let mut end = start + 1;
        while end < n && points[order[end]].norm2() - r2 < tie {
            end += 1;
        }
        order[start..end].sort_by_key(|&k| scramble(k as u64));
        start = end;
    }
    for (rank, &k) in order.iter().enumerate() {
        let r0 = points[k].norm();
        if r0 == 0.0 {
            continue;
        }
        let f = (rank as f64 + 0.5) / n as f64;
        let r = radius * inverse_mass_fraction(f);
        points[k] *= r / r0;
    }
}

/// A fixed bijective mix of the bits of `k` (one splitmix64 step).
fn scramble(k: u64) -> u64 {
    let mut state = k;
    crate::math::random::splitmix64(&mut state)
}

/// The x in [lo, hi] with g(x) = target for an increasing g, by bisection to round-off.
pub fn invert_increasing(g: impl Fn(f64) -> f64, target: f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if g(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// Appends equal-mass particles (total `mass`) at `points` with internal energy `u(r)`, at rest,
/// with the first guess h = eta (m / rho(r))^(1/3) from the target density; `r_floor` keeps a
/// particle at the centre of a cusp (Evrard) from getting h = 0.
pub(crate) fn push_ball<const D: usize>(
    points: &[Vector<3>],
    mass: f64,
    density: impl Fn(f64) -> f64,
    u: impl Fn(f64) -> f64,
    eta: f64,
    r_floor: f64,
) -> Particles<D> {
    let m = mass / points.len() as f64;
    let mut parts = Particles::with_capacity(points.len());
    for (id, p) in points.iter().enumerate() {
        let r = p.norm();
        let h = eta * (m / density(r.max(r_floor))).cbrt();
        parts.push(
            id as u64,
            m,
            Vector::from_slice(&p.0),
            Vector::zero(),
            u(r),
            h,
        );
    }
    parts
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::kernel::{Kernel, M4};

    /// Brute-force M4 kernel density at every third particle with r_lo < r/R < r_hi (R = 1), with
    /// the particle's h as set by the IC; returns the worst and the mean of the bin-averaged
    /// relative deviation from `model`, over eight equal radial bins.
    pub(crate) fn kernel_density_error(
        parts: &Particles<3>,
        r_lo: f64,
        r_hi: f64,
        model: impl Fn(f64) -> f64,
    ) -> (f64, f64) {
        let bins = 8;
        let mut sum = vec![0.0; bins];
        let mut count = vec![0usize; bins];
        // Every third particle is enough for bin averages.
        for i in (0..parts.len()).step_by(3) {
            let r = parts.pos[i].norm();
            if !(r > r_lo && r < r_hi) {
                continue;
            }
            let h = parts.h[i];
            let rho: f64 = (0..parts.len())
                .map(|j| parts.mass[j] * M4::w::<3>((parts.pos[j] - parts.pos[i]).norm(), h))
                .sum();
            let b = (((r - r_lo) / (r_hi - r_lo)) * bins as f64) as usize;
            sum[b] += rho / model(r) - 1.0;
            count[b] += 1;
        }
        let devs: Vec<f64> = sum
            .iter()
            .zip(&count)
            .map(|(s, c)| s / (*c).max(1) as f64)
            .collect();
        let worst = devs.iter().fold(0.0f64, |w, d| w.max(d.abs()));
        (worst, devs.iter().sum::<f64>() / bins as f64)
    }

    #[test]
    fn ball_of_a_target_count_lands_close() {
        for kind in [LatticeKind::Cubic, LatticeKind::Hcp] {
            for target in [1000, 10_000, 24_000] {
                let got = lattice_ball_near(1.0, target, kind).len();
                let rel = (got as f64 / target as f64 - 1.0).abs();
                println!("lattice ball {kind:?}: target {target}, got {got}");
                // The count jumps by whole symmetric shells (up to ~48 points).
                let tol = if target < 5000 { 0.03 } else { 0.01 };
                assert!(rel < tol, "{kind:?} target {target}: {got} points");
            }
        }
    }

    #[test]
    fn stretch_to_a_uniform_profile_keeps_a_uniform_ball() {
        // m(x) = x^3: every point lands where its rank says, within one lattice spacing.
        let mut pts = lattice_ball(1.0, 20, LatticeKind::Cubic);
        let before = pts.clone();
        stretch_radially(&mut pts, 1.0, f64::cbrt);
        for (a, b) in pts.iter().zip(&before) {
            assert!((a.norm() - b.norm()).abs() < 0.1, "{a:?} from {b:?}");
            // Directions are kept.
            let cos = a.dot(b) / (a.norm() * b.norm());
            assert!((cos - 1.0).abs() < 1e-12);
        }
        let outer = pts.iter().map(|p| p.norm()).fold(0.0, f64::max);
        let n = pts.len() as f64;
        assert!((outer - (1.0 - 0.5 / n).cbrt()).abs() < 1e-12);
    }

    #[test]
    fn bisection_inverts_to_round_off() {
        let x = invert_increasing(|x| x * x * x, 0.125, 0.0, 1.0);
        assert!((x - 0.5).abs() < 1e-15);
    }
}
