"""The sweep workflow end to end (scripts/sweep.sh -> Snakemake -> shearcell): a tiny sweep makes
results.csv and every figure; a rerun does only what is missing; a workflow killed mid-job
finishes, on rerun, with the results of an uninterrupted run, its killed job resumed from the
checkpoint; a bad sweep file is refused with one line before any job starts."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, shearcell_binary

sys.path.insert(0, str(ROOT / "workflow"))
import sweep as sweep_module  # noqa: E402

# Keys that differ between two runs of the same point only by wall-clock time.
TIMING_KEYS = {"wall_seconds", "particle_steps_per_second", "analysis_wall_seconds", "analysis_cost_fraction",
               "transient_wall_fraction"}


def run_sweep(sweep_file: Path, out: Path, *extra: str, timeout: float = 300, **popen):
    binary = shearcell_binary()
    if not binary.is_file():
        pytest.skip(f"no shearcell binary at {binary}")
    env = dict(os.environ, SHEARCELL=str(binary))
    cmd = [str(ROOT / "scripts" / "sweep.sh"), str(sweep_file), "--out", str(out), "--cores", "2", *extra]
    if popen:
        return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)


def rows(out: Path) -> list[dict]:
    with open(out / "results.csv") as f:
        return list(csv.DictReader(f))


def summary_without_timing(path: Path) -> dict:
    with open(path) as f:
        s = json.load(f)
    return {k: v for k, v in s.items() if k not in TIMING_KEYS}


def write_sweep(path: Path, body: str) -> Path:
    path.write_text(f'[sweep]\nbase = "{ROOT / "configs" / "quick.toml"}"\n' + body)
    return path


def test_tiny_sweep_end_to_end(tmp_path):
    out = tmp_path / "tiny"
    r = run_sweep(ROOT / "configs" / "sweeps" / "tiny.toml", out)
    assert r.returncode == 0, r.stderr[-3000:]
    table = rows(out)
    assert len(table) == 4
    assert {row["status"] for row in table} == {"done"}
    # The crossed keys under their config names, then the summaries' keys.
    assert list(table[0])[:2] == ["flow.inertial_number", "run.seed"]
    for row in table:
        summary = json.loads((out / "runs" / row["point"] / "summary.json").read_text())
        assert float(row["effective_friction"]) == summary["effective_friction"]
        assert float(row["flow.inertial_number"]) == summary["inertial_number_target"]
        # The run's warnings (a list) in one cell; a point that warned is named on stderr.
        assert row["warnings"] == " | ".join(summary["warnings"])
        if summary["warnings"]:
            assert f"warning: {row['point']}" in r.stderr
    index = (out / "figures" / "index.txt").read_text()
    pngs = sorted(p.name for p in (out / "figures").glob("*.png"))
    for name in ["msd.png", "diffusivity.png", "vortex_size.png", "pair_correlation.png", "snapshots.png",
                 "msd_collapse.png", "diffusivity_over_dl.png", "vortex_size_over_h.png", "low_i_constant.png"]:
        assert name in pngs, index
        assert name in index
    # Progress: points done and the work left by the cost model.
    assert "of 4 points done" in r.stderr


def test_rerun_does_only_what_is_missing(tmp_path):
    sweep_file = write_sweep(tmp_path / "s.toml", """
[set]
"cell.height" = 10.0
"run.steady_strain" = 0.5
"run.measure_strain" = 1.0
"analysis.vortices" = false
[cross]
"flow.inertial_number" = [0.2]
"run.seed" = [1]
""")
    out = tmp_path / "out"
    assert run_sweep(sweep_file, out, "--no-figures").returncode == 0
    first = out / "runs" / "I0.2_seed1" / "summary.json"
    stamp = first.stat().st_mtime_ns
    # A second seed: only the new point runs.
    sweep_file.write_text(sweep_file.read_text().replace('"run.seed" = [1]', '"run.seed" = [1, 2]'))
    r = run_sweep(sweep_file, out, "--no-figures")
    assert r.returncode == 0, r.stderr[-3000:]
    assert first.stat().st_mtime_ns == stamp
    assert (out / "runs" / "I0.2_seed2" / "summary.json").exists()
    assert "starting I0.2_seed1" not in r.stderr
    assert len(rows(out)) == 2


def test_killed_workflow_resumes_its_job(tmp_path):
    body = """
[set]
"cell.height" = 10.0
"run.steady_strain" = 1.0
"run.measure_strain" = 40.0
"output.checkpoint_minutes" = 0.005
"analysis.snapshots" = 10
"output.frame_interval" = 1.0
[cross]
"flow.inertial_number" = [0.02]
"run.seed" = [3]
"""
    straight = tmp_path / "straight"
    assert run_sweep(write_sweep(tmp_path / "a.toml", body), straight, "--no-figures").returncode == 0

    sweep_file = write_sweep(tmp_path / "b.toml", body)
    out = tmp_path / "killed"
    run_dir = out / "runs" / "I0.02_seed3"
    proc = run_sweep(sweep_file, out, "--no-figures", process_group=0)
    deadline = time.time() + 120
    while not (run_dir / "checkpoint.h5").exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert (run_dir / "checkpoint.h5").exists(), "the job wrote no checkpoint"
    time.sleep(1.0)
    # Ctrl-C in the terminal: SIGINT to the whole process group (Snakemake and the engine).
    os.killpg(proc.pid, signal.SIGINT)
    proc.communicate(timeout=120)
    assert not (run_dir / "summary.json").exists(), "the job finished before it was killed: make it longer"
    assert (run_dir / "checkpoint.h5").exists()

    r = run_sweep(sweep_file, out, "--no-figures")
    assert r.returncode == 0, r.stderr[-3000:]
    log = (run_dir / "log.txt").read_text()
    assert "resuming from checkpoint.h5" in log
    assert log.count("run_point: starting") == 1  # started once, continued once
    resumed = summary_without_timing(run_dir / "summary.json")
    uninterrupted = summary_without_timing(straight / "runs" / "I0.02_seed3" / "summary.json")
    assert resumed == uninterrupted  # bit for bit, steps included


@pytest.mark.parametrize("body, says", [
    ('[cross]\n"flow.inertial_numbr" = [0.1]\n', "flow.inertial_numbr"),
    ('[cross]\n"flow.inertial_number" = []\n', "empty"),
    ('[cross]\n"flow.inertial_number" = [0.1, 20.0]\n', "flow.inertial_number"),
    ('[cross]\n"flow.inertial_number" = [0.1]\n[extra]\nx = 1\n', "[extra]"),
    ('[cross]\n"flow.inertial_number" = [0.1]\n[tiers.a]\n"cell.height" = [10.0]\n', "tiers.a"),
])
def test_bad_sweep_file_is_refused_before_any_job(tmp_path, body, says):
    out = tmp_path / "out"
    r = run_sweep(write_sweep(tmp_path / "bad.toml", body), out, "--no-figures")
    assert r.returncode == 2
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, r.stderr
    assert says in lines[0]
    assert not (out / "runs").exists()


def test_cost_model_requests(tmp_path):
    """Threads from the grain count; SLURM time and memory grow with grains x steps."""
    sweep = sweep_module.load(ROOT / "configs" / "sweeps" / "paper.toml", binary=shearcell_binary())
    small = sweep.point("I0.1_H20_mu0.5_seed1")
    slow = sweep.point("I0.001_H20_mu0.5_seed1")
    tall = sweep.point("I0.1_H120_mu0.5_seed1")
    assert small.threads == 1 and tall.threads == 2
    assert slow.estimate_seconds > 50 * small.estimate_seconds  # steps per strain ~ 1 / I
    assert tall.mem_mb > small.mem_mb
    assert slow.runtime_minutes > small.runtime_minutes
    assert len(sweep.points) == 11 * 4 * 2
    assert {p.tier for p in sweep.points} == {"h20", "h30", "h60", "h60_slow", "h120", "h120_mid", "h120_slow"}
