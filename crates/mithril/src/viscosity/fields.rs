//! The viscosity's per-particle fields (the registry's `visc` set): coefficients and the
//! switches' state.

use crate::particles::field::Units;

crate::field_set! {
    /// Artificial-viscosity coefficients and the state of the viscosity switches.
    pub struct ViscosityFields {
        /// Per-particle artificial-viscosity coefficient (constant unless a switch is on; with a
        /// switch, the value the force loop uses).
        alpha: f64 = 0.0 => snapshot("ViscosityAlpha"), gas();
        /// |curl v| from the corrected velocity gradient (0 unless a viscosity switch needs it).
        curl_v: f64 = 0.0 => snapshot("VelocityCurl"), units(Units::INVERSE_TIME), local(), gas();
        /// d(div v)/dt over the last step (Cullen & Dehnen switch; 0 otherwise).
        div_v_dt: f64 = 0.0 => snapshot("VelocityDivergenceRate"), units(Units::INVERSE_TIME2), gas();
        /// div v at the end of the previous step, for `div_v_dt` (NaN before the first step).
        div_v_prev: f64 = f64::NAN => units(Units::INVERSE_TIME);
        /// Cullen & Dehnen (2010) shock limiter xi in [0, 1] (1 unless that switch is on).
        shock_limiter: f64 = 1.0 => local();
    }
}
