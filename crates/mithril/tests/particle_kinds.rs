//! Particle kinds in snapshots: collisionless bodies are `PartType1` with only the fields that
//! mean something for them (no density, internal energy or smoothing length), gas is
//! `PartType0`, and a file with a type Mithril does not run is refused by name.

use hdf5_metno as hdf5;
use mithril::io::snapshot::read_snapshot;
use mithril::parameters::Parameters;
use mithril::particles::ParticleKind;
use mithril::simulation::{self, Silent};

const PLUMMER: &str = include_str!("../../../examples/plummer.toml");

fn datasets(group: &hdf5::Group) -> Vec<String> {
    let mut names = group.member_names().unwrap();
    names.sort();
    names
}

#[test]
fn bodies_are_parttype1_without_gas_fields() {
    let dir = std::env::temp_dir().join("mithril-kinds-plummer");
    let _ = std::fs::remove_dir_all(&dir);
    let sets = [
        "ics.particles=300".to_string(),
        "simulation.t_end=0.1".to_string(),
        format!(
            "output.dir={}",
            toml::Value::String(dir.display().to_string())
        ),
    ];
    let params = Parameters::from_toml_str(PLUMMER, "plummer", &sets).unwrap();
    let summary = simulation::run(params, &mut Silent).unwrap();
    let last = summary.snapshots.last().unwrap();
    let file = hdf5::File::open(last).unwrap();
    assert!(!file.link_exists("PartType0"), "bodies written as gas");
    let bodies = file.group("PartType1").unwrap();
    assert_eq!(
        datasets(&bodies),
        [
            "Acceleration",
            "Coordinates",
            "Masses",
            "ParticleIDs",
            "Potential",
            "Velocities"
        ]
    );
    let counts: Vec<u64> = file
        .group("Header")
        .unwrap()
        .attr("NumPart_ThisFile")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(counts, [0, 300, 0, 0, 0, 0]);
    // The gravity module records what the Potential dataset was computed with.
    let module = file.group("Modules/self-gravity").unwrap();
    let g: f64 = module
        .attr("GravitationalConstant")
        .unwrap()
        .read_scalar()
        .unwrap();
    let eps: f64 = module
        .attr("SofteningLength")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert_eq!((g, eps), (1.0, 0.02));

    let (parts, meta) = read_snapshot::<3>(last).unwrap();
    assert_eq!(meta.kind, ParticleKind::Body);
    assert_eq!(parts.len(), 300);
    assert!(parts.gravity.potential.iter().all(|&p| p < 0.0));
}

#[test]
fn unsupported_particle_type_is_named() {
    let dir = std::env::temp_dir().join("mithril-kinds-stars");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("stars.hdf5");
    {
        let file = hdf5::File::create(&path).unwrap();
        let header = file.create_group("Header").unwrap();
        header
            .new_attr::<f64>()
            .create("Time")
            .unwrap()
            .write_scalar(&0.0)
            .unwrap();
        file.create_group("PartType0").unwrap();
        file.create_group("PartType4").unwrap();
    }
    let err = read_snapshot::<3>(&path).unwrap_err().to_string();
    assert!(
        err.contains("PartType4") && err.contains("only one particle type"),
        "{err}"
    );
}
