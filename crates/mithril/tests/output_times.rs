//! Snapshot times: regular snapshots at k * snapshot_dt land on the intended times (a running
//! sum of 0.1 reaches 0.7999999999999999, not 0.8), a snapshot due within round-off of t_end is
//! the final one (no sliver step, no duplicate file), and t_end = 0 writes the t = 0 state once.

use crate::common;

use mithril::io::snapshot::read_snapshot;

const TUBE: &str = r#"
[simulation]
dimensions = 1
t_end = 0.8
[output]
snapshot_dt = 0.1
[eos]
gamma = 1.4
[boundary]
box_min = [-0.5]
box_max = [0.5]
x = "mirror"
[ics]
kind = "shock_tube"
particles_left = 100
left = { density = 1.0, pressure = 1.0 }
right = { density = 0.125, pressure = 0.1 }
"#;

fn times(snapshots: &[std::path::PathBuf]) -> Vec<f64> {
    snapshots
        .iter()
        .map(|p| read_snapshot::<1>(p).expect("snapshot reads").1.time)
        .collect()
}

#[test]
fn snapshots_land_on_multiples_of_the_interval() {
    let (sim, summary) = common::run::<1>("output_times", TUBE, &[]);
    let t = times(&summary.snapshots);
    println!("{} steps; snapshot times {t:?}", sim.step);
    assert_eq!(t.len(), 9, "t = 0, 0.1, ..., 0.8");
    for (k, tk) in t.iter().enumerate() {
        assert_eq!(*tk, k as f64 * 0.1, "snapshot {k}");
    }
    assert_eq!(summary.time, 0.8);
    // No sliver step before the end: every step but the ones shortened to land on an output
    // time is a full timestep, and none is below a millionth of the interval.
    let csv = std::fs::read_to_string(common::out_dir_path("output_times").join("conserved.csv"))
        .expect("conserved.csv");
    let smallest = csv
        .lines()
        .skip(2)
        .map(|l| l.split(',').nth(2).unwrap().parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(smallest > 1e-7, "a step of {smallest:e}");
}

#[test]
fn t_end_zero_writes_one_snapshot() {
    let (sim, summary) = common::run::<1>("output_t0", TUBE, &["simulation.t_end=0"]);
    assert_eq!(sim.step, 0);
    assert_eq!(times(&summary.snapshots), vec![0.0]);
}
