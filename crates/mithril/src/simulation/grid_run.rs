//! A run of the uniform-grid solver (`[grid]`) from a parameter file: the same box,
//! boundaries, equation of state, initial conditions and output times as a particle run, with
//! `grid_NNNN.hdf5` snapshots (`io::grid_snapshot`).

use super::{Monitor, RunSummary, StepReport, prepare_output};
use crate::config::Validated;
use crate::error::{Error, Result};
use crate::grid::initial::initial_state;
use crate::grid::{Grid, GridBoundary, GridScheme, GridTotals};
use crate::io::conserved::Conserved;
use crate::io::grid_snapshot::write_grid_snapshot;
use crate::math::Vector;
use crate::parameters::Parameters;

fn conserved<const D: usize>(t: &GridTotals<D>, grid: &Grid<D>) -> Conserved {
    let vol: f64 = (0..D).map(|k| grid.dx[k]).product();
    let kinetic: f64 = grid
        .cells_state()
        .iter()
        .map(|(_, w)| 0.5 * w.rho * w.v.norm2() * vol)
        .sum();
    Conserved {
        kinetic,
        thermal: t.energy - kinetic,
        potential: 0.0,
        momentum: t.momentum.to_3d(),
        angular_momentum: [0.0; 3],
        mass: t.mass,
    }
}

/// Runs the grid `params` describe to `simulation.t_end`, writing a snapshot at t = 0 and at
/// every output time. A stop request ends the run after the current step (a grid run keeps no
/// checkpoints yet).
pub fn run_grid<const D: usize>(
    params: Validated<Parameters>,
    monitor: &mut dyn Monitor,
) -> Result<RunSummary> {
    let out_dir = prepare_output(&params, true)?;
    let corner = |v: &Option<Vec<f64>>| -> Vector<D> {
        let v = v.as_deref().unwrap_or(&[]);
        Vector::from_fn(|k| v.get(k).copied().unwrap_or(0.0))
    };
    let (lo, hi) = (
        corner(&params.boundary.box_min),
        corner(&params.boundary.box_max),
    );
    let kinds = params.boundary.kinds();
    let boundary: [GridBoundary; D] = std::array::from_fn(|k| kinds[k].into());
    let gamma = params.eos.gamma;
    let initial = initial_state::<D>(&params.ics, gamma, lo, hi).map_err(Error::Ics)?;
    let cells: [usize; D] = std::array::from_fn(|k| params.grid.cells[k]);
    let scheme = GridScheme {
        gamma,
        courant: params.grid.courant,
        solver: params.grid.riemann_solver,
        limiter: params.grid.limiter,
    };
    let mut grid = Grid::<D>::new(cells, lo, hi, boundary, scheme, initial);
    let t_end = params.simulation.t_end;
    let times: Vec<f64> = match &params.output.times {
        Some(t) => t.clone(),
        None => {
            let dt = params.output.snapshot_dt;
            let n = (t_end / dt * (1.0 + 1e-12)).floor() as usize;
            (1..=n).map(|k| k as f64 * dt).collect()
        }
    };
    let initial_totals = conserved(&grid.totals(), &grid);
    let mut snapshots = Vec::new();
    let mut write = |grid: &Grid<D>, monitor: &mut dyn Monitor| -> Result<()> {
        let path = out_dir.join(format!("grid_{:04}.hdf5", snapshots.len()));
        write_grid_snapshot(&path, grid)?;
        monitor.log(&format!("t = {:.6e}: wrote {}", grid.time, path.display()));
        snapshots.push(path);
        Ok(())
    };
    write(&grid, monitor)?;
    let physics = |e: String, step: u64, time: f64| Error::Physics {
        message: e,
        id: 0,
        step,
        time,
        snapshot: String::new(),
    };
    'outer: for &t_out in times.iter().filter(|&&t| t <= t_end * (1.0 + 1e-12)) {
        while grid.time < t_out * (1.0 - 1e-14) {
            let dt = grid.timestep().min(t_out - grid.time);
            grid.step(dt)
                .map_err(|e| physics(e, grid.steps, grid.time))?;
            monitor.step(&StepReport {
                time: grid.time,
                t_end,
                step: grid.steps,
                dt,
                updates: grid.steps * grid.len() as u64,
            });
            if monitor.stop_requested() {
                monitor.log("stop requested: the grid run ends here (no checkpoint)");
                break 'outer;
            }
        }
        write(&grid, monitor)?;
    }
    let last = conserved(&grid.totals(), &grid);
    Ok(RunSummary {
        steps: grid.steps,
        time: grid.time,
        snapshots,
        initial: initial_totals,
        last,
        stopped_at: None,
    })
}
