"""Fixtures of the workflow tests: a tiny sweep (configs/sweeps/tiny.toml, 4 points of 101 grains, a
few seconds) run once per pytest run through scripts/sweep.sh, for every workflow test to read."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def shearcell_binary() -> Path:
    return Path(os.environ.get("SHEARCELL") or ROOT / "build" / "release" / "shearcell")


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory) -> Path:
    """The directory of a finished tiny sweep: results.csv and runs/POINT/{run.h5,summary.json,...}."""
    binary = shearcell_binary()
    if not binary.is_file():
        pytest.skip(f"no shearcell binary at {binary} (build it, or set SHEARCELL)")
    out = tmp_path_factory.mktemp("tiny_sweep")
    # SHEARCELL set: sweep.sh uses this binary as it is and never builds.
    env = dict(os.environ, SHEARCELL=str(binary))
    r = subprocess.run([str(ROOT / "scripts" / "sweep.sh"), str(ROOT / "configs" / "sweeps" / "tiny.toml"),
                        "--out", str(out), "--no-figures", "--cores", "2"],
                       env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, f"tiny sweep failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    assert (out / "results.csv").is_file()
    return out
