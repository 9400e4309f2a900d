"""Benchmark of the solid-shell element kernels: stiffness + internal force per element.

For each mesh size (about 5k, 20k and 50k triangles of a curved, perturbed
sheet) and formulation ("ans", "plain") it times, as medians of ``--repeat``
runs on the same process and mesh:

* skfgrow's default numpy path, stage by stage:
  ``strain_displacement`` -> ``element_stiffness`` -> ``K_e u_e`` (gather,
  batched matvec, ``assemble_vector``) -> ``SparsePattern.assemble``;
* the same pipeline with the direct construction this work replaced
  (``kernels._strain_displacement_reference`` and an unbatched ``B^T C B``):
  the before/after ratio on the same machine in the same run;
* the optional numba kernel (``skfgrow.shell._numba_kernels``), if numba is
  importable, with the same matvec and assembly;
* scikit-fem's ``asm`` of the plain form (:func:`skfgrow.shell.forms.assemble_plain`,
  stiffness only, including its Basis construction) up to ``--skfem-max``
  elements (default 20k: at 50k it takes minutes and GBs).

Every timed result is also checked: numpy vs reference vs numba element
matrices to round-off, and the plain kernel against scikit-fem's matrix.

    /work/venv/bin/python benchmarks/assembly.py
    /work/venv/bin/python benchmarks/assembly.py --sizes 5000 --repeat 1

Writes docs/benchmarks_element.md (a fragment for docs/benchmarks.md).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine import describe, loadavg  # noqa: E402
from skfgrow import mesh as meshes  # noqa: E402
from skfgrow.shell import kernels  # noqa: E402
from skfgrow.shell.forms import assemble_plain  # noqa: E402
from skfgrow.shell.geometry import Shell, element_dofs  # noqa: E402
from skfgrow.shell.material import LinearElastic  # noqa: E402
from skfgrow.solvers import SparsePattern  # noqa: E402

try:
    from skfgrow.shell import _numba_kernels as nbk
    HAVE_NUMBA = nbk.AVAILABLE
except ImportError:
    nbk, HAVE_NUMBA = None, False

OUT = ROOT / "docs" / "benchmarks_element.md"
MATERIAL = LinearElastic(1.0e6, 0.3)


#: wall-clock medians of every timing, keyed like the CPU ones (filled by median_time)
WALL = {}


def median_time(fn, repeat, key=None):
    """(median process CPU time [s], last result) of ``repeat`` calls.

    CPU time is reported because the 2 cores are shared with other jobs: wall
    time then mostly measures the scheduler. The wall-clock median is kept in
    ``WALL[key]``.
    """
    cpu, wall, out = [], [], None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    if key is not None:
        WALL[key] = statistics.median(wall)
    return statistics.median(cpu), out


def sheet(n_target, seed=0):
    """A curved, perturbed sheet with about n_target triangles (L = 1, t = 0.01)."""
    nx = max(2, int(round(np.sqrt(n_target / 2))))
    p, t = meshes.rectangle(nx, nx, 1.0, 1.0, pattern="alternate")
    p = meshes.perturb(p, t, 0.2 / nx, seed=seed)
    p[:, 2] = 0.1 * np.sin(3.0 * p[:, 0]) * np.cos(2.0 * p[:, 1])
    return Shell.from_surface(p, t, 0.01)


def reference_stiffness(geom, material, formulation):
    """The unbatched B^T C B that element_stiffness used before this work."""
    Ce = kernels._material_matrices(geom, material, formulation)
    m, nq = geom.dV.shape
    CB = np.matmul(Ce[:, None] * geom.dV[:, :, None, None], geom.B)
    return np.matmul(geom.B.reshape(m, nq * 6, 18).transpose(0, 2, 1), CB.reshape(m, nq * 6, 18))


def internal_force(K, u, pattern):
    """Assembled K_e u_e: gather, batched matvec, scatter."""
    ue = u[pattern.element_dofs]
    fe = np.matmul(K, ue[:, :, None])[:, :, 0]
    return pattern.assemble_vector(fe)


def batch_profile(M, D, geom, f, material, repeat):
    """CPU seconds in the parts of element_stiffness's batch loop, as it runs them.

    Plane-stress lamina law (``_splits_by_rows``): (covariant rows, -, weighted
    rows X, X^T X); otherwise: (covariant rows, rotation to B, C dV B, B^T (C B)).
    """
    zl, xi = kernels._rule_structure(f.rule)
    C = material.voigt_shell() if f.constitutive == "shell" else material.voigt_3d()
    split = kernels._splits_by_rows(C)
    m = M.shape[0]
    bs = kernels.BATCH
    buf = np.empty((bs, 9, 6, 18))
    CB = np.empty_like(buf)
    X = np.empty((bs, 36, 18))
    K = np.empty((m, 18, 18))
    clock = time.process_time
    parts = []
    for _ in range(repeat):
        tot = np.zeros(4)
        for s0 in range(0, m, bs):
            s1 = min(m, s0 + bs)
            mb = s1 - s0
            t0 = clock()
            kernels._batch_covariant(M[s0:s1], D[s0:s1], f, zl, xi)
            t1 = clock()
            if split:
                kernels._batch_weighted_rows(M[s0:s1], D[s0:s1], f, zl, xi, geom.dV[s0:s1],
                                             geom.shear_factor[s0:s1], C, X[:mb])
                t2 = t3 = clock()
                np.matmul(X[:mb].transpose(0, 2, 1), X[:mb], out=K[s0:s1])
            else:
                kernels._batch_B(M[s0:s1], D[s0:s1], f, zl, xi, buf[:mb])
                t2 = clock()
                w = geom.dV[s0:s1, :, None]
                kernels._apply_material(C, buf[:mb], w, w * geom.shear_factor[s0:s1, None, None], CB[:mb])
                t3 = clock()
                np.matmul(buf[:mb].reshape(mb, 54, 18).transpose(0, 2, 1), CB[:mb].reshape(mb, 54, 18),
                          out=K[s0:s1])
            t4 = clock()
            # the covariant part is also inside t1..t2: subtract it there
            tot += (t1 - t0, (t2 - t1) - (t1 - t0), t3 - t2, t4 - t3)
        parts.append(tot)
    return tuple(float(statistics.median(p[i] for p in parts)) for i in range(4)), split


def bench(n_target, repeat, skfem_max, rng):
    shell = sheet(n_target)
    M, D = shell.element_arrays()
    m, n = shell.n_elements, shell.n_nodes
    pattern = SparsePattern(element_dofs(shell.triangles, n), 6 * n)
    u = rng.standard_normal(6 * n)
    rows = []
    for name in ("ans", "plain"):
        f = kernels.get_formulation(name)
        r = {"m": m, "dofs": 6 * n, "formulation": name}
        # default numpy path, stage by stage
        r["B"], geom = median_time(lambda: kernels.strain_displacement(M, D, f), repeat, (m, name, "B"))
        r["K"], K = median_time(lambda: kernels.element_stiffness(geom, MATERIAL, f), repeat)
        r["Ku"], _ = median_time(lambda: internal_force(K, u, pattern), repeat)
        r["asm"], _ = median_time(lambda: pattern.assemble(K), repeat)

        def pipeline():
            g = kernels.strain_displacement(M, D, f)
            Kp = kernels.element_stiffness(g, MATERIAL, f)
            return internal_force(Kp, u, pattern), pattern.assemble(Kp)

        r["total"], _ = median_time(pipeline, repeat, (m, name, "total"))
        r["total_wall"] = WALL[(m, name, "total")]
        r["profile"], r["split"] = batch_profile(M, D, geom, f, MATERIAL, repeat)
        r["B_full"], _ = median_time(lambda: kernels.strain_displacement(M, D, f).B, repeat)
        # before this work: direct B (materialised) and unbatched B^T C B
        r["ref_B"], gref = median_time(lambda: kernels._strain_displacement_reference(M, D, f), repeat)
        r["ref_K"], Kref = median_time(lambda: reference_stiffness(gref, MATERIAL, f), repeat)

        def reference_pipeline():
            g = kernels._strain_displacement_reference(M, D, f)
            Kr = reference_stiffness(g, MATERIAL, f)
            return internal_force(Kr, u, pattern), pattern.assemble(Kr)

        # timed as one call sequence, as "total" is: the sum of the stages' medians
        # was not (on the new path the two differ by 16-24 %), and the ratio mixed them
        r["ref_total"], _ = median_time(reference_pipeline, repeat)
        r["err_ref"] = float(np.abs(K - Kref).max() / np.abs(Kref).max())
        gref = Kref = None   # free the arrays (the lambdas above close over them)
        if HAVE_NUMBA:
            nbk.element_stiffness(M[:4], D[:4], MATERIAL, f)          # compile outside the timing
            r["nb_K"], Knb = median_time(lambda: nbk.element_stiffness(M, D, MATERIAL, f), repeat, (m, name, "nb"))

            def numba_pipeline():
                Kn = nbk.element_stiffness(M, D, MATERIAL, f)
                return internal_force(Kn, u, pattern), pattern.assemble(Kn)

            r["nb_total"], _ = median_time(numba_pipeline, repeat)
            r["err_nb"] = float(np.abs(Knb - K).max() / np.abs(K).max())
            Knb = None   # free the arrays (the lambdas above close over them)
        if name == "plain" and m <= skfem_max:
            # scikit-fem asm of the plain BilinearForm on the same wedges (front/back dofs)
            r["skfem"], (K_sk, _) = median_time(
                lambda: assemble_plain(shell.front, shell.back, shell.triangles, MATERIAL), repeat,
                (m, name, "skfem"))
            r["skfem_wall"] = WALL[(m, name, "skfem")]
            fb = kernels.to_front_back(K)
            dofs = element_dofs(shell.triangles, n)
            K_fb = sp.coo_matrix((fb.ravel(), (np.repeat(dofs, 18, axis=1).ravel(), np.tile(dofs, (1, 18)).ravel())),
                                 shape=K_sk.shape).tocsr()
            r["err_skfem"] = float(abs(K_fb - K_sk).max() / abs(K_sk).max())
            K_sk = K_fb = None   # free the arrays (the lambdas above close over them)
        print({k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in r.items() if k != "profile"},
              flush=True)
        rows.append(r)
        geom = K = None   # free the arrays (the lambdas above close over them)
    return rows


def us(seconds, m):
    return f"{1e6 * seconds / m:.2f}"


def render(rows, repeat, skfem_max, load0, load1):
    o = ["## Element kernels: stiffness + internal force (skfgrow.shell.kernels)", ""]
    walls = [r["total_wall"] / r["total"] for r in rows]
    o.append(f"Machine: {describe('scikit-fem', 'numba')}. Load average (1 min) {load0} at the start and {load1} at the end "
             f"of the run. Every figure is the median of "
             f"{repeat} runs of **process CPU time** in µs per element (wall-clock medians, in brackets for "
             f"the totals, were {min(walls):.2f}–{max(walls):.2f}× the CPU times: where the cores are shared "
             "with other jobs the wall clock grows first, and CPU time is still inflated by the shared caches "
             "and memory bandwidth). Produced by `benchmarks/assembly.py`.")
    o.append("")
    o.append("Mesh: curved, perturbed sheet (alternate diagonals), L/t = 100. **B** = `strain_displacement` "
             "(lazy since this work: rest vectors, dV, frames; B itself is built when read), **K** = "
             f"`element_stiffness` (batches of {kernels.BATCH} elements; for the plane-stress lamina law of "
             "\"ans\" 36 weighted rows per element, for the 3D law of \"plain\" the full B, C·B and "
             "B^T (C B)), **Ku** = gather u_e, batched K_e u_e, `assemble_vector`, **asm** = "
             "`SparsePattern.assemble` of K. **total** = the four in one call sequence. **before** = the same "
             "pipeline with the direct construction that this work replaced "
             "(`kernels._strain_displacement_reference` and the unbatched B^T C B), timed as one call "
             "sequence like total (until 2026-12-25 it was the sum of its stages' medians, which "
             "overstated the speed-up by 1.2-1.3x). Target: ≤ 5 µs per element "
             "at 50k (the thesis's Java: 17 µs).")
    o.append("")
    o.append("| elements | dofs | formulation | B | K | Ku | asm | **total** (wall) | before | speed-up | "
             "numba K + Ku + asm | scikit-fem asm, plain (wall) | skfem / skfgrow |")
    o.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        m = r["m"]
        nb = us(r["nb_total"], m) if "nb_total" in r else "–"
        if "skfem" in r:
            sk = f"{us(r['skfem'], m)} ({us(r['skfem_wall'], m)})"
            ratio = f"{r['skfem'] / r['total']:.0f}×"
        else:
            sk = "–" if r["formulation"] == "ans" else f"not run (> {skfem_max})"
            ratio = "–"
        o.append(f"| {m} | {r['dofs']} | {r['formulation']} | {us(r['B'], m)} | {us(r['K'], m)} | {us(r['Ku'], m)} "
                 f"| {us(r['asm'], m)} | **{us(r['total'], m)}** ({us(r['total_wall'], m)}) "
                 f"| {us(r['ref_total'], m)} | {r['ref_total'] / r['total']:.1f}× | {nb} | {sk} | {ratio} |")
    o.append("")
    o.append("Profile of `element_stiffness` (CPU µs per element) as it runs: covariant strain rows and the "
             "frame rotation terms (`_batch_covariant`), then either the 36 weighted rows "
             "(`_batch_weighted_rows`, plane-stress law) or the rotation to the full B and C·dV·B (3D law), "
             "and the batched matmul. For comparison: reading `geom.B` in full (it is then built and "
             "cached: 0.4 GB at 50k elements) and the two stages of the direct construction it replaced.")
    o.append("")
    o.append("| elements | formulation | covariant rows | rows → X or B | C·B | matmul | full geom.B | "
             "before: direct B | before: B^T C B |")
    o.append("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        m = r["m"]
        cov, rot, cb, mm = r["profile"]
        cbs = "–" if r["split"] else us(cb, m)
        o.append(f"| {m} | {r['formulation']} | {us(cov, m)} | {us(rot, m)} | {cbs} | {us(mm, m)} "
                 f"| {us(r['B_full'], m)} | {us(r['ref_B'], m)} | {us(r['ref_K'], m)} |")
    o.append("")
    big = max(r["m"] for r in rows)
    at = {r["formulation"]: r for r in rows if r["m"] == big}
    if "ans" in at:
        r = at["ans"]
        line = (f"Summary at {big} elements (\"ans\"): the default numpy pipeline needs "
                f"{us(r['total'], big)} µs per element ({r['ref_total'] / r['total']:.1f}× faster than before this "
                f"work), which misses the 5 µs target; ")
        if "nb_total" in r:
            line += (f"the optional numba kernel brings the same pipeline to {us(r['nb_total'], big)} µs "
                     f"({r['total'] / r['nb_total']:.1f}× the numpy path). ")
        line += ("In the numpy path the cost is spread over many small array operations on (batch, 3, 3, 18) "
                 "blocks (numpy dispatch and temporaries, ~1 ns per element-operation on this machine), not "
                 "in the flops; building and storing the full B costs more than the whole batched kernel.")
        o.append(line)
        o.append("")
    o.append("Checks in the same run (max |ΔK| / max |K|): numpy vs before "
             + ", ".join(f"{r['err_ref']:.1e}" for r in rows)
             + ("; numba vs numpy " + ", ".join(f"{r['err_nb']:.1e}" for r in rows) if HAVE_NUMBA else "")
             + "; plain kernel vs scikit-fem's form "
             + ", ".join(f"{r['err_skfem']:.1e}" for r in rows if "err_skfem" in r) + ".")
    o.append("")
    o.append(f"scikit-fem is timed only up to {skfem_max} elements (`--skfem-max`): its `asm` of the plain "
             "form (stiffness only, including the Basis construction; no internal force) grows linearly and "
             "takes tens of seconds and several GB beyond that. The numba column is the optional "
             "`skfgrow.shell._numba_kernels.element_stiffness` (B and B^T C B fused per element, B never "
             "stored; compile time excluded), which nothing uses by default.")
    return "\n".join(o) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000, 50000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skfem-max", type=int, default=20000)
    ap.add_argument("--out", type=Path, default=OUT)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    load0 = loadavg()
    rows = []
    for n in args.sizes:
        rows += bench(n, args.repeat, args.skfem_max, rng)
    text = render(rows, args.repeat, args.skfem_max, load0, loadavg())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
