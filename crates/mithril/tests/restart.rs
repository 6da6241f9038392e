//! Checkpoints and exact restart: a run stopped at an arbitrary step (as SIGTERM from a batch
//! scheduler stops it) and continued from its checkpoint writes snapshots and a
//! `conserved.csv` identical bit for bit to those of the run that was never interrupted.

use std::path::{Path, PathBuf};

use mithril::config::Validated;
use mithril::io::snapshot::{FieldBits, field_bits};
use mithril::parameters::Parameters;
use mithril::simulation::{self, Monitor, Silent};

/// Asks the run to stop after step `at` (what the command line does on SIGINT/SIGTERM).
struct StopAfter {
    at: u64,
    last: u64,
}

impl Monitor for StopAfter {
    fn log(&mut self, _: &str) {}
    fn step(&mut self, r: &simulation::StepReport) {
        self.last = r.step;
    }
    fn stop_requested(&mut self) -> bool {
        self.last == self.at
    }
}

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mithril-restart-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn params(text: &str, dir: &Path, sets: &[&str]) -> Validated<Parameters> {
    let mut all: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    all.push(format!(
        "output.dir={}",
        toml::Value::String(dir.display().to_string())
    ));
    Parameters::from_toml_str(text, "test", &all).unwrap_or_else(|e| panic!("{e}"))
}

fn snapshot_bits<const D: usize>(path: &Path) -> FieldBits {
    field_bits::<D>(path).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs `text` to the end once without interruption and once stopped after step `stop` and
/// restarted; asserts the two leave identical snapshots and logs.
fn assert_restart_is_exact<const D: usize>(name: &str, text: &str, sets: &[&str], stop: u64) {
    let whole_dir = out_dir(&format!("{name}-whole"));
    let cut_dir = out_dir(&format!("{name}-cut"));
    let whole = simulation::run(params(text, &whole_dir, sets), &mut Silent).unwrap();
    assert!(
        whole.steps > stop + 2,
        "{name}: the run takes only {} steps; stop at {stop} is not mid-run",
        whole.steps
    );

    let mut monitor = StopAfter { at: stop, last: 0 };
    let first = simulation::run(params(text, &cut_dir, sets), &mut monitor).unwrap();
    let ckpt = first.stopped_at.expect("the run stopped on request");
    assert_eq!(first.steps, stop);
    assert!(ckpt.is_file());
    let rest = simulation::restart(&cut_dir, &[], &mut Silent).unwrap();
    assert!(rest.stopped_at.is_none());
    assert_eq!(rest.steps, whole.steps, "{name}: step counts differ");

    let log_whole = std::fs::read(whole_dir.join("conserved.csv")).unwrap();
    let log_cut = std::fs::read(cut_dir.join("conserved.csv")).unwrap();
    assert_eq!(
        log_whole.len() as u64,
        log_cut.len() as u64,
        "{name}: conserved.csv lengths differ"
    );
    assert!(log_whole == log_cut, "{name}: conserved.csv differs");
    // timings.csv: the same rows (step, steps, time, updates), the wall times aside.
    let rows = |dir: &Path| -> Vec<String> {
        std::fs::read_to_string(dir.join("timings.csv"))
            .unwrap()
            .lines()
            .map(|l| l.split(',').take(4).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(
        rows(&whole_dir),
        rows(&cut_dir),
        "{name}: timings.csv rows differ"
    );

    assert_eq!(whole.snapshots.len(), rest.snapshots.len());
    for (a, b) in whole.snapshots.iter().zip(&rest.snapshots) {
        let (ta, fa) = snapshot_bits::<D>(a);
        let (tb, fb) = snapshot_bits::<D>(b);
        assert_eq!(ta, tb, "{name}: {} time differs", b.display());
        assert_eq!(fa.len(), fb.len());
        for ((na, va), (_, vb)) in fa.iter().zip(&fb) {
            assert!(va == vb, "{name}: {} field {na} differs", b.display());
        }
    }
    eprintln!(
        "{name}: {} steps, stopped after {stop}, {} snapshots identical, conserved.csv identical ({} bytes)",
        whole.steps,
        whole.snapshots.len(),
        log_whole.len()
    );
}

const SOD: &str = include_str!("../../../examples/sod_1d.toml");

/// With rows of several steps, a restart loses none: the checkpoint closes the row it falls in.
#[test]
fn timings_rows_keep_every_step_across_a_restart() {
    let dir = out_dir("timings-rows");
    let sets = ["output.timings_every=7"];
    let mut monitor = StopAfter { at: 40, last: 0 };
    let first = simulation::run(params(SOD, &dir, &sets), &mut monitor).unwrap();
    assert!(first.stopped_at.is_some());
    let rest = simulation::restart(&dir, &[], &mut Silent).unwrap();
    let text = std::fs::read_to_string(dir.join("timings.csv")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let steps: f64 = rows.iter().map(|r| r[1]).sum();
    let updates: f64 = rows.iter().map(|r| r[3]).sum();
    assert_eq!(steps, rest.steps as f64, "{text}");
    assert_eq!(updates, 450.0 * rest.steps as f64);
    // Step numbers only grow: nothing is counted twice.
    assert!(rows.windows(2).all(|w| w[1][0] >= w[0][0]), "{text}");
    assert!(
        rows.iter().any(|r| r[0] == 40.0 && r[1] == 5.0),
        "the part-row at the stop: {text}"
    );
}

#[test]
fn sod_global_timestep_gradh() {
    assert_restart_is_exact::<1>("sod", SOD, &["simulation.t_end=0.1"], 37);
}

/// Meshless finite mass: its gradient fields and energy kick carry across the restart.
#[test]
fn sod_meshless_finite_mass() {
    assert_restart_is_exact::<1>(
        "sod-mfm",
        SOD,
        &["simulation.t_end=0.1", "hydro.scheme=\"mfm\""],
        37,
    );
}

/// Meshless finite volume: the particle masses and the mass rates carry across as well.
#[test]
fn sod_meshless_finite_volume() {
    assert_restart_is_exact::<1>(
        "sod-mfv",
        SOD,
        &["simulation.t_end=0.1", "hydro.scheme=\"mfv\""],
        37,
    );
}

#[test]
fn sod_cullen_dehnen_switch() {
    assert_restart_is_exact::<1>(
        "sod-cd",
        SOD,
        &[
            "simulation.t_end=0.1",
            "viscosity.switch=\"cullen_dehnen\"",
            "viscosity.alpha_min=0.0",
        ],
        41,
    );
}

#[test]
fn sod_rk2_and_tree_kept_between_rebuilds() {
    // rebuild_every = 3 and a stop at a step that is not a rebuild: the restart must use the
    // tree the interrupted run was using, not a fresh one.
    assert_restart_is_exact::<1>(
        "sod-rk2",
        SOD,
        &[
            "simulation.t_end=0.1",
            "time.integrator=\"rk2\"",
            "tree.rebuild_every=3",
        ],
        29,
    );
}

const SEDOV_2D: &str = r#"
[simulation]
dimensions = 2
t_end = 0.02
[output]
snapshot_dt = 0.01
[eos]
gamma = 1.6666666666666667
[time]
block_levels = 8
limiter = true
[boundary]
box_min = [-0.5, -0.5]
box_max = [0.5, 0.5]
x = "periodic"
y = "periodic"
[ics]
kind = "sedov"
energy = 1.0
density = 1.0
resolution = 32
"#;

#[test]
fn sedov_2d_block_timesteps_with_limiter() {
    // Stopped mid-cycle: some particles are half-way through their steps.
    assert_restart_is_exact::<2>("sedov-block", SEDOV_2D, &[], 23);
}

/// Meshless schemes on block timesteps, stopped mid-cycle: the pair clocks and the half-step
/// masses carry across.
#[test]
fn sedov_2d_block_timesteps_meshless() {
    assert_restart_is_exact::<2>("sedov-block-mfm", SEDOV_2D, &["hydro.scheme=\"mfm\""], 23);
    assert_restart_is_exact::<2>("sedov-block-mfv", SEDOV_2D, &["hydro.scheme=\"mfv\""], 23);
}

const PLUMMER: &str = include_str!("../../../examples/plummer.toml");

#[test]
fn plummer_self_gravity() {
    assert_restart_is_exact::<3>(
        "plummer",
        PLUMMER,
        &[
            "ics.particles=500",
            "simulation.t_end=0.5",
            "output.snapshot_dt=0.25",
        ],
        7,
    );
}

/// A damaged newest checkpoint is detected by its checksum and the one before it is used; the
/// run still ends identical to the uninterrupted one.
#[test]
fn damaged_checkpoint_falls_back_to_the_previous_one() {
    let sets = ["simulation.t_end=0.1", "output.checkpoint_dt=0.02"];
    let whole_dir = out_dir("fallback-whole");
    let cut_dir = out_dir("fallback-cut");
    let whole = simulation::run(params(SOD, &whole_dir, &sets), &mut Silent).unwrap();
    let mut monitor = StopAfter { at: 150, last: 0 };
    let first = simulation::run(params(SOD, &cut_dir, &sets), &mut monitor).unwrap();
    let newest = first.stopped_at.unwrap();
    eprintln!("stopped at t = {} of {} steps", first.time, whole.steps);
    let mut names: Vec<String> = std::fs::read_dir(&cut_dir)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".ckpt"))
        .collect();
    names.sort();
    assert_eq!(
        names.len(),
        2,
        "the two newest checkpoints are kept: {names:?}"
    );
    // Truncate the newest, as a kill during a copy would.
    let bytes = std::fs::read(&newest).unwrap();
    std::fs::write(&newest, &bytes[..bytes.len() / 2]).unwrap();
    struct Log(Vec<String>);
    impl Monitor for Log {
        fn log(&mut self, m: &str) {
            self.0.push(m.to_string());
        }
        fn step(&mut self, _: &simulation::StepReport) {}
    }
    let mut log = Log(Vec::new());
    let rest = simulation::restart(&cut_dir, &[], &mut log).unwrap();
    assert!(
        log.0.iter().any(|m| m.contains("checksum")),
        "the damaged checkpoint is reported: {:?}",
        log.0
    );
    assert_eq!(rest.steps, whole.steps);
    assert!(
        std::fs::read(whole_dir.join("conserved.csv")).unwrap()
            == std::fs::read(cut_dir.join("conserved.csv")).unwrap()
    );
    let (ta, fa) = snapshot_bits::<1>(whole.snapshots.last().unwrap());
    let (tb, fb) = snapshot_bits::<1>(rest.snapshots.last().unwrap());
    assert_eq!(ta, tb);
    assert!(fa == fb);
}

/// Every dataset of a grid snapshot and its time, as bits.
fn grid_snapshot_bits(path: &Path) -> (u64, Vec<(String, Vec<u64>)>) {
    use hdf5_metno as hdf5;
    let file = hdf5::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let time: f64 = file
        .group("Header")
        .and_then(|h| h.attr("Time"))
        .and_then(|a| a.read_scalar())
        .unwrap();
    let grid = file.group("Grid").unwrap();
    let mut names = grid.member_names().unwrap();
    names.sort();
    let fields = names
        .into_iter()
        .map(|n| {
            let v: Vec<f64> = grid.dataset(&n).unwrap().read_raw().unwrap();
            (n, v.iter().map(|x| x.to_bits()).collect())
        })
        .collect();
    (time.to_bits(), fields)
}

/// A grid run (`examples/sod_1d.toml` on 400 cells) stopped after step `stop` and restarted
/// writes every snapshot identical bit for bit to the uninterrupted run's. Returns the step
/// counts.
fn assert_grid_restart_is_exact(name: &str, stop: u64) -> u64 {
    let sets = ["grid.cells=[400]"];
    let whole_dir = out_dir(&format!("{name}-whole"));
    let cut_dir = out_dir(&format!("{name}-cut"));
    let whole = simulation::run(params(SOD, &whole_dir, &sets), &mut Silent).unwrap();
    let mut monitor = StopAfter { at: stop, last: 0 };
    let first = simulation::run(params(SOD, &cut_dir, &sets), &mut monitor).unwrap();
    assert_eq!(first.steps, stop);
    assert!(first.stopped_at.expect("stopped on request").is_file());
    let rest = simulation::restart(&cut_dir, &[], &mut Silent).unwrap();
    assert!(rest.stopped_at.is_none());
    assert_eq!(rest.steps, whole.steps, "{name}: step counts differ");
    assert_eq!(whole.snapshots.len(), 5);
    assert_eq!(rest.snapshots, {
        let names: Vec<_> = whole.snapshots.iter().map(|p| p.file_name()).collect();
        names
            .into_iter()
            .map(|n| cut_dir.join(n.unwrap()))
            .collect::<Vec<_>>()
    });
    for (a, b) in whole.snapshots.iter().zip(&rest.snapshots) {
        assert!(
            grid_snapshot_bits(a) == grid_snapshot_bits(b),
            "{name}: {} differs",
            b.display()
        );
    }
    assert_eq!(whole.initial.mass.to_bits(), rest.initial.mass.to_bits());
    assert_eq!(whole.last.mass.to_bits(), rest.last.mass.to_bits());
    eprintln!(
        "{name}: {} steps, stopped after {stop}, 5 snapshots identical",
        whole.steps
    );
    whole.steps
}

/// Grid runs continue bit for bit: stopped between two snapshots, and stopped on the very
/// step that lands on an output time (whose snapshot the first run writes before its
/// checkpoint, and the restart must not write again or skip).
#[test]
fn grid_runs_restart_exactly() {
    assert_grid_restart_is_exact("grid-mid", 100);
    // The step that lands on t = 0.05, found from an uninterrupted run.
    struct Landing(Option<u64>);
    impl Monitor for Landing {
        fn log(&mut self, _: &str) {}
        fn step(&mut self, r: &simulation::StepReport) {
            if self.0.is_none() && (r.time - 0.05).abs() < 1e-15 {
                self.0 = Some(r.step);
            }
        }
    }
    let dir = out_dir("grid-landing");
    let mut landing = Landing(None);
    simulation::run(params(SOD, &dir, &["grid.cells=[400]"]), &mut landing).unwrap();
    let on_output = landing.0.expect("a step lands on t = 0.05");
    assert_grid_restart_is_exact("grid-on-output", on_output);
}
