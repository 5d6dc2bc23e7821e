"""The bindings (shearcell._core) against the engine on the same frames, and against independent
checks written here in numpy."""

from __future__ import annotations

import numpy as np
import pytest

import shearcell


def snapshot_inputs(run, snapshot):
    """The frame of a vortex snapshot as the engine saw it: positions, velocities (full-step, as the
    online analysis uses), radii, box, offset, and the shear rate in the user's units."""
    f = run.frames
    k = run.frame_of_snapshot(snapshot)
    shear_rate = run.summary["shear_rate"] / run.units["time"]
    return f.positions[k], f.velocities[k], f.diameter / 2, f.box[k], f.offset[k], shear_rate


def vortex_snapshots(run):
    """Every vortex snapshot of the run as pair_correlation takes it, its vortices found again."""
    snapshots = []
    for s in range(len(run.vortices.labels)):
        positions, velocities, radii, box, offset, rate = snapshot_inputs(run, s)
        snapshots.append((positions, box, offset,
                          shearcell.find_vortices(positions, velocities, radii, box, offset, rate)))
    return snapshots


def test_vortex_labels_equal_the_engines_on_every_snapshot(core, quick_run):
    run = shearcell.load(quick_run)
    assert len(run.vortices.labels) == 4
    for s, engine_labels in enumerate(run.vortices.labels):
        labels = shearcell.vortices(*snapshot_inputs(run, s))
        assert labels.dtype == np.int64
        assert np.array_equal(labels, engine_labels), f"snapshot {s}"
        assert labels.max() >= 0  # a snapshot with vortices: the comparison is not between empties


@pytest.mark.parametrize("threshold", ["touching"])
def test_jamming_threshold_option_equals_the_engines(core, reanalysed, threshold):
    run = shearcell.load(reanalysed(f"analysis.jamming_threshold={threshold}"), offline=True)
    assert run.summary["vortex_jamming_threshold"] == threshold
    changed = 0
    for s, engine_labels in enumerate(run.vortices.labels):
        inputs = snapshot_inputs(run, s)
        labels = shearcell.vortices(*inputs, jamming_threshold=threshold)
        assert np.array_equal(labels, engine_labels), f"snapshot {s}"
        changed += not np.array_equal(labels, shearcell.vortices(*inputs))
    assert changed > 0  # the option makes a difference on these frames


def test_pair_correlation_over_the_snapshots_gives_the_engines_vortex_size(core, quick_run):
    run = shearcell.load(quick_run)
    snapshots = vortex_snapshots(run)
    g = shearcell.pair_correlation(snapshots, r_max=0.49 * min(run.frames.box[0]),
                                   expected_snapshots=run.config["analysis"]["snapshots"])
    assert g.snapshots == 4
    assert np.array_equal(g.g, run.pair_correlation_g)
    assert np.array_equal(g.all_pairs, run.pair_correlation_all_pairs)
    assert g.vortex_size == run.summary["vortex_size"]
    assert shearcell.vortex_size(g.r, g.g, g.self_g) == g.vortex_size


def test_counted_far_pairs_give_the_counted_all_pairs(core, quick_run):
    # Beyond exact_pairs_within the default holds the even count of each cell; "counted" counts
    # the pairs themselves, and the near bins are the same either way.
    run = shearcell.load(quick_run)
    snapshots = vortex_snapshots(run)
    even = shearcell.pair_correlation(snapshots, exact_pairs_within=3.0)
    counted = shearcell.pair_correlation(snapshots, exact_pairs_within=3.0, far_pairs="counted")
    near = even.r < 3.0 - 1e-9
    assert np.array_equal(even.all_pairs[near], counted.all_pairs[near])
    far_even, far_counted = even.all_pairs[~near], counted.all_pairs[~near]
    assert not np.array_equal(far_even, far_counted)  # the even count, not integers
    assert abs(far_even.sum() / far_counted.sum() - 1) < 0.05  # a dense packing is nearly even
    assert np.array_equal(even.same_vortex_pairs, counted.same_vortex_pairs)


def test_msd_of_the_frames_equals_the_engines_offline_msd(core, reanalysed):
    run = shearcell.load(reanalysed("analysis.vortices=false"), offline=True)
    assert run.summary["analysis_source"].endswith("MSD")
    s = run.summary
    interval = run.config["output"]["frame_interval"] / s["shear_rate"]
    result = shearcell.msd(run.frames.displacement_y, interval, s["shear_rate"],
                           fit_from=run.config["analysis"]["fit_from"],
                           window_length=run.config["run"]["measure_strain"] / s["shear_rate"])
    assert np.array_equal(result.lag_time, run.msd_lag_time)
    assert np.array_equal(result.msd, run.msd)
    assert result.diffusivity == s["diffusivity"]
    assert result.diffusivity_err == s["diffusivity_err"]


def test_msd_of_a_random_walk(core):
    # Independent: unit-variance steps every interval give <dy^2> = lag / interval.
    rng = np.random.default_rng(7)
    steps = rng.standard_normal((2001, 3000))
    steps[0] = 0
    result = shearcell.msd(np.cumsum(steps, axis=0), 1.0, 1.0, fit_from=5.0)
    assert result.msd == pytest.approx(result.lag_time, rel=0.1)
    assert result.diffusivity == pytest.approx(0.5, rel=0.05)


def circumcircle(a, b, c):
    d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    ux = ((a @ a) * (b[1] - c[1]) + (b @ b) * (c[1] - a[1]) + (c @ c) * (a[1] - b[1])) / d
    uy = ((a @ a) * (c[0] - b[0]) + (b @ b) * (a[0] - c[0]) + (c @ c) * (b[0] - a[0])) / d
    centre = np.array([ux, uy])
    return centre, np.linalg.norm(a - centre)


def nearest_image(box, offset, origin, point):
    """The Lees-Edwards image of `point` nearest to `origin` (valid for short edges)."""
    length, height = box
    k = np.round((point[1] - origin[1]) / height)
    shifted = point - np.array([k * offset, k * height])
    shifted[0] -= length * np.round((shifted[0] - origin[0]) / length)
    return shifted


def test_periodic_delaunay_has_empty_circumcircles(core):
    rng = np.random.default_rng(3)
    n, box, offset = 120, (9.0, 7.0), 2.3
    points = rng.random((n, 2)) * box
    t = shearcell.periodic_delaunay(points, box, offset)
    assert t.triangles.shape == (2 * n, 3)
    # Every image of every point within three cells, against every circumdisk.
    images = np.concatenate([points + [i * box[0] + j * offset, j * box[1]]
                             for i in range(-3, 4) for j in range(-1, 2)])
    for a, b, c in t.triangles:
        pa = points[a]
        pb, pc = nearest_image(box, offset, pa, points[b]), nearest_image(box, offset, pa, points[c])
        cross = (pb - pa)[0] * (pc - pa)[1] - (pb - pa)[1] * (pc - pa)[0]
        assert cross > 0  # counter-clockwise
        centre, radius = circumcircle(pa, pb, pc)
        distance = np.linalg.norm(images - centre, axis=1)
        assert np.all(distance > radius * (1 - 1e-9)), (a, b, c)
    # Each edge of the periodic triangulation borders two triangles, each across the other.
    for tri, across in enumerate(t.neighbors):
        for k in range(3):
            assert tri in t.neighbors[across[k]]


def test_periodic_delaunay_wraps_points_through_their_images(core):
    rng = np.random.default_rng(5)
    box, offset = (8.0, 6.0), 1.7
    points = rng.random((60, 2)) * box
    moved = points + [0.0, box[1]]  # the images above: x shifted by the offset
    moved[:, 0] += offset
    inside = shearcell.periodic_delaunay(points, box, offset)
    outside = shearcell.periodic_delaunay(moved, box, offset)
    assert {tuple(sorted(t)) for t in inside.triangles} == {tuple(sorted(t)) for t in outside.triangles}


def test_vortices_follow_the_jamming_rule(core, quick_run):
    # Independent reading of one snapshot: edge normal velocities, threshold and jammed triangles
    # recomputed here from the triangles the bindings return.
    run = shearcell.load(quick_run)
    positions, velocities, radii, box, offset, rate = snapshot_inputs(run, 0)
    found = shearcell.find_vortices(positions, velocities, radii, box, offset, rate)
    height = box[1]
    edges = {}
    for a, b, c in found.triangles:
        for i, j in ((a, b), (b, c), (c, a)):
            key = (min(i, j), max(i, j))
            k = np.round((positions[key[1], 1] - positions[key[0], 1]) / height)
            r = nearest_image(box, offset, positions[key[0]], positions[key[1]]) - positions[key[0]]
            dv = velocities[key[1]] - velocities[key[0]] - [k * rate * height, 0.0]
            edges[key] = abs(dv @ r) / np.linalg.norm(r)
    assert len(edges) == found.edge_count == 3 * len(positions)
    threshold = np.mean(list(edges.values()))
    assert found.threshold == pytest.approx(threshold, rel=1e-12)
    for (a, b, c), label in zip(found.triangles, found.triangle_labels):
        jammed = all(edges[(min(i, j), max(i, j))] < threshold for i, j in ((a, b), (b, c), (c, a)))
        assert jammed == (label >= 0)
    in_vortex = np.zeros(len(positions), bool)
    in_vortex[np.concatenate(found.sets)] = True
    assert np.array_equal(in_vortex, found.labels >= 0)
    assert list(found.sizes) == sorted(found.sizes, reverse=True)


def test_bad_options_name_the_option(core):
    points = np.random.default_rng(1).random((20, 2)) * 5
    with pytest.raises(ValueError, match="jamming_threshold: 'contacts' is not one of"):
        shearcell.vortices(points, points, None, (5, 5), jamming_threshold="contacts")
    with pytest.raises(ValueError, match="radii"):
        shearcell.vortices(points, points, None, (5, 5), jamming_threshold="touching")
    with pytest.raises(ValueError, match="pair_weight"):
        shearcell.pair_correlation([(points, (5, 5), 0.0, [])], pair_weight="mass")
    with pytest.raises(ValueError, match="far_pairs: 'sampled' is not one of"):
        shearcell.pair_correlation([(points, (5, 5), 0.0, [])], far_pairs="sampled")
    with pytest.raises(ValueError, match="points: expected shape"):
        shearcell.periodic_delaunay(points[:, 0], (5, 5))


@pytest.mark.parametrize("weight,distance", [("count", "centres"), ("probability", "contact")])
def test_pair_options_give_the_engines_readings(core, quick_run, tmp_path, weight, distance):
    import json
    from conftest import run_engine
    summary_path = tmp_path / "reading.json"
    r = run_engine("analyze", str(quick_run), "--quiet", "--summary", str(summary_path),
                   "--set", f"analysis.pair_weight={weight}",
                   "--set", f"analysis.pair_distance={distance}")
    assert r.returncode == 0, r.stderr
    engine = json.loads(summary_path.read_text())
    run = shearcell.load(quick_run)
    snapshots = vortex_snapshots(run)
    g = shearcell.pair_correlation(snapshots, r_max=0.49 * min(run.frames.box[0]),
                                   expected_snapshots=run.config["analysis"]["snapshots"],
                                   pair_weight=weight, pair_distance=distance)
    assert g.vortex_size == engine["vortex_size"]
    assert np.array_equal([g.vortex_size_err], [engine["vortex_size_err"]], equal_nan=True)
    assert g.vortex_size != run.summary["vortex_size"]  # the reading changes l
