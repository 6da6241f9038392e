//! The star store: point masses moved by the N-body integrator, a particle kind of their own
//! (snapshot group `PartType4`), declared in the field registry like the gas.

use crate::math::Vector;
use crate::particles::field::Units;

crate::field_set! {
    /// Stars in `D` dimensions: the Hermite integrator's state (position, velocity, and the
    /// acceleration and jerk of the last evaluation, which its predictor needs) and each star's
    /// wanted timestep, so that a restart continues the same step sequence.
    pub struct Stars<const D: usize> {
        /// Persistent identifiers (distinct from the gas ids).
        id: u64 = 0 => snapshot("ParticleIDs");
        /// Mass.
        mass: f64 = 0.0 => snapshot("Masses"), units(Units::MASS);
        /// Position.
        pos: Vector<D> = Vector::zero() => snapshot("Coordinates"), units(Units::LENGTH);
        /// Velocity.
        vel: Vector<D> = Vector::zero() => snapshot("Velocities"), units(Units::VELOCITY);
        /// Gravitational acceleration at the last evaluation.
        acc: Vector<D> = Vector::zero() => snapshot("Acceleration"), units(Units::ACCELERATION);
        /// Its time derivative, the jerk da/dt.
        jerk: Vector<D> = Vector::zero() => snapshot("Jerk"), units(Units::JERK);
        /// Gravitational potential at the last evaluation (star-star part).
        potential: f64 = 0.0 => snapshot("Potential"), units(Units::SPECIFIC_ENERGY);
        /// Acceleration by the gas at the last force evaluation (the kicks of the coupling).
        gas_acc: Vector<D> = Vector::zero() => units(Units::ACCELERATION);
        /// Potential of the gas at the star at the last force evaluation.
        gas_potential: f64 = 0.0 => units(Units::SPECIFIC_ENERGY);
        /// Accretion radius of a sink (0: a star that accretes nothing).
        radius: f64 = 0.0 => snapshot("SinkRadius"), units(Units::LENGTH);
        /// Angular momentum about its own centre carried by a sink: the spin of the gas it
        /// formed from and accreted (3D).
        spin: Vector<D> = Vector::zero() => snapshot("Spin"), units(Units::ANGULAR_MOMENTUM);
        /// When the sink formed (the start time for stars of `[stars]`).
        formation_time: f64 = 0.0 => snapshot("FormationTime"), units(Units::TIME);
        /// Gas mass accreted since formation (including the gas it formed from).
        accreted_mass: f64 = 0.0 => snapshot("AccretedMass"), units(Units::MASS);
        /// Mass accreted in the last step divided by its length.
        accretion_rate: f64 = 0.0 => snapshot("AccretionRate"), units(Units::MASS_RATE);
        /// The step the Aarseth criterion asked for at the end of the last step (0: not yet
        /// set; the start-up criterion is used).
        dt_wanted: f64 = 0.0 => snapshot("Timestep"), units(Units::TIME);
    }
}

impl<const D: usize> Stars<D> {
    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Appends a star at rest in the integrator's sense (no acceleration yet).
    pub fn push(&mut self, id: u64, mass: f64, pos: Vector<D>, vel: Vector<D>) {
        crate::particles::FieldSet::<D>::push_default(self);
        let i = self.len() - 1;
        self.id[i] = id;
        self.mass[i] = mass;
        self.pos[i] = pos;
        self.vel[i] = vel;
    }

    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Kinetic energy sum_i m_i v_i^2 / 2.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| 0.5 * self.mass[i] * self.vel[i].norm2())
            .sum()
    }

    /// Potential energy of the star-star pairs, 1/2 sum_i m_i phi_i, at the last evaluation.
    pub fn potential_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| 0.5 * self.mass[i] * self.potential[i])
            .sum()
    }

    /// Linear momentum sum_i m_i v_i, in three components.
    pub fn momentum(&self) -> [f64; 3] {
        let mut p = [0.0; 3];
        for i in 0..self.len() {
            let mv = (self.vel[i] * self.mass[i]).to_3d();
            for k in 0..3 {
                p[k] += mv[k];
            }
        }
        p
    }

    /// Angular momentum about the origin: sum_i m_i x_i cross v_i plus the sinks' spins.
    pub fn angular_momentum(&self) -> [f64; 3] {
        let mut l = [0.0; 3];
        for i in 0..self.len() {
            let c = self.pos[i].cross_3d(&(self.vel[i] * self.mass[i]));
            let s = self.spin[i].to_3d();
            for k in 0..3 {
                l[k] += c[k] + s[k];
            }
        }
        l
    }
}
