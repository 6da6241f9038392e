//! `[stars]`: N-body stars beside (or instead of) the gas, and the Hermite integrator's
//! constants.

use serde::{Deserialize, Serialize};

use super::stars::Stars;
use crate::config::{Invalid, Section, check};
use crate::math::Vector;

/// Which stars a run starts with.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum StarsKind {
    /// No stars.
    #[default]
    None,
    /// A Kepler binary (`masses`, `semi_major_axis`, `eccentricity`), started at apocentre.
    Binary,
    /// The figure-eight three-body choreography of three unit masses (needs G = 1).
    FigureEight,
    /// Stars given one by one: `masses`, `positions`, `velocities`.
    List,
    /// A Plummer cluster of `number` equal-mass stars of total `mass` and scale radius
    /// `scale_radius` (3D).
    Plummer,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    pub kind: StarsKind,
    /// Accuracy of the Aarseth timestep criterion, linear in dt (`nbody::hermite`).
    pub eta: f64,
    /// Evaluations per Hermite step: 1 = P(EC), 2 = P(EC)^2.
    pub corrections: u32,
    /// Plummer softening length of star-star gravity (0: point masses). Star-gas pairs are
    /// softened with the gas kernel at the larger of it and the gas particle's h.
    pub softening: f64,
    /// `binary`: the two masses; `list`: one mass per star.
    pub masses: Vec<f64>,
    /// `list`: one position per star.
    pub positions: Vec<Vec<f64>>,
    /// `list`: one velocity per star (default at rest).
    pub velocities: Vec<Vec<f64>>,
    /// `binary`: semi-major axis a.
    pub semi_major_axis: f64,
    /// `binary`: eccentricity e, 0 <= e < 1.
    pub eccentricity: f64,
    /// `plummer`: number of stars.
    pub number: usize,
    /// `plummer`: total mass.
    pub mass: f64,
    /// `plummer`: scale radius (the default 3 pi / 16 gives Henon units with M = G = 1).
    pub scale_radius: f64,
    /// `plummer`: random seed.
    pub seed: u64,
    /// Where the stars' centre of mass is placed (default the origin).
    pub centre: Option<Vec<f64>>,
    /// The stars' centre-of-mass velocity (default at rest).
    pub velocity: Option<Vec<f64>>,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            kind: StarsKind::None,
            eta: 0.1,
            corrections: 1,
            softening: 0.0,
            masses: vec![0.5, 0.5],
            positions: Vec::new(),
            velocities: Vec::new(),
            semi_major_axis: 1.0,
            eccentricity: 0.0,
            number: 1000,
            mass: 1.0,
            scale_radius: 3.0 * std::f64::consts::PI / 16.0,
            seed: 1,
            centre: None,
            velocity: None,
        }
    }
}

/// Star ids start here, above any gas id a generator or IC file is likely to use.
pub const FIRST_STAR_ID: u64 = 1 << 60;

impl Params {
    pub fn enabled(&self) -> bool {
        self.kind != StarsKind::None
    }

    /// The initial stars (in their centre-of-mass frame, then moved to `centre` with
    /// `velocity`), with ids from `FIRST_STAR_ID` up; `g` is the gravitational constant.
    pub fn initial_stars<const D: usize>(&self, g: f64) -> crate::error::Result<Stars<D>> {
        let mut s = match self.kind {
            StarsKind::None => Stars::default(),
            StarsKind::Binary => super::ics::binary::<D>(
                self.masses[0],
                self.masses[1],
                self.semi_major_axis,
                self.eccentricity,
                g,
            ),
            StarsKind::FigureEight => super::ics::figure_eight::<D>(),
            StarsKind::List => {
                let mut out = Stars::<D>::default();
                for (k, &m) in self.masses.iter().enumerate() {
                    let v = self
                        .velocities
                        .get(k)
                        .map_or(Vector::zero(), |v| Vector::from_slice(v));
                    out.push(k as u64, m, Vector::from_slice(&self.positions[k]), v);
                }
                out
            }
            StarsKind::Plummer => {
                let p = super::ics::plummer(self.number, self.mass, self.scale_radius, self.seed)?;
                let mut out = Stars::<D>::default();
                for i in 0..p.len() {
                    let x = Vector::<D>::from_slice(&p.pos[i].0[..D]);
                    let v = Vector::<D>::from_slice(&p.vel[i].0[..D]);
                    out.push(p.id[i], p.mass[i], x, v);
                }
                out
            }
        };
        let centre = self.centre.as_deref().map(Vector::<D>::from_slice);
        let velocity = self.velocity.as_deref().map(Vector::<D>::from_slice);
        for i in 0..s.len() {
            s.id[i] = FIRST_STAR_ID + i as u64;
            if let Some(c) = centre {
                s.pos[i] += c;
            }
            if let Some(v) = velocity {
                s.vel[i] += v;
            }
        }
        Ok(s)
    }
}

impl Section for Params {
    const NAME: &'static str = "stars";

    fn validate(&self, dimensions: usize) -> Result<(), Invalid> {
        if !self.enabled() {
            return Ok(());
        }
        check(self.eta > 0.0 && self.eta <= 1.0, "stars.eta", || {
            format!("must be in (0, 1], got {}", self.eta)
        })?;
        check(
            (1..=4).contains(&self.corrections),
            "stars.corrections",
            || format!("must be 1 to 4, got {}", self.corrections),
        )?;
        check(
            self.softening >= 0.0 && self.softening.is_finite(),
            "stars.softening",
            || format!("must be non-negative, got {}", self.softening),
        )?;
        for (key, v) in [
            ("stars.centre", &self.centre),
            ("stars.velocity", &self.velocity),
        ] {
            if let Some(v) = v {
                check(
                    v.len() == dimensions && v.iter().all(|x| x.is_finite()),
                    key,
                    || format!("must have {dimensions} finite components, got {v:?}"),
                )?;
            }
        }
        match self.kind {
            StarsKind::None => {}
            StarsKind::Binary => {
                check(dimensions >= 2, "stars.kind", || {
                    "a binary orbit needs simulation.dimensions >= 2".into()
                })?;
                check(
                    self.masses.len() == 2 && self.masses.iter().all(|m| *m > 0.0),
                    "stars.masses",
                    || format!("must be two positive masses, got {:?}", self.masses),
                )?;
                check(self.semi_major_axis > 0.0, "stars.semi_major_axis", || {
                    format!("must be positive, got {}", self.semi_major_axis)
                })?;
                check(
                    (0.0..1.0).contains(&self.eccentricity),
                    "stars.eccentricity",
                    || format!("must be in [0, 1), got {}", self.eccentricity),
                )?;
            }
            StarsKind::List => {
                let n = self.masses.len();
                check(
                    n >= 1 && self.masses.iter().all(|m| *m > 0.0 && m.is_finite()),
                    "stars.masses",
                    || format!("must be one positive mass per star, got {:?}", self.masses),
                )?;
                check(self.positions.len() == n, "stars.positions", || {
                    format!(
                        "must give one position per mass ({n}), got {}",
                        self.positions.len()
                    )
                })?;
                check(
                    self.velocities.is_empty() || self.velocities.len() == n,
                    "stars.velocities",
                    || {
                        format!(
                            "must give one velocity per mass ({n}) or none, got {}",
                            self.velocities.len()
                        )
                    },
                )?;
                for (key, list) in [
                    ("stars.positions", &self.positions),
                    ("stars.velocities", &self.velocities),
                ] {
                    for (k, v) in list.iter().enumerate() {
                        check(
                            v.len() == dimensions && v.iter().all(|x| x.is_finite()),
                            key,
                            || {
                                format!(
                                    "entry {k} must have {dimensions} finite components, got {v:?}"
                                )
                            },
                        )?;
                    }
                }
            }
            StarsKind::FigureEight => check(dimensions >= 2, "stars.kind", || {
                "the figure-eight orbit needs simulation.dimensions >= 2".into()
            })?,
            StarsKind::Plummer => {
                check(dimensions == 3, "stars.kind", || {
                    "a Plummer cluster needs simulation.dimensions = 3".into()
                })?;
                check(self.number >= 2, "stars.number", || {
                    format!("must be at least 2, got {}", self.number)
                })?;
                check(self.mass > 0.0, "stars.mass", || {
                    format!("must be positive, got {}", self.mass)
                })?;
                check(self.scale_radius > 0.0, "stars.scale_radius", || {
                    format!("must be positive, got {}", self.scale_radius)
                })?;
            }
        }
        Ok(())
    }
}
