"""shearcell from Python: the outputs of a run as numpy arrays (``load``), and the engine's
analyses on any 2D trajectory (``periodic_delaunay``, ``vortices``, ``find_vortices``,
``pair_correlation``, ``vortex_size``, ``msd``), computed by the same C++ code the engine runs.

``load`` needs h5py and numpy only; the analyses need the compiled module ``shearcell._core``,
imported on first use (see ``shearcell._extension`` for where it is looked for and how to build it).
"""

from .analysis import (JAMMING_THRESHOLDS, PAIR_DISTANCES, PAIR_WEIGHTS, Msd, PairCorrelation,
                       Triangulation, VortexSnapshot, find_vortices, msd, pair_correlation,
                       periodic_delaunay, vortex_size, vortices)
from ._extension import ExtensionMissing, core
from .run import Frames, Observables, Run, VortexLabels, load

__all__ = [
    "load", "Run", "Frames", "Observables", "VortexLabels",
    "periodic_delaunay", "find_vortices", "vortices", "pair_correlation", "vortex_size", "msd",
    "Triangulation", "VortexSnapshot", "PairCorrelation", "Msd",
    "JAMMING_THRESHOLDS", "PAIR_WEIGHTS", "PAIR_DISTANCES", "ExtensionMissing", "core",
]
