//! Sink particles (Bate, Bonnell & Price 1995; Federrath et al. 2010; Hubber, Walch & Whitworth
//! 2013): stars that form from gas collapsing past `sinks.rho_sink` and take in the gas that
//! enters their radius. Both steps move mass, momentum and angular momentum from gas to sink
//! exactly: a sink is placed at the centre of mass of what it takes in, with its mass-weighted
//! velocity, and keeps the remaining angular momentum as its spin, so that the totals change
//! by round-off only.
//!
//! Formation, checked after every step for the densest gas particle first: a particle i with
//! rho_i > rho_sink that lies inside no sink's radius forms a sink of radius r_s
//! (`sinks.radius`, else its kernel support radius) from every gas particle within r_s of it,
//! when (each criterion may be switched off)
//! - its potential is the lowest of that group (`potential_minimum`; needs self-gravity);
//! - the flow converges there, div v_i < 0 (`converging`);
//! - the group is bound: thermal + kinetic (in its centre-of-mass frame) + gravitational energy
//!   (its pairs, kernel-softened as the gas's self-gravity) < 0 (`bound`);
//! - (`hill`, off by default) it is dense enough to survive the tides of every existing star or
//!   sink s, rho_i > rho_Hill = 3 X_Hill (-dr . da) / (4 pi G |dr|^2) with X_Hill = 4,
//!   dr = x_i - x_s and da = a_i - a_s (for a point mass, -dr . da / |dr|^2 = G M_s / |dr|^3),
//!   and it does not fall into s within its own free-fall time sqrt(3 pi / (32 G rho_i)) at its
//!   present approach speed (Hubber, Walch & Whitworth 2013, sec. 2.1).
//!
//! Accretion: gas inside a sink's radius (the nearest sink's if several) is taken in when it
//! is bound to the sink as a two-body system, |v - v_s|^2 / 2 < G M_s / |x - x_s|
//! (`accretion = "bound"`, Bate et al. 1995), or unconditionally (`accretion = "all"`).

use serde::{Deserialize, Serialize};

use super::stars::Stars;
use crate::config::{Invalid, Section, check};
use crate::gravity::softening::KernelGravity;
use crate::math::Vector;
use crate::particles::{FieldSet, Particles};

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Accretion {
    /// Gas inside the radius and bound to the sink.
    #[default]
    Bound,
    /// All gas inside the radius.
    All,
}

/// `[sinks]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub enabled: bool,
    /// Density above which gas may form a sink (infinite: sinks only accrete).
    pub rho_sink: f64,
    /// Accretion radius of new sinks and of the stars of `[stars]` (which accrete only if it
    /// is given); when not given, a new sink's radius is the forming particle's kernel support.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    pub accretion: Accretion,
    pub potential_minimum: bool,
    pub converging: bool,
    pub bound: bool,
    pub hill: bool,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            enabled: false,
            rho_sink: f64::INFINITY,
            radius: None,
            accretion: Accretion::Bound,
            potential_minimum: true,
            converging: true,
            bound: true,
            hill: false,
        }
    }
}

impl Section for Params {
    const NAME: &'static str = "sinks";

    fn validate(&self, dimensions: usize) -> Result<(), Invalid> {
        if !self.enabled {
            return Ok(());
        }
        check(dimensions == 3, "sinks.enabled", || {
            format!("sinks need simulation.dimensions = 3, got {dimensions}")
        })?;
        check(self.rho_sink > 0.0, "sinks.rho_sink", || {
            format!("must be positive, got {}", self.rho_sink)
        })?;
        if let Some(r) = self.radius {
            check(r > 0.0 && r.is_finite(), "sinks.radius", || {
                format!("must be positive, got {r}")
            })?;
        }
        Ok(())
    }
}

/// What one pass of formation and accretion did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Changes {
    pub formed: usize,
    pub accreted: usize,
}

impl Changes {
    pub fn any(&self) -> bool {
        self.formed + self.accreted > 0
    }
}

/// Adds gas particle j (mass m, x, v) to star s, keeping mass, momentum and angular momentum:
/// the new position and velocity are the mass-weighted means, and the angular momentum about
/// the origin that the merged point mass does not carry becomes spin.
fn merge<const D: usize>(stars: &mut Stars<D>, s: usize, m: f64, x: Vector<D>, v: Vector<D>) {
    let (m0, x0, v0) = (stars.mass[s], stars.pos[s], stars.vel[s]);
    let m1 = m0 + m;
    let x1 = (x0 * m0 + x * m) / m1;
    let v1 = (v0 * m0 + v * m) / m1;
    let before = add3(x0.cross_3d(&(v0 * m0)), x.cross_3d(&(v * m)));
    let after = x1.cross_3d(&(v1 * m1));
    for k in 0..D.min(3) {
        stars.spin[s][k] += before[k] - after[k];
    }
    stars.mass[s] = m1;
    stars.pos[s] = x1;
    stars.vel[s] = v1;
    stars.accreted_mass[s] += m;
}

fn add3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// What the sinks need of the gas's gravity: G, the kernel's softened gravity (for the bound
/// test) and its support in units of h (a new sink's default radius).
pub struct GasGravity<'a> {
    pub g: f64,
    pub kernel: &'a KernelGravity,
    pub support: f64,
}

/// The sink formation and accretion of one step, on the gas `gas` (whose taken particles are
/// removed, by `swap_remove` from the highest index down, each index pushed onto `removed`),
/// at `time` after a step of length `dt`.
pub fn form_and_accrete<const D: usize>(
    p: &Params,
    stars: &mut Stars<D>,
    gas: &mut Particles<D>,
    gravity: &GasGravity<'_>,
    time: f64,
    dt: f64,
    removed: &mut Vec<usize>,
) -> Changes {
    let GasGravity { g, kernel, support } = *gravity;
    let mut changes = Changes::default();
    let n = gas.len();
    let mut taken = vec![false; n];
    let accreted_before: Vec<f64> = stars.accreted_mass.clone();

    // Formation: candidates densest first (ties by id, so the order is reproducible).
    let mut candidates: Vec<usize> = (0..n).filter(|&i| gas.rho[i] > p.rho_sink).collect();
    candidates.sort_by(|&a, &b| {
        gas.rho[b]
            .total_cmp(&gas.rho[a])
            .then(gas.id[a].cmp(&gas.id[b]))
    });
    for &i in &candidates {
        if taken[i] {
            continue;
        }
        let r_s = p.radius.unwrap_or(support * gas.h[i]);
        let x_i = gas.pos[i];
        let inside_sink = (0..stars.len()).any(|s| {
            stars.radius[s] > 0.0 && (stars.pos[s] - x_i).norm() < r_s.max(stars.radius[s])
        });
        if inside_sink {
            continue;
        }
        let group: Vec<usize> = (0..n)
            .filter(|&j| !taken[j] && (gas.pos[j] - x_i).norm() < r_s)
            .collect();
        if p.potential_minimum
            && group
                .iter()
                .any(|&j| gas.gravity.potential[j] < gas.gravity.potential[i])
        {
            continue;
        }
        if p.converging && !(gas.div_v[i] < 0.0) {
            continue;
        }
        if p.bound && group_energy(gas, &group, g, kernel) >= 0.0 {
            continue;
        }
        if p.hill && !outside_hill_spheres(gas, i, stars, g) {
            continue;
        }
        let k = stars.len();
        stars.push(0, 0.0, x_i, Vector::zero());
        stars.radius[k] = r_s;
        stars.formation_time[k] = time;
        // The first member sets the position; the rest merge in, so the sink starts at the
        // group's centre of mass with its momentum and spin.
        let first = group[0];
        stars.mass[k] = gas.mass[first];
        stars.pos[k] = gas.pos[first];
        stars.vel[k] = gas.vel[first];
        stars.accreted_mass[k] = gas.mass[first];
        for &j in &group[1..] {
            merge(stars, k, gas.mass[j], gas.pos[j], gas.vel[j]);
        }
        for &j in &group {
            taken[j] = true;
        }
        stars.id[k] = super::params::FIRST_STAR_ID + k as u64;
        changes.formed += 1;
    }

    // Accretion by every sink, each gas particle by the nearest sink whose radius holds it.
    let sinks: Vec<usize> = (0..stars.len())
        .filter(|&s| stars.radius[s] > 0.0)
        .collect();
    if !sinks.is_empty() {
        let mut pairs = Vec::new();
        for (j, _) in taken.iter().enumerate().filter(|(_, t)| !**t) {
            let mut best: Option<(f64, usize)> = None;
            for &s in &sinks {
                let d = (gas.pos[j] - stars.pos[s]).norm();
                if d < stars.radius[s] && best.is_none_or(|b| d < b.0) {
                    best = Some((d, s));
                }
            }
            if let Some((d, s)) = best {
                let bound = 0.5 * (gas.vel[j] - stars.vel[s]).norm2() < g * stars.mass[s] / d;
                if p.accretion == Accretion::All || bound {
                    pairs.push((j, s));
                }
            }
        }
        for &(j, s) in &pairs {
            merge(stars, s, gas.mass[j], gas.pos[j], gas.vel[j]);
            taken[j] = true;
        }
        changes.accreted = pairs.len();
    }

    for s in 0..stars.len() {
        let before = accreted_before.get(s).copied().unwrap_or(0.0);
        stars.accretion_rate[s] = if dt > 0.0 {
            (stars.accreted_mass[s] - before) / dt
        } else {
            0.0
        };
    }
    // Remove what was taken, highest slot first so that each swap brings in a kept particle.
    for j in (0..n).rev() {
        if taken[j] {
            FieldSet::<D>::swap_remove(gas, j);
            removed.push(j);
        }
    }
    changes
}

/// The tidal factor X_Hill of the Hill-sphere test (Hubber, Walch & Whitworth 2013).
const X_HILL: f64 = 4.0;

/// The Hill-sphere and infall tests of gas particle i against every star (module doc): true if
/// it may form a sink.
fn outside_hill_spheres<const D: usize>(
    gas: &Particles<D>,
    i: usize,
    stars: &Stars<D>,
    g: f64,
) -> bool {
    use std::f64::consts::PI;
    let rho = gas.rho[i];
    let t_ff = (3.0 * PI / (32.0 * g * rho)).sqrt();
    (0..stars.len()).all(|s| {
        let dr = gas.pos[i] - stars.pos[s];
        let da = gas.acc[i] - (stars.acc[s] + stars.gas_acc[s]);
        let dv = gas.vel[i] - stars.vel[s];
        let r2 = dr.norm2();
        let rho_hill = 3.0 * X_HILL * -dr.dot(&da) / (4.0 * PI * g * r2);
        let approach = -dr.dot(&dv);
        let falls_in = approach > 0.0 && r2 / approach < t_ff;
        rho > rho_hill && !falls_in
    })
}

/// Thermal + kinetic (centre-of-mass frame) + gravitational energy of the gas particles
/// `group`; the pairs softened with the kernel at the larger of their two h.
fn group_energy<const D: usize>(
    gas: &Particles<D>,
    group: &[usize],
    g: f64,
    kernel: &KernelGravity,
) -> f64 {
    let m: f64 = group.iter().map(|&j| gas.mass[j]).sum();
    let v_com = group
        .iter()
        .fold(Vector::<D>::zero(), |a, &j| a + gas.vel[j] * gas.mass[j])
        / m;
    let mut e = 0.0;
    for (a, &j) in group.iter().enumerate() {
        e += gas.mass[j] * (gas.u[j] + 0.5 * (gas.vel[j] - v_com).norm2());
        for &k in &group[a + 1..] {
            let h = gas.h[j].max(gas.h[k]);
            let q = (gas.pos[j] - gas.pos[k]).norm() / h;
            e -= g * gas.mass[j] * gas.mass[k] * kernel.at(q).potential / h;
        }
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A gas particle at distance 1 from a star of mass 1 (G = 1), pulled by it alone, has
    /// -dr . da / |dr|^2 = 1, so rho_Hill = 3 X_Hill / (4 pi) = 0.955: below it the particle
    /// may not form a sink, above it may; and a dense one approaching fast enough to arrive
    /// within its free-fall time may not either.
    #[test]
    fn hill_sphere_and_infall_tests() {
        let mut stars = Stars::<3>::default();
        stars.push(0, 1.0, Vector::zero(), Vector::zero());
        let gas_at = |rho: f64, v: f64| {
            let mut gas = Particles::<3>::with_capacity(1);
            let x = Vector([1.0, 0.0, 0.0]);
            gas.push(0, 1e-3, x, Vector([-v, 0.0, 0.0]), 1.0, 0.1);
            gas.rho[0] = rho;
            gas.acc[0] = Vector([-1.0, 0.0, 0.0]);
            gas
        };
        let rho_hill = 3.0 * X_HILL / (4.0 * std::f64::consts::PI);
        assert!(!outside_hill_spheres(
            &gas_at(0.99 * rho_hill, 0.0),
            0,
            &stars,
            1.0
        ));
        assert!(outside_hill_spheres(
            &gas_at(1.01 * rho_hill, 0.0),
            0,
            &stars,
            1.0
        ));
        // rho = 10: t_ff = sqrt(3 pi / 320) = 0.171; at speed 10 it arrives in 0.1.
        assert!(!outside_hill_spheres(&gas_at(10.0, 10.0), 0, &stars, 1.0));
        assert!(outside_hill_spheres(&gas_at(10.0, 1.0), 0, &stars, 1.0));
        // Moving away is no infall.
        assert!(outside_hill_spheres(&gas_at(10.0, -10.0), 0, &stars, 1.0));
    }
}
