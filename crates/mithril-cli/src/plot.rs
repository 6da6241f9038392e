//! `mithril plot`: a snapshot's gas drawn as an SPH-interpolated projection or slice
//! (`mithril::render`, with the kernel the run used), written as a PNG with axes in the run's
//! code units and a colour bar.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use mithril::io::snapshot::{SnapshotError, SnapshotMeta, read_snapshot};
use mithril::kernel::{Kernel, KernelKind, M4, Quintic, WendlandC2, WendlandC4, WendlandC6};
use mithril::particles::Particles;
use mithril::render::{self, Image, Rendered, Sources, View, plane_axes};
use plotters::prelude::*;

/// What `mithril plot` was asked for.
pub struct Request {
    pub snapshot: PathBuf,
    /// Projection (true) or slice.
    pub projection: bool,
    pub field: String,
    pub axis: usize,
    pub extent: Option<[f64; 4]>,
    pub pixels: usize,
    /// The slice plane on `axis` (default: the box centre).
    pub at: Option<f64>,
    pub log: bool,
    pub out: Option<PathBuf>,
}

/// The fields `plot` draws, by name.
pub const FIELDS: [&str; 9] = [
    "density",
    "internal_energy",
    "pressure",
    "sound_speed",
    "vx",
    "vy",
    "vz",
    "speed",
    "smoothing_length",
];

/// A particle field by name (`None` for density, which the images carry themselves).
fn field_values<const D: usize>(p: &Particles<D>, name: &str) -> Result<Option<Vec<f64>>> {
    let component = |k: usize| {
        p.vel
            .iter()
            .map(|v| if k < D { v[k] } else { 0.0 })
            .collect()
    };
    Ok(Some(match name {
        "density" => return Ok(None),
        "internal_energy" => p.u.clone(),
        "pressure" => p.pressure.clone(),
        "sound_speed" => p.sound_speed.clone(),
        "vx" => component(0),
        "vy" => component(1),
        "vz" => component(2),
        "speed" => p.vel.iter().map(|v| v.norm()).collect(),
        "smoothing_length" => p.h.clone(),
        _ => bail!("unknown field `{name}`; known: {}", FIELDS.join(", ")),
    }))
}

/// Reads the snapshot in its own dimension and draws it.
pub fn run(req: &Request) -> Result<PathBuf> {
    match read_snapshot::<3>(&req.snapshot) {
        Ok((parts, meta)) => draw(req, parts, meta),
        Err(SnapshotError::DimensionMismatch { found: 2, .. }) => {
            let (parts, meta) = read_snapshot::<2>(&req.snapshot)?;
            draw(req, parts, meta)
        }
        Err(SnapshotError::DimensionMismatch { found: 1, .. }) => {
            bail!(
                "{}: a 1D run has no images (plot its profile with h5py)",
                req.snapshot.display()
            )
        }
        Err(e) => Err(e.into()),
    }
}

fn draw<const D: usize>(
    req: &Request,
    mut parts: Particles<D>,
    meta: SnapshotMeta,
) -> Result<PathBuf> {
    if parts.is_empty() {
        bail!("{}: no gas particles to draw", req.snapshot.display());
    }
    if D == 2 && req.axis != 2 {
        bail!("--axis: a 2D run is drawn in its own plane, --axis z");
    }
    if meta.h_is_support_radius {
        let support = support_of(meta.kernel);
        parts.h.iter_mut().for_each(|h| *h /= support);
    }
    let values = field_values(&parts, &req.field)?;
    let (ia, ib) = plane_axes(req.axis);
    let extent = match req.extent {
        Some(e) => e,
        None => default_extent(&parts, &meta, ia, ib),
    };
    let (wa, wb) = (extent[1] - extent[0], extent[3] - extent[2]);
    if !(wa > 0.0 && wb > 0.0) {
        bail!("--extent: need a_min < a_max and b_min < b_max, got {extent:?}");
    }
    let nx = req.pixels.max(1);
    let ny = ((nx as f64 * wb / wa).round() as usize).max(1);
    let at = req
        .at
        .unwrap_or(0.5 * (meta.box_min[req.axis] + meta.box_max[req.axis]));
    let view = View {
        axis: req.axis,
        extent,
        nx,
        ny,
        at,
    };
    let ghosts = periodic_images(&parts, &meta, values.as_deref(), (ia, ib));
    let src = Sources {
        pos: &ghosts.pos,
        mass: &ghosts.mass,
        rho: &ghosts.rho,
        h: &ghosts.h,
    };
    let values = ghosts.values;
    let rendered = match meta.kernel {
        KernelKind::M4 => render_with::<M4, D>(req, &src, values.as_deref(), &view),
        KernelKind::Quintic => render_with::<Quintic, D>(req, &src, values.as_deref(), &view),
        KernelKind::WendlandC2 => render_with::<WendlandC2, D>(req, &src, values.as_deref(), &view),
        KernelKind::WendlandC4 => render_with::<WendlandC4, D>(req, &src, values.as_deref(), &view),
        KernelKind::WendlandC6 => render_with::<WendlandC6, D>(req, &src, values.as_deref(), &view),
    }?;
    let image = rendered.field.as_ref().unwrap_or(&rendered.density);
    let axis_names = ["x", "y", "z"];
    let what = match (req.projection, values.is_some(), D) {
        (true, false, 3) => "column density".to_string(),
        (true, true, 3) => format!(
            "{} (density-weighted along {})",
            req.field, axis_names[req.axis]
        ),
        (false, _, 3) => format!("{}, slice {} = {at:.4}", req.field, axis_names[req.axis]),
        _ => req.field.clone(),
    };
    let name = req
        .snapshot
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let title = format!("{name}: {what}, t = {:.4}", meta.time);
    let out = req.out.clone().unwrap_or_else(|| {
        let kind = if req.projection {
            "projection"
        } else {
            "slice"
        };
        req.snapshot.with_file_name(format!(
            "{name}_{}_{kind}_{}.png",
            req.field, axis_names[req.axis]
        ))
    });
    let unit = format!("[{:.4e} cm]", meta.units.length_cm);
    let labels = (
        format!("{} {unit}", axis_names[ia]),
        format!("{} {unit}", axis_names[ib]),
    );
    let quantity = if req.projection && values.is_none() && D == 3 {
        "column density"
    } else {
        req.field.as_str()
    };
    let bar_label = if req.log {
        format!("log10 {quantity}")
    } else {
        quantity.to_string()
    };
    png(image, &title, &labels, &bar_label, req.log, &out)
        .with_context(|| format!("cannot draw {}", out.display()))?;
    Ok(out)
}

/// The particles with their periodic images across the box faces on the image's axes, as far
/// as their kernels reach (2h for the widest-supported kernel, 3h), so that a periodic box is
/// drawn without darkened edges.
struct WithImages<const D: usize> {
    pos: Vec<mithril::math::Vector<D>>,
    mass: Vec<f64>,
    rho: Vec<f64>,
    h: Vec<f64>,
    values: Option<Vec<f64>>,
}

fn periodic_images<const D: usize>(
    p: &Particles<D>,
    meta: &SnapshotMeta,
    values: Option<&[f64]>,
    (ia, ib): (usize, usize),
) -> WithImages<D> {
    let mut out = WithImages {
        pos: p.pos.clone(),
        mass: p.mass.clone(),
        rho: p.rho.clone(),
        h: p.h.clone(),
        values: values.map(<[f64]>::to_vec),
    };
    let support = support_of(meta.kernel);
    let shifts = |k: usize, x: f64, reach: f64| -> Vec<f64> {
        let (lo, hi) = (meta.box_min[k], meta.box_max[k]);
        let l = hi - lo;
        if k >= D || !meta.periodic[k] || l <= 0.0 {
            return vec![0.0];
        }
        let mut s = vec![0.0];
        if x - lo < reach {
            s.push(l);
        }
        if hi - x < reach {
            s.push(-l);
        }
        s
    };
    for j in 0..p.len() {
        let reach = support * p.h[j];
        for sa in shifts(ia, p.pos[j][ia], reach) {
            for sb in shifts(ib, p.pos[j][ib], reach) {
                if sa == 0.0 && sb == 0.0 {
                    continue;
                }
                let mut x = p.pos[j];
                x[ia] += sa;
                if ib < D {
                    x[ib] += sb;
                }
                out.pos.push(x);
                out.mass.push(p.mass[j]);
                out.rho.push(p.rho[j]);
                out.h.push(p.h[j]);
                if let (Some(v), Some(all)) = (values, out.values.as_mut()) {
                    all.push(v[j]);
                }
            }
        }
    }
    out
}

fn render_with<K: Kernel, const D: usize>(
    req: &Request,
    src: &Sources<D>,
    values: Option<&[f64]>,
    view: &View,
) -> Result<Rendered> {
    let r = if req.projection {
        render::projection::<K, D>(src, values, view)
    } else {
        render::slice::<K, D>(src, values, view)
    };
    r.map_err(|e| anyhow!("{e}"))
}

fn support_of(kind: KernelKind) -> f64 {
    match kind {
        KernelKind::M4 => M4::SUPPORT,
        KernelKind::Quintic => Quintic::SUPPORT,
        KernelKind::WendlandC2 => WendlandC2::SUPPORT,
        KernelKind::WendlandC4 => WendlandC4::SUPPORT,
        KernelKind::WendlandC6 => WendlandC6::SUPPORT,
    }
}

/// The box on the plane axes where it has width, else the particles' range.
fn default_extent<const D: usize>(
    p: &Particles<D>,
    meta: &SnapshotMeta,
    ia: usize,
    ib: usize,
) -> [f64; 4] {
    let range = |k: usize| {
        let (lo, hi) = (meta.box_min[k], meta.box_max[k]);
        if hi > lo {
            (lo, hi)
        } else {
            let lo = p.pos.iter().map(|x| x[k]).fold(f64::INFINITY, f64::min);
            let hi = p.pos.iter().map(|x| x[k]).fold(f64::NEG_INFINITY, f64::max);
            let pad = 0.02 * (hi - lo).max(1e-300);
            (lo - pad, hi + pad)
        }
    };
    let ((a0, a1), (b0, b1)) = (range(ia), range(ib));
    [a0, a1, b0, b1]
}

/// Viridis (van der Walt & Smith 2015, matplotlib's default map) at nine evenly spaced stops.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of t in [0, 1], linear between the stops.
fn colour(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let k = (x as usize).min(VIRIDIS.len() - 2);
    let f = x - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The colour-bar range: min and max of the finite values (positive ones under `log`, as
/// log10).
fn value_range(img: &Image, log: bool) -> Result<(f64, f64)> {
    let vals = img
        .data
        .iter()
        .copied()
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .map(|v| if log { v.log10() } else { v });
    let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        bail!(
            "the image has no finite{} values",
            if log { " positive" } else { "" }
        );
    }
    Ok(if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, hi + 0.5)
    })
}

fn png(
    img: &Image,
    title: &str,
    (xl, yl): &(String, String),
    bar_label: &str,
    log: bool,
    out: &Path,
) -> Result<()> {
    let err = |e: &dyn std::fmt::Debug| anyhow!("plotting: {e:?}");
    let (lo, hi) = value_range(img, log)?;
    crate::font::register()?;
    let (w, h) = (img.nx as u32 + 240, img.ny as u32 + 120);
    let root = BitMapBackend::new(out, (w, h)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (main, bar) = root.split_horizontally(w - 130);
    let e = img.extent;
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(e[0]..e[1], e[2]..e[3])
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(xl)
        .y_desc(yl)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(&e))?;
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let mut rgb = Vec::with_capacity(pw as usize * ph as usize * 3);
    for py in 0..ph as usize {
        let j = ((ph as usize - 1 - py) * img.ny) / ph as usize;
        for px in 0..pw as usize {
            let i = (px * img.nx) / pw as usize;
            let v = img.at(i, j);
            let v = if log {
                if v > 0.0 { v.log10() } else { lo }
            } else {
                v
            };
            let c = colour((v - lo) / (hi - lo));
            rgb.extend_from_slice(&[c.0, c.1, c.2]);
        }
    }
    let bitmap = BitMapElement::with_owned_buffer((e[0], e[3]), (pw, ph), rgb)
        .ok_or_else(|| anyhow!("plotting: image buffer size"))?;
    chart
        .draw_series(std::iter::once(bitmap))
        .map_err(|e| err(&e))?;
    let mut cbar = ChartBuilder::on(&bar)
        .margin_top(44)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| err(&e))?;
    cbar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_label_formatter(&|v| format!("{v:.3}"))
        .y_desc(bar_label)
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(|e| err(&e))?;
    let steps = 256;
    cbar.draw_series((0..steps).map(|k| {
        let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
        let c = colour((a + b) / 2.0);
        Rectangle::new(
            [(0.0, lo + (hi - lo) * a), (1.0, lo + (hi - lo) * b)],
            c.filled(),
        )
    }))
    .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}
