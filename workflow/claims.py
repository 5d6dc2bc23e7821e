"""The paper's claims against a sweep's results.csv, as numbers: one markdown table on stdout.

    /usr/bin/python3 workflow/claims.py DIR/results.csv

Claims (Kharel and Rognon): D = A d^2 gamma_dot with A ~ 0.13 at I >= 0.1; at the lowest I,
B = D / (d^2 gamma_dot) grows with H; l ~ d at I >= 0.1, l ~ I^-1/2 at intermediate I, up to
l_max ~ H / 4; D / (d l / t_i) ~ 0.08 I everywhere; the MSD leaves its short-time regime at
t ~ d / (l gamma_dot), at an MSD of about (0.3 d)^2. Units: d = 1, t_i = 1.
"""

from __future__ import annotations

import argparse
import csv
import math
import statistics
import sys

INTERMEDIATE = (0.002, 0.05)  # the range of I where l ~ I^-b is fitted
LOW_I = 0.002  # a cell's lowest I counts for B only at or below this


def load(path: str) -> list[dict]:
    rows = []
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["status"] != "done":
                continue
            out = dict(r)
            for k, v in r.items():
                try:
                    out[k] = float(v)
                except (TypeError, ValueError):
                    pass
            rows.append(out)
    return rows


def fit_power(points: list[tuple[float, float]]) -> tuple[float, float, int]:
    """log y = a + s log x by least squares: (s, its standard error, points)."""
    n = len(points)
    if n < 3:
        return math.nan, math.nan, n
    xs = [math.log(x) for x, _ in points]
    ys = [math.log(y) for _, y in points]
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    s = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    resid = sum((y - my - s * (x - mx)) ** 2 for x, y in zip(xs, ys))
    return s, math.sqrt(resid / (n - 2) / sxx), n


def fit_line(points: list[tuple[float, float]]) -> tuple[float, float]:
    n = len(points)
    if n < 2:
        return math.nan, math.nan
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    s = sum((x - mx) * (y - my) for x, y in points) / sxx
    if n < 3:
        return s, math.nan
    resid = sum((y - my - s * (x - mx)) ** 2 for x, y in points)
    return s, math.sqrt(resid / (n - 2) / sxx)


def fmt(v: float, digits: int = 3) -> str:
    return "n/a" if not math.isfinite(v) else f"{v:.{digits}g}"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results")
    args = ap.parse_args(argv)
    rows = load(args.results)
    frictions = [("frictional", 0.5), ("frictionless", 0.0)]
    heights = sorted({r["cell.height"] for r in rows})
    out = ["| claim | paper | friction | H/d | measured | points |", "|---|---|---|---|---|---|"]

    def rows_of(mu, h=None):
        return [r for r in rows if r["contact.friction"] == mu and (h is None or r["cell.height"] == h)
                and isinstance(r.get("diffusivity"), float)]

    for name, mu in frictions:
        for h in heights:
            g = rows_of(mu, h)
            high = [r["diffusivity_over_d2_gammadot"] for r in g if r["flow.inertial_number"] >= 0.1 - 1e-12]
            if high:
                spread = statistics.stdev(high) if len(high) > 1 else math.nan
                out.append(f"| A = D/(d^2 gamma_dot) at I >= 0.1 | 0.13 | {name} | {h:g} | "
                           f"{fmt(statistics.mean(high))} (spread {fmt(spread, 2)}) | {len(high)} |")
    for name, mu in frictions:
        lowest = []
        for h in heights:
            g = rows_of(mu, h)
            if g:
                r = min(g, key=lambda r: r["flow.inertial_number"])
                lowest.append((h, r["diffusivity_over_d2_gammadot"], r["flow.inertial_number"]))
        if lowest:
            # The slope only over cells run down to the low-I regime (I <= LOW_I).
            low = [(h, b) for h, b, i in lowest if i <= LOW_I * (1 + 1e-9)]
            slope, err = fit_line(low)
            text = ", ".join(f"H {h:g}: {fmt(b)} (I = {i:g}{'' if i <= LOW_I * (1 + 1e-9) else ', not low'})"
                             for h, b, i in lowest)
            out.append(f"| B at the lowest I grows with H | grows | {name} | all | {text}; slope dB/d(H/d) over "
                       f"I <= {LOW_I:g}: {fmt(slope)} +/- {fmt(err, 2)} | {len(low)} |")
    for name, mu in frictions:
        for h in heights:
            g = [r for r in rows_of(mu, h) if isinstance(r.get("vortex_size"), float)]
            high = [r["vortex_size"] for r in g if r["flow.inertial_number"] >= 0.1 - 1e-12]
            if high:
                out.append(f"| l at I >= 0.1 | ~ d | {name} | {h:g} | {fmt(statistics.mean(high))} d | {len(high)} |")
            mid = [(r["flow.inertial_number"], r["vortex_size"]) for r in g
                   if INTERMEDIATE[0] <= r["flow.inertial_number"] <= INTERMEDIATE[1]]
            s, e, n = fit_power(mid)
            if n >= 3:
                out.append(f"| l ~ I^-b at {INTERMEDIATE[0]:g} <= I <= {INTERMEDIATE[1]:g} | b = 1/2 | {name} | {h:g} | "
                           f"b = {fmt(-s)} +/- {fmt(e, 2)} | {n} |")
            if g:
                big = max(g, key=lambda r: r["vortex_size"])
                out.append(f"| l_max / H | ~ 1/4 | {name} | {h:g} | {fmt(big['vortex_size'] / big['cell_height'])} "
                           f"(at I = {big['flow.inertial_number']:g}) | {len(g)} |")
    for name, mu in frictions + [("both", None)]:
        g = [r for r in rows if (mu is None or r["contact.friction"] == mu)
             and isinstance(r.get("diffusivity_over_dl_ti"), float) and r["diffusivity_over_dl_ti"] > 0]
        if len(g) >= 2:
            logs = [math.log(r["diffusivity_over_dl_ti"] / r["flow.inertial_number"]) for r in g]
            c = math.exp(statistics.mean(logs))
            scatter = statistics.stdev(logs)
            s, e, n = fit_power([(r["flow.inertial_number"], r["diffusivity_over_dl_ti"]) for r in g])
            out.append(f"| D/(d l/t_i) = c I | c = 0.08, exponent 1 | {name} | all | c = {fmt(c)} "
                       f"(scatter x/÷ {fmt(math.exp(scatter), 3)}); free exponent {fmt(s)} +/- {fmt(e, 2)} | {n} |")
    for name, mu in frictions:
        g = [r for r in rows if r["contact.friction"] == mu and isinstance(r.get("msd_crossover_strain"), float)
             and isinstance(r.get("vortex_size"), float)]
        if g:
            products = [r["msd_crossover_strain"] * r["vortex_size"] for r in g]
            values = [math.sqrt(r["msd_crossover"]) for r in g if r["msd_crossover"] > 0]
            out.append(f"| MSD crossover at t gamma_dot = d/l | t gamma_dot l/d ~ 1 | {name} | all | "
                       f"{fmt(statistics.median(products))} (range {fmt(min(products), 2)}-{fmt(max(products), 2)}) | {len(g)} |")
            if values:
                out.append(f"| MSD at the crossover | ~ (0.3 d)^2 | {name} | all | ({fmt(statistics.median(values), 2)} d)^2 "
                           f"(range {fmt(min(values), 2)}-{fmt(max(values), 2)} d) | {len(values)} |")
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
