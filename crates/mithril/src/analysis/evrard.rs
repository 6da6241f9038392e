//! The Evrard (1988) collapse: the 1D reference solution at t = 0.8 that the 3D runs are
//! compared with (`data/README.md` gives its source).

use crate::analysis::profiles::{ReferenceTable, TableError};

/// The reference table's text, compiled in so that no run reads a file outside the repository.
const REFERENCE_T08: &str = include_str!("../../data/evrard-solution-t0.8.dat");

/// The time of the reference solution.
pub const REFERENCE_TIME: f64 = 0.8;

/// The reference at t = 0.8: columns r, rho, u, v_r (G = M = R = 1, gamma = 5/3, u0 = 0.05).
pub fn reference() -> Result<ReferenceTable, TableError> {
    let table = ReferenceTable::parse(REFERENCE_T08, "data/evrard-solution-t0.8.dat")?;
    if table.columns.len() != 4 {
        return Err(TableError::Shape {
            origin: "data/evrard-solution-t0.8.dat".into(),
            message: format!(
                "expected 4 columns (r, rho, u, v_r), got {}",
                table.columns.len()
            ),
        });
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table parses, with the collapse's shape: density falling outwards over the inner
    /// region, infall (v_r < 0) in the envelope, radii spanning the unit sphere.
    #[test]
    fn reference_table_has_the_collapse_shape() {
        let t = reference().unwrap();
        let (r, rho, v) = (&t.columns[0], &t.columns[1], &t.columns[3]);
        assert!(r.len() > 900, "{} rows", r.len());
        assert!(r[0] < 1e-2 && *r.last().unwrap() > 0.9);
        assert!(rho[0] > 10.0 * rho[r.len() / 2]);
        let outer = r.iter().position(|&x| x > 0.5).unwrap();
        assert!(v[outer] < 0.0);
    }
}
