"""Does the pressure control move what is measured? The servo sweep (configs/sweeps/servo.toml)
against its default setting (flow.servo_gain = 0.01, flow.servo_filter = 5), as a markdown table.

    scripts/sweep.sh configs/sweeps/servo.toml --out out/servo --tiers i01,i001,i001_filter --no-figures
    /usr/bin/python3 bench/servo_study.py out/servo/results.csv

For each inertial number and setting: D t_i / d^2, l / d and sigma_yy / P, averaged over the seeds
run (errors: the runs' block errors combined, or the seed scatter when it is larger), and the
difference from the default in units of the combined error.
"""

from __future__ import annotations

import csv
import math
import statistics
import sys

DEFAULT = (0.01, 5.0)


def mean_and_error(values: list[float], errors: list[float]) -> tuple[float, float]:
    m = statistics.mean(values)
    block = math.sqrt(sum(e * e for e in errors)) / len(errors)
    scatter = statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else 0.0
    return m, max(block, scatter)


def main(argv: list[str]) -> int:
    with open(argv[0]) as f:
        rows = [r for r in csv.DictReader(f) if r["status"] == "done"]
    groups: dict[tuple[float, float, float], list[dict]] = {}
    for r in rows:
        key = (float(r["flow.inertial_number"]), float(r["flow.servo_gain"]), float(r["flow.servo_filter"]))
        groups.setdefault(key, []).append(r)
    quantities = [("diffusivity", "D t_i/d^2"), ("vortex_size", "l/d"), ("pressure_ratio", "sigma_yy/P")]
    print("| I | servo_gain | servo_filter | seeds | " + " | ".join(q[1] for q in quantities) +
          " | D: difference from default |")
    print("|---|---|---|---|" + "---|" * len(quantities) + "---|")
    for key in sorted(groups, key=lambda k: (-k[0], k[1], k[2])):
        g = groups[key]
        cells, stats = [], {}
        for name, _ in quantities:
            m, e = mean_and_error([float(r[name]) for r in g], [float(r[name + "_err"]) for r in g])
            stats[name] = (m, e)
            cells.append(f"{m:.4g} +/- {e:.2g}")
        default = groups.get((key[0], *DEFAULT))
        verdict = "(default)"
        if default and (key[1], key[2]) != DEFAULT:
            dm, de = mean_and_error([float(r["diffusivity"]) for r in default],
                                    [float(r["diffusivity_err"]) for r in default])
            m, e = stats["diffusivity"]
            verdict = f"{(m - dm) / math.hypot(e, de):+.1f} sigma ({100 * (m - dm) / dm:+.0f} %)"
        print(f"| {key[0]:g} | {key[1]:g} | {key[2]:g} | {len(g)} | " + " | ".join(cells) + f" | {verdict} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
