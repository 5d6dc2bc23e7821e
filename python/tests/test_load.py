"""shearcell.load() on a quick run: its arrays against the run's own summary.json."""

from __future__ import annotations

import json

import numpy as np
import pytest

import shearcell


def test_summary_and_config_are_the_files(quick_run):
    run = shearcell.load(quick_run)
    assert run.summary == json.loads((quick_run / "summary.json").read_text())
    assert run.config["cell"]["height"] == 10.0
    assert run.config["run"]["measure_strain"] == 4.0
    assert run.units == {"length": 1.0, "time": 1.0, "stress": 1.0, "velocity": 1.0}


def test_observables_give_the_summary_means(quick_run):
    run = shearcell.load(quick_run)
    s, obs = run.summary, run.observables
    measured = obs.measured()
    assert measured.sum() >= 10
    assert np.all(np.diff(obs.strain) >= 0)
    assert np.all(np.diff(obs.strain[measured]) > 0)
    # Rows hold equal numbers of stress samples, so the mean of the measured rows is the window's
    # mean up to the rows that straddle its ends.
    stress = obs.stress[measured]
    assert stress.shape[1:] == (2, 2)
    sxy, syy = stress[:, 0, 1].mean(), stress[:, 1, 1].mean()
    assert -sxy / syy == pytest.approx(s["effective_friction"], rel=0.02)
    assert syy == pytest.approx(s["pressure_ratio"], rel=0.02)
    assert obs.packing_fraction[measured].mean() == pytest.approx(s["packing_fraction"], rel=1e-3)
    assert obs.cell_height[measured].mean() == pytest.approx(s["cell_height"], rel=1e-3)
    assert obs.strain[measured][0] == pytest.approx(s["strain_steady"], abs=0.05)
    assert obs["strain"] is obs.strain


def test_frames_span_the_window_in_id_order(quick_run):
    run = shearcell.load(quick_run)
    s, f = run.summary, run.frames
    n = s["grains"]
    # Frames every 0.25 strain from the window's start, the last at least half an interval before
    # its end.
    assert len(f) == int(np.floor(run.config["run"]["measure_strain"] / 0.25 - 0.5)) + 1
    assert f.positions.shape == (len(f), n, 2) and f.velocities.shape == (len(f), n, 2)
    assert f.displacement_y.shape == (len(f), n)
    assert np.array_equal(f.id, np.arange(n))
    assert np.all(f.box[:, 0] == s["cell_length"])
    assert np.all((f.offset >= 0) & (f.offset < f.box[:, 0]))
    assert np.all((f.positions >= 0) & (f.positions <= f.box[:, None, :]))
    assert f.strain[0] == pytest.approx(s["strain_steady"], abs=1e-3)
    assert np.diff(f.strain) == pytest.approx(0.25, abs=1e-3)
    # Mean packing of the frames, from the diameters and the boxes, against the window's mean.
    area = np.pi / 4 * np.sum(f.diameter ** 2)
    assert np.mean(area / (f.box[:, 0] * f.box[:, 1])) == pytest.approx(s["packing_fraction"],
                                                                        rel=0.01)


def test_msd_curve_gives_the_summary_diffusivity(quick_run):
    run = shearcell.load(quick_run)
    s = run.summary
    strain = run.msd_lag_time * s["shear_rate"]
    fitted = (strain > s["msd_fit_from_strain"]) & (strain <= s["msd_fit_until_strain"] + 1e-12)
    assert fitted.sum() >= 2
    slope, _ = np.polyfit(run.msd_lag_time[fitted], run.msd[fitted], 1)
    assert slope / 2 == pytest.approx(s["diffusivity"], rel=1e-9)
    assert run.attributes["msd/value"]["diffusivity_t_i_over_d2"] == pytest.approx(s["diffusivity"])


def test_pair_correlation_gives_the_summary_vortex_size(quick_run):
    run = shearcell.load(quick_run)
    s = run.summary
    r, g = run.pair_correlation_r, run.pair_correlation_g
    self_g = run.attributes["pair_correlation/g"]["self_g"]
    d = run.units["length"]
    size = (np.sum((r + d) * g) + d * self_g) / (np.sum(g) + self_g)
    assert size == pytest.approx(s["vortex_size"], rel=1e-12)
    same, all_pairs = run.pair_correlation_same_vortex_pairs, run.pair_correlation_all_pairs
    expected = np.divide(same, all_pairs, out=np.zeros_like(same), where=all_pairs > 0)
    assert np.allclose(g, expected, rtol=1e-15, atol=0)


def test_vortex_labels_give_the_summary_fraction(quick_run):
    run = shearcell.load(quick_run)
    s, v = run.summary, run.vortices
    assert v.labels.shape == (s["vortex_snapshots"], s["grains"])
    assert np.mean(v.labels >= 0) == pytest.approx(s["vortex_fraction_of_grains"], rel=1e-12)
    assert v.labels.min() >= -1
    # Every snapshot was taken at a saved frame, at that frame's step.
    assert np.all(v.frames >= 0)
    assert np.array_equal(run.frames.step[v.frames], v.steps)
    histogram = v.size_histogram
    assert np.sum(histogram) / s["vortex_snapshots"] == pytest.approx(s["vortex_count"], rel=1e-12)


def test_strings_are_str(quick_run):
    run = shearcell.load(quick_run)
    for path, attributes in run.attributes.items():
        for key, value in attributes.items():
            assert not isinstance(value, bytes), (path, key)
    assert isinstance(run.attributes["vortices/labels"]["definition"], str)
    assert run.attributes["pair_correlation/g"]["self_pairs"] == "counted"
    assert isinstance(run.summary["vortex_jamming_threshold"], str)


def test_load_refuses_a_directory_without_a_run(tmp_path):
    with pytest.raises(FileNotFoundError, match="holds no run"):
        shearcell.load(tmp_path)


def test_load_a_run_without_frames_or_vortices(tmp_path):
    from conftest import QUICK_RUN_SETTINGS, ROOT, run_engine
    out = tmp_path / "run"
    settings = [s for s in QUICK_RUN_SETTINGS if not s.startswith("output.frame_interval")]
    settings += ["output.frame_interval=0", "analysis.vortices=false"]
    r = run_engine("run", str(ROOT / "configs" / "quick.toml"), "--out", str(out), "--quiet",
                   *[a for s in settings for a in ("--set", s)])
    assert r.returncode == 0, r.stderr
    run = shearcell.load(out)
    assert run.frames is None and run.vortices is None and run.pair_correlation_g is None
    assert run.msd is not None and len(run.msd) == len(run.msd_lag_time)
    assert run.observables.measured().any()
    with pytest.raises(ValueError, match="no vortex labels"):
        run.frame_of_snapshot(0)


def test_import_and_load_work_without_the_extension(quick_run, tmp_path):
    # A copy of the package away from the tree and its build: no _core anywhere.
    import shutil
    import subprocess
    import sys
    from conftest import ROOT
    shutil.copytree(ROOT / "python" / "shearcell", tmp_path / "shearcell",
                    ignore=shutil.ignore_patterns("_core*", "__pycache__"))
    script = (
        "import pathlib, sys\n"  # an installed shearcell (a venv's) would lend its _core
        "sys.path = [p for p in sys.path if not any(pathlib.Path(p or '.').glob('shearcell/_core*'))]\n"
        "import shearcell, numpy as np\n"
        f"run = shearcell.load({str(quick_run)!r})\n"
        "print(run.summary['grains'], run.frames.positions.shape[1])\n"
        "try:\n"
        "    shearcell.periodic_delaunay(np.random.rand(10, 2), (1, 1))\n"
        "except shearcell.ExtensionMissing as missing:\n"
        "    print('missing:', missing)\n")
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                       cwd=tmp_path, env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    grains, in_frames = r.stdout.splitlines()[0].split()
    assert grains == in_frames
    assert "missing: shearcell._core (the compiled analyses) is not built" in r.stdout
    assert "--target shearcell_python_core" in r.stdout
