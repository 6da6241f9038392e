//! Optional physics as modules: self-gravity today, sinks and stars next. The driver owns the
//! step loop and calls each module's hooks at fixed points of a step; a module owns its
//! parameters, its per-particle fields (declared in the registry) and its hot loops, which stay
//! monomorphic inside it. Dynamic dispatch happens once per hook per step, never per pair.
//!
//! A step, as the driver runs it:
//! 1. density pass (engine): the scheme's sums, plus the one per-neighbour function a module
//!    may subscribe (`density_sum`), finished per particle by `after_density`;
//! 2. hydro forces (engine + scheme), then each module's `forces`;
//! 3. timesteps: the scheme's and each module's `timestep`;
//! 4. kicks and drifts (integrator), then `end_of_step` for each particle that completed a
//!    step, and `after_step` (which may add or remove particles);
//! 5. whenever `conserved.csv` gets a row, each module's `conserved` terms are added to the
//!    fluid's; whenever a snapshot is written, each module's `snapshot_attributes` go into its
//!    `Modules/<name>` group.

use crate::boundary::Boundary;
use crate::error::Result;
use crate::io::checkpoint::{Checkpoint, CheckpointWriter};
use crate::io::snapshot::ParticleGroup;
use crate::math::Vector;
use crate::particles::Particles;
use crate::tree::Tree;

/// A function of q = r / h tabulated on a uniform grid over [0, support) and zero beyond: what
/// a module asks the density pass to sum over each particle's neighbours, sum_j m_j f(r_ij/h_i)
/// at the converged h_i. The engine interpolates linearly between the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledFunction {
    support: f64,
    dq_inv: f64,
    values: Vec<f64>,
}

impl SampledFunction {
    /// `values[k]` = f(k support / (values.len() - 1)); at least two samples.
    pub fn new(support: f64, values: Vec<f64>) -> Self {
        assert!(values.len() >= 2 && support > 0.0, "at least two samples");
        let dq = support / (values.len() - 1) as f64;
        Self {
            support,
            dq_inv: 1.0 / dq,
            values,
        }
    }

    #[inline(always)]
    pub fn at(&self, q: f64) -> f64 {
        if q >= self.support {
            return 0.0;
        }
        let x = q * self.dq_inv;
        let i = (x as usize).min(self.values.len() - 2);
        let t = x - i as f64;
        self.values[i] + t * (self.values[i + 1] - self.values[i])
    }
}

/// What a module's force hook works on.
pub struct ForceContext<'a, const D: usize> {
    /// The tree over the current slots, re-stocked for the current positions and supports.
    pub tree: &'a Tree<D>,
    pub parts: &'a mut Particles<D>,
    pub boundary: &'a Boundary<D>,
    /// The particles to evaluate (`None`: all).
    pub active: Option<&'a [bool]>,
}

/// A module's own terms of the conserved quantities (e.g. gravitational potential energy; the
/// spin a sink carries), added to the particles' kinetic and thermal energy and momenta.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ConservedTerms {
    /// Kinetic energy of the module's own particles (stars).
    pub kinetic: f64,
    /// Potential energy (gravity's; the stars' pairs and their pairs with the gas).
    pub energy: f64,
    /// Mass held by the module's own particles.
    pub mass: f64,
    pub momentum: [f64; 3],
    pub angular_momentum: [f64; 3],
}

/// A value a module records in a snapshot.
pub use crate::io::snapshot::AttributeValue as Attribute;

/// Optional physics plugged into the driver (see the module doc for when each hook runs).
pub trait PhysicsModule<const D: usize>: Send + Sync {
    /// Short name for logs.
    fn name(&self) -> &'static str;

    /// The module as `Any`, so that the driver can hand out a module's own state (the stars)
    /// without this layer knowing its type.
    fn as_any(&self) -> &dyn std::any::Any;

    /// A per-neighbour function for the density pass (at most one module asks).
    fn density_sum(&self) -> Option<&SampledFunction> {
        None
    }

    /// After the density pass, for active particle `i` at its new h and rho, with the sum of
    /// `density_sum` over its neighbours (0 if the module asked for none).
    fn after_density(&mut self, _parts: &mut Particles<D>, _i: usize, _sum: f64) {}

    /// Adds this module's accelerations (to `parts.acc`) for the active particles.
    fn forces(&mut self, ctx: ForceContext<'_, D>) -> Result<()>;

    /// The largest timestep particle `i` may take for this module's physics.
    fn timestep(&self, _parts: &Particles<D>, _i: usize) -> f64 {
        f64::INFINITY
    }

    /// At the start of a global step of length `dt` at `time`, before the gas moves: a module
    /// with particles of its own moves them through the step here (the stars: half a kick
    /// from the gas, then their own integrator over dt).
    fn start_step(
        &mut self,
        _parts: &Particles<D>,
        _time: f64,
        _step: u64,
        _dt: f64,
    ) -> Result<()> {
        Ok(())
    }

    /// At the end of that step, after the new forces (the stars' closing half kick).
    fn finish_step(&mut self, _parts: &Particles<D>, _dt: f64) {}

    /// Particle `i` has just completed a step of length `dt`.
    fn end_of_step(&mut self, _parts: &mut Particles<D>, _i: usize, _dt: f64) {}

    /// After a whole step (or block sub-step); may create or remove particles (then returns
    /// true, and the driver rebuilds its tree). A module that removes particles does it by
    /// `swap_remove` and pushes each removed index onto `removed` in the order it removed
    /// them, so that the driver removes the same slots from its own per-particle state (the
    /// block timesteps' levels and half-step values).
    fn after_step(&mut self, _parts: &mut Particles<D>, _removed: &mut Vec<usize>) -> Result<bool> {
        Ok(false)
    }

    /// This module's terms of the conserved quantities in the current state.
    fn conserved(&self, _parts: &Particles<D>) -> ConservedTerms {
        ConservedTerms::default()
    }

    /// The module's own particles, written to snapshots as their own `PartType<N>` group.
    fn snapshot_group(&self) -> Option<ParticleGroup<'_, D>> {
        None
    }

    /// The box around the module's own particles (for the snapshot box of open runs).
    fn extent(&self) -> Option<(Vector<D>, Vector<D>)> {
        None
    }

    /// Writes the module's state that a bit-exact restart needs (entries named `<name>.*`).
    fn checkpoint(&self, _w: &mut CheckpointWriter) -> Result<()> {
        Ok(())
    }

    /// Reads back what `checkpoint` wrote.
    fn restore(&mut self, _ckpt: &Checkpoint) -> Result<()> {
        Ok(())
    }

    /// What a reader of a snapshot needs to interpret this module's fields, written as
    /// attributes of the snapshot's `Modules/<name>` group.
    fn snapshot_attributes(&self) -> Vec<(&'static str, Attribute)> {
        Vec::new()
    }

    /// A CSV time series of this module, `<stem>.csv` in the output folder: (stem, header).
    fn log_columns(&self) -> Option<(&'static str, &'static str)> {
        None
    }

    /// Its rows for the current state, appended whenever `conserved.csv` gets a row.
    fn log_rows(&self, _time: f64, _step: u64, _out: &mut Vec<String>) {}

    /// A line on the work of the last evaluation, for logs and benchmarks.
    fn report(&self) -> String {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sampled_function_interpolates_and_vanishes_beyond_support() {
        let f = SampledFunction::new(2.0, vec![4.0, 2.0, 0.0]);
        assert_eq!(f.at(0.0), 4.0);
        assert_eq!(f.at(0.5), 3.0);
        assert_eq!(f.at(1.5), 1.0);
        assert_eq!(f.at(2.0), 0.0);
        assert_eq!(f.at(7.0), 0.0);
    }
}
