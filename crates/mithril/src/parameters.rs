//! The parameter file: TOML, one section per module, each section a typed serde struct owned
//! by the module that uses it (`eos::Params`, `hydro::Params`, ...).
//!
//! Loading keeps the file's spans so that every error names the key *and* its position:
//! `run.toml:7:1: eos.gama: unknown key; did you mean `gamma`?`. Command-line overrides
//! (`--set eos.gamma=1.4`) are spliced into the parsed document before typing, so an override
//! is checked exactly like a key in the file, and its errors point at the `--set`.

use std::path::Path;

use serde::Serialize;
use toml::de::DeTable;

use crate::boundary;
use crate::config::{Decoder, Invalid, ParamError, Section, Validated, suggestion};
use crate::eos;
use crate::gravity;
use crate::hydro;
use crate::ics;

use crate::io::OutputParams;
use crate::particles::{ParticleKind, Particles};
use crate::simulation::params::{RelaxationParams, SimulationParams};
use crate::time;
use crate::tree;
use crate::units;
use crate::viscosity;

/// The whole parameter set, resolved (defaults filled in) and validated.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Parameters {
    pub simulation: SimulationParams,
    pub units: units::Params,
    pub relaxation: RelaxationParams,
    pub output: OutputParams,
    pub hydro: hydro::Params,
    pub eos: eos::Params,
    pub viscosity: viscosity::Params,
    pub conductivity: viscosity::conductivity::Params,
    pub time: time::Params,
    pub tree: tree::Params,
    pub gravity: gravity::Params,
    pub boundary: boundary::Params,
    pub ics: ics::Params,
    pub glass: ics::glass::Params,
    pub stars: crate::nbody::Params,
    pub sinks: crate::nbody::sinks::Params,
    pub grid: crate::grid::params::Params,
}

/// The top-level sections, for "did you mean" on a misspelt section name.
const SECTIONS: &[&str] = &[
    "simulation",
    "units",
    "relaxation",
    "output",
    "hydro",
    "eos",
    "viscosity",
    "conductivity",
    "time",
    "tree",
    "gravity",
    "boundary",
    "ics",
    "glass",
    "stars",
    "sinks",
    "grid",
];

impl Parameters {
    /// Reads, overrides, types and validates a parameter file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Validated<Self>, ParamError> {
        let text = std::fs::read_to_string(path).map_err(|e| ParamError {
            location: path.display().to_string(),
            key: String::new(),
            message: format!("cannot read parameter file: {e}"),
        })?;
        Self::from_toml_str(&text, &path.display().to_string(), overrides)
    }

    /// As `load`, from text; `origin` names the source in error messages.
    pub fn from_toml_str(
        text: &str,
        origin: &str,
        overrides: &[String],
    ) -> Result<Validated<Self>, ParamError> {
        let mut decoder = Decoder::new(text, origin);
        let mut doc: DeTable<'_> = decoder.parse_document()?;
        for o in overrides {
            decoder.apply_override(&mut doc, o)?;
        }

        let mut params = Parameters::default();
        for (key, value) in doc.iter() {
            let name = key.get_ref().as_ref();
            let v = value.clone();
            match name {
                "simulation" => params.simulation = decoder.decode(v, "simulation")?,
                "units" => params.units = decoder.decode(v, "units")?,
                "relaxation" => params.relaxation = decoder.decode(v, "relaxation")?,
                "output" => params.output = decoder.decode(v, "output")?,
                "hydro" => params.hydro = decoder.decode(v, "hydro")?,
                "eos" => params.eos = decoder.decode(v, "eos")?,
                "viscosity" => params.viscosity = decoder.decode(v, "viscosity")?,
                "conductivity" => params.conductivity = decoder.decode(v, "conductivity")?,
                "time" => params.time = decoder.decode(v, "time")?,
                "tree" => params.tree = decoder.decode(v, "tree")?,
                "gravity" => params.gravity = decoder.decode(v, "gravity")?,
                "boundary" => params.boundary = decoder.decode(v, "boundary")?,
                "ics" => params.ics = ics::Params::decode(&decoder, v)?,
                "glass" => params.glass = decoder.decode(v, "glass")?,
                "stars" => params.stars = decoder.decode(v, "stars")?,
                "sinks" => params.sinks = decoder.decode(v, "sinks")?,
                "grid" => params.grid = decoder.decode(v, "grid")?,
                other => {
                    return Err(ParamError {
                        location: decoder.locate_span(other, Some(key.span())),
                        key: other.to_string(),
                        message: format!("unknown section{}", suggestion(other, SECTIONS)),
                    });
                }
            }
        }
        params
            .validated()
            .map_err(|inv| decoder.error_at_key(&doc, inv.key, inv.message))
    }

    /// Every range and consistency check: each section's own (`Section::validate`), then the
    /// rules across sections, each kept by the module that owns it.
    pub fn validate(&self) -> Result<(), Invalid> {
        let d = self.simulation.dimensions;
        self.simulation.validate(d)?;
        self.units.validate(d)?;
        self.relaxation.validate(d)?;
        self.output.validate(d)?;
        self.hydro.validate(d)?;
        self.eos.validate(d)?;
        self.viscosity.validate(d)?;
        self.conductivity.validate(d)?;
        self.time.validate(d)?;
        self.tree.validate(d)?;
        self.gravity.validate(d)?;
        // With `ics.kind = "none"` there are no bodies for gravity to move (stars only).
        let no_particles = matches!(self.ics, ics::Params::None(_));
        self.hydro
            .validate_with(&self.eos, self.gravity.enabled || no_particles)?;
        self.validate_meshless()?;
        self.grid.validate(d)?;
        self.validate_grid()?;
        self.boundary.validate(d)?;
        self.gravity
            .validate_with(&self.boundary, self.hydro.scheme == hydro::SchemeKind::None)?;
        self.ics.validate(d, &self.boundary, &self.eos)?;
        self.glass.validate(d)?;
        self.stars.validate(d)?;
        self.sinks.validate(d)?;
        self.validate_stars()?;
        Ok(())
    }

    /// A grid run solves Riemann problems of an ideal gas in a finite box, from initial
    /// conditions with a pointwise description.
    fn validate_grid(&self) -> Result<(), Invalid> {
        use crate::config::check;
        if !self.grid.enabled() {
            return Ok(());
        }
        check(
            self.eos.kind == crate::eos::EosKind::Adiabatic,
            "eos.kind",
            || "a grid run ([grid] cells) needs eos.kind = \"adiabatic\"".into(),
        )?;
        check(
            self.boundary.box_min.is_some() && self.boundary.box_max.is_some(),
            "boundary.box_min",
            || "a grid run ([grid] cells) needs the box: boundary.box_min and box_max".into(),
        )?;
        let kind = self.ics.kind();
        check(
            crate::grid::initial::GRID_ICS.contains(&kind)
                && (kind != "gresho" || self.simulation.dimensions == 2),
            "ics.kind",
            || {
                format!(
                    "\"{kind}\" has no grid initial state in {} dimensions (a grid run starts \
                     from {}; gresho in 2D only)",
                    self.simulation.dimensions,
                    crate::grid::initial::GRID_ICS.join(", ")
                )
            },
        )
    }

    /// The meshless schemes kick the total energy (and MFV the mass) inside the
    /// kick-drift-kick leapfrog, on a global step or on block timesteps; the other
    /// integrators are not coupled to them yet.
    fn validate_meshless(&self) -> Result<(), Invalid> {
        use crate::config::check;
        let scheme = self.hydro.scheme;
        if !scheme.is_meshless() {
            return Ok(());
        }
        let name = scheme.name();
        check(
            self.time.integrator == crate::time::IntegratorKind::LeapfrogKdk,
            "time.integrator",
            || {
                format!(
                    "hydro.scheme = \"{name}\" integrates the total energy with the \
                     kick-drift-kick leapfrog: set time.integrator = \"leapfrog_kdk\""
                )
            },
        )
    }

    /// A run needs particles of some kind; the figure-eight needs G = 1; stars beside gas move
    /// by the kick-drift-kick splitting of `nbody::module`, which fits the KDK leapfrog of the
    /// gas, on its global step or on each of its block sub-steps (the other integrators are
    /// not coupled to them yet).
    fn validate_stars(&self) -> Result<(), Invalid> {
        use crate::config::check;
        let no_gas = matches!(self.ics, ics::Params::None(_));
        check(!no_gas || self.stars.enabled(), "ics.kind", || {
            "\"none\" makes no particles: a run without gas or bodies needs stars \
             ([stars] kind)"
                .into()
        })?;
        check(
            self.stars.kind != crate::nbody::StarsKind::FigureEight
                || (self.gravity.g() - 1.0).abs() < 1e-12,
            "stars.kind",
            || {
                format!(
                    "the figure-eight initial conditions are for G = 1, but G = {} here \
                     (set gravity.constant = 1 or dimensionless units)",
                    self.gravity.g()
                )
            },
        )?;
        if let ics::Params::Bondi(b) = &self.ics {
            let origin = |x: &Vec<f64>| x.iter().all(|&c| c == 0.0);
            check(
                self.stars.kind == crate::nbody::StarsKind::List
                    && self.stars.masses.len() == 1
                    && self.stars.masses[0] == b.point_mass
                    && self.stars.positions.first().is_some_and(origin),
                "stars.kind",
                || {
                    format!(
                        "ics.kind = \"bondi\" is the flow onto one point mass at the origin: set \
                         [stars] kind = \"list\", masses = [{}] (ics.point_mass), \
                         positions = [[0, 0, 0]]",
                        b.point_mass
                    )
                },
            )?;
        }
        if self.sinks.enabled {
            check(
                !no_gas && self.hydro.scheme != hydro::SchemeKind::None,
                "sinks.enabled",
                || "sinks form from and accrete gas: they need a hydro scheme and gas ICs".into(),
            )?;
            check(
                self.sinks.rho_sink.is_infinite()
                    || !self.sinks.potential_minimum
                    || self.gravity.enabled,
                "sinks.potential_minimum",
                || {
                    "the potential-minimum test of sink formation needs self-gravity \
                     (gravity.enabled = true), or set it to false"
                        .into()
                },
            )?;
        }
        if !(self.stars.enabled() || self.sinks.enabled) {
            return Ok(());
        }
        // Without gas the stars' own block steps are the only ones; the gas's cycle has
        // nothing to plan.
        check(
            !no_gas || self.time.block_levels == 1,
            "time.block_levels",
            || {
                format!(
                    "a run of stars alone takes their own block steps (Hermite): set \
                     time.block_levels = 1 (it sets the gas's levels), got {}",
                    self.time.block_levels
                )
            },
        )?;
        check(
            no_gas || self.time.integrator == time::IntegratorKind::LeapfrogKdk,
            "time.integrator",
            || {
                "stars with gas need time.integrator = \"leapfrog_kdk\" (the star-gas coupling \
                 is a kick-drift-kick splitting)"
                    .into()
            },
        )
    }

    /// Fills in what other sections imply: G from `[units]` unless `gravity.constant` is set.
    fn resolve(&mut self) {
        if self.gravity.constant.is_none() {
            self.gravity.constant = Some(self.units.gravitational_constant());
        }
    }

    /// Resolves and validates a parameter set (from a file or built or changed in code).
    pub fn validated(mut self) -> Result<Validated<Self>, Invalid> {
        self.resolve();
        self.validate()?;
        Ok(Validated::new(self))
    }

    /// The initial particles of `[ics]` (see `ics::generate`).
    pub fn initial_particles<const D: usize>(&self) -> crate::error::Result<Particles<D>> {
        Ok(self.initial_state::<D>()?.0)
    }

    /// The initial particles and the start time: `simulation.t_begin` if given, else the IC
    /// file's `Time`, else 0. A start after `simulation.t_end` is an error.
    pub fn initial_state<const D: usize>(&self) -> crate::error::Result<(Particles<D>, f64)> {
        if let Some((n, key)) = self.ics.estimated_particles(D, &self.boundary) {
            ics::budget::check_particles(n, key).map_err(|inv| {
                crate::error::Error::Param(ParamError {
                    location: "parameters".into(),
                    key: inv.key.to_string(),
                    message: inv.message,
                })
            })?;
        }
        let (parts, file_time) = ics::generate::<D>(
            &self.ics,
            &self.glass,
            &self.boundary,
            &self.eos,
            self.gravity.g(),
            self.hydro.eta,
            if self.hydro.scheme == hydro::SchemeKind::None {
                ParticleKind::Body
            } else {
                ParticleKind::Gas
            },
        )?;
        let start = self.simulation.t_begin.or(file_time).unwrap_or(0.0);
        if start > self.simulation.t_end {
            return Err(crate::error::Error::Param(ParamError {
                location: "parameters".into(),
                key: "simulation.t_end".into(),
                message: format!(
                    "must not be before the start time {start} (the IC file's Time; \
                     simulation.t_begin overrides it), got {}",
                    self.simulation.t_end
                ),
            }));
        }
        Ok((parts, start))
    }

    /// The resolved parameters as TOML text (what `mithril check` prints and runs store).
    /// What the run's snapshots will take: datasets, bytes per particle (uncompressed), the
    /// particle count where the ICs fix it, and the number of snapshots from the start
    /// (`simulation.t_begin`, else 0) to `t_end`. `mithril check` prints it.
    pub fn snapshot_plan(&self) -> SnapshotPlan {
        use crate::io::snapshot::datasets;
        use crate::particles::ParticleKind;
        let kind = if self.hydro.scheme == crate::hydro::SchemeKind::None {
            ParticleKind::Body
        } else {
            ParticleKind::Gas
        };
        let layout = self.output.layout();
        let sets = datasets::<3>(kind, &layout);
        let start = self.simulation.t_begin.unwrap_or(0.0);
        let t_end = self.simulation.t_end;
        let out = &self.output;
        let regular = match &out.times {
            Some(times) => times
                .iter()
                .filter(|&&t| t >= start && t < t_end * (1.0 - 1e-9))
                .count(),
            None => ((t_end - start) / out.snapshot_dt * (1.0 - 1e-9)).floor() as usize + 1,
        };
        SnapshotPlan {
            datasets: sets.len(),
            bytes_per_particle: sets.iter().map(|d| d.bytes).sum(),
            particles: self
                .ics
                .estimated_particles(self.simulation.dimensions, &self.boundary)
                .map(|(n, _)| n),
            snapshots: regular + 1,
            layout,
        }
    }

    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("parameters always serialise to TOML")
    }

    /// The resolved parameters as a TOML table (for snapshot `Parameters` groups).
    pub fn to_toml_table(&self) -> toml::Table {
        toml::Table::try_from(self).expect("parameters always serialise to a TOML table")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ics::glass::cache;

    /// Each self-gravity kind, from a parameter file through `generate`.
    #[test]
    fn gravity_kinds_generate_from_a_parameter_file() {
        let head = "[simulation]\ndimensions = 3\n[eos]\ngamma = 2.0\n";
        let periodic = "[boundary]\nbox_min = [0.0, 0.0, 0.0]\nbox_max = [1.0, 1.0, 1.0]\n\
                        x = \"periodic\"\ny = \"periodic\"\nz = \"periodic\"\n";
        let cases = [
            ("kind = \"plummer\"\nparticles = 500", "", 500, 500),
            ("kind = \"cold_sphere\"\nparticles = 2000", "", 1900, 2100),
            (
                "kind = \"evrard\"\nparticles = 2000\nlattice = \"hcp\"",
                "",
                1900,
                2100,
            ),
            ("kind = \"polytrope\"\nparticles = 2000", "", 1900, 2100),
            ("kind = \"jeans_wave\"\nresolution = 8", periodic, 512, 512),
        ];
        for (ics, boundary, lo, hi) in cases {
            let text = format!("{head}{boundary}[ics]\n{ics}\n");
            let params = Parameters::from_toml_str(&text, "run.toml", &[]).unwrap();
            let parts = params.initial_particles::<3>().unwrap();
            let n = parts.len();
            assert!((lo..=hi).contains(&n), "{ics}: {n} particles");
            assert!((parts.total_mass() - 1.0).abs() < 1e-12, "{ics}");
            assert!(parts.h.iter().all(|h| *h > 0.0 && h.is_finite()), "{ics}");
            assert!(parts.u.iter().all(|u| *u >= 0.0 && u.is_finite()), "{ics}");
            let ids: std::collections::HashSet<u64> = parts.id.iter().copied().collect();
            assert_eq!(ids.len(), n, "{ics}: ids are unique");
            // A 3D parameter set run in 2D is refused, not mangled.
            assert!(params.initial_particles::<2>().is_err(), "{ics}");
        }
    }

    /// `lattice = "glass"` through a parameter file: the tile is written to `glass.file`, read
    /// back by a second run, and repeated over the box at the requested spacing.
    #[test]
    fn glass_lattice_from_a_parameter_file_with_a_cached_tile() {
        let dir = std::env::temp_dir().join("mithril-glass-test");
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("tile_2d.hdf5");
        let _ = std::fs::remove_file(&file);
        let text = format!(
            "[simulation]\ndimensions = 2\n[boundary]\nbox_min = [0.0, 0.0]\nbox_max = [2.0, 1.0]\n\
             x = \"periodic\"\ny = \"periodic\"\n[glass]\ntile = 16\nsteps = 100\nseed = 7\n\
             file = \"{}\"\n[ics]\nkind = \"lattice\"\nlattice = \"glass\"\nresolution = 64\n",
            file.display()
        );
        let params = Parameters::from_toml_str(&text, "glass.toml", &[]).unwrap();
        let a = params.initial_particles::<2>().unwrap();
        assert!(file.is_file(), "the tile is written");
        // A box of 2 x 1 tiles of 16^2 at dx = 2/64: (64 x 32) points, the whole tile copies.
        assert_eq!(a.len(), 64 * 32);
        assert!(
            a.pos
                .iter()
                .all(|x| x[0] >= 0.0 && x[0] < 2.0 && x[1] >= 0.0 && x[1] < 1.0)
        );
        assert!((a.total_mass() - 2.0).abs() < 1e-12);
        // Not a lattice: nearest-neighbour distances spread, none collapse.
        let mut dmin = f64::INFINITY;
        for i in 0..200 {
            for j in 0..a.len() {
                if i != j {
                    dmin = dmin.min((a.pos[i] - a.pos[j]).norm());
                }
            }
        }
        assert!(dmin > 0.5 / 32.0, "closest pair {dmin}");
        // The second run reads the file: same points, even with the cache cleared.
        cache().lock().unwrap().clear();
        let b = params.initial_particles::<2>().unwrap();
        assert_eq!(a.pos, b.pos);
        // A tile of the wrong size in the file is an error naming glass.file.
        cache().lock().unwrap().clear();
        let mut wrong = params.clone().into_inner();
        wrong.glass.tile = 8;
        let err = wrong.initial_particles::<2>().unwrap_err().to_string();
        assert!(err.contains("glass.file"), "{err}");
    }

    /// G comes from `[units]` unless given: 1 in the default dimensionless units, the cgs
    /// value in cgs, 4.3009e-3 pc (km/s)^2 / M_sun in the star-formation units.
    #[test]
    fn gravitational_constant_follows_the_units_unless_given() {
        let boxed = "[boundary]\nbox_min = [0.0, 0.0, 0.0]\nbox_max = [1.0, 1.0, 1.0]\n";
        let g = |text: &str| {
            Parameters::from_toml_str(&format!("{boxed}{text}"), "run.toml", &[])
                .unwrap()
                .gravity
                .constant
                .unwrap()
        };
        assert_eq!(g(""), 1.0);
        assert_eq!(g("[units]\nsystem = \"cgs\"\n"), crate::units::G_CGS);
        let sf = g("[units]\nsystem = \"star_formation\"\n");
        assert!((sf / 4.300_917e-3 - 1.0).abs() < 1e-5, "{sf}");
        assert_eq!(
            g("[units]\nsystem = \"star_formation\"\n[gravity]\nconstant = 2.5\n"),
            2.5
        );
        let err = Parameters::from_toml_str("[units]\nlength_cm = 3.0\n", "run.toml", &[])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("units.length_cm") && err.contains("custom"),
            "{err}"
        );
    }
}

/// The output a parameter set implies (`Parameters::snapshot_plan`).
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotPlan {
    pub datasets: usize,
    /// Uncompressed bytes per particle of one snapshot's particle datasets.
    pub bytes_per_particle: usize,
    /// Particle count, where the ICs fix it (not for an IC file).
    pub particles: Option<f64>,
    /// Snapshots from the start to t_end, the final one included.
    pub snapshots: usize,
    pub layout: crate::io::snapshot::Layout,
}

impl std::fmt::Display for SnapshotPlan {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::io::snapshot::Precision;
        let precision = match self.layout.precision {
            Precision::Double => "double precision",
            Precision::Single => "single precision (Coordinates double)",
        };
        write!(
            f,
            "snapshots: {} datasets, {} bytes per particle in {precision}",
            self.datasets, self.bytes_per_particle
        )?;
        if self.layout.compression > 0 {
            write!(f, " before gzip level {}", self.layout.compression)?;
        }
        if let Some(n) = self.particles {
            let bytes = n * self.bytes_per_particle as f64;
            write!(
                f,
                "; {n:.0} particles: {:.3} MB per snapshot, {} snapshots, {:.3} MB in all",
                bytes / 1e6,
                self.snapshots,
                bytes * self.snapshots as f64 / 1e6
            )?;
        } else {
            write!(f, "; {} snapshots", self.snapshots)?;
        }
        Ok(())
    }
}
