//! Library error type: every failure a user can cause or meet, as a value.

use thiserror::Error;

use crate::config::ParamError;
use crate::io::checkpoint::CheckpointError;
use crate::io::snapshot::SnapshotError;

#[derive(Debug, Error)]
pub enum Error {
    #[error(transparent)]
    Param(#[from] ParamError),
    #[error(transparent)]
    Snapshot(#[from] SnapshotError),
    #[error("checkpoint {0}")]
    Checkpoint(#[from] CheckpointError),
    /// `--restart` found nothing to continue from.
    #[error("cannot restart: {0}")]
    Restart(String),
    #[error("initial conditions: {0}")]
    Ics(String),
    /// A physical state the scheme cannot continue from (NaN, negative density, ...).
    #[error("{message} (particle id {id}, step {step}, t = {time:.6e}){snapshot}")]
    Physics {
        message: String,
        id: u64,
        step: u64,
        time: f64,
        /// Where the diagnostic snapshot was written, if it was.
        snapshot: String,
    },
    /// A reference solution (a table from another code) is missing or malformed.
    #[error("reference solution: {0}")]
    Reference(String),
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
}

pub type Result<T> = std::result::Result<T, Error>;
