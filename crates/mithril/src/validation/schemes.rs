//! One problem run with each hydro scheme side by side: grad-h SPH, pressure-energy SPH,
//! meshless finite mass and meshless finite volume on the same particles and the same
//! parameter text, with each run's error norms and its CPU time (all the threads of the pool
//! it runs on), so that the report can compare accuracy per CPU-second.
//!
//! These runs are reported, not checked: each scheme's thresholds live in its own tests and in
//! the problem's checks. A scheme that cannot run a problem (an error from its parameter checks
//! or a run that stops) gets a row that says why.

use std::path::Path;

use cpu_time::ThreadTime;

use super::{Figure, Series, Sim, points, run_text};
use crate::hydro::SchemeKind;

/// The schemes `validate` compares by default, in the report's order.
pub const ALL_SCHEMES: [SchemeKind; 4] = [
    SchemeKind::GradhSph,
    SchemeKind::PressureEntropySph,
    SchemeKind::Mfm,
    SchemeKind::Mfv,
];

/// CPU seconds the threads of the current rayon pool have used so far, and the calling
/// thread's own if it is not one of them. A run's difference of two readings is its CPU time
/// even while other problems run beside it on other pools (`mithril validate` runs several at
/// once), which the process's CPU clock would mix in.
pub fn pool_cpu_seconds() -> f64 {
    let workers: f64 = rayon::broadcast(|_| ThreadTime::now().as_duration().as_secs_f64())
        .iter()
        .sum();
    match rayon::current_thread_index() {
        Some(_) => workers,
        None => workers + ThreadTime::now().as_duration().as_secs_f64(),
    }
}

/// One scheme's run of a problem.
#[derive(Debug, Clone)]
pub struct SchemeRun {
    pub scheme: SchemeKind,
    /// The problem's norms for this run, in the order of `Comparison::norms`, the last being
    /// the relative total-energy change over the run (empty if the run did not finish).
    pub values: Vec<f64>,
    /// CPU seconds of the run: all the threads of the rayon pool it ran on ([`pool_cpu_seconds`]).
    pub cpu_seconds: f64,
    /// Why the run did not finish, if it did not.
    pub error: Option<String>,
}

/// All schemes' runs of one problem, and a figure with each scheme's profile.
#[derive(Debug, Clone)]
pub struct Comparison {
    pub norms: Vec<String>,
    pub runs: Vec<SchemeRun>,
    pub figure: Figure,
}

/// A problem as the side-by-side runs see it.
pub(super) struct Case<'a, const D: usize> {
    /// The parameter text and overrides of the problem's own (grad-h SPH) run.
    pub text: &'a str,
    pub sets: Vec<String>,
    pub norms: &'a [&'a str],
    /// The norms of a finished run.
    pub measure: &'a dyn Fn(&Sim<D>) -> Vec<f64>,
    /// The (x, y) points of a run's profile for the figure.
    pub profile: &'a dyn Fn(&Sim<D>) -> Vec<(f64, f64)>,
    /// Title, axis labels and the exact curve(s); each scheme's points are added to it.
    pub figure: Figure,
}

/// The settings that turn a problem's run into one of `scheme`: the meshless schemes run on
/// the kick-drift-kick leapfrog (their requirement), on the problem's timestep levels; the SPH
/// schemes keep the problem's viscosity and integrator.
fn scheme_sets(scheme: SchemeKind) -> Vec<String> {
    let mut sets = vec![format!("hydro.scheme=\"{}\"", scheme.name())];
    if scheme.is_meshless() {
        sets.push("time.integrator=\"leapfrog_kdk\"".into());
    }
    sets
}

/// A label for tables and legends.
pub fn label(scheme: SchemeKind) -> &'static str {
    match scheme {
        SchemeKind::GradhSph => "grad-h SPH",
        SchemeKind::PressureEntropySph => "pressure-energy SPH",
        SchemeKind::Mfm => "MFM",
        SchemeKind::Mfv => "MFV",
        SchemeKind::None => "collisionless",
    }
}

/// Runs `case` with each of `schemes` under `dir/<scheme>`.
pub(super) fn compare<const D: usize>(
    case: Case<'_, D>,
    schemes: &[SchemeKind],
    dir: &Path,
) -> Comparison {
    let mut figure = case.figure;
    let mut runs = Vec::new();
    let mut clouds: Vec<Series> = Vec::new();
    for &scheme in schemes {
        let mut sets = case.sets.clone();
        sets.extend(scheme_sets(scheme));
        let clock = pool_cpu_seconds();
        let run = run_text::<D>(case.text, &sets, &dir.join(scheme.name()));
        let cpu_seconds = pool_cpu_seconds() - clock;
        match run {
            Ok((sim, summary)) => {
                let xy = (case.profile)(&sim);
                let n = xy.len();
                clouds.push(points(label(scheme), xy.into_iter(), n, 3000));
                let mut values = (case.measure)(&sim);
                let e0 = summary.initial.total_energy();
                values.push((summary.last.total_energy() - e0).abs() / e0.abs());
                runs.push(SchemeRun {
                    scheme,
                    values,
                    cpu_seconds,
                    error: None,
                });
            }
            Err(e) => runs.push(SchemeRun {
                scheme,
                values: Vec::new(),
                cpu_seconds,
                error: Some(e.to_string()),
            }),
        }
    }
    // The schemes' points first, so that the exact curves keep their colours after them.
    clouds.append(&mut figure.series);
    figure.series = clouds;
    let mut norms: Vec<String> = case.norms.iter().map(|s| s.to_string()).collect();
    norms.push("abs(dE/E)".into());
    Comparison {
        norms,
        runs,
        figure,
    }
}
