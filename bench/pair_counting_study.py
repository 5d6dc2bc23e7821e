#!/usr/bin/python3
"""l under g(r)'s all-pairs counting settings, on the saved frames of a sweep's runs.

    bench/pair_counting_study.py SWEEP_DIR [--binary build/release/shearcell] [--out DIR]
                                 [--settings NAME,NAME,...] [--min-inertial I]

For every finished run in SWEEP_DIR/runs (frames saved), `shearcell analyze` computes l three
ways: far bins counted in reference snapshots (analysis.far_pairs = "counted"), the homogeneous
count (the default, all pairs counted within analysis.exact_pairs_within = 6 d), the homogeneous
count with the near bins counted in every 4th snapshot (analysis.near_pair_interval = 4), and the
homogeneous count from 4 d and from 3 d (analysis.exact_pairs_within = 4, 3). Prints, per run, l +/- its error for the first and the shift
of the others in units of that error, with the wall time of each `analyze`. --settings picks some
of them (the first named is the reference), --min-inertial the runs at I >= that.
"""
import argparse
import json
import pathlib
import subprocess
import sys
import time

SETTINGS = {
    "counted": ["--set", "analysis.far_pairs=counted"],
    "homogeneous": [],
    "homogeneous, near every 4th": ["--set", "analysis.near_pair_interval=4"],
    "homogeneous beyond 4 d": ["--set", "analysis.exact_pairs_within=4"],
    "homogeneous beyond 3 d": ["--set", "analysis.exact_pairs_within=3"],
}


def analyze(binary, run, extra, out):
    start = time.monotonic()
    subprocess.run([binary, "analyze", str(run), "--quiet", "--summary", str(out), *extra],
                   check=True)
    return json.loads(out.read_text()), time.monotonic() - start


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep_dir", type=pathlib.Path)
    ap.add_argument("--binary", default="build/release/shearcell")
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("pair_counting_study"))
    ap.add_argument("--settings", default=",".join(SETTINGS))
    ap.add_argument("--min-inertial", type=float, default=0.0)
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    names = args.settings.split(",")
    unknown = [n for n in names if n not in SETTINGS]
    if unknown:
        sys.exit(f"pair_counting_study: --settings: unknown {unknown}; known: {list(SETTINGS)}")
    runs = [p.parent for p in sorted((args.sweep_dir / "runs").glob("*/summary.json"))
            if json.loads(p.read_text()).get("inertial_number_target", 0) >= args.min_inertial]
    if not runs:
        sys.exit(f"pair_counting_study: no finished runs in {args.sweep_dir / 'runs'}")
    print("| run | l (" + names[0] + ") | " + " | ".join(f"{n}: shift / err" for n in names[1:]) +
          " | analyze s: " + ", ".join(names) + " |")
    print("|---|---|" + "---|" * (len(names) - 1) + "---|")
    for run in runs:
        results = {n: analyze(args.binary, run, SETTINGS[n], args.out / f"{run.name}-{i}.json")
                   for i, n in enumerate(names)}
        base, _ = results[names[0]]
        l, err = base["vortex_size"], base["vortex_size_err"]
        if l is None or not err:
            continue
        shifts = " | ".join(f"{(results[n][0]['vortex_size'] - l) / err:+.2f}" for n in names[1:])
        times = ", ".join(f"{results[n][1]:.2f}" for n in names)
        print(f"| {run.name} | {l:.4f} +/- {err:.4f} | {shifts} | {times} |", flush=True)


if __name__ == "__main__":
    main()
