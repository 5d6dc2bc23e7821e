"""Builds shearcell._core for `pip install --no-build-isolation ./python` (pyproject.toml).

The sources are the engine's own (src/analysis, kernels/predicates.cpp) found one level up, so the
package installs only from a source tree. The flags are those of the engine's CMake build that
decide the rounding: -O3, C++20 and the host's SIMD level (-march=native, which lets GCC contract
a * b + c into FMA in C++ as in the engine; SHEARCELL_PORTABLE=1 in the environment leaves it out,
as the portable preset does), and for the exact predicates alone -ffp-contract=off -fno-fast-math
(their error-free transformations need them). OpenMP for g(r) and the MSD, whose sums are integer
or in a fixed order, so the thread count changes nothing. With these flags the module gives the
engine's results bit for bit (python/tests).
"""

import os
from pathlib import Path

from pybind11.setup_helpers import Pybind11Extension, build_ext
from setuptools import setup

PACKAGE_ROOT = Path(__file__).resolve().parent
TREE = PACKAGE_ROOT.parent
analysis_sources = sorted((TREE / "src" / "analysis").glob("*.cpp"))
predicates = TREE / "kernels" / "predicates.cpp"
if not analysis_sources or not predicates.is_file():
    raise SystemExit(f"setup.py: the engine's sources are not at {TREE} (src/analysis, kernels): "
                     "install from a shearcell source tree")

common_flags = ["-O3", "-DNDEBUG", "-fopenmp"]
if os.environ.get("SHEARCELL_PORTABLE") != "1":
    common_flags.append("-march=native")


def relative(path: Path) -> str:
    """setuptools takes only paths relative to setup.py's directory (pip runs it from there)."""
    return os.path.relpath(path, PACKAGE_ROOT)


class BuildCore(build_ext):
    """Compiles the predicates with their own flags first and links them in as objects."""

    def build_extension(self, ext):
        os.makedirs(self.build_temp, exist_ok=True)  # the objects' paths pass through it ("..")
        ext.extra_objects = self.compiler.compile(
            [relative(predicates)], output_dir=self.build_temp, include_dirs=[str(TREE)],
            extra_postargs=["-std=c++20"] + common_flags + ["-ffp-contract=off", "-fno-fast-math"])
        super().build_extension(ext)


core = Pybind11Extension(
    "shearcell._core",
    [relative(PACKAGE_ROOT / "bindings" / "core_module.cpp")]
    + [relative(p) for p in analysis_sources],
    include_dirs=[str(TREE)],
    cxx_std=20,
    extra_compile_args=common_flags,
    extra_link_args=["-fopenmp"],
)

setup(ext_modules=[core], cmdclass={"build_ext": BuildCore})
