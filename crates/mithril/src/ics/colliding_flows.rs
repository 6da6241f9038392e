//! `ics.kind = "colliding_flows"`: two uniform streams of equal density and pressure moving
//! head-on, +v for x < interface and -v for x > interface (the lecture's shock-tube slide).
//! They form a dense layer bounded by two shocks moving outwards.

use serde::{Deserialize, Serialize};

use super::{LatticeKind, box_volume, push_region, require_box};
use crate::boundary;
use crate::config::{Invalid, check};
use crate::eos::Eos;
use crate::math::Vector;
use crate::particles::Particles;

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub density: f64,
    pub pressure: f64,
    /// Speed of each stream towards the interface.
    pub speed: f64,
    pub interface: f64,
    /// Particles along x across the whole box.
    pub resolution: usize,
    pub lattice: LatticeKind,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 1.0,
            pressure: 0.1,
            speed: 1.0,
            interface: 0.0,
            resolution: 200,
            lattice: LatticeKind::Cubic,
        }
    }
}

impl Params {
    pub fn validate(&self, _dim: usize, boundary: &boundary::Params) -> Result<(), Invalid> {
        check(self.density > 0.0, "ics.density", || {
            format!("must be positive, got {}", self.density)
        })?;
        check(self.pressure >= 0.0, "ics.pressure", || {
            format!("must be non-negative, got {}", self.pressure)
        })?;
        check(self.speed.is_finite(), "ics.speed", || {
            "must be finite".into()
        })?;
        check(self.resolution >= 2, "ics.resolution", || {
            "must be at least 2".into()
        })?;
        let (lo, hi) = require_box::<3>(boundary, "colliding_flows")?;
        check(
            self.interface > lo[0] && self.interface < hi[0],
            "ics.interface",
            || {
                format!(
                    "x = {} must lie strictly inside the box ({}, {})",
                    self.interface, lo[0], hi[0]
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
    let (lo, hi) =
        require_box::<D>(boundary, "colliding_flows").map_err(super::invalid_to_error)?;
    let points = super::lattice::fill_box(lo, hi, p.resolution, p.lattice);
    let u = eos.internal_energy(p.density, p.pressure);
    let mut parts = Particles::with_capacity(points.len());
    push_region(
        &mut parts,
        &points,
        box_volume(&lo, &hi),
        p.density,
        u,
        Vector::zero(),
        eta,
    );
    for k in 0..parts.len() {
        let sign = if parts.pos[k][0] < p.interface {
            1.0
        } else {
            -1.0
        };
        parts.vel[k][0] = sign * p.speed;
    }
    Ok(parts)
}
