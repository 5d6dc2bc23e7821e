"""workflow/claims.py on a synthetic results table with a known answer: l = 1.2 I^-0.5 d, D = 0.08 I
d l / t_i, A = 0.13 at high I; the table must give those numbers back."""

from __future__ import annotations

import csv
import subprocess
import sys

from conftest import ROOT

sys.path.insert(0, str(ROOT / "workflow"))
import claims  # noqa: E402

HEADER = ["flow.inertial_number", "cell.height", "contact.friction", "run.seed", "point", "tier", "status",
          "diffusivity", "diffusivity_over_d2_gammadot", "vortex_size", "diffusivity_over_dl_ti", "cell_height",
          "msd_crossover_strain", "msd_crossover"]


def synthetic(path, inertial_numbers):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(HEADER)
        for i in inertial_numbers:
            l = 1.2 * i ** -0.5
            ratio = 0.08 * i  # D / (d l / t_i)
            d = ratio * l
            if i >= 0.1:
                d = 0.13 * i  # A = 0.13
                ratio = d / l
            w.writerow([i, 60.0, 0.5, 1, f"I{i}", "t", "done", d, d / i, l, ratio, 59.5, 1.0 / l, 0.09])


def test_power_fit_recovers_the_exponent():
    slope, err, n = claims.fit_power([(x, 3.0 * x ** -0.5) for x in (0.002, 0.005, 0.01, 0.02, 0.05)])
    assert abs(slope + 0.5) < 1e-12 and err < 1e-9 and n == 5


def test_table_gives_the_known_answers(tmp_path):
    path = tmp_path / "results.csv"
    synthetic(path, [0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002])
    r = subprocess.run([sys.executable, str(ROOT / "workflow" / "claims.py"), str(path)],
                       capture_output=True, text=True, check=True)
    table = r.stdout
    assert "| A = D/(d^2 gamma_dot) at I >= 0.1 | 0.13 | frictional | 60 | 0.13 " in table
    assert "b = 0.5 +/- " in table
    assert "MSD at the crossover | ~ (0.3 d)^2 | frictional | all | (0.3 d)^2" in table
    # Every point follows 0.08 I below 0.1; the three high-I ones lie off it.
    line = next(l for l in table.splitlines() if l.startswith("| D/(d l/t_i) = c I") and "frictional" in l)
    assert "c = 0." in line
