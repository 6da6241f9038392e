//! `mithril plot`: a snapshot's gas drawn as an SPH-interpolated projection or slice
//! (`mithril::render`, with the kernel the run used), written as a PNG with axes in the run's
//! code units and a colour bar.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use mithril::render::snapshot::{self, DrawError, Mode, draw_snapshot};
use mithril::render::{Image, RenderError, plane_axes};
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

/// Reads the snapshot in its own dimension and draws it (`mithril::render::snapshot`).
pub fn run(req: &Request) -> Result<PathBuf> {
    let mode = if req.projection {
        Mode::Projection
    } else {
        Mode::Slice
    };
    let drawn = draw_snapshot(
        &req.snapshot,
        &req.field,
        &snapshot::Request {
            mode,
            axis: req.axis,
            extent: req.extent,
            pixels: req.pixels,
            at: req.at,
        },
    )
    .map_err(|e| match e {
        DrawError::Render(RenderError::AxisOutOfPlane) => {
            anyhow!("--axis: a 2D run is drawn in its own plane, --axis z")
        }
        DrawError::Render(RenderError::EmptyExtent(e)) => {
            anyhow!("--extent: need a_min < a_max and b_min < b_max, got {e:?}")
        }
        DrawError::NoGas => anyhow!("{}: no gas particles to draw", req.snapshot.display()),
        other => other.into(),
    })?;
    let (meta, view, rendered) = (&drawn.meta, &drawn.drawn.view, &drawn.drawn.rendered);
    let d = meta.dimension;
    let weighted = rendered.field.is_some();
    let image = rendered.field.as_ref().unwrap_or(&rendered.density);
    let axis_names = ["x", "y", "z"];
    let (ia, ib) = plane_axes(req.axis);
    let what = match (req.projection, weighted, d) {
        (true, false, 3) => "column density".to_string(),
        (true, true, 3) => format!(
            "{} (density-weighted along {})",
            req.field, axis_names[req.axis]
        ),
        (false, _, 3) => format!(
            "{}, slice {} = {:.4}",
            req.field, axis_names[req.axis], view.at
        ),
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
    let quantity = if req.projection && !weighted && d == 3 {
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
