//! `mithril bench`: particle-updates per second per thread on standard problems.
//!
//! One update is one particle's density (h-rho solve) plus its hydro force. Only the step
//! itself is timed (tree build, density, forces, kicks and drift), not set-up or output. The
//! last column is the fastest single step, the figure least affected by other load on a shared
//! machine.
//!
//! The block-timestep line runs the same Sedov blast with `time.block_levels = BLOCK_LEVELS`
//! for `steps` whole cycles (every particle synchronised at the end of each) and counts only
//! the updates of active particles; all sub-step work (drift and prediction of every particle,
//! tree re-stocking, the limiter's neighbour pass) is in the time. Its last column is the mean
//! fraction of particles active per sub-step. Both lines end with the simulated time reached
//! (from t = 0), so wall-clock per simulated time can be compared as well as updates/s.

use std::time::Instant;

use anyhow::Result;
use mithril::boundary::Boundary;
use mithril::config::Validated;
use mithril::gravity::solver::{Gravity, PlummerLaw};
use mithril::gravity::{Mac, Method, Order};
use mithril::kernel::M4;
use mithril::math::Vector;
use mithril::parameters::Parameters;
use mithril::simulation::{Simulation, gradh_scheme};
use mithril::tree::{self, TreeKind};

/// CPU time consumed so far by all threads of this process, in seconds, from the scheduler's
/// per-thread run times (`/proc/self/task/*/schedstat`, nanoseconds; Linux). Unlike wall time
/// it excludes the time the threads wait for a core, so on a shared, oversubscribed machine
/// it measures the work itself. None where the kernel does not provide it.
pub fn cpu_seconds() -> Option<f64> {
    let mut ns = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let text = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        ns += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// A 3D Sedov blast at `n`^3 particles, as in `examples/sedov_3d.toml`.
fn sedov_params(n: usize, out: &str, sets: &[String]) -> Result<Validated<Parameters>> {
    let text = format!(
        r#"
[simulation]
dimensions = 3
t_end = 0.1
[output]
dir = "{out}"
snapshot_dt = 1.0
# The bench's own scratch folder: a leftover of an interrupted bench is replaced.
overwrite = true
[eos]
gamma = 1.6666666666666667
[boundary]
box_min = [-0.5, -0.5, -0.5]
box_max = [0.5, 0.5, 0.5]
x = "periodic"
y = "periodic"
z = "periodic"
[ics]
kind = "sedov"
resolution = {n}
"#
    );
    Ok(Parameters::from_toml_str(&text, "bench", sets)?)
}

/// Runs the benchmark cases and prints one line per case.
pub fn run(sizes: &[usize], steps: u64) -> Result<()> {
    let threads = rayon::current_num_threads();
    println!(
        "case                 particles  steps  seconds  updates/s/thread  best step        (threads: {threads})"
    );
    for &n in sizes {
        let dir = std::env::temp_dir().join(format!("mithril-bench-sedov-{n}"));
        let params = sedov_params(n, &dir.display().to_string(), &[])?;
        let scheme = gradh_scheme::<M4>(&params);
        let mut sim = Simulation::<3, _>::new(params, scheme)?;
        let start_updates = sim.updates;
        let mut secs = 0.0;
        let mut best = f64::INFINITY;
        for _ in 0..steps {
            let t0 = Instant::now();
            let dt = sim.timestep();
            sim.advance(dt)?;
            let s = t0.elapsed().as_secs_f64();
            secs += s;
            best = best.min(s);
        }
        let updates = (sim.updates - start_updates) as f64;
        let per_thread = |s: f64, u: f64| u / s / threads as f64;
        println!(
            "sedov_3d {:>4}^3      {:>9}  {:>5}  {:>7.3}  {:>16.4e}  {:>16.4e}  (t = {:.3e})",
            n,
            sim.parts.len(),
            steps,
            secs,
            per_thread(secs, updates),
            per_thread(best, sim.parts.len() as f64),
            sim.time
        );
        let _ = std::fs::remove_dir_all(&dir);
        run_block(n, steps)?;
    }
    Ok(())
}

/// Timestep levels of the block-timestep benchmark.
const BLOCK_LEVELS: u32 = 8;

/// The Sedov blast with block timesteps: `cycles` whole cycles, active updates only.
fn run_block(n: usize, cycles: u64) -> Result<()> {
    let threads = rayon::current_num_threads();
    let dir = std::env::temp_dir().join(format!("mithril-bench-sedov-block-{n}"));
    let levels = format!("time.block_levels={BLOCK_LEVELS}");
    let params = sedov_params(n, &dir.display().to_string(), &[levels])?;
    let scheme = gradh_scheme::<M4>(&params);
    let mut sim = Simulation::<3, _>::new(params, scheme)?;
    let start_updates = sim.updates;
    let (mut secs, mut substeps, mut done) = (0.0, 0u64, 0u64);
    while done < cycles {
        let t0 = Instant::now();
        let r = sim.block_step(f64::INFINITY, f64::INFINITY)?;
        secs += t0.elapsed().as_secs_f64();
        substeps += 1;
        if r.synchronised {
            done += 1;
        }
    }
    let updates = (sim.updates - start_updates) as f64;
    println!(
        "sedov_3d {:>4}^3 block {:>9}  {:>5}  {:>7.3}  {:>16.4e}  active {:>8.3}%  (t = {:.3e}; {} levels, {} sub-steps)",
        n,
        sim.parts.len(),
        cycles,
        secs,
        updates / secs / threads as f64,
        100.0 * updates / (substeps as f64 * sim.parts.len() as f64),
        sim.time,
        BLOCK_LEVELS,
        substeps
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// A Plummer sphere of `n` collisionless particles (scale radius 1, truncated at 10).
fn plummer_params(n: usize) -> Result<Validated<Parameters>> {
    let text = format!(
        r#"
[simulation]
dimensions = 3
[hydro]
scheme = "none"
[gravity]
enabled = true
softening = 1e-3
[ics]
kind = "plummer"
particles = {n}
"#
    );
    Ok(Parameters::from_toml_str(&text, "bench", &[])?)
}

/// Tree gravity on a Plummer sphere: quadrupole with the GADGET relative criterion, its
/// tolerance tuned (loosest first) to the first value whose 99th-percentile force error
/// against direct summation, on a sample of 2000 particles, is at most 1e-3 (or fixed by
/// `fixed_tolerance`, for scaling at constant settings). The timed evaluation (best of three)
/// includes the tree build and the cell moments; its phases are printed after it.
pub fn run_gravity(sizes: &[usize], leaf_size: usize, fixed_tolerance: Option<f64>) -> Result<()> {
    let threads = rayon::current_num_threads();
    println!(
        "case                 particles  tolerance  p99 error  interactions  seconds  particles/s/thread  [build  moments  walk] s  cpu s"
    );
    let mut first: Option<(usize, f64, f64)> = None;
    for &n in sizes {
        let params = plummer_params(n)?;
        let mut parts = params.initial_particles::<3>()?;
        let eps = params.gravity.softening;
        parts.h.iter_mut().for_each(|h| *h = eps);
        let open = Boundary::<3>::open();
        let (mut tr, perm) = tree::build(TreeKind::Kd, &parts.pos, leaf_size);
        parts.permute(&perm);
        tr.restock(&parts.pos, &vec![0.0; n]);
        let sample: Vec<usize> = (0..2000.min(n)).map(|k| k * n / 2000.min(n)).collect();
        let mut gp = params.gravity.clone();
        gp.method = Method::Tree;
        gp.multipole = Order::Quadrupole;
        let mut reference = Gravity::new(gp.clone(), PlummerLaw { eps2: eps * eps });
        let exact = reference.direct_at(&parts, &sample);
        // A geometric first evaluation supplies the previous accelerations, as on step 0.
        gp.mac = Mac::Geometric;
        gp.theta = 0.5;
        let mut geometric = Gravity::new(gp.clone(), PlummerLaw { eps2: eps * eps });
        geometric.compute(&tr, &mut parts, &open);
        let mut chosen = None;
        let tolerances = match fixed_tolerance {
            Some(t) => vec![t],
            None => vec![1.6e-2, 8e-3, 4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4],
        };
        for tol in tolerances {
            gp.mac = Mac::Gadget;
            gp.tolerance = tol;
            let mut g = Gravity::new(gp.clone(), PlummerLaw { eps2: eps * eps });
            let mut trial = parts.clone();
            trial.acc.iter_mut().for_each(|a| *a = Vector::zero());
            let stats = g.compute(&tr, &mut trial, &open);
            let mut err: Vec<f64> = sample
                .iter()
                .zip(&exact)
                .map(|(&i, e)| (trial.acc[i] - *e).norm() / e.norm())
                .collect();
            err.sort_by(f64::total_cmp);
            let p99 = err[(err.len() - 1) * 99 / 100];
            if p99 <= 1e-3 || fixed_tolerance.is_some() {
                chosen = Some((tol, p99, stats.per_particle(n)));
                break;
            }
        }
        let Some((tol, p99, inter)) = chosen else {
            println!("gravity_plummer {n:>8}  no tolerance reached p99 <= 1e-3");
            continue;
        };
        gp.tolerance = tol;
        // Best of three timed evaluations (the machines are shared and noisy).
        let mut best = (f64::INFINITY, 0.0, Default::default(), f64::NAN);
        for _ in 0..3 {
            let mut g = Gravity::new(gp.clone(), PlummerLaw { eps2: eps * eps });
            let c0 = cpu_seconds();
            let t0 = Instant::now();
            let (mut tr2, perm2) = tree::build(TreeKind::Kd, &parts.pos, leaf_size);
            parts.permute(&perm2);
            tr2.restock(&parts.pos, &vec![0.0; n]);
            let build = t0.elapsed().as_secs_f64();
            parts.acc.iter_mut().for_each(|a| *a = Vector::zero());
            let stats = g.compute(&tr2, &mut parts, &open);
            let secs = t0.elapsed().as_secs_f64();
            let cpu = match (c0, cpu_seconds()) {
                (Some(a), Some(b)) => b - a,
                _ => f64::NAN,
            };
            if secs < best.0 {
                best = (secs, build, stats, cpu);
            }
        }
        let (secs, build, stats, cpu) = best;
        println!(
            "gravity_plummer {:>8}  {:>9.2e}  {:>9.2e}  {:>12.0}  {:>7.3}  {:>18.4e}  [{:.3}  {:.3}  {:.3}]  {:.3}",
            n,
            tol,
            p99,
            inter,
            secs,
            n as f64 / secs / threads as f64,
            build,
            stats.seconds_moments,
            stats.seconds_walk,
            cpu,
        );
        match first {
            None => first = Some((n, secs, cpu)),
            Some((n0, s0, c0)) => {
                let nlogn = (n as f64 * (n as f64).ln()) / (n0 as f64 * (n0 as f64).ln());
                println!(
                    "  ratio to N = {n0}: wall {:.2}, cpu {:.2} (N log N: {:.2})",
                    secs / s0,
                    cpu / c0,
                    nlogn
                );
            }
        }
    }
    Ok(())
}
