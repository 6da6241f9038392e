//! Self-gravitating gas against analytic and reference solutions: the free fall of a cold
//! uniform sphere and the Jeans instability (`tests/self_gravity.rs`), the hydrostatic n = 1
//! polytrope (`tests/polytrope.rs`) and the Evrard (1988) collapse (`tests/evrard.rs`), with
//! their setups and thresholds.

use std::path::Path;

use super::schemes::{Case, Comparison, compare};
use super::{Check, Figure, Outcome, Series, Sim, Tier, build_text, curve, points};
use crate::analysis::profiles::{
    LogBins, ReferenceTable, centre_of_mass, mean_bin_deviation, radial_profile, radial_velocities,
    radii,
};
use crate::error::{Error, Result};
use crate::hydro::SchemeKind;
use crate::ics::polytrope::{density, mass_fraction};
use crate::particles::Particles;

/// Steps `sim` with the global timestep until `t`.
fn step_to<const D: usize>(sim: &mut Sim<D>, t: f64) -> Result<()> {
    while sim.time() < t * (1.0 - 1e-12) {
        let dt = sim.timestep().min(t - sim.time());
        sim.advance(dt)?;
    }
    Ok(())
}

/// Radius enclosing half the mass, about the centre of mass.
fn half_mass_radius(p: &Particles<3>) -> f64 {
    let r = radii(&p.pos, centre_of_mass(&p.pos, &p.mass));
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| r[a].total_cmp(&r[b]));
    let half = 0.5 * p.total_mass();
    let mut acc = 0.0;
    for i in order {
        acc += p.mass[i];
        if acc >= half {
            return r[i];
        }
    }
    f64::NAN
}

/// Free fall of a pressureless uniform sphere: every shell follows the same cycloid,
/// r / r0 = cos^2(beta), t / t_ff = (2/pi)(beta + sin(beta) cos(beta)) (Binney & Tremaine
/// 2008, sec. 2.2.2), solved for beta by bisection.
fn free_fall_radius_ratio(t_over_tff: f64) -> f64 {
    let f = |b: f64| 2.0 / std::f64::consts::PI * (b + b.sin() * b.cos()) - t_over_tff;
    let (mut lo, mut hi) = (0.0, std::f64::consts::FRAC_PI_2);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi)).cos().powi(2)
}

const COLD_SPHERE: &str = r#"
[simulation]
dimensions = 3
t_end = 1.0
[output]
snapshot_dt = 10.0
[eos]
gamma = 1.6666666666666667
[time]
accel = 0.1
[viscosity]
form = "none"
[gravity]
enabled = true
multipole = "quadrupole"
theta = 0.5
[ics]
kind = "cold_sphere"
"#;

/// The half-mass radius follows free fall within 2% at every tenth of t_ff up to 0.9 t_ff
/// (t_ff = (pi/2) sqrt(R^3 / (2 G M)), M = R = G = 1), and total energy is conserved to 1%
/// (`cold_sphere_free_fall`: 2% checked at 0.3, 0.5, ..., 0.9 t_ff). Quick N = 4000, full
/// N = 24000.
pub(super) fn free_fall(tier: Tier, dir: &Path) -> Result<Outcome> {
    let n = match tier {
        Tier::Quick => 4000,
        Tier::Full => 24000,
    };
    let mut sim = build_text::<3>(COLD_SPHERE, &[format!("ics.particles={n}")], dir)?;
    let t_ff = std::f64::consts::FRAC_PI_2 * 0.5f64.sqrt();
    let r0 = half_mass_radius(sim.parts());
    let e0 = sim.conserved().total_energy();
    let mut worst: f64 = 0.0;
    let (mut ts, mut rs) = (vec![0.0], vec![1.0]);
    for k in 1..=9 {
        let frac = 0.1 * k as f64;
        step_to(&mut sim, frac * t_ff)?;
        let r = half_mass_radius(sim.parts()) / r0;
        worst = worst.max((r / free_fall_radius_ratio(frac) - 1.0).abs());
        ts.push(frac);
        rs.push(r);
    }
    let de = ((sim.conserved().total_energy() - e0) / e0).abs();
    let src = "tests/self_gravity.rs (cold_sphere_free_fall)";
    let figure = Figure {
        title: format!("cold sphere free fall, N = {}", sim.parts().len()),
        x_label: "t / t_ff".into(),
        y_label: "half-mass radius / initial".into(),
        series: vec![
            Series {
                label: "SPH + tree gravity".into(),
                x: ts,
                y: rs,
                points: true,
            },
            curve("free fall (cycloid)", 0.0, 0.9, 300, free_fall_radius_ratio),
        ],
    };
    Ok(Outcome {
        map: None,
        panels: Vec::new(),
        particles: sim.parts().len(),
        checks: vec![
            Check::at_most("max abs(r_half/r_ff - 1)", worst, 0.02, src),
            Check::at_most("energy error", de, 0.01, src),
        ],
        figure,
    })
}

const POLYTROPE: &str = r#"
[simulation]
dimensions = 3
[output]
snapshot_dt = 100.0
[relaxation]
duration = 3.0
damping_time = 0.2
[eos]
gamma = 2.0
[gravity]
enabled = true
multipole = "quadrupole"
mac = "geometric"
theta = 0.5
[tree]
leaf_size = 16
[ics]
kind = "polytrope"
"#;

/// Mean density and mean sound speed of the innermost `fraction` of the mass.
fn central(sim: &Sim<3>, fraction: f64) -> (f64, f64) {
    let p = sim.parts();
    let r = radii(&p.pos, centre_of_mass(&p.pos, &p.mass));
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| r[a].total_cmp(&r[b]));
    let target = fraction * p.total_mass();
    let (mut m, mut rho, mut cs) = (0.0, 0.0, 0.0);
    for &i in &order {
        if m >= target {
            break;
        }
        m += p.mass[i];
        rho += p.mass[i] * p.rho[i];
        cs += p.mass[i] * p.sound_speed[i];
    }
    (rho / m, cs / m)
}

/// The model's mean density over the innermost `fraction` of the mass, by the midpoint rule
/// on rho dm = rho 4 pi r^2 rho dr out to m(r) = fraction (M = R = 1; rho = rho_c sin(xi)/xi,
/// Chandrasekhar 1939 for n = 1).
fn model_central(fraction: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if mass_fraction(mid) < fraction {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let n = 20_000;
    let dr = lo / n as f64;
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..n {
        let r = (k as f64 + 0.5) * dr;
        let rho = density(1.0, 1.0, r);
        let dm = 4.0 * std::f64::consts::PI * r * r * rho * dr;
        num += rho * dm;
        den += dm;
    }
    num / den
}

/// n = 1 polytrope (gamma = 2, M = R = G = 1), relaxed for 3 time units, then five
/// sound-crossing times t_sc = R / c_s(centre): the central density (mean over the inner 2% of
/// the mass) within 5% of the model's after relaxing, within 2% of its relaxed value after
/// every step, energy to 1% (`polytrope_holds_its_central_density`, where the thresholds are
/// justified). Quick N = 3000, full N = 24000 (the long-tier test's size, same thresholds).
pub(super) fn polytrope(tier: Tier, dir: &Path) -> Result<Outcome> {
    let n = match tier {
        Tier::Quick => 3000,
        Tier::Full => 24000,
    };
    let mut sim = build_text::<3>(POLYTROPE, &[format!("ics.particles={n}")], dir)?;
    sim.relax()?;
    let (rho0, cs0) = central(&sim, 0.02);
    let offset = rho0 / model_central(0.02) - 1.0;
    let e0 = sim.conserved().total_energy();
    let t_end = 5.0 / cs0;
    let mut worst: f64 = 0.0;
    while sim.time() < t_end * (1.0 - 1e-12) {
        let dt = sim.timestep().min(t_end - sim.time());
        sim.advance(dt)?;
        worst = worst.max((central(&sim, 0.02).0 / rho0 - 1.0).abs());
    }
    let de = ((sim.conserved().total_energy() - e0) / e0).abs();
    let p = sim.parts();
    let r = radii(&p.pos, centre_of_mass(&p.pos, &p.mass));
    let src = "tests/polytrope.rs";
    let figure = Figure {
        title: format!("n = 1 polytrope, N = {}, after 5 t_sc", p.len()),
        x_label: "r / R".into(),
        y_label: "density".into(),
        series: vec![
            points(
                "SPH + tree gravity",
                (0..p.len()).map(|i| (r[i], p.rho[i])),
                p.len(),
                6000,
            ),
            curve("Lane-Emden n = 1", 0.0, 1.0, 400, |r| density(1.0, 1.0, r)),
        ],
    };
    Ok(Outcome {
        map: None,
        panels: Vec::new(),
        particles: p.len(),
        checks: vec![
            Check::at_most("abs(rho_c,relaxed/model - 1)", offset.abs(), 0.05, src),
            Check::at_most("max abs(rho_c/rho_c0 - 1)", worst, 0.02, src),
            Check::at_most("energy error", de, 0.01, src),
        ],
        figure,
    })
}

const JEANS: &str = r#"
[simulation]
dimensions = 3
t_end = 0.6
[output]
snapshot_dt = 10.0
[eos]
kind = "isothermal"
sound_speed = 0.3
[gravity]
enabled = true
multipole = "quadrupole"
theta = 0.5
[boundary]
box_min = [0.0, 0.0, 0.0]
box_max = [1.0, 1.0, 1.0]
x = "periodic"
y = "periodic"
z = "periodic"
[ics]
kind = "jeans_wave"
density = 1.0
sound_speed = 0.3
amplitude = 0.01
resolution = 16
growing_mode = true
"#;

/// Amplitude A of rho = rho0 (1 + A cos(k x)) from the particle positions:
/// A = 2 sum_i m_i cos(k x_i) / sum_i m_i.
fn mode_amplitude(p: &Particles<3>, k: f64) -> f64 {
    2.0 * (0..p.len())
        .map(|i| p.mass[i] * (k * p.pos[i][0]).cos())
        .sum::<f64>()
        / p.total_mass()
}

/// A Jeans-unstable plane wave (lambda = L = 1, isothermal c_s = 0.3, rho0 = G = 1) in a
/// periodic box with Ewald gravity, started in its growing mode: the least-squares slope of
/// ln A(t) sampled every 0.05 up to t = 0.6 is the linear-theory rate
/// Gamma = sqrt(4 pi G rho0 - c_s^2 k^2) (the Jeans 1902 dispersion relation
/// omega^2 = c_s^2 k^2 - 4 pi G rho0 on its unstable branch) within 5%
/// (`tests/self_gravity.rs`, `jeans_wave_grows_at_the_linear_rate`, 16^3). Both tiers, at the
/// test's 16^3 (a few seconds: the Ewald correction comes from the grid's expansions).
pub(super) fn jeans(_tier: Tier, dir: &Path) -> Result<Outcome> {
    let n = 16;
    let k = 2.0 * std::f64::consts::PI;
    let rate = crate::ics::jeans_wave::jeans_growth_rate(1.0, 0.3, k).expect("unstable wave");
    let mut sim = build_text::<3>(JEANS, &[format!("ics.resolution={n}")], dir)?;
    let a0 = mode_amplitude(sim.parts(), k);
    let (mut ts, mut amps) = (vec![0.0], vec![1.0]);
    for s in 1..=12 {
        step_to(&mut sim, 0.05 * s as f64)?;
        ts.push(sim.time());
        amps.push(mode_amplitude(sim.parts(), k) / a0);
    }
    // Least-squares slope of ln A(t).
    let m = ts.len() as f64;
    let mt = ts.iter().sum::<f64>() / m;
    let ml = amps.iter().map(|a| a.ln()).sum::<f64>() / m;
    let slope = ts
        .iter()
        .zip(&amps)
        .map(|(t, a)| (t - mt) * (a.ln() - ml))
        .sum::<f64>()
        / ts.iter().map(|t| (t - mt).powi(2)).sum::<f64>();
    let src = "tests/self_gravity.rs (Jeans 16^3)";
    Ok(Outcome {
        map: None,
        panels: Vec::new(),
        particles: sim.parts().len(),
        checks: vec![
            Check::reported("growth rate Gamma (fit)", slope, src),
            Check::reported("linear theory Gamma", rate, src),
            Check::at_most(
                "abs(Gamma/Gamma_lin - 1)",
                (slope / rate - 1.0).abs(),
                0.05,
                src,
            ),
        ],
        figure: Figure {
            title: format!("Jeans wave, {n}^3, lambda = L, c_s = 0.3: Gamma = {rate:.3}"),
            x_label: "t".into(),
            y_label: "A(t) / A(0)".into(),
            series: vec![
                Series {
                    label: "SPH + Ewald gravity".into(),
                    x: ts,
                    y: amps,
                    points: true,
                },
                curve("linear theory exp(Gamma t)", 0.0, 0.6, 200, |t| {
                    (rate * t).exp()
                }),
            ],
        },
    })
}

const EVRARD: &str = r#"
[simulation]
dimensions = 3
t_end = 0.8
[output]
snapshot_dt = 10.0
[eos]
gamma = 1.6666666666666667
[viscosity]
form = "monaghan97"
beta = 2.0
switch = "cullen_dehnen"
alpha_min = 0.0
alpha_max = 1.0
[gravity]
enabled = true
multipole = "quadrupole"
mac = "geometric"
theta = 0.5
[tree]
leaf_size = 16
[ics]
kind = "evrard"
u = 0.05
"#;

/// The Evrard reference solution at t = 0.8 (columns r, rho, u, v_r), compiled into the
/// library (`analysis::evrard`).
fn evrard_reference() -> Result<ReferenceTable> {
    crate::analysis::evrard::reference().map_err(|e| Error::Reference(e.to_string()))
}

/// log10 of the reference density against log10 r, for the Evrard figures.
fn reference_curve(table: &ReferenceTable) -> Series {
    let (r0, r1) = table.range();
    let (a, b) = (r0.max(0.005).log10(), r1.min(1.0).log10());
    curve("reference (1D, t = 0.8)", a, b, 400, |lr| {
        table
            .interpolate(1, 10f64.powf(lr))
            .map_or(f64::NAN, f64::log10)
    })
}

/// Evrard (1988) collapse to t = 0.8 against the 1D reference (`tests/evrard.rs`, where the
/// metrics and the setup are explained): 20 log bins over 0.01 < r < 0.8, mean over bins of
/// abs(log10 rho - log10 rho_ref) and abs(v_r - v_ref), Cullen & Dehnen (2010) switch, energy
/// to 1% at every step. Quick: the CI size N = 5000 (thresholds 0.195 and 0.111, at least 18 of
/// 20 bins, `evrard_collapse_coarse`; about 12 s). Full: that and GANDALF's N = 24000 (no
/// worse than GANDALF's grad-h SPH: 0.097 and 0.189, all 20 bins,
/// `evrard_24000_profiles_no_worse_than_gandalf`; both took 132 s in the last full run).
pub(super) fn evrard(tier: Tier, dir: &Path) -> Result<Outcome> {
    let table = evrard_reference()?;
    let ci = (5000, 0.195, 0.111, 18, "tests/evrard.rs (N = 5000)");
    let gandalf = (
        24_000,
        0.097,
        0.189,
        20,
        "tests/evrard.rs (N = 24000, GANDALF)",
    );
    let runs = match tier {
        Tier::Quick => vec![ci],
        Tier::Full => vec![ci, gandalf],
    };
    let mut checks = Vec::new();
    let mut series = Vec::new();
    let mut particles = 0;
    for (n, rho_max, v_max, bins_min, src) in runs {
        let mut sim = build_text::<3>(
            EVRARD,
            &[format!("ics.particles={n}")],
            &dir.join(format!("n{n}")),
        )?;
        let e0 = sim.conserved().total_energy();
        let mut de: f64 = 0.0;
        while sim.time() < 0.8 * (1.0 - 1e-12) {
            let dt = sim.timestep().min(0.8 - sim.time());
            sim.advance(dt)?;
            let e = sim.conserved().total_energy();
            de = de.max(((e - e0) / e0).abs());
        }
        let p = sim.parts();
        let centre = centre_of_mass(&p.pos, &p.mass);
        let v_centre = centre_of_mass(&p.vel, &p.mass);
        let r = radii(&p.pos, centre);
        let vr = radial_velocities(&p.pos, &p.vel, centre, v_centre);
        let bins = LogBins::new(0.01, 0.8, 20);
        let profile = radial_profile(&r, &p.mass, &[&p.rho, &vr], &bins);
        let (drho, used) = mean_bin_deviation(&profile, 0, |x| table.interpolate(1, x), true);
        let (dv, _) = mean_bin_deviation(&profile, 1, |x| table.interpolate(3, x), false);
        let m = p.len();
        checks.push(Check::at_least(
            &format!("N={m}: bins used of 20"),
            used as f64,
            bins_min as f64,
            src,
        ));
        checks.push(Check::at_most(
            &format!("N={m}: mean abs(dlog10 rho)"),
            drho,
            rho_max,
            src,
        ));
        checks.push(Check::at_most(
            &format!("N={m}: mean abs(dv_r)"),
            dv,
            v_max,
            src,
        ));
        checks.push(Check::at_most(
            &format!("N={m}: max energy error"),
            de,
            0.01,
            src,
        ));
        let filled: Vec<&_> = profile.iter().filter(|b| b.count > 0).collect();
        series.push(Series {
            label: format!("SPH density, N = {m} (bin means)"),
            x: filled.iter().map(|b| b.radius.log10()).collect(),
            y: filled.iter().map(|b| b.means[0].log10()).collect(),
            points: true,
        });
        particles = m;
    }
    series.push(reference_curve(&table));
    Ok(Outcome {
        map: None,
        panels: Vec::new(),
        particles,
        checks,
        figure: Figure {
            title: "Evrard collapse, t = 0.8, Cullen-Dehnen switch".into(),
            x_label: "log10 r".into(),
            y_label: "log10 density".into(),
            series,
        },
    })
}

/// The N = 5000 Evrard collapse with each scheme: the two profile metrics of `evrard` (mean
/// over the 20 bins of abs(dlog10 rho) and abs(dv_r) against the 1D reference at t = 0.8).
pub(super) fn evrard_schemes(_tier: Tier, dir: &Path, schemes: &[SchemeKind]) -> Comparison {
    let table = evrard_reference().ok();
    let bins = LogBins::new(0.01, 0.8, 20);
    let profile_of = |s: &Sim<3>| {
        let p = s.parts();
        let centre = centre_of_mass(&p.pos, &p.mass);
        let v_centre = centre_of_mass(&p.vel, &p.mass);
        let r = radii(&p.pos, centre);
        let vr = radial_velocities(&p.pos, &p.vel, centre, v_centre);
        radial_profile(&r, &p.mass, &[&p.rho, &vr], &bins)
    };
    let measure = |s: &Sim<3>| {
        let Some(table) = &table else {
            return vec![f64::NAN, f64::NAN];
        };
        let profile = profile_of(s);
        let (drho, _) = mean_bin_deviation(&profile, 0, |x| table.interpolate(1, x), true);
        let (dv, _) = mean_bin_deviation(&profile, 1, |x| table.interpolate(3, x), false);
        vec![drho, dv]
    };
    let profile = |s: &Sim<3>| {
        profile_of(s)
            .iter()
            .filter(|b| b.count > 0)
            .map(|b| (b.radius.log10(), b.means[0].log10()))
            .collect()
    };
    let series = table.iter().map(reference_curve).collect();
    let case = Case {
        text: EVRARD,
        sets: vec!["ics.particles=5000".into()],
        norms: &["mean abs(dlog10 rho)", "mean abs(dv_r)"],
        measure: &measure,
        profile: &profile,
        figure: Figure {
            title: "Evrard collapse, N = 5000, t = 0.8: all schemes (bin means)".into(),
            x_label: "log10 r".into(),
            y_label: "log10 density".into(),
            series,
        },
    };
    compare::<3>(case, schemes, dir)
}
