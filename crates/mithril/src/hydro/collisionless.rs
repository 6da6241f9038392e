//! `hydro.scheme = "none"`: collisionless particles. The driver skips the density and force
//! loops (`ACTIVE = false`); gravity, with Plummer softening, is the only force.

use std::marker::PhantomData;

use crate::hydro::{DensitySums, Hydrodynamics};
use crate::kernel::Kernel;
use crate::math::Vector;
use crate::particles::Particles;

/// The "scheme" of collisionless bodies: every hook is empty.
#[derive(Clone, Copy, Debug, Default)]
pub struct Collisionless<K: Kernel> {
    _kernel: PhantomData<K>,
}

impl<K: Kernel, const D: usize> Hydrodynamics<D> for Collisionless<K> {
    type Kernel = K;
    type Packed = ();
    type ForceAcc = ();
    type GradientAcc = ();
    const ACTIVE: bool = false;

    fn finish_density(&self, _: &mut Particles<D>, _: usize, _: &DensitySums<D>) {}
    fn pack(&self, _: &Particles<D>, _: usize) {}
    fn reflect(&self, _: &mut (), _: usize) {}
    fn force_pair(&self, _: &mut (), _: &(), _: &(), _: Vector<D>, _: f64) {}
    fn finish_force(&self, _: &mut Particles<D>, _: usize, _: &()) {}
    fn timestep(&self, _: &Particles<D>, _: usize) -> f64 {
        f64::INFINITY
    }
}
