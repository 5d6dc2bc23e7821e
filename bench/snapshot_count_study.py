#!/usr/bin/python3
"""What fewer vortex snapshots cost in l's error, on the saved frames of a sweep's runs.

    bench/snapshot_count_study.py SWEEP_DIR [--min-inertial 0.1] [--counts 100,50,25]
                                  [--binary build/release/shearcell] [--out DIR]

For every finished run in SWEEP_DIR/runs with I >= MIN_INERTIAL (frames saved, 100 over the 25
measured strains in the paper's sweep), `shearcell analyze` computes l from COUNTS snapshots
(analysis.snapshots, chosen among the saved frames). Prints per run l +/- its block error at the
first count, and for the others the error's ratio to it and the shift of l in units of the larger
of the two errors.
"""
import argparse
import json
import pathlib
import subprocess
import sys


def analyze(binary, run, snapshots, out):
    subprocess.run([binary, "analyze", str(run), "--quiet", "--summary", str(out),
                    "--set", f"analysis.snapshots={snapshots}"], check=True)
    return json.loads(out.read_text())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep_dir", type=pathlib.Path)
    ap.add_argument("--min-inertial", type=float, default=0.1)
    ap.add_argument("--counts", default="100,50,25")
    ap.add_argument("--binary", default="build/release/shearcell")
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("snapshot_count_study"))
    args = ap.parse_args()
    counts = [int(c) for c in args.counts.split(",")]
    args.out.mkdir(parents=True, exist_ok=True)
    runs = []
    for summary in sorted((args.sweep_dir / "runs").glob("*/summary.json")):
        s = json.loads(summary.read_text())
        if s.get("inertial_number_target", s.get("inertial_number", 0)) >= args.min_inertial:
            runs.append(summary.parent)
    if not runs:
        sys.exit(f"snapshot_count_study: no finished runs with I >= {args.min_inertial}")
    print(f"| run | l ({counts[0]} snapshots) | " +
          " | ".join(f"{c}: err ratio, shift / err" for c in counts[1:]) + " |")
    print("|---|---|" + "---|" * (len(counts) - 1))
    for run in runs:
        results = [analyze(args.binary, run, c, args.out / f"{run.name}-{c}.json") for c in counts]
        l, err = results[0]["vortex_size"], results[0]["vortex_size_err"]
        if l is None or not err:
            continue
        cells = []
        for r in results[1:]:
            e = r["vortex_size_err"] or float("nan")
            cells.append(f"{e / err:.2f}, {(r['vortex_size'] - l) / max(e, err):+.2f}")
        print(f"| {run.name} | {l:.4f} +/- {err:.4f} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
