//! Output control: snapshots at the times `output.times` lists, only the datasets
//! `output.fields` names, single precision and gzip compression that change no value beyond
//! the rounding to single, and a size estimate (`Parameters::snapshot_plan`, printed by
//! `mithril check`) that matches the files.

use crate::common;

use std::path::PathBuf;

use hdf5_metno as hdf5;
use mithril::io::snapshot::read_snapshot;
use mithril::parameters::Parameters;
use mithril::simulation::{self, RunSummary, Silent};

const SOD: &str = include_str!("../../../examples/sod_1d.toml");

fn params(name: &str, sets: &[&str]) -> (mithril::config::Validated<Parameters>, PathBuf) {
    common::params(name, SOD, sets)
}

fn run(name: &str, sets: &[&str]) -> (RunSummary, usize) {
    let (p, _) = params(name, sets);
    let planned = p.snapshot_plan().snapshots;
    (simulation::run(p, &mut Silent).unwrap(), planned)
}

fn header_time(path: &std::path::Path) -> f64 {
    let file = hdf5::File::open(path).unwrap();
    file.group("Header")
        .unwrap()
        .attr("Time")
        .unwrap()
        .read_scalar::<f64>()
        .unwrap()
}

#[test]
fn snapshots_fall_on_the_listed_times_and_at_the_end() {
    // Sod runs to t = 0.2; 0.3 is past the end, so it is not reached.
    let (summary, planned) = run("times", &["output.times=[0.0, 0.03, 0.125, 0.3]"]);
    let times: Vec<f64> = summary.snapshots.iter().map(|p| header_time(p)).collect();
    assert_eq!(times, [0.0, 0.03, 0.125, 0.2]);
    assert_eq!(planned, 4);
    // Without t = 0 in the list there is no initial snapshot.
    let (summary, planned) = run("times-late", &["output.times=[0.1]"]);
    let times: Vec<f64> = summary.snapshots.iter().map(|p| header_time(p)).collect();
    assert_eq!(times, [0.1, 0.2]);
    assert_eq!(planned, 2);
    // The regular interval: t = 0, every 0.05 (the example's), and t_end.
    let (summary, planned) = run("interval", &[]);
    assert_eq!(summary.snapshots.len(), planned);
}

#[test]
fn chosen_fields_in_single_precision_are_the_double_values_rounded() {
    let (full, _) = run("full", &[]);
    let (p, _) = params(
        "single",
        &[
            r#"output.fields=["Density", "SmoothingLength"]"#,
            r#"output.precision="single""#,
        ],
    );
    let plan = p.snapshot_plan();
    let single = simulation::run(p, &mut Silent).unwrap();
    let (a, b) = (
        full.snapshots.last().unwrap(),
        single.snapshots.last().unwrap(),
    );
    let file = hdf5::File::open(b).unwrap();
    let gas = file.group("PartType0").unwrap();
    let mut names = gas.member_names().unwrap();
    names.sort();
    assert_eq!(
        names,
        [
            "Coordinates",
            "Density",
            "Masses",
            "ParticleIDs",
            "SmoothingLength"
        ]
    );
    let flag: i32 = file
        .group("Header")
        .unwrap()
        .attr("Flag_DoublePrecision")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!(flag, 0);
    // The estimate is the file's particle data, byte for byte.
    let mut bytes = 0;
    for name in &names {
        let ds = gas.dataset(name).unwrap();
        bytes += ds.storage_size() as usize;
    }
    assert_eq!(plan.datasets, 5);
    assert_eq!(bytes, plan.bytes_per_particle * 450, "{plan}");
    assert_eq!(plan.bytes_per_particle, 24 + 4 + 4 + 8 + 4);

    // The reader wants every field a run needs (velocities, energies): compare the datasets.
    let read = |path: &std::path::Path, name: &str| -> Vec<f64> {
        let file = hdf5::File::open(path).unwrap();
        file.dataset(&format!("PartType0/{name}"))
            .unwrap()
            .read_raw::<f64>()
            .unwrap()
    };
    assert_eq!(
        read(a, "Coordinates"),
        read(b, "Coordinates"),
        "Coordinates stay double"
    );
    for name in ["Density", "Masses", "SmoothingLength"] {
        let (x, y) = (read(a, name), read(b, name));
        assert_eq!(x.len(), 450);
        for (i, (x, y)) in x.iter().zip(&y).enumerate() {
            assert_eq!(*y, *x as f32 as f64, "{name} of particle {i}");
        }
    }
}

#[test]
fn compression_changes_no_value_and_makes_the_file_smaller() {
    let (plain, _) = run("plain", &[]);
    let (packed, _) = run("gzip", &["output.compression=6"]);
    let (a, b) = (
        plain.snapshots.last().unwrap(),
        packed.snapshots.last().unwrap(),
    );
    let file = hdf5::File::open(b).unwrap();
    let gas = file.group("PartType0").unwrap();
    let (mut stored, mut raw) = (0, 0);
    for name in gas.member_names().unwrap() {
        let ds = gas.dataset(&name).unwrap();
        let filters = ds.filters();
        assert!(
            filters.contains(&hdf5::filters::Filter::Shuffle)
                && filters
                    .iter()
                    .any(|f| matches!(f, hdf5::filters::Filter::Deflate(6))),
            "{name}: {filters:?}"
        );
        assert!(ds.chunk().is_some(), "{name} is not chunked");
        stored += ds.storage_size();
        raw += ds.size() * ds.dtype().unwrap().size();
    }
    assert!(
        (stored as f64) < 0.8 * raw as f64,
        "gzip kept {stored} of {raw} bytes"
    );
    let (pa, _) = read_snapshot::<1>(a).unwrap();
    let (pb, _) = read_snapshot::<1>(b).unwrap();
    for (name, x, y) in [
        ("Density", &pa.rho, &pb.rho),
        ("SmoothingLength", &pa.h, &pb.h),
        ("InternalEnergy", &pa.u, &pb.u),
    ] {
        assert!(x == y, "{name} differs");
    }
    assert_eq!(pa.pos, pb.pos);
    assert_eq!(pa.vel, pb.vel);
}

#[test]
fn bad_output_settings_name_the_key() {
    let err = |set: &str| {
        let dir = std::env::temp_dir().join("mithril-output-never");
        Parameters::from_toml_str(
            SOD,
            "sod",
            &[
                set.to_string(),
                format!(
                    "output.dir={}",
                    toml::Value::String(dir.display().to_string())
                ),
            ],
        )
        .unwrap_err()
        .to_string()
    };
    for (set, words) in [
        ("output.times=[0.1, 0.05]", "strictly ascending"),
        ("output.times=[]", "at least one time"),
        (
            r#"output.fields=["Densty"]"#,
            "\"Densty\" is not a snapshot dataset",
        ),
        ("output.compression=12", "gzip level from 0 (none) to 9"),
        (r#"output.precision="half""#, "output.precision"),
    ] {
        let text = err(set);
        assert!(text.contains(words), "{set}: {text:?} lacks {words:?}");
        assert!(text.contains(set.split('=').next().unwrap()), "{text}");
    }
}
