"""python/examples/lammps_vortices.py on a LAMMPS run of python/examples/lammps_disks.in (skipped
without `lmp`)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
sys.path.insert(0, str(EXAMPLES))
import lammps_vortices  # noqa: E402


@pytest.fixture(scope="module")
def dump(tmp_path_factory):
    if shutil.which("lmp") is None:
        pytest.skip("no lmp (Debian package lammps: scripts/install-deps.sh --with-lammps)")
    return lammps_vortices.run_lammps(tmp_path_factory.mktemp("lammps"), 0.1)


def test_dump_frames_lie_in_their_lees_edwards_cell(dump):
    frames = list(lammps_vortices.read_dump(dump))
    assert len(frames) == 11
    for f in frames:
        length, height = f.box
        assert f.positions.shape == (256, 2)
        # LAMMPS keeps atoms in its tilted cell up to the skin between re-neighbourings.
        assert np.all(f.positions[:, 1] > -0.2) and np.all(f.positions[:, 1] < height + 0.2)
        assert abs(f.offset) <= 0.5 * length + 1e-9  # flip yes keeps the tilt within half a side


def test_example_finds_vortices_in_the_lammps_run(core, dump):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    r = subprocess.run([sys.executable, str(EXAMPLES / "lammps_vortices.py"), str(dump)],
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stdout.splitlines()[1:-1]]
    assert len(rows) == 10
    counts = np.array([int(row[1]) for row in rows])
    fractions = np.array([float(row[3]) for row in rows])
    assert np.all(counts > 0) and np.all((fractions > 0) & (fractions < 1))
    size = float(re.search(r"vortex size l = ([0-9.]+)", r.stdout).group(1))
    assert 1.0 < size < 8.0  # between one diameter and half the cell


def test_lammps_box_reads_as_a_lees_edwards_cell(core, dump):
    # Pairs across the y boundary move as slowly as the bulk's only when the image velocity
    # gamma_dot H is the run's (0.1 ly, with the sign of the tilt rate): any other shear rate makes
    # them faster, so the mean edge velocity (the jamming threshold) is lowest at the true one.
    import shearcell
    for f in list(lammps_vortices.read_dump(dump))[1:]:
        def threshold(rate):
            return shearcell.find_vortices(f.positions, f.velocities, f.radii, f.box, f.offset,
                                           rate).threshold
        assert threshold(0.1) < min(threshold(0.0), threshold(-0.1), threshold(0.2))
    # The triclinic tilt is the offset: another offset gives another triangulation.
    right = shearcell.periodic_delaunay(f.positions, f.box, f.offset)
    shifted = shearcell.periodic_delaunay(f.positions, f.box, f.offset + 0.3 * f.box[0])
    assert {tuple(sorted(t)) for t in right.triangles} != {tuple(sorted(t)) for t in shifted.triangles}
