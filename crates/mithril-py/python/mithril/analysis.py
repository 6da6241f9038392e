"""Exact solutions to compare runs with (Mithril's own solvers, `mithril::analysis`)."""

from __future__ import annotations

import numpy as np

from . import _native


def sedov(r, t: float, gamma: float, dimensions: int = 3, energy: float = 1.0, rho0: float = 1.0) -> dict:
    """The Sedov-Taylor point explosion (Sedov 1959) of `energy` in a uniform medium `rho0` at
    time `t`, at radii `r`: a dict with arrays `rho`, `v` (radial velocity), `p` and the float
    `shock_radius`."""
    r = np.ascontiguousarray(np.atleast_1d(r), dtype=np.float64)
    return _native.sedov(r, float(t), gamma=gamma, dimensions=dimensions, energy=energy, rho0=rho0)
