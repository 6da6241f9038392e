//! Glass: a disordered particle distribution of uniform density, as an alternative to a lattice
//! (`lattice = "glass"` in every IC that takes a `lattice`; `[glass]` sets it up).
//!
//! A glass tile is made once per run: `tile`^D particles placed at random in the periodic unit
//! box are relaxed to uniform density by evolving them as an isothermal SPH gas (c_s = 1, grad-h
//! SPH with the M4 kernel, no viscosity) with a velocity drag dv/dt = -v / tau, tau = dx / c_s,
//! dx = 1 / tile the mean spacing. Pressure gradients push particles from over- to under-dense
//! places and the drag removes the kinetic energy, so the gas settles into the minimum-energy
//! state of SPH, uniform density without the preferred directions of a lattice (the standard
//! "damped isothermal run" of e.g. White 1994; Springel 2005 sec. 5 for cosmological glasses).
//! Because the tile is periodic it tiles space seamlessly; `lattice::fill_box` scales it to the
//! requested spacing (dx = box side along x / resolution) and repeats it over the box, cutting
//! at the box faces (seamless when the box side is a whole number of tiles, i.e. `resolution` a
//! multiple of `tile`).
//!
//! `[glass] file = "glass.hdf5"` caches the tile: read if the file exists (its dimension and
//! particle count must match), else made and written there (Mithril's snapshot format).

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

use serde::{Deserialize, Serialize};

use crate::boundary::{self, BoundaryKind};
use crate::config::{Invalid, Section, check};
use crate::eos::Eos;
use crate::hydro::gradh_sph::GradhSph;
use crate::hydro::{DensitySums, Hydrodynamics};
use crate::kernel::{Kernel, M4};
use crate::math::Vector;
use crate::math::random::Random;
use crate::neighbours::{DensitySettings, density_loop, force_loop};
use crate::particles::Particles;
use crate::tree::{self, TreeKind};
use crate::viscosity::{Viscosity, ViscosityForm};

/// `[glass]`: how `lattice = "glass"` tiles are made.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Eq, Hash)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Particles along each side of the periodic tile (tile^D in all).
    pub tile: usize,
    /// Relaxation steps.
    pub steps: usize,
    /// Seed of the random start (xoshiro256**).
    pub seed: u64,
    /// Read the tile from this snapshot if it exists, else write it there; "" = neither.
    pub file: String,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            tile: 16,
            steps: 300,
            seed: 1,
            file: String::new(),
        }
    }
}

impl Section for Params {
    const NAME: &'static str = "glass";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        check((4..=128).contains(&self.tile), "glass.tile", || {
            format!("must lie in 4..=128, got {}", self.tile)
        })?;
        check(self.steps >= 1, "glass.steps", || {
            "must be at least 1".into()
        })
    }
}

/// rms(rho / rho_mean - 1) of the relaxation's random start and of the final glass, from the
/// SPH density (M4, eta = 1.2) of the periodic tile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlassStats {
    pub initial_scatter: f64,
    pub final_scatter: f64,
}

/// A tile in the periodic unit box [0, 1)^D.
type Tile = Arc<Vec<[f64; 3]>>;

pub(crate) fn cache() -> &'static Mutex<HashMap<(usize, Params), Tile>> {
    static CACHE: OnceLock<Mutex<HashMap<(usize, Params), Tile>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

thread_local! {
    /// The `[glass]` settings of the ICs being generated on this thread (set by
    /// `ics::generate` through `Scope`), read by `lattice::fill_box`.
    static CURRENT: RefCell<Params> = RefCell::new(Params::default());
}

/// Makes `p` the settings of glass lattices on this thread until dropped, after making the tile
/// (or reading it from `p.file`) so that file errors surface here, as values.
pub struct Scope {
    previous: Params,
}

impl Scope {
    pub fn enter<const D: usize>(p: &Params) -> crate::error::Result<Self> {
        prepare::<D>(p)?;
        let previous = CURRENT.with(|c| c.replace(p.clone()));
        Ok(Scope { previous })
    }
}

impl Drop for Scope {
    fn drop(&mut self) {
        let prev = std::mem::take(&mut self.previous);
        CURRENT.with(|c| *c.borrow_mut() = prev);
    }
}

/// The tile for `p` in D dimensions: from the cache, the file, or a fresh relaxation (written
/// to the file if one is named).
fn prepare<const D: usize>(p: &Params) -> crate::error::Result<Tile> {
    let key = (D, p.clone());
    if let Some(t) = cache().lock().unwrap().get(&key) {
        return Ok(t.clone());
    }
    let path = Path::new(&p.file);
    let points: Vec<Vector<D>> = if !p.file.is_empty() && path.exists() {
        read_tile::<D>(path, p.tile)?
    } else {
        let (pts, _) = relax::<D>(p)?;
        if !p.file.is_empty() {
            write_tile(path, &pts)?;
        }
        pts
    };
    let tile: Tile = Arc::new(points.iter().map(pad).collect());
    cache().lock().unwrap().insert(key, tile.clone());
    Ok(tile)
}

fn pad<const D: usize>(x: &Vector<D>) -> [f64; 3] {
    let mut a = [0.0; 3];
    a[..D].copy_from_slice(&x.0);
    a
}

/// The glass tile of the current settings (made on first use, without a file).
fn current_tile<const D: usize>() -> Tile {
    let p = CURRENT.with(|c| c.borrow().clone());
    match prepare::<D>(&p) {
        Ok(t) => t,
        // Only file I/O can fail, and `Scope::enter` has already done it for these settings;
        // without a file, relaxation of a random start in a periodic box does not fail in
        // practice, but if it does, fall back to the settings without a file.
        Err(_) => prepare::<D>(&Params {
            file: String::new(),
            ..p
        })
        .expect("glass relaxation of the periodic tile"),
    }
}

/// Glass points filling [lo, hi] at mean spacing `dx`: the current tile scaled to side
/// tile x dx, repeated over the box and cut at its faces.
pub fn fill_box<const D: usize>(lo: Vector<D>, hi: Vector<D>, dx: f64) -> Vec<Vector<D>> {
    let tile = current_tile::<D>();
    let n_side = (tile.len() as f64).powf(1.0 / D as f64).round();
    let side = n_side * dx;
    let mut counts = [1usize; 3];
    for k in 0..D {
        counts[k] = (((hi[k] - lo[k]) / side) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    }
    let mut out = Vec::new();
    for iz in 0..counts[2] {
        for iy in 0..counts[1] {
            for ix in 0..counts[0] {
                let offset = [ix, iy, iz];
                for q in tile.iter() {
                    let mut x = lo;
                    let mut inside = true;
                    for k in 0..D {
                        x[k] += (offset[k] as f64 + q[k]) * side;
                        inside &= x[k] < hi[k];
                    }
                    if inside {
                        out.push(x);
                    }
                }
            }
        }
    }
    out
}

/// rms(rho / rho_mean - 1).
fn scatter(rho: &[f64]) -> f64 {
    let mean = rho.iter().sum::<f64>() / rho.len() as f64;
    (rho.iter().map(|r| (r / mean - 1.0).powi(2)).sum::<f64>() / rho.len() as f64).sqrt()
}

/// Relaxes `tile`^D random points in the periodic unit box into a glass (see the module docs).
/// Returns the points in [0, 1)^D and the density scatter before and after.
pub fn relax<const D: usize>(p: &Params) -> crate::error::Result<(Vec<Vector<D>>, GlassStats)> {
    let n = p.tile.pow(D as u32);
    let dx = 1.0 / p.tile as f64;
    let eta = 1.2;
    let mut rng = Random::new(p.seed);
    let mut parts = Particles::<D>::with_capacity(n);
    for id in 0..n {
        let x = Vector::<D>::from_fn(|_| rng.uniform());
        parts.push(id as u64, 1.0 / n as f64, x, Vector::zero(), 1.0, eta * dx);
    }
    let bparams = boundary::Params {
        box_min: Some(vec![0.0; D]),
        box_max: Some(vec![1.0; D]),
        x: BoundaryKind::Periodic,
        y: BoundaryKind::Periodic,
        z: BoundaryKind::Periodic,
    };
    let b = bparams.build::<D>();
    let scheme = GradhSph::new(
        Eos::Isothermal {
            sound_speed: 1.0,
            gamma: 5.0 / 3.0,
        },
        Viscosity {
            form: ViscosityForm::None,
            beta: 0.0,
            switch: crate::viscosity::switch::Switch::new(&crate::viscosity::Params::default()),
        },
        0.3,
    );
    let settings = DensitySettings {
        eta,
        tolerance: 1e-6,
        max_iterations: 100,
        velocity_gradient: false,
        h_from_weight: false,
    };
    let mut sums: Vec<DensitySums<D>> = Vec::new();
    let mut acc = crate::neighbours::PairSums::default();
    // Drag time dx / c_s: about critical for the modes a few spacings long.
    let tau = dx;
    let mut initial_scatter = f64::NAN;
    for step in 0..=p.steps {
        let (mut tree, perm) = tree::build(TreeKind::Kd, &parts.pos, 32);
        parts.permute(&perm);
        let support: Vec<f64> = parts.h.iter().map(|h| M4::SUPPORT * h).collect();
        tree.restock(&parts.pos, &support);
        density_loop::<M4, D>(
            &tree,
            &parts,
            &b,
            &settings,
            None,
            None,
            None,
            step as u64,
            0.0,
            &mut sums,
        )?;
        for (i, s) in sums.iter().enumerate() {
            parts.h[i] = s.h;
            parts.rho[i] = s.rho;
            scheme.finish_density(&mut parts, i, s);
        }
        if step == 0 {
            initial_scatter = scatter(&parts.rho);
        }
        if step == p.steps {
            break;
        }
        let support: Vec<f64> = parts.h.iter().map(|h| M4::SUPPORT * h).collect();
        tree.restock(&parts.pos, &support);
        force_loop(&scheme, &tree, &parts, &b, None, None, &mut acc);
        for (i, a) in acc.iter().enumerate() {
            scheme.finish_force(&mut parts, i, a);
        }
        // Courant-limited step (c_s = 1) and the drag integrated exactly over it.
        let h_min = parts.h.iter().cloned().fold(f64::INFINITY, f64::min);
        let dt = 0.3 * h_min;
        let damp = (-dt / tau).exp();
        for i in 0..parts.len() {
            let mut v = (parts.vel[i] + parts.acc[i] * dt) * damp;
            parts.pos[i] += v * dt;
            b.apply(&mut parts.pos[i], &mut v);
            parts.vel[i] = v;
        }
    }
    let stats = GlassStats {
        initial_scatter,
        final_scatter: scatter(&parts.rho),
    };
    // Sorted by id, so a tile does not depend on the tree's ordering.
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by_key(|&i| parts.id[i]);
    Ok((order.iter().map(|&i| parts.pos[i]).collect(), stats))
}

fn write_tile<const D: usize>(path: &Path, pts: &[Vector<D>]) -> crate::error::Result<()> {
    let n = pts.len();
    let dx = (1.0 / n as f64).powf(1.0 / D as f64);
    let mut parts = Particles::<D>::with_capacity(n);
    for (id, x) in pts.iter().enumerate() {
        parts.push(id as u64, 1.0 / n as f64, *x, Vector::zero(), 0.0, 1.2 * dx);
    }
    parts.rho.iter_mut().for_each(|r| *r = 1.0);
    let mut box_max = [0.0; 3];
    box_max[..D].iter_mut().for_each(|v| *v = 1.0);
    let mut periodic = [false; 3];
    periodic[..D].iter_mut().for_each(|v| *v = true);
    let meta = crate::io::snapshot::SnapshotMeta {
        time: 0.0,
        step: 0,
        dimension: D,
        box_min: [0.0; 3],
        box_max,
        periodic,
        parameters: toml::Table::new(),
        kind: crate::particles::ParticleKind::Gas,
        ..Default::default()
    };
    crate::io::snapshot::write_snapshot(path, &parts, &meta)?;
    Ok(())
}

fn read_tile<const D: usize>(path: &Path, tile: usize) -> crate::error::Result<Vec<Vector<D>>> {
    let (parts, _) = crate::io::snapshot::read_snapshot::<D>(path)?;
    let n = tile.pow(D as u32);
    if parts.len() != n
        || !parts
            .pos
            .iter()
            .all(|x| x.0.iter().all(|v| (0.0..1.0).contains(v)))
    {
        return Err(crate::error::Error::Ics(format!(
            "glass.file: {} holds {} particles, not a {D}D glass tile of glass.tile^{D} = {n} in the unit box",
            path.display(),
            parts.len()
        )));
    }
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by_key(|&i| parts.id[i]);
    Ok(order.iter().map(|&i| parts.pos[i]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The glass's SPH density scatter against that of its random start.
    #[test]
    fn relaxed_glass_has_uniform_density() {
        for (d, p) in [
            (
                2,
                Params {
                    tile: 32,
                    ..Default::default()
                },
            ),
            (
                3,
                Params {
                    tile: 12,
                    ..Default::default()
                },
            ),
        ] {
            let t = std::time::Instant::now();
            let stats = if d == 2 {
                relax::<2>(&p).unwrap().1
            } else {
                relax::<3>(&p).unwrap().1
            };
            println!(
                "glass {d}D tile {}: rms(rho/rho_mean - 1) {:.3e} -> {:.3e} in {} steps, {:.2} s",
                p.tile,
                stats.initial_scatter,
                stats.final_scatter,
                p.steps,
                t.elapsed().as_secs_f64()
            );
            assert!(stats.final_scatter < 0.01, "{d}D: {stats:?}");
            assert!(
                stats.final_scatter < 0.05 * stats.initial_scatter,
                "{d}D: {stats:?}"
            );
        }
    }
}
