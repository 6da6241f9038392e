//! The global-timestep integrators of `time.integrator`. Each is one function that moves every
//! particle through one step of size dt; `Simulation::advance` picks one per step (a single
//! `match`, not per particle).
//!
//! Notation: x, v, u are position, velocity and specific internal energy; a = a(x, v, u) and
//! u' = du/dt(x, v, u) come from one force evaluation (density loop, hydro forces, gravity).
//! The hydro forces depend on v (viscosity) and u (pressure), so every force evaluation is made
//! with v and u predicted to the time of the positions it sees.
//!
//! Mirror walls: a particle reflected during a drift has its velocity and stored acceleration
//! (and the saved start-of-step acceleration) flipped on that axis, so the rest of the step
//! continues in the reflected frame.

use super::Simulation;
use crate::error::Result;
use crate::hydro::{Hydrodynamics, Motion};
use crate::particles::FieldSet;

impl<const D: usize, S: Hydrodynamics<D>> Simulation<D, S> {
    /// Kick-drift-kick leapfrog (Quinn et al. 1997; Springel 2005 sec. 4):
    ///   v_{n+1/2} = v_n + a_n dt/2,   x_{n+1} = x_n + v_{n+1/2} dt,
    ///   a_{n+1} = a(x_{n+1}, v*, u*) with v* = v_{n+1/2} + a_n dt/2, u* likewise,
    ///   v_{n+1} = v_{n+1/2} + a_{n+1} dt/2,
    /// and u the same way. Symplectic for velocity-independent forces at fixed dt: the energy
    /// error of an orbit stays bounded. One force evaluation per step. Schemes with mass fluxes
    /// kick m and m v the same way (`Hydrodynamics::kick_momentum`), with the force evaluated
    /// at the predicted mass.
    pub(crate) fn step_leapfrog_kdk(&mut self, dt: f64) -> Result<()> {
        let n = self.parts.len();
        let evolve_u = self.evolves_energy();
        self.half.resize(n);
        let b = self.boundary;
        let p = &mut self.parts;
        for i in 0..n {
            let start = Motion {
                mass: p.mass[i],
                vel: p.vel[i],
            };
            let half = self.scheme.kick_momentum(p, i, &start, 0.5 * dt);
            let mut vh = half.vel;
            self.half.u_half[i] = if evolve_u {
                self.scheme
                    .kick_energy(p, i, p.u[i], &start, &half, 0.5 * dt)
            } else {
                p.u[i]
            };
            p.pos[i] += vh * dt;
            // Predicted h from dh/dt = h div v / D (continuity with h ~ rho^(-1/D)): the
            // start of the next h-rho solve, a Newton step or two from convergence.
            p.h[i] *= (p.div_v[i] * dt / D as f64).exp();
            b.apply_reflecting(&mut p.pos[i], &mut vh, &mut p.acc[i], None);
            self.half.vel_half[i] = vh;
            let half = Motion {
                mass: half.mass,
                vel: vh,
            };
            let predicted = self.scheme.kick_momentum(p, i, &half, 0.5 * dt);
            p.vel[i] = predicted.vel;
            if S::MASS_FLUX {
                self.half.mass_half[i] = half.mass;
                p.mass[i] = predicted.mass;
            }
            if evolve_u {
                p.u[i] = self.half.u_half[i] + p.du_dt[i] * (0.5 * dt);
            }
        }
        self.time += dt;
        self.step += 1;
        self.compute_forces()?;
        let p = &mut self.parts;
        for i in 0..n {
            let half = Motion {
                mass: if S::MASS_FLUX {
                    self.half.mass_half[i]
                } else {
                    p.mass[i]
                },
                vel: self.half.vel_half[i],
            };
            let end = self.scheme.kick_momentum(p, i, &half, 0.5 * dt);
            p.vel[i] = end.vel;
            if evolve_u {
                p.u[i] = self
                    .scheme
                    .kick_energy(p, i, self.half.u_half[i], &half, &end, 0.5 * dt);
            }
            if S::MASS_FLUX {
                p.mass[i] = end.mass;
            }
        }
        Ok(())
    }

    /// Drift-kick-drift leapfrog (Hockney & Eastwood 1988; Springel 2005 sec. 4, the "DKD"
    /// variant):
    ///   x_{n+1/2} = x_n + v_n dt/2,
    ///   a_{n+1/2} = a(x_{n+1/2}, v_n + a_n dt/2, u_n + u'_n dt/2),
    ///   v_{n+1} = v_n + a_{n+1/2} dt,   x_{n+1} = x_{n+1/2} + v_{n+1} dt/2,
    /// and u_{n+1} = u_n + u'_{n+1/2} dt. One force evaluation per step, at the mid-point: after
    /// the step, density, pressure, accelerations and the potential are those of the mid-point
    /// (the next step's mid-point velocity prediction uses that acceleration).
    pub(crate) fn step_leapfrog_dkd(&mut self, dt: f64) -> Result<()> {
        let n = self.parts.len();
        let evolve_u = self.evolves_energy();
        self.half.resize(n);
        let b = self.boundary;
        let p = &mut self.parts;
        for i in 0..n {
            let mut v = p.vel[i];
            p.pos[i] += v * (0.5 * dt);
            p.h[i] *= (p.div_v[i] * dt / D as f64).exp();
            b.apply_reflecting(&mut p.pos[i], &mut v, &mut p.acc[i], None);
            // v_n and u_n, kept for the kick; the force sees them predicted to the mid-point.
            self.half.vel_half[i] = v;
            self.half.u_half[i] = p.u[i];
            p.vel[i] = v + p.acc[i] * (0.5 * dt);
            if evolve_u {
                p.u[i] += p.du_dt[i] * (0.5 * dt);
            }
        }
        self.time += dt;
        self.step += 1;
        self.compute_forces()?;
        let p = &mut self.parts;
        for i in 0..n {
            let mut v = self.half.vel_half[i] + p.acc[i] * dt;
            p.pos[i] += v * (0.5 * dt);
            b.apply_reflecting(&mut p.pos[i], &mut v, &mut p.acc[i], None);
            p.vel[i] = v;
            if evolve_u {
                p.u[i] = self.half.u_half[i] + p.du_dt[i] * dt;
            }
        }
        Ok(())
    }

    /// Second-order Runge-Kutta, Heun's method (Press et al. 2007 sec. 17.1; the lecture's
    /// "RK2"), for y = (x, v, u) with dy/dt = f(y) = (v, a, u'):
    ///   y* = y_n + f(y_n) dt,   y_{n+1} = y_n + [f(y_n) + f(y*)] dt/2,
    /// i.e. x* = x_n + v_n dt, v* = v_n + a_n dt, u* = u_n + u'_n dt, then
    ///   x_{n+1} = x* + a_n dt^2/2,  v_{n+1} = v* + (a* - a_n) dt/2,  u_{n+1} = u* + (u'* - u'_n) dt/2.
    /// Two force evaluations per step (at y* and at y_{n+1}, which the next step reuses as
    /// f(y_n)). Not symplectic: orbits drift in energy.
    pub(crate) fn step_rk2(&mut self, dt: f64) -> Result<()> {
        self.predict_euler(dt, false);
        self.time += dt;
        self.step += 1;
        self.compute_forces()?;
        self.correct_trapezoid(dt, true);
        self.compute_forces()
    }

    /// Second-order predictor-corrector with one force evaluation per step (the lecture's third
    /// integrator; as in SEREN, Hubber et al. 2011):
    ///   predict  x* = x_n + v_n dt + a_n dt^2/2,  v* = v_n + a_n dt,  u* = u_n + u'_n dt,
    ///   evaluate a* = a(x*, v*, u*), u'*,
    ///   correct  v_{n+1} = v_n + (a_n + a*) dt/2,  x_{n+1} = x_n + (v_n + v_{n+1}) dt/2
    ///            (= x* + (a* - a_n) dt^2/4),  u_{n+1} = u_n + (u'_n + u'*) dt/2,
    /// and a_{n+1} = a*, u'_{n+1} = u'* (the forces at the predicted state stand in for those at
    /// the corrected one, an O(dt^3) difference).
    pub(crate) fn step_predictor_corrector(&mut self, dt: f64) -> Result<()> {
        self.predict_euler(dt, true);
        self.time += dt;
        self.step += 1;
        self.compute_forces()?;
        self.correct_trapezoid(dt, false);
        Ok(())
    }

    /// The predictor shared by RK2 and the predictor-corrector: saves a_n and u'_n, then
    /// x* = x_n + v_n dt (+ a_n dt^2/2 with `quadratic`), v* = v_n + a_n dt, u* = u_n + u'_n dt.
    fn predict_euler(&mut self, dt: f64, quadratic: bool) {
        let n = self.parts.len();
        let evolve_u = self.evolves_energy();
        let b = self.boundary;
        let p = &mut self.parts;
        self.acc_start.clear();
        self.acc_start.extend_from_slice(&p.acc);
        self.du_start.clear();
        self.du_start.extend_from_slice(&p.du_dt);
        for i in 0..n {
            let a = p.acc[i];
            let mut dx = p.vel[i] * dt;
            if quadratic {
                dx += a * (0.5 * dt * dt);
            }
            p.pos[i] += dx;
            p.h[i] *= (p.div_v[i] * dt / D as f64).exp();
            let mut v = p.vel[i] + a * dt;
            b.apply_reflecting(
                &mut p.pos[i],
                &mut v,
                &mut p.acc[i],
                Some(&mut self.acc_start[i]),
            );
            p.vel[i] = v;
            if evolve_u {
                p.u[i] += p.du_dt[i] * dt;
            }
        }
    }

    /// The trapezoidal corrector on the predicted state (x*, v*, u*) with a* = `parts.acc`:
    ///   v += (a* - a_n) dt/2,   u += (u'* - u'_n) dt/2,
    /// and x += a_n dt^2/2 for Heun (`heun`; its x* had no a_n term) or x += (a* - a_n) dt^2/4
    /// for the predictor-corrector.
    fn correct_trapezoid(&mut self, dt: f64, heun: bool) {
        let n = self.parts.len();
        let evolve_u = self.evolves_energy();
        let b = self.boundary;
        let p = &mut self.parts;
        for i in 0..n {
            let (a0, a1) = (self.acc_start[i], p.acc[i]);
            let dx = if heun {
                a0 * (0.5 * dt * dt)
            } else {
                (a1 - a0) * (0.25 * dt * dt)
            };
            p.pos[i] += dx;
            let mut v = p.vel[i] + (a1 - a0) * (0.5 * dt);
            b.apply_reflecting(&mut p.pos[i], &mut v, &mut p.acc[i], None);
            p.vel[i] = v;
            if evolve_u {
                p.u[i] += (p.du_dt[i] - self.du_start[i]) * (0.5 * dt);
            }
        }
    }
}
