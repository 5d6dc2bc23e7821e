"""workflow/track_figures.py on a synthetic results.csv (no engine run): every figure and its CSV are
written, the CSVs carry the table's values through the stated conversions (d / l, sqrt(t_i /
gamma_dot), frames = lifetime / interval), points not run and points without a value are named in
index.txt, the overlap figure appears only when a threshold was varied, and bad input is refused."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "workflow" / "track_figures.py"
FIGURES = ["lifetime_vs_size", "lifetime_ti", "lifetime_vs_interval", "lifetime_vs_interval_ti", "lifetime_frames",
           "step", "rotation"]


def synthetic_row(i: float, h: float, interval: float, overlap: float = 0.5, status: str = "done", **over) -> dict:
    """A results.csv row with made-up but distinct track figures, derived from the inputs."""
    name = f"I{i:g}_H{h:g}_track_interval{interval:g}_track_overlap{overlap:g}"
    row = {"flow.inertial_number": i, "cell.height": h, "contact.friction": 0.5, "run.seed": 1,
           "analysis.track_interval": interval, "analysis.track_overlap": overlap, "point": name,
           "tier": "t", "status": status, "projected_core_seconds": 1.0}
    if status == "done":
        lifetime = interval * (1.5 + overlap + 10 * i)
        row.update({"inertial_number": i * 1.01, "shear_rate": i * 0.99, "cell_height": h,
                    "vortex_size": 2.0 + 0.1 / math.sqrt(i), "msd_crossover_strain": 0.2 + i,
                    "vortex_lifetime": lifetime, "vortex_lifetime_err": lifetime / 20,
                    "vortex_lifetime_ti": lifetime / (i * 0.99), "vortex_lifetime_ti_err": lifetime / (20 * i * 0.99),
                    "vortex_lifetime_completed": lifetime * 0.9, "vortex_lifetime_censored_fraction": 0.01,
                    "vortex_tracks": 100, "vortex_merges_per_strain": 30.0, "vortex_splits_per_strain": 31.0,
                    "vortex_step": 0.01 + interval, "vortex_step_err": 0.001, "vortex_rotation_over_shear_rate": -0.5 + i,
                    "vortex_rotation_over_shear_rate_err": 0.02, "vortex_drift_over_d_shear_rate": 0.3})
    row.update(over)
    return row


def write_results(path: Path, rows: list[dict]) -> Path:
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    return path


def run(results: Path | list[Path], out: Path) -> subprocess.CompletedProcess:
    files = [str(r) for r in (results if isinstance(results, list) else [results])]
    return subprocess.run([sys.executable, str(SCRIPT), *files, "--out", str(out)], capture_output=True, text=True,
                          timeout=120)


def read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def index(out: Path) -> dict[str, list[str]]:
    entries = {}
    for line in (out / "index.txt").read_text().splitlines():
        if line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(" | ")]
        assert len(fields) == 4, line
        entries[fields[0]] = fields[1:]
    return entries


@pytest.fixture(scope="module")
def sweep_rows() -> list[dict]:
    rows = [synthetic_row(i, 20.0, v) for i in (0.1, 0.01) for v in (0.01, 0.002)]
    rows.append(synthetic_row(0.1, 60.0, 0.01))
    rows.append(synthetic_row(0.001, 20.0, 0.01, status="missing"))
    rows.append(synthetic_row(0.05, 20.0, 0.01, vortex_lifetime="", vortex_lifetime_ti="", vortex_size=""))
    return rows


@pytest.fixture(scope="module")
def figures(tmp_path_factory, sweep_rows) -> Path:
    """The figures of sweep_rows, drawn once for the tests that read them."""
    tmp = tmp_path_factory.mktemp("track_figures")
    out = tmp / "figures"
    r = run(write_results(tmp / "results.csv", sweep_rows), out)
    assert r.returncode == 0, r.stderr
    return out


def test_every_figure_and_its_values(figures, sweep_rows):
    out = figures
    for stem in FIGURES:
        assert (out / f"{stem}.png").stat().st_size > 0, stem
        assert (out / f"{stem}.csv").is_file(), stem
    done = {row["point"]: row for row in sweep_rows if row["status"] == "done" and row["vortex_lifetime"] != ""}

    size = read_csv(out / "lifetime_vs_size.csv")
    assert {row["point"] for row in size} == set(done)
    for row in size:
        src = done[row["point"]]
        assert float(row["d_over_l"]) == pytest.approx(1 / src["vortex_size"])
        assert float(row["lifetime_strain"]) == pytest.approx(src["vortex_lifetime"])
        assert float(row["msd_crossover_strain"]) == pytest.approx(src["msd_crossover_strain"])

    ti = read_csv(out / "lifetime_ti.csv")
    for row in ti:
        src = done[row["point"]]
        assert float(row["sqrt_ti_over_shear_rate"]) == pytest.approx(src["shear_rate"] ** -0.5)
        assert float(row["lifetime_ti"]) == pytest.approx(src["vortex_lifetime_ti"])

    frames = read_csv(out / "lifetime_frames.csv")
    for row in frames:
        src = done[row["point"]]
        assert float(row["lifetime_frames"]) == pytest.approx(src["vortex_lifetime"] / src["analysis.track_interval"])
        assert float(row["inertial_number_measured"]) == pytest.approx(src["inertial_number"])

    step = {row["point"]: row for row in read_csv(out / "step.csv")}
    rotation = {row["point"]: row for row in read_csv(out / "rotation.csv")}
    for name, src in done.items():
        assert float(step[name]["step"]) == pytest.approx(src["vortex_step"])
        assert float(rotation[name]["rotation_over_shear_rate"]) == pytest.approx(src["vortex_rotation_over_shear_rate"])

    by_interval = read_csv(out / "lifetime_vs_interval.csv")
    assert sorted(float(row["track_interval"]) for row in by_interval if row["point"].startswith("I0.01_H20")) == [0.002, 0.01]


def test_missing_points_are_named(figures):
    out = figures
    entries = index(out)
    what, drawn, missing = entries["lifetime_vs_size.png"]
    assert drawn == "5"
    assert "not run: I0.001_H20" in missing
    assert "no value: I0.05_H20" in missing
    # The step figure has a value at I = 0.05, so only the run missing is named there.
    assert entries["step.png"][1] == "6"
    assert "no value" not in entries["step.png"][2]
    table = read_csv(out / "tracks_table.csv")
    assert len(table) == 6  # every done point, with or without a lifetime
    assert "overlap.png" in entries and entries["overlap.png"][1] == "0"
    assert not (out / "overlap.png").exists()


def test_overlap_figure_where_the_threshold_was_varied(tmp_path, sweep_rows):
    rows = sweep_rows + [synthetic_row(0.01, 20.0, v, overlap=o) for v in (0.01, 0.002) for o in (0.3, 0.7)]
    out = tmp_path / "figures"
    assert run(write_results(tmp_path / "results.csv", rows), out).returncode == 0
    overlap = read_csv(out / "overlap.csv")
    assert sorted({float(r["track_overlap"]) for r in overlap}) == [0.3, 0.5, 0.7]
    assert len(overlap) == 6  # I = 0.01, H = 20 at two intervals and three thresholds
    for r in overlap:
        assert float(r["lifetime_frames"]) == pytest.approx(1.5 + float(r["track_overlap"]) + 0.1)
    # The main figures keep to the main threshold.
    assert all("overlap0.5" in r["point"] for r in read_csv(out / "lifetime_vs_size.csv"))
    assert index(out)["overlap.png"][1] == "6"


def test_several_tables_are_drawn_together(tmp_path, sweep_rows):
    fine = [synthetic_row(0.01, 20.0, v) for v in (2e-4, 1e-4)]
    # A point of the first table again, not run in the second: the first table's row is kept.
    fine.append(synthetic_row(0.1, 20.0, 0.01, status="missing"))
    out = tmp_path / "figures"
    r = run([write_results(tmp_path / "results.csv", sweep_rows), write_results(tmp_path / "fine.csv", fine)], out)
    assert r.returncode == 0, r.stderr
    rows = read_csv(out / "lifetime_vs_interval_ti.csv")
    line = sorted((float(r["track_interval"]), r) for r in rows if r["point"].startswith("I0.01_H20"))
    assert [v for v, _ in line] == [1e-4, 2e-4, 0.002, 0.01]
    for v, row in line:
        assert float(row["track_interval_ti"]) == pytest.approx(v / (0.01 * 0.99))
        assert float(row["sqrt_ti_over_shear_rate"]) == pytest.approx((0.01 * 0.99) ** -0.5)
    assert any(r["point"].startswith("I0.1_H20_track_interval0.01_") for r in rows)
    assert index(out)["lifetime_vs_interval_ti.png"][1] == "7"


def test_bad_input_is_refused(tmp_path):
    r = run(tmp_path / "nothing.csv", tmp_path / "out")
    assert r.returncode == 2
    assert "nothing.csv" in r.stderr and "no such" in r.stderr
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    r = run(bad, tmp_path / "out")
    assert r.returncode == 2
    assert "no column point" in r.stderr
