"""The vortex tracks of a sweep against the paper's random walk, from its results.csv alone.

    /usr/bin/python3 workflow/track_figures.py RESULTS.csv [MORE.csv ...] --out DIR

Several results.csv (sweeps of the same scenes at other track intervals) are drawn together; a
point named in more than one is taken from the first file that has it done.

Kharel & Rognon read a vortex life-time t_v ~ d / (gamma_dot l) ~ sqrt(t_i / gamma_dot) and a step
s ~ 0.3 d off the MSD; the engine's tracks (analysis.tracking, docs/physics.md "Vortex tracks")
measure them directly. Each figure is a PNG with the data it draws beside it as a CSV of the stem:

    lifetime_vs_size.png      t_v gamma_dot against d / l, with t_v gamma_dot = d / l and the MSD
                              crossover strain (the paper's indirect reading of t_v)
    lifetime_ti.png           t_v / t_i against sqrt(t_i / gamma_dot) = (gamma_dot t_i)^-1/2, with t_v = that
    lifetime_vs_interval.png  t_v gamma_dot against the track interval, one line per I and H
    lifetime_vs_interval_ti.png  the same in t_i units: t_v / t_i against interval / t_i, with each
                              I's sqrt(t_i / gamma_dot) and the one-frame line t_v = interval
    lifetime_frames.png       t_v / interval (frames a track lasts) against I, one line per interval
    step.png                  s / d against I, with s = 0.3 d
    rotation.png              omega / gamma_dot against I, with the mean flow's -1/2
    overlap.png               t_v gamma_dot against analysis.track_overlap where it was varied
    tracks_table.csv          every point: the figures' values side by side
    index.txt                 one line per figure: file | what | points drawn | missing

Units: results.csv holds summary.json's figures, lengths in the config's unit (the mean diameter d
with the default grains.diameter = 1), times in t_i (vortex_lifetime_ti) or strain (vortex_lifetime,
= t_v gamma_dot). Points not run (status `missing`) and done points without a value are named on
the figure and in index.txt. Colour by track interval, marker by H; hollow symbols for
analysis.track_overlap other than the sweep's main value (0.5).
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PAPER_STEP = 0.3  # s / d (paper: the MSD reaches (0.3 d)^2 at the crossover)
MEAN_FLOW_ROTATION = -0.5  # omega / gamma_dot of simple shear's rigid rotation
MAIN_OVERLAP = 0.5  # analysis.track_overlap's default; the other values are the overlap study
H_MARKERS = {20.0: "D", 30.0: "^", 60.0: "o", 120.0: "s"}
OTHER_MARKERS = "vphX<>*P"
REQUIRED = ["point", "status", "flow.inertial_number"]


class InputError(Exception):
    """Bad input: the message names the file or column and what is wanted."""


def number(text) -> float:
    """A results.csv cell as a float; empty, null or unparsable cells are nan."""
    if text is None:
        return math.nan
    try:
        return float(text)
    except ValueError:
        return math.nan


@dataclasses.dataclass
class Point:
    """One row of results.csv."""

    name: str
    done: bool
    row: dict

    def value(self, key: str) -> float:
        return number(self.row.get(key))

    @property
    def height(self) -> float:
        h = self.value("cell.height")
        return h if math.isfinite(h) else self.value("cell_height")

    @property
    def interval(self) -> float:
        v = self.value("analysis.track_interval")
        return v if math.isfinite(v) else self.value("vortex_track_interval")

    @property
    def overlap(self) -> float:
        v = self.value("analysis.track_overlap")
        if not math.isfinite(v):
            v = self.value("vortex_track_overlap")
        return v if math.isfinite(v) else MAIN_OVERLAP

    @property
    def main_overlap(self) -> bool:
        return math.isclose(self.overlap, MAIN_OVERLAP)

    @property
    def target_i(self) -> float:
        return self.value("flow.inertial_number")

    @property
    def measured_i(self) -> float:
        """The measured inertial number where the run has one, else the target."""
        v = self.value("inertial_number")
        return v if math.isfinite(v) else self.target_i

    @property
    def shear_rate_ti(self) -> float:
        """gamma_dot t_i: the summary's shear_rate (in t_i units), else the target I."""
        v = self.value("shear_rate")
        return v if math.isfinite(v) and v > 0 else self.target_i


def load_points(results: Path) -> list[Point]:
    if not results.is_file():
        raise InputError(f"{results}: no such results.csv")
    with open(results, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise InputError(f"{results}: no rows (want one per sweep point)")
    absent = [c for c in REQUIRED if c not in rows[0]]
    if absent:
        raise InputError(f"{results}: no column {', '.join(absent)} (want a sweep's results.csv)")
    return [Point(name=r["point"], done=r["status"] == "done", row=r) for r in rows]


def merge_points(tables: list[list[Point]]) -> list[Point]:
    """The points of several tables in order; a name seen twice keeps its first done row."""
    merged: dict[str, Point] = {}
    for points in tables:
        for p in points:
            if p.name not in merged or (p.done and not merged[p.name].done):
                merged[p.name] = p
    return list(merged.values())


@dataclasses.dataclass
class Entry:
    """A line of index.txt."""

    file: str
    what: str
    drawn: int
    missing: str


def missing_text(points: list[Point], has_value) -> tuple[list[Point], str]:
    """The points with a value, and a note naming the points not run and those without one."""
    not_run = [p for p in points if not p.done]
    no_value = [p for p in points if p.done and not has_value(p)]
    parts = []
    if not_run:
        parts.append(f"not run: {', '.join(p.name for p in not_run)}")
    if no_value:
        parts.append(f"no value: {', '.join(p.name for p in no_value)}")
    return [p for p in points if p.done and has_value(p)], "; ".join(parts) or "none"


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def interval_colours(points: list[Point]) -> dict[float, str]:
    intervals = sorted({p.interval for p in points if math.isfinite(p.interval)}, reverse=True)
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    return {v: cycle[k % len(cycle)] for k, v in enumerate(intervals)}


def h_markers(points: list[Point]) -> dict[float, str]:
    heights = sorted({p.height for p in points if math.isfinite(p.height)})
    others = iter(OTHER_MARKERS * 4)
    return {h: H_MARKERS.get(h) or next(others) for h in heights}


def draw(ax, points: list[Point], x_of, y_of, err_of, colours, markers) -> None:
    """One symbol per point: colour by interval, marker by H, hollow off the main overlap."""
    for p in points:
        colour = colours.get(p.interval, "k")
        face = colour if p.main_overlap else "none"
        err = err_of(p) if err_of else math.nan
        ax.errorbar([x_of(p)], [y_of(p)], yerr=[err] if math.isfinite(err) else None, fmt=markers.get(p.height, "o"),
                    color=colour, mfc=face, ms=6, capsize=2, lw=1)


def legend(ax, points: list[Point], colours, markers, extra=()) -> None:
    handles = [plt.Line2D([], [], ls="", marker="s", color=c, label=f"interval {v:g}") for v, c in colours.items()
               if any(p.interval == v for p in points)]
    handles += [plt.Line2D([], [], ls="", marker=m, color="grey", mfc="none", label=f"H = {h:g} d")
                for h, m in markers.items() if any(p.height == h for p in points)]
    if any(not p.main_overlap for p in points):
        handles.append(plt.Line2D([], [], ls="", marker="o", color="grey", mfc="none", label="overlap != 0.5"))
    handles += list(extra)
    if handles:
        ax.legend(handles=handles, fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))


def finish(fig, ax, path: Path, note: str) -> None:
    if note != "none":
        fig.text(0.01, 0.005, "missing: " + (note if len(note) < 260 else note[:257] + "..."), fontsize=5,
                 wrap=True, va="bottom")
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def lifetime_vs_size(points: list[Point], out: Path, colours, markers) -> Entry:
    main = [p for p in points if p.main_overlap]
    drawn, note = missing_text(main, lambda p: finite(p.value("vortex_lifetime"), p.value("vortex_size"))
                               and p.value("vortex_size") > 0)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    draw(ax, drawn, lambda p: 1 / p.value("vortex_size"), lambda p: p.value("vortex_lifetime"),
         lambda p: p.value("vortex_lifetime_err"), colours, markers)
    # The MSD crossover is one per run: draw it once per (I, H), from the first interval's row.
    crossover, seen = [], set()
    for p in drawn:
        key = (p.target_i, p.height)
        c = p.value("msd_crossover_strain")
        if key not in seen and math.isfinite(c):
            seen.add(key)
            crossover.append((1 / p.value("vortex_size"), c, p))
    if crossover:
        ax.plot([c[0] for c in crossover], [c[1] for c in crossover], "x", color="grey", ms=6)
    xs = [1 / p.value("vortex_size") for p in drawn]
    if xs:
        line = [min(xs) * 0.8, max(xs) * 1.25]
        ax.plot(line, line, "k--", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("d / l")
    ax.set_ylabel(r"$t_v \dot\gamma$ (tracked lifetime, strain)")
    legend(ax, drawn, colours, markers, [plt.Line2D([], [], ls="--", color="k", label=r"$t_v\dot\gamma = d/l$"),
                                         plt.Line2D([], [], ls="", marker="x", color="grey",
                                                    label="MSD crossover strain")])
    finish(fig, ax, out / "lifetime_vs_size.png", note)
    write_csv(out / "lifetime_vs_size.csv",
              ["point", "inertial_number", "cell_height", "track_interval", "d_over_l", "lifetime_strain",
               "lifetime_strain_err", "msd_crossover_strain"],
              [[p.name, p.target_i, p.height, p.interval, 1 / p.value("vortex_size"), p.value("vortex_lifetime"),
                p.value("vortex_lifetime_err"), p.value("msd_crossover_strain")] for p in drawn])
    return Entry("lifetime_vs_size.png", "t_v gamma_dot against d / l (overlap 0.5), with d / l and the MSD crossover",
                 len(drawn), note)


def lifetime_ti(points: list[Point], out: Path, colours, markers) -> Entry:
    main = [p for p in points if p.main_overlap]
    drawn, note = missing_text(main, lambda p: math.isfinite(p.value("vortex_lifetime_ti")))
    x_of = lambda p: p.shear_rate_ti ** -0.5  # noqa: E731 -- sqrt(t_i / gamma_dot) in t_i
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    draw(ax, drawn, x_of, lambda p: p.value("vortex_lifetime_ti"), lambda p: p.value("vortex_lifetime_ti_err"),
         colours, markers)
    xs = [x_of(p) for p in drawn]
    if xs:
        line = [min(xs) * 0.8, max(xs) * 1.25]
        ax.plot(line, line, "k--", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\sqrt{t_i/\dot\gamma}\ /\ t_i$")
    ax.set_ylabel(r"$t_v / t_i$ (tracked lifetime)")
    legend(ax, drawn, colours, markers, [plt.Line2D([], [], ls="--", color="k", label=r"$t_v = \sqrt{t_i/\dot\gamma}$")])
    finish(fig, ax, out / "lifetime_ti.png", note)
    write_csv(out / "lifetime_ti.csv",
              ["point", "inertial_number", "cell_height", "track_interval", "sqrt_ti_over_shear_rate",
               "lifetime_ti", "lifetime_ti_err"],
              [[p.name, p.target_i, p.height, p.interval, x_of(p), p.value("vortex_lifetime_ti"),
                p.value("vortex_lifetime_ti_err")] for p in drawn])
    return Entry("lifetime_ti.png", "t_v / t_i against sqrt(t_i / gamma_dot) / t_i (overlap 0.5)", len(drawn), note)


def lifetime_vs_interval(points: list[Point], out: Path, markers) -> Entry:
    main = [p for p in points if p.main_overlap]
    drawn, note = missing_text(main, lambda p: finite(p.value("vortex_lifetime"), p.interval))
    groups: dict[tuple[float, float], list[Point]] = {}
    for p in drawn:
        groups.setdefault((p.height, p.target_i), []).append(p)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    cmap = plt.get_cmap("viridis")
    i_values = sorted({k[1] for k in groups})
    log_span = math.log(max(i_values) / min(i_values)) if len(i_values) > 1 else 1.0
    for (h, i), ps in sorted(groups.items()):
        ps.sort(key=lambda p: p.interval)
        shade = math.log(i / min(i_values)) / log_span if len(i_values) > 1 else 0.5
        ax.plot([p.interval for p in ps], [p.value("vortex_lifetime") for p in ps], marker=markers.get(h, "o"),
                color=cmap(shade), mfc="none" if h != min(k[0] for k in groups) else cmap(shade), lw=1, ms=5,
                label=f"I = {i:g}, H = {h:g}")
    intervals = [p.interval for p in drawn]
    if intervals:
        line = [min(intervals) * 0.8, max(intervals) * 1.25]
        for frames, style in ((2, ":"), (5, "--")):
            ax.plot(line, [frames * v for v in line], "k" + style, lw=1, label=f"{frames} frames")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("track interval (strain)")
    ax.set_ylabel(r"$t_v \dot\gamma$ (tracked lifetime, strain)")
    if groups:
        ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.02, 0.5))
    finish(fig, ax, out / "lifetime_vs_interval.png", note)
    write_csv(out / "lifetime_vs_interval.csv",
              ["point", "inertial_number", "cell_height", "track_interval", "lifetime_strain", "lifetime_strain_err",
               "lifetime_frames"],
              [[p.name, p.target_i, p.height, p.interval, p.value("vortex_lifetime"), p.value("vortex_lifetime_err"),
                p.value("vortex_lifetime") / p.interval] for ps in groups.values() for p in ps])
    return Entry("lifetime_vs_interval.png", "t_v gamma_dot against the track interval, per I and H (overlap 0.5)",
                 len(drawn), note)


def lifetime_vs_interval_ti(points: list[Point], out: Path, markers) -> Entry:
    """Lifetime and interval in t_i: a renewal time of the detection that does not depend on I puts
    every I on one curve, while the paper's t_v = sqrt(t_i / gamma_dot) differs by I."""
    main = [p for p in points if p.main_overlap]
    drawn, note = missing_text(main, lambda p: finite(p.value("vortex_lifetime_ti"), p.interval))
    interval_ti = lambda p: p.interval / p.shear_rate_ti  # noqa: E731
    groups: dict[tuple[float, float], list[Point]] = {}
    for p in drawn:
        groups.setdefault((p.height, p.target_i), []).append(p)
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    cmap = plt.get_cmap("viridis")
    i_values = sorted({k[1] for k in groups})
    log_span = math.log(max(i_values) / min(i_values)) if len(i_values) > 1 else 1.0
    xs = [interval_ti(p) for p in drawn]
    for (h, i), ps in sorted(groups.items()):
        ps.sort(key=lambda p: p.interval)
        colour = cmap(math.log(i / min(i_values)) / log_span if len(i_values) > 1 else 0.5)
        ax.plot([interval_ti(p) for p in ps], [p.value("vortex_lifetime_ti") for p in ps], marker=markers.get(h, "o"),
                color=colour, mfc="none" if h != min(k[0] for k in groups) else colour, lw=1, ms=5,
                label=f"I = {i:g}, H = {h:g}")
        if h == min(k[0] for k in groups):
            ax.axhline(i ** -0.5, color=colour, ls="-.", lw=0.8)
    if xs:
        line = [min(xs) * 0.8, max(xs) * 1.25]
        ax.plot(line, line, "k:", lw=1, label="one frame")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"track interval / $t_i$")
    ax.set_ylabel(r"$t_v / t_i$ (tracked lifetime)")
    ax.set_title(r"dash-dot: $\sqrt{t_i/\dot\gamma}$ of each I (paper's $t_v$ scale)", fontsize=8)
    if groups:
        ax.legend(fontsize=6, loc="center left", bbox_to_anchor=(1.02, 0.5))
    finish(fig, ax, out / "lifetime_vs_interval_ti.png", note)
    write_csv(out / "lifetime_vs_interval_ti.csv",
              ["point", "inertial_number", "cell_height", "track_interval", "track_interval_ti", "lifetime_ti",
               "lifetime_ti_err", "sqrt_ti_over_shear_rate"],
              [[p.name, p.target_i, p.height, p.interval, interval_ti(p), p.value("vortex_lifetime_ti"),
                p.value("vortex_lifetime_ti_err"), p.shear_rate_ti ** -0.5] for ps in groups.values() for p in ps])
    return Entry("lifetime_vs_interval_ti.png", "t_v / t_i against the track interval / t_i, per I and H (overlap 0.5)",
                 len(drawn), note)


def per_i_figure(points: list[Point], out: Path, colours, markers, stem: str, what: str, key: str, ylabel: str,
                 reference: float | None, reference_label: str, main_only: bool = True, scale_y: str = "linear",
                 y_of=None, err_of=None, header: str = "value") -> Entry:
    chosen = [p for p in points if p.main_overlap or not main_only]
    y_of = y_of or (lambda p: p.value(key))
    err_of = err_of or (lambda p: p.value(key + "_err"))
    drawn, note = missing_text(chosen, lambda p: math.isfinite(y_of(p)))
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    draw(ax, drawn, lambda p: p.measured_i, y_of, err_of, colours, markers)
    extra = []
    if reference is not None:
        ax.axhline(reference, color="k", ls="--", lw=1)
        extra.append(plt.Line2D([], [], ls="--", color="k", label=reference_label))
    ax.set_xscale("log")
    ax.set_yscale(scale_y)
    ax.set_xlabel("I (measured)")
    ax.set_ylabel(ylabel)
    legend(ax, drawn, colours, markers, extra)
    finish(fig, ax, out / f"{stem}.png", note)
    write_csv(out / f"{stem}.csv",
              ["point", "inertial_number", "inertial_number_measured", "cell_height", "track_interval", "track_overlap",
               header, header + "_err"],
              [[p.name, p.target_i, p.measured_i, p.height, p.interval, p.overlap, y_of(p), err_of(p)] for p in drawn])
    return Entry(f"{stem}.png", what, len(drawn), note)


def overlap_figure(points: list[Point], out: Path, colours) -> Entry | None:
    """Lifetime against the overlap threshold at the (I, H) where more than one threshold was run."""
    by_scene: dict[tuple[float, float], set[float]] = {}
    for p in points:
        by_scene.setdefault((p.target_i, p.height), set()).add(p.overlap)
    scenes = [k for k, v in by_scene.items() if len(v) > 1]
    if not scenes:
        return None
    chosen = [p for p in points if (p.target_i, p.height) in scenes]
    drawn, note = missing_text(chosen, lambda p: math.isfinite(p.value("vortex_lifetime")))
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    groups: dict[tuple[float, float, float], list[Point]] = {}
    for p in drawn:
        groups.setdefault((p.target_i, p.height, p.interval), []).append(p)
    for (i, h, interval), ps in sorted(groups.items()):
        ps.sort(key=lambda p: p.overlap)
        ax.errorbar([p.overlap for p in ps], [p.value("vortex_lifetime") / interval for p in ps],
                    yerr=[p.value("vortex_lifetime_err") / interval for p in ps], marker="o",
                    color=colours.get(interval, "k"), capsize=2, lw=1, label=f"I = {i:g}, H = {h:g}, interval {interval:g}")
    ax.set_xlabel("analysis.track_overlap")
    ax.set_ylabel(r"$t_v \dot\gamma$ / interval (frames a track lasts)")
    ax.set_yscale("log")
    if groups:
        ax.legend(fontsize=7)
    finish(fig, ax, out / "overlap.png", note)
    write_csv(out / "overlap.csv",
              ["point", "inertial_number", "cell_height", "track_interval", "track_overlap", "lifetime_strain",
               "lifetime_strain_err", "lifetime_frames", "merges_per_strain", "splits_per_strain", "step",
               "rotation_over_shear_rate"],
              [[p.name, p.target_i, p.height, p.interval, p.overlap, p.value("vortex_lifetime"),
                p.value("vortex_lifetime_err"), p.value("vortex_lifetime") / p.interval,
                p.value("vortex_merges_per_strain"), p.value("vortex_splits_per_strain"), p.value("vortex_step"),
                p.value("vortex_rotation_over_shear_rate")] for ps in groups.values() for p in ps])
    return Entry("overlap.png", "frames a track lasts against the overlap threshold", len(drawn), note)


TABLE_COLUMNS = [
    # (header, summary key or a function of the point)
    ("inertial_number", lambda p: p.target_i),
    ("inertial_number_measured", lambda p: p.measured_i),
    ("cell_height", lambda p: p.height),
    ("track_interval", lambda p: p.interval),
    ("track_overlap", lambda p: p.overlap),
    ("vortex_size", "vortex_size"),
    ("paper_lifetime_strain_d_over_l", lambda p: 1 / p.value("vortex_size") if p.value("vortex_size") > 0 else math.nan),
    ("msd_crossover_strain", "msd_crossover_strain"),
    ("lifetime_strain", "vortex_lifetime"),
    ("lifetime_strain_err", "vortex_lifetime_err"),
    ("lifetime_frames", lambda p: p.value("vortex_lifetime") / p.interval),
    ("lifetime_completed_strain", "vortex_lifetime_completed"),
    ("censored_fraction", "vortex_lifetime_censored_fraction"),
    ("lifetime_ti", "vortex_lifetime_ti"),
    ("paper_lifetime_ti_sqrt", lambda p: p.shear_rate_ti ** -0.5),
    ("tracks", "vortex_tracks"),
    ("merges_per_strain", "vortex_merges_per_strain"),
    ("splits_per_strain", "vortex_splits_per_strain"),
    ("step", "vortex_step"),
    ("step_err", "vortex_step_err"),
    ("rotation_over_shear_rate", "vortex_rotation_over_shear_rate"),
    ("rotation_over_shear_rate_err", "vortex_rotation_over_shear_rate_err"),
    ("drift_over_d_shear_rate", "vortex_drift_over_d_shear_rate"),
]


def table(points: list[Point], out: Path) -> None:
    rows = []
    for p in points:
        if not p.done:
            continue
        row = [p.name]
        for _, how in TABLE_COLUMNS:
            row.append(how(p) if callable(how) else p.value(how))
        rows.append(row)
    write_csv(out / "tracks_table.csv", ["point"] + [h for h, _ in TABLE_COLUMNS], rows)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description="figures of the vortex tracks of a sweep (results.csv)")
    ap.add_argument("results", type=Path, nargs="+", help="the sweep's results.csv (several: drawn together)")
    ap.add_argument("--out", type=Path, required=True, help="directory for the PNGs, their CSVs and index.txt")
    args = ap.parse_args(argv)
    try:
        points = merge_points([load_points(r) for r in args.results])
    except InputError as e:
        print(f"track_figures.py: {e}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    colours = interval_colours(points)
    markers = h_markers(points)
    entries = [
        lifetime_vs_size(points, args.out, colours, markers),
        lifetime_ti(points, args.out, colours, markers),
        lifetime_vs_interval(points, args.out, markers),
        lifetime_vs_interval_ti(points, args.out, markers),
        per_i_figure(points, args.out, colours, markers, "lifetime_frames",
                     "frames a track lasts (t_v gamma_dot / interval) against I (overlap 0.5)", "vortex_lifetime",
                     "t_v gamma_dot / interval (frames)", None, "", scale_y="log",
                     y_of=lambda p: p.value("vortex_lifetime") / p.interval,
                     err_of=lambda p: p.value("vortex_lifetime_err") / p.interval, header="lifetime_frames"),
        per_i_figure(points, args.out, colours, markers, "step", "s / d against I (overlap 0.5), with 0.3 d",
                     "vortex_step", "s / d (RMS step of a completed stay)", PAPER_STEP, "s = 0.3 d (paper)",
                     header="step"),
        per_i_figure(points, args.out, colours, markers, "rotation",
                     "vortex rotation rate / gamma_dot against I (overlap 0.5), with the mean flow's -1/2",
                     "vortex_rotation_over_shear_rate", r"$\omega / \dot\gamma$", MEAN_FLOW_ROTATION,
                     r"mean flow, $-\dot\gamma/2$", header="rotation_over_shear_rate"),
    ]
    overlap = overlap_figure(points, args.out, colours)
    if overlap:
        entries.append(overlap)
    table(points, args.out)
    lines = ["# file | what | points drawn | missing"]
    lines += [f"{e.file} | {e.what} | {e.drawn} | {e.missing}" for e in entries]
    if not overlap:
        lines.append("overlap.png | not drawn: no (I, H) was run at more than one analysis.track_overlap | 0 | none")
    (args.out / "index.txt").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
