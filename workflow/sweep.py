"""A sweep: a base scene, config keys crossed over lists, and tiers to run the cheap part first.

A sweep file (TOML) holds:

    [sweep]
    base = "../quick.toml"          # the base scene, relative to the sweep file
    [set]                           # config keys given to every point
    "run.measure_strain" = 25.0
    [cross]                         # config keys crossed over their lists, one run per combination
    "flow.inertial_number" = [0.1, 0.01]
    "run.seed" = [1, 2]
    [tiers.first]                   # optional; a point belongs to the first tier it matches
    "flow.inertial_number" = {min = 0.01}
    [cost]                          # optional: the cost model's rates (particle-steps/s per thread)

Every config key and value is checked by the engine itself (`shearcell check`), so the sweep
accepts exactly what `shearcell run --set` accepts.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path
from typing import Any

# Short names for the point directories; other keys use their last component.
SHORT_NAMES = {
    "flow.inertial_number": "I",
    "cell.height": "H",
    "contact.friction": "mu",
    "run.seed": "seed",
}

TOP_LEVEL = {"sweep", "set", "cross", "tiers", "cost", "workflow"}
COST_KEYS = {
    # Particle-steps per second of one thread, frictional and frictionless scenes; measured on the
    # machine of docs/performance.md (single-thread runs side by side, small and mid-size cells).
    "frictional_rate": 3.5e7,
    "frictionless_rate": 5.5e7,
    # Strain the steady-state detection is expected to take, and the preparation time (t_i).
    "transient_strain": 4.0,
    "prepare_time": 60.0,
    # SLURM requests: wall time = margin x estimate + minimum minutes; memory per grain + base.
    "time_margin": 2.0,
    "min_minutes": 10.0,
    "mem_mb_base": 300.0,
    "mem_kb_per_grain": 40.0,
    # Two threads when a point has at least this many grains; fewer run one thread side by side.
    "grains_for_two_threads": 6000.0,
}
WORKFLOW_KEYS = {"max_threads_per_job"}


class SweepError(Exception):
    """A sweep file the workflow refuses: one line naming the key, the value and what is allowed."""


@dataclasses.dataclass
class Point:
    name: str
    values: dict[str, Any]  # the crossed keys' values for this point
    tier: str
    grains: int = 0
    friction: bool = True
    steps_per_strain: float = 0.0
    measure_strain: float = 0.0
    steady_strain: float | None = None
    timestep: float = 0.0
    threads: int = 1
    estimate_seconds: float = 0.0
    runtime_minutes: int = 0
    mem_mb: int = 0

    def overrides(self, sweep: "Sweep") -> list[str]:
        """The --set arguments of this point: the sweep's [set], then its crossed values."""
        merged = dict(sweep.common)
        merged.update(self.values)
        return [f"{k}={toml_value(v)}" for k, v in merged.items()]


@dataclasses.dataclass
class Sweep:
    path: Path
    base: Path
    common: dict[str, Any]
    cross: dict[str, list[Any]]
    tiers: dict[str, dict[str, Any]]
    cost: dict[str, float]
    points: list[Point]

    def point(self, name: str) -> Point:
        for p in self.points:
            if p.name == name:
                return p
        raise KeyError(name)

    def selected(self, tiers: list[str] | None) -> list[Point]:
        if not tiers:
            return list(self.points)
        return [p for p in self.points if p.tier in tiers]


def toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return v  # the engine's --set takes bare words ("auto") and strings alike
    if isinstance(v, float):
        return repr(v)
    return str(v)


def format_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        text = f"{v:g}"
        return text
    return str(v)


def point_name(values: dict[str, Any]) -> str:
    parts = []
    for key, v in values.items():
        short = SHORT_NAMES.get(key, key.split(".")[-1])
        parts.append(f"{short}{format_value(v)}")
    return "_".join(parts)


def _matches(values: dict[str, Any], condition: dict[str, Any]) -> bool:
    for key, want in condition.items():
        if key not in values:
            return False
        v = values[key]
        if isinstance(want, list):
            if not any(_equal(v, w) for w in want):
                return False
        elif isinstance(want, dict):
            if "min" in want and not v >= want["min"] * (1 - 1e-12):
                return False
            if "max" in want and not v <= want["max"] * (1 + 1e-12):
                return False
        elif not _equal(v, want):
            return False
    return True


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0)
    return a == b


def default_binary() -> Path:
    root = Path(__file__).resolve().parent.parent
    return Path(os.environ.get("SHEARCELL", root / "build" / "release" / "shearcell"))


def engine_check(binary: Path, base: Path, overrides: list[str]) -> dict[str, Any]:
    """Asks the engine to validate one point; returns its plan or raises SweepError."""
    cmd = [str(binary), "check", str(base)]
    for o in overrides:
        cmd += ["--set", o]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        message = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit status {r.returncode}"
        raise SweepError(message)
    return json.loads(r.stdout)


def load(path: str | os.PathLike, binary: Path | None = None, check: bool = True) -> Sweep:
    """Reads and validates a sweep file; every point is checked by the engine when `check`."""
    path = Path(path)
    where = str(path)
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
    except FileNotFoundError:
        raise SweepError(f"{where}: no such sweep file") from None
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{where}: not valid TOML ({e})") from None
    for key in doc:
        if key not in TOP_LEVEL:
            raise SweepError(f"{where}: unknown table [{key}] (allowed: {', '.join(sorted(TOP_LEVEL))})")
    sweep_table = doc.get("sweep", {})
    for key in sweep_table:
        if key != "base":
            raise SweepError(f"{where}: unknown key sweep.{key} (allowed: base)")
    if "base" not in sweep_table:
        raise SweepError(f"{where}: sweep.base is missing (the base scene config, relative to the sweep file)")
    base = (path.parent / sweep_table["base"]).resolve()
    if not base.is_file():
        raise SweepError(f"{where}: sweep.base = \"{sweep_table['base']}\": no such config file ({base})")
    common = dict(doc.get("set", {}))
    cross = doc.get("cross", {})
    if not cross:
        raise SweepError(f"{where}: [cross] is empty (give at least one config key with a list of values)")
    for key, values in cross.items():
        if not isinstance(values, list):
            raise SweepError(f"{where}: cross.\"{key}\" = {values!r}: must be a list of values")
        if not values:
            raise SweepError(f"{where}: cross.\"{key}\" = []: the list is empty (give at least one value)")
        if len({format_value(v) for v in values}) != len(values):
            raise SweepError(f"{where}: cross.\"{key}\" = {values!r}: a value appears twice")
        if key in common:
            raise SweepError(f"{where}: \"{key}\" is both in [set] and in [cross] (give it once)")
    tiers = doc.get("tiers", {})
    for tier, condition in tiers.items():
        if not isinstance(condition, dict):
            raise SweepError(f"{where}: tiers.{tier} must be a table of conditions")
        for key, want in condition.items():
            if key not in cross:
                raise SweepError(f"{where}: tiers.{tier}.\"{key}\": not a crossed key "
                                 f"(allowed: {', '.join(cross)})")
            if isinstance(want, dict) and not set(want) <= {"min", "max"}:
                raise SweepError(f"{where}: tiers.{tier}.\"{key}\" = {want!r}: a range takes min and/or max")
    cost = dict(COST_KEYS)
    for key, value in doc.get("cost", {}).items():
        if key not in COST_KEYS:
            raise SweepError(f"{where}: unknown key cost.{key} (allowed: {', '.join(COST_KEYS)})")
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
            raise SweepError(f"{where}: cost.{key} = {value!r}: must be a positive number")
        cost[key] = float(value)
    workflow = doc.get("workflow", {})
    for key in workflow:
        if key not in WORKFLOW_KEYS:
            raise SweepError(f"{where}: unknown key workflow.{key} (allowed: {', '.join(sorted(WORKFLOW_KEYS))})")
    max_threads = int(workflow.get("max_threads_per_job", 2))

    points: list[Point] = []
    combos: list[dict[str, Any]] = [{}]
    for key, values in cross.items():
        combos = [dict(c, **{key: v}) for c in combos for v in values]
    for values in combos:
        tier = next((t for t, cond in tiers.items() if _matches(values, cond)), "all" if not tiers else "")
        if not tier:
            raise SweepError(f"{where}: point {point_name(values)} matches no tier (add a tier that takes it)")
        points.append(Point(name=point_name(values), values=values, tier=tier))
    sweep = Sweep(path=path, base=base, common=common, cross=cross, tiers=tiers, cost=cost, points=points)
    if check:
        binary = binary or default_binary()
        if not Path(binary).exists():
            raise SweepError(f"{binary}: the shearcell binary does not exist (build it first)")
        for p in points:
            try:
                plan = engine_check(Path(binary), base, p.overrides(sweep))
            except SweepError as e:
                raise SweepError(f"{where}: point {p.name}: {e}") from None
            apply_plan(p, plan, cost, max_threads)
    return sweep


def apply_plan(p: Point, plan: dict[str, Any], cost: dict[str, float], max_threads: int) -> None:
    """The cost model: grains x steps at the measured rate, and the requests SLURM needs."""
    p.grains = int(plan["grains"])
    p.friction = bool(plan["friction"])
    p.steps_per_strain = float(plan["steps_per_strain"])
    p.measure_strain = float(plan["measure_strain"])
    p.timestep = float(plan["timestep"])
    p.steady_strain = plan["steady_strain"]
    p.threads = 2 if p.grains >= cost["grains_for_two_threads"] else 1
    p.threads = max(1, min(p.threads, max_threads))
    transient = p.steady_strain if p.steady_strain is not None else cost["transient_strain"]
    steps = p.steps_per_strain * (transient + p.measure_strain) + cost["prepare_time"] / p.timestep
    rate = cost["frictional_rate"] if p.friction else cost["frictionless_rate"]
    # Two threads on small-to-mid cells gain about 1.5x (docs/performance.md).
    speedup = 1.0 if p.threads == 1 else 1.5
    p.estimate_seconds = p.grains * steps / (rate * speedup)
    p.runtime_minutes = int(math.ceil(cost["time_margin"] * p.estimate_seconds / 60.0 + cost["min_minutes"]))
    p.mem_mb = int(math.ceil(cost["mem_mb_base"] + cost["mem_kb_per_grain"] * p.grains / 1024.0))


def format_duration(seconds: float) -> str:
    seconds = max(0.0, seconds)
    h = int(seconds // 3600)
    m = int(seconds % 3600 // 60)
    if h:
        return f"{h}h{m:02d}m"
    return f"{m}m{int(seconds % 60):02d}s"


def progress_line(sweep: Sweep, out: Path, points: list[Point], cores: int = 2) -> str:
    """How many points are done and the work left by the cost model, as one line."""
    done = [p for p in points if (out / "runs" / p.name / "summary.json").exists()]
    left = [p for p in points if p not in done]
    core_seconds = sum(p.estimate_seconds * p.threads for p in left)
    return (f"sweep: {len(done)} of {len(points)} points done; about {format_duration(core_seconds / max(cores, 1))} "
            f"of work left on {cores} cores (cost model)")


def main(argv: list[str]) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="validate a sweep file and print its plan")
    ap.add_argument("sweep")
    ap.add_argument("--out", default=None, help="sweep directory (to count what is done)")
    ap.add_argument("--tiers", default="", help="comma-separated tiers (default: all)")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    try:
        sweep = load(args.sweep)
        tiers = [t for t in args.tiers.split(",") if t]
        for t in tiers:
            if t not in {p.tier for p in sweep.points}:
                raise SweepError(f"--tiers {args.tiers}: no tier '{t}' in {args.sweep} "
                                 f"(tiers: {', '.join(dict.fromkeys(p.tier for p in sweep.points))})")
    except SweepError as e:
        print(f"sweep: {e}", file=sys.stderr)
        return 2
    points = sweep.selected(tiers)
    if not args.quiet:
        by_tier: dict[str, list[Point]] = {}
        for p in points:
            by_tier.setdefault(p.tier, []).append(p)
        for tier, ps in by_tier.items():
            cs = sum(p.estimate_seconds * p.threads for p in ps)
            print(f"sweep: tier {tier}: {len(ps)} points, about {format_duration(cs / args.cores)} "
                  f"on {args.cores} cores (cost model)", file=sys.stderr)
        if args.out:
            print(progress_line(sweep, Path(args.out), points, args.cores), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
