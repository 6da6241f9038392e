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
use crate::config::{Decoder, Invalid, ParamError, check, suggestion};
use crate::eos;
use crate::gravity;
use crate::hydro;
use crate::ics;
use crate::io::OutputParams;
use crate::simulation::{RelaxationParams, SimulationParams};
use crate::time;
use crate::tree;
use crate::viscosity;

/// The whole parameter set, resolved (defaults filled in) and validated.
#[derive(Debug, Clone, Serialize, Default)]
pub struct Parameters {
    pub simulation: SimulationParams,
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
}

/// The top-level sections, for "did you mean" on a misspelt section name.
const SECTIONS: &[&str] = &[
    "simulation",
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
];

impl Parameters {
    /// Reads, overrides, types and validates a parameter file.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Self, ParamError> {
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
    ) -> Result<Self, ParamError> {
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
            .validate()
            .map_err(|inv| decoder.error_at_key(&doc, inv.key, inv.message))?;
        Ok(params)
    }

    /// Every range and consistency check, section by section and across sections.
    pub fn validate(&self) -> Result<(), Invalid> {
        let d = self.simulation.dimensions;
        self.simulation.validate()?;
        self.relaxation.validate()?;
        self.output.validate()?;
        self.hydro.validate()?;
        self.eos.validate()?;
        self.viscosity.validate()?;
        self.conductivity.validate()?;
        self.time.validate()?;
        self.tree.validate()?;
        self.gravity.validate(d)?;
        check(
            self.hydro.scheme != hydro::SchemeKind::None || self.gravity.enabled,
            "hydro.scheme",
            || "\"none\" (collisionless particles) needs gravity.enabled = true".into(),
        )?;
        check(
            self.hydro.scheme != hydro::SchemeKind::PressureEntropySph
                || self.eos.kind == crate::eos::EosKind::Adiabatic,
            "hydro.scheme",
            || {
                "\"pressure_entropy_sph\" smooths the energy density and needs eos.kind = \"adiabatic\""
                    .into()
            },
        )?;
        self.boundary.validate(d)?;
        if self.gravity.enabled {
            let kinds = self.boundary.kinds();
            let periodic = kinds
                .iter()
                .filter(|k| **k == boundary::BoundaryKind::Periodic)
                .count();
            if periodic > 0 {
                check(periodic == 3, "boundary", || {
                    "periodic self-gravity (Ewald summation) needs x, y and z all periodic".into()
                })?;
                let (lo, hi) = (
                    self.boundary.box_min.as_ref(),
                    self.boundary.box_max.as_ref(),
                );
                if let (Some(lo), Some(hi)) = (lo, hi) {
                    let l: Vec<f64> = (0..3).map(|k| hi[k] - lo[k]).collect();
                    check(
                        (l[1] - l[0]).abs() <= 1e-12 * l[0] && (l[2] - l[0]).abs() <= 1e-12 * l[0],
                        "boundary.box_max",
                        || format!("periodic self-gravity needs a cubic box, got sides {l:?}"),
                    )?;
                }
            }
            check(
                !kinds.contains(&boundary::BoundaryKind::Mirror),
                "boundary",
                || "self-gravity with mirror walls is not supported".into(),
            )?;
        }
        self.ics.validate(d, &self.boundary, &self.eos)?;
        self.glass.validate()?;
        Ok(())
    }

    /// The resolved parameters as TOML text (what `mithril check` prints and runs store).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("parameters always serialise to TOML")
    }

    /// The resolved parameters as a TOML table (for snapshot `Parameters` groups).
    pub fn to_toml_table(&self) -> toml::Table {
        toml::Table::try_from(self).expect("parameters always serialise to a TOML table")
    }
}
