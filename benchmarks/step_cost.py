"""Seconds per growth step at ~1k and ~10k elements, by Table 4.1 stage.

    python benchmarks/step_cost.py

Scene: the bulge set-up (thick sheet, centre source) at 22x22 and 70x70
squares (968 and 9800 triangles).  Each size runs 3 x 10 steps after 3
warm-up steps; the table gives the median over the 3 repeats of the mean per
step.  Writes docs/step_cost.md (merged into docs/benchmarks.md).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine import describe              # noqa: E402
from skfgrow.demos import basic_shape     # noqa: E402
from skfgrow.scene import STAGES          # noqa: E402
from skfgrow.solvers import LinearSolver  # noqa: E402

SIZES = (22, 70)
#: The same script before the step-cost work (commit 957996a, loaded machine), for comparison.
BEFORE = {968: (0.158, 0.083, 0.048, 0.018), 9800: (1.394, 0.811, 0.266, 0.149)}
SAME_PROCESS = ("968 elements 0.113 -> 0.044 s (2.5x), 9800 elements 1.157 -> 0.437 s (2.7x; "
                "MTXF 0.711 -> 0.169, SOLV 0.142 -> 0.123, DIFF 0.125 -> 0.063, MISC 0.099 -> 0.046)")
THESIS = ("Thesis Table 4.1 (Java, i7-7700K, s per frame): curling sheet 1k elements 0.18-2.15; "
          "delicate wrinkle 4k/14k/30k 1.11/2.32/3.60; fruit 10k/23k/32k 0.83/1.52/2.92; "
          "ripple cascade 18k/36k/51k 1.32/2.99/3.75.")


def measure(n, repeats=3, steps=10, warmup=3):
    scene = basic_shape("centre", n=n)
    for _ in range(warmup):
        scene.step()
    per_stage, totals = [], []
    for _ in range(repeats):
        before = dict(scene.timings)
        t0 = time.perf_counter()
        for _ in range(steps):
            scene.step()
        totals.append((time.perf_counter() - t0) / steps)
        per_stage.append({k: (scene.timings[k] - before[k]) / steps for k in STAGES})
    med = {k: float(np.median([p[k] for p in per_stage])) for k in STAGES}
    # the rest of each repeat, then its median (a median of totals less medians of
    # stages is no repeat's figure and can even be negative)
    rest = float(np.median([t - sum(p.values()) for t, p in zip(totals, per_stage)]))
    return scene.state.n_elements, float(np.median(totals)), med, rest, LinearSolver(scene.config.solver).method


def main():
    rows = []
    solver = ""
    for n in SIZES:
        m, total, med, rest, solver = measure(n)
        rows.append(f"| {m} | {total:.3f} | " + " | ".join(f"{med[k]:.3f}" for k in STAGES)
                    + f" | {rest:.3f} |")
        print(rows[-1], flush=True)
    threads = os.environ.get("OPENBLAS_NUM_THREADS") or os.environ.get("OMP_NUM_THREADS") or "default"
    before = "; ".join(f"{m} elements {t:.3f} s (MTXF {a:.3f}, SOLV {b:.3f}, DIFF {c:.3f})"
                       for m, (t, a, b, c) in BEFORE.items())
    text = ["## Growth step cost (bulge scene, s per step)", "",
            f"Machine: {describe()}, shared while measured; "
            f"BLAS threads: {threads}; sparse solver: {solver}; numpy kernels (no numba); "
            "median of 3 × 10 steps (each column its own median: unaccounted is the median of "
            "each repeat's total less its stages, so the columns need not add up).", "",
            "| elements | total | " + " | ".join(STAGES) + " | unaccounted |",
            "|---" * (len(STAGES) + 3) + "|", *rows, "",
            f"Before the step-cost work (same script, commit 957996a, a busier machine): {before}. "
            "Old and new code stepping alternately in one process (3 rounds, median): "
            f"{SAME_PROCESS}.", "",
            THESIS, "",
            "MTXF = residual strain, element stiffness and plastic forces (one pass over the "
            "element batches), tensile geometric stiffness, scatter into the cached CSR pattern "
            "and lumped masses; SOLV = step matrix in the pattern, sparse factor + solve; "
            "DIFF = surface operators (scikit-fem, topology cached) + diffusion solve; "
            "MISC = growth (absorption, frames, target update) and the mirrored world; "
            "unaccounted = the rest geometry of the new configuration (the scene's inversion "
            "check; the next step reuses it), the state copy and checks; DECT/RESO = collisions "
            "(not used); MESH = remeshing (not configured in this scene)."]
    (ROOT / "docs" / "step_cost.md").write_text("\n".join(text) + "\n")


if __name__ == "__main__":
    main()
