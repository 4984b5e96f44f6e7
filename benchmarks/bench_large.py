"""Benchmark: large random fleets through the CLI, under a time limit and under Ctrl-C.

For each fleet size (default 300 and 1000 random vehicles, ``fleetplan generate random``):

* ``fleetplan plan --time-limit S`` (default 30 s): wall time of the process, its peak RSS
  (``os.wait4``'s resource usage of the child), the result's size, feasible (exit code 0) and
  verified (``fleetplan verify`` exit code 0, i.e. the independent verifier finds no violation);
* ``fleetplan plan`` without a limit, sent SIGINT after ``--sigint-at`` s (default 10 s): the
  time from the signal to the process's exit, its exit code (130 expected) and whether a
  complete result was written (``fleetplan verify`` can read it: exit code 0 or 1).

Prints a table and writes ``benchmarks/results/large_<YYYY-MM-DD>.csv``. Takes a few minutes;
run it alone (it measures wall time).

    .venv/bin/python benchmarks/bench_large.py [--sizes 300,1000] [--time-limit 30]
        [--sigint-at 10] [--out CSV]
"""

from __future__ import annotations

import argparse
import csv
import datetime
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FLEETPLAN = Path(sys.executable).parent / "fleetplan"
RESULTS = Path(__file__).resolve().parent / "results"
COLUMNS = (
    "vehicles",
    "run",
    "wall_s",
    "after_signal_s",
    "exit_code",
    "peak_rss_mb",
    "result_mb",
    "feasible",
    "verified",
    "written",
)


def run_child(args: list[str], sigint_at: float | None = None) -> dict[str, float | int | None]:
    """Run ``args``; with ``sigint_at`` (s) send SIGINT then. Returns wall time, the time from
    the signal to the exit, the exit code and the peak RSS (MB) of the child."""
    with tempfile.TemporaryFile() as err:
        started = time.perf_counter()
        child = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=err)
        signalled = None
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            now = time.perf_counter()
            if pid:
                break
            if sigint_at is not None and signalled is None and now - started >= sigint_at:
                child.send_signal(signal.SIGINT)
                signalled = now
            time.sleep(0.02)
        child.returncode = code = os.waitstatus_to_exitcode(status)
        err.seek(0)
        stderr = err.read().decode(errors="replace")
    if code not in (0, 1, 130):
        print(f"  {' '.join(args[1:3])}: exit {code}: {stderr[-400:]}", file=sys.stderr)
    return {
        "wall_s": now - started,
        "after_signal_s": None if signalled is None else now - signalled,
        "exit_code": code,
        "peak_rss_mb": usage.ru_maxrss / 1024.0,  # ru_maxrss is in kB on Linux
    }


def verified(scenario: Path, result: Path) -> tuple[bool, bool]:
    """(the result could be read, the verifier found no violation)."""
    if not result.exists():
        return False, False
    code = subprocess.run(
        [str(FLEETPLAN), "verify", str(scenario), str(result)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        check=False,
    ).returncode
    return code in (0, 1), code == 0


def bench_size(n: int, time_limit: float, sigint_at: float, tmp: Path) -> list[dict]:
    """The time-limited run and the interrupted run of ``n`` random vehicles."""
    scenario = tmp / f"random{n}.yaml"
    subprocess.run(
        [str(FLEETPLAN), "generate", "random", "-n", str(n), "-o", str(scenario)],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    rows = []
    for run, limit, at in (("time-limit", time_limit, None), ("sigint", None, sigint_at)):
        result = tmp / f"random{n}-{run}.json"
        args = [str(FLEETPLAN), "plan", str(scenario), "--out", str(result), "-q"]
        if limit is not None:
            args += ["--time-limit", str(limit)]
        row: dict = {"vehicles": n, "run": f"{run} {limit or at:g} s"}
        row.update(run_child(args, at))
        readable, ok = verified(scenario, result)
        row["result_mb"] = result.stat().st_size / 1e6 if result.exists() else None
        row["feasible"] = row["exit_code"] == 0
        row["verified"] = ok
        row["written"] = readable
        rows.append(row)
        result.unlink(missing_ok=True)
        print(_line(row), flush=True)
    return rows


def _cell(value: object) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.2f}"
    return str(value)


def _line(row: dict) -> str:
    return "  ".join(f"{_cell(row.get(c)):>14}" for c in COLUMNS)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="300,1000")
    parser.add_argument("--time-limit", type=float, default=30.0)
    parser.add_argument("--sigint-at", type=float, default=10.0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    out = args.out or RESULTS / f"large_{datetime.date.today().isoformat()}.csv"
    print("  ".join(f"{c:>14}" for c in COLUMNS))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            rows += bench_size(n, args.time_limit, args.sigint_at, Path(tmp))
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows({c: row.get(c) for c in COLUMNS} for row in rows)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
