#!/usr/bin/env python3
"""A column-density movie of the Evrard collapse (examples/evrard.toml): every snapshot
projected along z with the run's own kernel, one frame each, written as PNG frames and an
animated GIF.

    .venv/bin/python examples/python/evrard_movie.py [--particles 24000] [--out out/evrard_py]
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

import mithril

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--particles", type=int, default=24000)
    ap.add_argument("--t-end", type=float, default=0.8)
    ap.add_argument("--pixels", type=int, default=300)
    ap.add_argument("--out", default="out/evrard_py")
    args = ap.parse_args()

    out = Path(args.out)
    sim = mithril.Simulation(
        ROOT / "examples" / "evrard.toml",
        set=[
            f'output.dir="{out}"',
            "output.overwrite=true",
            f"ics.particles={args.particles}",
            f"simulation.t_end={args.t_end}",
        ],
    )
    snapshots = sim.run()["snapshots"]
    extent = (-1.2, 1.2, -1.2, 1.2)
    images = [mithril.render.projection(s, "density", axis="z", extent=extent, pixels=args.pixels) for s in snapshots]
    positive = np.concatenate([im.data[im.data > 0] for im in images])
    hi = np.log10(positive.max())
    lo = max(np.log10(np.percentile(positive, 1)), hi - 3.5)

    fig, ax = plt.subplots(figsize=(5, 5))
    shown = ax.imshow(np.log10(np.maximum(images[0].data, 10**lo)), origin="lower", extent=extent, vmin=lo, vmax=hi, cmap="viridis")
    fig.colorbar(shown, ax=ax, label="log10 column density")
    ax.set_xlabel("x")
    ax.set_ylabel("y")

    def frame(k):
        shown.set_data(np.log10(np.maximum(images[k].data, 10**lo)))
        ax.set_title(f"Evrard collapse, t = {images[k].time:.2f}")
        return (shown,)

    for k in range(len(images)):
        frame(k)
        fig.savefig(out / f"frame_{k:04d}.png", dpi=100)
    FuncAnimation(fig, frame, frames=len(images)).save(out / "evrard.gif", writer=PillowWriter(fps=4))
    print(f"evrard_movie: {len(images)} frames in {out}, movie {out / 'evrard.gif'}")


if __name__ == "__main__":
    main()
