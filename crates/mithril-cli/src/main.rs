//! The `mithril` command line.

mod bench;
mod font;
mod plot;
mod profile;
mod validate;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use mithril::parameters::Parameters;
use mithril::simulation::{self, Monitor, StepReport};

#[derive(Parser)]
#[command(
    name = "mithril",
    version,
    about = "SPH hydrodynamics and tree gravity for astrophysics"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a simulation from a parameter file.
    Run {
        /// Parameter file (TOML).
        #[arg(required_unless_present = "restart", conflicts_with = "restart")]
        params: Option<PathBuf>,
        /// Continue the interrupted run whose output folder is DIR from its newest valid
        /// checkpoint (with its stored parameters; --set may change e.g. simulation.t_end).
        #[arg(long, value_name = "DIR")]
        restart: Option<PathBuf>,
        /// Override a parameter: --set key.path=value (TOML value syntax; bare words are strings).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Remove another run's snapshots, checkpoints and conserved.csv from the output
        /// folder first (as output.overwrite = true); without it such a folder is refused.
        #[arg(long, conflicts_with = "restart")]
        overwrite: bool,
        /// No progress bar; only errors are printed.
        #[arg(long, short)]
        quiet: bool,
        /// In a batch job (standard error not a terminal): seconds between progress lines.
        #[arg(long, value_name = "SECONDS", default_value_t = 60.0)]
        log_every: f64,
    },
    /// Measure particle-updates per second per thread (3D Sedov, global timestep) and
    /// tree-gravity particles per second per thread (Plummer sphere, p99 error <= 1e-3).
    Bench {
        /// Particles per side of the Sedov cases (empty: none).
        #[arg(long, value_delimiter = ',', default_values_t = [32, 64])]
        sizes: Vec<usize>,
        /// Particle numbers of the gravity cases (0: none).
        #[arg(long, value_delimiter = ',', default_values_t = [100_000])]
        gravity_sizes: Vec<usize>,
        /// Leaf (group) size of the tree in the gravity cases.
        #[arg(long, default_value_t = 16)]
        gravity_leaf: usize,
        /// Fix the gravity cases' GADGET tolerance instead of tuning it to p99 <= 1e-3 (for
        /// scaling at constant settings).
        #[arg(long)]
        gravity_tolerance: Option<f64>,
        /// Fix the `fmm` gravity cases' opening angle instead of tuning it.
        #[arg(long)]
        gravity_theta: Option<f64>,
        /// Steps timed per case.
        #[arg(long, default_value_t = 5)]
        steps: u64,
        /// Whole cycles of the block-timestep case (0: skip it; default: --steps).
        #[arg(long)]
        block_cycles: Option<u64>,
        /// Timed rounds per case (of `--steps` steps; the gravity evaluation is repeated as
        /// often): the fastest is reported, with the median beside it.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Where the machine-readable results go (JSON).
        #[arg(long, default_value = "bench.json")]
        json: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Override a parameter of the Sedov cases (e.g. --set tree.leaf_size=16), as `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Run the validation suite: standard problems against their analytic solutions, with a
    /// Markdown report (DIR/report.md) and one PNG figure per problem. Fails if any check fails.
    Validate {
        /// CI sizes: the whole suite in a few minutes on one core (the default).
        #[arg(long, conflicts_with = "full")]
        quick: bool,
        /// Larger N for published-quality figures (tens of minutes).
        #[arg(long)]
        full: bool,
        /// Run only these problems (comma-separated names; default: all).
        #[arg(long, value_delimiter = ',', value_name = "NAME")]
        only: Vec<String>,
        /// Output folder for report.md, the figures and the runs' snapshots.
        #[arg(long, default_value = "validation")]
        out: PathBuf,
        /// Hydro schemes run side by side on each hydrodynamics problem, reported with their
        /// error norms and CPU times (comma-separated `hydro.scheme` names, or `none`).
        #[arg(
            long,
            value_delimiter = ',',
            value_name = "SCHEME",
            default_value = "gradh_sph,pressure_entropy_sph,mfm,mfv"
        )]
        schemes: Vec<String>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Draw a snapshot's gas as a PNG: an SPH-interpolated projection (column density, or a
    /// field's density-weighted mean along the line of sight) or a slice, with the run's
    /// kernel, axes in its code units and a colour bar.
    Plot {
        /// Snapshot (HDF5), or with --movie an output folder.
        snapshot: PathBuf,
        /// Draw every snapshot_NNNN.hdf5 of the output folder SNAPSHOT, one frame each with one
        /// colour range, into --out (default: SNAPSHOT/movie).
        #[arg(long)]
        movie: bool,
        /// Project FIELD along --axis (`density` gives the column density).
        #[arg(
            long,
            value_name = "FIELD",
            conflicts_with_all = ["slice", "profile"],
            required_unless_present_any = ["slice", "profile"]
        )]
        projection: Option<String>,
        /// Slice FIELD through the plane --axis = --at.
        #[arg(long, value_name = "FIELD", conflicts_with = "profile")]
        slice: Option<String>,
        /// The mass-weighted radial profile of FIELD about --center, with the exact solution of
        /// the run's problem where there is one (Sedov, the Evrard reference at t = 0.8).
        #[arg(long, value_name = "FIELD", conflicts_with = "movie")]
        profile: Option<String>,
        /// The profile's centre (default: the box centre, else the centre of mass).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        center: Option<Vec<f64>>,
        /// Radial bins of the profile.
        #[arg(long, default_value_t = 50)]
        bins: usize,
        /// Line-of-sight axis: x, y or z (2D runs: z).
        #[arg(long, default_value = "z")]
        axis: String,
        /// The window on the image's axes: a_min,a_max,b_min,b_max (default: the box).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        extent: Option<Vec<f64>>,
        /// Pixels across the image (horizontally).
        #[arg(long, default_value_t = 800)]
        pixels: usize,
        /// Coordinate of the slice plane on --axis (default: the box centre).
        #[arg(long, allow_negative_numbers = true)]
        at: Option<f64>,
        /// Colour by log10 of the values.
        #[arg(long)]
        log: bool,
        /// Leave out the markers of the snapshot's sinks (circles) and stars (crosses).
        #[arg(long)]
        no_markers: bool,
        /// Output PNG (default: SNAPSHOT_FIELD_KIND_AXIS.png next to the snapshot); with
        /// --movie the folder of the frames.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Validate a parameter file and print the resolved parameters (defaults filled in).
    Check {
        params: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// How a run reports its progress on standard error: a progress bar over simulated time on a
/// terminal; in a batch job (standard error not a terminal) one line every `log_every`
/// seconds with step, t, dt, wall time, particle-updates/s and the ETA, which a scheduler's
/// log file keeps readable.
struct Progress {
    bar: ProgressBar,
    quiet: bool,
    /// Seconds between progress lines in batch mode (`None`: a terminal, the bar).
    log_every: Option<f64>,
    started: Instant,
    last_line: Instant,
    last: Option<StepReport>,
    /// Set by SIGINT or SIGTERM.
    stop: Arc<AtomicBool>,
}

const TICKS: u64 = 10_000;

impl Progress {
    fn new(quiet: bool, log_every: f64) -> Self {
        let batch = !std::io::stderr().is_terminal();
        let bar = if quiet || batch {
            ProgressBar::hidden()
        } else {
            let bar =
                ProgressBar::with_draw_target(Some(TICKS), ProgressDrawTarget::stderr_with_hz(5));
            bar.set_style(
                ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:30}] {percent:>3}% {msg} ETA {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar.enable_steady_tick(Duration::from_millis(500));
            bar
        };
        let now = Instant::now();
        Self {
            bar,
            quiet,
            log_every: (batch && !quiet).then_some(log_every),
            started: now,
            last_line: now,
            last: None,
            stop: Arc::new(AtomicBool::new(false)),
        }
    }

    /// "step 120  t = 1.2e-1 / 2.0e-1  dt = 1.0e-3  wall 0:00:12  2.1e5 updates/s  ETA 0:00:08".
    fn batch_line(&self, r: &StepReport) -> String {
        let wall = self.started.elapsed().as_secs_f64();
        let rate = if wall > 0.0 {
            r.updates as f64 / wall
        } else {
            0.0
        };
        let eta = if r.time > 0.0 && r.t_end > r.time {
            hms(wall * (r.t_end - r.time) / r.time)
        } else {
            "-".into()
        };
        format!(
            "step {}  t = {:.4e} / {:.4e}  dt = {:.3e}  wall {}  {:.3e} updates/s  ETA {eta}",
            r.step,
            r.time,
            r.t_end,
            r.dt,
            hms(wall),
            rate
        )
    }

    /// The last line of a run: wall time and mean particle-updates/s.
    fn final_line(&self) -> Option<String> {
        let r = self.last?;
        let wall = self.started.elapsed().as_secs_f64();
        Some(format!(
            "wall time {} ({wall:.1} s), {} particle-updates, {:.3e} updates/s on average",
            hms(wall),
            r.updates,
            r.updates as f64 / wall.max(1e-9)
        ))
    }

    /// SIGINT and SIGTERM from now on ask the run to stop at the end of its step.
    fn stop_on_signals(self) -> Result<Self> {
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(signal, Arc::clone(&self.stop))
                .context("cannot install the signal handlers")?;
        }
        Ok(self)
    }
}

impl Monitor for Progress {
    fn log(&mut self, message: &str) {
        if self.quiet {
            return;
        }
        if self.bar.is_hidden() {
            eprintln!("mithril: {message}");
        } else {
            self.bar.println(format!("mithril: {message}"));
        }
    }

    fn step(&mut self, r: &StepReport) {
        self.last = Some(*r);
        if let Some(every) = self.log_every {
            if self.last_line.elapsed().as_secs_f64() >= every {
                self.last_line = Instant::now();
                eprintln!("mithril: {}", self.batch_line(r));
            }
            return;
        }
        let frac = if r.t_end > 0.0 {
            (r.time / r.t_end).clamp(0.0, 1.0)
        } else {
            1.0
        };
        self.bar.set_position((frac * TICKS as f64) as u64);
        self.bar.set_message(format!(
            "t = {:.4e} step {} dt = {:.3e}",
            r.time, r.step, r.dt
        ));
    }

    fn stop_requested(&mut self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    fn finish(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// Seconds as h:mm:ss.
fn hms(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}

/// Exit status of a run stopped by a signal after writing its checkpoint.
const EXIT_STOPPED: u8 = 3;

fn main() -> ExitCode {
    mithril::io::provenance::set_build(mithril::io::provenance::Build {
        git_hash: env!("MITHRIL_GIT_HASH").into(),
        profile: env!("MITHRIL_PROFILE").into(),
        target_features: env!("MITHRIL_TARGET_FEATURES").into(),
        compiler: env!("MITHRIL_COMPILER").into(),
    });
    match execute(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// `--threads`: at least 1; more than the cores available is capped to them, with a message
/// (oversubscribed threads only slow the loops down).
fn set_threads(threads: Option<usize>) -> Result<()> {
    if let Some(mut n) = threads {
        anyhow::ensure!(n >= 1, "--threads: must be at least 1, got {n}");
        if let Ok(cores) = std::thread::available_parallelism()
            && n > cores.get()
        {
            eprintln!(
                "mithril: --threads {n} is more than the {} cores available: using {}",
                cores.get(),
                cores.get()
            );
            n = cores.get();
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot configure the thread pool")?;
    }
    Ok(())
}

fn execute(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Bench {
            sizes,
            gravity_sizes,
            gravity_leaf,
            gravity_tolerance,
            gravity_theta,
            steps,
            threads,
            repeats,
            json,
            block_cycles,
            set,
        } => {
            set_threads(threads)?;
            if repeats == 0 || steps == 0 {
                anyhow::bail!("--repeats and --steps must be at least 1");
            }
            let sizes: Vec<usize> = sizes.into_iter().filter(|&n| n > 0).collect();
            let gravity_sizes: Vec<usize> = gravity_sizes.into_iter().filter(|&n| n > 0).collect();
            let mut report = bench::Report::new();
            if !sizes.is_empty() {
                bench::run(
                    &sizes,
                    steps,
                    repeats,
                    block_cycles.unwrap_or(steps),
                    &set,
                    &mut report,
                )?;
            }
            if !gravity_sizes.is_empty() {
                bench::run_gravity(
                    &gravity_sizes,
                    gravity_leaf,
                    gravity_tolerance,
                    gravity_theta,
                    repeats,
                    &mut report,
                )?;
            }
            report.write(&json)?;
            println!("results written to {}", json.display());
        }
        Command::Run {
            params,
            restart,
            mut set,
            threads,
            overwrite,
            quiet,
            log_every,
        } => {
            set_threads(threads)?;
            if overwrite {
                set.push("output.overwrite=true".into());
            }
            anyhow::ensure!(
                log_every > 0.0 && log_every.is_finite(),
                "--log-every: must be a positive number of seconds, got {log_every}"
            );
            let mut progress = Progress::new(quiet, log_every).stop_on_signals()?;
            let summary = match (&params, &restart) {
                (_, Some(dir)) => simulation::restart(dir, &set, &mut progress)?,
                (Some(params), None) => {
                    simulation::run(Parameters::load(params, &set)?, &mut progress)?
                }
                (None, None) => anyhow::bail!("give a parameter file or --restart DIR"),
            };
            if let Some(ckpt) = &summary.stopped_at {
                progress.finish();
                let dir = ckpt.parent().unwrap_or(std::path::Path::new("."));
                eprintln!(
                    "mithril: stopped on a signal at t = {:.6e}, step {}; state saved in {}\n\
                     mithril: continue with: mithril run --restart {}",
                    summary.time,
                    summary.steps,
                    ckpt.display(),
                    dir.display()
                );
                return Ok(ExitCode::from(EXIT_STOPPED));
            }
            if !quiet {
                let e0 = summary.initial.total_energy();
                let e1 = summary.last.total_energy();
                let rel = if e0 != 0.0 {
                    (e1 - e0) / e0.abs()
                } else {
                    e1 - e0
                };
                eprintln!(
                    "mithril: done: t = {:.6} after {} steps, {} snapshots, energy change {:.3e} (relative)",
                    summary.time,
                    summary.steps,
                    summary.snapshots.len(),
                    rel
                );
                if let Some(line) = progress.final_line() {
                    eprintln!("mithril: {line}");
                }
            }
        }
        Command::Validate {
            quick: _,
            full,
            only,
            out,
            schemes,
            threads,
        } => {
            set_threads(threads)?;
            let tier = if full {
                mithril::validation::Tier::Full
            } else {
                mithril::validation::Tier::Quick
            };
            let schemes = validate::parse_schemes(&schemes)?;
            validate::run(tier, &only, &schemes, &out)?;
        }
        Command::Plot {
            snapshot,
            movie,
            projection,
            slice,
            profile,
            center,
            bins,
            axis,
            extent,
            pixels,
            at,
            log,
            no_markers,
            out,
            threads,
        } => {
            set_threads(threads)?;
            if let Some(field) = profile {
                let (written, summary) = profile::run(&profile::Request {
                    snapshot,
                    field,
                    center,
                    bins,
                    out,
                })?;
                eprintln!("mithril: plot: {summary}");
                eprintln!("mithril: plot: wrote {}", written.display());
                return Ok(ExitCode::SUCCESS);
            }
            let axis = match axis.as_str() {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                other => anyhow::bail!("--axis: `{other}` is not x, y or z"),
            };
            let (is_projection, field) = match (projection, slice) {
                (Some(f), _) => (true, f),
                (None, Some(f)) => (false, f),
                (None, None) => anyhow::bail!("give --projection FIELD or --slice FIELD"),
            };
            if let Some(e) = &extent
                && e.len() != 4
            {
                anyhow::bail!("--extent: give four numbers a_min,a_max,b_min,b_max, got {e:?}");
            }
            let request = plot::Request {
                snapshot,
                projection: is_projection,
                field,
                axis,
                extent: extent.map(|e| [e[0], e[1], e[2], e[3]]),
                pixels,
                at,
                log,
                markers: !no_markers,
                out,
            };
            if movie {
                let frames = plot::movie(&request)?;
                let folder = frames[0].parent().unwrap_or(std::path::Path::new("."));
                eprintln!(
                    "mithril: plot: wrote {} frames in {}",
                    frames.len(),
                    folder.display()
                );
            } else {
                if request.snapshot.is_dir() {
                    anyhow::bail!(
                        "{} is a folder: give --movie to draw each of its snapshots",
                        request.snapshot.display()
                    );
                }
                let written = plot::run(&request)?;
                eprintln!("mithril: plot: wrote {}", written.display());
            }
        }
        Command::Check { params, set } => {
            let p = Parameters::load(&params, &set)?;
            print!("{}", p.to_toml_string());
            // A TOML comment, so that the output stays a parameter file.
            println!("\n# {}", p.snapshot_plan());
        }
    }
    Ok(ExitCode::SUCCESS)
}
