"""One point of a sweep: `shearcell run` into DIR/runs/POINT, continued with --resume when a
checkpoint is there. The process becomes shearcell (exec), so a SIGTERM or SIGINT from Snakemake
or SLURM reaches the engine, which writes its checkpoint before it stops. The checkpoint is not a
declared output, so Snakemake's clean-up of an incomplete job never removes it."""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sweep as sweep_module  # noqa: E402


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sweep", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--point", required=True)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--binary", default=None)
    ap.add_argument("--tiers", default="", help="the sweep's selected tiers (for the progress line)")
    args = ap.parse_args(argv)
    binary = Path(args.binary) if args.binary else sweep_module.default_binary()
    sweep = sweep_module.load(args.sweep, binary=binary)
    point = sweep.point(args.point)
    run_dir = Path(args.out) / "runs" / point.name
    run_dir.mkdir(parents=True, exist_ok=True)
    selected = sweep.selected([t for t in args.tiers.split(",") if t])
    print(f"{sweep_module.progress_line(sweep, Path(args.out), selected)}; starting {point.name}", file=sys.stderr)
    log = open(run_dir / "log.txt", "a", buffering=1)
    stamp = time.strftime("%Y-%m-%dT%H:%M:%S")
    cmd = [str(binary), "run", str(sweep.base), "--out", str(run_dir), "--threads", str(args.threads), "--quiet"]
    for o in point.overrides(sweep):
        cmd += ["--set", o]
    if (run_dir / "checkpoint.h5").exists():
        cmd.append("--resume")
        log.write(f"{stamp} run_point: resuming from checkpoint.h5\n")
    else:
        # No checkpoint: whatever a run left before its first checkpoint cannot be continued.
        for leftover in ("run.h5", "config.toml"):
            if (run_dir / leftover).exists():
                log.write(f"{stamp} run_point: no checkpoint; removing the unresumable {leftover}\n")
                (run_dir / leftover).unlink()
        log.write(f"{stamp} run_point: starting\n")
    log.write(f"{stamp} run_point: {' '.join(cmd)}\n")
    log.flush()
    # The engine's stderr (errors; progress is off) goes to the log, which is also the job's record.
    os.dup2(log.fileno(), 2)
    os.execv(cmd[0], cmd)
    return 127  # not reached


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
