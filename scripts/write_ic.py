#!/usr/bin/env python3
"""Writes an initial-conditions file for `ics.kind = "file"` from numpy arrays: here a uniform
gas sphere (rho = 1, radius 1, u = 0.05, at rest) of N particles placed at random, in code units.

    .venv/bin/python scripts/write_ic.py sphere.hdf5 --particles 20000

then run it with a parameter file whose `[ics]` says

    [ics]
    kind = "file"
    path = "sphere.hdf5"

The layout is the GADGET HDF5 one (docs/initial_conditions.md): a `Header` with the particle
counts, the time and the dimension, and a `PartType0` group (gas; `PartType1` for collisionless
bodies) with one dataset per field. Only `Coordinates`, `Velocities`, `Masses` (or a MassTable
entry), `ParticleIDs` and, for gas, `InternalEnergy` are required; `SmoothingLength` is optional
(the support radius, GADGET's convention; it only starts the density solve).
"""

import argparse

import h5py
import numpy as np


def write_ic(path, pos, vel, mass, u=None, time=0.0, dimension=3, bodies=False):
    """Writes `pos` (N x D), `vel` (N x D), `mass` (N) and, for gas, `u` (N) to `path`."""
    n = len(mass)
    pos3 = np.zeros((n, 3))
    vel3 = np.zeros((n, 3))
    pos3[:, :dimension] = pos
    vel3[:, :dimension] = vel
    ptype = 1 if bodies else 0
    counts = np.zeros(6, dtype=np.uint64)
    counts[ptype] = n
    with h5py.File(path, "w") as f:
        h = f.create_group("Header")
        h.attrs["NumPart_ThisFile"] = counts
        h.attrs["NumPart_Total"] = counts.astype(np.uint32)
        h.attrs["NumPart_Total_HighWord"] = np.zeros(6, dtype=np.uint32)
        h.attrs["MassTable"] = np.zeros(6)
        h.attrs["Time"] = float(time)
        h.attrs["NumFilesPerSnapshot"] = 1
        h.attrs["Dimension"] = dimension
        g = f.create_group(f"PartType{ptype}")
        g["Coordinates"] = pos3
        g["Velocities"] = vel3
        g["Masses"] = np.asarray(mass, dtype=np.float64)
        g["ParticleIDs"] = np.arange(1, n + 1, dtype=np.uint64)
        if not bodies:
            g["InternalEnergy"] = np.asarray(u, dtype=np.float64)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path")
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    n = args.particles
    # Uniform in the unit ball: radius from r^3 uniform, direction uniform on the sphere.
    r = rng.random(n) ** (1.0 / 3.0)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    pos = r[:, None] * direction
    total_mass = 4.0 / 3.0 * np.pi
    write_ic(args.path, pos, np.zeros((n, 3)), np.full(n, total_mass / n), np.full(n, 0.05))
    print(f"write_ic: {n} gas particles in {args.path}")


if __name__ == "__main__":
    main()
