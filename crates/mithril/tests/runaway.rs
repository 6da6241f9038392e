//! A run that cannot reach t_end stops with an error that names the particle setting the
//! timestep and the criterion, after writing `diagnostic.hdf5`: when it runs out of
//! `simulation.max_steps`, and when the step falls below 1e-12 of the remaining time.

use mithril::error::Error;
use mithril::parameters::Parameters;
use mithril::simulation::{self, Silent};

const SOD: &str = include_str!("../../../examples/sod_1d.toml");

fn run_error(name: &str, sets: &[&str]) -> (Error, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("mithril-runaway-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut all: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    all.push(format!(
        "output.dir={}",
        toml::Value::String(dir.display().to_string())
    ));
    let params = Parameters::from_toml_str(SOD, "sod_1d.toml", &all).unwrap();
    let err = simulation::run(params, &mut Silent).unwrap_err();
    (err, dir)
}

#[test]
fn running_out_of_steps_names_the_particle_and_criterion() {
    let (err, dir) = run_error("steps", &["simulation.max_steps=20"]);
    let text = err.to_string();
    let Error::Physics { id, step, .. } = err else {
        panic!("{text}")
    };
    assert_eq!(step, 20, "{text}");
    for words in [
        "simulation.max_steps = 20",
        "set by particle id",
        "Courant",
        "diagnostic.hdf5",
    ] {
        assert!(text.contains(words), "{text:?} lacks {words:?}");
    }
    assert!(text.contains(&format!("particle id {id}")), "{text}");
    let (parts, _) =
        mithril::io::snapshot::read_snapshot::<1>(&dir.join("diagnostic.hdf5")).unwrap();
    assert!(parts.id.contains(&id));
}

#[test]
fn a_collapsed_timestep_stops_the_run() {
    // Sod's dt ~ 2e-4 against t_end = 1e9: 1e-12 of the remaining time is 1e-3.
    let (err, dir) = run_error(
        "collapse",
        &["simulation.t_end=1e9", "output.snapshot_dt=1e9"],
    );
    let text = err.to_string();
    for words in [
        "timestep collapsed",
        "below 1e-12",
        "set by particle id",
        "Courant",
    ] {
        assert!(text.contains(words), "{text:?} lacks {words:?}");
    }
    assert!(dir.join("diagnostic.hdf5").exists());
}
