"""Benchmark of skfgrow.solvers: pattern build, assembly and direct solvers.

Synthetic solid-shell-like systems: a structured triangle grid, each
triangle -> 6 nodes (front and back of its vertices) x 3 dofs, random SPD
18x18 element blocks. Every figure is the median of ``--repeat`` runs.
A last section times SuperLU's ordering (MMD alone against reverse
Cuthill-McKee then MMD, ``SolverOptions(preorder="rcm")``) on meshes
numbered as uniform refinement numbers them and on the delicate wrinkle's
remeshed last mesh (runs/delicate_wrinkle/checkpoint.npz, if present),
scalar (diffusion) and 18-dof (shell) systems alike.

    /work/venv/bin/python benchmarks/solvers.py            # 5k, 20k, 50k elements
    /work/venv/bin/python benchmarks/solvers.py --sizes 5000 --repeat 1

Writes docs/benchmarks_solvers.md (a fragment for docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine import describe  # noqa: E402
from skfgrow.mesh import edges, rectangle, uniform_prolongation  # noqa: E402
from skfgrow.solvers import PREFERENCE, LinearSolver, SparsePattern, available_methods  # noqa: E402


def shell_grid_dofs(n_elements: int):
    """(m, 18) solid-shell dofs of a square grid with about n_elements triangles."""
    nx = max(1, int(round(np.sqrt(n_elements / 2))))
    i, j = np.meshgrid(np.arange(nx), np.arange(nx), indexing="ij")
    v = lambda a, b: (a * (nx + 1) + b).ravel()  # noqa: E731
    p0, p1, p2, p3 = v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)
    tri = np.concatenate([np.stack([p0, p1, p2], 1), np.stack([p0, p2, p3], 1)])
    return shell_dofs(tri, (nx + 1) ** 2)


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def splu_kwargs():
    return dict(diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))


def permuted_gather(A: sp.csr_matrix, p: np.ndarray):
    """CSC structure of A[p][:, p] and the map from A.data into it (once per pattern)."""
    marker = sp.csr_matrix((np.arange(1, A.nnz + 1, dtype=np.float64), A.indices, A.indptr), shape=A.shape)
    Ap = marker[p][:, p].tocsc()
    Ap.sort_indices()
    return Ap, Ap.data.astype(np.int64) - 1


def shell_dofs(triangles, n_vertices):
    """(m, 18) solid-shell dofs of a triangle mesh: front and back nodes, 3 dofs each."""
    nodes = np.concatenate([triangles, triangles + n_vertices], axis=1)
    return (3 * nodes[:, :, None] + np.arange(3)).reshape(len(triangles), 18), 6 * n_vertices


def scalar_system(triangles, n_vertices):
    """SPD matrix on the vertex graph: a graph Laplacian plus a diagonal (the pattern of
    the diffusion's ``A - h D L``; SuperLU's ordering sees the pattern only)."""
    e = edges(triangles)[0]
    ones = np.ones(len(e))
    L = sp.coo_matrix((np.r_[ones, ones], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                      shape=(n_vertices, n_vertices)).tocsr()
    return (sp.diags(np.asarray(L.sum(axis=1)).ravel() + 1.0) - L).tocsr()


WRINKLE = ROOT / "runs" / "delicate_wrinkle" / "checkpoint.npz"


def ordering_meshes(levels):
    """(label, triangles, shell too) of the ordering section: a 16 x 8 "alternate"
    sheet (the ripple cascade's and the ablation's) refined uniformly ``levels``
    times, numbered as skfgrow.mesh.uniform_prolongation numbers it, then the
    delicate wrinkle's last (remeshed) mesh where a run left its checkpoint
    (``skfgrow run cases/delicate_wrinkle.py --out runs/delicate_wrinkle``).  The
    18-dof system is left out at the finest refinement: beyond this machine's patience."""
    p0, t0 = rectangle(16, 8, 2.0, 1.0, pattern="alternate")
    meshes = [(f"16 x 8 refined {level} times", uniform_prolongation(t0, len(p0), level)[1],
               level < max(levels)) for level in levels]
    if WRINKLE.is_file():
        from skfgrow.runner import load_run_checkpoint
        state = load_run_checkpoint(WRINKLE)[0]
        meshes.append((f"delicate wrinkle's last mesh (remeshed, t = {float(state.time):g} s)",
                       np.asarray(state.triangles), True))
    return meshes


def bench_orderings(levels, repeat, rng):
    """SuperLU's ordering, MMD alone against RCM then MMD, on :func:`ordering_meshes`."""
    kw = splu_kwargs()
    rows = []
    for label, t, with_shell in ordering_meshes(levels):
        n = int(t.max()) + 1
        systems = [("scalar", scalar_system(t, n))]
        if with_shell:
            dofs, n_dofs = shell_dofs(t, n)
            B = rng.standard_normal((len(t), 18, 18))
            systems.append(("shell", SparsePattern(dofs, n_dofs).assemble(
                B @ B.transpose(0, 2, 1) / 18 + 0.05 * np.eye(18))))
        for kind, A in systems:
            b = rng.standard_normal(A.shape[0])
            times = {"MMD": [], "RCM then MMD": []}
            fills, resid = {}, {}
            for _ in range(repeat):
                for name in times:
                    c0 = time.perf_counter()
                    if name == "MMD":
                        lu = spla.splu(A.T.tocsc(), permc_spec="MMD_AT_PLUS_A", **kw)
                        x = lu.solve(b)
                    else:
                        q = reverse_cuthill_mckee(A, symmetric_mode=True)
                        lu = spla.splu(A[q][:, q].T.tocsc(), permc_spec="MMD_AT_PLUS_A", **kw)
                        x = np.empty_like(b)
                        x[q] = lu.solve(b[q])
                    times[name].append(time.perf_counter() - c0)
                    fills[name] = lu.L.nnz + lu.U.nnz
                    resid[name] = float(np.linalg.norm(A @ x - b) / np.linalg.norm(b))
            rows.append(dict(mesh=label, kind=kind, elements=len(t), n=A.shape[0],
                             variants={k: dict(wall=statistics.median(v), fill=fills[k], residual=resid[k])
                                       for k, v in times.items()}))
            print(f"  ordering: {label} {kind} {A.shape[0]} dofs "
                  + ", ".join(f"{k} {statistics.median(v):.2f} s" for k, v in times.items()), flush=True)
    return rows


def bench_size(n_target: int, repeat: int, methods, rng):
    dofs, n_dofs = shell_grid_dofs(n_target)
    m = len(dofs)
    row = dict(m=m, n_dofs=n_dofs)
    B = rng.standard_normal((m, 18, 18))
    Ke = B @ B.transpose(0, 2, 1) / 18 + 0.05 * np.eye(18)

    # -- pattern ----------------------------------------------------------
    row["pattern_blocked"] = median_time(lambda: SparsePattern(dofs, n_dofs), repeat)
    swapped = dofs[:, [1, 0] + list(range(2, 18))]  # defeats node-block detection
    row["pattern_scalar"] = median_time(lambda: SparsePattern(swapped, n_dofs), repeat)
    pattern = SparsePattern(dofs, n_dofs)
    row["nnz"] = pattern.nnz

    # -- assembly ---------------------------------------------------------
    row["assemble_add_at"] = median_time(lambda: pattern.assemble(Ke), repeat) / m
    scat64 = pattern.scatter.astype(np.intp)
    row["assemble_bincount"] = (
        median_time(lambda: np.bincount(scat64, weights=Ke.reshape(-1), minlength=pattern.nnz), repeat) / m
    )
    r = np.repeat(dofs, 18, axis=1).ravel()
    c = np.tile(dofs, (1, 18)).ravel()
    row["assemble_coo"] = (
        median_time(lambda: sp.coo_matrix((Ke.reshape(-1), (r, c)), shape=(n_dofs, n_dofs)).tocsr(), repeat) / m
    )
    r = c = scat64 = None   # free the arrays (the lambdas above close over them)
    A = pattern.assemble(Ke)
    A2 = pattern.assemble(Ke * (1.0 + rng.random(m))[:, None, None])  # same pattern, new values
    b = rng.standard_normal(n_dofs)

    # -- solvers ----------------------------------------------------------
    row["solvers"] = {}
    for method in methods:
        res = {}
        if method == "spsolve":
            s = LinearSolver(method)
            res["factor"] = median_time(lambda: s.factorize(A).solve(b), repeat)  # one shot
        else:

            def first():
                s = LinearSolver(method)
                s.factorize(A)
                return s

            res["factor"] = median_time(first, repeat)
            s = first()
            res["solve"] = median_time(lambda: s.solve(b), repeat)
            res["refactor"] = median_time(lambda: s.factorize(A2), repeat)
            x = s.solve(b)
            res["residual"] = float(np.linalg.norm(A2 @ x - b) / np.linalg.norm(b))
        row["solvers"][method] = res

    # -- SuperLU: fresh MMD ordering per matrix vs an ordering kept per pattern.
    # Raw scipy calls, interleaved run by run so that load from other
    # processes hits every variant alike; CPU time (SuperLU is serial) is
    # the steadier figure on a shared machine.
    kw = splu_kwargs()
    C2 = A2.T.tocsc()
    lu = spla.splu(A.T.tocsc(), permc_spec="MMD_AT_PLUS_A", **kw)
    q = reverse_cuthill_mckee(A, symmetric_mode=True)
    lu_q = spla.splu(A[q][:, q].T.tocsc(), permc_spec="MMD_AT_PLUS_A", **kw)
    setups = {}
    for name, perm in [
        ("MMD perm_c kept", np.argsort(lu.perm_c)),  # column j of A Pc is column argsort(perm_c)[j]
        ("RCM then MMD kept", q[np.argsort(lu_q.perm_c)]),
        ("RCM kept", q),
    ]:
        t0 = time.perf_counter()
        setups[name] = (perm,) + permuted_gather(A, perm)
        setups[name] += (time.perf_counter() - t0,)

    def run_variant(name):
        if name == "MMD each time":
            return spla.splu(C2, permc_spec="MMD_AT_PLUS_A", **kw), None
        perm, Ap, gather, _ = setups[name]
        Ap.data = A2.data[gather]
        return spla.splu(Ap, permc_spec="NATURAL", **kw), perm

    names = ["MMD each time"] + list(setups)
    wall = {k: [] for k in names}
    cpu = {k: [] for k in names}
    last = {}
    for _ in range(repeat):
        for name in names:
            t0, c0 = time.perf_counter(), time.process_time()
            last[name] = run_variant(name)
            wall[name].append(time.perf_counter() - t0)
            cpu[name].append(time.process_time() - c0)
    variants = {}
    for name in names:
        lu2, perm = last[name]
        if perm is None:
            x = lu2.solve(b)
        else:
            x = np.empty_like(b)
            x[perm] = lu2.solve(b[perm])
        variants[name] = dict(
            setup=setups[name][3] if name in setups else 0.0,
            refactor=statistics.median(wall[name]),
            cpu=statistics.median(cpu[name]),
            fill=lu2.L.nnz + lu2.U.nnz,
            residual=float(np.linalg.norm(A2 @ x - b) / np.linalg.norm(b)),
        )
    row["splu_variants"] = variants
    return row


def machine_notes():
    blas = "unknown"
    try:
        blas = os.path.realpath("/usr/lib/x86_64-linux-gnu/libblas.so.3")
    except OSError:
        pass
    return (describe("scipy", "scikit-sparse", "pypardiso", "mkl")
            + f"; system BLAS (used by CHOLMOD): {blas}")


def render(rows, repeat, methods, orderings=()):
    out = ["## Sparse assembly and direct solvers (skfgrow.solvers)", ""]
    out.append(f"Machine: {machine_notes()}.")
    out.append("")
    out.append(
        f"1-minute load average at start / end of the run: {LOAD[0]:.1f} / {os.getloadavg()[0]:.1f} "
        "(the development machine is shared: wall-clock figures carry that noise)."
    )
    out.append("")
    out.append(
        f"Synthetic solid-shell systems: structured triangle grid, 18 dofs per element, random SPD "
        f"element blocks; medians of {repeat} runs (wall-clock seconds unless stated). Produced by "
        "`benchmarks/solvers.py`."
    )
    out.append("")
    out.append("### Pattern and assembly")
    out.append("")
    out.append(
        "| elements | dofs | nnz | pattern, node-blocked (s) | pattern, scalar keys (s) "
        "| assemble np.add.at (µs/elem) | np.bincount (µs/elem) | scipy COO→CSR (µs/elem) |"
    )
    out.append("|---|---|---|---|---|---|---|---|")
    for r in rows:
        out.append(
            f"| {r['m']} | {r['n_dofs']} | {r['nnz']} | {r['pattern_blocked']:.3f} | {r['pattern_scalar']:.3f} "
            f"| {1e6 * r['assemble_add_at']:.2f} | {1e6 * r['assemble_bincount']:.2f} | {1e6 * r['assemble_coo']:.2f} |"
        )
    out.append("")
    out.append("### Direct solvers")
    out.append("")
    out.append(
        "factor = first factorisation including the symbolic analysis; refactor = new values, same "
        "pattern (cholmod and pardiso reuse the analysis, splu its ordering); spsolve = one call "
        "(factor and solve), no reuse possible."
    )
    out.append("")
    out.append(
        "| elements | dofs | method | factor (s) | solve (s) | refactor (s) | refactor + solve (s) | rel. residual |"
    )
    out.append("|---|---|---|---|---|---|---|---|")
    for r in rows:
        for method in methods:
            res = r["solvers"][method]
            f = lambda key: f"{res[key]:.3f}" if key in res else "–"  # noqa: E731
            resid = f"{res['residual']:.1e}" if "residual" in res else "–"
            step = f"{res['refactor'] + res['solve']:.3f}" if "refactor" in res else f"{res['factor']:.3f}"
            out.append(
                f"| {r['m']} | {r['n_dofs']} | {method} | {f('factor')} | {f('solve')} | {f('refactor')} "
                f"| {step} | {resid} |"
            )
    out.append("")
    out.append("### SuperLU: does keeping the fill-reducing ordering pay?")
    out.append("")
    out.append(
        "The ordering is computed once per pattern (setup: the permutation plus the gather map of the "
        "symmetric permutation) and each refactor factors the permuted matrix with "
        'permc_spec="NATURAL", against a fresh MMD_AT_PLUS_A splu per matrix (raw scipy calls, '
        "variants interleaved run by run; CPU time is the steadier figure on a shared machine; "
        "setup leaves out the factorisation that yields an MMD ordering). "
        "`LinearSolver(\"splu\")` keeps the MMD ordering; with `preorder=\"rcm\"` (the "
        "diffusion's systems) the RCM then MMD one (last section)."
    )
    out.append("")
    out.append("| elements | variant | setup (s) | refactor wall (s) | refactor CPU (s) | nnz(L+U) | rel. residual |")
    out.append("|---|---|---|---|---|---|---|")
    for r in rows:
        for name, v in r["splu_variants"].items():
            out.append(
                f"| {r['m']} | {name} | {v['setup']:.3f} | {v['refactor']:.3f} | {v['cpu']:.3f} | {v['fill']} "
                f"| {v['residual']:.1e} |"
            )
    out.append("")
    big = rows[-1]

    def step(res):
        return res["refactor"] + res["solve"] if "refactor" in res else res["factor"]

    ranking = sorted(methods, key=lambda k: step(big["solvers"][k]))
    v = big["splu_variants"]
    saved = 1 - v["MMD perm_c kept"]["cpu"] / v["MMD each time"]["cpu"]
    out.append(
        f"In this run, at {big['m']} elements, the per-time-step cost (refactor + solve) ranks "
        f"{' < '.join(ranking)}; keeping the SuperLU ordering changed the refactor CPU time by "
        f"{-100 * saved:+.0f} %. `LinearSolver(method=\"auto\")` takes the first available of "
        f"{', '.join(PREFERENCE)}."
    )
    out.append("")
    if orderings:
        out.append("### SuperLU's ordering: reverse Cuthill-McKee first?")
        out.append("")
        out.append(
            "The 16 x 8 sheet of the ripple cascade and the ablation (256 elements, \"alternate\" "
            "diagonals) refined uniformly, its vertices numbered as `skfgrow.mesh.uniform_prolongation` "
            "numbers them (the coarse vertices first, then each level's midpoints): the meshes the "
            "source-dose check (`skfgrow.dose`) diffuses on; then the delicate wrinkle's last mesh, "
            "graded by the remesher and numbered as it left it. Scalar = the pattern of the diffusion "
            "system (vertex graph), shell = 18-dof element blocks on the same triangles. Time = ordering "
            "plus first factorisation and one solve (wall, median of "
            f"{repeat}); \"RCM then MMD\" permutes the matrix by reverse Cuthill-McKee before SuperLU's "
            "MMD_AT_PLUS_A (`SolverOptions(preorder=\"rcm\")`, what `Diffusion` uses); \"MMD\" orders "
            "it as numbered (the default, what the shell's systems use)."
        )
        out.append("")
        out.append("| mesh | elements | system | unknowns | MMD (s) | RCM then MMD (s) | nnz(L+U) MMD "
                   "| nnz(L+U) RCM then MMD | rel. residual |")
        out.append("|---|---|---|---|---|---|---|---|---|")
        for r in orderings:
            a, b = r["variants"]["MMD"], r["variants"]["RCM then MMD"]
            out.append(f"| {r['mesh']} | {r['elements']} | {r['kind']} | {r['n']} | {a['wall']:.2f} "
                       f"| {b['wall']:.2f} | {a['fill']} | {b['fill']} | {max(a['residual'], b['residual']):.1e} |")
        out.append("")
        worst = max(orderings, key=lambda r: r["variants"]["MMD"]["wall"] / r["variants"]["RCM then MMD"]["wall"])
        ratio = worst["variants"]["MMD"]["wall"] / worst["variants"]["RCM then MMD"]["wall"]
        out.append(
            f"Largest ratio in this run: MMD alone took {ratio:.0f} times as long as RCM then MMD "
            f"({worst['kind']}, {worst['mesh']}, {worst['n']} unknowns)."
        )
        slow = [r for r in orderings if r["variants"]["RCM then MMD"]["wall"] > r["variants"]["MMD"]["wall"]]
        if slow:
            r = max(slow, key=lambda r: r["variants"]["RCM then MMD"]["wall"] / r["variants"]["MMD"]["wall"])
            out.append("")
            out.append(
                f"Where RCM first costs most: {r['kind']}, {r['mesh']}, "
                f"{r['variants']['RCM then MMD']['wall'] / r['variants']['MMD']['wall']:.2f} times MMD's time. "
                "So `Diffusion` pre-orders (its scalar systems are cheap to factor and MMD's slow cases "
                "are theirs) and the shell does not."
            )
        out.append("")
    return "\n".join(out)


LOAD = os.getloadavg()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[5000, 20000, 50000])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--methods", nargs="+", default=None, help="default: all available")
    ap.add_argument("--levels", type=int, nargs="*", default=[3, 4, 5],
                    help="uniform refinements of the 16 x 8 sheet for the ordering section (none: skip)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks_solvers.md"))
    args = ap.parse_args()
    methods = args.methods or list(available_methods())
    rng = np.random.default_rng(0)
    rows = []
    for n in args.sizes:
        t0 = time.perf_counter()
        rows.append(bench_size(n, args.repeat, methods, rng))
        print(f"{n} elements done in {time.perf_counter() - t0:.1f} s", flush=True)
    orderings = bench_orderings(args.levels, args.repeat, rng) if args.levels else []
    text = render(rows, args.repeat, methods, orderings)
    Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
