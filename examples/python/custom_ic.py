#!/usr/bin/env python3
"""A custom initial condition made with numpy and run to the end from Python: a travelling
sound wave in a periodic 2D box (rho = 1, c_s = 1, gamma = 5/3, amplitude 1e-3), which after one
period (t = 1) should be back where it started.

    .venv/bin/python examples/python/custom_ic.py [--per-side 48] [--out out/custom_ic]

Prints the wave's velocity amplitude and its shape error after one period, relative to the
initial wave (SPH damps and slightly delays it; both shrink with resolution).
"""

import argparse

import numpy as np

import mithril


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--per-side", type=int, default=48)
    ap.add_argument("--out", default="out/custom_ic")
    args = ap.parse_args()

    n, amplitude, gamma = args.per_side, 1e-3, 5.0 / 3.0
    k = 2 * np.pi
    x = (np.arange(n) + 0.5) / n
    pos = np.array([(a, b) for a in x for b in x])
    # A travelling wave: density 1 + A sin(kx) by displacing the lattice by (A/k) cos(kx), and
    # the velocity A c_s sin(kx) that moves it in +x.
    pos[:, 0] += amplitude / k * np.cos(k * pos[:, 0])
    vel = np.zeros_like(pos)
    vel[:, 0] = amplitude * np.sin(k * pos[:, 0])
    pressure = 1.0 / gamma  # c_s^2 = gamma P / rho = 1
    particles = dict(
        pos=pos,
        vel=vel,
        mass=np.full(n * n, 1.0 / n**2),
        u=np.full(n * n, pressure / ((gamma - 1) * 1.0)),
    )
    params = {
        "simulation": {"dimensions": 2, "t_end": 1.0},
        "output": {"dir": args.out, "snapshot_dt": 0.5, "overwrite": True},
        "boundary": {"box_min": [0, 0], "box_max": [1, 1], "x": "periodic", "y": "periodic"},
        "eos": {"gamma": gamma},
        "hydro": {"kernel": "wendland_c4", "eta": 1.3},
        "viscosity": {"switch": "cullen_dehnen", "alpha_min": 0.0, "alpha_max": 1.0},
    }
    sim = mithril.Simulation(params, particles)
    start = sim.particles
    summary = sim.run()
    end = sim.particles

    def wave(p):
        order = np.argsort(p["id"])
        return p["pos"][order, 0], p["vel"][order, 0]

    x0, v0 = wave(start)
    _, v1 = wave(end)
    measured = np.sqrt(2 * np.mean(v1**2))
    error = np.mean(np.abs(v1 - v0)) / np.mean(np.abs(v0))
    print(f"custom_ic: {n * n} particles, {summary['steps']} steps to t = {summary['time']}")
    print(f"custom_ic: velocity amplitude {measured:.4e} (initial {amplitude:.1e}), "
          f"shape error after one period {error:.3f}")
    print(f"custom_ic: energy error {abs(summary['energy_final'] / summary['energy_initial'] - 1):.2e}")


if __name__ == "__main__":
    main()
