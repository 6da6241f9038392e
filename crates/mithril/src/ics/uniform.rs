//! `ics.kind = "lattice"`: a uniform medium on a lattice, filling the box or a sphere.

use serde::{Deserialize, Serialize};

use super::{LatticeKind, box_volume, push_region, require_box};
use crate::boundary;
use crate::config::{Invalid, check};
use crate::eos::Eos;
use crate::math::Vector;
use crate::particles::Particles;

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    #[default]
    Box,
    Sphere,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub density: f64,
    pub pressure: f64,
    pub velocity: Vec<f64>,
    pub lattice: LatticeKind,
    /// Particles along x (across the box, or across the sphere's diameter).
    pub resolution: usize,
    pub shape: Shape,
    /// Sphere radius (shape = "sphere").
    pub radius: f64,
    /// Sphere centre (shape = "sphere"); empty = origin.
    pub centre: Vec<f64>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            density: 1.0,
            pressure: 1.0,
            velocity: Vec::new(),
            lattice: LatticeKind::Cubic,
            resolution: 16,
            shape: Shape::Box,
            radius: 1.0,
            centre: Vec::new(),
        }
    }
}

impl Params {
    pub fn validate(&self, dim: usize, boundary: &boundary::Params) -> Result<(), Invalid> {
        super::FluidState {
            density: self.density,
            pressure: self.pressure,
            velocity: self.velocity.clone(),
        }
        .validate("ics", dim)?;
        check(self.resolution >= 1, "ics.resolution", || {
            "must be at least 1".into()
        })?;
        match self.shape {
            Shape::Box => require_box::<3>(boundary, "lattice").map(|_| ()),
            Shape::Sphere => {
                check(self.radius > 0.0, "ics.radius", || {
                    format!("must be positive, got {}", self.radius)
                })?;
                check(
                    self.centre.is_empty() || self.centre.len() == dim,
                    "ics.centre",
                    || {
                        format!(
                            "has {} entries but simulation.dimensions = {dim}",
                            self.centre.len()
                        )
                    },
                )
            }
        }
    }
}

pub fn generate<const D: usize>(
    p: &Params,
    boundary: &boundary::Params,
    eos: &Eos,
    eta: f64,
) -> crate::error::Result<Particles<D>> {
    let u = eos.internal_energy(p.density, p.pressure);
    let vel = Vector::from_slice(&p.velocity);
    let (points, volume) = match p.shape {
        Shape::Box => {
            let (lo, hi) =
                require_box::<D>(boundary, "lattice").map_err(super::invalid_to_error)?;
            (
                super::lattice::fill_box(lo, hi, p.resolution, p.lattice),
                box_volume(&lo, &hi),
            )
        }
        Shape::Sphere => {
            let centre = Vector::from_slice(&p.centre);
            let dx = 2.0 * p.radius / p.resolution as f64;
            let pts = super::lattice::fill_sphere(centre, p.radius, dx, p.lattice);
            (pts, ball_volume(D, p.radius))
        }
    };
    let mut parts = Particles::with_capacity(points.len());
    push_region(&mut parts, &points, volume, p.density, u, vel, eta);
    Ok(parts)
}

/// Volume of a D-ball of radius r.
pub fn ball_volume(dim: usize, r: f64) -> f64 {
    match dim {
        1 => 2.0 * r,
        2 => std::f64::consts::PI * r * r,
        _ => 4.0 / 3.0 * std::f64::consts::PI * r * r * r,
    }
}
