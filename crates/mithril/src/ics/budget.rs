//! The particle count an `[ics]` implies, estimated before anything is allocated, and checked
//! against the memory the machine has: too many particles (or a count that overflows) is an
//! error that states N and the bytes needed, instead of an allocation abort.

use crate::boundary;
use crate::config::{Invalid, check};

/// Bytes one particle costs in a run: the store's fields, the integrator's half-step state, the
/// loops' per-particle sums and the tree. Measured: the 3D Sedov blast at 64^3 peaks at 670
/// bytes of resident memory per particle, the binary and HDF5 included.
pub const BYTES_PER_PARTICLE: f64 = 700.0;

/// N particles along the box's x side at spacing L_x / n fill the box with about
/// n^D L_y L_z / L_x^2 particles (in D dimensions).
pub fn filled_box(n: usize, dim: usize, boundary: &boundary::Params) -> f64 {
    let (Some(lo), Some(hi)) = (&boundary.box_min, &boundary.box_max) else {
        return (n as f64).powi(dim as i32);
    };
    let lx = hi[0] - lo[0];
    (0..dim.min(lo.len()).min(hi.len()))
        .map(|k| n as f64 * (hi[k] - lo[k]) / lx)
        .product()
}

/// The memory this machine has available (`MemAvailable` of /proc/meminfo), if known.
fn available_bytes() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

fn human(bytes: f64) -> String {
    const UNITS: [&str; 7] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = bytes;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.1} {}", UNITS[u])
}

/// An error at `key` unless `n` particles could be held by any machine (part of the
/// parameter check, the same everywhere).
pub fn check_count(n: f64, key: &str) -> Result<(), Invalid> {
    let bytes = n * BYTES_PER_PARTICLE;
    check(n.is_finite() && n < u32::MAX as f64 * 1024.0, key, || {
        format!(
            "implies {n:.3e} particles ({} at about {BYTES_PER_PARTICLE} bytes each): more \
             than any machine can hold",
            human(bytes)
        )
    })
}

/// An error at `key` unless `n` particles fit in the memory this machine has available
/// (checked when a run starts, not by `mithril check`: a run is often prepared elsewhere).
pub fn check_particles(n: f64, key: &str) -> Result<(), Invalid> {
    check_count(n, key)?;
    let bytes = n * BYTES_PER_PARTICLE;
    if let Some(avail) = available_bytes() {
        check(bytes <= avail, key, || {
            format!(
                "implies {n:.3e} particles, which need about {} ({BYTES_PER_PARTICLE} bytes \
                 each); this machine has {} available",
                human(bytes),
                human(avail)
            )
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_counts_are_refused_with_n_and_bytes() {
        check_particles(1e6, "ics.resolution").unwrap();
        let e = check_particles(1e15, "ics.resolution").unwrap_err();
        assert_eq!(e.key, "ics.resolution");
        assert!(e.message.contains("1.000e15 particles"), "{}", e.message);
        assert!(e.message.contains("PiB"), "{}", e.message);
        let e = check_particles(f64::INFINITY, "ics.particles").unwrap_err();
        assert!(e.message.contains("more than any machine"), "{}", e.message);
        // 1e12 particles (640 TiB) could exist somewhere, but not here: the parameter check
        // passes, the start of the run does not.
        check_count(1e12, "ics.particles").unwrap();
        let e = check_particles(1e12, "ics.particles").unwrap_err();
        assert!(e.message.contains("this machine has"), "{}", e.message);
    }

    #[test]
    fn a_filled_box_counts_its_lattice() {
        let b = boundary::Params {
            box_min: Some(vec![0.0, 0.0, 0.0]),
            box_max: Some(vec![2.0, 1.0, 1.0]),
            ..boundary::Params::default()
        };
        assert_eq!(filled_box(64, 3, &b), 64.0 * 32.0 * 32.0);
        assert_eq!(filled_box(10, 1, &b), 10.0);
    }
}
