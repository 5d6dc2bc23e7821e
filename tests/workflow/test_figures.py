"""workflow/figures.py on the tiny sweep: every figure and its CSV are written, the CSVs hold the
values of results.csv, a point not run yet is noted instead of crashing, and the vortex snapshots
are drawn from /analysis/vortices/labels or skipped with a note when runs have none."""

from __future__ import annotations

import csv
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
FIGURES = ["msd", "diffusivity", "low_i_constant", "vortex_size", "pair_correlation", "vortex_size_over_h",
           "msd_collapse", "diffusivity_over_dl"]
SUMMARY_START = "projected_core_seconds"  # summary.json's keys follow this column in results.csv


def run_figures(results: Path, runs: Path, out: Path) -> None:
    r = subprocess.run([sys.executable, str(ROOT / "workflow" / "figures.py"), str(results), "--runs", str(runs),
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert (out / "index.txt").is_file()


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def write_results(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def index(out: Path) -> dict[str, list[str]]:
    """index.txt as file -> [what, points drawn, missing]."""
    lines = [l for l in (out / "index.txt").read_text().splitlines() if l and not l.startswith("#")]
    entries = {}
    for line in lines:
        fields = [f.strip() for f in line.split(" | ")]
        assert len(fields) == 4, line
        entries[fields[0]] = fields[1:]
    return entries


def by_point(rows: list[dict], key: str) -> dict[str, float]:
    return {r["point"]: float(r[key]) for r in rows if r.get(key) not in (None, "")}


def copy_sweep(sweep: Path, to: Path) -> Path:
    shutil.copy(sweep / "results.csv", to / "results.csv")
    shutil.copytree(sweep / "runs", to / "runs", ignore=shutil.ignore_patterns("checkpoint.h5", "log.txt"))
    return to


def add_labels(run_h5: Path) -> None:
    """Synthetic vortex labels where the engine wrote none: two vortices per snapshot."""
    with h5py.File(run_h5, "a") as f:
        v = f.require_group("analysis/vortices")
        if "labels" in v:
            return
        positions = f["particles/grains/position/value"]
        frames = np.array([0, len(positions) // 2, len(positions) - 1], dtype=np.int64)
        labels = np.full((len(frames), positions.shape[1]), -1, dtype=np.int32)
        for s, k in enumerate(frames):
            x, y = positions[k].T
            labels[s][x < np.median(x)] = 0
            labels[s][(x >= np.median(x)) & (y < np.median(y))] = 1
        v["labels"] = labels
        v["label_frames"] = frames
        v["label_steps"] = f["particles/grains/position/step"][()][frames]


@pytest.fixture(scope="module")
def figures(tiny_sweep, tmp_path_factory) -> Path:
    """The figures of the tiny sweep as its runs were before vortex labels: none in run.h5, and a
    stale snapshots.png of an earlier call in the figures directory."""
    sweep = copy_sweep(tiny_sweep, tmp_path_factory.mktemp("unlabelled"))
    for run in (sweep / "runs").iterdir():
        with h5py.File(run / "run.h5", "a") as f:
            for name in ("labels", "label_frames", "label_steps"):
                if f"analysis/vortices/{name}" in f:
                    del f[f"analysis/vortices/{name}"]
    out = sweep / "figures"
    out.mkdir()
    (out / "snapshots.png").write_bytes(b"stale")
    run_figures(sweep / "results.csv", sweep / "runs", out)
    return out


@pytest.fixture(scope="module")
def edited(tiny_sweep, tmp_path_factory):
    """The tiny sweep with D values written in (its 2 measured strains give none), its lowest-I
    seed-1 point turned `missing` (no summary, no run directory) and vortex labels in every run."""
    sweep = copy_sweep(tiny_sweep, tmp_path_factory.mktemp("edited"))
    rows = read_csv(sweep / "results.csv")
    summary_keys = list(rows[0])[list(rows[0]).index(SUMMARY_START) + 1:]
    for i, r in enumerate(rows):
        D, l, I = 0.01 * (i + 1), float(r["vortex_size"]), float(r["inertial_number_target"])
        r.update(diffusivity=D, diffusivity_err=0.1 * D, diffusivity_over_d2_gammadot=D / I,
                 diffusivity_over_d2_gammadot_err=0.1 * D / I, diffusivity_over_dl_ti=D / l,
                 diffusivity_over_dl_ti_err=0.1 * D / l)
    gone = min(rows, key=lambda r: (float(r["flow.inertial_number"]), int(r["run.seed"])))
    gone.update({k: "" for k in summary_keys}, status="missing")
    shutil.rmtree(sweep / "runs" / gone["point"])
    write_results(sweep / "results.csv", rows)
    for run in (sweep / "runs").iterdir():
        add_labels(run / "run.h5")
    out = sweep / "figures"
    run_figures(sweep / "results.csv", sweep / "runs", out)
    return sweep, out, gone["point"], [r for r in rows if r["status"] == "done"]


def test_every_figure_is_written_with_its_data(figures):
    for stem in FIGURES:
        png, data = figures / f"{stem}.png", figures / f"{stem}.csv"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        assert data.stat().st_size > 0 and read_csv(data) is not None, data
    entries = index(figures)
    assert sorted(entries) == sorted([f"{s}.png" for s in FIGURES] + ["snapshots.png"])
    for stem in FIGURES:
        assert int(entries[f"{stem}.png"][1]) > 0 or entries[f"{stem}.png"][2] != "nothing", stem


def test_snapshots_skipped_when_runs_have_no_labels(figures):
    what, drawn, missing = index(figures)["snapshots.png"]
    assert what.startswith("skipped") and "labels" in what and drawn == "0"
    assert "without vortex labels" in missing
    assert not (figures / "snapshots.png").exists() and not (figures / "snapshots.csv").exists()


def test_csv_values_are_those_of_results(tiny_sweep, figures):
    done = [r for r in read_csv(tiny_sweep / "results.csv") if r["status"] == "done"]
    for stem, key in [("diffusivity", "diffusivity"), ("vortex_size", "vortex_size"),
                      ("diffusivity_over_dl", "diffusivity_over_dl_ti")]:
        drawn = read_csv(figures / f"{stem}.csv")
        assert by_point(drawn, key) == by_point(done, key), stem
        assert int(index(figures)[f"{stem}.png"][1]) == len(drawn)
    # The MSD curves are run.h5's, against t gamma_dot (d = t_i = 1 in the tiny sweep).
    curves = read_csv(figures / "msd.csv")
    assert curves
    rates = by_point(done, "shear_rate")
    for point in {c["point"] for c in curves}:
        mine = [c for c in curves if c["point"] == point]
        with h5py.File(tiny_sweep / "runs" / point / "run.h5", "r") as f:
            lag, msd = f["analysis/msd/lag_time"][()], f["analysis/msd/value"][()]
        keep = (lag > 0) & (msd > 0)
        np.testing.assert_allclose([float(c["msd_over_d2"]) for c in mine], msd[keep])
        np.testing.assert_allclose([float(c["t_gammadot"]) for c in mine], lag[keep] * rates[point])


def test_missing_point_is_noted_not_drawn(edited):
    _, out, gone, done = edited
    for stem in FIGURES:
        assert (out / f"{stem}.png").stat().st_size > 0
        assert gone not in {r["point"] for r in read_csv(out / f"{stem}.csv")}, stem
    for name, (_, _, missing) in index(out).items():
        assert gone in missing and "not run yet" in missing, name
    assert by_point(read_csv(out / "diffusivity.csv"), "diffusivity") == by_point(done, "diffusivity")
    # B at the lowest I: the point missing there leaves its other seed.
    low = min(float(r["flow.inertial_number"]) for r in done)
    expect = {r["point"]: float(r["diffusivity_over_d2_gammadot"]) for r in done
              if float(r["flow.inertial_number"]) == low}
    assert by_point(read_csv(out / "low_i_constant.csv"), "B") == pytest.approx(expect)


def test_snapshots_colour_the_labelled_vortices(edited):
    sweep, out, _, done = edited
    assert (out / "snapshots.png").stat().st_size > 0
    grains = read_csv(out / "snapshots.csv")
    inertial = {r["point"]: float(r["flow.inertial_number"]) for r in done}
    drawn = sorted({g["point"] for g in grains}, key=inertial.get)
    assert [inertial[p] for p in drawn] == [min(inertial.values()), max(inertial.values())]
    for point in drawn:
        with h5py.File(sweep / "runs" / point / "run.h5", "r") as f:
            labels = f["analysis/vortices/labels"][()]
            frames = f["analysis/vortices/label_frames"][()]
            n = f["particles/grains/diameter"].shape[0]
        mine = [g for g in grains if g["point"] == point]
        assert len(mine) == n
        assert {int(g["frame"]) for g in mine} == {int(frames[len(frames) // 2])}
        assert [int(g["vortex"]) for g in mine] == list(labels[len(frames) // 2])
