#!/usr/bin/python3
"""The online analyses' share of the measured window, binaries side by side.

    bench/analysis_cost.py [--binary B ...] [--heights 20,60,120] [--inertial 0.5,0.2,0.1]
                           [--threads 1] [--rounds 2] [--strain 25] [--snapshots-per-strain 4]

Runs the paper's frictional scene (configs/paper_frictional.toml) at every (H, I) with each binary
in turn, ROUNDS times (A, B, A, B, ...), each run a fixed 1-strain transient and a window of STRAIN
strains holding the default density of vortex snapshots (100 in 25 strains: 4 per strain), the MSD
and the vortex statistics on, and prints per point the median `analysis_cost_fraction` (the
analyses' wall time over the window's) of every binary and its ratio to the first. Keep the
paper's 25 strains: the MSD stores at most 200 time origins, so a shorter window pairs each sample
with more of them and its share grows.
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent


def run_once(binary, height, inertial, threads, strain, snapshots, out):
    subprocess.run(
        [binary, "run", str(ROOT / "configs/paper_frictional.toml"), "--out", str(out),
         "--threads", str(threads), "--quiet",
         "--set", f"cell.height={height}", "--set", f"flow.inertial_number={inertial}",
         "--set", "run.steady_strain=1", "--set", f"run.measure_strain={strain}",
         "--set", f"analysis.snapshots={snapshots}"],
        check=True, stderr=subprocess.DEVNULL)
    summary = json.loads((out / "summary.json").read_text())
    return summary["analysis_cost_fraction"], summary.get("vortex_size"), summary.get("grains")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--binary", action="append", default=None)
    ap.add_argument("--heights", default="20,60,120")
    ap.add_argument("--inertial", default="0.5,0.2,0.1")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--strain", type=float, default=25.0)
    ap.add_argument("--snapshots-per-strain", type=float, default=4.0)
    args = ap.parse_args()
    binaries = args.binary or [str(ROOT / "build/release/shearcell")]
    snapshots = max(1, round(args.strain * args.snapshots_per_strain))
    heights = [float(h) for h in args.heights.split(",")]
    inertials = [float(i) for i in args.inertial.split(",")]
    print(f"threads {args.threads}, window {args.strain} strain, {snapshots} snapshots, "
          f"{args.rounds} rounds; median analysis_cost_fraction (ratio to the first binary)")
    print("| H / d | I | " + " | ".join(f"binary {k}" for k in range(len(binaries))) + " |")
    print("|---|---|" + "---|" * len(binaries))
    with tempfile.TemporaryDirectory() as scratch:
        for height in heights:
            for inertial in inertials:
                fractions = [[] for _ in binaries]
                for r in range(args.rounds):
                    for k, binary in enumerate(binaries):
                        out = pathlib.Path(scratch) / f"run_{k}_{r}"
                        subprocess.run(["rm", "-rf", str(out)], check=True)
                        f, _, _ = run_once(binary, height, inertial, args.threads, args.strain,
                                           snapshots, out)
                        fractions[k].append(f)
                medians = [statistics.median(f) for f in fractions]
                cells = [f"{m:.4f} ({m / medians[0]:.2f})" for m in medians]
                print(f"| {height:g} | {inertial:g} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
