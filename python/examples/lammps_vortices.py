#!/usr/bin/python3
"""The paper's vortex analysis on a LAMMPS trajectory of 2D disks.

    PYTHONPATH=python /usr/bin/python3 python/examples/lammps_vortices.py            # runs lmp first
    PYTHONPATH=python /usr/bin/python3 python/examples/lammps_vortices.py DUMP --shear-rate 0.1

Without DUMP it runs LAMMPS (`lmp`, Debian package lammps) on lammps_disks.in beside this file in a
scratch directory. DUMP is a LAMMPS text dump with the columns id x y vx vy radius (any order,
more allowed) of a 2D box, orthogonal or triclinic (a tilt xy is the Lees-Edwards offset). For every
frame after --skip it finds the vortices (shearcell.find_vortices) and then g(r) and the vortex
size l over all of them (shearcell.pair_correlation), and prints one line per frame and a summary.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import shearcell

HERE = Path(__file__).resolve().parent


@dataclass
class DumpFrame:
    step: int
    box: tuple[float, float]  # (L, H)
    offset: float             # the tilt xy: x shift of the image above
    positions: np.ndarray     # (N, 2), relative to the box's lower corner, by id
    velocities: np.ndarray    # (N, 2)
    radii: np.ndarray         # (N,)


def read_dump(path: Path):
    """Yields the frames of a LAMMPS text dump, atoms sorted by id."""
    lines = iter(path.read_text().splitlines())
    for line in lines:
        if not line.startswith("ITEM: TIMESTEP"):
            continue
        step = int(next(lines))
        next(lines)  # ITEM: NUMBER OF ATOMS
        count = int(next(lines))
        header = next(lines)  # ITEM: BOX BOUNDS [xy xz yz] pp pp pp
        bounds = [[float(v) for v in next(lines).split()] for _ in range(3)]
        tilt_xy = bounds[0][2] if "xy" in header else 0.0
        tilt_xz = bounds[1][2] if "xy" in header else 0.0
        tilt_yz = bounds[2][2] if "xy" in header else 0.0
        # A triclinic dump gives the bounding box of the tilted cell; take the tilts back out.
        xlo = bounds[0][0] - min(0.0, tilt_xy, tilt_xz, tilt_xy + tilt_xz)
        xhi = bounds[0][1] - max(0.0, tilt_xy, tilt_xz, tilt_xy + tilt_xz)
        ylo = bounds[1][0] - min(0.0, tilt_yz)
        yhi = bounds[1][1] - max(0.0, tilt_yz)
        columns = next(lines).split()[2:]
        table = np.array([next(lines).split() for _ in range(count)], dtype=float)
        col = {name: table[:, k] for k, name in enumerate(columns)}
        order = np.argsort(col["id"])
        yield DumpFrame(
            step=step,
            box=(xhi - xlo, yhi - ylo),
            offset=tilt_xy,
            positions=np.stack([col["x"] - xlo, col["y"] - ylo], axis=1)[order],
            velocities=np.stack([col["vx"], col["vy"]], axis=1)[order],
            radii=col["radius"][order],
        )


def run_lammps(directory: Path, shear_rate: float) -> Path:
    dump = directory / "disks.dump"
    subprocess.run(["lmp", "-in", str(HERE / "lammps_disks.in"), "-var", "dump", str(dump),
                    "-var", "gd", repr(shear_rate), "-log", "none", "-screen", "none"],
                   check=True, cwd=directory)
    return dump


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dump", nargs="?", type=Path, help="LAMMPS dump (id x y vx vy radius)")
    parser.add_argument("--shear-rate", type=float, default=0.1,
                        help="gamma_dot of the run (the box's xy tilt rate over ly), default 0.1")
    parser.add_argument("--skip", type=int, default=1,
                        help="frames left out at the start (the squeezed packing), default 1")
    parser.add_argument("--jamming-threshold", default="all_edges",
                        choices=shearcell.JAMMING_THRESHOLDS)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as scratch:
        dump = args.dump or run_lammps(Path(scratch), args.shear_rate)
        frames = list(read_dump(dump))[args.skip:]
    if not frames:
        print(f"lammps_vortices: no frames in {dump} after --skip {args.skip}", file=sys.stderr)
        return 2
    diameter = 2.0 * float(np.mean(frames[0].radii))
    snapshots = []
    print("step  vortices  largest  in_vortices  threshold")
    for f in frames:
        found = shearcell.find_vortices(f.positions, f.velocities, f.radii, f.box, f.offset,
                                        args.shear_rate, jamming_threshold=args.jamming_threshold)
        snapshots.append((f.positions, f.box, f.offset, found))
        largest = int(found.sizes[0]) if len(found.sets) else 0
        print(f"{f.step:6d}  {len(found.sets):8d}  {largest:7d}  "
              f"{np.mean(found.labels >= 0):11.3f}  {found.threshold:9.4g}")
    g = shearcell.pair_correlation(snapshots, diameter=diameter)
    print(f"{len(frames)} frames of {len(frames[0].radii)} disks: vortex size l = "
          f"{g.vortex_size:.3f} +/- {g.vortex_size_err:.3f} (length units of the dump; "
          f"mean diameter {diameter:.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
