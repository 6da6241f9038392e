//! Riemann solvers of the Godunov-type schemes, shared by the meshless particles and the grid:
//! the star-region pressure p* and contact speed u* of the one-dimensional Riemann problem
//! between two ideal-gas states (what meshless finite mass needs), and the full Godunov flux
//! through a face (the grid), each from the HLLC approximation or from the exact solution of
//! `analysis::riemann`; and the same for an isothermal gas (HLLC in its gamma = 1 limit, or
//! the exact solution of `analysis::riemann_isothermal`).

use serde::{Deserialize, Serialize};

use crate::analysis::riemann::{PrimitiveState, RiemannProblem};
use crate::analysis::riemann_isothermal::{IsothermalRiemann, IsothermalState};
use crate::math::Vector;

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

/// HLLC's wave speeds as offsets from the states' own velocities, (a_L, a_R) with
/// S_L = u_L - a_L and S_R = u_R + a_R: a_K = c_K q_K with
/// q_K = sqrt(1 + (gamma+1)/(2 gamma) (p_pvrs/p_K - 1)) for p_pvrs > p_K, else 1 (Toro 2009
/// eqs. 10.67-10.69, p_pvrs the primitive-variable estimate of eq. 9.20 floored at zero).
/// Where that estimate is so low that the two speeds cross (two strong colliding shocks,
/// Toro's test 5) the bounds of Davis (1988), min/max of u_K -+ c_K, stand in. The offsets make
/// rho_K (S_K - u_K) exact, so a face between mirrored states has S* = 0 exactly (no mass or
/// energy through a reflecting wall).
#[inline(always)]
fn wave_speeds(l: &FaceState, r: &FaceState, gamma: f64) -> (f64, f64) {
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
    let (a_l, a_r) = (l.c * q(l.p), r.c * q(r.p));
    if l.u - a_l < r.u + a_r {
        (a_l, a_r)
    } else {
        let s_l = (l.u - l.c).min(r.u - r.c);
        let s_r = (l.u + l.c).max(r.u + r.c);
        (l.u - s_l, s_r - r.u)
    }
}

/// The contact speed S* (Toro 2009 eq. 10.70) and the mass fluxes m_K = rho_K (S_K - u_K)
/// through the two waves, from the offsets of `wave_speeds`.
#[inline(always)]
fn contact(l: &FaceState, r: &FaceState, a_l: f64, a_r: f64) -> (f64, f64, f64) {
    let m_l = -l.rho * a_l;
    let m_r = r.rho * a_r;
    let s_star = (r.p - l.p + m_l * l.u - m_r * r.u) / (m_l - m_r);
    (s_star, m_l, m_r)
}

/// p* and S* by HLLC: the wave speeds of `wave_speeds`, the contact speed of Toro (2009)
/// eq. 10.70 and p* = p_K + rho_K (S_K - u_K)(S* - u_K) (eq. 10.36), which is the same from
/// either side; the mean of the two is taken so that swapping the sides (with u -> -u) gives
/// the same p* and the opposite S* to round-off. p* is floored at zero. (For Sod's initial
/// states p* = 0.278 and S* = 0.610 against the exact 0.303 and 0.927: HLLC's star state is the
/// integral average between its wave speeds, not the exact one.)
#[inline(always)]
pub fn hllc_star(l: &FaceState, r: &FaceState, gamma: f64) -> Star {
    let (a_l, a_r) = wave_speeds(l, r, gamma);
    let (s_star, m_l, m_r) = contact(l, r, a_l, a_r);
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

/// Density, velocity and pressure of a cell or face state in `D` dimensions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Primitive<const D: usize> {
    pub rho: f64,
    pub v: Vector<D>,
    pub p: f64,
}

/// The flux of mass, momentum and total energy density through a unit face.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flux<const D: usize> {
    pub mass: f64,
    pub momentum: Vector<D>,
    pub energy: f64,
}

impl<const D: usize> Primitive<D> {
    /// Total energy per volume, rho v^2/2 + P/(gamma - 1).
    #[inline(always)]
    pub fn energy_density(&self, gamma: f64) -> f64 {
        0.5 * self.rho * self.v.norm2() + self.p / (gamma - 1.0)
    }

    /// The physical flux through a face of unit normal `n` (Toro 2009 eq. 3.2 along n).
    #[inline(always)]
    pub fn flux(&self, n: &Vector<D>, gamma: f64) -> Flux<D> {
        let un = self.v.dot(n);
        Flux {
            mass: self.rho * un,
            momentum: self.v * (self.rho * un) + *n * self.p,
            energy: (self.energy_density(gamma) + self.p) * un,
        }
    }

    fn face_state(&self, n: &Vector<D>, gamma: f64) -> FaceState {
        FaceState {
            rho: self.rho,
            u: self.v.dot(n),
            p: self.p,
            c: (gamma * self.p / self.rho).sqrt(),
        }
    }
}

/// The HLLC flux through a face of unit normal `n` at rest, left state `l` on the side `n`
/// points away from (Toro 2009 sec. 10.4), with the wave speeds of `wave_speeds`. In the star
/// regions the flux is written as F(U*_K) = S* U*_K + (0, p*_K n, p*_K S*) with
/// U*_K = m_K / (S_K - S*) (1, v_K + (S* - u_K) n, E_K / rho_K + (S* - u_K)(S* + p_K / (rho_K
/// (S_K - u_K)))) and p*_K = p_K + m_K (S* - u_K) (eqs. 10.36, 10.39), which equals
/// F_K + S_K (U*_K - U_K) (eq. 10.38) and carries no mass or energy when S* = 0.
#[inline(always)]
pub fn hllc_flux<const D: usize>(
    l: &Primitive<D>,
    r: &Primitive<D>,
    n: &Vector<D>,
    gamma: f64,
) -> Flux<D> {
    let (fl, fr) = (l.face_state(n, gamma), r.face_state(n, gamma));
    let (a_l, a_r) = wave_speeds(&fl, &fr, gamma);
    if fl.u - a_l >= 0.0 {
        return l.flux(n, gamma);
    }
    if fr.u + a_r <= 0.0 {
        return r.flux(n, gamma);
    }
    let (s_star, m_l, m_r) = contact(&fl, &fr, a_l, a_r);
    let star = |w: &Primitive<D>, f: &FaceState, s: f64, m: f64| {
        let factor = m / (s - s_star);
        let e = w.energy_density(gamma);
        let du = s_star - f.u;
        let p_star = f.p + m * du;
        let e_star = factor * (e / w.rho + du * (s_star + f.p / m));
        Flux {
            mass: factor * s_star,
            momentum: (w.v + *n * du) * (factor * s_star) + *n * p_star,
            energy: (e_star + p_star) * s_star,
        }
    };
    if s_star >= 0.0 {
        star(l, &fl, fl.u - a_l, m_l)
    } else {
        star(r, &fr, fr.u + a_r, m_r)
    }
}

/// The Godunov flux of the exact solution sampled on the face (x/t = 0; Toro 2009 sec. 4.5),
/// the tangential velocity taken from the upwind side of the contact. Where the states would
/// open a vacuum the HLLC flux stands in.
pub fn exact_flux<const D: usize>(
    l: &Primitive<D>,
    r: &Primitive<D>,
    n: &Vector<D>,
    gamma: f64,
) -> Flux<D> {
    let (ul, ur) = (l.v.dot(n), r.v.dot(n));
    let left = PrimitiveState::new(l.rho, ul, l.p);
    let right = PrimitiveState::new(r.rho, ur, r.p);
    let Ok(problem) = RiemannProblem::new(left, right, gamma) else {
        return hllc_flux(l, r, n, gamma);
    };
    let w = problem.sample(0.0);
    let (_, u_star) = problem.star();
    let upwind = if u_star >= 0.0 { l } else { r };
    let tangential = upwind.v - *n * upwind.v.dot(n);
    Primitive {
        rho: w.density,
        v: tangential + *n * w.velocity,
        p: w.pressure,
    }
    .flux(n, gamma)
}

impl RiemannSolverKind {
    /// p* and u* between two states of an isothermal gas of sound speed `c` (P = c^2 rho,
    /// the states' `c` equal to it): HLLC with gamma = 1, where its wave-speed estimates
    /// become the isothermal ones (Toro 2009 eq. 10.67 with (gamma + 1)/(2 gamma) = 1), or
    /// p* = c^2 rho* of the exact isothermal solution. Where the exact solution fails (a
    /// vacuum), HLLC stands in.
    #[inline(always)]
    pub fn isothermal_star(self, l: &FaceState, r: &FaceState, c: f64) -> Star {
        match self {
            RiemannSolverKind::Hllc => hllc_star(l, r, 1.0),
            RiemannSolverKind::Exact => {
                match IsothermalRiemann::new(
                    IsothermalState::new(l.rho, l.u),
                    IsothermalState::new(r.rho, r.u),
                    c,
                ) {
                    Ok(problem) => {
                        let (rho, velocity) = problem.star();
                        Star {
                            pressure: c * c * rho,
                            velocity,
                        }
                    }
                    Err(_) => hllc_star(l, r, 1.0),
                }
            }
        }
    }

    /// The face flux of mass and momentum of an isothermal gas of sound speed `c`, as
    /// `isothermal_star` (HLLC with gamma = 1, or the exact isothermal solution sampled on
    /// the face); there is no energy equation, and the energy flux is zero.
    #[inline(always)]
    pub fn isothermal_flux<const D: usize>(
        self,
        l: &Primitive<D>,
        r: &Primitive<D>,
        n: &Vector<D>,
        c: f64,
    ) -> Flux<D> {
        let flux = match self {
            RiemannSolverKind::Hllc => hllc_flux(l, r, n, 1.0),
            RiemannSolverKind::Exact => {
                let (ul, ur) = (l.v.dot(n), r.v.dot(n));
                match IsothermalRiemann::new(
                    IsothermalState::new(l.rho, ul),
                    IsothermalState::new(r.rho, ur),
                    c,
                ) {
                    Ok(problem) => {
                        let w = problem.sample(0.0);
                        let upwind = if problem.star().1 >= 0.0 { l } else { r };
                        let tangential = upwind.v - *n * upwind.v.dot(n);
                        Primitive {
                            rho: w.density,
                            v: tangential + *n * w.velocity,
                            p: w.pressure,
                        }
                        .flux(n, 1.0)
                    }
                    Err(_) => hllc_flux(l, r, n, 1.0),
                }
            }
        };
        Flux {
            energy: 0.0,
            ..flux
        }
    }

    /// The face flux of this solver.
    #[inline(always)]
    pub fn flux<const D: usize>(
        self,
        l: &Primitive<D>,
        r: &Primitive<D>,
        n: &Vector<D>,
        gamma: f64,
    ) -> Flux<D> {
        match self {
            RiemannSolverKind::Hllc => hllc_flux(l, r, n, gamma),
            RiemannSolverKind::Exact => exact_flux(l, r, n, gamma),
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

    /// HLLC's star state on Toro's tests 1-5 initial data (Toro 2009 table 4.1): the contact
    /// lies between the two wave speeds in each (test 5 needs the Davis fallback); on Sod the
    /// formulas give p* = 0.27792, S* = 0.61027 (by hand from eqs. 10.67-10.70), 8% below the
    /// exact p* = 0.30313.
    #[test]
    fn hllc_star_region_orders_the_waves_and_is_near_exact_on_sod() {
        let g = 1.4;
        let cases = [
            (state(1.0, 0.0, 1.0, g), state(0.125, 0.0, 0.1, g)),
            (state(1.0, -2.0, 0.4, g), state(1.0, 2.0, 0.4, g)),
            (state(1.0, 0.0, 1000.0, g), state(1.0, 0.0, 0.01, g)),
            (
                state(5.99924, 19.5975, 460.894, g),
                state(5.99242, -6.19633, 46.095, g),
            ),
        ];
        for (l, r) in cases {
            let (a_l, a_r) = wave_speeds(&l, &r, g);
            let (s_l, s_r) = (l.u - a_l, r.u + a_r);
            let h = hllc_star(&l, &r, g);
            assert!(s_l < h.velocity && h.velocity < s_r, "{s_l} {h:?} {s_r}");
            assert!(h.pressure >= 0.0);
        }
        let (l, r) = cases[0];
        let h = hllc_star(&l, &r, g);
        assert!((h.pressure - 0.277_92).abs() < 1e-5, "{h:?}");
        assert!((h.velocity - 0.610_27).abs() < 1e-5, "{h:?}");
        let e = exact_star(&l, &r, g);
        assert!((h.pressure / e.pressure - 1.0).abs() < 0.1);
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

    /// The isothermal star state of the tube rho 1 | 0.25 at rest, c = 1: the exact one is
    /// rho* = 0.49662, u* = 0.69992 (`analysis::riemann_isothermal`), so p* = c^2 rho*; HLLC in
    /// its gamma = 1 limit gives p* = 0.4625 and S* = 0.5375 (its integral average, as on Sod
    /// in the test above); the mirrored problem gives the mirrored star; the flux carries no
    /// energy.
    #[test]
    fn isothermal_star_and_flux() {
        let l = state(1.0, 0.0, 1.0, 1.0);
        let r = state(0.25, 0.0, 0.25, 1.0);
        let e = RiemannSolverKind::Exact.isothermal_star(&l, &r, 1.0);
        assert!((e.pressure - 0.496_62).abs() < 1e-5, "{e:?}");
        assert!((e.velocity - 0.699_92).abs() < 1e-5, "{e:?}");
        let h = RiemannSolverKind::Hllc.isothermal_star(&l, &r, 1.0);
        assert!((h.pressure / e.pressure - 1.0).abs() < 0.1, "{h:?}");
        assert!((h.velocity / e.velocity - 1.0).abs() < 0.25, "{h:?}");
        for solver in [RiemannSolverKind::Hllc, RiemannSolverKind::Exact] {
            let a = solver.isothermal_star(&l, &r, 1.0);
            let b = solver.isothermal_star(
                &FaceState { u: -r.u, ..r },
                &FaceState { u: -l.u, ..l },
                1.0,
            );
            assert!((a.pressure - b.pressure).abs() <= 1e-14 * a.pressure);
            assert!((a.velocity + b.velocity).abs() <= 1e-14);
            let n = Vector::<2>::from_slice(&[1.0, 0.0]);
            let f = solver.isothermal_flux(
                &Primitive {
                    rho: 1.0,
                    v: Vector::zero(),
                    p: 1.0,
                },
                &Primitive {
                    rho: 0.25,
                    v: Vector::zero(),
                    p: 0.25,
                },
                &n,
                1.0,
            );
            assert_eq!(f.energy, 0.0);
            assert!(
                f.mass > 0.0 && f.mass.is_finite() && f.momentum.is_finite(),
                "{f:?}"
            );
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

    fn mirror_of(u: f64, w: &Primitive<2>) -> Primitive<2> {
        Primitive {
            v: Vector([-u, w.v[1]]),
            ..*w
        }
    }

    /// Equal states give the physical flux; on Sod's initial face the two solvers' mass and
    /// energy fluxes agree to 3% and 5%.
    #[test]
    fn fluxes_reduce_to_the_physical_flux_and_agree_on_sod() {
        let g = 1.4;
        let n = Vector::<2>([1.0, 0.0]);
        let w = Primitive {
            rho: 1.2,
            v: Vector([0.3, -0.7]),
            p: 0.9,
        };
        for solver in [RiemannSolverKind::Hllc, RiemannSolverKind::Exact] {
            let f = solver.flux(&w, &w, &n, g);
            let e = w.flux(&n, g);
            assert!((f.mass - e.mass).abs() < 1e-14);
            assert!((f.momentum - e.momentum).norm() < 1e-14);
            assert!((f.energy - e.energy).abs() < 1e-14);
        }
        let l = Primitive {
            rho: 1.0,
            v: Vector([0.0, 0.2]),
            p: 1.0,
        };
        let r = Primitive {
            rho: 0.125,
            v: Vector([0.0, -0.1]),
            p: 0.1,
        };
        let a = hllc_flux(&l, &r, &n, g);
        let b = exact_flux(&l, &r, &n, g);
        // Measured: mass 0.4026 against 0.3954, energy 1.126 against 1.162; the normal
        // momentum flux differs more (0.524 against 0.670), HLLC's star state being the
        // average one (`hllc_star`). The grid's Sod test shows both solvers converge alike.
        assert!((a.mass / b.mass - 1.0).abs() < 0.03, "{a:?} {b:?}");
        assert!((a.energy / b.energy - 1.0).abs() < 0.05, "{a:?} {b:?}");
        // A wall: the state against its mirror image passes no mass or energy, exactly.
        let mirror = Primitive {
            v: Vector([-l.v[0], l.v[1]]),
            ..l
        };
        let w = hllc_flux(
            &Primitive {
                v: Vector([0.7, 0.2]),
                ..l
            },
            &mirror_of(0.7, &l),
            &n,
            g,
        );
        assert_eq!((w.mass, w.energy), (0.0, 0.0), "{w:?}");
        assert_eq!(hllc_flux(&l, &mirror, &n, g).mass, 0.0);
        // The contact moves right: both carry the left tangential velocity.
        assert!((a.momentum[1] / a.mass - 0.2).abs() < 1e-12);
        assert!((b.momentum[1] / b.mass - 0.2).abs() < 1e-12);
    }
}
