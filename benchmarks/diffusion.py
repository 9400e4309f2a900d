"""Cost of the diffusion operators (lumped mass + P1 Laplacian) on a curved sheet.

    python benchmarks/diffusion.py

Compares, on the same surfaces, the two scikit-fem routes of
skfgrow/diffusion.py: the flattened-triangle assembly used by the time loop
(``Diffusion``: a per-topology set-up, then ``operators`` on new points at
every step) and the tetrahedral-layer reference route (``layer_laplacian``:
MeshWedge1.to_meshtet + FacetBasis, rebuilt from scratch).  Medians of 5
runs; writes docs/benchmarks_diffusion.md.
"""
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow import mesh as meshes  # noqa: E402
from skfgrow.diffusion import _SurfaceTopology, layer_laplacian  # noqa: E402


def sheet(n):
    p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
    p = p.astype(float)
    p[:, 2] = 0.1 * np.sin(3 * p[:, 0]) * np.cos(2 * p[:, 1])
    return p, t


def median_time(f, repeats=5):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def main():
    rows = []
    for n in (22, 50, 105):
        p, t = sheet(n)
        t_topo, topo = median_time(lambda: _SurfaceTopology(p, t))
        t_ops, (_, L) = median_time(lambda: topo.operators(p))
        t_layer, L_ref = median_time(lambda: layer_laplacian(p, t))
        diff = sp.linalg.norm(L - L_ref) / sp.linalg.norm(L_ref)
        rows.append((len(t), t_topo, t_ops, t_layer, t_layer / t_ops, diff))
        print(rows[-1], flush=True)
    lines = ["## Diffusion operators", "",
             "Lumped mass and P1 Laplacian of a curved sheet, two scikit-fem routes "
             "(`benchmarks/diffusion.py`, medians of 5 runs, seconds). The time loop "
             "rebuilds the operators on the current surface every step and the topology "
             "part after every remesh.", "",
             "| triangles | topology set-up (flattened) | operators (flattened) "
             "| tetrahedral layer + FacetBasis | ratio | relative difference |",
             "|---|---|---|---|---|---|"]
    for m, a, b, c, r, d in rows:
        lines.append(f"| {m} | {a:.4f} | {b:.4f} | {c:.4f} | {r:.1f}x | {d:.1e} |")
    lines.append("")
    (ROOT / "docs" / "benchmarks_diffusion.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
