//! Direct summation of the stars' mutual gravity with its time derivative, what the Hermite
//! scheme needs at every evaluation. With r = x_j - x_i, v = v_j - v_i and Plummer softening
//! s^2 = r^2 + eps^2, the contribution of star j to star i is (Makino & Aarseth 1992)
//!   a_ij   = G m_j r / s^3,
//!   jerk_ij = G m_j [v / s^3 - 3 (r . v) r / s^5],
//!   phi_ij = -G m_j / s.
//! Cost N_active x N; each target's sum runs over the sources in one fixed order, so results do
//! not depend on the thread count.

use rayon::prelude::*;

use crate::math::Vector;

/// The acceleration, jerk and potential at one star.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AccJerk<const D: usize> {
    pub acc: Vector<D>,
    pub jerk: Vector<D>,
    pub potential: f64,
}

impl<const D: usize> Default for AccJerk<D> {
    fn default() -> Self {
        Self {
            acc: Vector::zero(),
            jerk: Vector::zero(),
            potential: 0.0,
        }
    }
}

/// Sources of the direct sum: positions and velocities (predicted to the evaluation time) and
/// masses of every star.
#[derive(Clone, Copy)]
pub struct Sources<'a, const D: usize> {
    pub pos: &'a [Vector<D>],
    pub vel: &'a [Vector<D>],
    pub mass: &'a [f64],
    /// G.
    pub g: f64,
    /// Plummer softening length squared.
    pub eps2: f64,
}

impl<const D: usize> Sources<'_, D> {
    /// The field at star `i` of the sources (its own term left out).
    #[inline]
    pub fn at(&self, i: usize) -> AccJerk<D> {
        let (xi, vi) = (self.pos[i], self.vel[i]);
        let mut out = AccJerk::default();
        for j in 0..self.pos.len() {
            if j == i {
                continue;
            }
            let r = self.pos[j] - xi;
            let v = self.vel[j] - vi;
            let s2 = r.norm2() + self.eps2;
            let inv_s = 1.0 / s2.sqrt();
            let inv_s2 = inv_s * inv_s;
            let gm_s3 = self.g * self.mass[j] * inv_s * inv_s2;
            let rv3 = 3.0 * r.dot(&v) * inv_s2;
            out.acc += r * gm_s3;
            out.jerk += (v - r * rv3) * gm_s3;
            out.potential -= self.g * self.mass[j] * inv_s;
        }
        out
    }

    /// The field at each of the stars `targets`, into `out` (same length).
    pub fn at_each(&self, targets: &[usize], out: &mut [AccJerk<D>]) {
        assert_eq!(targets.len(), out.len());
        // Below a few thousand pair terms a thread hand-off costs more than it saves.
        if targets.len() * self.pos.len() < 4096 {
            for (o, &i) in out.iter_mut().zip(targets) {
                *o = self.at(i);
            }
        } else {
            out.par_iter_mut()
                .zip(targets.par_iter())
                .for_each(|(o, &i)| *o = self.at(i));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The jerk is the time derivative of the acceleration along the motion: compare with a
    /// centred difference of a(x + v t).
    #[test]
    fn jerk_is_the_derivative_of_the_acceleration() {
        let pos = [
            Vector([0.1, -0.2, 0.3]),
            Vector([1.0, 0.4, -0.5]),
            Vector([-0.7, 0.9, 0.2]),
        ];
        let vel = [
            Vector([0.3, 0.1, -0.2]),
            Vector([-0.5, 0.2, 0.4]),
            Vector([0.1, -0.6, 0.3]),
        ];
        let mass = [1.0, 0.5, 2.0];
        let field = |t: f64| {
            let p: Vec<Vector<3>> = (0..3).map(|k| pos[k] + vel[k] * t).collect();
            Sources {
                pos: &p,
                vel: &vel,
                mass: &mass,
                g: 1.3,
                eps2: 0.01,
            }
            .at(0)
        };
        let h = 1e-5;
        let fd = (field(h).acc - field(-h).acc) / (2.0 * h);
        let jerk = field(0.0).jerk;
        for k in 0..3 {
            assert!(
                (fd[k] - jerk[k]).abs() < 1e-8 * jerk.norm(),
                "{fd:?} {jerk:?}"
            );
        }
        // Newton's third law for the pair sum: sum_i m_i a_i = 0.
        let p: Vec<Vector<3>> = pos.to_vec();
        let s = Sources {
            pos: &p,
            vel: &vel,
            mass: &mass,
            g: 1.3,
            eps2: 0.01,
        };
        let total = (0..3).fold(Vector::<3>::zero(), |t, i| t + s.at(i).acc * mass[i]);
        assert!(total.norm() < 1e-14, "{total:?}");
    }
}
