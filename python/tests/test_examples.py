"""The scripts in examples/python, each run on a small case, with their printed figures
checked."""

import re
import subprocess
import sys

import pytest


def run_example(root, name, *args):
    p = subprocess.run(
        [sys.executable, str(root / "examples" / "python" / name), *map(str, args)],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    return p.stdout


def number(pattern, text):
    m = re.search(pattern, text)
    assert m, f"{pattern!r} not in:\n{text}"
    return float(m.group(1))


def test_custom_ic_sound_wave_comes_back_after_one_period(root, tmp_path):
    """24^2 particles: the amplitude within 2% and the L1 shape error below 10% after one
    period (measured 0.9984 and 0.048), energy conserved to 1e-6."""
    out = run_example(root, "custom_ic.py", "--per-side", 24, "--out", tmp_path)
    amplitude = number(r"velocity amplitude ([0-9.e+-]+)", out)
    assert abs(amplitude / 1e-3 - 1) < 0.02, out
    assert number(r"shape error after one period ([0-9.e+-]+)", out) < 0.10, out
    assert number(r"energy error ([0-9.e+-]+)", out) < 1e-6, out


def test_sedov_profile_peaks_near_the_exact_shock(root, tmp_path):
    """16^3 particles: the density peak within 12% of the exact shock radius (measured -8.7%;
    a coarse run, the peak lags the shock by about a smoothing length), and the figure."""
    out = run_example(root, "sedov_profile.py", "--resolution", 16, "--out", tmp_path)
    assert abs(number(r"\(([+-][0-9.]+)%", out)) < 12.0, out
    assert (tmp_path / "sedov_profile.png").stat().st_size > 10000


def test_evrard_movie_has_one_frame_per_snapshot(root, tmp_path):
    out = run_example(root, "evrard_movie.py", "--particles", 2000, "--t-end", 0.2, "--pixels", 80, "--out", tmp_path)
    snapshots = sorted(tmp_path.glob("snapshot_*.hdf5"))
    frames = sorted(tmp_path.glob("frame_*.png"))
    assert len(frames) == len(snapshots) == 3, out
    assert (tmp_path / "evrard.gif").stat().st_size > 1000
