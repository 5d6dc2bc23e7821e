"""results.csv of a sweep: one row per point, the crossed parameters under their config key names,
then the point's tier and status, then every key of its summary.json (each `*_err` beside its
figure, as summary.json orders them). A point not yet run has status `missing` and its projected
cost from the sweep's cost model, so a partial sweep still yields a complete table."""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import sweep as sweep_module  # noqa: E402


def csv_value(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "" if not math.isfinite(v) else repr(v)
    return str(v)


def collect(sweep: sweep_module.Sweep, out: Path, tiers: list[str]) -> tuple[list[str], list[dict]]:
    rows, summary_keys = [], []
    for p in sweep.selected(tiers):
        row = {k: p.values[k] for k in sweep.cross}
        row["point"] = p.name
        row["tier"] = p.tier
        path = out / "runs" / p.name / "summary.json"
        if path.exists():
            with open(path) as f:
                summary = json.load(f)
            row["status"] = "done"
            for k, v in summary.items():
                if k not in summary_keys:
                    summary_keys.append(k)
                # A list (the run's `warnings`) is one cell: its entries joined by " | ".
                row[k] = " | ".join(v) if isinstance(v, list) else v
        else:
            row["status"] = "missing"
        row["projected_core_seconds"] = round(p.estimate_seconds * p.threads, 1)
        rows.append(row)
    header = list(sweep.cross) + ["point", "tier", "status", "projected_core_seconds"] + summary_keys
    return header, rows


def write_atomically(path: Path, header: list[str], rows: list[dict]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for r in rows:
            w.writerow([csv_value(r.get(k)) for k in header])
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("sweep")
    ap.add_argument("--out", required=True, help="the sweep directory (DIR/runs/POINT)")
    ap.add_argument("--tiers", default="")
    ap.add_argument("--csv", default=None, help="where to write (default DIR/results.csv)")
    args = ap.parse_args(argv)
    try:
        sweep = sweep_module.load(args.sweep)
    except sweep_module.SweepError as e:
        print(f"aggregate: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    header, rows = collect(sweep, out, [t for t in args.tiers.split(",") if t])
    target = Path(args.csv) if args.csv else out / "results.csv"
    write_atomically(target, header, rows)
    done = sum(r["status"] == "done" for r in rows)
    print(f"aggregate: {target}: {done} of {len(rows)} points done", file=sys.stderr)
    # The points whose runs warned of something (summary.json `warnings`): flagged, not hidden.
    for r in rows:
        if r.get("warnings"):
            print(f"aggregate: warning: {r['point']}: {r['warnings']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
