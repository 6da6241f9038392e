//! Riemann solvers for the fluxes of the Godunov-type schemes (the meshless schemes here; the
//! grid solver is to share them): the star-region pressure p* and contact speed u* of the
//! one-dimensional Riemann problem between two ideal-gas states, from the HLLC approximation
//! or from the exact solution of `analysis::riemann`.

use serde::{Deserialize, Serialize};

use crate::analysis::riemann::{PrimitiveState, RiemannProblem};

/// `hydro.riemann_solver`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum RiemannSolverKind {
    /// Harten-Lax-van Leer-Contact (Toro, Spruce & Speares 1994) with the pressure-based wave
    /// speed estimates of Toro (2009) sec. 10.6.
    #[default]
    Hllc,
    /// The exact solution (Toro 2009 ch. 4), iterated to 1e-14 in p*: several times the cost.
    Exact,
}

/// One side of a face: density, normal velocity (in the face's frame), pressure, sound speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceState {
    pub rho: f64,
    pub u: f64,
    pub p: f64,
    pub c: f64,
}

/// The star region: its pressure p* and the contact's speed u* (= S* of HLLC).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Star {
    pub pressure: f64,
    pub velocity: f64,
}

/// p* and S* by HLLC: wave speeds S_L = u_L - c_L q_L, S_R = u_R + c_R q_R with
/// q_K = sqrt(1 + (gamma+1)/(2 gamma) (p_pvrs/p_K - 1)) for p_pvrs > p_K, else 1 (Toro 2009
/// eqs. 10.67-10.69, p_pvrs from the primitive-variable linearisation eq. 9.20), the contact
/// speed of eq. 10.70 and p* = p_K + rho_K (S_K - u_K)(S* - u_K) (eq. 10.36), which is the same
/// from either side; the mean of the two is taken so that swapping the sides (with u -> -u)
/// gives the same p* and the opposite S* to round-off. p* is floored at zero.
#[inline(always)]
pub fn hllc_star(l: &FaceState, r: &FaceState, gamma: f64) -> Star {
    let rho_bar = 0.5 * (l.rho + r.rho);
    let c_bar = 0.5 * (l.c + r.c);
    let p_pvrs = (0.5 * (l.p + r.p) - 0.5 * (r.u - l.u) * rho_bar * c_bar).max(0.0);
    let g = (gamma + 1.0) / (2.0 * gamma);
    let q = |pk: f64| {
        if p_pvrs <= pk {
            1.0
        } else {
            (1.0 + g * (p_pvrs / pk - 1.0)).sqrt()
        }
    };
    let s_l = l.u - l.c * q(l.p);
    let s_r = r.u + r.c * q(r.p);
    let m_l = l.rho * (s_l - l.u);
    let m_r = r.rho * (s_r - r.u);
    let s_star = (r.p - l.p + m_l * l.u - m_r * r.u) / (m_l - m_r);
    let p_star = 0.5 * (l.p + m_l * (s_star - l.u) + r.p + m_r * (s_star - r.u));
    Star {
        pressure: p_star.max(0.0),
        velocity: s_star,
    }
}

/// p* and u* of the exact solution; where the states would open a vacuum (Toro 2009 eq. 4.40)
/// p* = 0 and u* is HLLC's contact speed.
pub fn exact_star(l: &FaceState, r: &FaceState, gamma: f64) -> Star {
    let left = PrimitiveState::new(l.rho, l.u, l.p);
    let right = PrimitiveState::new(r.rho, r.u, r.p);
    match RiemannProblem::new(left, right, gamma) {
        Ok(problem) => {
            let (pressure, velocity) = problem.star();
            Star { pressure, velocity }
        }
        Err(_) => Star {
            pressure: 0.0,
            velocity: hllc_star(l, r, gamma).velocity,
        },
    }
}

impl RiemannSolverKind {
    #[inline(always)]
    pub fn star(self, l: &FaceState, r: &FaceState, gamma: f64) -> Star {
        match self {
            RiemannSolverKind::Hllc => hllc_star(l, r, gamma),
            RiemannSolverKind::Exact => exact_star(l, r, gamma),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(rho: f64, u: f64, p: f64, gamma: f64) -> FaceState {
        FaceState {
            rho,
            u,
            p,
            c: (gamma * p / rho).sqrt(),
        }
    }

    /// HLLC's p* and u* against the exact ones on Toro's tests 1-5 (Toro 2009 table 4.1/4.2):
    /// within 15% in p* and 0.2 c_max in u* where both waves are not too strong, and exact for
    /// a symmetric problem's u* = 0.
    #[test]
    fn hllc_star_region_is_close_to_the_exact_one() {
        let g = 1.4;
        let cases = [
            (state(1.0, 0.0, 1.0, g), state(0.125, 0.0, 0.1, g), 0.15),
            (state(1.0, -2.0, 0.4, g), state(1.0, 2.0, 0.4, g), 0.5),
            (state(1.0, 0.0, 1000.0, g), state(1.0, 0.0, 0.01, g), 0.3),
            (
                state(5.99924, 19.5975, 460.894, g),
                state(5.99242, -6.19633, 46.095, g),
                0.1,
            ),
        ];
        for (l, r, tol) in cases {
            let h = hllc_star(&l, &r, g);
            let e = exact_star(&l, &r, g);
            let c = l.c.max(r.c);
            assert!(
                (h.pressure - e.pressure).abs() <= tol * e.pressure.max(1e-3),
                "p*: hllc {} exact {}",
                h.pressure,
                e.pressure
            );
            assert!(
                (h.velocity - e.velocity).abs() <= 0.2 * c,
                "u*: hllc {} exact {}",
                h.velocity,
                e.velocity
            );
        }
        let sym = hllc_star(&state(1.0, 1.0, 1.0, g), &state(1.0, -1.0, 1.0, g), g);
        assert!(sym.velocity.abs() < 1e-15);
    }

    /// Swapping the sides and reversing the velocities mirrors the solution to round-off, so
    /// that the pair fluxes computed from both particles cancel.
    #[test]
    fn mirrored_problems_give_mirrored_stars() {
        let g = 5.0 / 3.0;
        let l = state(1.3, 0.2, 0.7, g);
        let r = state(0.4, -0.5, 0.2, g);
        let lm = FaceState { u: -r.u, ..r };
        let rm = FaceState { u: -l.u, ..l };
        for solver in [RiemannSolverKind::Hllc, RiemannSolverKind::Exact] {
            let a = solver.star(&l, &r, g);
            let b = solver.star(&lm, &rm, g);
            assert!((a.pressure - b.pressure).abs() <= 1e-14 * a.pressure);
            assert!((a.velocity + b.velocity).abs() <= 1e-14);
        }
    }

    /// Two states that open a vacuum: zero pressure, not NaN.
    #[test]
    fn vacuum_gives_zero_pressure() {
        let g = 1.4;
        let l = state(1.0, -10.0, 0.1, g);
        let r = state(1.0, 10.0, 0.1, g);
        for solver in [RiemannSolverKind::Hllc, RiemannSolverKind::Exact] {
            let s = solver.star(&l, &r, g);
            assert_eq!(s.pressure, 0.0);
            assert!(s.velocity.is_finite());
        }
    }
}
