"""The figures of a sweep, as Kharel & Rognon draw them, from its results.csv and its runs' run.h5.

    /usr/bin/python3 workflow/figures.py RESULTS.csv --runs DIR/runs --out DIR/figures

Each figure is a PNG with the data it draws beside it as a CSV of the same stem:

    msd.png                 MSD across the flow against t gamma_dot (paper fig. 2a,b), fitted 2 D t dashed
    diffusivity.png         D t_i / d^2 against I for each H, with D = 0.13 d^2 gamma_dot (fig. 2c)
    low_i_constant.png      B = D / (d^2 gamma_dot) at the lowest I of each H, against H (fig. 2c inset)
    vortex_size.png         l / d against I for each H (fig. 3c)
    pair_correlation.png    same-vortex g(r) for several I (fig. 3c inset i)
    vortex_size_over_h.png  l / H against I (H/d)^2 (fig. 3c inset ii)
    msd_collapse.png        MSD against t gamma_dot l / d (fig. 4a,b)
    diffusivity_over_dl.png D / (d l / t_i) against I, with 0.08 I (fig. 4c)
    snapshots.png           grains of the vortices, one colour per vortex, at a high and a low I (fig. 3a,b)
    index.txt               one line per figure: file, what it shows, points drawn, what is missing

Scalars come from results.csv (summary.json keys: D t_i/d^2, l/d, ... with their *_err as error
bars); curves and grains from run.h5, converted from the user's units with the run's own
config.toml (d = grains.diameter, t_i = d sqrt(rho/P), gamma_dot = shear_rate / t_i). Symbols:
marker and colour by H, hollow frictional (mu > 0), filled frictionless. Sweep points not run yet
(status `missing`) and done points without the figure's value are named in a note on the figure and
in index.txt. index.txt, the workflow's declared output, is written last.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import sys
import textwrap
import tomllib
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

A_SHEAR = 0.13  # D = A d^2 gamma_dot at large I (paper, fig. 2c)
C_VORTEX = 0.08  # D / (d l / t_i) = C I (paper, fig. 4c)
H_MARKERS = {20.0: "D", 30.0: "^", 60.0: "o", 120.0: "s"}  # the paper's symbols
OTHER_MARKERS = "vphX<>*P"
NOTE_NAMES = 6  # point names listed in a figure's note (index.txt lists them all)
GREY = "#d4d4d4"


@dataclasses.dataclass
class Point:
    """One row of results.csv with the scene parameters the figures group by."""

    name: str
    done: bool
    I: float  # the imposed inertial number (gamma_dot t_i)
    H: float  # the target cell height, H/d
    mu: float  # contact friction
    seed: int
    row: dict
    run: Path
    d: float = 1.0  # mean diameter, user length
    t_i: float = 1.0  # inertial time, user time

    @property
    def frictional(self) -> bool:
        return self.mu != 0.0  # an unknown friction (nan) counts as frictional

    def value(self, key: str) -> float:
        return number(self.row.get(key))

    def gamma_dot(self) -> float:
        """Shear rate in the user's time unit."""
        rate = self.value("shear_rate")
        return (rate if math.isfinite(rate) else self.I) / self.t_i


@dataclasses.dataclass
class Entry:
    """A line of index.txt."""

    file: str
    what: str
    drawn: int
    missing: str


def number(text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def read_config(run: Path) -> dict:
    try:
        with open(run / "config.toml", "rb") as f:
            return tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError):
        return {}


def config_value(config: dict, key: str):
    section, _, name = key.partition(".")
    return config.get(section, {}).get(name)


def load_points(results: Path, runs: Path) -> list[Point]:
    """results.csv's rows; parameters not crossed (no column) come from the runs' config.toml."""
    with open(results, newline="") as f:
        rows = list(csv.DictReader(f))
    configs = [read_config(runs / r["point"]) for r in rows]
    common = next((c for c in configs if c), {})  # keys not crossed are the same for every point

    def param(row, config, key, summary_key=None):
        for v in (row.get(key), row.get(summary_key) if summary_key else None,
                  config_value(config, key), config_value(common, key)):
            if v not in (None, ""):
                return number(v)
        return math.nan

    points = []
    for row, config in zip(rows, configs):
        seed = param(row, config, "run.seed")
        p = Point(name=row["point"], done=row.get("status") == "done",
                  I=param(row, config, "flow.inertial_number", "inertial_number_target"),
                  H=param(row, config, "cell.height"), mu=param(row, config, "contact.friction"),
                  seed=int(seed) if math.isfinite(seed) else 0, row=row, run=runs / row["point"])
        grains = (config or common).get("grains", {})
        flow = (config or common).get("flow", {})
        p.d = float(grains.get("diameter", 1.0))
        p.t_i = p.d * math.sqrt(float(grains.get("density", 1.0)) / float(flow.get("pressure", 1.0)))
        points.append(p)
    return points


# ---------------------------------------------------------------------------------- helpers


def names(points: list[Point], limit: int | None = None) -> str:
    listed = [p.name for p in points]
    if limit is not None and len(listed) > limit:
        return ", ".join(listed[:limit]) + f", ... ({len(listed) - limit} more)"
    return ", ".join(listed)


def missing_text(not_run: list[Point], no_value: list[Point], what: str, limit: int | None = 12) -> str:
    """What a figure lacks: sweep points not run yet, done points without its value."""
    parts = []
    if not_run:
        parts.append(f"{len(not_run)} point(s) not run yet (status missing): {names(not_run, limit)}")
    if no_value:
        parts.append(f"{len(no_value)} done point(s) without {what}: {names(no_value, limit)}")
    return "; ".join(parts)


def finish(fig, path: Path, note: str, top: float = 0.35, dpi: int = 120) -> None:
    """Writes the figure with its note (what is missing) along the bottom; fixed margins in inches
    (`top` above the axes), as tight_layout costs seconds per figure with log axes."""
    lines = textwrap.wrap("not drawn: " + note, int(fig.get_figwidth() * 17)) if note else []
    width, height = fig.get_size_inches()
    bottom = 0.6 + (0.12 * len(lines) + 0.1 if lines else 0.0)
    fig.subplots_adjust(left=0.8 / width, right=1 - 0.15 / width, bottom=bottom / height, top=1 - top / height,
                        wspace=0.3, hspace=0.3)
    if lines:
        fig.text(0.01, 0.08 / height, "\n".join(lines), fontsize=7, color="firebrick", va="bottom")
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow(["" if isinstance(v, float) and not math.isfinite(v) else v for v in r])


def markers(points: list[Point]) -> dict[float, str]:
    others = iter(OTHER_MARKERS * 4)
    return {h: H_MARKERS.get(h) or next(others) for h in sorted({p.H for p in points})}


def colours(keys) -> dict:
    """A colour per inertial number, dark (low I) to light (high I)."""
    keys = sorted(set(keys))
    cmap = plt.get_cmap("viridis")
    return {k: cmap(0.85 * i / max(len(keys) - 1, 1)) for i, k in enumerate(keys)}


def h_colours(points: list[Point]) -> dict:
    """A colour per cell height."""
    cycle = plt.get_cmap("tab10").colors
    return {h: cycle[i % len(cycle)] for i, h in enumerate(sorted({p.H for p in points}))}


def symbol_legend(ax, points: list[Point], extra: list | None = None) -> None:
    """Legend: one marker per H, then hollow = frictional, filled = frictionless."""
    mk, col = markers(points), h_colours(points)
    handles = [Line2D([], [], ls="none", marker=mk[h], color=col[h], mfc="none", label=f"H/d = {h:g}")
               for h in mk]
    mus = sorted({p.mu for p in points})
    if any(m != 0 for m in mus):
        handles.append(Line2D([], [], ls="none", marker="o", color="k", mfc="none",
                              label="hollow: frictional, mu = " + ", ".join(f"{m:g}" for m in mus if m != 0)))
    if 0.0 in mus:
        handles.append(Line2D([], [], ls="none", marker="o", color="k", label="filled: frictionless, mu = 0"))
    ax.legend(handles=handles + (extra or []), fontsize=7)


def draw_points(ax, points: list[Point], xs, ys, errs, all_points: list[Point]) -> None:
    mk, col = markers(all_points), h_colours(all_points)
    for p, x, y, e in zip(points, xs, ys, errs):
        c = col[p.H]
        ax.errorbar([x], [y], yerr=None if not math.isfinite(e) else [e], ls="none", marker=mk[p.H],
                    color=c, mfc="none" if p.frictional else c, mec=c, capsize=2, ms=6)


def largest_h_runs(points: list[Point], frictional: bool, usable) -> tuple[list[Point], float]:
    """One run per I (lowest seed) at the largest H whose done runs of that friction are `usable`."""
    ok = [p for p in points if p.done and p.frictional == frictional and usable(p)]
    if not ok:
        return [], math.nan
    h = max(p.H for p in ok)
    chosen: dict[float, Point] = {}
    for p in sorted((p for p in ok if p.H == h), key=lambda p: p.seed):
        chosen.setdefault(p.I, p)
    return sorted(chosen.values(), key=lambda p: -p.I), h


def pick_friction(points: list[Point], usable) -> bool:
    """Frictional when a done frictional run is usable, or when no done run is and the sweep has
    frictional points; frictionless otherwise."""
    for frictional in (True, False):
        if any(p.done and p.frictional == frictional and usable(p) for p in points):
            return frictional
    return any(p.frictional for p in points)


def read_msd(p: Point):
    """lag_time (user time) and MSD (user length^2) of a run, or None when run.h5 lacks them."""
    try:
        with h5py.File(p.run / "run.h5", "r") as f:
            lag, msd = f["analysis/msd/lag_time"][()], f["analysis/msd/value"][()]
    except (OSError, KeyError):
        return None
    keep = (lag > 0) & (msd > 0) & np.isfinite(msd)
    return (lag[keep], msd[keep]) if keep.any() else None


def friction_label(frictional: bool) -> str:
    return "frictional" if frictional else "frictionless"


# ---------------------------------------------------------------------------------- figures


def msd_figure(points: list[Point], out: Path, collapse: bool) -> Entry:
    """MSD/d^2 against t gamma_dot (or t gamma_dot l/d), one panel per friction, largest H, several I."""
    stem = "msd_collapse" if collapse else "msd"
    classes = [f for f in (True, False) if any(p.frictional == f for p in points)]
    fig, axes = plt.subplots(1, max(len(classes), 1), figsize=(5.2 * max(len(classes), 1), 4.2), squeeze=False)
    rows, drawn, not_run, no_value = [], 0, [], []
    col = colours(p.I for p in points)
    for ax, frictional in zip(axes[0], classes):
        usable = (lambda p: read_msd(p) is not None and (not collapse or p.value("vortex_size") > 0))
        runs, h = largest_h_runs(points, frictional, usable)
        same = [p for p in points if p.frictional == frictional]
        not_run += [p for p in same if not p.done and not p.H < h]
        no_value += [p for p in same if p.done and not p.H < h and not usable(p)]
        fitted = 0
        for p in runs:
            lag, msd = read_msd(p)
            scale = p.value("vortex_size") if collapse else 1.0
            x = lag * p.gamma_dot() * scale
            y = msd / p.d ** 2
            D = p.value("diffusivity") if not collapse else math.nan  # D t_i / d^2
            fit = 2 * D * lag / p.t_i  # 2 D t / d^2
            fit_from = p.value("msd_fit_from_strain")
            in_fit = lag * p.gamma_dot() >= (fit_from if math.isfinite(fit_from) else 2.0)
            ax.loglog(x, y, "o-", ms=3, color=col[p.I], label=f"I = {p.I:g}")
            if math.isfinite(D) and in_fit.any():
                ax.loglog(x[in_fit], fit[in_fit], "--", color=col[p.I], lw=1)
            fit_column = [[] if collapse else [f if inside else math.nan] for f, inside in zip(fit, in_fit)]
            rows += [[p.name, p.mu, p.H, p.I, p.seed, li, xi, yi] + fc for li, xi, yi, fc in zip(lag, x, y, fit_column)]
            fitted += math.isfinite(D)
            drawn += 1
        title = f"{friction_label(frictional)}" + (f", H/d = {h:g}" if math.isfinite(h) else "")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel(r"$t\dot\gamma\,\ell/d$" if collapse else r"$t\dot\gamma$")
        ax.set_ylabel(r"$\langle\Delta y^2\rangle / d^2$")
        if runs:
            extra = [Line2D([], [], ls="--", color="k", lw=1, label=r"fit $2Dt$, $t\dot\gamma$ > fit_from")]
            handles, _ = ax.get_legend_handles_labels()
            ax.legend(handles=handles + (extra if fitted else []), fontsize=7)
        else:
            ax.text(0.5, 0.5, f"no done {friction_label(frictional)} run with an MSD", ha="center",
                    transform=ax.transAxes)
    xname = "t_gammadot_l_over_d" if collapse else "t_gammadot"
    write_csv(out / f"{stem}.csv", ["point", "friction", "H_over_d", "I", "seed", "lag_time", xname, "msd_over_d2"]
              + ([] if collapse else ["fit_2Dt_over_d2"]), rows)
    what = "an MSD or l/d" if collapse else "an MSD"
    finish(fig, out / f"{stem}.png", missing_text(not_run, no_value, what, NOTE_NAMES))
    shows = ("MSD across the flow against t gamma_dot l/d (collapse), largest H, frictional and frictionless"
             if collapse else "MSD across the flow against t gamma_dot, largest H, frictional and frictionless, "
             "fitted 2 D t dashed")
    return Entry(f"{stem}.png", shows, drawn, missing_text(not_run, no_value, what))


def scatter_figure(points: list[Point], out: Path, stem: str, shows: str, what: str, x_of, y_of,
                   columns: tuple, labels: tuple[str, str], line=None) -> Entry:
    """One marker per done point with a value: y_of(p) -> (y, err), at x_of(p); log-log axes;
    `columns` names x (None when x is I), y and its error in the CSV; `line` is (function, label)."""
    values = [(p, x_of(p), *y_of(p)) for p in points if p.done]
    values = [v for v in values if math.isfinite(v[1]) and v[1] > 0 and math.isfinite(v[2]) and v[2] > 0]
    drawn, xs, ys, errs = (list(c) for c in zip(*values)) if values else ([], [], [], [])
    fig, ax = plt.subplots(figsize=(5.5, 4.4))
    draw_points(ax, drawn, xs, ys, errs, points)
    extra = []
    if line and drawn:
        fx = np.geomspace(min(xs) / 1.5, max(xs) * 1.5, 50)
        extra = ax.plot(fx, line[0](fx), "k--", lw=1, label=line[1])
    if drawn:
        ax.set_xscale("log")
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, f"no done point with {what}", ha="center", transform=ax.transAxes)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    symbol_legend(ax, points, extra)
    not_run = [p for p in points if not p.done]
    no_value = [p for p in points if p.done and p not in drawn]
    x_name, y_name, e_name = columns  # x_name None: x is I, already a column
    header = ["point", "friction", "H_over_d", "I", "seed"] + ([x_name] if x_name else []) + [y_name, e_name]
    write_csv(out / f"{stem}.csv", header, [[p.name, p.mu, p.H, p.I, p.seed] + ([x] if x_name else []) + [y, e]
                                            for p, x, y, e in zip(drawn, xs, ys, errs)])
    finish(fig, out / f"{stem}.png", missing_text(not_run, no_value, what, NOTE_NAMES))
    return Entry(f"{stem}.png", shows, len(drawn), missing_text(not_run, no_value, what))


def low_i_figure(points: list[Point], out: Path) -> Entry:
    """B = D / (d^2 gamma_dot) at the lowest I with a value, for each H and friction, against H."""
    groups: dict[tuple[float, bool], list[Point]] = {}
    for p in points:
        groups.setdefault((p.H, p.frictional), []).append(p)
    drawn, rows, lower = [], [], []
    for (h, frictional), ps in sorted(groups.items()):
        ok = [p for p in ps if p.done and math.isfinite(p.value("diffusivity_over_d2_gammadot"))]
        low = min((p.I for p in ok), default=math.inf)
        drawn += [p for p in ok if p.I == low]
        lower += [p for p in ps if p.I <= low and p not in drawn]  # at this H's lowest I: not run or no D
    fig, ax = plt.subplots(figsize=(5.0, 4.0))
    B = [p.value("diffusivity_over_d2_gammadot") for p in drawn]
    Be = [p.value("diffusivity_over_d2_gammadot_err") for p in drawn]
    draw_points(ax, drawn, [p.H for p in drawn], B, Be, points)
    for p, b, e in zip(drawn, B, Be):
        rows.append([p.name, p.mu, p.H, p.I, p.seed, b, e])
    if drawn:
        ax.set_xlim(0, max(p.H for p in drawn) * 1.15)
        ax.set_ylim(0, max(b + (e if math.isfinite(e) else 0) for b, e in zip(B, Be)) * 1.15)
        for p, b in zip(drawn, B):
            ax.annotate(f"I = {p.I:g}", (p.H, b), fontsize=6, textcoords="offset points",
                        xytext=(-6, 0) if p.frictional else (6, 0), ha="right" if p.frictional else "left")
    else:
        ax.text(0.5, 0.5, "no done point with D", ha="center", transform=ax.transAxes)
    ax.set_xlabel("H / d")
    ax.set_ylabel(r"$B = D / (d^2\dot\gamma)$ at the lowest $I$")
    symbol_legend(ax, points)
    write_csv(out / "low_i_constant.csv", ["point", "friction", "H_over_d", "I", "seed", "B", "B_err"], rows)
    not_run, no_value = [p for p in lower if not p.done], [p for p in lower if p.done]
    finish(fig, out / "low_i_constant.png", missing_text(not_run, no_value, "D", NOTE_NAMES))
    return Entry("low_i_constant.png", "B = D/(d^2 gamma_dot) at the lowest I with a D of each H and friction, "
                 "against H", len(drawn), missing_text(not_run, no_value, "D"))


def read_pair_correlation(p: Point):
    try:
        with h5py.File(p.run / "run.h5", "r") as f:
            return f["analysis/pair_correlation/r"][()], f["analysis/pair_correlation/g"][()]
    except (OSError, KeyError):
        return None


def largest_h_selection(points: list[Point], usable):
    """The friction to draw, its usable runs at the largest H that has any, that H, and the points
    at that H or above that are not run yet or lack what the figure needs."""
    frictional = pick_friction(points, usable)
    runs, h = largest_h_runs(points, frictional, usable)
    same = [p for p in points if p.frictional == frictional]
    not_run = [p for p in same if not p.done and not p.H < h]
    no_value = [p for p in same if p.done and not p.H < h and not usable(p)]
    return frictional, runs, h, not_run, no_value


def pair_correlation_figure(points: list[Point], out: Path) -> Entry:
    """Same-vortex g(r) against r/d for every I of the largest-H frictional runs (else frictionless)."""
    usable = lambda p: read_pair_correlation(p) is not None  # noqa: E731
    frictional, runs, h, not_run, no_value = largest_h_selection(points, usable)
    fig, ax = plt.subplots(figsize=(5.2, 4.2))
    col, rows = colours(p.I for p in points), []
    for p in runs:
        r, g = read_pair_correlation(p)
        keep = g > 0
        ax.semilogy(r[keep] / p.d, g[keep], "o-", ms=3, color=col[p.I], label=f"I = {p.I:g}")
        rows += [[p.name, p.mu, p.H, p.I, p.seed, ri / p.d, gi] for ri, gi in zip(r, g)]
    if runs:
        ax.legend(fontsize=7)
        ax.set_title(f"{friction_label(frictional)}, H/d = {h:g}", fontsize=10)
    else:
        ax.text(0.5, 0.5, "no done run with g(r)", ha="center", transform=ax.transAxes)
    ax.set_xlabel("r / d")
    ax.set_ylabel("g(r): probability of the same vortex")
    write_csv(out / "pair_correlation.csv", ["point", "friction", "H_over_d", "I", "seed", "r_over_d", "g"], rows)
    finish(fig, out / "pair_correlation.png", missing_text(not_run, no_value, "g(r)", NOTE_NAMES))
    return Entry("pair_correlation.png", f"same-vortex g(r) against r/d for several I, largest-H "
                 f"{friction_label(frictional)} runs", len(runs), missing_text(not_run, no_value, "g(r)"))


def read_labels(p: Point):
    """(labels S x N, label_frames S) of a run, or None when run.h5 has no vortex labels."""
    try:
        with h5py.File(p.run / "run.h5", "r") as f:
            v = f["analysis/vortices"]
            if "labels" not in v or "label_frames" not in v:
                return None
            labels, frames = v["labels"][()], v["label_frames"][()]
    except (OSError, KeyError):
        return None
    return (labels, frames) if len(frames) else None


def cell_images(pos, diam, L, offset, H):
    """Grains in the sheared cell (corners 0, (L,0), (L+offset,H), (offset,H)), with the periodic
    images that overlap it; returns positions, diameters and the index of each grain drawn."""
    s = np.mod(pos[:, 1], H) / H
    u = np.mod(pos[:, 0] - s * offset, L)
    pad_u = diam.max() * (1 + abs(offset) / H)
    pad_s = diam.max() / H
    xy, dd, idx = [], [], []
    for i in (-1, 0, 1):
        for j in (-1, 0, 1):
            uu, ss = u + i * L, s + j
            keep = (uu > -pad_u) & (uu < L + pad_u) & (ss > -pad_s) & (ss < 1 + pad_s)
            xy.append(np.column_stack([uu + ss * offset, ss * H])[keep])
            dd.append(diam[keep])
            idx.append(np.nonzero(keep)[0])
    return np.concatenate(xy), np.concatenate(dd), np.concatenate(idx)


def snapshot_panel(ax, p: Point, labels, frames) -> list[list]:
    k = len(frames) // 2  # the middle snapshot
    frame = int(frames[k])
    with h5py.File(p.run / "run.h5", "r") as f:
        g = f["particles/grains"]
        pos = g["position/value"][frame] / p.d
        edges = g["box/edges/value"][frame] / p.d
        diam = g["diameter"][()] / p.d
        times = g["position/time"][()]  # frames start with the measured window
        strain = (times[frame] - times[0]) * p.gamma_dot()
    L, offset, H = edges[0][0], edges[1][0], edges[1][1]
    lab = labels[k]
    xy, dd, idx = cell_images(pos, diam, L, offset, H)
    cycle = plt.get_cmap("tab20").colors
    face = [cycle[lab[i] % len(cycle)] if lab[i] >= 0 else GREY for i in idx]
    disks = EllipseCollection(dd, dd, np.zeros(len(dd)), units="xy", offsets=xy, offset_transform=ax.transData,
                              facecolors=face, edgecolors="none")
    cell = Polygon([(0, 0), (L, 0), (L + offset, H), (offset, H)], closed=True, fill=False, ec="k", lw=1)
    ax.add_patch(cell)
    ax.add_collection(disks)
    disks.set_clip_path(cell)
    ax.set_xlim(min(0, offset) - 1, max(L, L + offset) + 1)
    ax.set_ylim(-1, H + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d (flow direction)")
    ax.set_ylabel("y / d")
    count = int(lab.max()) + 1 if lab.size else 0
    ax.set_title(f"I = {p.I:g}, H/d = {p.H:g}, mu = {p.mu:g}: {count} vortices "
                 f"(frame {frame}, measured strain {strain:.2f})", fontsize=9)
    s = np.mod(pos[:, 1], H) / H
    x = np.mod(pos[:, 0] - s * offset, L) + s * offset
    return [[p.name, p.I, frame, i, x[i], s[i] * H, diam[i], int(lab[i])] for i in range(len(lab))]


def snapshots_figure(points: list[Point], out: Path) -> Entry:
    """Vortex snapshots at the highest and the lowest I of the largest-H frictional runs."""
    usable = lambda p: read_labels(p) is not None  # noqa: E731
    frictional, runs, h, not_run, no_value = largest_h_selection(points, usable)
    missing = missing_text(not_run, no_value, "vortex labels (/analysis/vortices/labels)")
    if not runs:
        for stale in ("snapshots.png", "snapshots.csv"):  # of an earlier call, when runs had labels
            (out / stale).unlink(missing_ok=True)
        no_value = [p for p in points if p.done]
        missing = missing_text([p for p in points if not p.done], no_value, "vortex labels")
        return Entry("snapshots.png", "skipped: no done run has /analysis/vortices/labels (runs made "
                     "before vortex labels were written); no snapshot figure", 0, missing)
    chosen = [runs[0]] + ([runs[-1]] if len(runs) > 1 else [])  # highest and lowest I
    fig, axes = plt.subplots(len(chosen), 1, figsize=(7, 5.6 * len(chosen)), squeeze=False)
    rows = []
    for ax, p in zip(axes[:, 0], chosen):
        rows += snapshot_panel(ax, p, *read_labels(p))
    fig.legend(handles=[Line2D([], [], ls="none", marker="o", color=c, label=t) for c, t in
                        ((plt.get_cmap("tab20").colors[0], "grains in a vortex (one colour per vortex)"),
                         (GREY, "grains in no vortex"))], loc="upper center", ncol=2, fontsize=7)
    write_csv(out / "snapshots.csv", ["point", "I", "frame", "id", "x_over_d", "y_over_d", "diameter_over_d",
                                      "vortex"], rows)
    finish(fig, out / "snapshots.png", missing_text(not_run, no_value, "vortex labels", NOTE_NAMES), top=0.6,
           dpi=200)  # grains of a 120 d cell stay disks
    return Entry("snapshots.png", "vortex snapshots (grains at true size, each vortex its colour) at I = "
                 + " and ".join(f"{p.I:g}" for p in chosen) + f", {friction_label(frictional)}, H/d = {h:g}",
                 len(chosen), missing)


def per_point_figures(points: list[Point], out: Path) -> list[Entry]:
    def summary(key):
        return lambda p: (p.value(key), p.value(key + "_err"))

    def over_h(p):
        h = p.value("cell_height") if math.isfinite(p.value("cell_height")) else p.H
        return p.value("vortex_size") / h, p.value("vortex_size_err") / h

    def i_h2(p):
        h = p.value("cell_height") if math.isfinite(p.value("cell_height")) else p.H
        return p.I * h ** 2

    I = lambda p: p.I  # noqa: E731
    return [
        scatter_figure(points, out, "diffusivity", "D t_i/d^2 against I for each H, hollow frictional, filled "
                       "frictionless, line D = 0.13 d^2 gamma_dot", "D", I, summary("diffusivity"),
                       (None, "diffusivity", "diffusivity_err"), ("I", r"$D\,t_i / d^2$"),
                       (lambda x: A_SHEAR * x, r"$D = 0.13\,d^2\dot\gamma$")),
        low_i_figure(points, out),
        scatter_figure(points, out, "vortex_size", "vortex size l/d against I for each H", "l", I,
                       summary("vortex_size"), (None, "vortex_size", "vortex_size_err"), ("I", r"$\ell / d$")),
        scatter_figure(points, out, "vortex_size_over_h", "l/H against I (H/d)^2 for each H (H/d measured)", "l",
                       i_h2, over_h, ("I_H2_over_d2", "l_over_H", "l_over_H_err"),
                       (r"$I\,(H/d)^2$", r"$\ell / H$")),
        scatter_figure(points, out, "diffusivity_over_dl", "D/(d l/t_i) against I for each H, line 0.08 I",
                       "D and l", I, summary("diffusivity_over_dl_ti"),
                       (None, "diffusivity_over_dl_ti", "diffusivity_over_dl_ti_err"),
                       ("I", r"$D / (d\,\ell / t_i)$"), (lambda x: C_VORTEX * x, r"$D/(d\ell/t_i) = 0.08\,I$")),
    ]


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", help="the sweep's results.csv")
    ap.add_argument("--runs", required=True, help="the sweep's runs directory (RUNS/POINT/run.h5)")
    ap.add_argument("--out", required=True, help="where to write the figures")
    args = ap.parse_args(argv)
    try:
        points = load_points(Path(args.results), Path(args.runs))
    except (OSError, KeyError, csv.Error) as e:
        print(f"figures: {args.results}: cannot read the results table ({e})", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    entries = [msd_figure(points, out, collapse=False)]
    entries += per_point_figures(points, out)
    entries.append(pair_correlation_figure(points, out))
    entries.append(msd_figure(points, out, collapse=True))
    entries.append(snapshots_figure(points, out))
    done = sum(p.done for p in points)
    lines = [f"# figures of {args.results}: {done} of {len(points)} sweep points done",
             "# every sweep point not run yet: missing.txt (one per line)",
             "# file | what it shows | points drawn | missing"]
    lines += [f"{e.file} | {e.what} | {e.drawn} | {e.missing or 'nothing'}" for e in entries]
    (out / "missing.txt").write_text("".join(f"{p.name}\n" for p in points if not p.done))
    tmp = out / "index.txt.tmp"
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(out / "index.txt")
    print(f"figures: {out}: {len(entries)} figures, {done} of {len(points)} points done", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
