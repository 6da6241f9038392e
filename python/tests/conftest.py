"""Shared set-up of the `mithril` Python tests: the repository root, the command-line binary
(`MITHRIL_BIN`, set by the Rust test that runs this suite; else target/release/mithril) and
a scratch folder per test (pytest's `tmp_path`)."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def mithril_bin() -> Path:
    path = Path(os.environ.get("MITHRIL_BIN", ROOT / "target" / "release" / "mithril"))
    if not path.exists():
        pytest.fail(f"{path} not found: build it (cargo build --release) or set MITHRIL_BIN")
    return path


@pytest.fixture(scope="session")
def cli(mithril_bin):
    """Runs the `mithril` command, returning the completed process."""

    def run(*args, check=True):
        p = subprocess.run([str(mithril_bin), *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"mithril {' '.join(map(str, args))} failed:\n{p.stderr}")
        return p

    return run
