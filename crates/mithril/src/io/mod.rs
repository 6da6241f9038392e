//! Input and output: snapshots, checkpoints and the run's log files.

pub mod checkpoint;
pub mod conserved;
pub mod grid_snapshot;
pub mod output_dir;
pub mod provenance;
pub mod rows;
pub mod snapshot;
pub mod timings;

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};

/// `[output]`: where and how often the run writes.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct OutputParams {
    /// Output folder (created if missing).
    pub dir: String,
    /// Snapshot interval in simulated time; a snapshot is also written at t = 0 and at t_end.
    pub snapshot_dt: f64,
    /// Explicit snapshot times (ascending) instead of every `snapshot_dt`: a snapshot at each
    /// listed time the run passes, and the final state at t_end.
    pub times: Option<Vec<f64>>,
    /// The snapshot datasets to write (`Coordinates`, `Masses` and `ParticleIDs` always are);
    /// all by default.
    pub fields: Option<Vec<String>>,
    /// `double`, or `single`: every floating-point dataset but `Coordinates` in single
    /// precision.
    pub precision: snapshot::Precision,
    /// gzip level of the snapshot datasets, 0 (none) to 9, with the shuffle filter.
    pub compression: u8,
    /// Append a `conserved.csv` row every this many steps.
    pub conserved_every: u64,
    /// Append a `timings.csv` row (wall time per phase, `io::timings`) every this many steps;
    /// 0 writes no `timings.csv`.
    pub timings_every: u64,
    /// Write a checkpoint every this many minutes of wall-clock time (0: never by the clock).
    pub checkpoint_interval: f64,
    /// Also write a checkpoint each time the simulated time passes a multiple of this.
    pub checkpoint_dt: Option<f64>,
    /// A fresh run into a folder holding another run's snapshots, checkpoints or
    /// `conserved.csv` removes them first (`mithril run --overwrite`); without it, it refuses.
    pub overwrite: bool,
}

impl Default for OutputParams {
    fn default() -> Self {
        Self {
            dir: "out".into(),
            snapshot_dt: 0.1,
            times: None,
            fields: None,
            precision: snapshot::Precision::Double,
            compression: 0,
            conserved_every: 1,
            timings_every: 1,
            checkpoint_interval: 60.0,
            checkpoint_dt: None,
            overwrite: false,
        }
    }
}

impl OutputParams {
    /// How snapshots are written (`fields`, `precision`, `compression`).
    pub fn layout(&self) -> snapshot::Layout {
        snapshot::Layout {
            fields: self.fields.clone(),
            precision: self.precision,
            compression: self.compression,
        }
    }
}

impl Section for OutputParams {
    const NAME: &'static str = "output";

    fn validate(&self, _dimensions: usize) -> Result<(), Invalid> {
        check(!self.dir.trim().is_empty(), "output.dir", || {
            "must not be empty".into()
        })?;
        check(
            self.snapshot_dt > 0.0 && self.snapshot_dt.is_finite(),
            "output.snapshot_dt",
            || format!("must be a positive time, got {}", self.snapshot_dt),
        )?;
        if let Some(times) = &self.times {
            check(!times.is_empty(), "output.times", || {
                "must list at least one time (or be left out to use output.snapshot_dt)".into()
            })?;
            for (k, t) in times.iter().enumerate() {
                check(t.is_finite(), "output.times", || {
                    format!("entry {k} is {t}, not a finite time")
                })?;
                if k > 0 {
                    let before = times[k - 1];
                    check(*t > before, "output.times", || {
                        format!("must be strictly ascending: entry {k} ({t}) follows {before}")
                    })?;
                }
            }
        }
        if let Some(fields) = &self.fields {
            let known = snapshot::dataset_names();
            for f in fields {
                check(known.contains(&f.as_str()), "output.fields", || {
                    format!(
                        "{f:?} is not a snapshot dataset; the datasets are: {}",
                        known.join(", ")
                    )
                })?;
            }
        }
        check(self.compression <= 9, "output.compression", || {
            format!(
                "is a gzip level from 0 (none) to 9, got {}",
                self.compression
            )
        })?;
        if self.compression > 0 {
            check(
                hdf5_metno::filters::deflate_available(),
                "output.compression",
                || "the HDF5 library this binary uses has no gzip (deflate) filter; set 0".into(),
            )?;
        }
        check(self.conserved_every >= 1, "output.conserved_every", || {
            "must be at least 1".into()
        })?;
        check(
            self.checkpoint_interval >= 0.0 && self.checkpoint_interval.is_finite(),
            "output.checkpoint_interval",
            || {
                format!(
                    "must be a non-negative number of minutes, got {}",
                    self.checkpoint_interval
                )
            },
        )?;
        if let Some(dt) = self.checkpoint_dt {
            check(dt > 0.0 && dt.is_finite(), "output.checkpoint_dt", || {
                format!("must be a positive time, got {dt}")
            })?;
        }
        Ok(())
    }
}
