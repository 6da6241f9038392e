#!/usr/bin/env python3
"""The 3D Sedov blast (examples/sedov_3d.toml) run from Python, and its radial density profile
against the exact solution, drawn to a PNG.

    .venv/bin/python examples/python/sedov_profile.py [--resolution 32] [--out out/sedov_py]

Prints the measured shock radius (the density peak) against the exact R(t) = 1.15 (E t^2 /
rho)^(1/5) and writes OUT/sedov_profile.png.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import mithril

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", type=int, default=32)
    ap.add_argument("--out", default="out/sedov_py")
    args = ap.parse_args()

    sim = mithril.Simulation(
        ROOT / "examples" / "sedov_3d.toml",
        set=[f'output.dir="{args.out}"', "output.overwrite=true", f"ics.resolution={args.resolution}"],
    )
    summary = sim.run()
    snap = mithril.load(summary["snapshots"][-1])
    params = snap.parameters
    prof = mithril.profile(snap, "rho", center=[0.0, 0.0, 0.0], bins=40, r_max=0.5)
    exact = mithril.analysis.sedov(
        prof.r, snap.time, gamma=params["eos"]["gamma"], energy=params["ics"]["energy"], rho0=params["ics"]["density"]
    )
    peak = prof.r[np.nanargmax(prof.mean)]
    r_s = exact["shock_radius"]
    print(f"sedov_profile: t = {snap.time}, {len(snap.gas)} particles")
    print(f"sedov_profile: density peak at r = {peak:.4f}, exact shock radius {r_s:.4f} "
          f"({100 * (peak / r_s - 1):+.1f}%, bin width {prof.edges[1]:.4f})")

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(prof.r, prof.mean, "o", ms=3, label="Mithril (mass-weighted shell mean)")
    fine = np.linspace(0, 0.5, 400)
    ax.plot(fine, mithril.analysis.sedov(fine, snap.time, gamma=params["eos"]["gamma"])["rho"], "k-", label="Sedov (exact)")
    ax.set_xlabel("r")
    ax.set_ylabel("density")
    ax.set_title(f"3D Sedov, t = {snap.time}")
    ax.legend()
    out = Path(args.out) / "sedov_profile.png"
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(f"sedov_profile: wrote {out}")


if __name__ == "__main__":
    main()
