//! Snapshots must read unchanged with h5py and yt: writes snapshots with known values and runs
//! `scripts/check_snapshot.py` on them with the repository's Python environment.
//!
//! The environment is `.venv` at the workspace root, made by `scripts/setup` (CI runs it first);
//! `MITHRIL_PYTHON` names another interpreter that has numpy, h5py and yt.

use std::path::{Path, PathBuf};
use std::process::Command;

use mithril::io::snapshot::{SnapshotMeta, read_snapshot, snapshot_path, write_snapshot};
use mithril::math::Vector;
use mithril::particles::Particles;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Held by every test of this file: they run one at a time, so that no Python child is forked
/// while another test has an HDF5 file open (the child would inherit its descriptor and lock).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// The interpreter, as a command. HDF5's file locks are off for it: the tests run in parallel
/// threads, and a Python child forked by one inherits the descriptor (and the lock) of a file
/// another thread is still writing, which makes a later open of that file fail with EAGAIN.
fn python_command() -> Command {
    let mut cmd = Command::new(python());
    cmd.env("HDF5_USE_FILE_LOCKING", "FALSE");
    cmd
}

fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("MITHRIL_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = workspace_root().join(".venv/bin/python");
    assert!(
        venv.exists(),
        "no Python environment at {}: run scripts/setup first (it installs numpy, h5py and yt \
         into .venv), or set MITHRIL_PYTHON to an interpreter that has them",
        venv.display()
    );
    venv
}

/// A fresh directory under the system temp dir, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("mithril-pysnap-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Fills the derived fields with smooth, known, positive values (an ideal gas with gamma 5/3).
fn set_known_fields<const D: usize>(p: &mut Particles<D>) {
    for i in 0..p.len() {
        let x = p.pos[i][0];
        p.rho[i] = 1.0 + 0.5 * x;
        p.pressure[i] = (2.0 / 3.0) * p.rho[i] * p.u[i];
        p.sound_speed[i] = (5.0 / 3.0 * p.pressure[i] / p.rho[i]).sqrt();
        p.acc[i] = Vector::splat(-x);
        p.du_dt[i] = 0.01 * x;
        p.div_v[i] = -0.1;
        p.visc.alpha[i] = 1.0;
        p.gravity.potential[i] = -1.0 / (1.0 + x * x);
    }
}

/// Runs `scripts/<script>` with `args`; panics with its output unless it succeeds, and returns
/// its standard output.
fn run_script(script: &str, args: &[&str]) -> String {
    let script = workspace_root().join("scripts").join(script);
    let python = python();
    let out = python_command()
        .arg(&script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e} (run scripts/setup)", python.display()));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{} {} failed ({}):\nstdout:\n{stdout}\nstderr:\n{stderr}",
        python.display(),
        script.display(),
        out.status
    );
    stdout
}

fn run_check(path: &Path, count: usize, dims: usize) {
    let (count, dims) = (count.to_string(), dims.to_string());
    let path = path.to_str().unwrap();
    let stdout = run_script(
        "check_snapshot.py",
        &[path, "--count", &count, "--dims", &dims],
    );
    assert!(
        stdout.contains("check_snapshot: OK"),
        "unexpected output:\n{stdout}"
    );
    println!("{stdout}");
}

#[test]
fn snapshot_3d_reads_with_h5py_and_yt() {
    let _serial = serial();
    // A 10^3 lattice in a box that does not start at the origin.
    let n_side = 10;
    let mut p = Particles::<3>::with_capacity(n_side * n_side * n_side);
    let dx = 1.0 / n_side as f64;
    let mut id = 1;
    for i in 0..n_side {
        for j in 0..n_side {
            for k in 0..n_side {
                let pos = Vector([
                    -0.5 + (i as f64 + 0.5) * dx,
                    -0.5 + (j as f64 + 0.5) * dx,
                    -0.5 + (k as f64 + 0.5) * dx,
                ]);
                let vel = Vector([0.1 * pos[1], -0.1 * pos[0], 0.0]);
                p.push(id, 1.0e-3, pos, vel, 1.5 + pos[2], 1.2 * dx);
                id += 1;
            }
        }
    }
    set_known_fields(&mut p);
    let meta = SnapshotMeta {
        kind: mithril::particles::ParticleKind::Gas,
        time: 0.25,
        step: 17,
        dimension: 3,
        box_min: [-0.5; 3],
        box_max: [0.5; 3],
        periodic: [true; 3],
        parameters:
            "[simulation]\ndimensions = 3\nt_end = 1.0\n[hydro]\neta = 1.2\nkernel = \"m4\"\n"
                .parse()
                .unwrap(),
        ..SnapshotMeta::default()
    };
    let dir = TempDir::new("3d");
    let path = snapshot_path(&dir.0, 0);
    write_snapshot(&path, &p, &meta).unwrap();
    let (back, _) = read_snapshot::<3>(&path).unwrap();
    assert_eq!(back.len(), p.len());
    run_check(&path, p.len(), 3);
}

#[test]
fn snapshot_1d_reads_with_h5py_and_yt() {
    let _serial = serial();
    // A 1D tube on [-0.5, 0.5]: y and z are padded with zeros and the box has zero extent there.
    let n = 400;
    let mut p = Particles::<1>::with_capacity(n);
    for i in 0..n {
        let x = -0.5 + (i as f64 + 0.5) / n as f64;
        p.push(
            i as u64,
            1.0 / n as f64,
            Vector([x]),
            Vector([0.0]),
            2.5,
            2.0 / n as f64,
        );
    }
    set_known_fields(&mut p);
    let meta = SnapshotMeta {
        kind: mithril::particles::ParticleKind::Gas,
        time: 0.0,
        step: 0,
        dimension: 1,
        box_min: [-0.5, 0.0, 0.0],
        box_max: [0.5, 0.0, 0.0],
        periodic: [false; 3],
        parameters: "[simulation]\ndimensions = 1\n[boundary]\nbox_min = [-0.5]\nbox_max = [0.5]\n"
            .parse()
            .unwrap(),
        ..SnapshotMeta::default()
    };
    let dir = TempDir::new("1d");
    let path = snapshot_path(&dir.0, 3);
    write_snapshot(&path, &p, &meta).unwrap();
    run_check(&path, n, 1);
}

/// Runs a script of `scripts/` and parses the JSON line it prints last.
fn script_json(script: &str, args: &[&str]) -> serde_json::Value {
    let stdout = run_script(script, args);
    let line = stdout.lines().last().unwrap_or_default();
    serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

/// A uniform periodic lattice (24^3, rho = 1 M_sun/pc^3, a box centred on the origin, in the
/// star-formation units) through a real run to t = 0, then rendered by yt as a user would:
/// `yt.load(snapshot)` with no arguments must pick Mithril's frontend and give a column density
/// rho L within 1% rms (yt reads `SmoothingLength` as the kernel's support radius: with h there
/// the projection had 17.7% rms noise), a slice without empty pixels, and lengths and densities
/// in cgs that match the run's units. yt's plain GADGET frontend must render it flat too. And
/// pynbody must report the time in the run's units, not a cosmological age.
#[test]
fn yt_and_pynbody_read_units_box_and_smoothing_lengths() {
    let _serial = serial();
    use mithril::parameters::Parameters;
    use mithril::units::{KM_S_CM_S, M_SUN_G, PC_CM};
    let dir = TempDir::new("yt-lattice");
    let text = format!(
        "[simulation]\ndimensions = 3\nt_end = 0.0\n[units]\nsystem = \"star_formation\"\n\
         [output]\ndir = {}\n[boundary]\nbox_min = [-0.5, -0.5, -0.5]\n\
         box_max = [0.5, 0.5, 0.5]\nx = \"periodic\"\ny = \"periodic\"\nz = \"periodic\"\n\
         [ics]\nkind = \"lattice\"\nresolution = 24\ndensity = 1.0\n",
        toml::Value::String(dir.0.join("run").display().to_string())
    );
    let params = Parameters::from_toml_str(&text, "lattice.toml", &[]).unwrap();
    let summary = mithril::simulation::run(params, &mut mithril::simulation::Silent).unwrap();
    let snap = summary.snapshots[0].clone();
    let (parts, mut meta) = read_snapshot::<3>(&snap).unwrap();
    let mean_rho = parts.rho.iter().sum::<f64>() / parts.len() as f64;
    let rho_cgs = mean_rho * M_SUN_G / PC_CM.powi(3);

    let yt = script_json(
        "yt_render_check.py",
        &[snap.to_str().unwrap(), "--density", "1.0"],
    );
    println!("yt: {yt}");
    assert_eq!(yt["frontend"], "MithrilDataset");
    assert!(yt["projection_rms"].as_f64().unwrap() < 0.01, "{yt}");
    assert_eq!(yt["slice_empty"], 0, "{yt}");
    assert_eq!(yt["density_units"], "g/cm**3");
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(yt["length_units_cm"].as_f64().unwrap(), PC_CM) < 1e-12,
        "{yt}"
    );
    assert!(
        rel(yt["box_width_cm"][0].as_f64().unwrap(), PC_CM) < 1e-12,
        "{yt}"
    );
    assert!(
        rel(yt["mean_density_cgs"].as_f64().unwrap(), rho_cgs) < 1e-9,
        "{yt}"
    );

    let plain = script_json(
        "yt_render_check.py",
        &[
            snap.to_str().unwrap(),
            "--density",
            "1.0",
            "--hint",
            "GadgetHDF5",
        ],
    );
    println!("yt gadget frontend: {plain}");
    assert_eq!(plain["frontend"], "GadgetHDF5Dataset");
    assert!(plain["projection_rms"].as_f64().unwrap() < 0.01, "{plain}");
    assert_eq!(plain["slice_empty"], 0, "{plain}");

    // The same state at t = 0.1 (code units): 0.1 pc / (km/s) = 3.09e12 s.
    meta.time = 0.1;
    let later = dir.0.join("later.hdf5");
    write_snapshot(&later, &parts, &meta).unwrap();
    let pb = script_json("pynbody_check.py", &[later.to_str().unwrap()]);
    println!("pynbody: {pb}");
    let t_expected = 0.1 * PC_CM / KM_S_CM_S;
    assert!(
        rel(pb["time_s"].as_f64().unwrap(), t_expected) < 1e-4,
        "{pb}"
    );
    assert_eq!(pb["n_gas"], parts.len());
    assert!(
        rel(pb["mean_rho_cgs"].as_f64().unwrap(), rho_cgs) < 1e-9,
        "{pb}"
    );
    let yt_later = script_json(
        "yt_render_check.py",
        &[later.to_str().unwrap(), "--density", "1.0"],
    );
    assert!(
        rel(yt_later["time_s"].as_f64().unwrap(), t_expected) < 1e-12,
        "{yt_later}"
    );
}
