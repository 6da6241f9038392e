//! The lecture's colliding flows: two streams meet head-on and form a dense layer at rest
//! bounded by two outward shocks. The post-shock state and shock speed follow from the
//! Rankine-Hugoniot conditions (here via the exact Riemann solver, whose symmetric two-shock
//! solution is exactly that); without viscosity the streams interpenetrate instead.

use crate::common;

use mithril::analysis::riemann::{PrimitiveState, RiemannProblem, Wave};

const FLOWS: &str = r#"
[simulation]
dimensions = 1
t_end = 0.3
[eos]
gamma = 1.6666666666666667
[viscosity]
form = "monaghan97"
[boundary]
box_min = [-1.0]
box_max = [1.0]
x = "periodic"
[ics]
kind = "colliding_flows"
density = 1.0
pressure = 0.1
speed = 1.0
resolution = 400
"#;

fn exact() -> (f64, f64) {
    let l = PrimitiveState {
        density: 1.0,
        velocity: 1.0,
        pressure: 0.1,
    };
    let r = PrimitiveState {
        density: 1.0,
        velocity: -1.0,
        pressure: 0.1,
    };
    let rp = RiemannProblem::new(l, r, 5.0 / 3.0).unwrap();
    let star = rp.star_region();
    let speed = match rp.waves().right {
        Wave::Shock { speed } => speed,
        other => panic!("expected a shock, got {other:?}"),
    };
    (star.density_right, speed)
}

#[test]
fn layer_density_and_shock_speed_match_rankine_hugoniot() {
    let (rho_star, shock_speed) = exact();
    let (sim, summary) = common::run::<1>("flows", FLOWS, &[]);
    let p = &sim.parts;
    // Layer density: median over the inner half of the layer (away from the wall-heating dip
    // at x = 0 and the smeared shocks).
    let x_shock = shock_speed * sim.time;
    let mut inner: Vec<f64> = (0..p.len())
        .filter(|&i| {
            let x = p.pos[i][0].abs();
            x > 0.25 * x_shock && x < 0.75 * x_shock
        })
        .map(|i| p.rho[i])
        .collect();
    inner.sort_by(f64::total_cmp);
    let rho_layer = inner[inner.len() / 2];
    // Shock position: where the density crosses the mean of the pre- and post-shock values.
    let half = 0.5 * (1.0 + rho_star);
    let x_measured = (0..p.len())
        .filter(|&i| p.pos[i][0] > 0.0 && p.pos[i][0] < 0.8 && p.rho[i] > half)
        .map(|i| p.pos[i][0])
        .fold(0.0, f64::max);
    let speed_measured = x_measured / sim.time;
    eprintln!(
        "layer rho {rho_layer:.4} (RH {rho_star:.4}), shock speed {speed_measured:.4} (RH {shock_speed:.4})"
    );
    assert!(
        (rho_layer / rho_star - 1.0).abs() < 0.05,
        "layer density {rho_layer} vs {rho_star}"
    );
    assert!(
        (speed_measured / shock_speed - 1.0).abs() < 0.05,
        "shock speed {speed_measured} vs {shock_speed}"
    );
    assert!(common::momentum_error(&sim, &summary) < 1e-12);
    assert!(common::energy_error(&summary) < 1e-3);
}

/// Without viscosity nothing stops the streams: at Mach 24 (P = 0.001) particles of the left
/// stream slip between those of the right one and end up deep in the right half (the lecture's
/// "Oops!"), whereas with viscosity none passes x = 0 by more than a smoothing length. This
/// needs 2D: in 1D particles cannot pass each other, they bounce.
#[test]
fn without_viscosity_the_streams_interpenetrate() {
    let sets2d = [
        "simulation.dimensions=2",
        "simulation.t_end=0.2",
        "boundary.box_min=[-1.0, 0.0]",
        "boundary.box_max=[1.0, 0.1]",
        "boundary.y=\"periodic\"",
        "ics.pressure=0.001",
        "ics.resolution=200",
        "ics.lattice=\"hcp\"",
    ];
    let penetration = |extra: &[&str], name: &str| {
        let mut sets: Vec<&str> = sets2d.to_vec();
        sets.extend_from_slice(extra);
        let mut sim = common::build::<2>(name, FLOWS, &sets);
        let left: std::collections::HashSet<u64> = (0..sim.parts.len())
            .filter(|&i| sim.parts.pos[i][0] < 0.0)
            .map(|i| sim.parts.id[i])
            .collect();
        sim.run(&mut mithril::simulation::Silent).unwrap();
        let p = &sim.parts;
        let h0 = p.h.iter().cloned().fold(f64::INFINITY, f64::min);
        let deepest = (0..p.len())
            .filter(|&i| left.contains(&p.id[i]) && p.pos[i][0] < 0.9)
            .map(|i| p.pos[i][0])
            .fold(f64::NEG_INFINITY, f64::max);
        (deepest, h0)
    };
    let (with, h) = penetration(&[], "flows_visc");
    let (without, _) = penetration(&["viscosity.form=\"none\""], "flows_novisc");
    eprintln!(
        "deepest left-stream particle: {with:.4} with viscosity, {without:.4} without (h = {h:.4})"
    );
    assert!(
        with < h,
        "with viscosity a left particle reached x = {with}"
    );
    assert!(
        without > 10.0 * h,
        "without viscosity the deepest left particle is only at {without}"
    );
}
