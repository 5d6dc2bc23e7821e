#!/usr/bin/python3
"""Benchmark binaries side by side on a noisy machine.

Runs each Google Benchmark binary in turn, ROUNDS times (A, B, A, B, ...), each run with 3
repetitions, and prints per benchmark the minimum and the median real time of every binary and
their ratios to the first binary. The minimum is what a quiet moment of the machine gives; the
median is what a run meets. Alternating in short runs puts both binaries through the same states
of a shared machine, so their ratio means something even when the absolute times move by 30 %.

    bench/side_by_side.py FILTER ROUNDS BINARY [BINARY ...]
    bench/side_by_side.py 'FullStep/Frictional/Double/N:14641' 4 old/bench_kernels build/perf/bench/bench_kernels

One binary gives the spread of its own benchmarks, e.g. one thread against two in the same rounds.
"""
import collections
import json
import statistics
import subprocess
import sys


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    pattern, rounds, binaries = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    times = collections.defaultdict(list)  # (benchmark, binary index) -> real times
    unit = {}
    for _ in range(rounds):
        for index, binary in enumerate(binaries):
            run = subprocess.run(
                [binary, f"--benchmark_filter={pattern}", "--benchmark_repetitions=3",
                 "--benchmark_min_time=0.2", "--benchmark_format=json"],
                capture_output=True, text=True, check=True)
            for b in json.loads(run.stdout)["benchmarks"]:
                if b.get("run_type") == "iteration":
                    times[(b["run_name"], index)].append(b["real_time"])
                    unit[b["run_name"]] = b["time_unit"]
    for name in sorted({n for n, _ in times}):
        first = None
        cells = [name.replace("/real_time", "")]
        for index in range(len(binaries)):
            t = times[(name, index)]
            low, middle = min(t), statistics.median(t)
            first = first or (low, middle)
            cells.append(f"min {low:9.1f} median {middle:9.1f} {unit[name]}"
                         f" ({low / first[0]:.3f} / {middle / first[1]:.3f})")
        print(" | ".join(cells))


if __name__ == "__main__":
    main()
