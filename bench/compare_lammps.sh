#!/usr/bin/env bash
# Side-by-side speed of LAMMPS and shearcell on the same constant-volume scene
# (bench/lammps_shear.in and configs/lammps_constant_volume.toml: 14,641 disks,
# packing 0.82, k_n 1000, k_t 500, mu 0.5, dt 0.0013, skin 0.2, gamma_dot 0.01), for 1 and 2
# threads / MPI ranks. The figure compared is particle-steps/s of the shear run only: LAMMPS's
# "timesteps/s" of its second run times n^2, and shearcell's particle_steps_per_second from
# summary.json, which is measured over the measured window (the 0.13 strain of shear; the
# preparation is not timed).
#
# The machine may be shared: the runs alternate (LAMMPS, shearcell, LAMMPS, ...) and the medians
# over REPEATS rounds are reported. About 90 s per round on 2 cores.
#
# Usage: bench/compare_lammps.sh [REPEATS]     (default 3)
# Environment: SHEARCELL (binary; default build/perf/shearcell), LMP (default lmp), MPIRUN
# (default mpirun), THREADS (default "1 2"), LAMMPS_INPUT (default bench/lammps_shear.in beside
# this script), CONFIG, OUT (scratch directory).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
repeats="${1:-3}"
shearcell="${SHEARCELL:-$root/build/perf/shearcell}"
lmp="${LMP:-lmp}"
mpirun="${MPIRUN:-mpirun}"
threads_list="${THREADS:-1 2}"
lammps_input="${LAMMPS_INPUT:-$here/lammps_shear.in}"
config="${CONFIG:-$root/configs/lammps_constant_volume.toml}"
out="${OUT:-$(mktemp -d -t compare_lammps.XXXXXX)}"
side=121  # n x n grains, as the config's grains.count = 14641

for tool in "$shearcell" "$lmp" "$mpirun" /usr/bin/python3; do
  command -v "$tool" > /dev/null || { echo "compare_lammps.sh: $tool not found" >&2; exit 2; }
done
[[ -f "$lammps_input" ]] || { echo "compare_lammps.sh: $lammps_input not found" >&2; exit 2; }
[[ -f "$config" ]] || { echo "compare_lammps.sh: $config not found" >&2; exit 2; }
mkdir -p "$out"
results="$out/results.txt"
: > "$results"

# Particle-steps/s of LAMMPS's shear run (the last "Performance:" line) with $1 ranks.
run_lammps() {
  local ranks="$1" screen="$out/lammps-$1-$2.txt"
  local cmd=("$lmp" -in "$lammps_input" -var n "$side" -var phi 0.82 -var mu 0.5 -var gd 0.01
             -var ncomp 20000 -var nshear 10000 -log none -screen "$screen")
  if [[ "$ranks" -gt 1 ]]; then
    OMP_NUM_THREADS=1 "$mpirun" --allow-run-as-root -np "$ranks" "${cmd[@]}" > /dev/null
  else
    OMP_NUM_THREADS=1 "${cmd[@]}" > /dev/null
  fi
  local steps_per_second
  steps_per_second="$(grep 'timesteps/s' "$screen" | tail -1 | sed -E 's/.* ([0-9.eE+-]+) timesteps\/s.*/\1/')"
  /usr/bin/python3 -c "print(float('$steps_per_second') * $side * $side)"
}

# shearcell's particle_steps_per_second with $1 threads.
run_shearcell() {
  local threads="$1" dir="$out/shearcell-$1-$2"
  rm -rf "$dir"
  "$shearcell" run "$config" --out "$dir" --threads "$threads" --quiet
  /usr/bin/python3 -c "import json; print(json.load(open('$dir/summary.json'))['particle_steps_per_second'])"
}

echo "shearcell: $("$shearcell" --version 2>&1 | head -1)"
lammps_help="$("$lmp" -h 2> /dev/null || true)"
echo "LAMMPS:    $(grep -m1 -E '^Large-scale|LAMMPS \(' <<< "$lammps_help" || echo "$lmp")"
echo "scratch:   $out"
for round in $(seq 1 "$repeats"); do
  for threads in $threads_list; do
    lammps="$(run_lammps "$threads" "$round")"
    ours="$(run_shearcell "$threads" "$round")"
    echo "$threads $lammps $ours" >> "$results"
    printf 'round %d, %d thread(s)/rank(s): LAMMPS %.3g, shearcell %.3g particle-steps/s\n' \
      "$round" "$threads" "$lammps" "$ours"
  done
done

/usr/bin/python3 - "$results" << 'EOF'
import statistics, sys
rows = [line.split() for line in open(sys.argv[1]) if line.strip()]
print()
print("| threads / ranks | LAMMPS particle-steps/s | shearcell particle-steps/s | ratio | per round |")
print("|---|---|---|---|---|")
for t in sorted({r[0] for r in rows}, key=int):
    mine = [r for r in rows if r[0] == t]
    lammps = statistics.median(float(r[1]) for r in mine)
    ours = statistics.median(float(r[2]) for r in mine)
    # The two runs of a round are back to back, so their ratio sees one state of a shared
    # machine: its median and range say how far the ratio of the medians can be trusted.
    rounds = sorted(float(r[2]) / float(r[1]) for r in mine)
    spread = f"{statistics.median(rounds):.2f} ({rounds[0]:.2f}-{rounds[-1]:.2f})"
    print(f"| {t} | {lammps:.3g} | {ours:.3g} | {ours / lammps:.2f} | {spread} |")
print(f"(medians of {len(rows) // len({r[0] for r in rows})} rounds; per round: median and range "
      "of the rounds' own ratios)")
# Each program's speed-up over its own one-thread (one-rank) medians.
counts = sorted({r[0] for r in rows}, key=int)
if "1" in counts and len(counts) > 1:
    def median_of(t, column):
        return statistics.median(float(r[column]) for r in rows if r[0] == t)
    for t in counts[1:]:
        print(f"{t} against 1: LAMMPS {median_of(t, 1) / median_of('1', 1):.2f}x, "
              f"shearcell {median_of(t, 2) / median_of('1', 2):.2f}x")
EOF
