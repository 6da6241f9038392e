//! `timings.csv`: rows every `output.timings_every` steps whose phase columns add up to their
//! wall time, and whose wall times add up to the run's.

use crate::common;

use std::collections::HashMap;
use std::path::Path;

use mithril::simulation::{self, Silent};

const SOD: &str = include_str!("../../../examples/sod_1d.toml");
const PLUMMER: &str = include_str!("../../../examples/plummer.toml");

const COLUMNS: [&str; 11] = [
    "step",
    "steps",
    "time",
    "updates",
    "wall",
    "tree",
    "density",
    "force",
    "gravity",
    "io",
    "kick_drift",
];

fn run(
    name: &str,
    text: &str,
    sets: &[&str],
) -> (simulation::RunSummary, f64, Vec<HashMap<String, f64>>) {
    let (params, dir) = common::params(&format!("timings-{name}"), text, sets);
    let clock = std::time::Instant::now();
    let summary = simulation::run(params, &mut Silent).unwrap();
    let elapsed = clock.elapsed().as_secs_f64();
    (summary, elapsed, read(&dir.join("timings.csv")))
}

fn read(path: &Path) -> Vec<HashMap<String, f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header, COLUMNS);
    lines
        .map(|l| {
            let values: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            assert_eq!(values.len(), COLUMNS.len(), "{l}");
            header.iter().map(|k| k.to_string()).zip(values).collect()
        })
        .collect()
}

#[test]
fn rows_sum_the_steps_and_the_phases_sum_to_the_wall_time() {
    let every = 7;
    let (summary, elapsed, rows) = run("sod", SOD, &[&format!("output.timings_every={every}")]);
    let n = 450.0;
    let steps = summary.steps as f64;
    // The set-up row, one per 7 steps, and the end row: the steps left over and the final
    // snapshot.
    assert_eq!(rows[0]["step"], 0.0);
    assert_eq!(rows[0]["steps"], 0.0);
    assert!(
        rows[0]["density"] > 0.0,
        "the set-up row holds the first density loop"
    );
    assert_eq!(rows.len(), 1 + summary.steps as usize / every as usize + 1);
    assert_eq!(rows.iter().map(|r| r["steps"]).sum::<f64>(), steps);
    assert_eq!(rows.iter().map(|r| r["updates"]).sum::<f64>(), n * steps);
    assert_eq!(rows.last().unwrap()["time"], summary.time);
    for r in &rows[1..rows.len() - 1] {
        assert_eq!(r["steps"], every as f64);
        assert_eq!(r["step"] % every as f64, 0.0);
    }
    let mut wall = 0.0;
    for r in &rows {
        let parts: f64 = ["tree", "density", "force", "gravity", "io", "kick_drift"]
            .iter()
            .map(|k| r[*k])
            .sum();
        // Six columns of 7 significant digits against the wall time.
        assert!(
            (parts - r["wall"]).abs() <= 1e-5 * r["wall"] + 1e-9,
            "{r:?}"
        );
        assert!(r.values().all(|v| *v >= 0.0), "{r:?}");
        assert_eq!(r["gravity"], 0.0, "Sod has no gravity: {r:?}");
        wall += r["wall"];
    }
    // The rows cover the run: all but what precedes the log (ICs, output folder).
    assert!(
        wall <= elapsed && wall > 0.8 * elapsed,
        "rows {wall} s of {elapsed} s"
    );
    let hydro: f64 = rows.iter().map(|r| r["density"] + r["force"]).sum();
    assert!(hydro > 0.2 * wall, "density + force {hydro} s of {wall} s");
}

#[test]
fn self_gravity_is_timed_and_zero_writes_no_file() {
    let (_, _, rows) = run("plummer", PLUMMER, &["simulation.t_end=0.05"]);
    let gravity: f64 = rows.iter().map(|r| r["gravity"]).sum();
    let wall: f64 = rows.iter().map(|r| r["wall"]).sum();
    assert!(gravity > 0.3 * wall, "tree gravity {gravity} s of {wall} s");
    assert!(
        rows.iter()
            .all(|r| r["density"] == 0.0 && r["force"] == 0.0)
    );

    let (params, dir) = common::params("timings-off", SOD, &["output.timings_every=0"]);
    simulation::run(params, &mut Silent).unwrap();
    assert!(dir.join("conserved.csv").is_file());
    assert!(!dir.join("timings.csv").exists());
}
