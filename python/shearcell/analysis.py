"""The engine's analyses on any 2D trajectory: the same C++ code the run calls (src/analysis),
through the compiled module shearcell._core.

Geometry: a bi-periodic Lees-Edwards cell of length L (x, along the flow) and height H (y), the
image above shifted by ``offset`` in x and moving ``shear_rate * H`` faster in x. A plain periodic
box is ``offset = 0, shear_rate = 0``; a LAMMPS triclinic box is L = lx, H = ly, offset = xy.
Positions outside [0, L] x [0, H] are brought in through their images (x by the offset and v_x by
``shear_rate * H`` per period in y); positions inside are used as they are, bit for bit.

Units: any consistent units. ``periodic_delaunay``, ``vortices`` and ``msd`` are free of a length
scale; ``pair_correlation`` and ``vortex_size`` bin and weigh distances in mean diameters, so they
take ``diameter`` (the mean grain diameter in the units of the positions) and return lengths in the
units of the positions.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Sequence

import numpy as np

from ._extension import core

JAMMING_THRESHOLDS = ("all_edges", "touching")
PAIR_WEIGHTS = ("probability", "count")
PAIR_DISTANCES = ("centres", "contact")


def _choice(name: str, value: str, allowed: Sequence[str]) -> str:
    if value not in allowed:
        raise ValueError(f"{name}: {value!r} is not one of {', '.join(map(repr, allowed))}")
    return value


def _box(box) -> tuple[float, float]:
    length, height = (float(v) for v in np.asarray(box, dtype=float).reshape(2))
    return length, height


def _points(name: str, values) -> np.ndarray:
    array = np.ascontiguousarray(values, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name}: expected shape (N, 2), got {array.shape}")
    return array


@dataclass
class Triangulation:
    """The Delaunay triangulation of a periodic frame: each periodic triangle once.

    triangles: (2N, 3) grain indices, counter-clockwise in the unwrapped plane.
    neighbors: (2N, 3) ``neighbors[t, k]`` is the triangle across the edge opposite vertex k of t.
    margin: the ghost margin the frame needed (length units of the positions).
    """

    triangles: np.ndarray
    neighbors: np.ndarray
    margin: float


def periodic_delaunay(points, box, offset: float = 0.0) -> Triangulation:
    """Delaunay triangulation of N distinct points in the Lees-Edwards cell ``box = (L, H)`` with
    the image above shifted by ``offset``: exact predicates, 2N triangles (engine: PeriodicDelaunay)."""
    length, height = _box(box)
    r = core().periodic_delaunay(_points("points", points), length, height, float(offset))
    return Triangulation(r["triangles"], r["neighbors"], float(r["margin"]))


@dataclass
class VortexSnapshot:
    """The vortices of one frame (engine: VortexDetector).

    labels: (N,) per grain the label of the largest vortex holding it (0 the largest, by size then
        by sorted grain list), -1 outside any vortex.
    sets: the grains of each vortex, by label, ascending; a grain where two vortices touch is in both.
    threshold: the jamming threshold, the mean relative normal velocity (velocity units) over all
        Delaunay edges ("all_edges") or over the touching ones ("touching").
    triangles, triangle_labels: the Delaunay triangles (2N, 3) and each one's vortex label (-1: not
        jammed).
    """

    labels: np.ndarray
    sets: list[np.ndarray]
    threshold: float
    triangles: np.ndarray
    triangle_labels: np.ndarray
    edge_count: int
    jammed_count: int
    vortex_offsets: np.ndarray = field(repr=False)
    vortex_grains: np.ndarray = field(repr=False)

    @property
    def sizes(self) -> np.ndarray:
        """Grains per vortex, by label (descending)."""
        return np.diff(self.vortex_offsets)


def find_vortices(positions, velocities, radii, box, offset: float = 0.0, shear_rate: float = 0.0,
                  *, jamming_threshold: str = "all_edges") -> VortexSnapshot:
    """The granular vortices of one frame (Kharel & Rognon): Delaunay triangles whose three edges
    all have a relative normal velocity below the threshold are jammed; jammed triangles sharing an
    edge form one vortex.

    positions, velocities: (N, 2), lab-frame velocities (the streaming profile included).
    radii: (N,) grain radii, read only for ``jamming_threshold="touching"`` (may be None otherwise).
    box: (L, H); offset: x shift of the image above; shear_rate: gamma_dot, so that a pair across
    the y boundary sees the image's velocity shift gamma_dot H.
    jamming_threshold: "all_edges" (default, as the engine's ``analysis.jamming_threshold``) or
    "touching".
    """
    _choice("jamming_threshold", jamming_threshold, JAMMING_THRESHOLDS)
    length, height = _box(box)
    positions = _points("positions", positions)
    velocities = _points("velocities", velocities)
    if radii is None:
        if jamming_threshold == "touching":
            raise ValueError("radii: required for jamming_threshold='touching'")
        radii = np.zeros(len(positions))
    radii = np.ascontiguousarray(radii, dtype=np.float64)
    r = core().detect_vortices(positions, velocities, radii, length, height, float(offset),
                               float(shear_rate), jamming_threshold)
    offsets = r["vortex_offsets"].astype(np.int64)
    grains = r["vortex_grains"].astype(np.int64)
    sets = [grains[offsets[v]:offsets[v + 1]] for v in range(max(len(offsets) - 1, 0))]
    return VortexSnapshot(labels=r["labels"].astype(np.int64), sets=sets,
                          threshold=float(r["threshold"]), triangles=r["triangles"],
                          triangle_labels=r["triangle_labels"], edge_count=int(r["edge_count"]),
                          jammed_count=int(r["jammed_count"]), vortex_offsets=offsets,
                          vortex_grains=grains)


def vortices(positions, velocities, radii, box, offset: float = 0.0, shear_rate: float = 0.0,
             *, jamming_threshold: str = "all_edges") -> np.ndarray:
    """Per grain its vortex label (0 the largest vortex, -1 none), as the engine writes in
    ``/analysis/vortices/labels``. Arguments as for ``find_vortices``."""
    return find_vortices(positions, velocities, radii, box, offset, shear_rate,
                         jamming_threshold=jamming_threshold).labels


@dataclass
class PairCorrelation:
    """g(r), the probability that two grains a distance r apart are in the same vortex, summed over
    snapshots (engine: PairCorrelationAccumulator), and the vortex size l from it.

    r: bin centres (length units of the positions); g: same / all per bin; all_pairs: the all-pairs
    denominator per bin over all snapshots (as run.h5's pair_correlation/all_pairs: counted near
    contact, the even count or the scaled reference counts beyond); same_vortex_pairs: same-vortex
    pair counts per bin over all snapshots; self_g: the r = 0 bin (grains in a
    vortex over all grains; 0 with self_pairs off); vortex_size, vortex_size_err: l and its standard
    error over snapshot blocks (length units of the positions).
    """

    r: np.ndarray
    g: np.ndarray
    all_pairs: np.ndarray
    same_vortex_pairs: np.ndarray
    self_g: float
    vortex_size: float
    vortex_size_err: float
    block_vortex_size: np.ndarray
    snapshots: int


def pair_correlation(snapshots: Iterable, *, diameter: float = 1.0, r_max: float | None = None,
                     bin_width: float = 0.1, self_pairs: bool = True,
                     pair_weight: str = "probability", pair_distance: str = "centres",
                     expected_snapshots: int | None = None, blocks: int = 10,
                     exact_pairs_within: float = 6.0, near_pair_interval: int = 1,
                     far_pairs: str = "homogeneous",
                     reference_pairs: float = 5e7) -> PairCorrelation:
    """g(r) and l over snapshots, each ``(positions, box, offset, vortices)`` with ``vortices`` a
    VortexSnapshot (or a list of grain-index arrays, one per vortex).

    diameter: the mean grain diameter in the units of the positions (distances are binned in it).
    r_max: the largest distance binned (default 0.49 min(L, H) of the first snapshot, as the engine).
    bin_width (in diameters), self_pairs, pair_weight ("probability" | "count"), pair_distance
    ("centres" | "contact"): as the engine's ``analysis.*`` keys, with their defaults.
    expected_snapshots: sets the snapshot blocks of the standard error (default: the number given).
    exact_pairs_within (in diameters), near_pair_interval, far_pairs ("homogeneous" | "counted"),
    reference_pairs: as the ``analysis.*`` keys of those names: pairs closer than the first are
    counted in every ``near_pair_interval``-th snapshot; beyond, all(r) is the homogeneous count of
    each snapshot's cell, or, with ``far_pairs="counted"``, counted in reference snapshots spread so
    that about ``reference_pairs`` pair distances are computed.
    """
    _choice("far_pairs", far_pairs, ("homogeneous", "counted"))
    _choice("pair_weight", pair_weight, PAIR_WEIGHTS)
    _choice("pair_distance", pair_distance, PAIR_DISTANCES)
    if not diameter > 0:
        raise ValueError(f"diameter: {diameter!r} must be positive")
    snapshots = list(snapshots)
    if not snapshots:
        raise ValueError("snapshots: at least one (positions, box, offset, vortices) is needed")
    first_length, first_height = _box(snapshots[0][1])
    if r_max is None:
        r_max = 0.49 * min(first_length, first_height)
    expected = int(expected_snapshots if expected_snapshots is not None else len(snapshots))
    grains = len(_points("positions", snapshots[0][0]))
    accumulator = core().PairCorrelation(
        float(r_max) / diameter, float(bin_width), bool(self_pairs), pair_weight, pair_distance,
        expected, int(blocks), float(exact_pairs_within),
        int(core().reference_interval(grains, expected, float(reference_pairs))), far_pairs,
        int(near_pair_interval))
    for positions, box, offset, found in snapshots:
        length, height = _box(box)
        sets = found.sets if isinstance(found, VortexSnapshot) else [np.asarray(s) for s in found]
        offsets = np.concatenate(([0], np.cumsum([len(s) for s in sets]))).astype(np.int64)
        grains = (np.concatenate(sets) if sets else np.zeros(0)).astype(np.int64)
        accumulator.add_snapshot(_points("positions", positions) / diameter, length / diameter,
                                 height / diameter, float(offset) / diameter, offsets, grains)
    r = accumulator.result()
    return PairCorrelation(r=r["r"] * diameter, g=r["g"], all_pairs=r["all_pairs"],
                           same_vortex_pairs=r["same_vortex_pairs"], self_g=float(r["self_g"]),
                           vortex_size=float(r["vortex_size"]) * diameter,
                           vortex_size_err=float(r["vortex_size_err"]) * diameter,
                           block_vortex_size=r["block_vortex_size"] * diameter,
                           snapshots=int(r["snapshots"]))


def vortex_size(r, g, self_g: float = 0.0, *, diameter: float = 1.0) -> float:
    """l = (sum_b (r_b + d) g_b + d self_g) / (sum_b g_b + self_g), the engine's default reading
    (NaN when the denominator is 0). r and the result in the units of ``diameter`` (d)."""
    r = np.ascontiguousarray(r, dtype=np.float64) / diameter
    g = np.ascontiguousarray(g, dtype=np.float64)
    return float(core().vortex_size(r, g, float(self_g))) * diameter


@dataclass
class Msd:
    """The transverse mean square displacement <(dy - <dy>)^2>(t) (engine: MsdAccumulator).

    lag_time (time units of sample_interval), msd (squared length units of the displacements),
    count: origin-lag pairs per lag; diffusivity D from msd = 2 D t + c over t shear_rate > fit_from
    up to a block's length, diffusivity_err its block standard error, intercept c,
    diffusivity_through_origin; crossover_strain (t gamma_dot where the log-slope falls through
    1.5) and crossover_msd.
    """

    lag_time: np.ndarray
    msd: np.ndarray
    count: np.ndarray
    diffusivity: float
    diffusivity_err: float
    intercept: float
    diffusivity_through_origin: float
    fit_points: int
    fit_from_time: float
    fit_until_time: float
    block_diffusivity: np.ndarray
    crossover_strain: float
    crossover_msd: float


def msd(displacement_y, sample_interval: float, shear_rate: float, *, fit_from: float = 2.0,
        window_length: float | None = None, max_origins: int = 200, lags_per_decade: int = 10,
        blocks: int = 5) -> Msd:
    """The MSD of a displacement series: ``displacement_y`` (T, N), each grain's accumulated
    (unwrapped) y displacement at T samples ``sample_interval`` apart. shear_rate sets the fit range
    (``fit_from`` is a strain, as ``analysis.fit_from``). window_length: the longest lag and the
    span cut into the error blocks (default the T - 1 intervals; ``shearcell analyze`` uses
    measure_strain / gamma_dot, which its saved frames end half an interval or more before)."""
    series = np.ascontiguousarray(displacement_y, dtype=np.float64)
    if series.ndim != 2 or len(series) < 2:
        raise ValueError(f"displacement_y: expected shape (T, N) with T >= 2, got {series.shape}")
    if window_length is None:
        window_length = (len(series) - 1) * float(sample_interval)
    r = core().mean_square_displacement(series, float(sample_interval), float(window_length),
                                        float(shear_rate), float(fit_from), int(max_origins),
                                        int(lags_per_decade), int(blocks))
    return Msd(**r)
