"""`shearcell export --format h5md3d` opened by MDAnalysis as a user would, mda.Universe(FILE) with
no topology and no options: frame count, positions, velocities, box and time equal run.h5's, with
nothing converted (the copy labels run.h5's units with MDAnalysis's base units Angstrom and ps).
Skipped when MDAnalysis (Debian python3-mdanalysis) is not installed."""

from __future__ import annotations

import os
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest

h5py = pytest.importorskip("h5py")
with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # MDAnalysis 2.4 imports modules Python 3.11 deprecates
    mda = pytest.importorskip("MDAnalysis")

ROOT = Path(__file__).resolve().parents[2]


def shearcell_binary() -> Path:
    return Path(os.environ.get("SHEARCELL") or ROOT / "build" / "release" / "shearcell")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A small run of the quick scene with 8 frames and 3 vortex snapshots among them."""
    binary = shearcell_binary()
    if not binary.is_file():
        pytest.skip(f"no shearcell binary at {binary} (build it, or set SHEARCELL)")
    out = tmp_path_factory.mktemp("export") / "run"
    overrides = ["cell.height=10", "flow.inertial_number=0.3", "run.steady_strain=1.0",
                 "run.measure_strain=2.0", "output.frame_interval=0.25", "analysis.snapshots=3"]
    command = [str(binary), "run", str(ROOT / "configs" / "quick.toml"), "--out", str(out), "--quiet"]
    for o in overrides:
        command += ["--set", o]
    r = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


def test_mdanalysis_reads_the_3d_copy(run_dir: Path):
    r = subprocess.run([str(shearcell_binary()), "export", str(run_dir), "--format", "h5md3d",
                        "--frames", "::2"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    copy = run_dir / "trajectory.h5md"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        universe = mda.Universe(str(copy))
    with h5py.File(run_dir / "run.h5", "r") as run:
        grains = run["particles/grains"]
        position = grains["position/value"][::2]
        velocity = grains["velocity/value"][::2]
        edges = grains["box/edges/value"][::2]
        time = grains["position/time"][::2]
    assert len(universe.trajectory) == len(position) == 4
    assert universe.atoms.n_atoms == position.shape[1]
    for k, ts in enumerate(universe.trajectory):
        # MDAnalysis stores coordinates as float32: equal to run.h5's doubles rounded to float.
        np.testing.assert_array_equal(ts.positions[:, :2], position[k].astype(np.float32))
        np.testing.assert_array_equal(ts.positions[:, 2], 0.0)
        np.testing.assert_array_equal(ts.velocities[:, :2], velocity[k].astype(np.float32))
        assert ts.time == pytest.approx(time[k], rel=1e-12)
        (length, zero), (offset, height) = edges[k]
        assert zero == 0.0
        # The box as MDAnalysis reports it: |a|, |b|, |c| and the angles; gamma is the shear.
        a, b, c, alpha, beta, gamma = ts.dimensions
        assert a == pytest.approx(length, rel=1e-6)
        assert b == pytest.approx(np.hypot(offset, height), rel=1e-6)
        assert c == pytest.approx(1.0)
        assert alpha == pytest.approx(90.0) and beta == pytest.approx(90.0)
        assert gamma == pytest.approx(np.degrees(np.arctan2(height, offset)), abs=1e-4)
    assert universe.trajectory.units == {"time": "ps", "length": "Angstrom",
                                         "velocity": "Angstrom/ps", "force": None}
