//! Initial conditions: `[ics]`, chosen by `ics.kind`.

pub mod bondi;
pub mod budget;
pub mod cold_sphere;
pub mod colliding_flows;
pub mod evrard;
pub mod file;
pub mod glass;
pub mod gresho;
pub mod jeans_wave;
pub mod khi;
pub mod lattice;
pub mod noh;
pub mod plummer;
pub mod polytrope;
pub mod rotating_cloud;
pub mod sedov;
pub mod shock_tube;
pub mod soundwave;
pub mod spherical;
pub mod square;
pub mod uniform;

use serde::{Deserialize, Serialize};
use toml::Spanned;
use toml::de::DeValue;

use crate::boundary;
use crate::config::{Decoder, Invalid, ParamError, check, suggestion};
use crate::eos::{self, Eos};
use crate::math::Vector;
use crate::particles::{ParticleKind, Particles};

pub use lattice::LatticeKind;

/// `[ics]`: one variant per `kind`.
#[derive(Debug, Clone, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Params {
    ShockTube(shock_tube::Params),
    Sedov(sedov::Params),
    CollidingFlows(colliding_flows::Params),
    Lattice(uniform::Params),
    File(file::Params),
    Plummer(plummer::Params),
    ColdSphere(cold_sphere::Params),
    Evrard(evrard::Params),
    Polytrope(polytrope::Params),
    RotatingCloud(rotating_cloud::Params),
    Bondi(bondi::Params),
    JeansWave(jeans_wave::Params),
    Soundwave(soundwave::Params),
    Gresho(gresho::Params),
    Khi(khi::Params),
    Noh(noh::Params),
    Square(square::Params),
    /// No gas or bodies: a run of `[stars]` alone.
    None(NoParticles),
}

/// `ics.kind = "none"` takes no further keys.
#[derive(Debug, Clone, Default, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct NoParticles {}

impl Default for Params {
    fn default() -> Self {
        Params::Lattice(uniform::Params::default())
    }
}

impl Params {
    /// The `ics.kind` name of these initial conditions.
    pub fn kind(&self) -> &'static str {
        match self {
            Params::ShockTube(_) => "shock_tube",
            Params::Sedov(_) => "sedov",
            Params::CollidingFlows(_) => "colliding_flows",
            Params::Lattice(_) => "lattice",
            Params::File(_) => "file",
            Params::Plummer(_) => "plummer",
            Params::ColdSphere(_) => "cold_sphere",
            Params::Evrard(_) => "evrard",
            Params::Polytrope(_) => "polytrope",
            Params::RotatingCloud(_) => "rotating_cloud",
            Params::Bondi(_) => "bondi",
            Params::JeansWave(_) => "jeans_wave",
            Params::Soundwave(_) => "soundwave",
            Params::Gresho(_) => "gresho",
            Params::Khi(_) => "khi",
            Params::Noh(_) => "noh",
            Params::Square(_) => "square",
            Params::None(_) => "none",
        }
    }
}

const KINDS: &[&str] = &[
    "shock_tube",
    "sedov",
    "colliding_flows",
    "lattice",
    "file",
    "plummer",
    "cold_sphere",
    "evrard",
    "polytrope",
    "rotating_cloud",
    "bondi",
    "jeans_wave",
    "soundwave",
    "gresho",
    "khi",
    "noh",
    "square",
    "none",
];

/// A uniform fluid state: density, pressure, velocity (one entry per dimension; empty = 0).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FluidState {
    pub density: f64,
    pub pressure: f64,
    #[serde(default)]
    pub velocity: Vec<f64>,
}

impl FluidState {
    pub fn validate(&self, key: &str, dim: usize) -> Result<(), Invalid> {
        check(
            self.density > 0.0 && self.density.is_finite(),
            &format!("{key}.density"),
            || format!("must be positive, got {}", self.density),
        )?;
        check(
            self.pressure >= 0.0 && self.pressure.is_finite(),
            &format!("{key}.pressure"),
            || format!("must be non-negative, got {}", self.pressure),
        )?;
        check(
            self.velocity.is_empty() || self.velocity.len() == dim,
            &format!("{key}.velocity"),
            || {
                format!(
                    "has {} entries but simulation.dimensions = {dim}",
                    self.velocity.len()
                )
            },
        )
    }

    pub fn velocity<const D: usize>(&self) -> Vector<D> {
        Vector::from_slice(&self.velocity)
    }
}

impl Params {
    /// Types the `[ics]` table: `kind` first, then the rest as that kind's struct, so errors
    /// keep their file positions (serde's internally tagged enums would lose them).
    pub fn decode(decoder: &Decoder<'_>, value: Spanned<DeValue<'_>>) -> Result<Self, ParamError> {
        let span = value.span();
        let DeValue::Table(table) = value.into_inner() else {
            return Err(decoder.located("ics", Some(span), "must be a table ([ics])".into()));
        };
        let kind = table
            .iter()
            .find(|(k, _)| k.get_ref() == "kind")
            .map(|(_, v)| v.clone());
        let Some(kind_value) = kind else {
            return Err(decoder.located(
                "ics.kind",
                Some(span),
                format!("required key is missing (one of {})", quoted(KINDS)),
            ));
        };
        let mut rest_table = toml::de::DeTable::new();
        for (k, v) in table {
            if k.get_ref() != "kind" {
                rest_table.insert(k, v);
            }
        }
        let name = match kind_value.get_ref() {
            DeValue::String(s) => s.to_string(),
            other => {
                return Err(decoder.located(
                    "ics.kind",
                    Some(kind_value.span()),
                    format!("wrong type: expected a string, found {}", other.type_str()),
                ));
            }
        };
        let rest = Spanned::new(span, DeValue::Table(rest_table));
        Ok(match name.as_str() {
            "shock_tube" => Params::ShockTube(decoder.decode(rest, "ics")?),
            "sedov" => Params::Sedov(decoder.decode(rest, "ics")?),
            "colliding_flows" => Params::CollidingFlows(decoder.decode(rest, "ics")?),
            "lattice" => Params::Lattice(decoder.decode(rest, "ics")?),
            "file" => Params::File(decoder.decode(rest, "ics")?),
            "plummer" => Params::Plummer(decoder.decode(rest, "ics")?),
            "cold_sphere" => Params::ColdSphere(decoder.decode(rest, "ics")?),
            "evrard" => Params::Evrard(decoder.decode(rest, "ics")?),
            "polytrope" => Params::Polytrope(decoder.decode(rest, "ics")?),
            "rotating_cloud" => Params::RotatingCloud(decoder.decode(rest, "ics")?),
            "bondi" => Params::Bondi(decoder.decode(rest, "ics")?),
            "jeans_wave" => Params::JeansWave(decoder.decode(rest, "ics")?),
            "soundwave" => Params::Soundwave(decoder.decode(rest, "ics")?),
            "gresho" => Params::Gresho(decoder.decode(rest, "ics")?),
            "khi" => Params::Khi(decoder.decode(rest, "ics")?),
            "noh" => Params::Noh(decoder.decode(rest, "ics")?),
            "square" => Params::Square(decoder.decode(rest, "ics")?),
            "none" => Params::None(decoder.decode(rest, "ics")?),
            other => {
                return Err(decoder.located(
                    "ics.kind",
                    Some(kind_value.span()),
                    format!(
                        "unknown value \"{other}\"{} (allowed: {})",
                        suggestion(other, KINDS),
                        quoted(KINDS)
                    ),
                ));
            }
        })
    }

    /// The lattice the kind places particles on, if it takes a `lattice` key.
    pub fn lattice(&self) -> Option<LatticeKind> {
        match self {
            Params::ShockTube(p) => Some(p.lattice),
            Params::Sedov(p) => Some(p.lattice),
            Params::CollidingFlows(p) => Some(p.lattice),
            Params::Lattice(p) => Some(p.lattice),
            Params::ColdSphere(p) => Some(p.lattice),
            Params::Evrard(p) => Some(p.lattice),
            Params::Polytrope(p) => Some(p.lattice),
            Params::RotatingCloud(p) => Some(p.lattice),
            Params::Bondi(p) => Some(p.lattice),
            Params::JeansWave(p) => Some(p.lattice),
            Params::Soundwave(p) => Some(p.lattice),
            Params::Gresho(p) => Some(p.lattice),
            Params::Noh(p) => Some(p.lattice),
            Params::Square(p) => Some(p.lattice),
            Params::File(_) | Params::Plummer(_) | Params::Khi(_) | Params::None(_) => None,
        }
    }

    /// Range and consistency checks; the self-gravity kinds also check the dimension and EOS.
    pub fn validate(
        &self,
        dim: usize,
        boundary: &boundary::Params,
        eos: &eos::Params,
    ) -> Result<(), Invalid> {
        self.validate_kind(dim, boundary, eos)?;
        if let Some((n, key)) = self.estimated_particles(dim, boundary) {
            budget::check_count(n, key)?;
        }
        Ok(())
    }

    /// The number of particles these ICs make, estimated without making them, with the key
    /// that sets it (`None` for a file, whose count the reader checks).
    pub fn estimated_particles(
        &self,
        dim: usize,
        boundary: &boundary::Params,
    ) -> Option<(f64, &'static str)> {
        let filled = |n: usize| budget::filled_box(n, dim, boundary);
        Some(match self {
            Params::ShockTube(p) => (p.estimated_particles(dim, boundary), "ics.particles_left"),
            Params::Sedov(p) => (filled(p.resolution), "ics.resolution"),
            Params::CollidingFlows(p) => (filled(p.resolution), "ics.resolution"),
            Params::Lattice(p) => (filled(p.resolution), "ics.resolution"),
            Params::JeansWave(p) => (filled(p.resolution), "ics.resolution"),
            Params::Soundwave(p) => (filled(p.resolution), "ics.resolution"),
            Params::Gresho(p) => (filled(p.resolution), "ics.resolution"),
            Params::Khi(p) => (filled(p.resolution), "ics.resolution"),
            Params::Square(p) => (filled(p.resolution), "ics.resolution"),
            Params::Noh(p) => ((p.resolution as f64).powi(dim as i32), "ics.resolution"),
            Params::Plummer(p) => (p.particles as f64, "ics.particles"),
            Params::Evrard(p) => (p.particles as f64, "ics.particles"),
            Params::Polytrope(p) => (p.particles as f64, "ics.particles"),
            Params::RotatingCloud(p) => (p.particles as f64, "ics.particles"),
            Params::Bondi(p) => (p.particles as f64, "ics.particles"),
            Params::ColdSphere(p) if p.resolution > 0 => {
                ((p.resolution as f64).powi(dim as i32), "ics.resolution")
            }
            Params::ColdSphere(p) => (p.particles as f64, "ics.particles"),
            Params::None(_) => (0.0, "ics.kind"),
            Params::File(_) => return None,
        })
    }

    fn validate_kind(
        &self,
        dim: usize,
        boundary: &boundary::Params,
        eos: &eos::Params,
    ) -> Result<(), Invalid> {
        match self {
            Params::ShockTube(p) => p.validate(dim, boundary),
            Params::Sedov(p) => p.validate(dim, boundary),
            Params::CollidingFlows(p) => p.validate(dim, boundary),
            Params::Lattice(p) => p.validate(dim, boundary),
            Params::File(p) => check(!p.path.is_empty(), "ics.path", || {
                "must not be empty".into()
            }),
            Params::Plummer(p) => p.validate(dim),
            Params::ColdSphere(p) => p.validate(dim, eos),
            Params::Evrard(p) => p.validate(dim, eos),
            Params::Polytrope(p) => p.validate(dim, eos),
            Params::RotatingCloud(p) => p.validate(dim),
            Params::Bondi(p) => p.validate(dim, eos),
            Params::JeansWave(p) => p.validate(dim, boundary, eos),
            Params::Soundwave(p) => p.validate(dim, boundary, eos),
            Params::Gresho(p) => p.validate(dim, boundary, eos),
            Params::Khi(p) => p.validate(dim, boundary, eos),
            Params::Noh(p) => p.validate(dim, eos),
            Params::Square(p) => p.validate(dim, boundary, eos),
            Params::None(_) => Ok(()),
        }
    }
}

fn quoted(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("\"{n}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The box [lo, hi] of a validated parameter set; ICs that fill a region need it.
pub fn require_box<const D: usize>(
    boundary: &boundary::Params,
    kind: &str,
) -> Result<(Vector<D>, Vector<D>), Invalid> {
    match (&boundary.box_min, &boundary.box_max) {
        (Some(lo), Some(hi)) => Ok((Vector::from_slice(lo), Vector::from_slice(hi))),
        _ => Err(Invalid::new(
            "boundary.box_min",
            format!(
                "required: ics.kind = \"{kind}\" fills the box, so boundary.box_min and box_max must be given"
            ),
        )),
    }
}

/// Checks of a plane wave along x in a periodic box (sound and Jeans waves): the box length
/// `lx` holds a whole number of wavelengths, and with an isothermal equation of state the
/// wave's sound speed is the EOS's.
pub(crate) fn check_periodic_wave(
    lx: f64,
    wavelength: f64,
    density: f64,
    sound_speed: f64,
    eos: &eos::Params,
) -> Result<(), Invalid> {
    let waves = lx / wavelength;
    check(
        waves.round() >= 1.0 && (waves - waves.round()).abs() < 1e-9 * waves,
        "ics.wavelength",
        || {
            format!(
                "the box length along x ({lx}) must be a whole number of wavelengths, got {waves} wavelengths"
            )
        },
    )?;
    if eos.kind == eos::EosKind::Isothermal {
        check(
            (sound_speed - eos.sound_speed).abs() <= 1e-12 * eos.sound_speed,
            "ics.sound_speed",
            || {
                format!(
                    "with eos.kind = \"isothermal\" the sound speed is eos.sound_speed = {}; give the same value here, got {sound_speed}",
                    eos.sound_speed
                )
            },
        )?;
    }
    if matches!(
        eos.kind,
        eos::EosKind::Barotropic | eos::EosKind::Polytropic
    ) {
        // The wave travels at sqrt(dP/drho) of the gas's own law at the mean density.
        let c = eos.build().sound_speed(density, 0.0);
        let kind = if eos.kind == eos::EosKind::Barotropic {
            "barotropic"
        } else {
            "polytropic"
        };
        check(
            (sound_speed - c).abs() <= 1e-9 * c,
            "ics.sound_speed",
            || {
                format!(
                    "with eos.kind = \"{kind}\" the sound speed at ics.density = {density} is \
                     sqrt(dP/drho) = {c:.12}; give that value here, got {sound_speed}"
                )
            },
        )?;
    }
    Ok(())
}

/// Checks that every axis of a `dim`-dimensional run is periodic (ICs that fill a periodic box).
pub fn require_periodic(
    boundary: &boundary::Params,
    dim: usize,
    kind: &str,
) -> Result<(), Invalid> {
    for (axis, k) in ["x", "y", "z"].iter().zip(boundary.kinds()).take(dim) {
        check(
            k == boundary::BoundaryKind::Periodic,
            &format!("boundary.{axis}"),
            || {
                format!(
                    "ics.kind = \"{kind}\" needs a periodic box: set boundary.{axis} = \"periodic\""
                )
            },
        )?;
    }
    Ok(())
}

/// Builds the initial particles of `[ics]` (`glass` for glass lattices, `boundary` for the box,
/// `eos` for u from pressure, `g` for the flows in a point mass's field, `eta` for the first
/// guess of h; `expected` is the kind of
/// particle the run moves, which a file must hold). Positions, velocities, masses, u
/// and a first guess of h are set; density and the final h come from the first density pass.
/// With them, the `Time` of an IC file (`None` for the other kinds).
pub fn generate<const D: usize>(
    ics: &Params,
    glass: &glass::Params,
    boundary: &boundary::Params,
    eos: &eos::Params,
    g: f64,
    eta: f64,
    expected: ParticleKind,
) -> crate::error::Result<(Particles<D>, Option<f64>)> {
    let eos = eos.build();
    // Glass lattices: make (or read) the tile first, so its errors are values.
    let _glass = if ics.lattice() == Some(LatticeKind::Glass) {
        Some(glass::Scope::enter::<D>(glass)?)
    } else {
        None
    };
    let mut file_time = None;
    let parts = match ics {
        Params::ShockTube(p) => shock_tube::generate::<D>(p, boundary, &eos, eta)?,
        Params::Sedov(p) => sedov::generate::<D>(p, boundary, &eos, eta)?,
        Params::CollidingFlows(p) => colliding_flows::generate::<D>(p, boundary, &eos, eta)?,
        Params::Lattice(p) => uniform::generate::<D>(p, boundary, &eos, eta)?,
        Params::File(p) => {
            let (mut parts, meta) = file::load::<D>(p, boundary, expected)?;
            guess_missing_h(&mut parts, eta);
            file_time = Some(meta.time);
            parts
        }
        Params::Plummer(p) => plummer::generate::<D>(p, eta)?,
        Params::ColdSphere(p) => cold_sphere::generate::<D>(p, eta)?,
        Params::Evrard(p) => evrard::generate::<D>(p, eta)?,
        Params::Polytrope(p) => polytrope::generate::<D>(p, &eos, eta)?,
        Params::RotatingCloud(p) => rotating_cloud::generate::<D>(p, &eos, eta)?,
        Params::Bondi(p) => bondi::generate::<D>(p, &eos, g, eta)?,
        Params::JeansWave(p) => jeans_wave::generate::<D>(p, boundary, &eos, eta)?,
        Params::Soundwave(p) => soundwave::generate::<D>(p, boundary, &eos, eta)?,
        Params::Gresho(p) => gresho::generate::<D>(p, boundary, &eos, eta)?,
        Params::Khi(p) => khi::generate::<D>(p, boundary, &eos, eta)?,
        Params::Noh(p) => noh::generate::<D>(p, &eos, eta)?,
        Params::Square(p) => square::generate::<D>(p, boundary, &eos, eta)?,
        Params::None(_) => return Ok((Particles::default(), None)),
    };
    if parts.is_empty() {
        return Err(crate::error::Error::Ics(
            "the initial conditions contain no particles".into(),
        ));
    }
    Ok((parts, file_time))
}

/// Particles read without smoothing lengths get the mean-spacing estimate
/// h = eta (V_bbox / N)^(1/D) as the starting guess of the density solve.
fn guess_missing_h<const D: usize>(parts: &mut Particles<D>, eta: f64) {
    if parts.h.iter().all(|h| *h > 0.0) || parts.is_empty() {
        return;
    }
    let mut lo = parts.pos[0];
    let mut hi = parts.pos[0];
    for x in &parts.pos {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    let extent = hi - lo;
    let size = extent
        .0
        .iter()
        .cloned()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let volume: f64 = (0..D).map(|k| extent[k].max(1e-3 * size)).product();
    let guess = eta * (volume / parts.len() as f64).powf(1.0 / D as f64);
    for h in parts.h.iter_mut().filter(|h| !(**h > 0.0)) {
        *h = guess;
    }
}

/// Appends the points of a uniform region with density `rho`, internal energy `u`, velocity
/// `v`, each particle carrying mass rho * volume / N; ids continue from the store's length.
pub(crate) fn push_region<const D: usize>(
    parts: &mut Particles<D>,
    points: &[Vector<D>],
    volume: f64,
    rho: f64,
    u: f64,
    vel: Vector<D>,
    eta: f64,
) {
    let m = rho * volume / points.len() as f64;
    let h = eta * (m / rho).powf(1.0 / D as f64);
    for p in points {
        let id = parts.len() as u64;
        parts.push(id, m, *p, vel, u, h);
    }
}

/// Volume of the box [lo, hi].
pub(crate) fn box_volume<const D: usize>(lo: &Vector<D>, hi: &Vector<D>) -> f64 {
    (0..D).map(|k| hi[k] - lo[k]).product()
}

/// Internal energy of a fluid state under the run's EOS.
pub(crate) fn state_energy(eos: &Eos, s: &FluidState) -> f64 {
    eos.internal_energy(s.density, s.pressure)
}

pub(crate) fn invalid_to_error(inv: Invalid) -> crate::error::Error {
    crate::error::Error::Ics(format!("{}: {}", inv.key, inv.message))
}
