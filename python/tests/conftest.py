"""Fixtures of the Python package's tests: one quick run of the engine (a 10-d-high cell, 1 strain
of transient, 4 measured strains, a frame every 0.25 strain and 4 vortex snapshots, which the run
takes among the saved frames), made once per test module, and copies of it for
`shearcell analyze` to analyse again (it writes analysis.json and /analysis/offline beside the run's
own results)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
QUICK_RUN_SETTINGS = [
    "cell.height=10.0", "run.steady_strain=1.0", "run.measure_strain=4.0",
    "output.frame_interval=0.25", "analysis.snapshots=4", "analysis.fit_from=0.2",
]


def shearcell_binary() -> Path:
    return Path(os.environ.get("SHEARCELL") or ROOT / "build" / "release" / "shearcell")


def run_engine(*args: str) -> subprocess.CompletedProcess:
    binary = shearcell_binary()
    if not binary.is_file():
        pytest.skip(f"no shearcell binary at {binary} (build it, or set SHEARCELL)")
    return subprocess.run([str(binary), *args], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory) -> Path:
    """The directory of a finished quick run (config.toml, run.h5, summary.json)."""
    out = tmp_path_factory.mktemp("quick") / "run"
    settings = [a for s in QUICK_RUN_SETTINGS for a in ("--set", s)]
    r = run_engine("run", str(ROOT / "configs" / "quick.toml"), "--out", str(out), "--quiet",
                   "--threads", "1", *settings)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture()
def reanalysed(quick_run, tmp_path):
    """A function: a copy of the quick run re-analysed by `shearcell analyze` with the given
    --set options, returned as its directory."""
    def make(*settings: str) -> Path:
        copy = tmp_path / ("analyze-" + "-".join(s.replace("=", "_") for s in settings))
        shutil.copytree(quick_run, copy)
        args = [a for s in settings for a in ("--set", s)]
        r = run_engine("analyze", str(copy), "--quiet", *args)
        assert r.returncode == 0, r.stderr
        return copy
    return make


@pytest.fixture(scope="module")
def core():
    """The compiled module; the tests that need it skip when it is not built."""
    import shearcell
    try:
        return shearcell.core()
    except shearcell.ExtensionMissing as missing:
        pytest.skip(str(missing))
