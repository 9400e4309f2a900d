"""Cost of the diffusion operators (lumped mass + P1 Laplacian) on a curved sheet.

    python benchmarks/diffusion.py

Compares, on the same surfaces, the two scikit-fem routes of
skfgrow/diffusion.py: the flattened-triangle assembly used by the time loop
(``Diffusion``: a per-topology set-up, then ``operators`` on new points at
every step) and the tetrahedral-layer reference route (``layer_laplacian``:
MeshWedge1.to_meshtet + FacetBasis, rebuilt from scratch).  Then the
backward Euler solve on the graded mesh of the delicate wrinkle's last state
(runs/delicate_wrinkle/checkpoint.npz, if present): SciPy's default splu
(COLAMD) and with the MMD_AT_PLUS_A ordering of the previous version,
against the SPD solve of ``Diffusion`` (held nodes eliminated symmetrically;
SuperLU in symmetric mode and CHOLMOD when installed).  Medians of 5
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
from skfgrow.diffusion import Diffusion, _SurfaceTopology, layer_laplacian  # noqa: E402
from skfgrow.solvers import available_methods  # noqa: E402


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
    lines += solve_table(ROOT / "runs" / "delicate_wrinkle" / "checkpoint.npz")
    (ROOT / "docs" / "benchmarks_diffusion.md").write_text("\n".join(lines) + "\n")


def solve_table(checkpoint):
    """One backward Euler factorisation + solve on a graded adaptive mesh."""
    if not checkpoint.is_file():
        return ["Diffusion solve: no wrinkle run yet (`python benchmarks/cases.py delicate_wrinkle`).", ""]
    from scipy.sparse.linalg import splu
    from skfgrow.runner import load_run_checkpoint
    state, *_ = load_run_checkpoint(checkpoint)
    p, t = state.rest[0], state.triangles
    D, h = 1e-3, 0.01                         # the wrinkle's coefficient and step
    u0 = state.morphogen[:, :1]               # (its source window closed at 2 s: no held node)
    rows = []
    for method in [m for m in ("splu", "cholmod") if m in available_methods()]:
        d = Diffusion(p, t, [D], h, solver=method)
        d.update_mesh(p)
        d.step(u0, 0.0)                       # the ordering / analysis, once per topology
        steps, updates = [], []
        for _ in range(5):
            # new values, same pattern: the step factorises afresh.  The operators'
            # rebuild (update_mesh, which the time loop makes every step too) is timed
            # apart, so that the row is a factorisation + solve like scipy's below
            t0 = time.perf_counter()
            d.update_mesh(p * (1.0 + 1e-9 * np.random.rand()))
            t1 = time.perf_counter()
            d.step(u0, 0.0)
            steps.append(time.perf_counter() - t1)
            updates.append(t1 - t0)
        kept = "reverse Cuthill-McKee then MMD, kept" if method == "splu" else "ordering kept"
        rows.append((f"`Diffusion`, {method} ({kept})", float(np.median(steps))))
    rows.append(("(`Diffusion.update_mesh`: the operators on the new surface, each step before it)",
                 float(np.median(updates))))
    mine = d.step(u0, 0.0)                    # on the surface of the last update
    S = (sp.diags(d.mass) - h * D * d.laplacian).tocsc()
    b = d.mass * u0[:, 0]
    ref = median_time(lambda: splu(S).solve(b), repeats=3)
    old = median_time(lambda: splu(S, permc_spec="MMD_AT_PLUS_A").solve(b), repeats=3)
    rows[:0] = [("scipy `splu`, MMD_AT_PLUS_A ordering, partial pivoting (the previous `Diffusion`)", old[0]),
                ("scipy `splu` defaults (COLAMD, partial pivoting)", ref[0])]
    diff = np.abs(mine[:, 0] - ref[1]).max() / np.abs(ref[1]).max()
    lines = ["### Diffusion solve", "",
             f"One step (factorisation + solve) on the delicate wrinkle's last mesh: {len(p)} vertices, "
             f"{len(t)} triangles, graded from 0.1 to 0.005; D = {D}, h = {h} s, "
             f"no held node. Medians of 5 runs (3 for scipy's splu), seconds; "
             f"largest difference between the solutions {diff:.1e} (relative).", "",
             "| solver | s per step |", "|---|---|"]
    lines += [f"| {name} | {sec:.3f} |" for name, sec in rows]
    lines.append("")
    return lines


if __name__ == "__main__":
    main()
