//! The fourth-order Hermite N-body integrator (`nbody`) against exact two- and three-body
//! solutions and the energy of a star cluster.

use mithril::math::Vector;
use mithril::nbody::{Hermite, Scratch, Stars, ics};

fn energy<const D: usize>(s: &Stars<D>) -> f64 {
    s.kinetic_energy() + s.potential_energy()
}

/// Evolves `stars` over `spans` consecutive spans of length `span`; returns the star steps.
fn evolve<const D: usize>(h: &Hermite, stars: &mut Stars<D>, span: f64, spans: usize) -> u64 {
    let mut scratch = Scratch::default();
    h.initialise(stars, &mut scratch);
    let mut steps = 0;
    for _ in 0..spans {
        steps += h
            .evolve(stars, span, &mut scratch)
            .expect("no collapse")
            .star_steps;
    }
    steps
}

/// Relative energy error of the e = 0.9 Kepler binary after 100 orbits at accuracy `eta`, and
/// the star steps taken.
fn kepler_error(eta: f64) -> (f64, u64, f64) {
    let (m1, m2, a, e) = (0.6, 0.4, 1.0, 0.9);
    let mut s = ics::binary::<3>(m1, m2, a, e, 1.0);
    let h = Hermite {
        eta,
        g: 1.0,
        eps2: 0.0,
        corrections: 1,
    };
    let mut scratch = Scratch::default();
    h.initialise(&mut s, &mut scratch);
    let start = s.clone();
    let e0 = energy(&s);
    let period = ics::kepler_period(m1 + m2, a, 1.0);
    let steps = evolve(&h, &mut s, period, 100);
    // After whole periods the binary is back at apocentre.
    let sep0 = start.pos[1] - start.pos[0];
    let sep = s.pos[1] - s.pos[0];
    (
        (energy(&s) - e0).abs() / e0.abs(),
        steps,
        (sep - sep0).norm() / sep0.norm(),
    )
}

#[test]
fn kepler_binary_e09_conserves_energy_at_fourth_order() {
    // eta = 0.0125 is about 2800 steps per orbit; the apocentre-to-apocentre energy error
    // then falls by about 40 per halving (the pericentre passages dominate).
    let (err, steps, drift) = kepler_error(0.025);
    let (err_half, steps_half, drift_half) = kepler_error(0.0125);
    println!(
        "eta 0.025: dE/E {err:.3e} ({steps} steps, orbit offset {drift:.3e}); \
         eta 0.0125: dE/E {err_half:.3e} ({steps_half} steps, offset {drift_half:.3e}); \
         ratio {:.2}",
        err / err_half
    );
    assert!(
        err_half <= 1e-8,
        "energy error {err_half:.3e} after 100 orbits"
    );
    assert!(
        err / err_half >= 12.0,
        "order: errors {err:.3e} -> {err_half:.3e}"
    );
}

#[test]
fn figure_eight_returns_after_one_period() {
    let mut s = ics::figure_eight::<2>();
    let start = s.clone();
    let h = Hermite {
        eta: 0.05,
        g: 1.0,
        eps2: 0.0,
        corrections: 1,
    };
    let steps = evolve(&h, &mut s, ics::FIGURE_EIGHT_PERIOD / 8.0, 8);
    let worst = (0..3)
        .map(|i| (s.pos[i] - start.pos[i]).norm())
        .fold(0.0, f64::max);
    println!("figure-eight: largest position offset after one period {worst:.3e} ({steps} steps)");
    assert!(worst < 1e-6, "offset {worst:.3e}");
    // Individual steps break the pairwise symmetry of the kicks: momentum is conserved to
    // the integration error, not to round-off.
    let p = s.momentum();
    println!("figure-eight: total momentum after one period {p:?}");
    assert!(p.iter().all(|c| c.abs() < 1e-6), "{p:?}");
}

#[test]
fn plummer_cluster_of_1000_stars_conserves_energy_over_a_crossing_time() {
    // Henon units: M = G = 1, E = -1/4, scale radius 3 pi / 16, crossing time 2 sqrt(2).
    let mut s = ics::plummer(1000, 1.0, 3.0 * std::f64::consts::PI / 16.0, 7).unwrap();
    let eps = 1e-3;
    let h = Hermite {
        eta: 0.1,
        g: 1.0,
        eps2: eps * eps,
        corrections: 1,
    };
    let mut scratch = Scratch::default();
    h.initialise(&mut s, &mut scratch);
    let e0 = energy(&s);
    let p0: Vector<3> = Vector(s.momentum());
    let t_cross = 2.0 * 2f64.sqrt();
    let clock = std::time::Instant::now();
    let steps = evolve(&h, &mut s, t_cross / 4.0, 4);
    let err = (energy(&s) - e0).abs() / e0.abs();
    let dp = (Vector(s.momentum()) - p0).norm();
    println!(
        "Plummer N = 1000: E0 = {e0:.6}, |dE/E| = {err:.3e}, |dp| = {dp:.3e}, {steps} star \
         steps in {:.2} s",
        clock.elapsed().as_secs_f64()
    );
    assert!((e0 + 0.25).abs() < 0.03, "E0 = {e0}");
    assert!(err < 1e-6, "energy error {err:.3e}");
}
