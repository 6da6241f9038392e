#!/usr/bin/env python3
"""Loads a snapshot with pynbody, as a user would, and prints what it understood, as one JSON
line: {"time_s": ..., "pos_units": "...", "mean_rho_cgs": ..., "n_gas": ..., "n_dm": ...}.

Used by crates/mithril/tests/yt_render.rs, which holds the expected values.

usage: pynbody_check.py SNAPSHOT
"""

import json
import sys
import warnings

import numpy as np
import pynbody


def main() -> int:
    warnings.simplefilter("ignore")
    s = pynbody.load(sys.argv[1])
    out = {
        "time_s": float(s.properties["time"].in_units("s")),
        "pos_units": str(s["pos"].units),
        "n_gas": len(s.gas),
        "n_dm": len(s.dm),
    }
    if len(s.gas):
        out["mean_rho_cgs"] = float(np.mean(s.gas["rho"].in_units("g cm**-3")))
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
