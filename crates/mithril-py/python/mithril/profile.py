"""Radial profiles of particle fields."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Sequence

import numpy as np


@dataclass
class Profile:
    """`r`: bin centres; `mean`: the mass-weighted mean of the field in each spherical (2D:
    circular) shell; `count`: particles per shell; `edges`: the bin edges. Empty shells have
    `mean` NaN."""

    r: np.ndarray
    mean: np.ndarray
    count: np.ndarray
    edges: np.ndarray


def profile(
    source,
    field: str = "rho",
    center: Sequence[float] | None = None,
    bins: int = 50,
    r_max: float | None = None,
    log: bool = False,
) -> Profile:
    """The radial profile of gas `field` (a `ParticleData` short name: rho, u, pressure, h, ...;
    or `speed`, `vr` the radial velocity) about `center` (default: the box centre, else the
    centre of mass) in `bins` shells out to `r_max` (default: the farthest particle), evenly
    spaced in r or, with `log`, in log r. `source` is a snapshot path, a `Snapshot`, a
    `Simulation` or a dict of arrays (pos, mass and the field)."""
    from . import Simulation
    from .snapshot import Snapshot, load

    if isinstance(source, (str, os.PathLike)):
        source = load(source)
    if isinstance(source, Snapshot):
        gas = source.gas
        p = {"pos": gas.pos, "mass": gas.mass, "vel": gas.vel}
        if field not in ("speed", "vr"):
            p[field] = getattr(gas, field)
        lo, hi = source.box_min, source.box_max
        default_center = (lo + hi) / 2 if np.all(hi > lo) else None
    elif isinstance(source, Simulation):
        p = source.particles
        default_center = None
    else:
        p = source
        default_center = None
    pos = np.asarray(p["pos"], dtype=float)
    mass = np.asarray(p["mass"], dtype=float)
    if center is None:
        center = default_center if default_center is not None else (
            (mass[:, None] * pos).sum(0) / mass.sum()
        )
    dx = pos - np.asarray(center, dtype=float)[: pos.shape[1]]
    r = np.linalg.norm(dx, axis=1)
    if field == "speed":
        values = np.linalg.norm(np.asarray(p["vel"]), axis=1)
    elif field == "vr":
        values = np.einsum("ij,ij->i", np.asarray(p["vel"]), dx) / np.maximum(r, 1e-300)
    else:
        values = np.asarray(p[field], dtype=float)
    r_max = float(r.max()) if r_max is None else float(r_max)
    if log:
        r_min = max(r[r > 0].min(), r_max * 1e-4)
        edges = np.geomspace(r_min, r_max, bins + 1)
        centres = np.sqrt(edges[1:] * edges[:-1])
    else:
        edges = np.linspace(0.0, r_max, bins + 1)
        centres = 0.5 * (edges[1:] + edges[:-1])
    which = np.digitize(r, edges) - 1
    inside = (which >= 0) & (which < bins)
    w = np.bincount(which[inside], weights=mass[inside], minlength=bins)
    wv = np.bincount(which[inside], weights=(mass * values)[inside], minlength=bins)
    count = np.bincount(which[inside], minlength=bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(w > 0, wv / w, np.nan)
    return Profile(r=centres, mean=mean, count=count, edges=edges)
