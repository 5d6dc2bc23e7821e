#!/usr/bin/python3
"""What fewer vortex snapshots cost in l's error, on the saved frames of a sweep's runs.

    bench/snapshot_count_study.py SWEEP_DIR [--min-inertial 0.1] [--counts 100,50,25]
                                  [--binary build/release/shearcell] [--out DIR]
    bench/snapshot_count_study.py SWEEP_DIR --draws K --run POINT [--counts 50,25]

For every finished run in SWEEP_DIR/runs with I >= MIN_INERTIAL (frames saved, 100 over the 25
measured strains in the paper's sweep), `shearcell analyze` computes l from COUNTS snapshots
(analysis.snapshots, chosen among the saved frames). Prints per run l +/- its block error at the
first count, and for the others the error's ratio to it and the shift of l in units of the larger
of the two errors.

With --draws, one run's frames are drawn K times (K seeds of the frame choice, on a copy of its
config.toml and run.h5) for each count: prints the mean and spread of l over the draws beside the
median block error, and the spread honest errors would give for draws without replacement from the
frames, err sqrt(1 - count / frames).
"""
import argparse
import json
import pathlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile


def analyze(binary, run, snapshots, out):
    subprocess.run([binary, "analyze", str(run), "--quiet", "--summary", str(out),
                    "--set", f"analysis.snapshots={snapshots}"], check=True)
    return json.loads(out.read_text())


def draws(args, counts):
    run = args.sweep_dir / "runs" / args.run
    frames = json.loads((run / "summary.json").read_text()).get("vortex_snapshots", 100)
    with tempfile.TemporaryDirectory() as scratch:
        copy = pathlib.Path(scratch)
        for name in ("config.toml", "run.h5", "summary.json"):
            shutil.copy(run / name, copy / name)
        config = (run / "config.toml").read_text()
        print(f"| {args.run}: snapshots | mean l | spread over {args.draws} draws | "
              "median block error | spread honest errors would give |")
        print("|---|---|---|---|---|")
        for c in counts:
            sizes, errors = [], []
            for seed in range(1, args.draws + 1):
                (copy / "config.toml").write_text(
                    re.sub(r"^seed = \d+", f"seed = {seed}", config, flags=re.M))
                r = analyze(args.binary, copy, c, copy / "draw.json")
                sizes.append(r["vortex_size"])
                errors.append(r["vortex_size_err"])
            err = statistics.median(errors)
            print(f"| {c} | {statistics.mean(sizes):.4f} | {statistics.stdev(sizes):.4f} | "
                  f"{err:.4f} | {err * (1 - c / frames) ** 0.5:.4f} |", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep_dir", type=pathlib.Path)
    ap.add_argument("--min-inertial", type=float, default=0.1)
    ap.add_argument("--counts", default="100,50,25")
    ap.add_argument("--binary", default="build/release/shearcell")
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("snapshot_count_study"))
    ap.add_argument("--draws", type=int, default=0)
    ap.add_argument("--run", default=None)
    args = ap.parse_args()
    counts = [int(c) for c in args.counts.split(",")]
    if args.draws:
        if not args.run:
            sys.exit("snapshot_count_study: --draws needs --run POINT")
        draws(args, counts)
        return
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
