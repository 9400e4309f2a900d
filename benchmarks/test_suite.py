"""Wall time of the whole test suite, one process against pytest-xdist's workers.

    python benchmarks/test_suite.py [--repeats N]

Runs the README's test command (``python -m pytest -q -n auto``), the same
suite in one process (``-n 0``) and ``-n auto`` with each worker's BLAS left to
its own threads (tests/conftest.py otherwise keeps one per worker), in turn,
``--repeats`` times each (default 1: a round takes about 40 minutes on 2
cores), and writes docs/benchmarks_suite.md (merged into docs/benchmarks.md).
The ratios are taken per round, so the runs of a round saw about the same load
on the shared machine.  Also lists the slowest tests of the last one-process
run: the critical path once the suite is spread over workers.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from machine import describe, loadavg

from skfgrow.runner import THREAD_VARIABLES
from skfgrow.solvers import available_methods

ROOT = Path(__file__).resolve().parents[1]

OUT = ROOT / "docs" / "benchmarks_suite.md"
#: Measured by hand on this machine (the 2026-12-24 figures: fresh-clone ``.ci/run``, SciPy's SuperLU).
BY_HAND = ("By hand: on 2026-12-23 (408 tests) one process 1020 s (user time 16.8 min), "
           "`-n 2` 725 s (1.41x; user 17.6 min), `-n 2 --dist worksteal` with "
           "OPENBLAS_NUM_THREADS=1 667 s (1.53x; user 19.9 min).  The fresh-clone `.ci/run` "
           "took 18.4 and 21.8 minutes on 2026-12-24 with BLAS threads, 14.8 and 17.4 minutes the "
           "same afternoon with one per worker (466 tests), 10.7 and 9.7 minutes later that day once "
           "the diffusion's SuperLU ordering was preceded by reverse Cuthill-McKee (467-468 tests; "
           "the ablation test fell from 203 s to 50 s in one process); the machine's speed varied "
           "over the day, so the rounds above are the paired figures."
           " Later fresh-clone runs (one BLAS thread per worker): 11.7 and 13.2 minutes at 20:19 and"
           " 20:56 UTC on 2026-12-24 with the tutorial's tests added (tests/test_petal.py, about 2 "
           "minutes of one worker), 12.6 on 2026-12-25 at 00:05 UTC (509 tests), 15.4 at 02:23 UTC "
           "beside a case run (511 tests), 17.3 and 18.8 at 03:51 and 05:24 UTC on a slower machine "
           "(511 tests; the dev venv's `-n 2` 14.2 between them).  20.6 and 20.5 at 10:20 and"
           " 10:41 UTC on 2026-12-25 on a loaded machine (525 tests).")

#: BLAS thread variables that tests/conftest.py sets to 1 unless the environment sets them
#: (the runner records the same ones in every summary.json).
BLAS_THREADS = THREAD_VARIABLES


def run_suite(workers: str, blas_threads: int | None = None) -> tuple[float, str, str]:
    """Wall time (s) of ``pytest -q -n <workers>``, its summary line and its output.

    ``blas_threads``: threads each process's BLAS may use (None: the suite's
    default, one per worker)."""
    cmd = [sys.executable, "-m", "pytest", "-q", "-n", workers, "-p", "no:cacheprovider",
           "--durations=15"]
    env = dict(os.environ)
    for var in BLAS_THREADS:
        env.pop(var, None)
        if blas_threads is not None:
            env[var] = str(blas_threads)
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env)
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
    rounds, serial_out, summary = [], "", ""
    cores = os.cpu_count() or 1
    for _ in range(args.repeats):
        one, _, serial_out = run_suite("0")
        many, summary, _ = run_suite("auto")          # the README's command: its summary line
        threaded, _, _ = run_suite("auto", blas_threads=cores)
        rounds.append((one, many, threaded))
        print(f"one process {one:.0f} s, -n auto {many:.0f} s ({one / many:.2f}x), with "
              f"{cores} BLAS threads {threaded:.0f} s", flush=True)
    one, many, threaded = (float(np.median([r[i] for r in rounds])) for i in range(3))
    ratio = float(np.median([r[0] / r[1] for r in rounds]))
    blas_ratio = float(np.median([r[2] / r[1] for r in rounds]))
    lines = [
        "## Test suite wall time (benchmarks/test_suite.py)", "",
        f"Machine: {describe('pytest', 'pytest-xdist')}; the scenes' linear solver "
        f"(`auto`): {available_methods()[0]}; load average (1 min) {start_load} at "
        f"the start and {loadavg()} at the end.  {len(rounds)} round(s) of runs: one process, "
        f"`-n auto` (one BLAS thread per worker, tests/conftest.py), then `-n auto` with "
        f"{cores} BLAS threads per worker; medians.  Last `-n auto` run: "
        + summary.strip("= ") + ".", "",
        "| round | one process (s) | `-n auto` (s) | speed-up | `-n auto`, "
        f"{cores} BLAS threads (s) | their cost |",
        "|---|---|---|---|---|---|",
        *(f"| {i + 1} | {a:.0f} | {b:.0f} | {a / b:.2f}x | {c:.0f} | {c / b:.2f}x |"
          for i, (a, b, c) in enumerate(rounds)),
        f"| median | {one:.0f} | {many:.0f} | {ratio:.2f}x | {threaded:.0f} | "
        f"{blas_ratio:.2f}x |", "",
        "Why pytest-xdist: CI has 2 cores and 30 minutes for the suite; in one process the "
        "suite used one core (user time about equal to wall time), and about a dozen case "
        "runs of 30-100 s each make most of it.  The tests share nothing on disk (each its "
        "own `tmp_path`), so the README's test command spreads them over the cores.  It "
        "stays below 2x: the two workers share the caches and the memory bandwidth (the "
        "user time rises), and the longest tests can end alone.  Why one BLAS thread per "
        "worker: with its own threads each worker's OpenBLAS woke a second thread that "
        "spun (system time) on the core the other worker needed; the last column is what "
        "that costs.  " + BY_HAND, "",
        "Slowest tests in one process (the critical path with workers):", "",
        "```", *slowest(serial_out), "```", ""]
    OUT.write_text("\n".join(lines))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
