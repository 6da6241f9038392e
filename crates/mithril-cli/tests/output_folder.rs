//! A fresh run never mixes its files with another run's: `mithril run` into a folder that holds
//! a finished run's snapshots is refused with the key and the three ways out; `--overwrite`
//! replaces the old run (and its stale files) and keeps foreign files; the restart of an
//! interrupted run continues in its folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sod() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/sod_1d.toml")
}

fn run(dir: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mithril"))
        .arg("run")
        .arg(sod())
        .args(["--quiet", "--set"])
        .arg(format!("output.dir={}", toml_string(dir)))
        .args([
            "--set",
            "simulation.t_end=0.02",
            "--set",
            "output.snapshot_dt=0.01",
        ])
        .args(extra)
        .output()
        .unwrap()
}

fn toml_string(p: &Path) -> String {
    format!("\"{}\"", p.display())
}

#[test]
fn a_folder_with_another_run_is_refused_unless_overwrite() {
    let dir = std::env::temp_dir().join(format!("mithril-cli-outdir-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let first = run(&dir, &[]);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    assert!(dir.join("snapshot_0002.hdf5").exists());

    let second = run(&dir, &[]);
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(
        !second.status.success(),
        "a second run into {} started",
        dir.display()
    );
    for words in ["output.dir", "another run", "--restart", "--overwrite"] {
        assert!(err.contains(words), "{err:?} lacks {words:?}");
    }
    assert!(
        dir.join("snapshot_0002.hdf5").exists(),
        "the refused run removed files"
    );

    // A foreign file stays; the old run's files and a stale temporary file go.
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    std::fs::write(dir.join("snapshot_0007.hdf5"), "an old run's").unwrap();
    std::fs::write(dir.join("snapshot_0003.tmp"), "a killed write").unwrap();
    let third = run(&dir, &["--overwrite"]);
    assert!(
        third.status.success(),
        "{}",
        String::from_utf8_lossy(&third.stderr)
    );
    assert!(dir.join("notes.txt").exists());
    assert!(!dir.join("snapshot_0007.hdf5").exists());
    assert!(!dir.join("snapshot_0003.tmp").exists());
    assert!(dir.join("snapshot_0002.hdf5").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// In a batch job (standard error a file, as here) the run prints a progress line every
/// `--log-every` seconds, with the step, t, dt, wall time, rate and ETA, and ends with the wall
/// time and the mean rate.
#[test]
fn batch_runs_log_progress_lines_and_a_final_rate() {
    let dir = std::env::temp_dir().join(format!("mithril-cli-batchlog-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_mithril"))
        .arg("run")
        .arg(sod())
        .args(["--log-every", "0.000001", "--set"])
        .arg(format!("output.dir={}", toml_string(&dir)))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("updates/s  ETA"))
        .collect();
    assert!(lines.len() > 10, "{err}");
    for words in ["step ", "t = ", "/ 2.0000e-1", "dt = ", "wall 0:00:0"] {
        assert!(lines[0].contains(words), "{:?} lacks {words:?}", lines[0]);
    }
    let last = err.lines().last().unwrap();
    assert!(
        last.contains("wall time") && last.contains("updates/s on average"),
        "{last}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_prints_the_resolved_parameters_and_the_snapshot_size() {
    let out = Command::new(env!("CARGO_BIN_EXE_mithril"))
        .arg("check")
        .arg(sod())
        .args(["--set", r#"output.precision="single""#])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    // Sod: 450 particles, t = 0 to 0.2 every 0.05; 17 datasets, Coordinates double (24 bytes),
    // ParticleIDs 8, 13 reals of 4 and 2 vectors of 12.
    let expected = "# snapshots: 17 datasets, 108 bytes per particle in single precision \
                    (Coordinates double); 450 particles: 0.049 MB per snapshot, 5 snapshots";
    assert!(text.contains(expected), "{text}");
    assert!(text.contains("precision = \"single\""), "{text}");
}
