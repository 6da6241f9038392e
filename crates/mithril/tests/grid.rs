//! Grid runs from a parameter file (`[grid]`): the driver, its snapshots read back, the
//! conservation through reflecting walls, and the checked inputs.

use crate::common;

use hdf5_metno as hdf5;
use mithril::parameters::Parameters;
use mithril::simulation::{self, Silent};

const SOD: &str = include_str!("../../../examples/sod_1d.toml");

/// `examples/sod_1d.toml` with `grid.cells = [400]`: five snapshots (t = 0, 0.05, ..., 0.2), the
/// last one's `Grid/Density` within the SPH Sod threshold (L1 < 5e-3 over abs(x) < 0.4) of the
/// exact solution (measured 1.58e-3), and mass and energy conserved to round-off between the
/// mirror walls (measured 1.2e-14).
#[test]
fn sod_on_the_grid_from_the_example() {
    let (params, dir) = common::params("grid-sod", SOD, &["grid.cells=[400]"]);
    let summary = simulation::run(params, &mut Silent).expect("grid run");
    assert_eq!(summary.snapshots.len(), 5);
    let last = dir.join("grid_0004.hdf5");
    assert_eq!(summary.snapshots[4], last);
    let file = hdf5::File::open(&last).unwrap();
    let time: f64 = file
        .group("Header")
        .unwrap()
        .attr("Time")
        .unwrap()
        .read_scalar()
        .unwrap();
    assert!((time - 0.2).abs() < 1e-12);
    let rho: Vec<f64> = file.dataset("Grid/Density").unwrap().read_raw().unwrap();
    assert_eq!(rho.len(), 400);
    let exact = crate::shock_tubes::sod_exact();
    let (mut l1, mut n) = (0.0, 0);
    for (i, r) in rho.iter().enumerate() {
        let x = -0.5 + (i as f64 + 0.5) / 400.0;
        if x.abs() < 0.4 {
            l1 += (r - exact.solution_at(x, 0.0, 0.2).density).abs();
            n += 1;
        }
    }
    let l1 = l1 / n as f64;
    let dm = (summary.last.mass / summary.initial.mass - 1.0).abs();
    let de = common::energy_error(&summary);
    eprintln!("grid Sod 400 from the example: L1(rho) {l1:.3e}; mass {dm:.1e}, energy {de:.1e}");
    assert!(l1 < 5e-3, "L1(rho) = {l1:.3e}");
    // Round-off: each of the 400 cells rounds its update at ~1e-16 on each of ~600 steps,
    // eps sqrt(cells x steps) ~ 5e-14; the walls pass exactly nothing (S* = 0 between mirrored
    // states, `hydro::riemann`).
    assert!(dm < 1e-13 && de < 1e-13, "mass {dm:e} energy {de:e}");
}

/// A grid needs one cell count per dimension and an initial state it can sample.
#[test]
fn grid_inputs_are_checked() {
    let err = Parameters::from_toml_str(SOD, "sod", &["grid.cells=[400, 10]".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("grid.cells") && err.contains("one entry per dimension"),
        "{err}"
    );
    let sedov = include_str!("../../../examples/sedov_3d.toml");
    let err = Parameters::from_toml_str(sedov, "sedov", &["grid.cells=[8, 8, 8]".into()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("ics.kind") && err.contains("sedov"), "{err}");
}
