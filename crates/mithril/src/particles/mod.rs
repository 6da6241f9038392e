//! The particle store: structure of arrays, one `Vec` per field.
//!
//! Each field is contiguous so the pair loops stream through memory; particles are re-ordered
//! along a space-filling curve (`order`) so that tree leaves are contiguous ranges of these
//! arrays. Indices into the arrays are *slots*; `id` is the persistent particle identity.

pub mod field;
pub mod order;

pub use field::{FieldSet, FieldSpec, Units};

use crate::math::Vector;

/// What the particles of a store are: gas (SPH or another hydro scheme) or collisionless
/// bodies moved by gravity alone; stars and sinks will be a third kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ParticleKind {
    #[default]
    Gas,
    Body,
}

impl ParticleKind {
    /// The GADGET particle type: 0 for gas, 1 for collisionless bodies.
    pub fn gadget_type(self) -> usize {
        match self {
            ParticleKind::Gas => 0,
            ParticleKind::Body => 1,
        }
    }

    /// The snapshot group, `PartType0` or `PartType1`.
    pub fn group(self) -> &'static str {
        match self {
            ParticleKind::Gas => "PartType0",
            ParticleKind::Body => "PartType1",
        }
    }
}

crate::field_set! {
    /// Particles in `D` dimensions: the state every scheme and the engine use, and the field
    /// sets the hydro scheme, the viscosity and gravity declare (`sph`, `visc`, `gravity`).
    pub struct Particles<const D: usize> {
        /// Persistent particle identifiers.
        id: u64 = 0 => snapshot("ParticleIDs");
        /// Particle mass.
        mass: f64 = 0.0 => snapshot("Masses"), units(Units::MASS);
        /// Position.
        pos: Vector<D> = Vector::zero() => snapshot("Coordinates"), units(Units::LENGTH);
        /// Velocity.
        vel: Vector<D> = Vector::zero() => snapshot("Velocities"), units(Units::VELOCITY);
        /// Total acceleration (hydro + gravity) at the last force evaluation.
        acc: Vector<D> = Vector::zero() => snapshot("Acceleration"), units(Units::ACCELERATION);
        /// Smoothing length h (the kernel support is `Kernel::SUPPORT * h`).
        h: f64 = 0.0 => snapshot("SmoothingLength"), units(Units::LENGTH), gas();
        /// Mass density.
        rho: f64 = 0.0 => snapshot("Density"), units(Units::DENSITY), gas();
        /// Specific internal energy u.
        u: f64 = 0.0 => snapshot("InternalEnergy"), units(Units::SPECIFIC_ENERGY), gas();
        /// du/dt at the last force evaluation.
        du_dt: f64 = 0.0 => snapshot("InternalEnergyRate"), units(Units::SPECIFIC_ENERGY_RATE), gas();
        /// Pressure.
        pressure: f64 = 0.0 => snapshot("Pressure"), units(Units::PRESSURE), local(), gas();
        /// Sound speed.
        sound_speed: f64 = 0.0 => snapshot("SoundSpeed"), units(Units::VELOCITY), local(), gas();
        /// SPH velocity divergence, for timesteps and viscosity switches (the corrected-gradient
        /// estimate tr(D T^-1) when the viscosity switch computes the velocity gradient).
        div_v: f64 = 0.0 => snapshot("VelocityDivergence"), units(Units::INVERSE_TIME), gas();
        /// Largest pairwise signal velocity seen in the last force loop (timestep criterion).
        v_signal: f64 = 0.0 => units(Units::VELOCITY);
    }
    sets {
        /// The SPH schemes' per-particle factors.
        sph: crate::hydro::fields::SphFields,
        /// Artificial-viscosity coefficients and the switches' state.
        visc: crate::viscosity::fields::ViscosityFields,
        /// Self-gravity's potential, softening correction and last |a|.
        gravity: crate::gravity::fields::GravityFields,
        /// The meshless schemes' gradients and matrices (present only under those schemes).
        meshless: Option<crate::hydro::meshless::fields::MeshlessFields<D>>,
    }
}

impl<const D: usize> Particles<D> {
    /// An empty store with room for `n` particles in its own fields.
    pub fn with_capacity(n: usize) -> Self {
        let mut p = Self::default();
        p.columns_mut(&mut |_, c| c.reserve(n));
        p
    }

    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends one particle with the given primary fields; every other field takes its
    /// declared default (density and h are set by the first density pass).
    pub fn push(&mut self, id: u64, mass: f64, pos: Vector<D>, vel: Vector<D>, u: f64, h: f64) {
        self.push_default();
        let i = self.len() - 1;
        self.id[i] = id;
        self.mass[i] = mass;
        self.pos[i] = pos;
        self.vel[i] = vel;
        self.u[i] = u;
        self.h[i] = h;
    }

    /// Re-orders every field by `perm`: slot `k` of the result holds old slot `perm[k]`.
    pub fn permute(&mut self, perm: &[usize]) {
        FieldSet::<D>::permute(self, perm);
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}
