//! `mithril run EXAMPLE --set simulation.t_end=0` writes exactly one snapshot, the t = 0 state,
//! with the gravitational `Acceleration` and `Potential` datasets filled in; checked with h5py
//! for the self-gravitating gas example (Evrard, `PartType0`) and the collisionless one
//! (Plummer, `PartType1`, without the gas fields), and its `Code` group: the build and the
//! command line of the binary that wrote it.
//!
//! Python is `.venv` at the workspace root (made by `scripts/setup`), or `MITHRIL_PYTHON`.

use std::path::{Path, PathBuf};
use std::process::Command;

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
        "no Python environment at {}: run scripts/setup first (it installs numpy and h5py into \
         .venv), or set MITHRIL_PYTHON to an interpreter that has them",
        venv.display()
    );
    venv
}

/// Reads the snapshot and the first `conserved.csv` row; prints one line of numbers and exits
/// non-zero if a check fails. Arguments: output folder, requested particle count (lattice ICs
/// hold the nearest whole number of lattice shells, within 3%), expected W or "none", tolerance
/// on W, GADGET particle type (0 gas, 1 bodies).
const CHECK: &str = r#"
import sys, csv
import numpy as np, h5py
out, n_requested = sys.argv[1], int(sys.argv[2])
w_expect = None if sys.argv[3] == "none" else float(sys.argv[3])
w_tol = float(sys.argv[4])
ptype = int(sys.argv[5])
f = h5py.File(out + "/snapshot_0000.hdf5", "r")
assert f["Header"].attrs["Time"] == 0.0, f["Header"].attrs["Time"]
assert [k for k in f if k.startswith("PartType")] == [f"PartType{ptype}"], list(f)
g = f[f"PartType{ptype}"]
if ptype == 1:
    assert not {"Density", "InternalEnergy", "SmoothingLength"} & set(g), list(g)
x, m = g["Coordinates"][:], g["Masses"][:]
n = len(m)
assert abs(n / n_requested - 1) < 0.03, (n, n_requested)
assert f["Header"].attrs["NumPart_ThisFile"][ptype] == n
a, phi = g["Acceleration"][:], g["Potential"][:]
v = g["Velocities"][:]
assert x.shape == (n, 3) and a.shape == (n, 3) and phi.shape == (n,), (x.shape, a.shape, phi.shape)
assert np.isfinite(a).all() and np.isfinite(phi).all()
assert (phi < 0).all(), "a potential is not negative"
com = (m[:, None] * x).sum(0) / m.sum()
d = x - com
r = np.linalg.norm(d, axis=1)
inward = ((a * d).sum(1) / r < 0).mean()
w = 0.5 * (m * phi).sum()
k = 0.5 * (m * (v * v).sum(1)).sum()
row = next(csv.DictReader(open(out + "/conserved.csv")))
w_log = float(row["potential"])
print(f"t0_snapshot: N = {n}, inward acceleration fraction {inward:.4f}, W = {w:.5f} "
      f"(conserved.csv {w_log:.5f}), 2K/|W| = {2 * k / abs(w):.4f}, |a| mean {np.linalg.norm(a, axis=1).mean():.4f}")
assert inward > 0.99, f"only {inward:.4f} of the accelerations point inwards"
assert abs(w / w_log - 1) < 1e-12, (w, w_log)
if w_expect is not None:
    assert abs(w / w_expect - 1) < w_tol, f"W = {w} against {w_expect}"
else:
    assert abs(2 * k / abs(w) - 1) < 0.1, f"virial ratio {2 * k / abs(w)}"
# Provenance: the binary records its build and the command that ran it.
code = {k: (v.decode() if isinstance(v, bytes) else str(v)) for k, v in f["Code"].attrs.items()}
import re, datetime
assert code["Name"] == "Mithril", code
assert re.fullmatch(r"[0-9a-f]{40}(\+modified)?|unknown", code["GitHash"]), code["GitHash"]
assert code["BuildProfile"] in ("release", "debug"), code
assert code["Compiler"].startswith("rustc "), code
assert "sse2" in code["TargetFeatures"].split(",") or "neon" in code["TargetFeatures"], code
assert code["CommandLine"].split()[1] == "run" and out in code["CommandLine"], code
when = datetime.datetime.strptime(code["Date"], "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=datetime.timezone.utc)
age = (datetime.datetime.now(datetime.timezone.utc) - when).total_seconds()
assert 0 <= age < 600, (code["Date"], age)
assert code["Host"], code
print("t0_snapshot: OK")
"#;

/// Runs `examples/{example}.toml` with t_end = 0 at `particles` and checks the single snapshot.
fn check(example: &str, particles: usize, w_expect: Option<f64>, w_tol: f64, ptype: u8) {
    let out = std::env::temp_dir().join(format!("mithril-t0-{example}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let params = workspace_root().join(format!("examples/{example}.toml"));
    let status = Command::new(env!("CARGO_BIN_EXE_mithril"))
        .arg("run")
        .arg(&params)
        .args(["--set", "simulation.t_end=0"])
        .args(["--set", &format!("ics.particles={particles}")])
        .args(["--set", &format!("output.dir=\"{}\"", out.display())])
        .args(["--quiet", "--threads", "1"])
        .status()
        .expect("cannot start the mithril binary");
    assert!(status.success(), "mithril run {} failed", params.display());
    let mut snapshots: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("snapshot_"))
        .collect();
    snapshots.sort();
    assert_eq!(
        snapshots,
        ["snapshot_0000.hdf5"],
        "t_end = 0 writes one snapshot"
    );
    let w = w_expect.map_or("none".to_string(), |w| w.to_string());
    let python = python();
    let result = Command::new(&python)
        .args(["-c", CHECK])
        .arg(&out)
        .arg(particles.to_string())
        .arg(&w)
        .arg(w_tol.to_string())
        .arg(ptype.to_string())
        .output()
        .unwrap_or_else(|e| panic!("cannot run {}: {e}", python.display()));
    let stdout = String::from_utf8_lossy(&result.stdout);
    let stderr = String::from_utf8_lossy(&result.stderr);
    println!("{stdout}");
    assert!(
        result.status.success() && stdout.contains("t0_snapshot: OK"),
        "snapshot check failed:\n{stdout}\n{stderr}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// Evrard sphere, N ~ 2000: the kernel-softened W within 2% of the unsoftened -2/3 G M^2 / R
/// (measured -0.661 at this N: softening and the discrete cusp make it 0.8% less bound).
#[test]
fn evrard_t0_snapshot_has_gravity() {
    check("evrard", 2000, Some(-2.0 / 3.0), 0.02, 0);
}

/// Plummer sphere of bodies, N = 2000: W consistent with conserved.csv and the sampled
/// velocities virialised, 2K/|W| within 10% of 1 (sampling noise ~ N^-1/2 ~ 2%).
#[test]
fn plummer_t0_snapshot_has_gravity() {
    check("plummer", 2000, None, 0.0, 1);
}
