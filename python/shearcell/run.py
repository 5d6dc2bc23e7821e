"""``load(DIR)``: a run directory written by ``shearcell run`` as numpy arrays (h5py, no extension
needed). The layout read is INTERFACE.md's "What a run writes in DIR".

Units are the user's, those of the run's config: lengths in the unit of ``grains.diameter``,
times in the unit in which t_i = d sqrt(rho / P) (``grains.density``, ``flow.pressure``), stresses
in the unit of ``flow.pressure``. ``Run.units`` gives the engine's internal units (d, t_i, P, the
velocity d / t_i) in these user units, so ``positions / run.units["length"]`` is in mean diameters.
The dimensionless summary keys (``summary.json``) are as INTERFACE.md states them.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

# Observables stored at the frames rather than at the observable rows.
_FRAME_OBSERVABLES = ("frame_displacement_y",)


def _text(value) -> str:
    """An HDF5 string attribute or dataset value as str (h5py hands out bytes for some)."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.dtype.kind in "SO" and value.shape == ():
        return _text(value[()])
    return str(value)


def _attributes(dataset) -> dict:
    out = {}
    for key, value in dataset.attrs.items():
        if isinstance(value, (bytes, str)) or (isinstance(value, np.ndarray) and value.dtype.kind in "SO"):
            out[key] = _text(value) if np.ndim(value) == 0 else [_text(v) for v in value]
        elif np.ndim(value) == 0:
            out[key] = value.item() if hasattr(value, "item") else value
        else:
            out[key] = np.asarray(value)
    return out


@dataclass
class Observables:
    """The ``/observables`` time series on the rows' common axis (one row per
    ``output.observable_interval`` contact durations, each the mean of its stress samples).

    strain (the shear strain, dimensionless) is the axis; step, time (user time); phase (0 prepare,
    1 steady, 2 measure); cell_height, offset (user length); stress (T, 2, 2) [[xx, xy], [yx, yy]]
    (user stress, compression positive); packing_fraction; coordination (touching pairs per grain
    x 2); kinetic_energy (fluctuating, per grain, user stress x length^2). ``values`` holds every
    series by its name in run.h5, these included.
    """

    strain: np.ndarray
    step: np.ndarray
    time: np.ndarray
    values: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    def __getattr__(self, name: str) -> np.ndarray:
        values = self.__dict__.get("values", {})
        if name in values:
            return values[name]
        raise AttributeError(name)

    def measured(self) -> np.ndarray:
        """The boolean mask of the rows of the measured window (phase 2)."""
        return self.values["phase"] == 2


@dataclass
class Frames:
    """The saved frames (``/particles/grains``), grains in id order.

    step (T,), time (T,) in user time, strain (T,) (the observable strain interpolated at each
    frame's step), box (T, 2) = (L, H) and offset (T,) in user length: the Lees-Edwards cell of
    each frame, the image above shifted by offset; positions, velocities (T, N, 2) in user length and
    length / time (full-step, lab frame); angular_velocity (T, N) in 1 / user time;
    displacement_y (T, N) each grain's own accumulated y motion (user length, no jumps at the
    boundary: what the MSD is computed from); diameter (N,) in user length; id (N,).
    """

    step: np.ndarray
    time: np.ndarray
    strain: np.ndarray
    box: np.ndarray
    offset: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    angular_velocity: np.ndarray
    displacement_y: np.ndarray | None
    diameter: np.ndarray
    id: np.ndarray

    def __len__(self) -> int:
        return len(self.step)


@dataclass
class VortexLabels:
    """``/analysis/vortices``: labels (S, N) per snapshot and grain in id order, the label of the
    largest vortex holding it (0 the largest), -1 outside any vortex; steps (S,) each snapshot's step;
    frames (S,) its index among the saved frames, -1 when it is none; size_histogram[s]: vortices of
    s grains over all snapshots."""

    labels: np.ndarray
    steps: np.ndarray
    frames: np.ndarray
    size_histogram: np.ndarray | None


@dataclass
class Run:
    """A run directory: ``summary`` (summary.json as a dict), ``config`` (config.toml, every key
    resolved), ``units`` (the engine's units d, t_i, P and d / t_i in user units), the observables,
    the frames (None when none were saved), the MSD curve (``msd_lag_time`` in user time,
    ``msd`` in user length^2), g(r) (``pair_correlation_r`` in user length, ``pair_correlation_g``
    and the pair counts) and the vortex labels; ``attributes`` holds each /analysis dataset's
    attributes (definitions, units) by path."""

    directory: Path
    summary: dict
    config: dict
    units: dict[str, float]
    observables: Observables | None
    frames: Frames | None
    msd_lag_time: np.ndarray | None = None
    msd: np.ndarray | None = None
    pair_correlation_r: np.ndarray | None = None
    pair_correlation_g: np.ndarray | None = None
    pair_correlation_all_pairs: np.ndarray | None = None
    pair_correlation_same_vortex_pairs: np.ndarray | None = None
    vortices: VortexLabels | None = None
    attributes: dict[str, dict] = field(default_factory=dict)

    def frame_of_snapshot(self, snapshot: int) -> int:
        """The index among the frames of vortex snapshot ``snapshot``; ValueError if it is none."""
        if self.vortices is None:
            raise ValueError("this run has no vortex labels (analysis.vortices was false)")
        frame = int(self.vortices.frames[snapshot])
        if frame < 0:
            raise ValueError(f"snapshot {snapshot} was taken at a step without a saved frame")
        return frame


def _series(group) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return group["step"][()], group["time"][()], group["value"][()]


def _units(config: dict) -> dict[str, float]:
    grains, flow = config.get("grains", {}), config.get("flow", {})
    length = float(grains.get("diameter", 1.0))
    density = float(grains.get("density", 1.0))
    pressure = float(flow.get("pressure", 1.0))
    time = length * math.sqrt(density / pressure)
    return {"length": length, "time": time, "stress": pressure, "velocity": length / time}


def _read_observables(h5) -> Observables | None:
    if "observables" not in h5:
        return None
    values, step, time = {}, None, None
    for name, group in h5["observables"].items():
        if name in _FRAME_OBSERVABLES or not isinstance(group, h5py.Group) or "value" not in group:
            continue
        s, t, v = _series(group)
        if step is None:
            step, time = s, t
        elif len(s) != len(step):
            continue  # a series on another axis is read by name from run.h5, not here
        values[name] = v.reshape(len(s), 2, 2) if name == "stress" else v
    if step is None or "strain" not in values:
        return None
    return Observables(strain=values["strain"], step=step, time=time, values=values)


def _read_frames(h5, observables: Observables | None) -> Frames | None:
    grains = h5["particles/grains"]
    if "position" not in grains or len(grains["position/step"]) == 0:
        return None
    step, time, positions = _series(grains["position"])
    velocities = grains["velocity/value"][()]
    angular = grains["angular_velocity/value"][()]
    edges = grains["box/edges/value"][()].reshape(len(step), 2, 2)  # [[L, 0], [offset, H]]
    box = np.stack([edges[:, 0, 0], edges[:, 1, 1]], axis=1)
    offset = edges[:, 1, 0]
    displacement = None
    if "observables/frame_displacement_y" in h5:
        displacement = h5["observables/frame_displacement_y/value"][()]
    if observables is not None and len(observables.step) > 1:
        strain = np.interp(step, observables.step, observables.strain)
    else:
        strain = np.full(len(step), np.nan)
    return Frames(step=step, time=time, strain=strain, box=box, offset=offset,
                  positions=positions, velocities=velocities, angular_velocity=angular,
                  displacement_y=displacement, diameter=grains["diameter"][()],
                  id=grains["id"][()])


def load(directory, offline: bool = False) -> Run:
    """Reads the run in ``directory`` (summary.json, config.toml, run.h5; each optional but run.h5
    or summary.json must be there). Strings come out as str. With ``offline=True`` the analysis
    results are those ``shearcell analyze DIR`` wrote beside the run's own: the summary is
    summary.json updated with analysis.json, the arrays come from ``/analysis/offline``."""
    directory = Path(directory)
    summary_path, config_path, h5_path = (directory / n for n in ("summary.json", "config.toml", "run.h5"))
    offline_path = directory / "analysis.json"
    if offline and not offline_path.is_file():
        raise FileNotFoundError(f"load: {directory} holds no analysis.json (run `shearcell analyze` on it)")
    if not directory.is_dir():
        raise FileNotFoundError(f"load: {directory} is not a directory")
    if not summary_path.is_file() and not h5_path.is_file():
        raise FileNotFoundError(f"load: {directory} holds no run (neither summary.json nor run.h5)")
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    if offline:
        summary.update(json.loads(offline_path.read_text()))
    config = tomllib.loads(config_path.read_text()) if config_path.is_file() else {}
    run = Run(directory=directory, summary=summary, config=config, units=_units(config),
              observables=None, frames=None)
    if not h5_path.is_file():
        return run
    with h5py.File(h5_path, "r") as h5:
        run.observables = _read_observables(h5)
        run.frames = _read_frames(h5, run.observables)
        analysis = h5.get("analysis/offline" if offline else "analysis")
        if analysis is None:
            return run

        def read(path):
            if path not in analysis:
                return None
            run.attributes[path] = _attributes(analysis[path])
            return analysis[path][()]

        run.msd_lag_time = read("msd/lag_time")
        run.msd = read("msd/value")
        run.pair_correlation_r = read("pair_correlation/r")
        run.pair_correlation_g = read("pair_correlation/g")
        run.pair_correlation_all_pairs = read("pair_correlation/all_pairs")
        run.pair_correlation_same_vortex_pairs = read("pair_correlation/same_vortex_pairs")
        labels = read("vortices/labels")
        histogram = read("vortices/size_histogram")
        if labels is not None:
            run.vortices = VortexLabels(labels=labels, steps=read("vortices/label_steps"),
                                        frames=read("vortices/label_frames"),
                                        size_histogram=histogram)
    return run
