//! Every kind of bad input gives an error that names the key, its position and the problem.

use mithril::parameters::Parameters;

const SOD: &str = r#"[simulation]
dimensions = 1
t_end = 0.2

[eos]
gamma = 1.4

[boundary]
box_min = [-0.5]
box_max = [0.5]
x = "mirror"

[ics]
kind = "shock_tube"
particles_left = 400
left = { density = 1.0, pressure = 1.0 }
right = { density = 0.125, pressure = 0.1 }
"#;

fn error_of(text: &str, sets: &[&str]) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    match Parameters::from_toml_str(text, "run.toml", &sets) {
        Ok(_) => panic!("expected an error for:\n{text}\n{sets:?}"),
        Err(e) => e.to_string(),
    }
}

fn replaced(from: &str, to: &str) -> String {
    assert!(
        SOD.contains(from),
        "test setup: {from:?} not in the base file"
    );
    SOD.replacen(from, to, 1)
}

#[test]
fn the_base_file_is_valid() {
    let p = Parameters::from_toml_str(SOD, "run.toml", &[]).unwrap();
    assert_eq!(p.simulation.dimensions, 1);
    assert_eq!(p.eos.gamma, 1.4);
    // Defaults are filled in.
    assert_eq!(p.hydro.eta, 1.2);
}

#[test]
fn misspelt_key_suggests_the_right_one() {
    assert_eq!(
        error_of(&replaced("gamma = 1.4", "gama = 1.4"), &[]),
        "run.toml:6:1: eos.gama: unknown key; did you mean `gamma`? (allowed here: kind, gamma, sound_speed, rho_crit, polytropic_constant)"
    );
}

#[test]
fn misspelt_section_suggests_the_right_one() {
    assert_eq!(
        error_of(&replaced("[eos]", "[eso]"), &[]),
        "run.toml:5:2: eso: unknown section; did you mean `eos`?"
    );
}

#[test]
fn wrong_type_names_the_expected_type() {
    assert_eq!(
        error_of(&replaced("gamma = 1.4", "gamma = \"hot\""), &[]),
        "run.toml:6:9: eos.gamma: wrong type: expected a number, found string \"hot\""
    );
}

#[test]
fn unknown_choice_lists_the_allowed_values() {
    assert_eq!(
        error_of(&replaced("x = \"mirror\"", "x = \"mirorr\""), &[]),
        "run.toml:11:5: boundary.x: unknown value \"mirorr\"; did you mean `mirror`? (allowed: \"open\", \"periodic\", \"mirror\")"
    );
}

#[test]
fn gamma_must_exceed_one() {
    assert_eq!(
        error_of(&replaced("gamma = 1.4", "gamma = 1.0"), &[]),
        "run.toml:6:9: eos.gamma: must be greater than 1 (an ideal gas has gamma > 1), got 1"
    );
}

#[test]
fn dimensions_must_be_one_to_three() {
    assert_eq!(
        error_of(&replaced("dimensions = 1", "dimensions = 4"), &[]),
        "run.toml:2:14: simulation.dimensions: must be 1, 2 or 3, got 4"
    );
}

#[test]
fn box_max_must_exceed_box_min() {
    assert_eq!(
        error_of(&replaced("box_max = [0.5]", "box_max = [-0.7]"), &[]),
        "run.toml:10:11: boundary.box_max: box_max[0] = -0.7 must be greater than box_min[0] = -0.5"
    );
}

#[test]
fn box_corner_needs_one_entry_per_dimension() {
    assert_eq!(
        error_of(&replaced("box_min = [-0.5]", "box_min = [-0.5, 0.0]"), &[]),
        "run.toml:9:11: boundary.box_min: has 2 entries but simulation.dimensions = 1; give one per dimension"
    );
}

#[test]
fn negative_density_is_rejected() {
    assert_eq!(
        error_of(
            &replaced("right = { density = 0.125", "right = { density = -0.125"),
            &[]
        ),
        "run.toml:17:21: ics.right.density: must be positive, got -0.125"
    );
}

#[test]
fn negative_pressure_is_rejected() {
    assert_eq!(
        error_of(&replaced("pressure = 0.1 }", "pressure = -0.1 }"), &[]),
        "run.toml:17:39: ics.right.pressure: must be non-negative, got -0.1"
    );
}

#[test]
fn velocity_needs_one_entry_per_dimension() {
    assert_eq!(
        error_of(
            &replaced(
                "pressure = 1.0 }",
                "pressure = 1.0, velocity = [0.0, 1.0] }"
            ),
            &[]
        ),
        "run.toml:16:52: ics.left.velocity: has 2 entries but simulation.dimensions = 1"
    );
}

#[test]
fn interface_must_lie_inside_the_box() {
    assert_eq!(
        error_of(
            &replaced(
                "particles_left = 400",
                "particles_left = 400\ninterface = 0.5"
            ),
            &[]
        ),
        "run.toml:16:13: ics.interface: x = 0.5 must lie strictly inside the box (-0.5, 0.5)"
    );
}

#[test]
fn missing_required_key_is_named() {
    assert_eq!(
        error_of(&replaced("particles_left = 400\n", ""), &[]),
        "run.toml:13:1: ics.particles_left: required key is missing"
    );
}

#[test]
fn unknown_ics_kind_suggests() {
    assert_eq!(
        error_of(
            &replaced("kind = \"shock_tube\"", "kind = \"shocktube\""),
            &[]
        ),
        "run.toml:14:8: ics.kind: unknown value \"shocktube\"; did you mean `shock_tube`? (allowed: \"shock_tube\", \"sedov\", \"colliding_flows\", \"lattice\", \"file\", \"plummer\", \"cold_sphere\", \"evrard\", \"polytrope\", \"rotating_cloud\", \"bondi\", \"jeans_wave\", \"soundwave\", \"gresho\", \"khi\", \"noh\", \"square\", \"none\")"
    );
}

#[test]
fn eta_must_be_positive() {
    assert_eq!(
        error_of(SOD, &["hydro.eta=-1"]),
        "--set hydro.eta=-1: hydro.eta: must be positive, got -1"
    );
}

#[test]
fn courant_must_lie_in_the_unit_interval() {
    assert_eq!(
        error_of(SOD, &["time.courant=1.5"]),
        "--set time.courant=1.5: time.courant: must lie in (0, 1], got 1.5"
    );
}

#[test]
fn override_with_a_misspelt_key_is_caught() {
    assert_eq!(
        error_of(SOD, &["eos.gama=1.4"]),
        "--set eos.gama=1.4: eos.gama: unknown key; did you mean `gamma`? (allowed here: kind, gamma, sound_speed, rho_crit, polytropic_constant)"
    );
}

#[test]
fn override_without_equals_sign_is_caught() {
    assert_eq!(
        error_of(SOD, &["eos.gamma"]),
        "--set eos.gamma: expected key.path=value"
    );
}

#[test]
fn snapshot_interval_must_be_positive() {
    assert_eq!(
        error_of(SOD, &["output.snapshot_dt=0"]),
        "--set output.snapshot_dt=0: output.snapshot_dt: must be a positive time, got 0"
    );
}

#[test]
fn relaxation_times_are_checked() {
    assert_eq!(
        error_of(SOD, &["relaxation.duration=-1"]),
        "--set relaxation.duration=-1: relaxation.duration: must be a non-negative time, got -1"
    );
    assert_eq!(
        error_of(SOD, &["relaxation.damping_time=0"]),
        "--set relaxation.damping_time=0: relaxation.damping_time: must be a positive time, got 0"
    );
    assert_eq!(
        error_of(&format!("{SOD}[relaxation]\ndamping = 0.2\n"), &[]),
        "run.toml:19:1: relaxation.damping: unknown key (allowed here: duration, damping_time)"
    );
}

#[test]
fn periodic_axis_needs_a_box() {
    let text = "[simulation]\ndimensions = 2\n[boundary]\nx = \"periodic\"\n";
    assert_eq!(
        error_of(text, &[]),
        "run.toml:3:1: boundary.box_min: required: boundary.x is periodic, which needs a box"
    );
}

#[test]
fn toml_syntax_error_has_a_position() {
    let e = error_of("[eos]\ngamma = = 1.4\n", &[]);
    assert!(e.starts_with("run.toml:2:"), "{e}");
    assert!(e.contains("invalid TOML"), "{e}");
}

#[test]
fn overrides_take_toml_values_and_bare_strings() {
    let sets = vec![
        "output.dir=out/x".to_string(),
        "eos.gamma=1.6".to_string(),
        "ics.left.velocity=[0.5]".to_string(),
        "boundary.x=\"periodic\"".to_string(),
    ];
    let p = Parameters::from_toml_str(SOD, "run.toml", &sets).unwrap();
    assert_eq!(p.output.dir, "out/x");
    assert_eq!(p.eos.gamma, 1.6);
    assert_eq!(p.boundary.x, mithril::boundary::BoundaryKind::Periodic);
    match &p.ics {
        mithril::ics::Params::ShockTube(st) => assert_eq!(st.left.velocity, vec![0.5]),
        other => panic!("wrong ics {other:?}"),
    }
}

#[test]
fn resolved_parameters_round_trip() {
    let p = Parameters::from_toml_str(SOD, "run.toml", &[]).unwrap();
    let text = p.to_toml_string();
    let q = Parameters::from_toml_str(&text, "resolved.toml", &[]).unwrap();
    assert_eq!(text, q.to_toml_string());
}

// The self-gravity initial conditions (3D only).

const PLUMMER: &str = r#"[simulation]
dimensions = 3

[ics]
kind = "plummer"
particles = 1000
mass = 1.0
"#;

const JEANS: &str = r#"[simulation]
dimensions = 3

[eos]
kind = "isothermal"
sound_speed = 0.25

[boundary]
box_min = [0.0, 0.0, 0.0]
box_max = [1.0, 1.0, 1.0]
x = "periodic"
y = "periodic"
z = "periodic"

[ics]
kind = "jeans_wave"
sound_speed = 0.25
amplitude = 0.01
"#;

fn gravity_ics(kind: &str, extra: &str) -> String {
    format!(
        "[simulation]\ndimensions = 3\n\n[eos]\ngamma = 2.0\n\n[ics]\nkind = \"{kind}\"\n{extra}"
    )
}

#[test]
fn the_gravity_base_files_are_valid() {
    for text in [
        PLUMMER.to_string(),
        JEANS.to_string(),
        gravity_ics("cold_sphere", ""),
        gravity_ics("evrard", ""),
        gravity_ics("polytrope", ""),
    ] {
        let p = Parameters::from_toml_str(&text, "run.toml", &[]).unwrap();
        // Resolved parameters of the new kinds round-trip too.
        let again = Parameters::from_toml_str(&p.to_toml_string(), "resolved.toml", &[]).unwrap();
        assert_eq!(p.to_toml_string(), again.to_toml_string());
    }
}

#[test]
fn plummer_is_3d_only() {
    assert_eq!(
        error_of(
            &PLUMMER.replacen("dimensions = 3", "dimensions = 2", 1),
            &[]
        ),
        "run.toml:2:14: simulation.dimensions: ics.kind = \"plummer\" is 3D only: set simulation.dimensions = 3 (got 2)"
    );
}

#[test]
fn plummer_mass_must_be_positive() {
    assert_eq!(
        error_of(&PLUMMER.replacen("mass = 1.0", "mass = -1.0", 1), &[]),
        "run.toml:7:8: ics.mass: must be positive, got -1"
    );
}

#[test]
fn plummer_misspelt_key_suggests() {
    assert_eq!(
        error_of(
            &PLUMMER.replacen("mass = 1.0", "scale_raduis = 1.0", 1),
            &[]
        ),
        "run.toml:7:1: ics.scale_raduis: unknown key; did you mean `scale_radius`? (allowed here: particles, mass, scale_radius, r_max, seed)"
    );
}

#[test]
fn plummer_truncation_must_be_positive() {
    assert_eq!(
        error_of(PLUMMER, &["ics.r_max=0"]),
        "--set ics.r_max=0: ics.r_max: must be positive (in units of ics.scale_radius; inf = no truncation), got 0"
    );
}

#[test]
fn cold_sphere_radius_must_be_positive() {
    assert_eq!(
        error_of(&gravity_ics("cold_sphere", "radius = -2.0\n"), &[]),
        "run.toml:9:10: ics.radius: must be positive, got -2"
    );
}

#[test]
fn cold_sphere_needs_an_adiabatic_eos() {
    assert_eq!(
        error_of(
            &gravity_ics("cold_sphere", "").replacen("gamma = 2.0", "kind = \"isothermal\"", 1),
            &[]
        ),
        "run.toml:5:8: eos.kind: ics.kind = \"cold_sphere\" sets the pressure through u, so it needs eos.kind = \"adiabatic\""
    );
}

#[test]
fn evrard_is_3d_only_and_needs_a_positive_mass() {
    assert_eq!(
        error_of(
            &gravity_ics("evrard", "").replacen("dimensions = 3", "dimensions = 1", 1),
            &[]
        ),
        "run.toml:2:14: simulation.dimensions: ics.kind = \"evrard\" is 3D only: set simulation.dimensions = 3 (got 1)"
    );
    assert_eq!(
        error_of(&gravity_ics("evrard", "mass = -1.0\n"), &[]),
        "run.toml:9:8: ics.mass: must be positive, got -1"
    );
    assert_eq!(
        error_of(&gravity_ics("evrard", "u = -0.05\n"), &[]),
        "run.toml:9:5: ics.u: must be non-negative, got -0.05"
    );
}

#[test]
fn polytrope_needs_gamma_two() {
    assert_eq!(
        error_of(
            &gravity_ics("polytrope", "").replacen("gamma = 2.0", "gamma = 1.6", 1),
            &[]
        ),
        "run.toml:5:9: eos.gamma: ics.kind = \"polytrope\" is an n = 1 polytrope, which needs eos.gamma = 2, got 1.6"
    );
    assert_eq!(
        error_of(&gravity_ics("polytrope", "particles = 4\n"), &[]),
        "run.toml:9:13: ics.particles: must be at least 8, got 4"
    );
}

#[test]
fn jeans_wave_needs_a_periodic_box() {
    assert_eq!(
        error_of(
            &JEANS.replacen("y = \"periodic\"", "y = \"mirror\"", 1),
            &[]
        ),
        "run.toml:12:5: boundary.y: ics.kind = \"jeans_wave\" needs a periodic box: set boundary.y = \"periodic\""
    );
}

#[test]
fn jeans_wavelength_must_divide_the_box() {
    assert_eq!(
        error_of(JEANS, &["ics.wavelength=0.4"]),
        "--set ics.wavelength=0.4: ics.wavelength: the box length along x (1) must be a whole number of wavelengths, got 2.5 wavelengths"
    );
}

#[test]
fn jeans_amplitude_must_be_below_one() {
    assert_eq!(
        error_of(
            &JEANS.replacen("amplitude = 0.01", "amplitude = 1.5", 1),
            &[]
        ),
        "run.toml:18:13: ics.amplitude: must lie in [0, 1), got 1.5"
    );
}

#[test]
fn jeans_sound_speed_must_match_the_isothermal_eos() {
    assert_eq!(
        error_of(
            &JEANS.replacen(
                "sound_speed = 0.25\namplitude",
                "sound_speed = 0.5\namplitude",
                1
            ),
            &[]
        ),
        "run.toml:17:15: ics.sound_speed: with eos.kind = \"isothermal\" the sound speed is eos.sound_speed = 0.25; give the same value here, got 0.5"
    );
}

#[test]
fn jeans_growing_mode_needs_an_unstable_wave() {
    assert_eq!(
        error_of(
            JEANS,
            &[
                "ics.growing_mode=true",
                "eos.sound_speed=1.0",
                "ics.sound_speed=1.0"
            ]
        ),
        "--set ics.growing_mode=true: ics.growing_mode: the wave is Jeans-stable (c_s^2 k^2 = 39.4784 >= 4 pi G rho0 = 12.5664), so it has no growing mode"
    );
}

#[test]
fn jeans_wave_is_3d_only() {
    let text = JEANS
        .replacen("dimensions = 3", "dimensions = 2", 1)
        .replacen("box_min = [0.0, 0.0, 0.0]", "box_min = [0.0, 0.0]", 1)
        .replacen("box_max = [1.0, 1.0, 1.0]", "box_max = [1.0, 1.0]", 1);
    assert_eq!(
        error_of(&text, &[]),
        "run.toml:2:14: simulation.dimensions: ics.kind = \"jeans_wave\" is 3D only: set simulation.dimensions = 3 (got 2)"
    );
}

#[test]
fn h_from_pressure_needs_the_pressure_energy_scheme() {
    let err = error_of(SOD, &["hydro.h_from=\"pressure\""]);
    assert!(
        err.contains("hydro.h_from") && err.contains("not \"gradh_sph\""),
        "{err}"
    );
}

#[test]
fn equal_spacing_square_refuses_a_glass() {
    let text = r#"[simulation]
dimensions = 2
t_end = 0.1
[boundary]
box_min = [0.0, 0.0]
box_max = [1.0, 1.0]
x = "periodic"
y = "periodic"
[ics]
kind = "square"
particles = "equal_spacing"
lattice = "glass"
"#;
    let err = error_of(text, &[]);
    assert!(err.contains("ics.particles"), "{err}");
}

#[test]
fn collisionless_bodies_need_a_positive_softening() {
    let plummer = include_str!("../../../examples/plummer.toml");
    let err = error_of(plummer, &["gravity.softening=0.0"]);
    assert!(
        err.contains("gravity.softening: must be positive for collisionless bodies"),
        "{err}"
    );
}

#[test]
fn a_shock_tube_side_needs_ten_particles() {
    let err = error_of(SOD, &["ics.particles_left=6"]);
    assert!(
        err.contains("ics.particles_left: the left state has 6 particles"),
        "{err}"
    );
    // 400 particles on 0.5 on the left and a density ratio of 200 in 1D: dx = 0.25 on the
    // right, 2 particles on its 0.5.
    let err = error_of(SOD, &["ics.right.density=0.005"]);
    assert!(
        err.contains("ics.right.density: the right state gets 2.0 particles"),
        "{err}"
    );
}

#[test]
fn a_particle_count_beyond_the_machine_is_refused_before_allocating() {
    let sedov = include_str!("../../../examples/sedov_3d.toml");
    // 10^6 per side: 1e18 particles, about 6e20 bytes.
    let err = error_of(sedov, &["ics.resolution=1000000"]);
    assert!(
        err.contains("ics.resolution") && err.contains("1.000e18 particles") && err.contains("EiB"),
        "{err}"
    );
    let plummer = include_str!("../../../examples/plummer.toml");
    let err = error_of(plummer, &["ics.particles=18446744073709551615"]);
    assert!(
        err.contains("ics.particles") && err.contains("particles"),
        "{err}"
    );
}

#[test]
fn meshless_settings_are_checked() {
    assert_eq!(
        error_of(SOD, &["hydro.slope_beta=3.0"]),
        "--set hydro.slope_beta=3.0: hydro.slope_beta: must lie in (0, 2], got 3"
    );
    let e = error_of(SOD, &["hydro.scheme=\"mfm\"", "time.integrator=\"rk2\""]);
    assert!(
        e.contains("time.integrator") && e.contains("leapfrog_kdk"),
        "{e}"
    );
    let e = error_of(
        SOD,
        &[
            "hydro.scheme=\"mfm\"",
            "eos.kind=\"polytropic\"",
            "eos.polytropic_constant=1.0",
        ],
    );
    assert!(
        e.contains("hydro.scheme") && e.contains("adiabatic") && e.contains("isothermal"),
        "{e}"
    );
}

/// The Bondi flow needs its accretor as the one star of `[stars]`, with `ics.point_mass`, at
/// the origin, and an isothermal gas; each mismatch names the key.
#[test]
fn bondi_flow_needs_its_point_mass_and_an_isothermal_gas() {
    let bondi = include_str!("../../../examples/bondi.toml");
    assert!(Parameters::from_toml_str(bondi, "bondi.toml", &[]).is_ok());
    for sets in [
        &["stars.masses=[2.0]"][..],
        &["stars.positions=[[0.1, 0.0, 0.0]]"],
        &["stars.kind=\"binary\"", "stars.masses=[0.5, 0.5]"],
    ] {
        let e = error_of(bondi, sets);
        assert!(
            e.contains("stars.kind") && e.contains("ics.point_mass"),
            "{sets:?}: {e}"
        );
    }
    let e = error_of(bondi, &["eos.kind=\"adiabatic\""]);
    assert!(e.contains("eos.kind") && e.contains("isothermal"), "{e}");
    let e = error_of(bondi, &["ics.density=-1.0"]);
    assert!(e.contains("ics.density: must be positive"), "{e}");
}
