//! `mithril bench`: particle-updates per second per thread on standard problems, with the
//! phase breakdown of the step, printed and written to a machine-readable `bench.json`.
//!
//! One update is one particle's density (h-rho solve) plus its hydro force. Only the step
//! itself is timed (tree build, density, forces, kicks and drift), not set-up or output.
//!
//! The global-timestep case runs `repeats` rounds of `steps` steps on one simulation and
//! reports the fastest round (the figure least affected by other load on a shared machine),
//! with the median of the rounds beside it, and the fastest round's phases: tree (build and
//! re-stocking), density, force, gravity, and kick/drift (the rest of the step: kicks, drifts,
//! timestep selection, bookkeeping).
//!
//! The block-timestep case runs the same Sedov blast with `time.block_levels = BLOCK_LEVELS`
//! for `--block-cycles` whole cycles (every particle synchronised at the end of each), each
//! cycle one round, and counts only the updates of active particles; all sub-step work (drift
//! and prediction of every particle, tree re-stocking, the limiter's level exchange) is in the
//! time. It also reports the mean fraction of particles active per sub-step, and the rate of
//! global steps from the state the cycles reached, so that the cost of an update on block
//! steps is compared with that of a global-step update on the same flow. Both cases give
//! the simulated time reached (from t = 0), so wall-clock per simulated time can be compared
//! as well as updates/s.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use mithril::boundary::Boundary;
use mithril::config::Validated;
use mithril::gravity::solver::{Gravity, PlummerLaw};
use mithril::gravity::{Mac, Method, Order};
use mithril::io::timings::PhaseSeconds;
use mithril::math::Vector;
use mithril::parameters::Parameters;
use mithril::simulation::{Simulation, gradh_scheme};
use mithril::tree::{self, TreeKind};
use serde::Serialize;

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

/// What the bench measures, as written to `bench.json`.
#[derive(Serialize, Default)]
pub struct Report {
    pub version: &'static str,
    pub threads: usize,
    /// The processor, as the operating system names it (empty where unknown).
    pub cpu: String,
    pub sph: Vec<SphCase>,
    pub block: Vec<BlockCase>,
    pub gravity: Vec<GravityCase>,
}

/// Wall-clock seconds of the parts of a round.
#[derive(Serialize, Clone, Copy, Default)]
pub struct Phases {
    pub tree: f64,
    pub density: f64,
    pub force: f64,
    pub gravity: f64,
    /// Everything else in the step: kicks, drifts, timestep selection, bookkeeping.
    pub kick_drift: f64,
}

impl Phases {
    /// The phases of a round of `wall` seconds whose phase clocks advanced from `a` to `b`.
    fn between(a: &PhaseSeconds, b: &PhaseSeconds, wall: f64) -> Self {
        let tree = b.tree - a.tree;
        let density = b.density - a.density;
        let force = b.force - a.force;
        let gravity = b.gravity - a.gravity;
        let io = b.io - a.io;
        Self {
            tree,
            density,
            force,
            gravity,
            kick_drift: (wall - tree - density - force - gravity - io).max(0.0),
        }
    }

    fn line(&self, wall: f64) -> String {
        let pc = |t: f64| 100.0 * t / wall;
        format!(
            "tree {:.1}%  density {:.1}%  force {:.1}%  gravity {:.1}%  kick/drift {:.1}%",
            pc(self.tree),
            pc(self.density),
            pc(self.force),
            pc(self.gravity),
            pc(self.kick_drift)
        )
    }
}

/// One timed round.
#[derive(Serialize, Clone, Copy)]
pub struct Round {
    pub seconds: f64,
    pub updates: u64,
    pub updates_per_second_per_thread: f64,
    pub phases: Phases,
}

#[derive(Serialize)]
pub struct SphCase {
    pub case: String,
    pub particles: usize,
    pub steps_per_round: u64,
    pub best: Round,
    pub median_updates_per_second_per_thread: f64,
    pub rounds: Vec<Round>,
    pub time_reached: f64,
}

#[derive(Serialize)]
pub struct BlockCase {
    pub case: String,
    pub particles: usize,
    pub levels: u32,
    /// The fastest whole cycle.
    pub best: Round,
    pub median_updates_per_second_per_thread: f64,
    /// One round per whole cycle.
    pub rounds: Vec<Round>,
    pub substeps: u64,
    /// Mean fraction of the particles active per sub-step.
    pub active_fraction: f64,
    pub time_reached: f64,
    /// The fastest round of global steps from the state the cycles reached (the same flow).
    pub global_same_flow: Round,
    /// Cost of an active update on block steps over that of a global-step update on the same
    /// flow (the global rate over the block rate, both best rounds).
    pub cost_ratio: f64,
}

#[derive(Serialize)]
pub struct GravityCase {
    pub case: String,
    /// `tree` (particle-cell walk) or `fmm` (cell-cell walk).
    pub method: &'static str,
    pub particles: usize,
    /// The tuned setting: the GADGET tolerance (`tree`) or the opening angle (`fmm`).
    pub setting: f64,
    pub p99_error: f64,
    /// Particle-cell and particle-particle interactions per particle, plus the cell-cell
    /// interactions divided by N.
    pub interactions_per_particle: f64,
    /// |sum m a| / sum m |a|.
    pub momentum_error: f64,
    /// The fastest of the repeats: tree build, moments and walk.
    pub seconds: f64,
    pub particles_per_second_per_thread: f64,
    pub seconds_build: f64,
    pub seconds_moments: f64,
    pub seconds_walk: f64,
    pub cpu_seconds: f64,
}

impl Report {
    pub fn new() -> Self {
        Self {
            version: env!("CARGO_PKG_VERSION"),
            threads: rayon::current_num_threads(),
            cpu: cpu_model(),
            ..Default::default()
        }
    }

    /// Writes the report as JSON to `path`, atomically (temporary file, then rename).
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self)?;
        let tmp = path.with_extension("json.tmp");
        std::fs::write(&tmp, text + "\n")
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    }
}

/// The processor's model name from `/proc/cpuinfo` (Linux), or empty.
fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_default()
}

/// The median of `x` (the mean of the middle two for an even count; NaN if empty).
fn median(x: &[f64]) -> f64 {
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The median over `rounds` of the updates per second per thread.
fn median_rate(rounds: &[Round]) -> f64 {
    let rates: Vec<f64> = rounds
        .iter()
        .map(|r| r.updates_per_second_per_thread)
        .collect();
    median(&rates)
}

/// Times `body` on `sim` as one round: wall time, particle-updates and phases.
fn timed_round<S: mithril::hydro::Hydrodynamics<3>>(
    sim: &mut Simulation<3, S>,
    body: impl FnOnce(&mut Simulation<3, S>) -> Result<()>,
) -> Result<Round> {
    let threads = rayon::current_num_threads();
    let (updates0, phases0) = (sim.updates, sim.phase_seconds());
    let t0 = Instant::now();
    body(sim)?;
    let secs = t0.elapsed().as_secs_f64();
    let updates = sim.updates - updates0;
    Ok(Round {
        seconds: secs,
        updates,
        updates_per_second_per_thread: updates as f64 / secs / threads as f64,
        phases: Phases::between(&phases0, &sim.phase_seconds(), secs),
    })
}

/// `repeats` timed rounds of `steps` global steps each.
fn global_rounds<S: mithril::hydro::Hydrodynamics<3>>(
    sim: &mut Simulation<3, S>,
    steps: u64,
    repeats: usize,
) -> Result<Vec<Round>> {
    (0..repeats)
        .map(|_| {
            timed_round(sim, |sim| {
                for _ in 0..steps {
                    let dt = sim.timestep();
                    sim.advance(dt)?;
                }
                Ok(())
            })
        })
        .collect()
}

/// The fastest round (most updates per second).
fn fastest(rounds: &[Round]) -> Round {
    *rounds
        .iter()
        .max_by(|a, b| {
            a.updates_per_second_per_thread
                .total_cmp(&b.updates_per_second_per_thread)
        })
        .expect("at least one round")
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

/// Runs the Sedov cases (global and block timesteps), prints them and adds them to `report`.
pub fn run(
    sizes: &[usize],
    steps: u64,
    repeats: usize,
    block_cycles: u64,
    sets: &[String],
    report: &mut Report,
) -> Result<()> {
    let threads = rayon::current_num_threads();
    println!(
        "case                 particles  rounds x steps  best s  updates/s/thread (best)  (median)     (threads: {threads})"
    );
    for &n in sizes {
        let dir = std::env::temp_dir().join(format!("mithril-bench-sedov-{n}"));
        let params = sedov_params(n, &dir.display().to_string(), sets)?;
        let scheme = gradh_scheme(&params);
        let mut sim = Simulation::<3, _>::new(params, scheme)?;
        let rounds = global_rounds(&mut sim, steps, repeats)?;
        let best = fastest(&rounds);
        let med = median_rate(&rounds);
        println!(
            "sedov_3d {:>4}^3      {:>9}  {:>6} x {:<5}  {:>6.3}  {:>23.4e}  {:>10.4e}  (t = {:.3e})",
            n,
            sim.parts.len(),
            repeats,
            steps,
            best.seconds,
            best.updates_per_second_per_thread,
            med,
            sim.time
        );
        println!("  best round: {}", best.phases.line(best.seconds));
        report.sph.push(SphCase {
            case: format!("sedov_3d_{n}"),
            particles: sim.parts.len(),
            steps_per_round: steps,
            best,
            median_updates_per_second_per_thread: med,
            rounds,
            time_reached: sim.time,
        });
        drop(sim);
        let _ = std::fs::remove_dir_all(&dir);
        if block_cycles > 0 {
            run_block(n, block_cycles, steps, repeats, sets, report)?;
        }
    }
    Ok(())
}

/// Timestep levels of the block-timestep benchmark.
const BLOCK_LEVELS: u32 = 8;

/// The Sedov blast with block timesteps: `cycles` whole cycles, active updates only; then, for
/// the cost of an update on the same flow, `repeats` rounds of `steps` global steps from the
/// state the cycles reached.
fn run_block(
    n: usize,
    cycles: u64,
    steps: u64,
    repeats: usize,
    sets: &[String],
    report: &mut Report,
) -> Result<()> {
    let dir = std::env::temp_dir().join(format!("mithril-bench-sedov-block-{n}"));
    let mut block_sets = sets.to_vec();
    block_sets.push(format!("time.block_levels={BLOCK_LEVELS}"));
    let params = sedov_params(n, &dir.display().to_string(), &block_sets)?;
    let scheme = gradh_scheme(&params);
    let mut sim = Simulation::<3, _>::new(params, scheme)?;
    let start_updates = sim.updates;
    let mut rounds = Vec::with_capacity(cycles as usize);
    let mut substeps = 0u64;
    while (rounds.len() as u64) < cycles {
        rounds.push(timed_round(&mut sim, |sim| {
            loop {
                let r = sim.block_step(f64::INFINITY, f64::INFINITY)?;
                substeps += 1;
                if r.synchronised {
                    return Ok(());
                }
            }
        })?);
    }
    let updates = (sim.updates - start_updates) as f64;
    let active_fraction = updates / (substeps as f64 * sim.parts.len() as f64);
    let best = fastest(&rounds);
    let med = median_rate(&rounds);
    println!(
        "sedov_3d {:>4}^3 block {:>9}  {:>6} cycles  {:>6.3}  {:>23.4e}  {:>10.4e}  (t = {:.3e}; {} levels, {} sub-steps, {:.3}% active)",
        n,
        sim.parts.len(),
        cycles,
        best.seconds,
        best.updates_per_second_per_thread,
        med,
        sim.time,
        BLOCK_LEVELS,
        substeps,
        100.0 * active_fraction
    );
    println!("  best cycle: {}", best.phases.line(best.seconds));
    let same_flow = global_from(&sim, n, steps, repeats, sets)?;
    let global_best = fastest(&same_flow);
    println!(
        "  global steps from there ({repeats} x {steps}): {:.4e} updates/s/thread; an update costs {:.2}x as much on block steps",
        global_best.updates_per_second_per_thread,
        global_best.updates_per_second_per_thread / best.updates_per_second_per_thread
    );
    println!(
        "  best global round: {}",
        global_best.phases.line(global_best.seconds)
    );
    report.block.push(BlockCase {
        case: format!("sedov_3d_{n}_block"),
        particles: sim.parts.len(),
        levels: BLOCK_LEVELS,
        best,
        median_updates_per_second_per_thread: med,
        rounds,
        substeps,
        active_fraction,
        time_reached: sim.time,
        global_same_flow: global_best,
        cost_ratio: global_best.updates_per_second_per_thread / best.updates_per_second_per_thread,
    });
    drop(sim);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// `repeats` rounds of `steps` global steps on a copy of the particles of `block` (synchronised,
/// at the end of a cycle), from its time.
fn global_from<S: mithril::hydro::Hydrodynamics<3>>(
    block: &Simulation<3, S>,
    n: usize,
    steps: u64,
    repeats: usize,
    sets: &[String],
) -> Result<Vec<Round>> {
    let dir = std::env::temp_dir().join(format!("mithril-bench-sedov-after-block-{n}"));
    let mut after_sets = sets.to_vec();
    after_sets.push(format!("simulation.t_begin={:e}", block.time));
    let params = sedov_params(n, &dir.display().to_string(), &after_sets)?;
    let scheme = gradh_scheme(&params);
    let mut sim = Simulation::<3, _>::from_particles(params, scheme, block.parts.clone())?;
    let rounds = global_rounds(&mut sim, steps, repeats)?;
    drop(sim);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(rounds)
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

/// One way of computing tree gravity in the benchmark, with the settings it is tuned over.
struct GravitySetup {
    label: &'static str,
    method: Method,
    multipole: Order,
    /// GADGET tolerances (`tree`) or opening angles (`fmm`), loosest first.
    settings: Vec<f64>,
}

impl GravitySetup {
    fn apply(&self, gp: &mut mithril::gravity::Params, setting: f64) {
        gp.method = self.method;
        gp.multipole = self.multipole;
        match self.method {
            Method::Fmm => {
                gp.mac = Mac::Geometric;
                gp.theta = setting;
            }
            _ => {
                gp.mac = Mac::Gadget;
                gp.tolerance = setting;
            }
        }
    }
}

/// Tree gravity on a Plummer sphere, three ways on the same particles and tree: the
/// particle-cell walk (`tree`) with quadrupole and with octupole cells, GADGET relative
/// criterion, its tolerance tuned; and the cell-cell walk (`fmm`, octupole, its opening angle
/// tuned). Each setting is tuned, loosest first, to the first value whose 99th-percentile force
/// error against direct summation, on a sample of 2000 particles, is at most 1e-3 (or fixed by
/// `fixed_tolerance` and `fixed_theta`, for scaling at constant settings). The timed evaluation (best of `repeats`)
/// includes the tree build and the cell moments; its phases are printed after it.
pub fn run_gravity(
    sizes: &[usize],
    leaf_size: usize,
    fixed_tolerance: Option<f64>,
    fixed_theta: Option<f64>,
    repeats: usize,
    report: &mut Report,
) -> Result<()> {
    let threads = rayon::current_num_threads();
    let setups = [
        GravitySetup {
            label: "gravity_plummer",
            method: Method::Tree,
            multipole: Order::Quadrupole,
            settings: match fixed_tolerance {
                Some(t) => vec![t],
                None => vec![1.6e-2, 8e-3, 4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4],
            },
        },
        GravitySetup {
            label: "gravity_plummer_oct",
            method: Method::Tree,
            multipole: Order::Octupole,
            settings: match fixed_tolerance {
                Some(t) => vec![t],
                None => vec![
                    3.2e-2, 1.6e-2, 8e-3, 4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4,
                ],
            },
        },
        GravitySetup {
            label: "gravity_fmm",
            method: Method::Fmm,
            multipole: Order::Octupole,
            settings: match fixed_theta {
                Some(t) => vec![t],
                None => vec![0.8, 0.7, 0.6, 0.5, 0.4, 0.3],
            },
        },
    ];
    println!(
        "case                    particles    setting  p99 error  interactions  seconds  particles/s/thread  [build  moments  walk] s  cpu s  |sum m a|/sum m|a|"
    );
    let mut first: Vec<Option<(usize, f64, f64)>> = vec![None; setups.len()];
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
        for (setup, first) in setups.iter().zip(first.iter_mut()) {
            let mut chosen = None;
            for &setting in &setup.settings {
                setup.apply(&mut gp, setting);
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
                if p99 <= 1e-3 || setup.settings.len() == 1 {
                    // Momentum: |sum m a| / sum m |a| (zero for an exactly pairwise force).
                    let (mut net, mut scale) = (Vector::<3>::zero(), 0.0);
                    for i in 0..n {
                        net += trial.acc[i] * trial.mass[i];
                        scale += trial.mass[i] * trial.acc[i].norm();
                    }
                    let inter = stats.per_particle(n) + stats.local_interactions as f64 / n as f64;
                    let per = |k: u64| k as f64 / n as f64;
                    let split = (
                        per(stats.cell_interactions),
                        per(stats.particle_interactions),
                        per(stats.local_interactions),
                    );
                    chosen = Some((setting, p99, inter, split, net.norm() / scale));
                    break;
                }
            }
            let Some((setting, p99, inter, split, momentum)) = chosen else {
                println!("{} {n:>8}  no setting reached p99 <= 1e-3", setup.label);
                continue;
            };
            setup.apply(&mut gp, setting);
            // The best of the timed evaluations (the machines are shared and noisy).
            let mut best = (f64::INFINITY, 0.0, Default::default(), f64::NAN);
            for _ in 0..repeats {
                // A copy, so that the tuning of the next setup sees the slot order of `tr`.
                let mut timed = parts.clone();
                timed.acc.iter_mut().for_each(|a| *a = Vector::zero());
                let mut g = Gravity::new(gp.clone(), PlummerLaw { eps2: eps * eps });
                let c0 = cpu_seconds();
                let t0 = Instant::now();
                let (mut tr2, perm2) = tree::build(TreeKind::Kd, &timed.pos, leaf_size);
                timed.permute(&perm2);
                tr2.restock(&timed.pos, &vec![0.0; n]);
                let build = t0.elapsed().as_secs_f64();
                let stats = g.compute(&tr2, &mut timed, &open);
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
                "{:<20} {:>8}  {:>9.2e}  {:>9.2e}  {:>12.0}  {:>7.3}  {:>18.4e}  [{:.3}  {:.3}  {:.3}]  {:.3}  {:.2e}",
                setup.label,
                n,
                setting,
                p99,
                inter,
                secs,
                n as f64 / secs / threads as f64,
                build,
                stats.seconds_moments,
                stats.seconds_walk,
                cpu,
                momentum,
            );
            println!(
                "  per particle: {:.0} particle-cell, {:.0} particle-particle, {:.2} cell-cell",
                split.0, split.1, split.2
            );
            report.gravity.push(GravityCase {
                case: format!("{}_{n}", setup.label),
                method: match setup.method {
                    Method::Fmm => "fmm",
                    _ => "tree",
                },
                particles: n,
                setting,
                p99_error: p99,
                interactions_per_particle: inter,
                momentum_error: momentum,
                seconds: secs,
                particles_per_second_per_thread: n as f64 / secs / threads as f64,
                seconds_build: build,
                seconds_moments: stats.seconds_moments,
                seconds_walk: stats.seconds_walk,
                cpu_seconds: cpu,
            });
            match *first {
                None => *first = Some((n, secs, cpu)),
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
    }
    Ok(())
}
