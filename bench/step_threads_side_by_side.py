#!/usr/bin/python3
"""The full step's threads, for bench_kernels binaries side by side on a noisy machine.

Per round and per binary in turn (A, B, A, B, ...): FullStep/Frictional/Double on two threads in
one process, then two one-thread processes of it started together (a sweep's two runs at once,
one per core). Each run has 7 repetitions and reports their median; the table gives, per N, the
median over the rounds of those medians (for two processes, over both) and each binary's ratio to
the first.

    bench/step_threads_side_by_side.py ROUNDS BINARY [BINARY ...]
    bench/step_threads_side_by_side.py 4 ../base/build/release/bench/bench_kernels build/release/bench/bench_kernels
"""
import collections
import json
import re
import statistics
import subprocess
import sys

SIZES = "3200|14641|58000"
OPTIONS = ["--benchmark_repetitions=7", "--benchmark_report_aggregates_only=true",
           "--benchmark_format=json"]


def command(binary, threads):
    pattern = f"FullStep/Frictional/Double/N:({SIZES})/threads:{threads}/"
    return [binary, f"--benchmark_filter={pattern}"] + OPTIONS


def medians(output):
    """N -> median real time (us) of one run's JSON."""
    result = {}
    for b in json.loads(output)["benchmarks"]:
        if b.get("aggregate_name") == "median":
            result[int(re.search(r"N:(\d+)", b["name"]).group(1))] = b["real_time"]
    return result


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    rounds, binaries = int(sys.argv[1]), sys.argv[2:]
    times = collections.defaultdict(list)  # (case, N, binary index) -> medians
    for _ in range(rounds):
        for index, binary in enumerate(binaries):
            two = subprocess.run(command(binary, 2), capture_output=True, text=True, check=True)
            for n, t in medians(two.stdout).items():
                times[("two threads", n, index)].append(t)
            pair = [subprocess.Popen(command(binary, 1), stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, text=True) for _ in range(2)]
            for process in pair:
                out, _ = process.communicate()
                if process.returncode != 0:
                    sys.exit(f"{binary} failed ({process.returncode})")
                for n, t in medians(out).items():
                    times[("two processes", n, index)].append(t)
    print(f"{'case':14s} {'N':>6s} " + " ".join(f"{'binary ' + str(i):>22s}" for i in
                                                range(len(binaries))))
    for case in ("two threads", "two processes"):
        for n in sorted({k[1] for k in times if k[0] == case}):
            base = statistics.median(times[(case, n, 0)])
            cells = []
            for index in range(len(binaries)):
                m = statistics.median(times[(case, n, index)])
                cells.append(f"{m:10.1f} us ({m / base:5.3f})")
            print(f"{case:14s} {n:6d} " + " ".join(f"{c:>22s}" for c in cells))
    for index, binary in enumerate(binaries):
        print(f"binary {index}: {binary}")


if __name__ == "__main__":
    main()
