//! The parameter layer, at the bottom of the dependency graph: what every module's parameter
//! section needs to say what is wrong with it (`Invalid`, `check`, the `Section` trait), the
//! located errors a parameter file produces (`ParamError`), the TOML decoder that gives them
//! their file positions (`decode`), and `Validated`, the proof that a parameter set passed its
//! checks. It imports nothing from the rest of the crate: physics modules own their sections
//! and `parameters` assembles them, never the reverse.

pub mod decode;

use std::fmt;

pub use decode::{Decoder, suggestion};

/// A parameter problem: where it is, which key, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// `file:line:column`, `--set key=value`, or the file name alone.
    pub location: String,
    /// Dotted key path, e.g. `eos.gamma` (empty for a file-level problem such as bad syntax).
    pub key: String,
    pub message: String,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.location, self.message)
        } else {
            write!(f, "{}: {}: {}", self.location, self.key, self.message)
        }
    }
}

impl std::error::Error for ParamError {}

/// A validation failure inside one section, before it is given a location.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// Full dotted key path.
    pub key: String,
    pub message: String,
}

impl Invalid {
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// Shorthand for range checks: `check(gamma > 1.0, "eos.gamma", || format!(...))`.
pub fn check(ok: bool, key: &str, message: impl FnOnce() -> String) -> Result<(), Invalid> {
    if ok {
        Ok(())
    } else {
        Err(Invalid::new(key, message()))
    }
}

/// A parameter section owned by one module (`[eos]` by `eos`, `[gravity]` by `gravity`, ...):
/// its name in the file and its own range checks. Rules that span sections live with the
/// module that owns the rule, as functions taking the other sections they need.
pub trait Section {
    /// The section's name in the parameter file.
    const NAME: &'static str;
    /// Range and consistency checks within the section, for a run in `dimensions`
    /// dimensions; errors carry the full key path.
    fn validate(&self, dimensions: usize) -> Result<(), Invalid>;
}

/// A value that has passed its checks. Only this crate makes one, in the code that ran the
/// checks (`parameters::Parameters::validated`), so a function that takes `Validated<T>` can
/// rely on them without re-checking or panicking.
#[derive(Debug, Clone, PartialEq)]
pub struct Validated<T>(T);

impl<T> Validated<T> {
    /// Wraps `value`, which the caller has just validated.
    pub(crate) fn new(value: T) -> Self {
        Self(value)
    }

    pub fn into_inner(self) -> T {
        self.0
    }
}

impl<T> std::ops::Deref for Validated<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}
