//! `[grid]`: a run of the uniform-grid solver instead of particles.

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};
use crate::grid::GridLimiter;
use crate::hydro::riemann::RiemannSolverKind;

/// `[grid]`. Present with `cells`, the run is a grid run: the box, boundaries, equation of
/// state, initial conditions and output times come from the other sections as for particles.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Cells along each axis, one entry per dimension; empty: a particle run.
    pub cells: Vec<usize>,
    /// The slope limiter of the reconstruction.
    pub limiter: GridLimiter,
    /// The face solver.
    pub riemann_solver: RiemannSolverKind,
    /// Courant factor C of dt = C / max_cells sum_d (abs(v_d) + c) / dx_d, in (0, 1].
    pub courant: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            cells: Vec::new(),
            limiter: GridLimiter::MonotonizedCentral,
            riemann_solver: RiemannSolverKind::Hllc,
            courant: 0.4,
        }
    }
}

impl Params {
    /// Whether the run is a grid run.
    pub fn enabled(&self) -> bool {
        !self.cells.is_empty()
    }
}

impl Section for Params {
    const NAME: &'static str = "grid";

    fn validate(&self, dimensions: usize) -> Result<(), Invalid> {
        if !self.enabled() {
            return Ok(());
        }
        check(self.cells.len() == dimensions, "grid.cells", || {
            format!(
                "needs one entry per dimension ({dimensions}), got {}",
                self.cells.len()
            )
        })?;
        check(self.cells.iter().all(|&n| n >= 4), "grid.cells", || {
            format!("every axis needs at least 4 cells, got {:?}", self.cells)
        })?;
        check(
            self.courant > 0.0 && self.courant <= 1.0,
            "grid.courant",
            || format!("must lie in (0, 1], got {}", self.courant),
        )
    }
}
