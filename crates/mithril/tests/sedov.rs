//! Sedov-Taylor blast: the radius of the density peak against the similarity solution
//! (Kamm & Timmes 2007), and total energy conservation.

use crate::common;

use mithril::analysis::sedov::Sedov;
use mithril::hydro::Hydrodynamics;
use mithril::hydro::gradh_sph::GradhSph;
use mithril::kernel::M4;
use mithril::simulation::FromParameters;

const SEDOV: &str = r#"
[simulation]
dimensions = 3
t_end = 0.1
[eos]
gamma = 1.6666666666666667
[boundary]
box_min = [-0.5, -0.5, -0.5]
box_max = [0.5, 0.5, 0.5]
x = "periodic"
y = "periodic"
z = "periodic"
[ics]
kind = "sedov"
energy = 1.0
density = 1.0
resolution = 32
"#;

/// Radius of the peak of the radially binned mean density (bins of half a lattice spacing).
fn peak_radius<const D: usize, S: Hydrodynamics<D>>(
    sim: &mithril::simulation::Simulation<D, S>,
    dx: f64,
) -> f64 {
    let width = 0.5 * dx;
    let nbins = (0.5 / width) as usize;
    let mut sum = vec![0.0; nbins];
    let mut count = vec![0usize; nbins];
    for i in 0..sim.parts.len() {
        let r = sim.parts.pos[i].norm();
        let b = (r / width) as usize;
        if b < nbins {
            sum[b] += sim.parts.rho[i];
            count[b] += 1;
        }
    }
    let (best, _) = (0..nbins)
        .filter(|&b| count[b] > 0)
        .map(|b| (b, sum[b] / count[b] as f64))
        .fold((0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc });
    (best as f64 + 0.5) * width
}

fn check<const D: usize>(name: &str, n: usize, tolerance: f64) {
    check_with::<D, GradhSph<M4>>(name, n, tolerance, &[]);
}

/// The blast at `n` particles per unit length with scheme `S` (selected by `extra`): the density
/// peak within `tolerance` of the Sedov-Taylor radius, energy to 1% and momentum to 1e-12.
/// Returns the relative energy error.
pub(crate) fn check_with<const D: usize, S: Hydrodynamics<D> + FromParameters>(
    name: &str,
    n: usize,
    tolerance: f64,
    extra: &[&str],
) -> f64 {
    let mut sets = match D {
        2 => vec![
            "simulation.dimensions=2".to_string(),
            "boundary.box_min=[-0.5, -0.5]".to_string(),
            "boundary.box_max=[0.5, 0.5]".to_string(),
            "boundary.z=\"open\"".to_string(),
            format!("ics.resolution={n}"),
        ],
        _ => vec![format!("ics.resolution={n}")],
    };
    sets.extend(extra.iter().map(|s| s.to_string()));
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let (sim, summary) = common::run_with::<D, S>(name, SEDOV, &sets);
    let exact = Sedov::new(5.0 / 3.0, D, 1.0, 1.0).unwrap();
    let r_exact = exact.shock_radius(sim.time);
    let r_peak = peak_radius(&sim, 1.0 / n as f64);
    let de = common::energy_error(&summary);
    eprintln!(
        "{name}: peak radius {r_peak:.4} vs Sedov-Taylor {r_exact:.4} ({:+.2}%), energy error {de:.2e}",
        100.0 * (r_peak / r_exact - 1.0)
    );
    assert!(
        (r_peak / r_exact - 1.0).abs() < tolerance,
        "{name}: peak at {r_peak}, exact {r_exact}"
    );
    assert!(de < 0.01, "{name}: energy error {de:.3e}");
    assert!(common::momentum_error(&sim, &summary) < 1e-12);
    de
}

#[test]
fn sedov_2d_64() {
    check::<2>("sedov2d", 64, 0.05);
}

/// Long tier: `cargo test --release -- --ignored`.
#[test]
#[ignore = "long tier: 3D Sedov at 32^3"]
fn sedov_3d_32() {
    check::<3>("sedov3d32", 32, 0.05);
}

/// Long tier: `cargo test --release -- --ignored`.
#[test]
#[ignore = "long tier: 3D Sedov at 64^3"]
fn sedov_3d_64() {
    check::<3>("sedov3d64", 64, 0.03);
}
