#!/usr/bin/env bash
# The SLURM path end to end: starts a single-node cluster on this machine (scripts/slurm-local.sh),
# runs the tiny sweep through `scripts/sweep.sh --slurm`, and checks that all its points are done
# and that each ran as a SLURM job with the cost model's requests (--time, --mem, --cpus-per-task).
# The cluster is stopped on the way out, pass or fail.
#
#   scripts/test-slurm.sh     0: passed, or "SLURM test skipped: ..." (not root, or this host
#                             cannot run the daemons); 1: failed (its files are kept and named)
#
# Needs root (CI runs it as root on a fresh Debian 12 machine, after scripts/test.sh). Like
# scripts/sweep.sh it builds the engine unless SHEARCELL names a binary.
set -euo pipefail
cd "$(dirname "$0")/.."
started=$SECONDS
skip() { echo "SLURM test skipped: $*"; exit 0; }
fail() { echo "SLURM test FAILED: $*" >&2; exit 1; }

[[ "$(id -u)" -eq 0 ]] || skip "needs root to start munged, slurmctld and slurmd (CI runs it as root)"
./scripts/install-deps.sh --with-workflow --with-slurm || fail "scripts/install-deps.sh --with-workflow --with-slurm failed"

tmp="$(mktemp -d "${TMPDIR:-/tmp}/shearcell-slurm.XXXXXX")"
cluster="$tmp/cluster" out="$tmp/sweep"
finish() {
  local rc=$?
  trap - EXIT INT TERM
  ./scripts/slurm-local.sh stop "$cluster" || echo "test-slurm: stopping the cluster in $cluster failed" >&2
  if ((rc == 0)); then
    rm -rf "$tmp"
  else
    echo "test-slurm: kept $tmp (sweep.log, the sweep in sweep/, the cluster's logs in cluster/)" >&2
    rc=1
  fi
  exit "$rc"
}
trap finish EXIT
trap 'exit 1' INT TERM

status=0
./scripts/slurm-local.sh start "$cluster" > /dev/null || status=$?
if ((status == 3)); then
  skip "no SLURM cluster can start on this host (the reason is above)"
elif ((status != 0)); then
  fail "scripts/slurm-local.sh start exited with status $status"
fi
export SLURM_CONF="$cluster/slurm.conf"

echo "test-slurm: running configs/sweeps/tiny.toml through SLURM" >&2
sweep_started=$SECONDS
status=0
timeout --kill-after=30 900 ./scripts/sweep.sh configs/sweeps/tiny.toml --out "$out" --slurm --no-figures \
  > "$tmp/sweep.log" 2>&1 || status=$?
if ((status != 0)); then
  tail -n 40 "$tmp/sweep.log" | sed 's/^/    /' >&2
  ((status != 124)) || fail "the sweep did not end within 15 minutes"
  fail "scripts/sweep.sh ... --slurm exited with status $status (log above)"
fi
echo "test-slurm: the sweep took $((SECONDS - sweep_started))s" >&2

# results.csv, and the jobs as SLURM kept them: scontrol shows a finished job for MinJobAge (an
# hour here), and Snakemake's executor names each job's log after its SLURM job id.
/usr/bin/python3 - "$out" configs/sweeps/tiny.toml <<'EOF' || fail "the checks above failed"
import csv
import re
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, "workflow")
import sweep as sweep_module

out, sweep_file = Path(sys.argv[1]), sys.argv[2]
sweep = sweep_module.load(sweep_file)
wanted = {p.name: p for p in sweep.points}
problems = []

with open(out / "results.csv", newline="") as f:
    rows = list(csv.DictReader(f))
if len(rows) != len(wanted) or len(wanted) != 4:
    problems.append(f"results.csv has {len(rows)} rows, the sweep {len(wanted)} points (want 4)")
for row in rows:
    if row.get("status") != "done":
        problems.append(f"results.csv: point {row.get('point')} has status {row.get('status')!r}, not done")


def minutes(limit: str) -> int:
    """scontrol's TimeLimit, [D-]HH:MM:SS or MM:SS, in whole minutes."""
    days, _, clock = limit.rpartition("-")
    parts = [int(x) for x in clock.split(":")]
    while len(parts) < 3:
        parts.insert(0, 0)
    h, m, s = parts
    return (int(days or 0) * 24 + h) * 60 + m + (1 if s else 0)


def megabytes(memory: str) -> int:
    scale = {"K": 1 / 1024, "M": 1, "G": 1024, "T": 1024 * 1024}
    number = re.match(r"[0-9.]+", memory).group(0)
    return round(float(number) * scale.get(memory[len(number):][:1] or "M", 1))


logs = sorted((out / ".snakemake" / "slurm_logs" / "rule_run_point").glob("*.log"))
ran = {}
for log in logs:
    job_id = log.stem
    point = re.search(r"wildcards: point=(\S+)", log.read_text(errors="replace"))
    if not point:
        problems.append(f"{log}: names no point")
        continue
    r = subprocess.run(["scontrol", "-o", "show", "job", job_id], capture_output=True, text=True)
    if r.returncode != 0:
        problems.append(f"SLURM job {job_id} ({point.group(1)}): scontrol does not know it: {r.stderr.strip()}")
        continue
    fields = dict(f.split("=", 1) for f in r.stdout.split() if "=" in f)
    ran[point.group(1)] = job_id
    p = wanted.get(point.group(1))
    if p is None:
        problems.append(f"SLURM job {job_id} ran {point.group(1)}, not a point of the sweep")
        continue
    got = (fields.get("JobState"), minutes(fields.get("TimeLimit", "0")),
           megabytes(fields.get("MinMemoryNode", "0")), int(fields.get("NumCPUs", "0")))
    want = ("COMPLETED", p.runtime_minutes, p.mem_mb, p.threads)
    if got != want:
        problems.append(f"SLURM job {job_id} ({p.name}): state, minutes, MB, CPUs = {got}, want {want}")
    else:
        print(f"test-slurm: SLURM job {job_id}: {p.name} {got[0]}, --time {got[1]} min, --mem {got[2]} MB, "
              f"{got[3]} CPU(s)", file=sys.stderr)
missing = sorted(set(wanted) - set(ran))
if missing:
    problems.append(f"no SLURM job log for {', '.join(missing)} in {out}/.snakemake/slurm_logs/rule_run_point")

for line in problems:
    print(f"test-slurm: {line}", file=sys.stderr)
sys.exit(1 if problems else 0)
EOF

echo "SLURM test passed in $((SECONDS - started))s: 4 points done, each a completed SLURM job"
