//! The validation suite behind `mithril validate`: standard problems run at small (`Quick`) or
//! published (`Full`) resolution, each compared with its analytic or reference solution from
//! [`crate::analysis`] under a quantitative threshold.
//!
//! A [`Problem`] is a name, a one-line description and a function that runs the simulation and
//! returns a [`ProblemResult`]: the particle count, one or more [`Check`]s (error norm, value,
//! threshold and where the threshold comes from) and a [`Figure`] (numerical profile against
//! the exact one) for the report. Thresholds are those of the CI tests in
//! `crates/mithril/tests/*.rs`, where each is justified; a `Full` run uses the same thresholds
//! at higher resolution (where a problem's error has a resolution-independent floor, the full
//! tier keeps the quick size and says so).
//!
//! - [`riemann`]: Sod and Toro (2009) tests 1-3 against the exact Riemann solver.
//! - [`soundwave`]: the 1D adiabatic sound wave, L1(v) after one period and its convergence.
//! - [`blast`]: Sedov 2D/3D (peak radius vs Sedov-Taylor) and Noh 2D/3D (shell density, shock
//!   radius).
//! - [`flows`]: colliding flows against Rankine-Hugoniot.
//! - [`vortex`]: the Gresho vortex (L1 of v_phi; Cullen-Dehnen vs constant alpha) and the
//!   square test (static contact; pressure-energy vs grad-h SPH).
//! - [`khi`]: Kelvin-Helmholtz growth against the linear theory of the smoothed layers
//!   (full tier only).
//! - [`gravity`]: free fall of a cold uniform sphere, a static n = 1 polytrope, the Jeans
//!   instability and the Evrard collapse (self-gravity).
//! - [`star_formation`]: the Boss & Bodenheimer (1979) cloud collapsing to a bar and forming
//!   sinks (full tier only), with a column-density map at fragmentation.
//!
//! Each problem's parameter text chooses the scheme and kernel (`hydro.scheme`,
//! `hydro.kernel`; [`sim`]). The hydrodynamics problems also run side by side with each scheme
//! asked for ([`schemes`]: grad-h and pressure-energy SPH, MFM, MFV), reported with their CPU
//! times. A problem too slow for the quick tier is marked full-only and
//! reported as skipped there.

mod blast;
mod flows;
mod gravity;
mod khi;
mod riemann;
mod schemes;
mod sim;
mod soundwave;
mod star_formation;
mod vortex;

use std::path::Path;
use std::time::Instant;

use crate::error::Result;
use crate::hydro::SchemeKind;
use crate::parameters::Parameters;
use crate::simulation::RunSummary;
pub use khi::grid_khi;
pub use schemes::{ALL_SCHEMES, Comparison, SchemeRun, label as scheme_label};
use sim::Sim;

/// Which resolution to run at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tier {
    /// CI sizes: the whole suite in a few minutes on one core.
    Quick,
    /// Larger N for published figures.
    Full,
}

/// Whether a check's value must stay below or above its threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// Pass if value <= threshold (an error).
    AtMost,
    /// Pass if value >= threshold (a convergence ratio).
    AtLeast,
    /// Reported for comparison, not checked (the threshold is NaN).
    Reported,
}

/// One quantitative comparison of a problem.
#[derive(Debug, Clone)]
pub struct Check {
    /// What is measured, e.g. "L1(rho)".
    pub norm: String,
    pub value: f64,
    pub threshold: f64,
    pub bound: Bound,
    /// Where the threshold comes from (the test that justifies it).
    pub source: String,
}

impl Check {
    pub fn at_most(norm: &str, value: f64, threshold: f64, source: &str) -> Self {
        Self {
            norm: norm.to_string(),
            value,
            threshold,
            bound: Bound::AtMost,
            source: source.to_string(),
        }
    }

    pub fn at_least(norm: &str, value: f64, threshold: f64, source: &str) -> Self {
        Self {
            bound: Bound::AtLeast,
            ..Self::at_most(norm, value, threshold, source)
        }
    }

    /// A value shown in the report without a threshold (it always passes).
    pub fn reported(norm: &str, value: f64, source: &str) -> Self {
        Self {
            bound: Bound::Reported,
            ..Self::at_most(norm, value, f64::NAN, source)
        }
    }

    /// Whether the value meets the threshold (a NaN never does; a reported value always
    /// passes).
    pub fn passed(&self) -> bool {
        match self.bound {
            Bound::AtMost => self.value <= self.threshold,
            Bound::AtLeast => self.value >= self.threshold,
            Bound::Reported => true,
        }
    }
}

/// One data series of a figure.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Drawn as points (particles) rather than a line (the exact solution).
    pub points: bool,
}

/// A profile plot: numerical points against the exact curve.
#[derive(Debug, Clone)]
pub struct Figure {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// A picture of a snapshot the run wrote, drawn beside the figure: the projected (column)
/// density, log scale, seen along `axis`, over the window `extent` (a_min, a_max, b_min,
/// b_max in code units), with its sinks and stars marked.
#[derive(Debug, Clone)]
pub struct Map {
    pub snapshot: std::path::PathBuf,
    pub axis: usize,
    pub extent: [f64; 4],
    pub caption: String,
}

/// What a problem's run gives.
#[derive(Debug, Clone)]
pub struct ProblemResult {
    pub name: String,
    /// Particle count of the (finest) run.
    pub particles: usize,
    pub checks: Vec<Check>,
    /// Wall time in seconds of all the problem's runs.
    pub wall_time: f64,
    pub figure: Figure,
    /// Further panels drawn beside `figure` in one picture (the shock tubes' v, P and u);
    /// empty for a one-panel figure.
    pub panels: Vec<Figure>,
    /// A snapshot picture drawn beside the figure, for the problems that have one.
    pub map: Option<Map>,
    /// Why the problem was not run at this tier (then there are no checks and no figure).
    pub skipped: Option<String>,
    /// The side-by-side runs with each scheme, for the problems that have them.
    pub comparison: Option<Comparison>,
}

impl ProblemResult {
    pub fn passed(&self) -> bool {
        self.checks.iter().all(Check::passed)
    }
}

/// A registered problem.
pub struct Problem {
    pub name: &'static str,
    pub description: &'static str,
    run: fn(Tier, &Path) -> Result<Outcome>,
    /// `Some(reason)`: run only at the full tier (too slow for `--quick`).
    full_only: Option<&'static str>,
    /// The problem's side-by-side runs with several schemes, if it has them.
    compare: Option<CompareFn>,
}

/// A problem's side-by-side runs: tier, output folder, the schemes to run.
type CompareFn = fn(Tier, &Path, &[SchemeKind]) -> Comparison;

/// What a problem function returns; the wall time is added by [`Problem::run`].
struct Outcome {
    particles: usize,
    checks: Vec<Check>,
    figure: Figure,
    /// Further panels beside `figure` (`ProblemResult::panels`).
    panels: Vec<Figure>,
    map: Option<Map>,
}

impl Problem {
    /// Runs the problem, with its snapshots under `work_dir/<name>`, then (if it has them and
    /// `schemes` is not empty) its side-by-side runs with `schemes`; a full-only problem at
    /// the quick tier gives a skipped result.
    pub fn run(
        &self,
        tier: Tier,
        work_dir: &Path,
        schemes: &[SchemeKind],
    ) -> Result<ProblemResult> {
        if let (Tier::Quick, Some(reason)) = (tier, self.full_only) {
            return Ok(ProblemResult {
                name: self.name.to_string(),
                particles: 0,
                checks: Vec::new(),
                wall_time: 0.0,
                figure: Figure {
                    title: String::new(),
                    x_label: String::new(),
                    y_label: String::new(),
                    series: Vec::new(),
                },
                panels: Vec::new(),
                map: None,
                skipped: Some(reason.to_string()),
                comparison: None,
            });
        }
        let start = Instant::now();
        let dir = work_dir.join(self.name);
        let out = (self.run)(tier, &dir)?;
        let wall_time = start.elapsed().as_secs_f64();
        let comparison = match self.compare {
            Some(compare) if !schemes.is_empty() => {
                Some(compare(tier, &dir.join("schemes"), schemes))
            }
            _ => None,
        };
        Ok(ProblemResult {
            name: self.name.to_string(),
            particles: out.particles,
            checks: out.checks,
            wall_time,
            figure: out.figure,
            panels: out.panels,
            map: out.map,
            skipped: None,
            comparison,
        })
    }
}

/// Every problem, in the order the report lists them.
pub fn problems() -> &'static [Problem] {
    &PROBLEMS
}

/// The problem called `name`, if any.
pub fn problem(name: &str) -> Option<&'static Problem> {
    PROBLEMS.iter().find(|p| p.name == name)
}

static PROBLEMS: [Problem; 19] = [
    Problem {
        name: "sod",
        description: "Sod (1978) shock tube, 1D, t = 0.2, vs the exact Riemann solution",
        run: riemann::sod,
        full_only: None,
        compare: Some(riemann::sod_schemes),
    },
    Problem {
        name: "toro1",
        description: "Toro (2009) test 1: Sod with a sonic rarefaction, 1D, t = 0.2",
        run: riemann::toro1,
        full_only: None,
        compare: Some(riemann::toro1_schemes),
    },
    Problem {
        name: "toro2",
        description: "Toro (2009) test 2: the 123 double rarefaction, 1D, t = 0.15",
        run: riemann::toro2,
        full_only: None,
        compare: Some(riemann::toro2_schemes),
    },
    Problem {
        name: "toro3",
        description: "Toro (2009) test 3: strong shock, p_L/p_R = 1e5, 1D, t = 0.012",
        run: riemann::toro3,
        full_only: None,
        compare: Some(riemann::toro3_schemes),
    },
    Problem {
        name: "soundwave",
        description: "adiabatic sound wave, 1D, A = 1e-3, one period, and its convergence",
        run: soundwave::soundwave,
        full_only: None,
        compare: Some(soundwave::soundwave_schemes),
    },
    Problem {
        name: "sedov2d",
        description: "Sedov-Taylor blast, 2D, t = 0.1: density-peak radius vs similarity solution",
        run: blast::sedov_2d,
        full_only: None,
        compare: Some(blast::sedov_2d_schemes),
    },
    Problem {
        name: "sedov3d",
        description: "Sedov-Taylor blast, 3D, t = 0.1: density-peak radius vs similarity solution",
        run: blast::sedov_3d,
        full_only: None,
        compare: None,
    },
    Problem {
        name: "colliding_flows",
        description: "colliding flows, 1D, Mach 2.45, t = 0.3, vs Rankine-Hugoniot",
        run: flows::colliding_flows,
        full_only: None,
        compare: None,
    },
    Problem {
        name: "noh2d",
        description: "Noh (1987) implosion, 2D, t = 0.6: shell density and shock radius",
        run: blast::noh_2d,
        full_only: None,
        compare: Some(blast::noh_2d_schemes),
    },
    Problem {
        name: "noh3d",
        description: "Noh (1987) implosion, 3D, t = 0.6: shell density, pressure and shock radius converge",
        run: blast::noh_3d,
        full_only: None,
        compare: None,
    },
    Problem {
        name: "gresho",
        description: "Gresho-Chan (1990) vortex, 2D, alpha = 1, t = 0.2: L1(v_phi)",
        run: vortex::gresho,
        full_only: None,
        compare: Some(vortex::gresho_schemes),
    },
    Problem {
        name: "square",
        description: "square test, 2D, contrast 4, t = 0.2: static contact in pressure equilibrium",
        run: vortex::square,
        full_only: None,
        compare: Some(vortex::square_schemes),
    },
    Problem {
        name: "khi",
        description: "Kelvin-Helmholtz, McNally et al. (2012), 2D, contrast 2 and 8, t = 1.5: growth vs the smoothed-layer linear rate",
        run: khi::khi,
        full_only: Some("three runs at 128 per unit length, about 15 min"),
        compare: None,
    },
    Problem {
        name: "khi_grid",
        description: "Kelvin-Helmholtz, contrast 2, non-linear to t = 2: MFM and pressure-energy SPH at 128 per unit length against the grid at 512^2 (mode amplitude, density PDF)",
        run: khi::khi_grid,
        full_only: Some("the grid at 512^2 and 256^2 and two particle runs to t = 2, about 11 min"),
        compare: None,
    },
    Problem {
        name: "free_fall",
        description: "free fall of a cold uniform sphere, 3D self-gravity: half-mass radius to 0.9 t_ff",
        run: gravity::free_fall,
        full_only: None,
        compare: None,
    },
    Problem {
        name: "polytrope",
        description: "n = 1 polytrope, 3D self-gravity, relaxed, then 5 sound-crossing times: central density",
        run: gravity::polytrope,
        full_only: None,
        compare: None,
    },
    Problem {
        name: "jeans",
        description: "Jeans (1902) instability, periodic 3D, Ewald gravity: growth rate vs the dispersion relation",
        run: gravity::jeans,
        full_only: None,
        compare: None,
    },
    Problem {
        name: "evrard",
        description: "Evrard (1988) collapse, 3D self-gravity, Cullen-Dehnen, t = 0.8: profiles vs the 1D reference",
        run: gravity::evrard,
        full_only: None,
        compare: Some(gravity::evrard_schemes),
    },
    Problem {
        name: "boss_bodenheimer",
        description: "Boss & Bodenheimer (1979) rotating cloud, barotropic, sinks, 30000 particles to 1.35 t_ff: fragmentation into sinks",
        run: star_formation::boss_bodenheimer,
        full_only: Some("30000 particles through the collapse, about 16 minutes on two cores"),
        compare: None,
    },
];

/// Parses `text` with `sets` overrides, sends the output to `dir` and sets up the run with the
/// scheme and kernel the text names (grad-h SPH with M4 unless `[hydro]` says otherwise).
fn build_text<const D: usize>(text: &str, sets: &[String], dir: &Path) -> Result<Sim<D>> {
    let mut all = sets.to_vec();
    all.push(format!("output.dir=\"{}\"", dir.display()));
    // The validation folder is validate's own: a rerun replaces the last one's runs.
    all.push("output.overwrite=true".into());
    let params = Parameters::from_toml_str(text, "validate", &all)?;
    sim::new(params)
}

/// As `build_text`, then runs to t_end.
fn run_text<const D: usize>(
    text: &str,
    sets: &[String],
    dir: &Path,
) -> Result<(Sim<D>, RunSummary)> {
    let mut sim = build_text::<D>(text, sets, dir)?;
    let summary = sim.run(&mut crate::simulation::Silent)?;
    Ok((sim, summary))
}

/// Every `stride`-th element, so that figures stay a few thousand points.
fn thin(n: usize, max_points: usize) -> usize {
    n.div_ceil(max_points).max(1)
}

/// Samples `f` on `n + 1` evenly spaced points of [a, b] as a line series.
fn curve(label: &str, a: f64, b: f64, n: usize, f: impl Fn(f64) -> f64) -> Series {
    let x: Vec<f64> = (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect();
    let y = x.iter().map(|&x| f(x)).collect();
    Series {
        label: label.to_string(),
        x,
        y,
        points: false,
    }
}

/// Particle points (x_i, y_i), thinned to at most `max_points`.
fn points(
    label: &str,
    xy: impl Iterator<Item = (f64, f64)>,
    n: usize,
    max_points: usize,
) -> Series {
    let stride = thin(n, max_points);
    let (x, y) = xy.step_by(stride).unzip();
    Series {
        label: label.to_string(),
        x,
        y,
        points: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_found() {
        for (k, p) in PROBLEMS.iter().enumerate() {
            assert!(PROBLEMS[..k].iter().all(|q| q.name != p.name), "{}", p.name);
            assert!(std::ptr::eq(problem(p.name).unwrap(), p));
        }
        assert!(problem("nosuch").is_none());
    }

    #[test]
    fn full_only_problems_are_skipped_at_the_quick_tier_without_running() {
        let dir = std::env::temp_dir()
            .join("mithril-tests")
            .join("validate_skip");
        for p in PROBLEMS.iter().filter(|p| p.full_only.is_some()) {
            let r = p.run(Tier::Quick, &dir, &ALL_SCHEMES).unwrap();
            assert_eq!(r.skipped.as_deref(), p.full_only);
            assert!(r.checks.is_empty() && r.passed() && r.particles == 0);
            assert!(r.comparison.is_none());
            assert!(!dir.join(p.name).exists(), "{} ran", p.name);
        }
    }

    #[test]
    fn reported_values_always_pass() {
        assert!(Check::reported("x", f64::NAN, "").passed());
        assert!(Check::reported("x", 1e9, "").passed());
    }

    #[test]
    fn checks_compare_in_their_direction_and_nan_fails() {
        assert!(Check::at_most("e", 1.0, 1.0, "").passed());
        assert!(!Check::at_most("e", 1.1, 1.0, "").passed());
        assert!(Check::at_least("r", 3.1, 3.0, "").passed());
        assert!(!Check::at_least("r", 2.9, 3.0, "").passed());
        assert!(!Check::at_most("e", f64::NAN, 1.0, "").passed());
        assert!(!Check::at_least("r", f64::NAN, 1.0, "").passed());
    }
}
