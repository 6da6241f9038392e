"""Mithril from Python: parameters, initial conditions, runs, snapshots and SPH images.

    import mithril
    sim = mithril.Simulation("examples/sod_1d.toml", set=['output.dir="sod"'])
    sim.run()
    snap = mithril.load("sod/snapshot_0004.hdf5")

The runs, the initial-condition writer and the images are Mithril's own Rust code (the
extension module `mithril._native`), called the way `mithril run` and `mithril plot` call it,
so a run from Python equals the same run from the command line bit for bit and a bad parameter
raises `ParameterError` with the command line's message. Snapshots are read with h5py.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import _native
from ._native import FIELDS, MithrilError, ParameterError
from ._toml import dumps as _toml_dumps
from .profile import profile
from .snapshot import ParticleData, Snapshot, load, to_yt
from . import analysis, render

__all__ = [
    "FIELDS",
    "MithrilError",
    "ParameterError",
    "ParticleData",
    "Simulation",
    "Snapshot",
    "analysis",
    "check",
    "load",
    "profile",
    "render",
    "to_yt",
    "write_ic",
]


def _parameter_text(params: str | os.PathLike | Mapping[str, Any]) -> tuple[str, str]:
    """TOML text and its origin (the name errors give) for a path, TOML text or a dict."""
    if isinstance(params, Mapping):
        return _toml_dumps(params), "parameters (dict)"
    if isinstance(params, os.PathLike) or (
        isinstance(params, str) and "\n" not in params and params.endswith(".toml")
    ):
        path = Path(params)
        try:
            return path.read_text(), str(path)
        except OSError as e:
            raise ParameterError(f"{path}: cannot read parameter file: {e}") from None
    if isinstance(params, str):
        return params, "parameters (text)"
    raise TypeError(f"params: expected a path, TOML text or a dict, got {type(params).__name__}")


def check(params: str | os.PathLike | Mapping[str, Any], set: Sequence[str] = ()) -> dict:
    """The resolved parameters (every default filled in) as a dict, after the same checks as
    `mithril check`; raises `ParameterError` with its message."""
    text, origin = _parameter_text(params)
    return tomllib.loads(_native.check_parameters(text, origin, list(set)))


def write_ic(
    path: str | os.PathLike,
    pos: np.ndarray,
    vel: np.ndarray,
    mass: np.ndarray | float,
    u: np.ndarray | float | None = None,
    box: Sequence[Sequence[float]] | None = None,
    dimensions: int | None = None,
    *,
    h: np.ndarray | None = None,
    ids: np.ndarray | None = None,
    time: float = 0.0,
    periodic: bool | Sequence[bool] = False,
    bodies: bool = False,
) -> Path:
    """Writes an initial-conditions file for `[ics] kind = "file"` and returns its path.

    pos, vel: (N, D) arrays (or (N, 3) with `dimensions` = D, the extra columns dropped);
    mass, u: (N,) arrays or one value for all; u is the specific internal energy (gas);
    box: ((x_min, ...), (x_max, ...)) or None; periodic: one flag or one per axis;
    h: optional first guess of the smoothing lengths; ids: default 1..N; bodies: write
    collisionless bodies (PartType1) instead of gas.

    Every particle is checked by the checks the run applies when it loads the file (finite
    positions and velocities, positive masses, non-negative u, unique ids, inside the box), so a
    bad array fails here, naming the particle and the field. The file is written atomically.
    """
    pos = np.asarray(pos, dtype=np.float64)
    if pos.ndim != 2:
        raise ValueError(f"pos: expected an (N, D) array, got shape {pos.shape}")
    d = dimensions if dimensions is not None else pos.shape[1]
    if d not in (1, 2, 3) or pos.shape[1] < d:
        raise ValueError(f"dimensions: {d} does not fit pos of shape {pos.shape}")
    n = pos.shape[0]

    def column(a, name, default=None):
        if a is None:
            return default
        a = np.asarray(a, dtype=np.float64)
        return np.full(n, float(a)) if a.ndim == 0 else np.ascontiguousarray(a)

    vel = np.asarray(vel, dtype=np.float64)
    if vel.ndim != 2 or vel.shape[1] < d:
        raise ValueError(f"vel: expected an (N, {d}) array, got shape {vel.shape}")
    box_min = box_max = None
    if box is not None:
        lo, hi = box
        box_min, box_max = [float(x) for x in lo][:d], [float(x) for x in hi][:d]
    flags = [bool(periodic)] * d if isinstance(periodic, (bool, np.bool_)) else list(periodic)
    _native.write_ic(
        os.fspath(path),
        np.ascontiguousarray(pos[:, :d]),
        np.ascontiguousarray(vel[:, :d]),
        column(mass, "mass"),
        column(u, "u"),
        h=column(h, "h"),
        ids=None if ids is None else np.ascontiguousarray(ids, dtype=np.uint64),
        time=float(time),
        box_min=box_min,
        box_max=box_max,
        periodic=flags,
        bodies=bodies,
    )
    return Path(path)


class Simulation:
    """A Mithril run.

    params: a parameter file's path, TOML text or a dict of sections (as the file's tables);
    particles: optional initial particles, a dict with `pos` and `vel` ((N, D) arrays),
    `mass`, `u` and optionally `h`, `id` (as `write_ic` takes them), which replace `[ics]`: they
    are written to `<output.dir>/initial_conditions.hdf5` (checked) and the run reads that file,
    so it can be restarted and rerun from the command line;
    set: `--set`-style overrides, e.g. `['simulation.t_end=0.1', 'output.dir="run"']`.

    Building a Simulation makes the initial conditions, prepares the output folder and
    evaluates the first forces, as `mithril run` does before its first step. `run()` then runs
    to `simulation.t_end` writing snapshots, logs and checkpoints (the GIL is released; Ctrl-C
    writes a checkpoint and raises KeyboardInterrupt); `step()` takes one step without output.
    """

    def __init__(
        self,
        params: str | os.PathLike | Mapping[str, Any],
        particles: Mapping[str, Any] | None = None,
        *,
        set: Sequence[str] = (),
    ):
        text, origin = _parameter_text(params)
        overrides = list(set)
        if particles is not None:
            resolved = tomllib.loads(_native.check_parameters(text, origin, overrides))
            out = Path(resolved["output"]["dir"])
            out.mkdir(parents=True, exist_ok=True)
            ic = out / "initial_conditions.hdf5"
            b = resolved.get("boundary", {})
            d = resolved["simulation"]["dimensions"]
            box = (b["box_min"], b["box_max"]) if "box_min" in b and "box_max" in b else None
            periodic = [b.get(axis) == "periodic" for axis in "xyz"[:d]]
            write_ic(
                ic,
                particles["pos"],
                particles["vel"],
                particles["mass"],
                particles.get("u"),
                box,
                d,
                h=particles.get("h"),
                ids=particles.get("id"),
                periodic=periodic,
                bodies=resolved["hydro"]["scheme"] == "none",
            )
            resolved["ics"] = {"kind": "file", "path": str(ic)}
            text, origin, overrides = _toml_dumps(resolved), origin, []
        self._sim = _native.Simulation(text, origin, overrides)

    def run(self, t_end: float | None = None, quiet: bool = True) -> dict:
        """Runs to `simulation.t_end`, or to `t_end` (which moves it; a later call continues
        from where the last one stopped). Returns a summary: steps, time, snapshots written,
        the initial and final total energies, and `stopped_at` (a checkpoint, if stopped)."""
        return self._sim.run(t_end, quiet)

    def step(self) -> float:
        """One global timestep without output; returns dt."""
        return self._sim.step()

    @property
    def time(self) -> float:
        return self._sim.time

    @property
    def steps(self) -> int:
        return self._sim.steps

    @property
    def dimensions(self) -> int:
        return self._sim.dimensions

    @property
    def output_dir(self) -> Path:
        return Path(self._sim.output_dir)

    @property
    def parameters(self) -> dict:
        """The resolved parameters, as a dict."""
        return tomllib.loads(self._sim.parameters)

    @property
    def particles(self) -> dict[str, np.ndarray]:
        """The particles now: a dict of numpy arrays that are *copies* (the run goes on
        without them; changing them changes nothing). Keys: id, pos, vel, acc (N, D), mass, h,
        rho, u, pressure, sound_speed, du_dt. The order is the run's own (space-filling curve):
        sort by `id` to compare two states."""
        return self._sim.particles

    def conserved(self) -> dict:
        """Mass, momentum, angular momentum and the energies now."""
        return self._sim.conserved()

    def write_snapshot(self, path: str | os.PathLike) -> Path:
        """Writes the current state as a snapshot (atomically); returns its path."""
        self._sim.write_snapshot(os.fspath(path))
        return Path(path)
