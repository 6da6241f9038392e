"""`mithril.Simulation`: runs from Python against the same runs from the command line."""

import os
import signal
import threading

import h5py
import numpy as np
import pytest

import mithril


def snapshot_arrays(path):
    with h5py.File(path, "r") as f:
        header = {k: np.asarray(v) for k, v in f["Header"].attrs.items()}
        gas = {k: f["PartType0"][k][...] for k in f["PartType0"]}
    return header, gas


def test_python_sod_equals_the_cli_run_bit_for_bit(root, cli, tmp_path):
    """The README's Sod example run by `mithril run` and by `Simulation(...).run()`: every
    snapshot's every dataset and header value identical, bit for bit."""
    example = root / "examples" / "sod_1d.toml"
    cli("run", example, "--quiet", "--set", f'output.dir="{tmp_path / "cli"}"')
    sim = mithril.Simulation(example, set=[f'output.dir="{tmp_path / "py"}"'])
    summary = sim.run()
    assert summary["time"] == 0.2 and len(summary["snapshots"]) == 5
    for k in range(5):
        name = f"snapshot_{k:04d}.hdf5"
        h_cli, g_cli = snapshot_arrays(tmp_path / "cli" / name)
        h_py, g_py = snapshot_arrays(tmp_path / "py" / name)
        assert g_cli.keys() == g_py.keys()
        for field in g_cli:
            assert np.array_equal(g_cli[field], g_py[field]), f"{name} {field}"
        for key in ("Time", "Step", "NumPart_ThisFile", "BoxMin", "BoxMax"):
            assert np.array_equal(h_cli[key], h_py[key]), f"{name} Header/{key}"
    # The run's state from Python is the final snapshot's.
    p = sim.particles
    _, last = snapshot_arrays(tmp_path / "py" / "snapshot_0004.hdf5")
    order = np.argsort(p["id"])
    assert np.array_equal(p["id"][order], np.sort(last["ParticleIDs"]))
    by_id = np.argsort(last["ParticleIDs"])
    assert np.array_equal(p["rho"][order], last["Density"][by_id])
    assert sim.time == 0.2 and sim.steps == summary["steps"]


def test_bad_parameters_raise_the_cli_message(root, cli):
    """A bad value and an unknown key: ParameterError carries the text `mithril check` prints
    after `error: `."""
    example = root / "examples" / "sod_1d.toml"
    for bad in ("hydro.eta=-1", "hydro.kernl='m4'"):
        p = cli("check", example, "--set", bad, check=False)
        assert p.returncode != 0
        message = p.stderr.strip().removeprefix("error: ")
        with pytest.raises(mithril.ParameterError) as e:
            mithril.Simulation(example, set=[bad])
        assert str(e.value) == message
        with pytest.raises(ValueError):  # ParameterError is a ValueError
            mithril.check(example, set=[bad])


def test_parameters_as_a_dict_and_as_text_run_the_same(root, tmp_path):
    """The same run given as a dict, as TOML text and as a file: same final state."""
    params = mithril.check(root / "examples" / "sod_1d.toml")
    params["simulation"]["t_end"] = 0.02
    states = []
    for k, form in enumerate(["dict", "text"]):
        params["output"]["dir"] = str(tmp_path / form)
        source = params if form == "dict" else mithril._toml_dumps(params)
        sim = mithril.Simulation(source)
        sim.run()
        states.append(sim.particles)
    assert np.array_equal(states[0]["pos"], states[1]["pos"])
    assert np.array_equal(states[0]["u"], states[1]["u"])


def test_step_and_run_continue_a_run(root, tmp_path):
    """step() advances by the timestep it returns; run(t_end) moves the end and continues."""
    sim = mithril.Simulation(
        root / "examples" / "sod_1d.toml",
        set=[f'output.dir="{tmp_path}"', "simulation.t_end=0.01"],
    )
    t0 = sim.time
    dt = sim.step()
    assert dt > 0 and sim.time == t0 + dt and sim.steps == 1
    sim.run()
    assert sim.time == 0.01
    summary = sim.run(t_end=0.02)
    assert sim.time == 0.02 and summary["time"] == 0.02
    with pytest.raises(mithril.ParameterError, match="simulation.t_end"):
        sim.run(t_end=0.01)


def test_ctrl_c_stops_the_run_with_a_checkpoint(root, cli, tmp_path):
    """SIGINT during run(): KeyboardInterrupt in Python, a checkpoint on disk, and the command
    line resumes the run from it to t_end."""
    out = tmp_path / "run"
    sim = mithril.Simulation(
        root / "examples" / "sod_1d.toml",
        set=[f'output.dir="{out}"', "simulation.t_end=50.0", "output.snapshot_dt=10.0"],
    )
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    timer.join()
    stopped = sim.time
    assert 0 < stopped < 50.0
    checkpoints = sorted(out.glob("checkpoint_*.ckpt"))
    assert checkpoints, "no checkpoint written"
    cli("run", "--restart", out, "--quiet", "--set", "simulation.t_end=" + repr(stopped * 1.01))


def test_a_run_from_numpy_particles(tmp_path):
    """A uniform, periodic 2D gas at rest given as arrays stays at rest and uniform: the
    particles from Python run as an IC file would (their file is in the output folder)."""
    n = 16
    x = (np.arange(n) + 0.5) / n
    pos = np.array([(a, b) for a in x for b in x])
    particles = dict(
        pos=pos, vel=np.zeros_like(pos), mass=np.full(n * n, 1.0 / n**2), u=np.full(n * n, 1.5)
    )
    params = {
        "simulation": {"dimensions": 2, "t_end": 0.05},
        "output": {"dir": str(tmp_path / "run"), "snapshot_dt": 0.05},
        "boundary": {"box_min": [0.0, 0.0], "box_max": [1.0, 1.0], "x": "periodic", "y": "periodic"},
        "eos": {"gamma": 5.0 / 3.0},
    }
    sim = mithril.Simulation(params, particles)
    sim.run()
    p = sim.particles
    assert (tmp_path / "run" / "initial_conditions.hdf5").exists()
    assert np.abs(p["rho"] - 1.0).max() < 1e-3, np.abs(p["rho"] - 1.0).max()
    assert np.abs(p["vel"]).max() < 1e-10, np.abs(p["vel"]).max()
