//! Initial conditions for stars: a Kepler binary, the figure-eight three-body orbit and a
//! Plummer cluster, each in its centre-of-mass frame.

use super::stars::Stars;
use crate::math::Vector;

/// A Kepler binary of masses m1, m2 with semi-major axis a and eccentricity e, started at
/// apocentre r = a (1 + e) with the relative speed sqrt(G M (1 - e) / r) of the two-body
/// problem, separated along x and moving along y. Period 2 pi sqrt(a^3 / (G M)).
pub fn binary<const D: usize>(m1: f64, m2: f64, a: f64, e: f64, g: f64) -> Stars<D> {
    assert!(D >= 2, "a binary orbit needs two dimensions");
    let m = m1 + m2;
    let r = a * (1.0 + e);
    let v = (g * m * (1.0 - e) / r).sqrt();
    let mut s = Stars::default();
    let along = |k: usize, x: f64| Vector::<D>::from_fn(|d| if d == k { x } else { 0.0 });
    s.push(1, m1, along(0, -r * m2 / m), along(1, -v * m2 / m));
    s.push(2, m2, along(0, r * m1 / m), along(1, v * m1 / m));
    s
}

/// The period 2 pi sqrt(a^3 / (G M)) of a Kepler orbit.
pub fn kepler_period(m: f64, a: f64, g: f64) -> f64 {
    2.0 * std::f64::consts::PI * (a * a * a / (g * m)).sqrt()
}

/// The figure-eight choreography of three unit masses (Chenciner & Montgomery 2000), G = 1,
/// with Simo's initial conditions: x_1 = -x_2 = (0.97000436, -0.24308753), x_3 = 0,
/// v_3 = (-0.93240737, -0.86473146), v_1 = v_2 = -v_3 / 2.
pub fn figure_eight<const D: usize>() -> Stars<D> {
    assert!(D >= 2, "the figure-eight orbit is planar");
    let v2 = |x: f64, y: f64| Vector::<D>::from_fn(|d| [x, y].get(d).copied().unwrap_or(0.0));
    let (x, y) = (0.970_004_36, -0.243_087_53);
    let (vx, vy) = (-0.932_407_37, -0.864_731_46);
    let mut s = Stars::default();
    s.push(1, 1.0, v2(x, y), v2(-0.5 * vx, -0.5 * vy));
    s.push(2, 1.0, v2(-x, -y), v2(-0.5 * vx, -0.5 * vy));
    s.push(3, 1.0, v2(0.0, 0.0), v2(vx, vy));
    s
}

/// The period of the figure-eight orbit with these initial conditions (Simo 2002).
pub const FIGURE_EIGHT_PERIOD: f64 = 6.325_913_98;

/// A Plummer sphere of `n` equal-mass stars of total mass `mass` and scale radius `a`
/// (the sampler of `ics::plummer`, truncated at 20 a), G = 1.
pub fn plummer(n: usize, mass: f64, a: f64, seed: u64) -> crate::error::Result<Stars<3>> {
    let p = crate::ics::plummer::Params {
        particles: n,
        mass,
        scale_radius: a,
        r_max: 20.0,
        seed,
    };
    let parts = crate::ics::plummer::generate::<3>(&p, 1.2)?;
    let mut s = Stars::default();
    for i in 0..parts.len() {
        s.push(i as u64 + 1, parts.mass[i], parts.pos[i], parts.vel[i]);
    }
    Ok(s)
}
