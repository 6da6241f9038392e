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
            .validated()
            .map_err(|inv| decoder.error_at_key(&doc, inv.key, inv.message))
    }

    /// Every range and consistency check: each section's own (`Section::validate`), then the
    /// rules across sections, each kept by the module that owns it.
    pub fn validate(&self) -> Result<(), Invalid> {
        let d = self.simulation.dimensions;
        self.simulation.validate(d)?;
        self.relaxation.validate(d)?;
        self.output.validate(d)?;
        self.hydro.validate(d)?;
        self.eos.validate(d)?;
        self.viscosity.validate(d)?;
        self.conductivity.validate(d)?;
        self.time.validate(d)?;
        self.tree.validate(d)?;
        self.gravity.validate(d)?;
        self.hydro.validate_with(&self.eos, self.gravity.enabled)?;
        self.boundary.validate(d)?;
        self.gravity.validate_with(&self.boundary)?;
        self.ics.validate(d, &self.boundary, &self.eos)?;
        self.glass.validate(d)?;
        Ok(())
    }

    /// Validates a parameter set built or changed in code.
    pub fn validated(self) -> Result<Validated<Self>, Invalid> {
        self.validate()?;
        Ok(Validated::new(self))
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
