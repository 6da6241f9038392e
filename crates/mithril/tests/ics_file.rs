//! `ics.kind = "file"` checks what it loads: each bad input is an error at load time naming the
//! particle id, the field and the value (before, NaN positions surfaced steps later as "smoothing
//! length did not converge", and duplicate ids or masses of 0 ran on); a file of collisionless
//! bodies given to an SPH run (or gas to an N-body run) is refused with the key to change.

use mithril::io::snapshot::{SnapshotMeta, write_snapshot};
use mithril::math::Vector;
use mithril::parameters::Parameters;
use mithril::particles::{ParticleKind, Particles};

/// Held by every test here: a Python child forked while another test writes an HDF5 file
/// inherits its descriptor and lock, and the next open of that file fails (EAGAIN).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// A 4^3 lattice of gas in the unit cube, ids 100.., in a file of its own.
fn lattice() -> Particles<3> {
    let mut p = Particles::<3>::with_capacity(64);
    let mut id = 100;
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                let x = Vector([i as f64, j as f64, k as f64]) * 0.25 + Vector::splat(0.125);
                p.push(id, 1.0 / 64.0, x, Vector::zero(), 1.0, 0.3);
                id += 1;
            }
        }
    }
    p
}

fn write(tag: &str, parts: &Particles<3>, kind: ParticleKind) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mithril-icsfile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{tag}.hdf5"));
    let meta = SnapshotMeta {
        dimension: 3,
        box_max: [1.0; 3],
        kind,
        ..SnapshotMeta::default()
    };
    write_snapshot(&path, parts, &meta).unwrap();
    path
}

/// The error of loading `path` as the ICs of a 3D run: SPH with mirror walls around the unit
/// cube, or (`scheme = "none"`) N-body with self-gravity in open space.
fn load_error(path: &std::path::Path, scheme: &str) -> String {
    let setup = if scheme == "none" {
        "[gravity]\nenabled = true\n"
    } else {
        "[boundary]\nbox_min = [0.0, 0.0, 0.0]\nbox_max = [1.0, 1.0, 1.0]\n\
         x = \"mirror\"\ny = \"mirror\"\nz = \"mirror\"\n"
    };
    let text = format!(
        "[simulation]\ndimensions = 3\n[hydro]\nscheme = \"{scheme}\"\n{setup}\
         [ics]\nkind = \"file\"\npath = {}\n",
        toml::Value::String(path.display().to_string())
    );
    let params = Parameters::from_toml_str(&text, "run.toml", &[]).unwrap();
    match params.initial_particles::<3>() {
        Ok(p) => panic!("{} loaded ({} particles)", path.display(), p.len()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_particles_are_named_at_load_time() {
    let _serial = serial();
    let good = write("good", &lattice(), ParticleKind::Gas);
    let text = format!(
        "[simulation]\ndimensions = 3\n[ics]\nkind = \"file\"\npath = {}\n",
        toml::Value::String(good.display().to_string())
    );
    let params = Parameters::from_toml_str(&text, "run.toml", &[]).unwrap();
    assert_eq!(params.initial_particles::<3>().unwrap().len(), 64);

    type Spoil = fn(&mut Particles<3>);
    let cases: [(&str, Spoil, &[&str]); 6] = [
        (
            "nan_pos",
            |p| p.pos[5][1] = f64::NAN,
            &["particle id 105", "Coordinates", "NaN"],
        ),
        (
            "inf_vel",
            |p| p.vel[7][0] = f64::INFINITY,
            &["particle id 107", "Velocities", "inf"],
        ),
        (
            "zero_mass",
            |p| p.mass[9] = 0.0,
            &["particle id 109", "Masses = 0"],
        ),
        (
            "negative_u",
            |p| p.u[11] = -1.0,
            &["particle id 111", "InternalEnergy = -1"],
        ),
        (
            "duplicate_id",
            |p| p.id[20] = 103,
            &["ParticleIDs 103", "entries 3 and 20"],
        ),
        (
            "outside_wall",
            |p| p.pos[30][2] = 1.5,
            &["particle id 130", "Coordinates", "boundary.z", "[0, 1]"],
        ),
    ];
    for (tag, spoil, words) in cases {
        let mut parts = lattice();
        spoil(&mut parts);
        let path = write(tag, &parts, ParticleKind::Gas);
        let err = load_error(&path, "gradh_sph");
        for w in words {
            assert!(err.contains(w), "{tag}: {err:?} lacks {w:?}");
        }
    }
}

#[test]
fn particle_kinds_must_match_the_scheme() {
    let _serial = serial();
    let bodies = write("bodies", &lattice(), ParticleKind::Body);
    let err = load_error(&bodies, "gradh_sph");
    assert!(
        err.contains("PartType1") && err.contains("hydro.scheme = \"none\""),
        "{err}"
    );
    let gas = write("gas", &lattice(), ParticleKind::Gas);
    let err = load_error(&gas, "none");
    assert!(
        err.contains("PartType0") && err.contains("hydro.scheme"),
        "{err}"
    );
}

/// `scripts/write_ic.py` (the documented example) writes a file the `file` ICs read: 2000
/// particles of the unit sphere's mass 4 pi / 3, all inside it.
#[test]
fn the_python_example_writes_a_loadable_ic_file() {
    let _serial = serial();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let python = std::env::var_os("MITHRIL_PYTHON")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| root.join(".venv/bin/python"));
    let dir = std::env::temp_dir().join(format!("mithril-icsfile-py-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sphere.hdf5");
    let out = std::process::Command::new(&python)
        .arg(root.join("scripts/write_ic.py"))
        .arg(&path)
        .args(["--particles", "2000"])
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e} (run scripts/setup)", python.display()));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = format!(
        "[simulation]\ndimensions = 3\n[ics]\nkind = \"file\"\npath = {}\n",
        toml::Value::String(path.display().to_string())
    );
    let params = Parameters::from_toml_str(&text, "run.toml", &[]).unwrap();
    let parts = params.initial_particles::<3>().unwrap();
    assert_eq!(parts.len(), 2000);
    let mass = 4.0 / 3.0 * std::f64::consts::PI;
    assert!((parts.total_mass() / mass - 1.0).abs() < 1e-12);
    assert!(parts.pos.iter().all(|x| x.norm() <= 1.0));
    assert!(parts.u.iter().all(|&u| u == 0.05));
}

/// The IC file's `Time` is the start time (snapshots at Time + k snapshot_dt), unless
/// `simulation.t_begin` says otherwise; a t_end before the start is an error.
#[test]
fn the_file_time_starts_the_run() {
    let _serial = serial();
    let dir = std::env::temp_dir().join(format!("mithril-icsfile-time-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("at_half.hdf5");
    let meta = SnapshotMeta {
        dimension: 3,
        box_max: [1.0; 3],
        periodic: [true; 3],
        time: 0.5,
        ..SnapshotMeta::default()
    };
    write_snapshot(&path, &lattice(), &meta).unwrap();
    let run = |sets: &[&str]| {
        let out = dir.join("out");
        let mut all: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        all.push(format!(
            "output.dir={}",
            toml::Value::String(out.display().to_string())
        ));
        all.push("output.overwrite=true".into());
        let text = format!(
            "[simulation]\ndimensions = 3\n[boundary]\nbox_min = [0.0, 0.0, 0.0]\n\
             box_max = [1.0, 1.0, 1.0]\nx = \"periodic\"\ny = \"periodic\"\nz = \"periodic\"\n\
             [ics]\nkind = \"file\"\npath = {}\n",
            toml::Value::String(path.display().to_string())
        );
        let params = Parameters::from_toml_str(&text, "run.toml", &all).unwrap();
        mithril::simulation::run(params, &mut mithril::simulation::Silent)
    };
    let times = |s: &mithril::simulation::RunSummary| -> Vec<f64> {
        s.snapshots
            .iter()
            .map(|p| mithril::io::snapshot::read_snapshot::<3>(p).unwrap().1.time)
            .collect()
    };
    let s = run(&["simulation.t_end=0.52", "output.snapshot_dt=0.01"]).unwrap();
    let t = times(&s);
    assert_eq!(t.len(), 3, "{t:?}");
    assert_eq!(t[0], 0.5);
    assert!((t[1] - 0.51).abs() < 1e-12 && t[2] == 0.52, "{t:?}");
    let s = run(&[
        "simulation.t_end=0.01",
        "simulation.t_begin=0.0",
        "output.snapshot_dt=0.01",
    ])
    .unwrap();
    assert_eq!(times(&s), [0.0, 0.01]);
    let err = run(&["simulation.t_end=0.2"]).unwrap_err().to_string();
    assert!(
        err.contains("simulation.t_end") && err.contains("start time 0.5"),
        "{err}"
    );
}
