//! Self-gravity: cell multipoles on the shared tree, opening criteria, the tree walk, direct
//! summation and softening. Gravity is three-dimensional physics: it requires
//! `simulation.dimensions = 3`.
//!
//! The walk is a client of the same tree the hydro engine uses (`tree::Tree`); the cell
//! moments live here, indexed like the tree's nodes, and are recomputed bottom-up whenever the
//! tree is rebuilt or re-stocked.

pub mod ewald;
pub mod ewald_grid;
pub mod external_field;
pub mod fields;
pub mod green;
pub mod local;
pub mod mac;
pub mod module;
pub mod multipole;
pub mod softening;
pub mod solver;

pub use fields::GravityFields;

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};

pub use mac::Mac;
pub use multipole::Order;

/// `[gravity]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Self-gravity on or off.
    pub enabled: bool,
    /// Gravitational constant G in code units; when not given, derived from `[units]` (1 for
    /// the default dimensionless units). Always set once the parameters are resolved.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub constant: Option<f64>,
    /// `tree` (multipole tree walk) or `direct` (O(N^2) summation, the reference).
    pub method: Method,
    /// Expansion order of accepted cells.
    pub multipole: Order,
    /// Opening criterion.
    pub mac: Mac,
    /// Geometric opening angle (Barnes & Hut 1986): accept a cell of size l at distance d if
    /// l / d < theta. Also used by the relative criteria on the first step, and by `fmm`'s
    /// cell-cell criterion (r_t + r_c) < theta |z_t - z_c| (Dehnen 2002).
    pub theta: f64,
    /// Error tolerance of the relative criteria (`salmon_warren`, `gadget`), as a fraction of
    /// the particle's previous acceleration.
    pub tolerance: f64,
    /// Plummer softening length for collisionless particles (`hydro.scheme = "none"`).
    pub softening: f64,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Particle-cell walk: accepted cells are summed at each particle.
    Tree,
    /// Fast multipole walk: cells accepted for a whole target node go into its local (Taylor)
    /// expansion, shifted down the tree and evaluated at its particles; the rest as `Tree`.
    Fmm,
    Direct,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            enabled: false,
            constant: None,
            method: Method::Tree,
            multipole: Order::Quadrupole,
            mac: Mac::Geometric,
            theta: 0.5,
            tolerance: 1e-3,
            softening: 0.01,
        }
    }
}

impl Params {
    /// What self-gravity needs of the other sections: Ewald summation in a periodic cube (all
    /// three axes), no mirror walls, and a positive softening length when the particles are
    /// collisionless bodies (`bodies`).
    pub fn validate_with(
        &self,
        boundary: &crate::boundary::Params,
        bodies: bool,
    ) -> Result<(), Invalid> {
        use crate::boundary::BoundaryKind;
        if !self.enabled {
            return Ok(());
        }
        // Collisionless bodies (`bodies`) are softened with `softening`, and their acceleration
        // timestep C_a sqrt(eps / |a|) uses it: with eps = 0 it would be 0 at once.
        check(!bodies || self.softening > 0.0, "gravity.softening", || {
            "must be positive for collisionless bodies (hydro.scheme = \"none\"): it is \
             their Plummer softening length and sets their acceleration timestep"
                .into()
        })?;
        let kinds = boundary.kinds();
        let periodic = kinds
            .iter()
            .filter(|k| **k == BoundaryKind::Periodic)
            .count();
        if periodic > 0 {
            check(periodic == 3, "boundary", || {
                "periodic self-gravity (Ewald summation) needs x, y and z all periodic".into()
            })?;
            if let (Some(lo), Some(hi)) = (boundary.box_min.as_ref(), boundary.box_max.as_ref()) {
                let l: Vec<f64> = (0..3).map(|k| hi[k] - lo[k]).collect();
                check(
                    (l[1] - l[0]).abs() <= 1e-12 * l[0] && (l[2] - l[0]).abs() <= 1e-12 * l[0],
                    "boundary.box_max",
                    || format!("periodic self-gravity needs a cubic box, got sides {l:?}"),
                )?;
            }
        }
        check(!kinds.contains(&BoundaryKind::Mirror), "boundary", || {
            "self-gravity with mirror walls is not supported".into()
        })
    }
}

impl Params {
    /// G in code units (1 before the parameters are resolved without a value).
    pub fn g(&self) -> f64 {
        self.constant.unwrap_or(1.0)
    }
}

impl Section for Params {
    const NAME: &'static str = "gravity";

    fn validate(&self, dimensions: usize) -> Result<(), Invalid> {
        if !self.enabled {
            return Ok(());
        }
        check(dimensions == 3, "gravity.enabled", || {
            format!(
                "self-gravity needs simulation.dimensions = 3 (Newtonian 1/r^2 gravity), got {dimensions}"
            )
        })?;
        if let Some(g) = self.constant {
            check(g > 0.0 && g.is_finite(), "gravity.constant", || {
                format!("must be positive, got {g}")
            })?;
        }
        check(
            self.theta > 0.0 && self.theta < 1.5,
            "gravity.theta",
            || format!("must lie in (0, 1.5), got {}", self.theta),
        )?;
        check(
            self.tolerance > 0.0 && self.tolerance < 1.0,
            "gravity.tolerance",
            || format!("must lie in (0, 1), got {}", self.tolerance),
        )?;
        check(
            self.softening >= 0.0 && self.softening.is_finite(),
            "gravity.softening",
            || format!("must be non-negative, got {}", self.softening),
        )
    }
}
