"""Builds shearcell._core for `pip install --no-build-isolation ./python` (pyproject.toml).

The sources are the engine's own (src/analysis, kernels/predicates.cpp) found one level up, so the
package installs only from a source tree. The flags are those of the CMake build that matter for
the results: C++20 in ISO mode and no FMA contraction (the exact predicates rely on it; the rest of
the analysis is then rounded as in the engine), OpenMP for g(r) and the MSD (integer or fixed-order
sums, so the thread count changes nothing).
"""

from pathlib import Path

from pybind11.setup_helpers import Pybind11Extension, build_ext
from setuptools import setup

PACKAGE_ROOT = Path(__file__).resolve().parent
TREE = PACKAGE_ROOT.parent
analysis_sources = sorted((TREE / "src" / "analysis").glob("*.cpp"))
if not analysis_sources or not (TREE / "kernels" / "predicates.cpp").is_file():
    raise SystemExit(f"setup.py: the engine's sources are not at {TREE} (src/analysis, kernels): "
                     "install from a shearcell source tree")

core = Pybind11Extension(
    "shearcell._core",
    [str(PACKAGE_ROOT / "bindings" / "core_module.cpp")] + [str(p) for p in analysis_sources]
    + [str(TREE / "kernels" / "predicates.cpp")],
    include_dirs=[str(TREE)],
    cxx_std=20,
    extra_compile_args=["-O3", "-DNDEBUG", "-ffp-contract=off", "-fno-fast-math", "-fopenmp"],
    extra_link_args=["-fopenmp"],
)

setup(ext_modules=[core], cmdclass={"build_ext": build_ext})
