//! The grid's initial state: the `[ics]` problems that have a pointwise description, sampled
//! at the cell centres.

use crate::analysis::gresho::{gresho_pressure, gresho_v_phi};
use crate::hydro::riemann::Primitive;
use crate::ics;
use crate::math::Vector;

/// A function from position to primitive state.
pub type InitialState<const D: usize> = Box<dyn Fn(&Vector<D>) -> Primitive<D> + Sync>;

/// The `[ics]` kinds a grid run can start from.
pub const GRID_ICS: &[&str] = &["shock_tube", "lattice", "soundwave", "gresho", "khi"];

fn velocity<const D: usize>(v: &[f64]) -> Vector<D> {
    Vector::from_fn(|k| v.get(k).copied().unwrap_or(0.0))
}

/// The state `ics` describes at each point of the box [lo, hi], or the reason it has none.
pub fn initial_state<const D: usize>(
    ics: &ics::Params,
    gamma: f64,
    lo: Vector<D>,
    hi: Vector<D>,
) -> Result<InitialState<D>, String> {
    match ics {
        ics::Params::ShockTube(t) => {
            let side = |s: &ics::FluidState| Primitive {
                rho: s.density,
                v: velocity::<D>(&s.velocity),
                p: s.pressure,
            };
            let (l, r, x0) = (side(&t.left), side(&t.right), t.interface);
            Ok(Box::new(move |x| if x[0] < x0 { l } else { r }))
        }
        ics::Params::Khi(k) if D == 2 => {
            // McNally et al. (2012) eqs. 1-5 at the cell centre: the smoothed layers of rho and
            // v_x, the seed v_y = A sin(2 pi n x / Lx), uniform pressure.
            let k = k.clone();
            let (lx, ly) = (hi[0] - lo[0], hi[1] - lo[1]);
            let wavenumber = 2.0 * std::f64::consts::PI * k.mode as f64 / lx;
            Ok(Box::new(move |x| {
                let y = x[1] - lo[1];
                let mut v = Vector::zero();
                v[0] = k.v_x(y, ly);
                v[1] = k.perturbation * (wavenumber * (x[0] - lo[0])).sin();
                Primitive {
                    rho: k.rho(y, ly),
                    v,
                    p: k.pressure,
                }
            }))
        }
        ics::Params::Lattice(u) => {
            let w = Primitive {
                rho: u.density,
                v: velocity::<D>(&u.velocity),
                p: u.pressure,
            };
            Ok(Box::new(move |_| w))
        }
        ics::Params::Soundwave(s) => {
            // A travelling adiabatic wave: delta = A sin(k x), v = c delta,
            // P = P0 (1 + gamma delta) with P0 = rho0 c^2 / gamma (linear theory).
            let length = if s.wavelength > 0.0 {
                s.wavelength
            } else {
                hi[0] - lo[0]
            };
            let (rho0, c, a) = (s.density, s.sound_speed, s.amplitude);
            let p0 = rho0 * c * c / gamma;
            Ok(Box::new(move |x| {
                let d = a * (2.0 * std::f64::consts::PI * (x[0] - lo[0]) / length).sin();
                let mut v = Vector::zero();
                v[0] = c * d;
                Primitive {
                    rho: rho0 * (1.0 + d),
                    v,
                    p: p0 * (1.0 + gamma * d),
                }
            }))
        }
        ics::Params::Gresho(g) if D == 2 => {
            let centre: Vector<D> = if g.centre.is_empty() {
                (lo + hi) * 0.5
            } else {
                velocity::<D>(&g.centre)
            };
            let rho0 = g.density;
            Ok(Box::new(move |x| {
                let d = *x - centre;
                let r = d.norm();
                let vphi = gresho_v_phi(r);
                let mut v = Vector::zero();
                if r > 0.0 {
                    v[0] = -d[1] / r * vphi;
                    v[1] = d[0] / r * vphi;
                }
                Primitive {
                    rho: rho0,
                    v,
                    p: gresho_pressure(r, rho0),
                }
            }))
        }
        other => Err(format!(
            "\"{}\" has no grid initial state (a grid run starts from {})",
            other.kind(),
            GRID_ICS.join(", ")
        )),
    }
}
