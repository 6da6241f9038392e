//! A validation run with the scheme and kernel its parameter text names (`hydro.scheme`,
//! `hydro.kernel`), built by the driver's one dispatch (`simulation::build`), so that each
//! problem chooses them in its TOML like any user run.

use crate::config::Validated;
use crate::error::Result;
use crate::parameters::Parameters;
use crate::simulation::{self, DynSimulation, Start};

/// A simulation of any scheme and kernel.
pub(crate) type Sim<const D: usize> = Box<dyn DynSimulation<D>>;

/// Builds the initial state with the scheme and kernel `params` names.
pub(crate) fn new<const D: usize>(params: Validated<Parameters>) -> Result<Sim<D>> {
    simulation::build::<D>(params, Start::Fresh)
}
