"""Crash sweep: every CL-CBS benchmark instance through ``fleetplan batch`` with a short limit.

Not a speed benchmark: it asks whether any instance ends in an internal error (an exception in
the planner or the verifier, a lost or timed-out task) rather than in a plan, feasible or not.
The batch file is resumable, so an interrupted sweep continues where it stopped::

    python benchmarks/crash_sweep.py                      # all 3000, 10 s each, 2 workers
    python benchmarks/crash_sweep.py --summary-only       # the summary of what has run

It writes ``benchmarks/results/crash_sweep_10s_<date>.csv`` (``--out`` to continue an older
one) and prints: instances, rows done, internal errors (0 is the target), refused inputs, and
the outcomes (feasible and verified, feasible but not verified, infeasible) per map size.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import subprocess
import sys
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent / "shared" / "benchmarks" / "cl-cbs"
#: The installed ``fleetplan`` command, run by this interpreter.
_CLI = "import sys; from fleetplan.cli import main; sys.exit(main())"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, default=ROOT, help="the CL-CBS benchmark folder")
    ap.add_argument("--time-limit", type=float, default=10.0, help="planner limit per task, s")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=None, help="batch CSV (default: dated)")
    ap.add_argument("--summary-only", action="store_true", help="only summarise --out")
    args = ap.parse_args()
    out = args.out or HERE / "results" / f"crash_sweep_{args.time_limit:g}s_{_today()}.csv"
    if not args.summary_only:
        if not args.root.is_dir():
            print(f"no benchmark folder at {args.root}", file=sys.stderr)
            return 2
        cmd = [sys.executable, "-c", _CLI, "batch", str(args.root), "--out", str(out)]
        cmd += ["--time-limit", f"{args.time_limit:g}", "--workers", str(args.workers), "-q"]
        subprocess.run(cmd, check=False)
    total = len(list(args.root.rglob("*.yaml"))) if args.root.is_dir() else None
    print(summary(out, total))
    return 0


def _today() -> str:
    return datetime.datetime.now(datetime.UTC).date().isoformat()


def outcome(row: dict[str, str]) -> str:
    """One row's outcome: ``internal error``, ``refused``, or the plan's."""
    error = row.get("error", "")
    if error.startswith("invalid scenario"):
        return "refused"
    if error:
        return "internal error"
    if row["feasible"] == "true":
        return "feasible, verified" if row["verified"] == "true" else "feasible, not verified"
    return "infeasible (best plan written)"


def summary(path: Path, total: int | None) -> str:
    """The sweep's summary table from the batch CSV ``path``."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    by_size: dict[str, Counter[str]] = {}
    errors = []
    for row in rows:
        size = row["set"].split("/")[0]
        by_size.setdefault(size, Counter())[outcome(row)] += 1
        if outcome(row) in ("internal error", "refused"):
            errors.append(f"  {row['instance']}: {row['error'][:160]}")
    kinds = ["feasible, verified", "feasible, not verified", "infeasible (best plan written)"]
    kinds += ["refused", "internal error"]
    lines = [f"crash sweep {path.name}: {len(rows)} rows" + (f" of {total}" if total else "")]
    lines.append("| map | rows | " + " | ".join(kinds) + " |")
    lines.append("|---" * (len(kinds) + 2) + "|")
    for size in sorted(by_size):
        c = by_size[size]
        lines.append(
            f"| {size} | {sum(c.values())} | " + " | ".join(str(c[k]) for k in kinds) + " |"
        )
    all_ = sum(by_size.values(), Counter())
    lines.append(f"| all | {len(rows)} | " + " | ".join(str(all_[k]) for k in kinds) + " |")
    return "\n".join(lines + (["errors:"] + errors if errors else []))


if __name__ == "__main__":
    raise SystemExit(main())
