"""Wall time of the whole test suite, one process against pytest-xdist's workers.

    python benchmarks/test_suite.py [--repeats N]

Runs the README's test command (``python -m pytest -q -n auto``) and the same
suite in one process (``-n 0``), alternately, ``--repeats`` times each (default
1: a pair takes about 30 minutes on 2 cores), and writes docs/benchmarks_suite.md
(merged into docs/benchmarks.md).  The ratio is taken per pair, so both runs of
a pair saw about the same load on the shared machine.  Also lists the slowest
tests of the last one-process run: the critical path once the suite is spread
over workers.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from machine import describe, loadavg

ROOT = Path(__file__).resolve().parents[1]

OUT = ROOT / "docs" / "benchmarks_suite.md"
#: Measured by hand on this machine on 2026-12-23 (the same suite of 408 tests).
BY_HAND = ("By hand the same day: one process 1020 s (user time 16.8 min), `-n 2` 725 s "
           "(1.41x; user 17.6 min), `-n 2 --dist worksteal` with OPENBLAS_NUM_THREADS=1 "
           "667 s (1.53x; user 19.9 min).")


def run_suite(workers: str) -> tuple[float, str, str]:
    """Wall time (s) of ``pytest -q -n <workers>``, its summary line and its output."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-n", workers, "-p", "no:cacheprovider",
           "--durations=15"]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"the suite failed with -n {workers}:\n{done.stdout[-3000:]}")
    lines = done.stdout.strip().splitlines()
    return seconds, lines[-1], done.stdout


def slowest(output: str, count: int = 8) -> list[str]:
    """The ``--durations`` lines of a pytest run, slowest first."""
    rows = [line for line in output.splitlines() if re.match(r"^\d+\.\d+s call ", line)]
    return rows[:count]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    start_load = loadavg()
    pairs, serial_out, summary = [], "", ""
    for _ in range(args.repeats):
        one, _, serial_out = run_suite("0")
        many, summary, _ = run_suite("auto")          # the README's command: its summary line
        pairs.append((one, many))
        print(f"one process {one:.0f} s, -n auto {many:.0f} s ({one / many:.2f}x)", flush=True)
    one = float(np.median([p[0] for p in pairs]))
    many = float(np.median([p[1] for p in pairs]))
    ratio = float(np.median([p[0] / p[1] for p in pairs]))
    lines = [
        "## Test suite wall time (benchmarks/test_suite.py)", "",
        f"Machine: {describe('pytest', 'pytest-xdist')}; load average (1 min) {start_load} at "
        f"the start and {loadavg()} at the end.  {len(pairs)} pair(s) of runs, one process "
        "then `-n auto`; medians.  Last run: " + summary.strip("= ") + ".", "",
        "| pair | one process (s) | `-n auto` (s) | speed-up |",
        "|---|---|---|---|",
        *(f"| {i + 1} | {a:.0f} | {b:.0f} | {a / b:.2f}x |" for i, (a, b) in enumerate(pairs)),
        f"| median | {one:.0f} | {many:.0f} | {ratio:.2f}x |", "",
        "Why pytest-xdist: CI has 2 cores and 30 minutes for the suite; in one process the "
        "suite used one core (user time about equal to wall time), and about a dozen case "
        "runs of 30-100 s each make most of it.  The tests share nothing on disk (each its "
        "own `tmp_path`), so the README's test command spreads them over the cores.  It "
        "stays below 2x: the two workers share the caches and the memory bandwidth (the "
        "user time rises), and the longest tests can end alone.  " + BY_HAND, "",
        "Slowest tests in one process (the critical path with workers):", "",
        "```", *slowest(serial_out), "```", ""]
    OUT.write_text("\n".join(lines))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
