//! `ics.kind = "gresho"`: the Gresho & Chan (1990) vortex, a steady rotating flow in a 2D
//! periodic box, uniform density, with the pressure gradient balancing the centrifugal force
//! (profiles in [`crate::analysis::gresho`]). Every particle gets v = v_phi(r) e_phi and
//! u = P(r) / ((gamma - 1) rho0), with r measured from `centre` (default: the box centre).
//! The vortex (radius 0.4) must fit inside the box. Needs an adiabatic EOS.

use serde::{Deserialize, Serialize};

use super::{LatticeKind, box_volume, push_region, require_box, require_periodic};
use crate::analysis::gresho::{gresho_pressure, gresho_v_phi};
use crate::boundary;
use crate::config::{Invalid, check};
use crate::eos::{self, Eos};
use crate::math::Vector;
use crate::particles::Particles;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Uniform density rho0 (the pressure scales with it).
    pub density: f64,
    /// Particles along x across the box.
    pub resolution: usize,
    pub lattice: LatticeKind,
    /// Vortex centre; empty = box centre.
    pub centre: Vec<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 1.0,
            resolution: 64,
            lattice: LatticeKind::Cubic,
            centre: Vec::new(),
        }
    }
}

/// The vortex's outer radius (v_phi = 0 beyond).
pub const VORTEX_RADIUS: f64 = 0.4;

impl Params {
    /// The vortex centre for the box [lo, hi].
    pub fn centre_in(&self, lo: Vector<2>, hi: Vector<2>) -> Vector<2> {
        if self.centre.is_empty() {
            (lo + hi) * 0.5
        } else {
            Vector::from_slice(&self.centre)
        }
    }

    pub fn validate(
        &self,
        dim: usize,
        boundary: &boundary::Params,
        eos: &eos::Params,
    ) -> Result<(), Invalid> {
        check(dim == 2, "simulation.dimensions", || {
            format!("ics.kind = \"gresho\" is a 2D problem, got dimensions = {dim}")
        })?;
        check(eos.kind == eos::EosKind::Adiabatic, "eos.kind", || {
            "ics.kind = \"gresho\" needs an adiabatic EOS".into()
        })?;
        check(
            self.density > 0.0 && self.density.is_finite(),
            "ics.density",
            || format!("must be positive, got {}", self.density),
        )?;
        check(self.resolution >= 8, "ics.resolution", || {
            format!("must be at least 8, got {}", self.resolution)
        })?;
        check(
            self.centre.is_empty() || self.centre.len() == 2,
            "ics.centre",
            || format!("has {} entries; give 2 (x, y)", self.centre.len()),
        )?;
        let (lo, hi) = require_box::<2>(boundary, "gresho")?;
        require_periodic(boundary, dim, "gresho")?;
        let c = self.centre_in(lo, hi);
        check(
            (0..2).all(|k| {
                c[k] - VORTEX_RADIUS >= lo[k] - 1e-12 && c[k] + VORTEX_RADIUS <= hi[k] + 1e-12
            }),
            "ics.centre",
            || {
                format!(
                    "the vortex (radius {VORTEX_RADIUS} about {:?}) must lie inside the box",
                    c.0
                )
            },
        )
    }
}

pub fn generate<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    if D != 2 {
        return Err(crate::error::Error::Ics(format!(
            "ics.kind = \"gresho\" is 2D, the run is {D}D"
        )));
    }
    let (lo, hi) = require_box::<D>(boundary, "gresho").map_err(super::invalid_to_error)?;
    let points = super::lattice::fill_box(lo, hi, p.resolution, p.lattice);
    let mut parts = Particles::with_capacity(points.len());
    push_region(
        &mut parts,
        &points,
        box_volume(&lo, &hi),
        p.density,
        0.0,
        Vector::zero(),
        eta,
    );
    let c2 = p.centre_in(Vector::from_slice(&lo.0), Vector::from_slice(&hi.0));
    let centre = Vector::<D>::from_slice(&c2.0);
    for i in 0..parts.len() {
        let d = parts.pos[i] - centre;
        let r = d.norm();
        // v = v_phi(r) e_phi, e_phi = (-y, x) / r.
        if r > 0.0 {
            let vphi = gresho_v_phi(r);
            parts.vel[i][0] = -vphi * d[1] / r;
            parts.vel[i][1] = vphi * d[0] / r;
        }
        parts.u[i] = eos.internal_energy(p.density, gresho_pressure(r, p.density));
    }
    Ok(parts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::gresho::{azimuthal_velocity, gresho_l1_v_phi};
    use crate::boundary::BoundaryKind;

    fn unit_box() -> boundary::Params {
        boundary::Params {
            box_min: Some(vec![0.0, 0.0]),
            box_max: Some(vec![1.0, 1.0]),
            x: BoundaryKind::Periodic,
            y: BoundaryKind::Periodic,
            z: BoundaryKind::Open,
        }
    }

    #[test]
    fn velocity_and_pressure_are_the_gresho_profiles() {
        let gamma = 5.0 / 3.0;
        let eos = Eos::Adiabatic { gamma };
        let b = unit_box();
        let p = Params::default();
        p.validate(2, &b, &eos::Params::default()).unwrap();
        let parts = generate::<2>(&p, &b, &eos, 1.2).unwrap();
        assert_eq!(parts.len(), 64 * 64);
        assert!((parts.total_mass() - 1.0).abs() < 1e-12);
        let c = Vector([0.5, 0.5]);
        let mut vmax: f64 = 0.0;
        for i in 0..parts.len() {
            let (r, vphi) = azimuthal_velocity(parts.pos[i], parts.vel[i], c);
            // Purely azimuthal: no radial component.
            let d = parts.pos[i] - c;
            assert!((d.dot(&parts.vel[i])).abs() < 1e-13);
            assert!((vphi - gresho_v_phi(r)).abs() < 1e-13);
            let pressure = eos.pressure(1.0, parts.u[i]);
            assert!((pressure - gresho_pressure(r, 1.0)).abs() < 1e-12);
            vmax = vmax.max(parts.vel[i].norm());
        }
        // The lattice samples the peak v_phi = 1 at r = 0.2 to within a spacing (5/64).
        assert!(vmax <= 1.0 && vmax > 1.0 - 5.0 / 64.0, "peak speed {vmax}");
        assert!(gresho_l1_v_phi(&parts.pos, &parts.vel, c, 0.5) < 1e-13);
        // Outer gas at rest at P = 3 + 4 ln 2.
        let corner = parts
            .pos
            .iter()
            .position(|x| (*x - c).norm() > 0.45)
            .unwrap();
        assert_eq!(parts.vel[corner].norm(), 0.0);
        assert!((eos.pressure(1.0, parts.u[corner]) - (3.0 + 4.0 * 2f64.ln())).abs() < 1e-12);
    }

    #[test]
    fn validation_names_the_key() {
        let b = unit_box();
        let e = eos::Params::default();
        let p = Params::default();
        assert_eq!(
            p.validate(3, &b, &e).unwrap_err().key,
            "simulation.dimensions"
        );
        let off = Params {
            centre: vec![0.2, 0.5],
            ..Default::default()
        };
        assert_eq!(off.validate(2, &b, &e).unwrap_err().key, "ics.centre");
        let mut open = b.clone();
        open.x = BoundaryKind::Mirror;
        assert_eq!(p.validate(2, &open, &e).unwrap_err().key, "boundary.x");
    }
}
