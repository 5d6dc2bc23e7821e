"""Finds the compiled module shearcell._core (the engine's analyses through pybind11).

The pure-Python parts of the package (``load``) never need it; the analysis functions import it on
first use. It is looked for, in this order:

1. installed inside the package (``pip install --no-build-isolation ./python`` builds it there);
2. a ``shearcell/`` directory in any other ``sys.path`` entry
   (``PYTHONPATH=python:build/release/python``);
3. the tree's own CMake build, ``build/<preset>/python/shearcell/`` for the presets release,
   portable and debug (the sanitize and fuzz presets do not build it), found from this file's
   place in the source tree, so that ``PYTHONPATH=python`` alone works once
   ``cmake --build --preset release`` has built the target ``shearcell_python_core``.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import ModuleType

_PACKAGE_DIR = Path(__file__).resolve().parent
_TREE_BUILD_DIR = _PACKAGE_DIR.parents[1] / "build"
_PRESETS = ("release", "portable", "debug")

_core: ModuleType | None = None


class ExtensionMissing(ImportError):
    """The compiled module is not built: the message says how to build it."""


def _candidate_dirs() -> list[Path]:
    dirs = []
    for entry in sys.path:
        candidate = Path(entry or ".").resolve() / "shearcell"
        if candidate != _PACKAGE_DIR and candidate.is_dir():
            dirs.append(candidate)
    dirs += [_TREE_BUILD_DIR / preset / "python" / "shearcell" for preset in _PRESETS]
    return dirs


def core() -> ModuleType:
    """The module shearcell._core, imported once; ExtensionMissing when it is not built."""
    global _core
    if _core is not None:
        return _core
    package = sys.modules["shearcell"]
    try:
        _core = importlib.import_module("shearcell._core")
        return _core
    except ImportError:
        pass
    for directory in _candidate_dirs():
        if any(directory.glob("_core*.so")):
            package.__path__.append(str(directory))
            _core = importlib.import_module("shearcell._core")
            return _core
    raise ExtensionMissing(
        "shearcell._core (the compiled analyses) is not built. Build it in the source tree with\n"
        "  cmake --preset release && cmake --build --preset release --target shearcell_python_core\n"
        "(needs the Debian packages pybind11-dev and python3-pybind11), or install the package with\n"
        "  /usr/bin/python3 -m pip install --no-build-isolation ./python\n"
        "shearcell.load() works without it.")
