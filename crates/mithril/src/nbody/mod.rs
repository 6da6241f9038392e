//! Stars as N-body particles: point masses (optionally Plummer-softened) integrated by the
//! fourth-order Hermite scheme with individual block timesteps (`hermite`), their mutual
//! gravity summed directly (`direct`), held in their own particle store (`stars`).

pub mod direct;
pub mod hermite;
pub mod ics;
pub mod module;
pub mod params;
pub mod sinks;
pub mod stars;

pub use hermite::{EvolveStats, Hermite, Scratch, StepCollapse};
pub use params::{Params, StarsKind};
pub use stars::Stars;
