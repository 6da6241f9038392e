//! What the two SPH schemes share in their force loop: the per-particle accumulator and the
//! dissipative pair terms (artificial viscosity and conductivity) with the pair's contribution
//! to a_i, du_i/dt and the signal velocity. Each scheme supplies only its own pressure term.

use crate::math::Vector;
use crate::viscosity::Viscosity;
use crate::viscosity::conductivity::Conductivity;

/// Force-loop sums of one particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct ForceAcc<const D: usize> {
    pub acc: Vector<D>,
    pub du_dt: f64,
    pub v_signal: f64,
}

/// The neighbour-side quantities the shared terms read.
#[derive(Clone, Copy, Debug)]
pub struct PairSide {
    pub mass: f64,
    pub h: f64,
    pub rho: f64,
    pub sound_speed: f64,
    pub alpha: f64,
    pub u: f64,
    pub pressure: f64,
}

/// Adds to the pair's force factor `f` and energy term `du` (already holding the scheme's
/// pressure terms) the artificial viscosity Pi_ij with the mean kernel gradient
/// g_bar = (g_i + g_j)/2: f += Pi_ij g_bar, du += Pi_ij w g_bar / 2 (Monaghan 1997; Price 2012
/// eq. 101), and the artificial conductivity (Price 2008 eq. 28; Wadsley et al. 2008); then
/// adds the pair to particle i's sums: a_i -= m_j f dx / r, du_i/dt += m_j du, and the signal
/// velocity. `w` = (v_i - v_j) . dx / r. The order of the additions is fixed: results do not
/// depend on which scheme calls.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn add_dissipation_and_accumulate<const D: usize>(
    viscosity: &Viscosity,
    conductivity: &Conductivity,
    acc: &mut ForceAcc<D>,
    i: &PairSide,
    j: &PairSide,
    dx: Vector<D>,
    r: f64,
    w: f64,
    g_bar: f64,
    mut f: f64,
    mut du: f64,
) {
    let rinv = 1.0 / r;
    let rho_bar = 0.5 * (i.rho + j.rho);
    let pi_ij = viscosity.pi_ij(
        0.5 * (i.alpha + j.alpha),
        w,
        r,
        i.sound_speed,
        j.sound_speed,
        rho_bar,
        0.5 * (i.h + j.h),
    );
    f += pi_ij * g_bar;
    du += 0.5 * pi_ij * w * g_bar;
    du += conductivity.du_dt(i.u, j.u, i.pressure, j.pressure, w, rho_bar, g_bar);
    acc.acc -= dx * (j.mass * f * rinv);
    acc.du_dt += j.mass * du;
    acc.v_signal = acc
        .v_signal
        .max(viscosity.signal_velocity(w, i.sound_speed, j.sound_speed));
}
