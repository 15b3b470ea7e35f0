"""Shared fixtures of the terralearn Python tests.

The CLI comparisons need the ``terralearn`` binary: ``$TERRALEARN_BIN``,
else ``$CARGO_TARGET_DIR`` or the workspace's ``target/`` (debug, then
release); they skip with a message when there is none.
"""

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _find_cli():
    env = os.environ.get("TERRALEARN_BIN")
    if env:
        return env
    dirs = []
    if os.environ.get("CARGO_TARGET_DIR"):
        dirs.append(pathlib.Path(os.environ["CARGO_TARGET_DIR"]))
    dirs.append(ROOT / "target")
    for d in dirs:
        for profile in ("debug", "release"):
            p = d / profile / "terralearn"
            if p.is_file():
                return str(p)
    return shutil.which("terralearn")


@pytest.fixture(scope="session")
def cli():
    """A function running the terralearn CLI (skips when it is not built)."""
    exe = _find_cli()
    if exe is None:
        pytest.skip(
            "terralearn CLI not built (cargo build -p terralearn, or set TERRALEARN_BIN)"
        )

    def run(*args):
        r = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        assert r.returncode == 0, f"terralearn {' '.join(map(str, args))}: {r.stderr}"
        return r.stdout

    return run


@pytest.fixture
def rng():
    return np.random.default_rng(20090501)


@pytest.fixture(scope="session")
def mars_log():
    """A short simulated Mars traverse (in memory, seed 1)."""
    import terralearn

    return terralearn.simulate("mars", seed=1, distance_m=0.5)
