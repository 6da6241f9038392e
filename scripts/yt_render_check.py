#!/usr/bin/env python3
"""Renders a snapshot of a uniform periodic box with yt, as a user would, and prints how flat
the pictures are, as one JSON line:

    {"projection_rms": ..., "projection_mean": ..., "slice_empty": ..., "slice_rms": ...,
     "density_units": "...", "mean_density_cgs": ..., "length_units_cm": ...,
     "box_width_cm": [...], "time_s": ..., "frontend": "..."}

- projection_rms / projection_mean: rms and mean of (column density / (rho L) - 1) over a
  64 x 64 projection along z of the whole box (yt's SPH projection with its default kernel);
- slice_empty: the number of pixels of a 64 x 64 slice at mid-plane with no density;
- slice_rms: rms of (slice density / rho - 1) over the others.

`yt.load(path)` is called with no extra arguments: the snapshot alone must tell yt its
box, its smoothing-length convention and its units. Used by crates/mithril/tests/yt_render.rs,
which holds the thresholds.

usage: yt_render_check.py SNAPSHOT --density RHO [--hint GadgetHDF5]
"""

import argparse
import json
import sys

import numpy as np
import yt


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("snapshot")
    ap.add_argument("--density", type=float, required=True, help="the uniform density, code units")
    ap.add_argument("--hint", default=None, help="yt.load's hint, to force a frontend")
    args = ap.parse_args()

    yt.set_log_level(40)
    ds = yt.load(args.snapshot) if args.hint is None else yt.load(args.snapshot, hint=args.hint)
    width = ds.domain_width.to("cm")
    length_cm = float(width[2])
    rho = ds.quan(args.density, "code_mass/code_length**3").to("g/cm**3")
    expected_column = float(rho) * length_cm

    proj = ds.proj(("gas", "density"), 2)
    frb = proj.to_frb(width[0], 64, center=ds.domain_center, height=width[1])
    column = np.asarray(frb[("gas", "density")].to("g/cm**2"))
    dev = column / expected_column - 1.0

    sl = ds.slice(2, ds.domain_center[2])
    sfrb = sl.to_frb(width[0], 64, center=ds.domain_center, height=width[1])
    dens = np.asarray(sfrb[("gas", "density")].to("g/cm**3"))
    filled = dens > 0
    sdev = dens[filled] / float(rho) - 1.0

    out = {
        "projection_rms": float(np.sqrt(np.mean(dev**2))),
        "projection_mean": float(np.mean(dev)),
        "slice_empty": int(np.count_nonzero(~filled)),
        "slice_rms": float(np.sqrt(np.mean(sdev**2))) if sdev.size else float("nan"),
        "density_units": str(ds.r[("gas", "density")].units),
        "mean_density_cgs": float(ds.r[("gas", "density")].to("g/cm**3").mean()),
        "length_units_cm": float(ds.length_unit.to("cm")),
        "box_width_cm": [float(w) for w in width],
        "time_s": float(ds.current_time.to("s")),
        "frontend": type(ds).__name__,
    }
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
