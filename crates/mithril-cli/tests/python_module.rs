//! The `mithril` Python module's pytest suite (`python/tests`), run by `cargo test` so that the
//! README's test command (and CI) runs it. The module is the extension `scripts/setup` builds
//! with maturin into `.venv`; this test first checks that it was built after the last change to
//! the Rust sources it is made of, so a stale build fails with what to run rather than testing
//! old code. The command-line binary the suite compares against is this build's.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The newest modification time of the files under `dir`.
fn newest(dir: &Path) -> SystemTime {
    let mut t = SystemTime::UNIX_EPOCH;
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        let m = if path.is_dir() {
            newest(&path)
        } else {
            entry.metadata().unwrap().modified().unwrap()
        };
        t = t.max(m);
    }
    t
}

#[test]
fn python_module_tests_pass() {
    let root = workspace_root();
    let python = root.join(".venv/bin/python");
    assert!(
        python.exists(),
        "no Python environment at {}: run scripts/setup",
        python.display()
    );
    let package = root.join("crates/mithril-py/python/mithril");
    let native = std::fs::read_dir(&package)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("_native"))
        })
        .unwrap_or_else(|| {
            panic!(
                "the extension mithril._native is not built in {}: run scripts/setup",
                package.display()
            )
        });
    let built = native.metadata().unwrap().modified().unwrap();
    for src in ["crates/mithril/src", "crates/mithril-py/src"] {
        assert!(
            newest(&root.join(src)) <= built,
            "{} is older than the sources in {src}: run scripts/setup to rebuild the Python \
             extension",
            native.display()
        );
    }
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(root.join("python/tests"))
        .env("MITHRIL_BIN", env!("CARGO_BIN_EXE_mithril"))
        .current_dir(std::env::temp_dir())
        .output()
        .expect("run pytest");
    let text = String::from_utf8_lossy(&out.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "the Python tests failed");
}
