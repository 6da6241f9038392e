//! The SPH schemes' per-particle fields (the registry's `sph` set).

crate::field_set! {
    /// The per-particle factors of the SPH schemes' pair loops.
    pub struct SphFields {
        /// Grad-h correction Omega = 1 - dh/drho sum_j m_j dW_ij/dh (Springel & Hernquist 2002;
        /// for pressure-energy SPH with h from the pressure, 1/Omega_y of Hopkins 2013).
        omega: f64 = 1.0 => snapshot("GradhOmega"), local(), gas();
        /// A per-particle quantity a scheme may define for its pair loop (pressure-energy SPH:
        /// its grad-h factor q_i); unused (0) by grad-h SPH.
        hydro_aux: f64 = 0.0 => local();
    }
}
