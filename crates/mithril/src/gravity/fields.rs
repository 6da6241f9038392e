//! Self-gravity's per-particle fields (the registry's `gravity` set).

use crate::particles::field::Units;

crate::field_set! {
    /// Self-gravity's per-particle state.
    pub struct GravityFields {
        /// Gravitational potential (zero without gravity).
        potential: f64 = 0.0 => snapshot("Potential"), units(Units::SPECIFIC_ENERGY);
        /// zeta / Omega of the grad-h softening correction (Price & Monaghan 2007, eq. 26).
        zeta: f64 = 0.0 => local();
        /// |a_grav| at the last gravity evaluation, for the relative opening criteria (0: none).
        gravity_accel: f64 = 0.0 => units(Units::ACCELERATION);
    }
}
