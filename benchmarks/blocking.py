"""Whole-mesh component arithmetic against blocks of elements; writes docs/benchmarks_blocking.md.

Three per-point computations of every growth step are written as numpy
expressions over component arrays: the tensile part of the residual stress
(``skfgrow.embedding._tension_part``, for the geometric stiffness), the
covariant basis and assumed metric of the rest configuration
(``skfgrow.shell.metric.level_metric``) and the lamina-frame residual strain
(``skfgrow.embedding.residual_voigt``).  On a whole large mesh each of their
arrays (one value per point) is several MB, so every expression streams
through memory; in blocks of elements (the default since 2026-12-25) the
arrays stay in cache.  The operations per element are the same, so the
values are identical (checked here and in the tests).

Scene: an irregular, gently domed 2 x 1 sheet (the ripple cascade's size)
with a target grown once by a random increment.  Each time is the median of
7 runs; *one pass* and *blocks* alternate in the same process.

Run: ``python benchmarks/blocking.py [--quick]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from machine import describe, loadavg  # noqa: E402
from skfgrow import embedding  # noqa: E402
from skfgrow import mesh as M  # noqa: E402
from skfgrow.embedding import add_growth, initial_target, residual_voigt, rest_geometry  # noqa: E402
from skfgrow.shell import metric  # noqa: E402
from skfgrow.shell.geometry import Shell  # noqa: E402
from skfgrow.shell.material import LinearElastic  # noqa: E402

OUT = os.path.join(os.path.dirname(__file__), "..", "docs", "benchmarks_blocking.md")
ONE_PASS = 10 ** 9
#: The ripple cascade at its defaults before and after the blocks, measured alone one after
#: the other on 2026-12-25 (skfgrow run cases/ripple_cascade.py, CHOLMOD).
CASCADE = ("33 825 elements, 40 turning points; 581 s wall before, 559 s after (MTXF 402 -> 377 ms "
           "per step, MISC 161 -> 157; machine noise is of the same order)")


def scene(nx):
    """Rest positions, triangles, rest geometry and a grown target of a domed sheet (nx^2 triangles)."""
    p, t = M.rectangle(nx, nx // 2, 2.0, 1.0, pattern="alternate")
    p = M.perturb(p, t, 0.3 / nx, seed=1)           # 15 % of the spacing
    p[:, 2] = 0.1 * (1.0 - p[:, 0] ** 2 - 4.0 * p[:, 1] ** 2)
    shell = Shell.from_surface(p, t, 1e-3)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    rng = np.random.default_rng(0)
    inc = 1e-2 * rng.normal(size=(len(t), 9, 3, 3))
    target = add_growth(rg, initial_target(rg), 0.5 * (inc + np.swapaxes(inc, -1, -2)))
    return rest, t, rg, target


def median_ms(function, runs=7):
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        function()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def compare(function, set_block, block):
    """(one-pass ms, blocked ms, identical) of ``function()``, alternating the two settings."""
    results, times = {}, {"one": [], "block": []}
    for _ in range(7):
        for key, size in (("one", ONE_PASS), ("block", block)):
            set_block(size)
            t0 = time.perf_counter()
            results[key] = function()
            times[key].append(time.perf_counter() - t0)
    set_block(block)
    a, b = results["one"], results["block"]
    same = all(np.array_equal(x, y) for x, y in zip(a, b)) if isinstance(a, tuple) else np.array_equal(a, b)
    return 1e3 * statistics.median(times["one"]), 1e3 * statistics.median(times["block"]), same


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smallest mesh only")
    args = parser.parse_args()
    sizes = [32] if args.quick else [32, 100, 184]
    start = loadavg()
    mat = LinearElastic(1e5, 0.3)
    tension_block, metric_block = embedding._TENSION_BLOCK, metric.METRIC_BLOCK
    rows = []
    for nx in sizes:
        rest, t, rg, target = scene(nx)
        m = len(t)
        sig = -np.einsum("rs,eqs->eqr", mat.voigt_shell(), residual_voigt(rg, target))
        M_, D_ = rg.M, rg.D

        def set_tension(b):
            embedding._TENSION_BLOCK = b

        def set_metric(b):
            metric.METRIC_BLOCK = b

        for name, function, setter, block in (
                ("tensile part of the stress (`_tension_part`)", lambda: embedding._tension_part(sig),
                 set_tension, tension_block),
                ("basis and metric (`level_metric`)", lambda: metric.level_metric(M_, D_), set_metric,
                 metric_block),
                ("residual strain (`residual_voigt`)", lambda: residual_voigt(rg, target), set_metric,
                 metric_block)):
            one, blocked, same = compare(function, setter, block)
            rows.append((m, name, one, blocked, same))
            print(f"{m} elements, {name}: one pass {one:.1f} ms, blocks {blocked:.1f} ms, "
                  f"{one / blocked:.2f}x, identical {same}", flush=True)
            if not same:
                raise SystemExit(f"{name}: blocks and one pass differ")
    lines = ["## Blocked component arithmetic (residual strain, metric, tensile stress)", "",
             f"Machine: {describe()}; load average {start} at the start, {loadavg()} at "
             "the end.  Median of 7 runs per column, the two settings alternating in one "
             "process; blocks of "
             f"{metric_block} elements (`skfgrow.shell.metric.METRIC_BLOCK`) and {tension_block} "
             "points (`skfgrow.embedding._TENSION_BLOCK`).  Produced by `benchmarks/blocking.py`.", "",
             "| elements | computation | one pass (ms) | blocks (ms) | speed-up | values |",
             "|---|---|---|---|---|---|"]
    for m, name, one, blocked, same in rows:
        lines.append(f"| {m} | {name} | {one:.1f} | {blocked:.1f} | {one / blocked:.2f}x | "
                     f"{'identical' if same else 'DIFFER'} |")
    lines += ["", "Each of these runs once or more per growth step (the residual strain and the "
              "metric once per rest geometry, i.e. per step and per equilibrium correction; the "
              "tensile stress once per step matrix).  The per-element operations are unchanged, "
              "so every run gives the same numbers as before, bit for bit: the ripple cascade "
              "at its defaults ends in the same state (every array of its checkpoint equal), "
              f"{CASCADE}.", ""]
    with open(OUT, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {os.path.relpath(OUT)}")


if __name__ == "__main__":
    main()
