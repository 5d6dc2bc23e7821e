"""The readings of the vortex size the paper leaves open, compared on the same saved frames.

For every done run of a sweep (optionally only some cell heights), `shearcell analyze RUN --set
analysis.KEY=VALUE --summary RUN/readings/NAME.json` recomputes the vortex statistics under each
reading, leaving the run's own files as they are. The table has, per reading and cell height and
friction: l/d at I = 0.1, the exponent b of l ~ I^-b fitted over the intermediate range of I (with
its standard error), and l_max / H (the largest l over I, against the measured H).

    /usr/bin/python3 workflow/readings.py DIR [--heights 20,60] [--out DIR/readings.csv]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import claims  # noqa: E402
import sweep as sweep_module  # noqa: E402

# name -> the analysis keys that differ from the defaults (the first is the engine's default).
READINGS = {
    "default": [],
    "touching_threshold": ["analysis.jamming_threshold=touching"],
    "pair_count": ["analysis.pair_weight=count"],
    "from_contact": ["analysis.pair_distance=contact"],
    "no_self_bin": ["analysis.self_pairs=false"],
    "touching_from_contact": ["analysis.jamming_threshold=touching", "analysis.pair_distance=contact"],
}
# Intermediate inertial numbers of the growth fit: below the collisional regime, above saturation.
FIT_RANGE = (0.002, 0.05)


def analyze(binary: Path, run: Path, name: str, sets: list[str]) -> dict:
    out = run / "readings" / f"{name}.json"
    if not out.exists():
        out.parent.mkdir(exist_ok=True)
        cmd = [str(binary), "analyze", str(run), "--quiet", "--summary", str(out)]
        for s in sets:
            cmd += ["--set", s]
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    with open(out) as f:
        return json.load(f)


def fit_exponent(points: list[tuple[float, float, float]]) -> tuple[float, float]:
    """l ~ I^-b by unweighted least squares in log-log (as workflow/claims.py fits it): (b, error)."""
    slope, err, _ = claims.fit_power([(i, l) for i, l, _ in points])
    return -slope, err


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="sweep directory (DIR/runs/POINT)")
    ap.add_argument("--heights", default="", help="comma-separated target H/d (default: all)")
    ap.add_argument("--out", default=None, help="table (default DIR/readings.csv)")
    args = ap.parse_args(argv)
    binary = sweep_module.default_binary()
    out_dir = Path(args.dir)
    heights = {float(h) for h in args.heights.split(",") if h}
    rows = []
    for run in sorted((out_dir / "runs").iterdir()):
        summary_path = run / "summary.json"
        if not summary_path.exists():
            continue
        with open(summary_path) as f:
            summary = json.load(f)
        config = (run / "config.toml").read_text()
        height = float(next(line.split("=")[1] for line in config.splitlines()
                            if line.startswith("height")).split("#")[0])
        if heights and height not in heights:
            continue
        for name, sets in READINGS.items():
            r = analyze(binary, run, name, sets)
            rows.append({"point": run.name, "reading": name, "height_target": height,
                         "cell_height": summary["cell_height"],
                         "friction": "frictional" if "friction = 0.0" not in config else "frictionless",
                         "inertial_number": summary["inertial_number_target"],
                         "vortex_size": r["vortex_size"], "vortex_size_err": r["vortex_size_err"],
                         "online_vortex_size": summary.get("vortex_size")})
    target = Path(args.out) if args.out else out_dir / "readings.csv"
    with open(target, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    # The comparison, one line per reading, cell height and friction.
    table = []
    groups = sorted({(r["reading"], r["height_target"], r["friction"]) for r in rows},
                    key=lambda k: (list(READINGS).index(k[0]), k[1], k[2]))
    for reading, height, friction in groups:
        g = [r for r in rows if (r["reading"], r["height_target"], r["friction"]) == (reading, height, friction)]
        at_01 = [r for r in g if math.isclose(r["inertial_number"], 0.1)]
        fit = [(r["inertial_number"], r["vortex_size"], r["vortex_size_err"]) for r in g
               if FIT_RANGE[0] <= r["inertial_number"] <= FIT_RANGE[1] and r["vortex_size"] > 0]
        b, b_err = fit_exponent(fit)
        largest = max(g, key=lambda r: r["vortex_size"])
        table.append({"reading": reading, "H/d": height, "friction": friction,
                      "l/d at I=0.1": at_01[0]["vortex_size"] if at_01 else math.nan,
                      "exponent b (l ~ I^-b)": b, "b_err": b_err,
                      "l_max/H": largest["vortex_size"] / largest["cell_height"], "points": len(g)})
    summary_target = target.with_name(target.stem + "_table.csv")
    with open(summary_target, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    for t in table:
        print(f"{t['reading']:>22} H={t['H/d']:>5g} {t['friction']:>12}: l(0.1) = {t['l/d at I=0.1']:.2f} d, "
              f"b = {t['exponent b (l ~ I^-b)']:.3f} +/- {t['b_err']:.3f}, l_max/H = {t['l_max/H']:.3f} "
              f"({t['points']} points)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
