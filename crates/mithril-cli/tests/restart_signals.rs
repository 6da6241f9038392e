//! The `mithril` binary under a batch scheduler: SIGTERM makes it finish its step, write a
//! checkpoint and say how to continue; SIGKILL at random moments loses at most what came after
//! the last checkpoint; and `mithril run --restart DIR` ends identical, bit for bit, to a run
//! that was never interrupted.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use mithril::io::snapshot::field_bits;

const EXAMPLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/sod_1d.toml");
/// Checkpoint spacing in simulated time (t_end = 0.2).
const CHECKPOINT_DT: f64 = 0.02;

fn out_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mithril-cli-restart-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A Sod tube big enough to take a few seconds (2000 + 250 particles, about 4000 steps).
fn start(dir: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_mithril"))
        .args(["run", EXAMPLE, "--threads", "2"])
        .args(["--set", &format!("output.dir={}", dir.display())])
        .args(["--set", "ics.particles_left=2000"])
        .args(["--set", &format!("output.checkpoint_dt={CHECKPOINT_DT}")])
        .stderr(Stdio::piped())
        .spawn()
        .expect("mithril starts")
}

fn restart(dir: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_mithril"))
        .args(["run", "--threads", "2", "--restart"])
        .arg(dir)
        .stderr(Stdio::piped())
        .spawn()
        .expect("mithril starts")
}

fn signal(child: &Child, name: &str) {
    let ok = Command::new("kill")
        .args([format!("-{name}"), child.id().to_string()])
        .status()
        .expect("kill runs")
        .success();
    assert!(ok, "kill -{name} failed");
}

fn finish(child: Child) -> (Option<i32>, String) {
    let out = child.wait_with_output().expect("mithril ends");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Time of the last row of `conserved.csv`, after checking every row is whole.
fn last_logged_time(dir: &Path) -> f64 {
    let text = std::fs::read_to_string(dir.join("conserved.csv")).unwrap_or_default();
    let mut last = 0.0;
    for (k, line) in text.lines().enumerate().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(
            fields.len(),
            13,
            "row {k} of conserved.csv is torn: {line:?}"
        );
        assert!(
            fields.iter().all(|f| f.parse::<f64>().is_ok()),
            "row {k}: {line:?}"
        );
        last = fields[0].parse().unwrap();
    }
    assert!(
        text.is_empty() || text.ends_with('\n'),
        "conserved.csv ends mid-row"
    );
    last
}

/// The `t = ...` of the "resuming from ... at t = T, step N" line.
fn resumed_time(stderr: &str) -> f64 {
    let line = stderr
        .lines()
        .find(|l| l.contains("resuming from"))
        .unwrap_or_else(|| panic!("no resume message in: {stderr}"));
    let t = line
        .split("at t = ")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap();
    t.parse().unwrap()
}

fn assert_same_run(whole: &Path, cut: &Path) {
    let a = std::fs::read(whole.join("conserved.csv")).unwrap();
    let b = std::fs::read(cut.join("conserved.csv")).unwrap();
    assert!(
        a == b,
        "conserved.csv differs ({} vs {} bytes)",
        a.len(),
        b.len()
    );
    for k in 0.. {
        let name = format!("snapshot_{k:04}.hdf5");
        let (pa, pb) = (whole.join(&name), cut.join(&name));
        if !pa.exists() {
            assert!(!pb.exists(), "{name} only in the restarted run");
            assert!(k > 1, "too few snapshots");
            break;
        }
        let (ta, fa) = field_bits::<1>(&pa).unwrap();
        let (tb, fb) = field_bits::<1>(&pb).unwrap();
        assert_eq!(ta, tb, "{name}: time differs");
        assert!(fa == fb, "{name}: fields differ");
    }
}

fn reference(name: &str) -> PathBuf {
    let dir = out_dir(name);
    let (code, err) = finish(start(&dir));
    assert_eq!(code, Some(0), "{err}");
    dir
}

#[test]
fn sigterm_checkpoints_and_restart_is_exact() {
    let whole = reference("term-whole");
    let cut = out_dir("term-cut");
    let child = start(&cut);
    std::thread::sleep(Duration::from_millis(1500));
    signal(&child, "TERM");
    let (code, err) = finish(child);
    assert_eq!(code, Some(3), "exit status after SIGTERM: {err}");
    assert!(
        err.contains("continue with: mithril run --restart"),
        "no restart hint: {err}"
    );
    let (code, err) = finish(restart(&cut));
    assert_eq!(code, Some(0), "{err}");
    assert_same_run(&whole, &cut);
}

#[test]
fn sigkill_at_random_moments_loses_at_most_one_checkpoint_interval() {
    let whole = reference("kill-whole");
    let cut = out_dir("kill-cut");
    // Kill moments from the clock's nanoseconds: different on every run.
    let mut seed = Instant::now().elapsed().as_nanos() as u64
        ^ std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    let mut child = start(&cut);
    // What conserved.csv held when the run now going was started from a checkpoint.
    let mut logged_at_restart: Option<f64> = None;
    let check_resume = |logged: Option<f64>, err: &str, what: &str| {
        if let Some(logged) = logged {
            let resumed = resumed_time(err);
            assert!(
                resumed >= logged - CHECKPOINT_DT * (1.0 + 1e-9),
                "{what}: resumed at t = {resumed}, but the log had reached {logged}"
            );
        }
    };
    for kill in 0..3 {
        let wait = 300 + next() % 1200;
        std::thread::sleep(Duration::from_millis(wait));
        signal(&child, "KILL");
        let (code, err) = finish(child);
        check_resume(logged_at_restart, &err, &format!("run {kill}"));
        let logged = last_logged_time(&cut);
        eprintln!("kill {kill} after {wait} ms: conserved.csv reached t = {logged}");
        if code == Some(0) {
            // It finished before the kill; the restart below has nothing left to do but
            // must still leave the same files.
            eprintln!("run {kill} finished before its kill");
        }
        let has_checkpoint = std::fs::read_dir(&cut)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .any(|e| e.path().extension().is_some_and(|x| x == "ckpt"))
            })
            .unwrap_or(false);
        if has_checkpoint {
            logged_at_restart = Some(logged);
            child = restart(&cut);
        } else {
            // Killed while setting up, before the checkpoint at the start: nothing to lose,
            // the job starts again.
            eprintln!("kill {kill} came before the first checkpoint: starting again");
            assert_eq!(logged, 0.0, "steps were logged but no checkpoint written");
            logged_at_restart = None;
            child = start(&cut);
        }
    }
    let (code, err) = finish(child);
    assert_eq!(code, Some(0), "{err}");
    check_resume(logged_at_restart, &err, "last run");
    assert_same_run(&whole, &cut);
}
