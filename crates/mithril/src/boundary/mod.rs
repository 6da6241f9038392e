//! Simulation box and boundary conditions per axis: open, periodic, mirror.

use serde::{Deserialize, Serialize};

use crate::config::{Invalid, Section, check};
use crate::math::Vector;

/// `[boundary]`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Lower box corner, one entry per dimension. Needed unless every axis is open.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub box_min: Option<Vec<f64>>,
    /// Upper box corner, one entry per dimension.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub box_max: Option<Vec<f64>>,
    pub x: BoundaryKind,
    pub y: BoundaryKind,
    pub z: BoundaryKind,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryKind {
    /// No wall: particles may leave the box.
    #[default]
    Open,
    /// Wrap-around with minimum-image separations.
    Periodic,
    /// Reflecting wall at the box face.
    Mirror,
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl Params {
    pub fn kinds(&self) -> [BoundaryKind; 3] {
        [self.x, self.y, self.z]
    }

    /// The runtime box for `D` dimensions (after validation).
    pub fn build<const D: usize>(&self) -> Boundary<D> {
        let kinds = self.kinds();
        let mut b = Boundary {
            lo: Vector::splat(f64::NEG_INFINITY),
            hi: Vector::splat(f64::INFINITY),
            kind: [BoundaryKind::Open; D],
        };
        b.kind.copy_from_slice(&kinds[..D]);
        if let (Some(lo), Some(hi)) = (&self.box_min, &self.box_max) {
            b.lo = Vector::from_slice(lo);
            b.hi = Vector::from_slice(hi);
        }
        b
    }
}

impl Section for Params {
    const NAME: &'static str = "boundary";

    fn validate(&self, dim: usize) -> Result<(), Invalid> {
        for (key, corner) in [
            ("boundary.box_min", &self.box_min),
            ("boundary.box_max", &self.box_max),
        ] {
            if let Some(c) = corner {
                check(c.len() == dim, key, || {
                    format!(
                        "has {} entries but simulation.dimensions = {dim}; give one per dimension",
                        c.len()
                    )
                })?;
                check(c.iter().all(|v| v.is_finite()), key, || {
                    "entries must be finite".into()
                })?;
            }
        }
        match (&self.box_min, &self.box_max) {
            (Some(lo), Some(hi)) => {
                for k in 0..dim {
                    check(hi[k] > lo[k], "boundary.box_max", || {
                        format!(
                            "box_max[{k}] = {} must be greater than box_min[{k}] = {}",
                            hi[k], lo[k]
                        )
                    })?;
                }
            }
            (Some(_), None) => {
                return Err(Invalid::new(
                    "boundary.box_max",
                    "required when box_min is given",
                ));
            }
            (None, Some(_)) => {
                return Err(Invalid::new(
                    "boundary.box_min",
                    "required when box_max is given",
                ));
            }
            (None, None) => {
                for (k, kind) in self.kinds().iter().take(dim).enumerate() {
                    if *kind != BoundaryKind::Open {
                        return Err(Invalid::new(
                            "boundary.box_min",
                            format!(
                                "required: boundary.{} is {:?}, which needs a box",
                                AXES[k], kind
                            )
                            .to_lowercase(),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// The simulation box as the engine uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boundary<const D: usize> {
    pub lo: Vector<D>,
    pub hi: Vector<D>,
    pub kind: [BoundaryKind; D],
}

impl<const D: usize> Boundary<D> {
    pub fn open() -> Self {
        Self {
            lo: Vector::splat(f64::NEG_INFINITY),
            hi: Vector::splat(f64::INFINITY),
            kind: [BoundaryKind::Open; D],
        }
    }

    pub fn size(&self) -> Vector<D> {
        self.hi - self.lo
    }

    pub fn is_periodic(&self, k: usize) -> bool {
        self.kind[k] == BoundaryKind::Periodic
    }

    /// The periodic lengths (`Periods`).
    pub fn periods(&self) -> Periods<D> {
        Periods::of(self)
    }

    pub fn any_periodic(&self) -> bool {
        self.kind.contains(&BoundaryKind::Periodic)
    }

    pub fn has_box(&self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// Minimum-image separation r_i - r_j along periodic axes.
    #[inline(always)]
    pub fn separation(&self, ri: &Vector<D>, rj: &Vector<D>) -> Vector<D> {
        let mut d = *ri - *rj;
        for k in 0..D {
            if self.kind[k] == BoundaryKind::Periodic {
                let l = self.hi[k] - self.lo[k];
                if d[k] > 0.5 * l {
                    d[k] -= l;
                } else if d[k] < -0.5 * l {
                    d[k] += l;
                }
            }
        }
        d
    }

    /// As `apply`, for a particle carrying an acceleration (and optionally one more vector, as
    /// a predictor's saved a_n): both are flipped on every axis where a wall reversed the
    /// velocity, so the rest of the step continues in the reflected frame.
    #[inline]
    pub fn apply_reflecting(
        &self,
        pos: &mut Vector<D>,
        vel: &mut Vector<D>,
        acc: &mut Vector<D>,
        mut extra: Option<&mut Vector<D>>,
    ) {
        let before = *vel;
        self.apply(pos, vel);
        for k in 0..D {
            if vel[k] != before[k] {
                acc[k] = -acc[k];
                if let Some(e) = extra.as_deref_mut() {
                    e[k] = -e[k];
                }
            }
        }
    }

    /// Puts a particle that left the box back: wrapped on periodic axes, reflected (position and
    /// velocity) at mirror walls. Open axes are untouched.
    #[inline]
    pub fn apply(&self, pos: &mut Vector<D>, vel: &mut Vector<D>) {
        for k in 0..D {
            match self.kind[k] {
                BoundaryKind::Open => {}
                BoundaryKind::Periodic => {
                    let l = self.hi[k] - self.lo[k];
                    if pos[k] < self.lo[k] || pos[k] >= self.hi[k] {
                        pos[k] = self.lo[k] + (pos[k] - self.lo[k]).rem_euclid(l);
                        // rem_euclid can round up to exactly l.
                        if pos[k] >= self.hi[k] {
                            pos[k] = self.lo[k];
                        }
                    }
                }
                BoundaryKind::Mirror => {
                    if pos[k] < self.lo[k] {
                        pos[k] = 2.0 * self.lo[k] - pos[k];
                        vel[k] = -vel[k];
                    } else if pos[k] > self.hi[k] {
                        pos[k] = 2.0 * self.hi[k] - pos[k];
                        vel[k] = -vel[k];
                    }
                }
            }
        }
    }
}

/// The box length of each periodic axis, infinite on the others, read once per walk or gather
/// so that the distance tests and image shifts of its particles need no test of the boundary
/// kinds.
#[derive(Clone, Copy, Debug)]
pub struct Periods<const D: usize>([f64; D]);

impl<const D: usize> Periods<D> {
    pub fn of(b: &Boundary<D>) -> Self {
        Self(std::array::from_fn(|k| {
            if b.is_periodic(k) {
                b.hi[k] - b.lo[k]
            } else {
                f64::INFINITY
            }
        }))
    }

    /// Squared distance between two boxes: the gap on each axis, or on a periodic axis the
    /// smallest gap of the box's three nearest images (an infinite period leaves the direct
    /// gap). Positions are finite, so plain comparisons stand in for `f64::max`/`min`.
    #[inline(always)]
    pub fn box_box_distance2(
        &self,
        alo: &Vector<D>,
        ahi: &Vector<D>,
        blo: &Vector<D>,
        bhi: &Vector<D>,
    ) -> f64 {
        let max = |a: f64, b: f64| if a > b { a } else { b };
        let min = |a: f64, b: f64| if a < b { a } else { b };
        let mut d2 = 0.0;
        for k in 0..D {
            let l = self.0[k];
            let g = max(max(blo[k] - ahi[k], alo[k] - bhi[k]), 0.0);
            let g1 = max(alo[k] - bhi[k] + l, 0.0);
            let g2 = max(blo[k] - ahi[k] + l, 0.0);
            let g = min(min(g, g1), g2);
            d2 += g * g;
        }
        d2
    }

    /// `centre - separation(centre, x)`, the image of x nearest `centre` on the periodic axes
    /// (`Boundary::separation`, by the same operations; on the other axes the period is
    /// infinite and no shift is selected), without a branch.
    #[inline(always)]
    pub fn nearest_image(&self, x: &Vector<D>, centre: &Vector<D>) -> Vector<D> {
        Vector::from_fn(|k| {
            let l = self.0[k];
            let d = centre[k] - x[k];
            let down = if d > 0.5 * l { l } else { 0.0 };
            let up = if d < -0.5 * l { l } else { 0.0 };
            centre[k] - ((d - down) + up)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn periodic_unit() -> Boundary<2> {
        Boundary {
            lo: Vector([0.0, 0.0]),
            hi: Vector([1.0, 2.0]),
            kind: [BoundaryKind::Periodic, BoundaryKind::Mirror],
        }
    }

    #[test]
    fn minimum_image_on_periodic_axis_only() {
        let b = periodic_unit();
        let d = b.separation(&Vector([0.95, 1.9]), &Vector([0.05, 0.1]));
        assert!((d[0] + 0.1).abs() < 1e-15);
        assert!((d[1] - 1.8).abs() < 1e-15);
    }

    #[test]
    fn wrap_and_reflect() {
        let b = periodic_unit();
        let mut p = Vector([1.25, -0.1]);
        let mut v = Vector([1.0, -3.0]);
        b.apply(&mut p, &mut v);
        assert!((p[0] - 0.25).abs() < 1e-15 && (p[1] - 0.1).abs() < 1e-15);
        assert_eq!(v, Vector([1.0, 3.0]));
    }

    /// `Periods` gives the distances and images of `Boundary` bit for bit, on periodic and
    /// open axes, for points inside and far outside the box.
    #[test]
    fn periods_match_the_boundary() {
        use crate::math::Random;
        let b = Boundary::<3> {
            lo: Vector([0.0, -1.0, 0.0]),
            hi: Vector([1.0, 2.0, 0.5]),
            kind: [
                BoundaryKind::Periodic,
                BoundaryKind::Open,
                BoundaryKind::Periodic,
            ],
        };
        let p = b.periods();
        let (mut rng, mut rng2) = (Random::new(5), Random::new(6));
        let mut point = || Vector::from_fn(|_| rng.uniform_in(-1.5, 2.5));
        for _ in 0..1000 {
            let (x, c) = (point(), point());
            let want = c - b.separation(&c, &x);
            let got = p.nearest_image(&x, &c);
            for k in 0..3 {
                assert_eq!(got[k].to_bits(), want[k].to_bits(), "{x:?} near {c:?}");
            }
            // Box distances against the smallest gap over the images, for points in the box.
            let mut inside = || Vector::from_fn(|k| rng2.uniform_in(b.lo[k], b.hi[k]));
            let (u, v, y) = (inside(), inside(), inside());
            let (lo, hi) = (u.min(&v), u.max(&v));
            let mut want = 0.0;
            for k in 0..3 {
                let l = b.hi[k] - b.lo[k];
                let shifts: &[f64] = if b.is_periodic(k) {
                    &[-l, 0.0, l]
                } else {
                    &[0.0]
                };
                let gap = shifts
                    .iter()
                    .map(|s| (lo[k] - (y[k] + s)).max(y[k] + s - hi[k]).max(0.0))
                    .fold(f64::INFINITY, f64::min);
                want += gap * gap;
            }
            let got = p.box_box_distance2(&y, &y, &lo, &hi);
            assert!((got - want).abs() <= 1e-15, "{got} vs {want}");
        }
    }
}
