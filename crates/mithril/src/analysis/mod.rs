//! Exact solutions and error norms used by tests and `mithril validate`.
//!
//! - [`bondi`]: isothermal Bondi (1952) accretion onto a point mass (the transonic flow and
//!   its rate).
//! - [`riemann`]: exact Riemann solver for the 1D Euler equations (Toro 2009, ch. 4).
//! - [`riemann_isothermal`]: exact Riemann solver for 1D isothermal gas, P = c^2 rho.
//! - [`sedov`]: Sedov–Taylor point blast in planar, cylindrical and spherical geometry
//!   (Kamm & Timmes 2007).
//! - [`gresho`]: the Gresho & Chan (1990) vortex (steady v_phi and P profiles, L1(v_phi)).
//! - [`khi`]: Kelvin-Helmholtz linear growth rate and the McNally et al. (2012) mode amplitude.
//! - [`noh`]: the Noh (1987) implosion in 1D/2D/3D.
//! - [`soundwave`]: linear travelling sound wave (density, velocity, pressure at any time).
//! - [`norms`]: L1, L2 and L-infinity differences between numerical and exact values.
//! - [`profiles`]: radial profiles in log-spaced bins about a centre, tabulated reference
//!   solutions read from text and interpolated, and the mean deviation between the two.

pub mod bondi;
pub mod evrard;
pub mod gresho;
pub mod khi;
pub mod khi_linear;
pub mod noh;
pub mod norms;
pub mod profiles;
pub mod riemann;
pub mod riemann_isothermal;
pub mod sedov;
pub mod soundwave;

mod quadrature;

pub use gresho::{gresho_l1_v_phi, gresho_pressure, gresho_v_phi};
pub use khi::{khi_growth_rate, khi_mode_amplitude};
pub use noh::{Noh, NohState};
pub use norms::{ErrorNorms, l1_norm, l2_norm, linf_norm, relative_l1_norm, weighted_l1_norm};
pub use riemann::{
    PrimitiveState, RiemannError, RiemannProblem, Side, StarRegion, Wave, WaveSpeeds,
};
pub use riemann_isothermal::{IsothermalRiemann, IsothermalRiemannError, IsothermalState};
pub use sedov::{Sedov, SedovError, SimilarityProfile};
pub use soundwave::SoundWave;
