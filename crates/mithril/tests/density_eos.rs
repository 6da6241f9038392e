//! Equations of state that fix the pressure by the density: the barotropic law
//! P = c_0^2 rho [1 + (rho/rho_crit)^(gamma-1)] (Bate, Bonnell & Price 1995) and the polytrope
//! P = K rho^gamma. A sound wave travels at sqrt(dP/drho) of the law at the mean density, so
//! after one period of that speed it is back where it started, to the accuracy of the
//! adiabatic wave of the same speed; and the polytrope, whose u is its thermal energy
//! K rho^(gamma-1)/(gamma-1), conserves kinetic + thermal energy as an adiabatic gas does.

use crate::common;

/// L1(v_x) / (c A) after one period at `resolution`, with `sets` choosing the EOS of a wave
/// of speed 1, and the run's relative energy change.
fn wave_error(name: &str, resolution: usize, sets: &[&str]) -> (f64, f64) {
    let mut all = vec!["hydro.h_tolerance=1e-10"];
    all.extend_from_slice(sets);
    let (sim, summary) = common::run::<1>(name, &common::soundwave_text(1, resolution), &all);
    let p = &sim.parts;
    // The sound speed the Courant condition and the viscosity read is the law's, 1 to the
    // wave's O(A) variation (the isothermal c_0 = 0.645 of the barotropic law's low-density
    // limit would be far off).
    for i in 0..p.len() {
        let c = p.sound_speed[i];
        assert!(
            (c - 1.0).abs() < 5e-3,
            "{name}: sound speed {c} of particle {i}"
        );
    }
    (common::soundwave_l1(&sim), common::energy_error(&summary))
}

#[test]
fn sound_waves_travel_at_sqrt_dp_drho_of_the_law() {
    let (adiabatic, _) = wave_error("eos-adiabatic", 64, &["eos.gamma=1.6666666666666667"]);
    // Polytrope: gamma K rho0^(gamma-1) = 1 at rho0 = 1.
    let (poly, poly_energy) = wave_error(
        "eos-polytropic",
        64,
        &[
            r#"eos.kind="polytropic""#,
            "eos.gamma=1.6666666666666667",
            "eos.polytropic_constant=0.6",
        ],
    );
    // Barotropic at rho0 = rho_crit: c^2 = c_0^2 (1 + gamma) = 1 with gamma = 1.4.
    let c0 = (1.0f64 / 2.4).sqrt();
    let (baro, _) = wave_error(
        "eos-barotropic",
        64,
        &[
            r#"eos.kind="barotropic""#,
            "eos.gamma=1.4",
            "eos.rho_crit=1.0",
            &format!("eos.sound_speed={c0:.17}"),
        ],
    );
    // The same wave at the isothermal speed c_0 of the law's low-density limit would be
    // 1/c_0 - 1 = 55% of a period out of phase: an error of order 1.
    eprintln!(
        "sound wave, 64 particles, one period: L1(v)/(cA) adiabatic {adiabatic:.3e}, \
         polytropic {poly:.3e}, barotropic {baro:.3e}; polytrope energy change {poly_energy:.2e}"
    );
    assert!(adiabatic <= 2e-2, "adiabatic {adiabatic}");
    for (name, e) in [("polytropic", poly), ("barotropic", baro)] {
        assert!(e <= 2e-2, "{name}: L1 {e}");
    }
    assert!(
        poly_energy.abs() <= 1e-6,
        "polytrope energy change {poly_energy:.3e}"
    );
    // Second order, as the adiabatic wave (tests/initial_conditions.rs): the error falls at
    // least 3x from 32 to 64 particles.
    let (baro32, _) = wave_error(
        "eos-barotropic-32",
        32,
        &[
            r#"eos.kind="barotropic""#,
            "eos.gamma=1.4",
            "eos.rho_crit=1.0",
            &format!("eos.sound_speed={c0:.17}"),
        ],
    );
    eprintln!(
        "barotropic: L1 {baro32:.3e} at 32, {baro:.3e} at 64: ratio {:.2}",
        baro32 / baro
    );
    assert!(baro32 / baro >= 3.0, "barotropic: {baro32} -> {baro}");
}

#[test]
fn a_wave_speed_that_is_not_the_laws_is_refused() {
    let text = common::soundwave_text(1, 64);
    let err = mithril::parameters::Parameters::from_toml_str(
        &text,
        "eos-mismatch",
        &[
            r#"eos.kind="polytropic""#.into(),
            "eos.polytropic_constant=2.0".into(),
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("ics.sound_speed") && err.contains("sqrt(dP/drho)"),
        "{err}"
    );
    let err = mithril::parameters::Parameters::from_toml_str(
        &text,
        "eos-bad",
        &[r#"eos.kind="barotropic""#.into(), "eos.rho_crit=-1".into()],
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("eos.rho_crit"), "{err}");
}
