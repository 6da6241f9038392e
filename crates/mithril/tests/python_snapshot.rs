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

fn run_check(path: &Path, count: usize, dims: usize) {
    let script = workspace_root().join("scripts/check_snapshot.py");
    let python = python();
    let out = Command::new(&python)
        .arg(&script)
        .arg(path)
        .args(["--count", &count.to_string(), "--dims", &dims.to_string()])
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e} (run scripts/setup)", python.display()));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "{} {} failed ({}):\nstdout:\n{stdout}\nstderr:\n{stderr}",
        python.display(),
        script.display(),
        out.status
    );
    assert!(
        stdout.contains("check_snapshot: OK"),
        "unexpected output:\n{stdout}\n{stderr}"
    );
    println!("{stdout}");
}

#[test]
fn snapshot_3d_reads_with_h5py_and_yt() {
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
    };
    let dir = TempDir::new("1d");
    let path = snapshot_path(&dir.0, 3);
    write_snapshot(&path, &p, &meta).unwrap();
    run_check(&path, n, 1);
}
