//! `mithril validate`: runs the library's validation problems (`mithril::validation`), writes
//! `DIR/report.md` (one table row per check) and one PNG per problem (the numerical profile
//! against the exact one), drawn with plotters and the embedded DejaVu Sans font (`font`).

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, anyhow, bail};
use mithril::hydro::SchemeKind;
use mithril::validation::{self, Bound, Comparison, Figure, Problem, ProblemResult, Tier};
use plotters::prelude::*;

/// The schemes of `--schemes`: `hydro.scheme` names, or `none` for no side-by-side runs.
pub fn parse_schemes(names: &[String]) -> Result<Vec<SchemeKind>> {
    if names.len() == 1 && names[0] == "none" {
        return Ok(Vec::new());
    }
    names
        .iter()
        .map(|name| {
            validation::ALL_SCHEMES
                .iter()
                .copied()
                .find(|s| s.name() == name)
                .ok_or_else(|| {
                    let known: Vec<&str> =
                        validation::ALL_SCHEMES.iter().map(|s| s.name()).collect();
                    anyhow!(
                        "--schemes: unknown scheme `{name}`; known: {}, or none",
                        known.join(", ")
                    )
                })
        })
        .collect()
}

/// Runs the problems named in `only` (all if empty) at `tier`, the hydrodynamics problems
/// also with each of `schemes` side by side, writes the report and figures into `out`, and
/// fails if any check fails or any problem stops with an error.
pub fn run(tier: Tier, only: &[String], schemes: &[SchemeKind], out: &Path) -> Result<()> {
    let selected: Vec<&Problem> = if only.is_empty() {
        validation::problems().iter().collect()
    } else {
        only.iter()
            .map(|name| {
                validation::problem(name).ok_or_else(|| {
                    let names: Vec<&str> = validation::problems().iter().map(|p| p.name).collect();
                    anyhow!("unknown problem `{name}`; known: {}", names.join(", "))
                })
            })
            .collect::<Result<_>>()?
    };
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    crate::font::register()?;
    let work = out.join("runs");
    let results = run_problems(&selected, tier, &work, schemes, out)?;
    let report = report(tier, &selected, &results);
    let path = out.join("report.md");
    std::fs::write(&path, report).with_context(|| format!("cannot write {}", path.display()))?;
    let failed: Vec<&str> = results
        .iter()
        .filter_map(|r| match r {
            Ok(r) if r.passed() => None,
            Ok(r) => Some(r.name.as_str()),
            Err((name, _)) => Some(name.as_str()),
        })
        .collect();
    eprintln!("mithril: validate: report in {}", path.display());
    if !failed.is_empty() {
        bail!(
            "{} of {} problems failed: {}",
            failed.len(),
            results.len(),
            failed.join(", ")
        );
    }
    Ok(())
}

/// A problem's result, or its name and the error that stopped it.
type Outcome = std::result::Result<ProblemResult, (String, String)>;

/// Runs `selected` several at a time, returning their outcomes in `selected`'s order. The
/// problems are small: one of them barely keeps two threads busy, so the pool's threads are
/// split into lanes (as many as threads, at most one per problem), each with its own rayon pool,
/// which takes the next problem not yet started. Each problem's lines go to standard error in
/// one piece when it ends. An error drawing a figure stops `validate`.
fn run_problems(
    selected: &[&Problem],
    tier: Tier,
    work: &Path,
    schemes: &[SchemeKind],
    out: &Path,
) -> Result<Vec<Outcome>> {
    let threads = rayon::current_num_threads();
    let lanes = threads.min(selected.len()).max(1);
    let per_lane = (threads / lanes).max(1);
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<Result<Outcome>>>> =
        selected.iter().map(|_| Mutex::new(None)).collect();
    std::thread::scope(|scope| -> Result<()> {
        let mut handles = Vec::new();
        for _ in 0..lanes {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(per_lane)
                .build()
                .context("cannot make a thread pool for validate")?;
            let (next, slots) = (&next, &slots);
            handles.push(scope.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(p) = selected.get(i) else { break };
                    let outcome = pool.install(|| run_problem(p, tier, work, schemes, out));
                    *slots[i].lock().expect("no lane panics holding a slot") = Some(outcome);
                }
            }));
        }
        for h in handles {
            if let Err(panic) = h.join() {
                std::panic::resume_unwind(panic);
            }
        }
        Ok(())
    })?;
    slots
        .into_iter()
        .map(|slot| {
            slot.into_inner()
                .expect("no lane panics holding a slot")
                .expect("every problem was taken by a lane")
        })
        .collect()
}

/// Runs one problem and draws its figures; its report lines go to standard error at the end.
fn run_problem(
    p: &Problem,
    tier: Tier,
    work: &Path,
    schemes: &[SchemeKind],
    out: &Path,
) -> Result<Outcome> {
    eprintln!("mithril: validate: {} ({})", p.name, p.description);
    let mut log = format!("mithril: validate: {} done\n", p.name);
    let outcome = match p.run(tier, work, schemes) {
        Ok(r) if r.skipped.is_some() => {
            let _ = writeln!(
                log,
                "  skipped: {}",
                r.skipped.as_deref().unwrap_or_default()
            );
            Ok(r)
        }
        Ok(r) => {
            for c in &r.checks {
                let threshold = match c.bound {
                    Bound::Reported => String::new(),
                    b => format!("{} {:.4e}", bound_symbol(b), c.threshold),
                };
                let _ = writeln!(
                    log,
                    "  {:<34} {:>10.4e}  {threshold:<14} {}",
                    c.norm,
                    c.value,
                    verdict(c)
                );
            }
            let _ = writeln!(log, "  {} particles, {:.1} s", r.particles, r.wall_time);
            let png = out.join(format!("{}.png", r.name));
            let figures: Vec<&Figure> = std::iter::once(&r.figure).chain(&r.panels).collect();
            plot_panels(&figures, &png)
                .with_context(|| format!("cannot draw {}", png.display()))?;
            if let Some(m) = &r.map {
                draw_map(m, &out.join(format!("{}_map.png", r.name)))?;
            }
            if let Some(c) = &r.comparison {
                write_comparison(&mut log, c);
                let png = out.join(format!("{}_schemes.png", r.name));
                plot(&c.figure, &png).with_context(|| format!("cannot draw {}", png.display()))?;
            }
            Ok(r)
        }
        Err(e) => {
            let _ = writeln!(log, "  error: {e}");
            Err((p.name.to_string(), e.to_string()))
        }
    };
    eprint!("{log}");
    Ok(outcome)
}

/// A problem's snapshot picture (`validation::Map`) as `mithril plot` draws it: log projected
/// density with the sinks and stars marked.
fn draw_map(m: &validation::Map, png: &Path) -> Result<()> {
    crate::plot::run(&crate::plot::Request {
        snapshot: m.snapshot.clone(),
        projection: true,
        field: "density".into(),
        axis: m.axis,
        extent: Some(m.extent),
        pixels: 640,
        at: None,
        log: true,
        markers: true,
        out: Some(png.to_path_buf()),
    })
    .with_context(|| format!("cannot draw {}", png.display()))?;
    Ok(())
}

/// The side-by-side runs for standard error, one line per scheme.
fn write_comparison(log: &mut String, c: &Comparison) {
    let _ = writeln!(
        log,
        "  schemes side by side: {} | CPU s",
        c.norms.join(" | ")
    );
    for run in &c.runs {
        let label = validation::scheme_label(run.scheme);
        let _ = match &run.error {
            Some(e) => writeln!(log, "    {label:<20} did not run: {e}"),
            None => {
                let values: Vec<String> = run.values.iter().map(|v| format!("{v:.3e}")).collect();
                writeln!(
                    log,
                    "    {label:<20} {} | {:.2}",
                    values.join(" | "),
                    run.cpu_seconds
                )
            }
        };
    }
}

/// The report's side-by-side table of one problem.
fn comparison_table(s: &mut String, name: &str, c: &Comparison) {
    let _ = writeln!(s, "### {name}\n");
    let _ = writeln!(s, "| scheme | {} | CPU time |", c.norms.join(" | "));
    let _ = writeln!(s, "|---|{}---|", "---|".repeat(c.norms.len()));
    for run in &c.runs {
        let label = validation::scheme_label(run.scheme);
        match &run.error {
            Some(e) => {
                let e = e.replace('|', "/").replace('\n', " ");
                let _ = writeln!(
                    s,
                    "| {label} | did not run: {e} |{} {:.2} s |",
                    " |".repeat(c.norms.len().saturating_sub(1)),
                    run.cpu_seconds
                );
            }
            None => {
                let values: Vec<String> = run.values.iter().map(|v| format!("{v:.3e}")).collect();
                let _ = writeln!(
                    s,
                    "| {label} | {} | {:.2} s |",
                    values.join(" | "),
                    run.cpu_seconds
                );
            }
        }
    }
    let _ = writeln!(s, "\n![{name}, all schemes]({name}_schemes.png)\n");
}

fn bound_symbol(b: Bound) -> &'static str {
    match b {
        Bound::AtMost => "<=",
        Bound::AtLeast => ">=",
        Bound::Reported => "",
    }
}

/// The pass/fail column: "info" for a value reported without a threshold.
fn verdict(c: &validation::Check) -> &'static str {
    match (c.bound, c.passed()) {
        (Bound::Reported, _) => "info",
        (_, true) => "pass",
        (_, false) => "**FAIL**",
    }
}

/// The Markdown report: one table row per check, then each problem's description and figure.
fn report(
    tier: Tier,
    selected: &[&Problem],
    results: &[std::result::Result<ProblemResult, (String, String)>],
) -> String {
    let mut s = String::new();
    let tier_name = match tier {
        Tier::Quick => "--quick",
        Tier::Full => "--full",
    };
    let _ = writeln!(s, "# Mithril validation report ({tier_name})\n");
    let _ = writeln!(
        s,
        "Scheme: grad-h SPH, M4 kernel, Monaghan (1997) viscosity unless a check names another \
         scheme, kernel or switch (each problem as its test). Thresholds are those of the CI \
         tests named in the last column, where each is justified; \"info\" rows are reported \
         for comparison without a threshold.\n"
    );
    let _ = writeln!(
        s,
        "| test | N | error norm | value | threshold | pass/fail | wall time | threshold from |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for r in results {
        match r {
            Ok(r) if r.skipped.is_some() => {
                let why = r.skipped.as_deref().unwrap_or_default();
                let _ = writeln!(s, "| {} | | not run: {why} | | | skipped | | |", r.name);
            }
            Ok(r) => {
                for (k, c) in r.checks.iter().enumerate() {
                    let (name, n, wall) = if k == 0 {
                        (
                            r.name.clone(),
                            r.particles.to_string(),
                            format!("{:.2} s", r.wall_time),
                        )
                    } else {
                        (String::new(), String::new(), String::new())
                    };
                    let threshold = match c.bound {
                        Bound::Reported => "(reported)".to_string(),
                        b => format!("{} {:.3e}", bound_symbol(b), c.threshold),
                    };
                    let _ = writeln!(
                        s,
                        "| {name} | {n} | {} | {:.3e} | {threshold} | {} | {wall} | {} |",
                        c.norm,
                        c.value,
                        verdict(c),
                        c.source
                    );
                }
            }
            Err((name, e)) => {
                let _ = writeln!(s, "| {name} | | run stopped: {e} | | | **FAIL** | | |");
            }
        }
    }
    let _ = writeln!(s, "\n## Problems\n");
    for (p, r) in selected.iter().zip(results) {
        let _ = writeln!(s, "- **{}**: {}", p.name, p.description);
        if let Ok(r) = r
            && r.skipped.is_none()
        {
            let _ = writeln!(s, "\n  ![{}]({}.png)\n", p.name, p.name);
            if let Some(m) = &r.map {
                let _ = writeln!(s, "  ![{}: {}]({}_map.png)\n", p.name, m.caption, p.name);
            }
        }
    }
    let compared: Vec<(&str, &Comparison)> = results
        .iter()
        .filter_map(|r| match r {
            Ok(r) => r.comparison.as_ref().map(|c| (r.name.as_str(), c)),
            Err(_) => None,
        })
        .collect();
    if !compared.is_empty() {
        let _ = writeln!(s, "\n## Schemes side by side\n");
        let _ = writeln!(
            s,
            "Each problem's set-up run with every scheme asked for (`--schemes`) on the same \
             particles: the SPH schemes with the problem's viscosity, the meshless ones (MFM, \
             MFV; Hopkins 2015) with HLLC faces and the pairwise slope limiter on the \
             kick-drift-kick leapfrog with one global timestep. The values are reported, not \
             checked (each scheme's thresholds are in its tests); the CPU time is that of all \
             the threads that ran it (`validate` runs several problems at once, each on its \
             own threads).\n"
        );
        for (name, c) in compared {
            comparison_table(&mut s, name, c);
        }
    }
    s
}

/// Draws `fig` as a PNG: particle series as small dots, exact solutions as lines.
/// A figure as a 960 x 640 PNG (also `mithril plot --profile`).
pub(crate) fn plot(fig: &Figure, path: &Path) -> Result<()> {
    plot_panels(&[fig], path)
}

/// One figure as a 960 x 640 PNG, or several as a grid of panels (two columns) in one PNG.
fn plot_panels(figs: &[&Figure], path: &Path) -> Result<()> {
    let err = |e: &dyn std::fmt::Debug| anyhow!("plotting: {e:?}");
    crate::font::register()?;
    let cols = if figs.len() > 1 { 2 } else { 1 };
    let rows = figs.len().div_ceil(cols);
    let root = BitMapBackend::new(path, (960 * cols as u32, 640 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    for (area, fig) in root.split_evenly((rows, cols)).iter().zip(figs) {
        draw_figure(fig, area)?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// One figure's chart on a drawing area.
fn draw_figure(
    fig: &Figure,
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
) -> Result<()> {
    let err = |e: &dyn std::fmt::Debug| anyhow!("plotting: {e:?}");
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for s in &fig.series {
        for (&x, &y) in s.x.iter().zip(&s.y) {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    // No finite sample, or a single x or y value: widen to a unit range.
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x0 >= x1 {
        (x0, x1) = (x0 - 1.0, x0 + 1.0);
    }
    if y0 >= y1 {
        (y0, y1) = (y0 - 1.0, y0 + 1.0);
    }
    let pad = 0.05 * (y1 - y0);
    let mut chart = ChartBuilder::on(root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .draw()
        .map_err(|e| err(&e))?;
    let colours = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        BLACK,
    ];
    // Lines (exact solutions) first, so that the particles stay visible on top of them.
    let order = (0..fig.series.len())
        .filter(|&k| !fig.series[k].points)
        .chain((0..fig.series.len()).filter(|&k| fig.series[k].points));
    for k in order {
        let s = &fig.series[k];
        let colour = colours[k % colours.len()];
        // Few samples (a time series) get larger markers than particle clouds.
        let radius = if s.x.len() < 100 { 5 } else { 2 };
        // Non-finite samples (e.g. an exact profile evaluated on its shock) are left out.
        let data =
            s.x.iter()
                .copied()
                .zip(s.y.iter().copied())
                .filter(|(x, y)| x.is_finite() && y.is_finite());
        if s.points {
            chart
                .draw_series(data.map(|(x, y)| Circle::new((x, y), radius, colour.filled())))
                .map_err(|e| err(&e))?
                .label(&s.label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
        } else {
            chart
                .draw_series(LineSeries::new(data, colour.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}
