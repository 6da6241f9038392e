//! Smoothing kernels W(r, h).
//!
//! Every kernel is written as W(r, h) = sigma_D / h^D * f(q), q = r / h, with compact support
//! q <= `SUPPORT`. The shape f and its derivative are the only things a kernel defines; value,
//! radial gradient and dW/dh follow generically, monomorphised for each dimension.
//!
//! Conventions (all documented in `docs/parameters.md`): M4 has support 2h as in the lecture
//! (Monaghan & Lattanzio 1985); the quintic M6 its natural 3h; the Wendland kernels
//! (Wendland 1995, Dehnen & Aly 2012) are scaled to support 2h like M4.

mod m4;
mod quintic;
mod wendland;

#[cfg(test)]
mod tests;

pub use m4::M4;
pub use quintic::Quintic;
pub use wendland::{WendlandC2, WendlandC4, WendlandC6};

use serde::{Deserialize, Serialize};

use crate::math::Real;

/// A smoothing kernel with compact support. Implementors are zero-sized types so that kernel
/// calls in the pair loops are static and inlined.
pub trait Kernel: Copy + Default + Send + Sync + 'static {
    /// Name as used in the parameter file (`hydro.kernel`).
    const NAME: &'static str;
    /// Support radius in units of h: W = 0 for r >= SUPPORT * h.
    const SUPPORT: f64;

    /// Dimensionless shape f(q), zero for q >= SUPPORT.
    fn f(q: f64) -> f64;
    /// df/dq, zero for q >= SUPPORT.
    fn df(q: f64) -> f64;
    /// Normalisation sigma_D such that the integral of W over D-dimensional space is 1.
    fn sigma(dim: usize) -> f64;

    /// W(r, h).
    #[inline(always)]
    fn w<const D: usize>(r: f64, h: f64) -> f64 {
        let hinv = 1.0 / h;
        Self::sigma(D) * hinv.powi(D as i32) * Self::f(r * hinv)
    }

    /// dW/dr (a scalar; the gradient is dW/dr * r_vec / r).
    #[inline(always)]
    fn dw_dr<const D: usize>(r: f64, h: f64) -> f64 {
        let hinv = 1.0 / h;
        Self::sigma(D) * hinv.powi(D as i32 + 1) * Self::df(r * hinv)
    }

    /// `dw_dr` of one pair (`f64`) or of lanes of pairs (`math::Lanes`), by the same
    /// operations: lane l is bit for bit `dw_dr` of that lane's pair.
    #[inline(always)]
    fn dw_dr_lanes<const D: usize, T: Real>(r: T, h: T) -> T {
        let hinv = T::splat(1.0) / h;
        T::splat(Self::sigma(D)) * hinv.powi(D as i32 + 1) * (r * hinv).map(Self::df)
    }

    /// dW/dh = -sigma_D / h^(D+1) * (D f(q) + q f'(q)).
    #[inline(always)]
    fn dw_dh<const D: usize>(r: f64, h: f64) -> f64 {
        let hinv = 1.0 / h;
        let q = r * hinv;
        -Self::sigma(D) * hinv.powi(D as i32 + 1) * (D as f64 * Self::f(q) + q * Self::df(q))
    }
}

/// The kernel choice in the parameter file. A scheme carries it as a value, so the engine
/// around the pair loops is compiled once per scheme; each pair loop turns it into a type
/// parameter (`with_kernel!`) and is compiled once per kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    #[default]
    M4,
    Quintic,
    WendlandC2,
    WendlandC4,
    WendlandC6,
}

impl KernelKind {
    /// `Kernel::SUPPORT` of the kernel.
    pub fn support(self) -> f64 {
        crate::with_kernel!(self, K => K::SUPPORT)
    }

    /// `Kernel::NAME` of the kernel, as `hydro.kernel` spells it.
    pub fn name(self) -> &'static str {
        crate::with_kernel!(self, K => K::NAME)
    }
}

/// `with_kernel!(kind, K => body)` evaluates `body` with the type `K` bound to the kernel
/// `kind: KernelKind` names: the one place where a run-time kernel choice becomes a
/// monomorphised type, done once per loop rather than once per pair.
#[macro_export]
macro_rules! with_kernel {
    ($kind:expr, $k:ident => $body:expr) => {
        match $kind {
            $crate::kernel::KernelKind::M4 => {
                type $k = $crate::kernel::M4;
                $body
            }
            $crate::kernel::KernelKind::Quintic => {
                type $k = $crate::kernel::Quintic;
                $body
            }
            $crate::kernel::KernelKind::WendlandC2 => {
                type $k = $crate::kernel::WendlandC2;
                $body
            }
            $crate::kernel::KernelKind::WendlandC4 => {
                type $k = $crate::kernel::WendlandC4;
                $body
            }
            $crate::kernel::KernelKind::WendlandC6 => {
                type $k = $crate::kernel::WendlandC6;
                $body
            }
        }
    };
}
