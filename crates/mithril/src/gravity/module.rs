//! Self-gravity as a driver module (`module::PhysicsModule`): the tree walk of `solver` with
//! the softening that suits the particles, the hydro kernel's for gas (with the grad-h
//! correction of Price & Monaghan 2007, whose neighbour sum it subscribes to the density pass)
//! and Plummer's for collisionless bodies.

use super::solver::{Gravity, KernelLaw, PairLaw, PlummerLaw, Stats};
use crate::error::Result;
use crate::kernel::Kernel;
use crate::module::{Attribute, ConservedTerms, ForceContext, PhysicsModule, SampledFunction};
use crate::particles::Particles;

pub struct SelfGravity<L: PairLaw> {
    solver: Gravity<L>,
    /// d phi / d h as a function of r / h, summed over neighbours for zeta (gas only).
    dphi_dh: Option<SampledFunction>,
    /// Work of the last evaluation.
    pub stats: Stats,
}

impl<K: Kernel> SelfGravity<KernelLaw<K>> {
    /// Gas softened with the hydro kernel K.
    pub fn gas(params: super::Params) -> Self {
        let law = KernelLaw::<K>::new();
        let dphi_dh = Some(law.table.dphi_dh_function());
        Self {
            solver: Gravity::new(params, law),
            dphi_dh,
            stats: Stats::default(),
        }
    }
}

impl SelfGravity<PlummerLaw> {
    /// Collisionless bodies with Plummer softening `gravity.softening`.
    pub fn bodies(params: super::Params) -> Self {
        let eps = params.softening;
        Self {
            solver: Gravity::new(params, PlummerLaw { eps2: eps * eps }),
            dphi_dh: None,
            stats: Stats::default(),
        }
    }
}

impl<const D: usize, L: PairLaw + Send + 'static> PhysicsModule<D> for SelfGravity<L> {
    fn name(&self) -> &'static str {
        "self-gravity"
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }

    fn density_sum(&self) -> Option<&SampledFunction> {
        self.dphi_dh.as_ref()
    }

    /// zeta_i / Omega_i with zeta_i = (dh_i/drho_i) sum_j m_j d phi_ij / d h_i and
    /// dh/drho = -h / (D rho) (Price & Monaghan 2007, eq. 26); the tabulated sum is
    /// h^2 sum_j m_j d phi_ij / d h_i.
    fn after_density(&mut self, parts: &mut Particles<D>, i: usize, sum: f64) {
        if self.dphi_dh.is_none() {
            return;
        }
        let h = parts.h[i];
        let hinv = 1.0 / h;
        let dphi_dh = sum * hinv * hinv;
        parts.gravity.zeta[i] = -h / (D as f64 * parts.rho[i]) * dphi_dh / parts.sph.omega[i];
    }

    fn forces(&mut self, ctx: ForceContext<'_, D>) -> Result<()> {
        self.stats = self
            .solver
            .compute_active(ctx.tree, ctx.parts, ctx.boundary, ctx.active);
        Ok(())
    }

    /// Potential energy 1/2 sum_i m_i phi_i (each pair counted twice in the phi_i).
    fn conserved(&self, parts: &Particles<D>) -> ConservedTerms {
        let mut energy = 0.0;
        for i in 0..parts.len() {
            energy += 0.5 * parts.mass[i] * parts.gravity.potential[i];
        }
        ConservedTerms {
            energy,
            ..ConservedTerms::default()
        }
    }

    /// The constant and softening the `Potential` dataset was computed with.
    fn snapshot_attributes(&self) -> Vec<(&'static str, Attribute)> {
        let p = &self.solver.params;
        let softening = if self.dphi_dh.is_some() {
            "hydro kernel, length = the gas smoothing length (Price & Monaghan 2007)"
        } else {
            "Plummer, length = SofteningLength"
        };
        vec![
            ("GravitationalConstant", Attribute::Real(p.g())),
            ("Softening", Attribute::Text(softening.into())),
            ("SofteningLength", Attribute::Real(p.softening)),
        ]
    }

    fn report(&self) -> String {
        let s = &self.stats;
        format!(
            "{} cell and {} particle interactions; moments {:.3} s, walk {:.3} s, Ewald {:.3} s",
            s.cell_interactions,
            s.particle_interactions,
            s.seconds_moments,
            s.seconds_walk,
            s.seconds_ewald
        )
    }
}
