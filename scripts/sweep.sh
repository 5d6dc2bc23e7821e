#!/usr/bin/env bash
# Runs a sweep (configs/sweeps/*.toml) with Snakemake: one shearcell run per point into
# DIR/runs/POINT, then DIR/results.csv and DIR/figures/. Rerunning does only what is missing, and
# a point that was interrupted continues from its checkpoint.
#
#   scripts/sweep.sh SWEEP.toml --out DIR [--cores N] [--tiers a,b] [--slurm] [--no-figures]
#
# --slurm submits every point as a SLURM job through workflow/profiles/slurm (Snakemake's own
# SLURM executor; time and memory requests come from the sweep's cost model).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
usage() { echo "usage: scripts/sweep.sh SWEEP.toml --out DIR [--cores N] [--tiers a,b] [--slurm] [--no-figures]" >&2; exit 2; }
sweep="" out="" cores="" tiers="" slurm=0 figures=true extra=()
while (($#)); do
  case "$1" in
    --out) out="${2:-}"; shift 2 || usage ;;
    --cores) cores="${2:-}"; shift 2 || usage ;;
    --tiers) tiers="${2:-}"; shift 2 || usage ;;
    --slurm) slurm=1; shift ;;
    --no-figures) figures=false; shift ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "sweep.sh: unknown option $1" >&2; usage ;;
    *) [[ -z "$sweep" ]] || usage; sweep="$1"; shift ;;
  esac
done
[[ -n "$sweep" && -n "$out" ]] || usage
[[ -f "$sweep" ]] || { echo "sweep.sh: $sweep: no such sweep file" >&2; exit 2; }
if [[ -n "$cores" && ! "$cores" =~ ^[1-9][0-9]*$ ]]; then
  echo "sweep.sh: --cores $cores: must be a positive integer" >&2; exit 2
fi
cores="${cores:-$(nproc)}"

"$root/scripts/install-deps.sh" --with-workflow
binary="${SHEARCELL:-$root/build/release/shearcell}"
if [[ -z "${SHEARCELL:-}" ]]; then
  (cd "$root" && cmake --preset release > /dev/null && cmake --build --preset release --target shearcell > /dev/null)
fi
[[ -x "$binary" ]] || { echo "sweep.sh: $binary: no shearcell binary (build it, or set SHEARCELL)" >&2; exit 2; }
binary="$(cd "$(dirname "$binary")" && pwd)/$(basename "$binary")"  # Snakemake runs in DIR
export SHEARCELL="$binary"
python=/usr/bin/python3
sweep_abs="$(cd "$(dirname "$sweep")" && pwd)/$(basename "$sweep")"
mkdir -p "$out"
out_abs="$(cd "$out" && pwd)"

# Refuse a bad sweep file with one line before any job starts, and show the plan.
"$python" "$root/workflow/sweep.py" "$sweep_abs" --out "$out_abs" --tiers "$tiers" --cores "$cores"

args=(-s "$root/workflow/Snakefile" --directory "$out_abs" --rerun-incomplete --keep-going
      --config "sweep=$sweep_abs" "out=$out_abs" "tiers=$tiers" "binary=$binary" "python=$python"
      "figures=$figures")
if ((slurm)); then
  export USER="${USER:-$(id -un)}"  # Snakemake's SLURM executor reads it
  exec snakemake "${args[@]}" --profile "$root/workflow/profiles/slurm" "${extra[@]}"
fi
exec snakemake "${args[@]}" --cores "$cores" "${extra[@]}"
