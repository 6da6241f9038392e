//! The meshless schemes' per-particle fields (the registry's `meshless` set, present only when
//! `hydro.scheme` is a meshless one).

use crate::math::{Matrix, Vector};
use crate::particles::field::Units;

crate::field_set! {
    /// What the gradient pass leaves for the flux pass, and the rates of the conserved energy.
    pub struct MeshlessFields<const D: usize> {
        /// B_i = E_i^(-1), the inverse of the kernel-weighted second moment of the neighbour
        /// separations (Hopkins 2015 eq. 14).
        b_matrix: Matrix<D> = Matrix::zero() => local();
        /// Slope-limited least-squares gradient of the density.
        grad_rho: Vector<D> = Vector::zero() => local();
        /// Slope-limited gradient of the pressure.
        grad_pressure: Vector<D> = Vector::zero() => local();
        /// Slope-limited velocity gradient, `grad_vel[a][b]` = d v_a / d x_b.
        grad_vel: Matrix<D> = Matrix::zero() => local();
        /// The hydrodynamic acceleration alone (without gravity), for the energy kick.
        hydro_acc: Vector<D> = Vector::zero() => units(Units::ACCELERATION);
        /// d(u + v^2/2)/dt from the face fluxes: the specific total-energy rate.
        de_dt: f64 = 0.0 => units(Units::SPECIFIC_ENERGY_RATE);
        /// dm/dt from the face mass fluxes (finite volume; zero for finite mass).
        dm_dt: f64 = 0.0 => units(Units::MASS_RATE);
        /// The mass at which the rates were evaluated (the predicted mass of the step's force
        /// evaluation): the momentum and energy rates are `hydro_acc` and `de_dt` times it.
        rate_mass: f64 = 0.0 => units(Units::MASS);
        /// MFV: sum_j (dm/dt)_(j->i) (x_i - x_j) / 2, the mass flowing in through each face
        /// times its lever arm, whose product with the gravitational acceleration is the work
        /// gravity does on that mass (`Meshless::kick_energy`).
        mass_lever: Vector<D> = Vector::zero() => units(Units::MOMENTUM);
        /// Block timesteps: the time since the particle's last evaluation, at the current
        /// sub-step (its own step when it is active; 0 before the first block evaluation, and
        /// on a global timestep, where every pair has the same weight).
        since: f64 = 0.0 => units(Units::TIME);
        /// Block timesteps: whether the particle is evaluated at the current sub-step.
        active: bool = true => local();
        /// Block timesteps: the impulses an inactive particle received from its active
        /// neighbours' faces at this sub-step (mass, momentum, total energy and the mass
        /// lever of `mass_lever` times time), until the driver applies them.
        pending_mass: f64 = 0.0 => local(), units(Units::MASS);
        pending_momentum: Vector<D> = Vector::zero() => local(), units(Units::MOMENTUM);
        pending_energy: f64 = 0.0 => local(), units(Units::ENERGY);
        pending_lever: Vector<D> = Vector::zero() => local(), units(Units::MASS_MOMENT);
    }
}
