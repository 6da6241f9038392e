//! Small-vector algebra shared by every module, the SIMD lanes of the pair loops, and the
//! deterministic random generator of the initial conditions.

pub mod lanes;
mod matrix;
pub mod random;
mod vector;

pub use lanes::{LANES, Lanes, Real};
pub use matrix::Matrix;
pub use random::Random;
pub use vector::Vector;
