#!/usr/bin/python3
"""What accuracy costs in time: one knob at a time from the defaults of configs/paper_frictional.toml.

For each inertial number (0.1 and 0.01) and each knob (time step, stiffness, precision, neighbour skin,
servo gain, vortex snapshots) the script runs `shearcell run configs/paper_frictional.toml --set ...`
with a fixed steady strain (so every setting is measured over the same window), reads summary.json
and writes docs/accuracy.md (tables, "defaults it justifies") and docs/accuracy.png (error against
wall time per measured strain).

Runs are cached: one directory per distinct set of overrides under --work-dir; a directory whose
summary.json exists is not run again, so re-running the script only regenerates the document.
The snapshot knob needs no new dynamics: one run saves 500 frames, and `shearcell analyze` recomputes
the vortex statistics from 10, 30, 100 and 300 of them (copies of that run, one per setting).

    /usr/bin/python3 bench/accuracy_study.py --estimate     # the cost model only
    /usr/bin/python3 bench/accuracy_study.py                # full study (~16 min CPU, 25 min wall when shared)
    /usr/bin/python3 bench/accuracy_study.py --quick        # smoke mode, document in the work dir
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# Knobs: config key, settings, default, reference ("finest"; the default where none is finer).
@dataclass
class Knob:
    name: str        # short name used in tables and the plot
    key: str         # config key
    values: list     # settings, as given on the command line
    default: object
    reference: object
    reference_why: str
    colour: str
    is_analysis: bool = False  # recomputed with `shearcell analyze` from one run's frames


KNOBS = [
    Knob("timestep", "run.timestep", [0.1, 0.05, 0.02, 0.01, 0.005], 0.02, 0.005,
         "finest step (t_c/200)", "tab:blue"),
    Knob("stiffness", "contact.stiffness", [1e2, 1e3, 1e4, 1e5], 1e3, 1e5,
         "stiffest grains (closest to the rigid limit)", "tab:orange"),
    Knob("precision", "run.precision", ["double", "mixed"], "double", "double",
         "double precision throughout", "tab:green"),
    Knob("skin", "neighbor.skin", [0.1, 0.2, 0.3, 0.5], 0.3, 0.3,
         "the default (the skin changes no physics)", "tab:red"),
    Knob("servo gain", "flow.servo_gain", [5e-4, 2e-3, 1e-2], 2e-3, 2e-3,
         "the default (no gain is finer)", "tab:purple"),
    Knob("snapshots", "analysis.snapshots", [10, 30, 100, 300], 100, 300,
         "most snapshots", "tab:brown", is_analysis=True),
]

QUANTITIES = [  # summary key, label, short label
    ("effective_friction", "effective friction mu_eff", "mu_eff"),
    ("packing_fraction", "packing fraction phi", "phi"),
    ("diffusivity", "diffusivity D t_i/d^2", "D"),
    ("vortex_size", "vortex size l/d", "l"),
]

# Contact duration at the defaults (timestep 0.02 of it is 1.0302e-3 t_i, from summary.json).
DT_DEFAULT = 1.0302259e-3


@dataclass
class Scene:
    inertial: float
    steady: float
    measure: float
    frame_interval: float          # 100 frames per window (so 100 snapshots are all frames)
    dense_frame_interval: float    # 500 frames: the run the snapshot knob re-analyses


def scenes(quick):
    if quick:
        return [Scene(0.1, 1.0, 3.0, 0.03, 0.006), Scene(0.01, 0.5, 1.0, 0.01, 0.002)]
    # I = 0.01 measures 20 strains, not 25, to keep the study within ~40 min of one core; the MSD fit
    # then spans t gamma_dot in [2, 4] (analysis.fit_from = 2 up to a fifth of the window).
    return [Scene(0.1, 3.0, 25.0, 0.25, 0.05), Scene(0.01, 3.0, 20.0, 0.2, 0.04)]


def fmt_value(v):
    if isinstance(v, str):
        return v
    if isinstance(v, int):
        return str(v)
    if v >= 100:
        return f"{v:.0e}".replace("e+0", "e")
    return f"{v:g}"


def set_text(v):
    return v if isinstance(v, str) else repr(v)


def run_name(scene, overrides):
    tag = "_".join(f"{k.split('.')[-1]}={fmt_value(v)}" for k, v in sorted(overrides.items())) or "default"
    return f"I{scene.inertial:g}_s{scene.steady:g}_m{scene.measure:g}_{tag}"


def knob_settings(knob, quick):
    if not quick:
        return list(knob.values)
    # Smoke mode: the default and the coarsest (cheapest) other setting.
    other = next(v for v in knob.values if v != knob.default)
    return [other, knob.default]


def knob_reference(knob, settings):
    return knob.reference if knob.reference in settings else knob.default


def estimate_dt(overrides):
    dt = DT_DEFAULT * overrides.get("run.timestep", 0.02) / 0.02
    return dt * math.sqrt(1e3 / overrides.get("contact.stiffness", 1e3))


def plan(quick):
    """Every distinct simulation: (scene, overrides), cheapest first within a scene."""
    jobs = []
    for sc in scenes(quick):
        seen = {}
        for knob in KNOBS:
            if knob.is_analysis:
                continue
            for v in knob_settings(knob, quick):
                ov = {} if v == knob.default else {knob.key: v}
                seen[run_name(sc, ov)] = (sc, ov, False)
        seen[run_name(sc, {"output.frame_interval": sc.dense_frame_interval})] = (
            sc, {"output.frame_interval": sc.dense_frame_interval}, True)
        jobs += sorted(seen.values(), key=lambda j: 1 / estimate_dt(j[1]))
    return jobs


def estimate_seconds(sc, overrides, rate):
    grains = 402
    steps = (sc.steady + sc.measure) / (sc.inertial * estimate_dt(overrides))
    prepare = 70.0 / estimate_dt(overrides)  # compression: ~70 t_i
    return grains * (steps + prepare) / rate


def run_command(args, log_path):
    """Runs args, stderr to log_path; returns (exit code, wall s, cpu s)."""
    t0 = time.monotonic()
    with open(log_path, "w") as log:
        proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, cwd=ROOT)
        _, status, usage = os.wait4(proc.pid, 0)
        proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, time.monotonic() - t0, usage.ru_utime + usage.ru_stime


def simulate(binary, work, sc, overrides, log):
    d = os.path.join(work, run_name(sc, overrides))
    if os.path.exists(os.path.join(d, "summary.json")):
        return d
    if os.path.exists(os.path.join(d, "failed.json")):
        log(f"  {os.path.basename(d)}: failed before (remove {d}/failed.json to retry)")
        return d
    if os.path.isdir(d):
        shutil.rmtree(d)  # an interrupted run of ours: start it again
    sets = {"flow.inertial_number": sc.inertial, "run.steady_strain": sc.steady,
            "run.measure_strain": sc.measure, "output.frame_interval": sc.frame_interval,
            "output.checkpoint_minutes": 1e6}
    sets.update(overrides)
    args = [binary, "run", os.path.join(ROOT, "configs", "paper_frictional.toml"), "--out", d, "--threads", "1"]
    for k, v in sets.items():
        args += ["--set", f"{k}={set_text(v)}"]
    log_path = d + ".log"
    log(f"  run {os.path.basename(d)} ...")
    code, wall, cpu = run_command(args, log_path)
    os.makedirs(d, exist_ok=True)
    meta = {"command": args, "exit": code, "wall_seconds": wall, "cpu_seconds": cpu,
            "load_average": os.getloadavg(), "finished": time.strftime("%Y-%m-%d %H:%M:%S")}
    shutil.move(log_path, os.path.join(d, "stderr.txt"))
    with open(os.path.join(d, "meta.json"), "w") as f:
        json.dump(meta, f, indent=1)
    if code != 0:
        with open(os.path.join(d, "failed.json"), "w") as f:
            json.dump(meta, f, indent=1)
        log(f"    FAILED (exit {code}), see {d}/stderr.txt")
    else:
        log(f"    {wall:.1f} s wall, {cpu:.1f} s cpu")
    return d


# Seeds of the snapshot choice: seed 1 (the run's own) is the one tabulated; the others give the
# scatter of l between subsets of the same frames (the snapshot sampling error, measured).
SUBSET_SEEDS = [1, 2, 3, 4, 5]


def subset_dir(base, snapshots, seed):
    return f"{base}_snapshots={snapshots}" + ("" if seed == 1 else f"_seed={seed}")


def reanalyse(binary, base, snapshots, seed, log):
    d = subset_dir(base, snapshots, seed)
    if os.path.exists(os.path.join(d, "summary.json")):
        return d
    if os.path.isdir(d):
        shutil.rmtree(d)
    os.makedirs(d)
    shutil.copy(os.path.join(base, "run.h5"), os.path.join(d, "run.h5"))
    # `analyze` takes only analysis.* overrides, and draws the snapshots from run.seed: the copy's
    # config gets the seed (nothing else in `analyze` uses it).
    with open(os.path.join(base, "config.toml")) as f:
        lines = f.read().splitlines(keepends=True)
    hits = [i for i, l in enumerate(lines) if l.startswith("seed = ")]
    if len(hits) != 1:
        sys.exit(f"{base}/config.toml: expected one 'seed = ' line, found {len(hits)}")
    lines[hits[0]] = f"seed = {seed}\n"
    with open(os.path.join(d, "config.toml"), "w") as f:
        f.writelines(lines)
    args = [binary, "analyze", d, "--set", f"analysis.snapshots={snapshots}", "--quiet",
            "--summary", os.path.join(d, "summary.json")]
    log(f"  analyze {os.path.basename(d)} ...")
    code, wall, cpu = run_command(args, os.path.join(d, "stderr.txt"))
    with open(os.path.join(d, "meta.json"), "w") as f:
        json.dump({"command": args, "exit": code, "wall_seconds": wall, "cpu_seconds": cpu,
                   "load_average": os.getloadavg()}, f, indent=1)
    if code != 0:
        log(f"    FAILED (exit {code})")
    if seed != 1:
        os.remove(os.path.join(d, "run.h5"))  # only its summary is needed
    return d


def load(d):
    out = {}
    for name in ("summary", "meta"):
        p = os.path.join(d, name + ".json")
        if os.path.exists(p):
            with open(p) as f:
                out[name] = json.load(f)
    return out


def num(s, key):
    v = s.get(key)
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


# ---------------------------------------------------------------------------------------------
# Collecting the results


@dataclass
class Row:
    setting: object
    summary: dict
    meta: dict
    raw_wall_per_strain: float = None  # s per measured strain, as measured
    cpu_share: float = None            # cpu / wall of the whole process
    wall_per_strain: float = None      # raw x cpu_share: the wall time on an unshared core (estimate)
    cost_kind: str = "simulation"
    dev: dict = field(default_factory=dict)  # quantity -> (dev, sigma, within, relative) or None
    subsets: list = field(default_factory=list)  # snapshot knob: l of each seeded subset


def wall_per_strain(s):
    """Wall seconds per measured strain: steps per strain / (particle-steps per second / grains).
    Steps per strain = 1 / (gamma_dot t_i * dt/t_i); the rate is over the measured window, so this is
    the measured window's wall time (force loop, list builds, servo, online MSD and vortex analysis,
    frame writes) divided by its strain; preparation and the steady phase are excluded."""
    rate, dt, gd = num(s, "particle_steps_per_second"), num(s, "timestep"), num(s, "shear_rate")
    if not rate or not dt or not gd:
        return None
    return s["grains"] / (rate * gd * dt)


def collect(work, quick):
    results = {}
    for sc in scenes(quick):
        per = {}
        for knob in KNOBS:
            settings = knob_settings(knob, quick)
            ref = knob_reference(knob, settings)
            rows = []
            for v in settings:
                if knob.is_analysis:
                    base = os.path.join(work, run_name(sc, {"output.frame_interval": sc.dense_frame_interval}))
                    r = load(f"{base}_snapshots={v}")
                    b = load(base)
                    if "summary" not in r or "summary" not in b:
                        continue
                    s = dict(b["summary"])
                    s.update(r["summary"])
                    row = Row(v, s, r.get("meta", {}), cost_kind="analysis")
                    ls = []
                    for seed in SUBSET_SEEDS:
                        sub = load(subset_dir(base, v, seed)).get("summary")
                        if sub and num(sub, "vortex_size") is not None:
                            ls.append(sub["vortex_size"])
                    row.subsets = ls
                    row.raw_wall_per_strain = r["meta"]["wall_seconds"] / b["summary"]["strain_measured"]
                    row.cpu_share = min(1.0, r["meta"]["cpu_seconds"] / max(r["meta"]["wall_seconds"], 1e-9))
                else:
                    ov = {} if v == knob.default else {knob.key: v}
                    r = load(os.path.join(work, run_name(sc, ov)))
                    if "summary" not in r:
                        rows.append(Row(v, {}, r.get("meta", {})))
                        continue
                    row = Row(v, r["summary"], r.get("meta", {}))
                    row.raw_wall_per_strain = wall_per_strain(r["summary"])
                    m = r.get("meta", {})
                    if m.get("wall_seconds"):
                        row.cpu_share = min(1.0, m["cpu_seconds"] / m["wall_seconds"])
                if row.raw_wall_per_strain is not None:
                    row.wall_per_strain = row.raw_wall_per_strain * (row.cpu_share or 1.0)
                rows.append(row)
            ref_row = next((r for r in rows if r.setting == ref and r.summary), None)
            for row in rows:
                if not row.summary or ref_row is None:
                    continue
                for q, _, _ in QUANTITIES:
                    if knob.is_analysis and q != "vortex_size":
                        continue
                    a, b = num(row.summary, q), num(ref_row.summary, q)
                    ea, eb = num(row.summary, q + "_err"), num(ref_row.summary, q + "_err")
                    if a is None or b is None:
                        row.dev[q] = None
                        continue
                    sigma = math.sqrt(ea ** 2 + eb ** 2) if ea is not None and eb is not None else None
                    within = None if sigma is None else abs(a - b) < 2 * sigma
                    row.dev[q] = (a - b, sigma, within, (a - b) / b if b else None)
            per[knob.name] = (settings, ref, rows, ref_row)
        results[sc.inertial] = (sc, per)
    return results


# ---------------------------------------------------------------------------------------------
# The document


def fmt_pm(v, e):
    if v is None:
        return "—"
    if e is None or e <= 0:
        return f"{v:.4g}"
    digits = max(0, 1 - int(math.floor(math.log10(e))))
    return f"{v:.{digits}f} ± {e:.{digits}f}"


def fmt_dev(d, absolute=False):
    if d is None:
        return "—"
    dev, sigma, within, rel = d
    if dev == 0:
        return "reference" if sigma is not None else "0"
    text = f"{dev:+.4f}" if absolute or rel is None else f"{100 * rel:+.1f} %"
    if sigma is None or sigma == 0:
        return text + " (no error)"
    n = abs(dev) / sigma
    return text + (f" ({n:.1f}σ, within noise)" if within else f" (**{n:.1f}σ**)")


def fmt_time(t):
    if t is None:
        return "—"
    return f"{t:.3g}"


def subset_text(r):
    if len(r.subsets) < 2:
        return "—"
    m = sum(r.subsets) / len(r.subsets)
    sd = math.sqrt(sum((x - m) ** 2 for x in r.subsets) / (len(r.subsets) - 1))
    return f"{m:.3f}, {sd:.3f} ({100 * sd / m:.1f} %)"


def error_check(results):
    """Scatter of runs that change no physics (the skin settings, mixed precision: only round-off and
    the order of operations differ, so they are independent trajectories of one system) against
    their quoted errors: sd of the values / rms of the *_err, and chi^2 per degree of freedom."""
    out = []
    for I, (sc, per) in results.items():
        rows = [r for r in per["skin"][2] if r.summary] + [r for r in per["precision"][2]
                                                           if r.summary and r.setting != "double"]
        cells = []
        for q, _, short in QUANTITIES:
            v = [(num(r.summary, q), num(r.summary, q + "_err")) for r in rows]
            v = [(a, e) for a, e in v if a is not None and e]
            if len(v) < 3:
                cells.append(f"{short}: too few runs")
                continue
            w = [1 / e ** 2 for _, e in v]
            mean = sum(a * wi for (a, _), wi in zip(v, w)) / sum(w)
            chi2 = sum((a - mean) ** 2 * wi for (a, _), wi in zip(v, w)) / (len(v) - 1)
            m = sum(a for a, _ in v) / len(v)
            sd = math.sqrt(sum((a - m) ** 2 for a, _ in v) / (len(v) - 1))
            rms = math.sqrt(sum(e ** 2 for _, e in v) / len(v))
            cells.append(f"{short}: sd {sd:.3g} against rms err {rms:.3g} (ratio {sd / rms:.2f}, chi²/dof {chi2:.2f})")
        out.append(f"- I = {I:g}, {len(rows)} runs: " + "; ".join(cells) + ".")
    return "\n".join(out)


def table(knob, sc, settings, ref, rows, ref_row):
    lines = []
    if knob.is_analysis:
        lines.append(f"| snapshots | used | l/d (seed 1) | dev of l | l over {len(SUBSET_SEEDS)} subsets: mean, scatter (sd) | "
                     f"analyze wall / strain (s) | cpu/wall | est. unshared (s) | cost vs {fmt_value(ref)} |")
        lines.append("|---|---|---|---|---|---|---|---|---|")
        for r in rows:
            s = r.summary
            cost = r.wall_per_strain / ref_row.wall_per_strain if ref_row and r.wall_per_strain else None
            dev = "reference" if r is ref_row else fmt_dev(r.dev.get("vortex_size"))
            lines.append(f"| {fmt_value(r.setting)} | {s.get('vortex_snapshots', '—')} | "
                         f"{fmt_pm(num(s, 'vortex_size'), num(s, 'vortex_size_err'))} | {dev} | {subset_text(r)} | "
                         f"{fmt_time(r.raw_wall_per_strain)} | {100 * r.cpu_share:.0f} % | {fmt_time(r.wall_per_strain)} | "
                         f"{'—' if cost is None else f'{cost:.2f}'} |")
        return "\n".join(lines)
    head = ["setting"]
    for q, _, short in QUANTITIES:
        head += [short, f"dev {short}"]
    head += ["sigma_yy/P", "Mparticle-steps/s", "wall / strain (s)", "cpu/wall", "est. unshared (s)", "cost vs ref"]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))
    for r in rows:
        tags = (["default"] if r.setting == knob.default else []) + (["ref"] if r.setting == ref else [])
        mark = f" ({', '.join(tags)})" if tags else ""
        cells = [f"{fmt_value(r.setting)}{mark}"]
        if not r.summary:
            code = r.meta.get("exit", "not run")
            cells += [f"failed (exit {code})"] + ["—"] * (len(head) - 2)
            lines.append("| " + " | ".join(cells) + " |")
            continue
        s = r.summary
        for q, _, _ in QUANTITIES:
            cells.append(fmt_pm(num(s, q), num(s, q + "_err")))
            cells.append("reference" if r is ref_row else fmt_dev(r.dev.get(q), absolute=(q == "packing_fraction")))
        cells.append(fmt_pm(num(s, "pressure_ratio"), num(s, "pressure_ratio_err")))
        rate = num(s, "particle_steps_per_second")
        cells.append("—" if rate is None else f"{rate / 1e6:.1f}")
        cells.append(fmt_time(r.raw_wall_per_strain))
        cells.append("—" if r.cpu_share is None else f"{100 * r.cpu_share:.0f} %")
        cells.append(fmt_time(r.wall_per_strain))
        if r is ref_row:
            cells.append("1")
        elif ref_row and r.wall_per_strain and ref_row.wall_per_strain:
            ratio = ref_row.wall_per_strain / r.wall_per_strain
            cells.append(f"{ratio:.2f}x less" if ratio >= 1 else f"{1 / ratio:.2f}x more")
        else:
            cells.append("—")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def dev_phrase(row, q, short):
    d = row.dev.get(q)
    if d is None:
        return f"{short} n/a"
    dev, sigma, within, rel = d
    size = f"{dev:+.4f}" if q == "packing_fraction" else f"{100 * rel:+.1f} %"
    if dev == 0:
        return f"{short} identical"
    verdict = "within noise" if within else ("no error bar" if within is None else f"{abs(dev) / sigma:.1f}σ")
    return f"{short} {size} ({verdict})"


def justify(results):
    """The "defaults it justifies" bullets, from the figures."""
    out = []
    for I, (sc, per) in results.items():
        out.append(f"\n**I = {I:g}** ({sc.measure:g} measured strains)\n")
        for knob in KNOBS:
            settings, ref, rows, ref_row = per[knob.name]
            by = {r.setting: r for r in rows if r.summary}
            if ref_row is None or knob.default not in by:
                out.append(f"- {knob.name}: incomplete")
                continue
            d = by[knob.default]
            if knob.is_analysis:
                parts = []
                for r in rows:
                    if r is ref_row:
                        continue
                    parts.append(f"{fmt_value(r.setting)}: {dev_phrase(r, 'vortex_size', 'l')}, "
                                 f"l = {fmt_pm(num(r.summary, 'vortex_size'), num(r.summary, 'vortex_size_err'))}, "
                                 f"subset scatter {subset_text(r)}, {r.wall_per_strain:.3g} s per strain")
                out.append(f"- {knob.name}: {fmt_value(knob.default)} is the default; against {fmt_value(ref)} "
                           f"(l = {fmt_pm(num(ref_row.summary, 'vortex_size'), num(ref_row.summary, 'vortex_size_err'))}, "
                           f"{ref_row.wall_per_strain:.3g} s of `analyze` per strain): " + "; ".join(parts) + ".")
                continue
            phrases = ", ".join(dev_phrase(d, q, short) for q, _, short in QUANTITIES)
            if d is not ref_row:
                ratio = ref_row.wall_per_strain / d.wall_per_strain
                text = (f"- {knob.name} {fmt_value(knob.default)} (default) against {fmt_value(ref)}: {phrases}; "
                        f"{ratio:.2f}x less wall per strain ({d.wall_per_strain:.3g} s against "
                        f"{ref_row.wall_per_strain:.3g} s).")
            else:
                text = f"- {knob.name} {fmt_value(knob.default)} (default, the reference; {d.wall_per_strain:.3g} s per strain)."
            others = []
            for r in rows:
                if r is d or r is ref_row or not r.summary:
                    continue
                ratio = d.wall_per_strain / r.wall_per_strain
                cost = f"{ratio:.2f}x less" if ratio >= 1 else f"{1 / ratio:.2f}x more"
                others.append(f"{fmt_value(r.setting)}: " + ", ".join(dev_phrase(r, q, s) for q, _, s in QUANTITIES)
                              + f", {cost} wall than the default")
            if knob.name == "servo gain":
                text += " Pressure held to (sigma_yy/P err): " + ", ".join(
                    f"{fmt_value(r.setting)}: {fmt_pm(num(r.summary, 'pressure_ratio'), num(r.summary, 'pressure_ratio_err'))}"
                    for r in rows if r.summary) + "."
            failed = [fmt_value(r.setting) for r in rows if not r.summary]
            if others:
                text += " Other settings against the reference: " + "; ".join(others) + "."
            if failed:
                text += f" Failed: {', '.join(failed)}."
            out.append(text)
    return "\n".join(out)


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    inert = list(results)
    fig, axes = plt.subplots(len(inert), len(QUANTITIES), figsize=(4.2 * len(QUANTITIES), 3.9 * len(inert)),
                             squeeze=False)
    for i, I in enumerate(inert):
        sc, per = results[I]
        for j, (q, label, short) in enumerate(QUANTITIES):
            ax = axes[i][j]
            pts = []
            for knob in KNOBS:
                if knob.is_analysis and q != "vortex_size":
                    continue
                settings, ref, rows, ref_row = per[knob.name]
                for r in rows:
                    d = r.dev.get(q)
                    if d is None or r.wall_per_strain is None or d[3] is None:
                        continue
                    pts.append((knob, r, abs(d[3]), d))
            if not pts:
                ax.set_title(f"{short}, I = {I:g}", fontsize=10)
                ax.text(0.5, 0.5, "no values (window too short)", ha="center", transform=ax.transAxes)
                continue
            nonzero = [p[2] for p in pts if p[2] > 0]
            floor = min(nonzero) / 4 if nonzero else 1e-4
            # The typical 2-sigma level of a difference between two runs (median over the simulated
            # points): below it a deviation is not resolved by this study.
            noise = sorted(2 * p[3][1] / abs(num(per[p[0].name][3].summary, q)) for p in pts
                           if p[3][1] and p[2] > 0 and not p[0].is_analysis)
            if noise:
                ax.axhspan(floor, noise[len(noise) // 2], color="0.85", alpha=0.6, lw=0, zorder=0)
            for knob in KNOBS:
                order = {v: k for k, v in enumerate(per[knob.name][0])}
                mine = sorted([p for p in pts if p[0] is knob], key=lambda p: order[p[1].setting])
                if not mine:
                    continue
                xs = [p[1].wall_per_strain for p in mine]
                ys = [max(p[2], floor) for p in mine]
                ax.plot(xs, ys, "-", color=knob.colour, lw=0.7, alpha=0.35)
                for p, x, y in zip(mine, xs, ys):
                    r, d = p[1], p[3]
                    is_ref = p[2] == 0
                    marker = "v" if is_ref else ("D" if knob.is_analysis else "o")
                    face = knob.colour if (is_ref or d[2] is False) else "white"
                    ax.plot([x], [y], marker, ms=7, mfc=face, mec=knob.colour, mew=1.5)
                    if not is_ref:  # labels alternate sides, so settings of equal cost stay legible
                        left = order[r.setting] % 2 == 1
                        ax.annotate(fmt_value(r.setting), (x, y), xytext=(-4 if left else 4, 2),
                                    textcoords="offset points", fontsize=7, color=knob.colour,
                                    ha="right" if left else "left")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.axhline(floor, color="0.6", lw=0.6, ls=":")
            ax.set_title(f"{short}, I = {I:g}", fontsize=10)
            ax.set_xlabel("wall time per measured strain (s, unshared core)", fontsize=9)
            if j == 0:
                ax.set_ylabel("|relative deviation| from the knob's reference")
            ax.grid(True, which="major", alpha=0.3)
            ax.tick_params(labelsize=8)
    handles = [Line2D([], [], color=k.colour, marker="D" if k.is_analysis else "o", ls="-",
                      label=k.name + (" (analysis cost only)" if k.is_analysis else "")) for k in KNOBS]
    handles += [Line2D([], [], color="0.3", marker="o", mfc="0.3", ls="", label="outside 2σ (significant)"),
                Line2D([], [], color="0.3", marker="o", mfc="white", ls="", label="within noise"),
                Line2D([], [], color="0.3", marker="v", ls="", label="reference (0, drawn on the floor)"),
                Patch(color="0.85", label="below the median 2σ of a difference (unresolved)")]
    fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=8.5, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def git_state():
    def q(*a):
        try:
            return subprocess.run(["git", *a], cwd=ROOT, capture_output=True, text=True, timeout=20).stdout.strip()
        except Exception:
            return "?"
    return q("rev-parse", "--short", "HEAD"), len([l for l in q("status", "--short", "--untracked-files=no").splitlines() if l])


def record_binary(binary, work):
    """The engine the cached runs came from, written once per work dir (the tree moves on)."""
    path = os.path.join(work, "binary.json")
    if os.path.exists(path):
        return
    import hashlib
    head, dirty = git_state()
    with open(binary, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    with open(path, "w") as f:
        json.dump({"binary": binary, "sha256": digest, "git_head": head, "uncommitted_files": dirty,
                   "recorded": time.strftime("%Y-%m-%d %H:%M:%S")}, f, indent=1)


def document(results, work, doc_path, png_path, quick, study_info):
    b = {}
    if os.path.exists(os.path.join(work, "binary.json")):
        with open(os.path.join(work, "binary.json")) as f:
            b = json.load(f)
    head, dirty = b.get("git_head", "?"), b.get("uncommitted_files", 0)
    sc_text = "; ".join(f"I = {I:g}: steady strain {sc.steady:g}, measured {sc.measure:g}, frames every {sc.frame_interval:g}"
                        for I, (sc, _) in results.items())
    sc_text += " (100 frames per window, so the default 100 snapshots are all the frames)"
    runs = [d for d in os.listdir(work) if os.path.isdir(os.path.join(work, d))]
    wall_total = 0.0
    cpu_total = 0.0
    for d in runs:
        m = load(os.path.join(work, d)).get("meta")
        if m:
            wall_total += m.get("wall_seconds", 0)
            cpu_total += m.get("cpu_seconds", 0)
    L = []
    L.append("# What accuracy costs in time")
    L.append("")
    if quick:
        L.append("**Smoke mode (`--quick`): a few strains, two settings per knob; the figures mean nothing.**\n")
    L.append("Generated by `bench/accuracy_study.py` (`--no-run` regenerates it from the runs cached in "
             "its `--work-dir`). Scene: `configs/paper_frictional.toml` (H = 20 d, 402 grains, mu = 0.5, "
             f"polydispersity 0.2, e = 0.5, k_n = 1000 P), {sc_text}. Each knob is moved alone from the "
             "defaults; everything else, the seed included, is the same.")
    L.append("")
    L.append(f"Engine: build of commit `{head}`" + (f" with {dirty} uncommitted files" if dirty else "")
             + (f" (binary sha256 {b['sha256'][:12]})" if b else "")
             + f" (`cmake -DCMAKE_BUILD_TYPE=Release`, host SIMD), `--threads 1`, run one at a time on a 2-core machine "
             f"shared with other jobs. {len(runs)} run or analysis directories; {wall_total / 60:.1f} min wall, "
             f"{cpu_total / 60:.1f} min CPU in all (preparation included).")
    L.append("")
    L.append("## Definitions")
    L.append("")
    L.append("- **Deviation**: value minus the value at the knob's reference setting (relative, except phi: "
             "absolute). References: " + "; ".join(f"{k.name} {fmt_value(k.reference)} ({k.reference_why})" for k in KNOBS) + ".")
    L.append("- **Within noise**: |dev| < 2 sqrt(err_a^2 + err_b^2), with the `*_err` standard errors of summary.json "
             "(block errors: 25 strain blocks for mu_eff and phi, 5 time blocks for D, 10 snapshot blocks for l). "
             "The runs share the seed, but they decorrelate within a strain or so, so the two errors are treated as "
             "independent. The σ given is that combined error: 2σ is the threshold. **Bold** marks a deviation outside it.")
    L.append("- **Wall / strain**: wall seconds per measured strain = grains / (`particle_steps_per_second` x "
             "`shear_rate` x `timestep`), i.e. steps per strain over the measured window's particle rate: "
             "the measured window only (forces, list builds, servo, the online MSD and 100-snapshot vortex analysis, "
             "100 frame writes), without preparation or the steady phase. `cost vs ref` is the ratio to the reference "
             "setting. For the snapshot knob the cost is the wall time of `shearcell analyze` (reading the chosen "
             "frames, Delaunay + vortex detection, g(r), the MSD from the frames) per measured strain: the dynamics "
             "are the same run for every setting, only the analysis changes.")
    L.append("- **cpu/wall**: CPU over wall time of the whole process (`wait4` rusage). The machine was shared with "
             "other jobs (a benchmark, compilers), so a run often got only part of its core. **est. unshared** = "
             "wall / strain x cpu/wall estimates the wall time the measured window would take on a core of its own "
             "(it assumes the sharing was even over the run); the plot, `cost vs ref` and the bullets use it.")
    L.append("")
    L.append("![error against wall time per strain](" + os.path.relpath(png_path, os.path.dirname(doc_path)) + ")")
    L.append("")
    L.append("*Each marker a setting (labelled), each colour a knob; filled: outside 2σ, hollow: within noise. "
             "Triangles on the dotted floor are the references (zero deviation). Grey band: below the median 2σ "
             "of a difference between two runs, i.e. what this study cannot resolve. Lines join a knob's settings "
             "in order. x: estimated wall time per measured strain on an unshared core; for the snapshots, the "
             "time of `shearcell analyze` only.*")
    L.append("")
    L.append("## Defaults it justifies")
    L.append("")
    L.append(study_info.get("verdict", "").strip() or "(see the figures below)")
    L.append("")
    L.append("Figures behind it, generated:")
    L.append(justify(results))
    L.append("")
    L.append("## How good are the error bars")
    L.append("")
    L.append("Runs that change no physics (skin 0.1, 0.2, 0.3, 0.5 and mixed precision: independent trajectories "
             "of the same system) scatter like this against their quoted standard errors (a ratio near 1 and "
             "chi²/dof near 1 mean the `*_err` are right; few runs, so ±40 % on the ratio):")
    L.append("")
    L.append(error_check(results))
    L.append("")
    L.append("The snapshot tables add the other half for l: the scatter of l between random subsets of the same "
             "frames (the snapshot sampling error alone).")
    L.append("")
    for I, (sc, per) in results.items():
        L.append(f"## I = {I:g}")
        L.append("")
        for knob in KNOBS:
            settings, ref, rows, ref_row = per[knob.name]
            L.append(f"### {knob.name} (`{knob.key}`), I = {I:g}")
            L.append("")
            if knob.is_analysis:
                L.append(f"One run with frames every {sc.dense_frame_interval:g} strain "
                         f"({int(round(sc.measure / sc.dense_frame_interval))} frames), re-analysed; mu_eff, phi and D "
                         "are that one trajectory's for every setting (the D of `analyze` comes from the frames).")
                L.append("")
            L.append(table(knob, sc, settings, ref, rows, ref_row))
            L.append("")
    # Sections written by other studies (bench/servo_study.py) follow SERVO_MARKER: keep them.
    kept = ""
    if os.path.exists(doc_path):
        with open(doc_path) as f:
            old = f.read()
        if SERVO_MARKER in old:
            kept = old[old.index(SERVO_MARKER):]
    with open(doc_path, "w") as f:
        f.write("\n".join(L) + "\n" + ("\n" + kept if kept else ""))


SERVO_MARKER = "<!-- sections below: other studies, kept when this script rewrites the file -->"


# The hand-written reading of the full study's figures, placed under "Defaults it justifies" (the
# generated figures follow it). It describes the cached results it was written from; re-read it when
# the engine or the study changes.
VERDICT = """
Costs are estimated unshared wall seconds per measured strain of the 402-grain scene on one core; the
default costs 0.13 s (I = 0.1) and 1.1 s (I = 0.01). With 25 (20) strains, a difference between two runs
is resolved only above about 2 % in mu_eff, 0.001 in phi, 30-40 % in D and 3-7 % in l (the grey band of
the figure).

- **Time step 0.02 t_c.** No observable moves outside the noise between 0.05 and 0.005 (mu_eff within
  2 % of t_c/200 at both I), while t_c/200 costs 3.8-4.8x the default. 0.05 is 2.2-2.3x cheaper than
  0.02 and also within noise, so this study does not by itself require 0.02; the step is kept for the
  collision-level accuracy (restitution error <= 1 % at t_c/50, O(dt^2), ARCHITECTURE.md). Of the 32
  comparisons for steps 0.1-0.01, 4 pass 2σ, all at 2.2-2.3σ (l and phi for 0.02, phi and D for 0.1):
  what chance and the too-small phi and l errors (below) give, not a trend with the step.
- **Stiffness 1000 P.** The one knob that changes the physics: against 1e5 it lowers mu_eff by
  3.4 % (3.4σ, I = 0.1) and 2.6 % (2.1σ, I = 0.01) and raises phi by 0.002 at I = 0.01, for 10-11x less
  cost. 1e4 is within noise of 1e5 everywhere at 3.1-3.6x the default's cost; 1e2 is out (mu_eff -10 %,
  phi +0.019, l +9 to +35 %). Keep 1e3 to compare with the paper; use 1e4 for rigid-limit numbers.
- **Precision "double".** "mixed" buys nothing at this size (1.03x less at I = 0.1, 1.05x more at
  I = 0.01: within the ~10 % cost noise) and changes nothing outside noise but phi at I = 0.1 (2.5σ).
- **Skin 0.3 d.** It changes no physics (all within noise bar one l at 2.6σ) and the cost by at most
  20 %: 0.1-0.2 are 1.2x faster at I = 0.1, all settings within 1.10-1.25 s at I = 0.01 (0.5 is 1.12x
  slower). 0.3 is within 20 % of the best at both I.
- **Servo gain: 1e-2 (the default since this study; it ran at 2e-3).** No cost, no change of
  the means; it sets how tightly P is held: the block error of sigma_yy/P is 0.045 / 0.020 / 0.013
  (I = 0.1) and 0.032 / 0.0056 / 0.0012 (I = 0.01) for 5e-4 / 2e-3 / 1e-2, so the default moved to
  1e-2 (scaled by 1000 / stiffness in the engine so the servo relaxes equally fast at any stiffness).
- **Snapshots 100.** The analysis is cheap (300 snapshots: 0.009-0.011 s of `analyze` per strain, 1-7 %
  of the simulation); 100 snapshots give l to about 3 % (scatter between subsets of the same frames),
  10 snapshots to 4-11 % (the tabulated 10-snapshot subset is 16 % low at I = 0.01). 300 would cost little more but needs at least 300
  frames (output.frame_interval <= measure_strain / 300).
- **Error bars.** mu_eff and D errors are right or conservative (scatter / error 0.45-1.08); phi and l
  scatter 1.6x their errors at I = 0.1 (1.0x at I = 0.01), and l has outliers (one 100-snapshot subset at I = 0.1 lies
  0.14 d, about 5 of its l_err, above four others). So a 2-4σ deviation of l or phi on its own is weak
  evidence of a knob effect.
"""


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--binary", default=os.path.join(ROOT, "build", "study", "shearcell"))
    p.add_argument("--work-dir", default=os.path.join(ROOT, "out", "accuracy"))
    p.add_argument("--doc", default=None, help="markdown output (default docs/accuracy.md; --quick: in the work dir)")
    p.add_argument("--quick", action="store_true", help="smoke mode: few strains, two settings per knob")
    p.add_argument("--estimate", action="store_true", help="print the cost model and stop")
    p.add_argument("--rate", type=float, default=2.5e7, help="particle-steps/s assumed by the estimate")
    p.add_argument("--no-run", action="store_true", help="only regenerate the document from cached runs")
    a = p.parse_args()
    work = os.path.join(a.work_dir, "quick") if a.quick else os.path.join(a.work_dir, "full")
    os.makedirs(work, exist_ok=True)
    doc = a.doc or (os.path.join(work, "accuracy.md") if a.quick else os.path.join(ROOT, "docs", "accuracy.md"))
    png = os.path.splitext(doc)[0] + ".png"

    def log(msg):
        print(msg, flush=True)

    jobs = plan(a.quick)
    total = 0.0
    log(f"{len(jobs)} simulations (+ {sum(len(knob_settings(k, a.quick)) for k in KNOBS if k.is_analysis) * 2} analyses);"
        f" estimate at {a.rate:.3g} particle-steps/s:")
    for sc, ov, _ in jobs:
        cached = os.path.exists(os.path.join(work, run_name(sc, ov), "summary.json"))
        t = estimate_seconds(sc, ov, a.rate)
        total += 0 if cached else t
        log(f"  {run_name(sc, ov):60s} {t:7.0f} s{'  (cached)' if cached else ''}")
    log(f"  to run: {total / 60:.1f} min of one core")
    if a.estimate:
        return 0
    if not a.no_run:
        if not os.access(a.binary, os.X_OK):
            sys.exit(f"no shearcell binary at {a.binary} (build it, or pass --binary)")
        record_binary(a.binary, work)
        t0 = time.monotonic()
        for sc, ov, dense in jobs:
            d = simulate(a.binary, work, sc, ov, log)
            if dense and os.path.exists(os.path.join(d, "summary.json")):
                for n in knob_settings(next(k for k in KNOBS if k.is_analysis), a.quick):
                    for seed in SUBSET_SEEDS[: 2 if a.quick else None]:
                        reanalyse(a.binary, d, n, seed, log)
        log(f"runs done in {(time.monotonic() - t0) / 60:.1f} min")
    results = collect(work, a.quick)
    info = {} if a.quick else {"verdict": VERDICT}
    plot(results, png)
    document(results, work, doc, png, a.quick, info)
    log(f"wrote {doc} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
