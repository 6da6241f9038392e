//! The output folder of a fresh run: never mixes two runs' files, never overwrites the initial
//! conditions it reads, and clears what a killed write left behind.
//!
//! A run's files are `snapshot_NNNN.hdf5`, `checkpoint_NNNN.ckpt`, `conserved.csv`,
//! `timings.csv` and `parameters.toml`. A folder that already holds snapshots, checkpoints or a
//! `conserved.csv` belongs to another run: a fresh run refuses it unless `output.overwrite` is
//! set (`mithril run --overwrite`), and then removes that run's files first, except an IC file
//! the new run reads. `*.tmp` files (a write a kill interrupted) are removed in any case.

use std::path::{Path, PathBuf};

/// Whether `name` is one of the files a run writes.
fn is_run_output(name: &str) -> bool {
    let numbered = |prefix: &str, suffix: &str| {
        name.strip_prefix(prefix)
            .and_then(|r| r.strip_suffix(suffix))
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
    };
    numbered("snapshot_", ".hdf5")
        || numbered("checkpoint_", ".ckpt")
        || matches!(name, "conserved.csv" | "timings.csv" | "parameters.toml")
}

/// What makes a folder another run's: its snapshots, checkpoints and `conserved.csv`.
fn is_run_record(name: &str) -> bool {
    is_run_output(name) && !matches!(name, "parameters.toml" | "timings.csv")
}

/// Why a fresh run cannot use `dir`, or what it removed there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// `dir` holds another run's files (the first few named) and overwriting is off.
    Occupied { files: Vec<String>, total: usize },
    /// The IC file is where this run will write one of its own files.
    WouldOverwriteIcs { path: PathBuf },
}

/// Prepares `dir` for a fresh run: creates it, removes stale `*.tmp` files and, with
/// `overwrite`, another run's outputs (never `ics_file`). `ics_file` is the path of the IC file
/// the run reads, if any; it must not be one of the names the run writes.
pub fn prepare_fresh(
    dir: &Path,
    overwrite: bool,
    ics_file: Option<&Path>,
) -> std::io::Result<Result<Vec<PathBuf>, Refusal>> {
    std::fs::create_dir_all(dir)?;
    let ics = ics_file.and_then(|p| p.canonicalize().ok());
    if let Some(ics) = &ics
        && ics.parent() == dir.canonicalize().ok().as_deref()
        && ics
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(is_run_output)
    {
        return Ok(Err(Refusal::WouldOverwriteIcs { path: ics.clone() }));
    }
    let mut records = Vec::new();
    let mut outputs = Vec::new();
    let mut removed = Vec::new();
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let path = entry.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()).map(str::to_owned) else {
            continue;
        };
        if !entry.file_type()?.is_file() {
            continue;
        }
        if name.ends_with(".tmp") {
            std::fs::remove_file(&path)?;
            removed.push(path);
            continue;
        }
        if ics.as_deref() == path.canonicalize().ok().as_deref() {
            continue;
        }
        if is_run_record(&name) {
            records.push(name.clone());
        }
        if is_run_output(&name) {
            outputs.push(path);
        }
    }
    if !records.is_empty() && !overwrite {
        records.sort();
        let total = records.len();
        records.truncate(4);
        return Ok(Err(Refusal::Occupied {
            files: records,
            total,
        }));
    }
    if !records.is_empty() {
        for path in outputs {
            std::fs::remove_file(&path)?;
            removed.push(path);
        }
    }
    Ok(Ok(removed))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mithril-outdir-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn touch(d: &Path, name: &str) {
        std::fs::write(d.join(name), b"x").unwrap();
    }

    #[test]
    fn names_of_run_outputs() {
        assert!(is_run_output("snapshot_0012.hdf5"));
        assert!(is_run_output("checkpoint_0003.ckpt"));
        assert!(is_run_output("conserved.csv"));
        assert!(!is_run_output("snapshot_.hdf5"));
        assert!(!is_run_output("snapshot_00a1.hdf5"));
        assert!(!is_run_output("ics.hdf5"));
        assert!(!is_run_record("parameters.toml"));
    }

    #[test]
    fn another_runs_folder_is_refused_then_cleared_with_overwrite() {
        let d = dir("occupied");
        touch(&d, "snapshot_0000.hdf5");
        touch(&d, "conserved.csv");
        touch(&d, "parameters.toml");
        touch(&d, "snapshot_0001.hdf5.tmp");
        touch(&d, "notes.txt");
        touch(&d, "ics.hdf5");
        match prepare_fresh(&d, false, None).unwrap() {
            Err(Refusal::Occupied { files, total }) => {
                assert_eq!(total, 2);
                assert_eq!(files, ["conserved.csv", "snapshot_0000.hdf5"]);
            }
            other => panic!("{other:?}"),
        }
        // The stale temporary file went even so; nothing else did.
        assert!(!d.join("snapshot_0001.hdf5.tmp").exists());
        assert!(d.join("snapshot_0000.hdf5").exists());
        let removed = prepare_fresh(&d, true, Some(&d.join("ics.hdf5")))
            .unwrap()
            .unwrap();
        assert_eq!(removed.len(), 3, "{removed:?}");
        for kept in ["notes.txt", "ics.hdf5"] {
            assert!(d.join(kept).exists(), "{kept}");
        }
        for gone in ["snapshot_0000.hdf5", "conserved.csv", "parameters.toml"] {
            assert!(!d.join(gone).exists(), "{gone}");
        }
        // An empty (or only configured) folder is fine without overwrite.
        assert!(prepare_fresh(&d, false, None).unwrap().is_ok());
    }

    #[test]
    fn an_ic_file_named_like_an_output_is_never_overwritten() {
        let d = dir("ics");
        touch(&d, "snapshot_0000.hdf5");
        let ics = d.join("snapshot_0000.hdf5");
        for overwrite in [false, true] {
            match prepare_fresh(&d, overwrite, Some(&ics)).unwrap() {
                Err(Refusal::WouldOverwriteIcs { path }) => {
                    assert_eq!(path, ics.canonicalize().unwrap())
                }
                other => panic!("{other:?}"),
            }
        }
        assert!(ics.exists());
    }
}
