//! Isothermal Bondi (1952) accretion: the steady, spherically symmetric, transonic inflow of
//! gas of sound speed c onto a point mass M, with density rho_inf at infinity.
//!
//! In units of the sonic radius r_s = G M / (2 c^2) and of c, with x = r / r_s, Mach number
//! w = |v| / c and y = rho / rho_inf, the Bernoulli integral and mass conservation read
//!   w^2 / 2 + ln y - 2 / x = 0,   x^2 y w = lambda_s,
//! and the solution that passes smoothly through the sonic point x = 1, w = 1 has
//! ln y(1) = 3/2, so lambda_s = e^(3/2). Eliminating y,
//!   w^2 / 2 - ln w = 2 / x + 2 ln x - 3/2,
//! whose subsonic root (w < 1) holds for x > 1 and supersonic root for x < 1
//! (Bondi 1952, eq. 16 ff.; Frank, King & Raine 2002, sec. 2.5). The accretion rate is
//!   Mdot = 4 pi r_s^2 c rho_inf e^(3/2) = pi e^(3/2) G^2 M^2 rho_inf / c^3,
//! i.e. 4 pi lambda G^2 M^2 rho_inf / c^3 with Bondi's lambda = e^(3/2) / 4 = 1.12 for
//! gamma = 1. The mass inside x is 4 pi r_s^3 rho_inf e^(3/2) times the integral of dx / w.

use std::f64::consts::PI;

/// e^(3/2), the eigenvalue lambda_s of the transonic solution.
pub const LAMBDA_S: f64 = 4.481_689_070_338_065;

/// The transonic isothermal Bondi flow of a point mass (as G M) in gas of sound speed c and
/// density rho_inf at infinity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bondi {
    /// G M.
    pub gm: f64,
    pub sound_speed: f64,
    pub rho_inf: f64,
}

impl Bondi {
    /// Sonic radius r_s = G M / (2 c^2).
    pub fn sonic_radius(&self) -> f64 {
        0.5 * self.gm / (self.sound_speed * self.sound_speed)
    }

    /// Bondi radius G M / c^2 = 2 r_s.
    pub fn bondi_radius(&self) -> f64 {
        2.0 * self.sonic_radius()
    }

    /// Accretion rate pi e^(3/2) G^2 M^2 rho_inf / c^3.
    pub fn accretion_rate(&self) -> f64 {
        PI * LAMBDA_S * self.gm * self.gm * self.rho_inf / self.sound_speed.powi(3)
    }

    /// Inflow speed |v| at radius r.
    pub fn speed(&self, r: f64) -> f64 {
        self.sound_speed * mach(r / self.sonic_radius())
    }

    /// Density at radius r.
    pub fn density(&self, r: f64) -> f64 {
        self.rho_inf * density_ratio(r / self.sonic_radius())
    }
}

/// The Mach number w(x) of the transonic solution: the root of
/// w^2 / 2 - ln w = 2 / x + 2 ln x - 3/2 on the subsonic branch for x >= 1 and the supersonic
/// one for x < 1, by bisection in ln w to round-off.
pub fn mach(x: f64) -> f64 {
    assert!(x > 0.0, "the Bondi solution needs x = r / r_s > 0, got {x}");
    let rhs = 2.0 / x + 2.0 * x.ln() - 1.5;
    // f(ln w) = e^(2 ln w) / 2 - ln w - rhs: decreasing in ln w below 0, increasing above.
    let f = |s: f64| 0.5 * (2.0 * s).exp() - s - rhs;
    let (mut lo, mut hi) = if x >= 1.0 {
        // -ln w <= rhs, since w^2 / 2 > 0; the root lies in [-rhs - 1, 0].
        (-rhs - 1.0, 0.0)
    } else {
        // w <= sqrt(2 rhs) + 2 (there f > 0).
        (0.0, ((2.0 * rhs).sqrt() + 2.0).ln())
    };
    let decreasing = x >= 1.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if (f(mid) > 0.0) == decreasing {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).exp()
}

/// y(x) = rho / rho_inf = e^(3/2) / (x^2 w).
pub fn density_ratio(x: f64) -> f64 {
    LAMBDA_S / (x * x * mach(x))
}

/// The integral from 0 to x of dx' / w(x'), tabulated: the mass inside x is
/// 4 pi r_s^3 rho_inf e^(3/2) times it. Near the origin w ~ 2 / sqrt(x) (free fall), so the
/// integrand ~ sqrt(x) / 2; the table is uniform in sqrt(x) so that the integrand is smooth
/// in the variable, and is integrated by the trapezoid rule on `points` intervals.
pub struct EnclosedMass {
    /// (x, integral to x) at the nodes.
    table: Vec<(f64, f64)>,
}

impl EnclosedMass {
    pub fn new(x_max: f64, points: usize) -> Self {
        let s_max = x_max.sqrt();
        // dx / w = 2 s ds / w(s^2).
        let g = |s: f64| {
            if s == 0.0 { 0.0 } else { 2.0 * s / mach(s * s) }
        };
        let mut table = Vec::with_capacity(points + 1);
        let mut total = 0.0;
        let mut prev = g(0.0);
        table.push((0.0, 0.0));
        for k in 1..=points {
            let s = s_max * k as f64 / points as f64;
            let next = g(s);
            total += 0.5 * (prev + next) * (s_max / points as f64);
            prev = next;
            table.push((s * s, total));
        }
        Self { table }
    }

    /// The integral to x (linear between nodes; x beyond the table is clamped).
    pub fn at(&self, x: f64) -> f64 {
        interpolate(&self.table, x, |&(x, _)| x, |&(_, i)| i)
    }

    /// The x whose integral is `value` (linear between nodes).
    pub fn inverse(&self, value: f64) -> f64 {
        interpolate(&self.table, value, |&(_, i)| i, |&(x, _)| x)
    }

    /// The integral to the table's end.
    pub fn total(&self) -> f64 {
        self.table.last().map_or(0.0, |t| t.1)
    }
}

/// Linear interpolation of `value` against `key` in a table in which both increase, at
/// key = `at`, clamped to the table's ends.
fn interpolate(
    table: &[(f64, f64)],
    at: f64,
    key: impl Fn(&(f64, f64)) -> f64,
    value: impl Fn(&(f64, f64)) -> f64,
) -> f64 {
    let k = table.partition_point(|t| key(t) < at);
    if k == 0 || k == table.len() {
        let end = if k == 0 { table.first() } else { table.last() };
        return end.map_or(0.0, &value);
    }
    let (lo, hi) = (&table[k - 1], &table[k]);
    value(lo) + (value(hi) - value(lo)) * (at - key(lo)) / (key(hi) - key(lo))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The root satisfies the Bernoulli relation to round-off on both branches, is sonic at
    /// x = 1, and y = e^(3/2) / (x^2 w) keeps x^2 y w = lambda_s.
    #[test]
    fn mach_number_solves_the_bernoulli_relation() {
        for &x in &[
            0.01, 0.1, 0.5, 0.9, 0.999, 1.0, 1.001, 1.5, 3.0, 10.0, 100.0,
        ] {
            let w = mach(x);
            let residual = 0.5 * w * w - w.ln() - (2.0 / x + 2.0 * x.ln() - 1.5);
            assert!(residual.abs() < 1e-12, "x = {x}: residual {residual}");
            assert_eq!(x < 1.0, w > 1.0, "x = {x}: w = {w} on the wrong branch");
            let y = density_ratio(x);
            assert!((x * x * y * w / LAMBDA_S - 1.0).abs() < 1e-14);
        }
        assert!((mach(1.0) - 1.0).abs() < 1e-7);
    }

    /// The limits: free fall inside, w -> 2 / sqrt(x) (Bernoulli with y negligible against the
    /// kinetic term: w^2 / 2 ~ 2 / x, to a relative ln-correction), and the uniform medium
    /// outside, y -> 1 and w -> e^(3/2) / x^2.
    #[test]
    fn limits_are_free_fall_and_rest() {
        let x: f64 = 1e-6;
        let free_fall = 2.0 / x.sqrt();
        assert!((mach(x) / free_fall - 1.0).abs() < 1e-4, "{}", mach(x));
        let far = 1e3;
        assert!((density_ratio(far) - 1.0).abs() < 3e-3);
        assert!((mach(far) * far * far / LAMBDA_S - 1.0).abs() < 3e-3);
    }

    /// The rate in the physical form equals 4 pi r_s^2 c rho_inf e^(3/2), and the tabulated
    /// mass integral equals a direct fine midpoint sum of dx / w.
    #[test]
    fn rate_and_enclosed_mass() {
        let b = Bondi {
            gm: 3.0,
            sound_speed: 0.7,
            rho_inf: 2.0,
        };
        let rs = b.sonic_radius();
        let direct = 4.0 * PI * rs * rs * b.sound_speed * b.rho_inf * LAMBDA_S;
        assert!((b.accretion_rate() / direct - 1.0).abs() < 1e-14);
        let table = EnclosedMass::new(6.0, 4000);
        for &x in &[0.3, 1.0, 2.5, 6.0] {
            let n = 200_000;
            let dx = x / n as f64;
            let sum: f64 = (0..n).map(|k| dx / mach((k as f64 + 0.5) * dx)).sum();
            assert!((table.at(x) / sum - 1.0).abs() < 1e-5, "x = {x}");
            assert!((table.inverse(table.at(x)) / x - 1.0).abs() < 1e-9);
        }
    }
}
