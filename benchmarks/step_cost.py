"""Seconds per growth step at ~1k and ~10k elements, by Table 4.1 stage.

    python benchmarks/step_cost.py

Scene: the bulge set-up (thick sheet, centre source) at 22x22 and 70x70
squares (968 and 9800 triangles).  Each size runs 3 x 10 steps after 3
warm-up steps; the table gives the median over the 3 repeats of the mean per
step.  Writes docs/step_cost.md (merged into docs/benchmarks.md).
"""
from __future__ import annotations

import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow.demos import basic_shape     # noqa: E402
from skfgrow.scene import STAGES          # noqa: E402

SIZES = (22, 70)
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
    return scene.state.n_elements, float(np.median(totals)), med


def main():
    rows = []
    for n in SIZES:
        m, total, med = measure(n)
        rest = total - sum(med.values())
        rows.append(f"| {m} | {total:.3f} | " + " | ".join(f"{med[k]:.3f}" for k in STAGES)
                    + f" | {rest:.3f} |")
        print(rows[-1], flush=True)
    text = ["## Growth step cost (bulge scene, s per step)", "",
            f"Machine: {platform.machine()}, {os.cpu_count()} cores, shared while measured; "
            "median of 3 × 10 steps.", "",
            "| elements | total | " + " | ".join(STAGES) + " | unaccounted |",
            "|---" * (len(STAGES) + 3) + "|", *rows, "",
            THESIS, "",
            "MTXF = rest geometry, stiffness and plastic forces; SOLV = sparse factor + solve; "
            "DIFF = surface operators + diffusion solve; MISC = growth (absorption, frames, "
            "target update) and the mirrored world; DECT/RESO = collisions (not used); "
            "MESH = remeshing (not configured in this scene)."]
    (ROOT / "docs" / "step_cost.md").write_text("\n".join(text) + "\n")


if __name__ == "__main__":
    main()
