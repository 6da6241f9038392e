//! Snapshots of a grid run: `Header` (time, dimension, cells, box, gamma) and `Grid` with one
//! dataset per cell-centred field, shaped [n_z][n_y][n_x] (x varying fastest, the order
//! `Grid` stores and numpy's `arr.T` turns into [x][y][z] for `yt.load_uniform_grid`),
//! written atomically like the particle snapshots.

use std::path::Path;

use hdf5_metno as hdf5;

use crate::grid::Grid;
use crate::io::snapshot::{Context, SnapshotError, array_attr, scalar_attr, write_atomic};

/// Writes the interior cells of `grid` to `path`.
pub fn write_grid_snapshot<const D: usize>(
    path: &Path,
    grid: &Grid<D>,
) -> Result<(), SnapshotError> {
    write_atomic(path, |tmp| {
        let file = hdf5::File::create(tmp).ctx(path, || format!("creating {}", tmp.display()))?;
        let header = file
            .create_group("Header")
            .ctx(path, || "creating group Header".into())?;
        scalar_attr(&header, path, "Time", grid.time)?;
        scalar_attr(&header, path, "Dimension", D as i32)?;
        scalar_attr(&header, path, "Gamma", grid.scheme.gamma)?;
        let cells: Vec<u64> = grid.cells.iter().map(|&n| n as u64).collect();
        array_attr(&header, path, "Cells", &cells)?;
        array_attr(&header, path, "BoxMin", &grid.lo.0)?;
        array_attr(&header, path, "BoxMax", &grid.hi.0)?;
        let g = file
            .create_group("Grid")
            .ctx(path, || "creating group Grid".into())?;
        let cells = grid.cells_state();
        let shape: Vec<usize> = grid.cells.iter().rev().copied().collect();
        let gamma = grid.scheme.gamma;
        let field = |name: &str, data: Vec<f64>, shape: &[usize]| -> Result<(), SnapshotError> {
            let what = || format!("writing dataset Grid/{name}");
            let ds = g
                .new_dataset::<f64>()
                .shape(shape)
                .create(name)
                .ctx(path, what)?;
            ds.as_writer().write_raw(&data).ctx(path, what)
        };
        field("Density", cells.iter().map(|c| c.1.rho).collect(), &shape)?;
        field("Pressure", cells.iter().map(|c| c.1.p).collect(), &shape)?;
        field(
            "InternalEnergy",
            cells
                .iter()
                .map(|c| c.1.p / ((gamma - 1.0) * c.1.rho))
                .collect(),
            &shape,
        )?;
        let mut vshape = shape.clone();
        vshape.push(D);
        field(
            "Velocities",
            cells.iter().flat_map(|c| c.1.v.0).collect(),
            &vshape,
        )
    })
}
