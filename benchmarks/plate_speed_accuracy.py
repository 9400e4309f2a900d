"""Error against wall time: the solid-shell ("plain", "ans") and scikit-fem's Morley plate.

Square plate, side a = 1, uniform load q, Kirchhoff reference centre
deflection w_K = c q a^4 / D with c = 0.00406235 (simply supported) or
0.00126532 (clamped), D = E t^3 / (12 (1 - nu^2)) (Timoshenko &
Woinowsky-Krieger, tables 8 and 35; the same reference as
skfgrow.verification.square_plate).  Meshes of n x n squares, 2 triangles
each (``skfgrow.mesh.rectangle``, pattern "right"), n = 4 ... 64.

* "plain" and "ans": ``skfgrow.solve_static`` with the boundary conditions of
  ``skfgrow.verification.square_plate`` (checked equal to it below).
* "morley": scikit-fem's Kirchhoff plate element ``ElementTriMorley`` (the
  peer in scikit-fem's own examples) on a MeshTri of the same triangles,
  bilinear form D ((1 - nu) kappa + nu tr(kappa) I) : kappa(v) with
  kappa = dd(w); simply supported: w = 0 at the boundary vertices (the
  normal-slope dofs are free), clamped: also the normal slope at the
  boundary edge midpoints = 0.  Its ratio does not depend on L/t (Kirchhoff).

Timed (median of ``--repeat``): everything from the mesh to the centre
deflection that depends on the element -- for the shell ``solve_static``
(sparsity pattern, element kernels, assembly, lumped mass, constraint
elimination, factorisation and solve); for Morley the Basis, ``asm`` of the
bilinear and linear forms, ``condense`` and the solve.  Both solve with the
same ``skfgrow.solvers.LinearSolver("auto")``.

    /work/venv/bin/python benchmarks/plate_speed_accuracy.py
    /work/venv/bin/python benchmarks/plate_speed_accuracy.py --meshes 4 8 --repeat 1

Writes docs/img/plate_speed_accuracy.png and docs/verification_plate.md
(a fragment for docs/verification.md).
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine import loadavg  # noqa: E402
from skfem import Basis, BilinearForm, LinearForm, MeshTri, asm, condense  # noqa: E402
from skfem.element import ElementTriMorley  # noqa: E402
from skfem.helpers import dd, ddot, eye, trace  # noqa: E402

from skfgrow import mesh as meshes  # noqa: E402
from skfgrow.dynamics import solve_static  # noqa: E402
from skfgrow.shell.geometry import Shell  # noqa: E402
from skfgrow.shell.material import LinearElastic  # noqa: E402
from skfgrow.solvers import LinearSolver  # noqa: E402
from skfgrow.verification import PLATE_COEFFICIENTS, square_plate  # noqa: E402

DOC = ROOT / "docs" / "verification_plate.md"
IMG = ROOT / "docs" / "img" / "plate_speed_accuracy.png"
E, NU, Q, SIDE = 1.0e6, 0.3, 1.0, 1.0
FORMULATIONS = ("plain", "ans", "morley")
SUPPORTS = ("simply_supported", "clamped")


def median_time(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def kirchhoff(support, thickness):
    D = E * thickness**3 / (12 * (1 - NU**2))
    return PLATE_COEFFICIENTS[support] * Q * SIDE**4 / D


def shell_case(n, slenderness, support, formulation, repeat):
    """(time, ratio, elements, dofs) of the solid-shell plate."""
    p, t = meshes.rectangle(n, n, SIDE, SIDE, pattern="right", center=True)
    thickness = SIDE / slenderness
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(E, NU)
    nn = shell.n_nodes
    tol = 1e-9 * SIDE
    on_x = np.abs(np.abs(p[:, 0]) - SIDE / 2) < tol
    on_y = np.abs(np.abs(p[:, 1]) - SIDE / 2) < tol
    fixed = np.zeros((2, nn, 3), bool)
    if support == "clamped":
        fixed[:, on_x | on_y, :] = True
    else:  # as skfgrow.verification.square_plate: w = 0 and the tilt along the edge fixed
        fixed[:, on_x | on_y, 2] = True
        fixed[:, on_x, 1] = True
        fixed[:, on_y, 0] = True
    forces = shell.area_load([0.0, 0.0, -Q])
    centre = np.argmin(np.linalg.norm(p[:, :2], axis=1))
    dt, res = median_time(lambda: solve_static(shell, mat, formulation=formulation, fixed=fixed,
                                               forces=forces), repeat)
    w = -res.mid[centre, 2]
    return dt, w / kirchhoff(support, thickness), shell.n_elements, 6 * nn


def morley_case(n, slenderness, support, repeat):
    """(time, ratio, elements, dofs) of scikit-fem's Morley plate on the same triangles."""
    p, t = meshes.rectangle(n, n, SIDE, SIDE, pattern="right", center=True)
    mesh = MeshTri(np.ascontiguousarray(p[:, :2].T), np.ascontiguousarray(t.T))
    thickness = SIDE / slenderness
    Dp = E * thickness**3 / (12 * (1 - NU**2))

    @BilinearForm
    def bending(u, v, w):
        k = dd(u)
        return Dp * ddot((1 - NU) * k + NU * eye(trace(k), 2), dd(v))

    @LinearForm
    def load(v, w):
        return Q * v

    def solve():
        basis = Basis(mesh, ElementTriMorley())
        K, f = asm(bending, basis), asm(load, basis)
        dofs = basis.get_dofs(mesh.boundary_facets())
        D = dofs.nodal["u"]
        if support == "clamped":
            D = np.concatenate([D, dofs.facet["u_n"]])
        A, b, x, I = condense(K, f, D=D)
        x[I] = LinearSolver("auto").factorize(A.tocsr()).solve(b)
        return basis, x

    dt, (basis, x) = median_time(solve, repeat)
    centre = np.argmin(np.linalg.norm(p[:, :2], axis=1))
    w = x[basis.nodal_dofs[0, centre]]
    return dt, w / kirchhoff(support, thickness), mesh.t.shape[1], basis.N


def run(meshes_n, slenderness_list, supports, repeat):
    rows = []
    for support in supports:
        for s in slenderness_list:
            for n in meshes_n:
                row = {"support": support, "L/t": s, "n": n}
                for f in FORMULATIONS:
                    if f == "morley":
                        row[f] = morley_case(n, s, support, repeat)
                    else:
                        row[f] = shell_case(n, s, support, f, repeat)
                print(support, s, n, {f: (f"{row[f][0]:.3f} s", f"{row[f][1]:.5f}") for f in FORMULATIONS},
                      flush=True)
                rows.append(row)
    return rows


def convergence(meshes_n, slenderness_list, supports, known):
    """ratio of "ans" per (support, L/t, n), reusing timed results where there are some."""
    out = {}
    for support in supports:
        for s in slenderness_list:
            for n in meshes_n:
                key = (support, s, n)
                out[key] = known.get(key)
                if out[key] is None:
                    out[key] = shell_case(n, s, support, "ans", 1)[1]
    return out


def rate(e_coarse, e_fine, factor):
    if e_coarse <= 0 or e_fine <= 0:
        return float("nan")
    return np.log(e_coarse / e_fine) / np.log(factor)


def plot(rows, slenderness_list, supports, path, repeat):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    styles = {"plain": ("tab:red", "s"), "ans": ("tab:blue", "o"), "morley": ("tab:green", "^")}
    labels = {"plain": "solid-shell \"plain\" (thesis element)", "ans": "solid-shell \"ans\"",
              "morley": "scikit-fem Morley (Kirchhoff)"}
    lines = {"simply_supported": "-", "clamped": "--"}
    fig, axes = plt.subplots(1, len(slenderness_list), figsize=(6.2 * len(slenderness_list), 5.0), squeeze=False)
    for ax, s in zip(axes[0], slenderness_list):
        for support in supports:
            sel = [r for r in rows if r["L/t"] == s and r["support"] == support]
            for f in FORMULATIONS:
                t = [r[f][0] for r in sel]
                e = [max(abs(r[f][1] - 1.0), 1e-6) for r in sel]
                c, mk = styles[f]
                ax.loglog(t, e, lines[support], color=c, marker=mk, ms=5,
                          label=f"{labels[f]}, {support.replace('_', ' ')}")
                if support == supports[0]:
                    for r, ti, ei in zip(sel, t, e):
                        ax.annotate(str(r["n"]), (ti, ei), textcoords="offset points", xytext=(4, 3),
                                    fontsize=7, color=c)
        ax.set_title(f"square plate, uniform load, L/t = {s:g}")
        ax.set_xlabel(f"wall time: assembly + solve [s] (median of {repeat})")
        ax.set_ylabel("|w_centre / w_Kirchhoff - 1|")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.suptitle("Error against cost; labels: n x n squares (2 triangles each)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def render(rows, conv, meshes_n, slenderness_list, conv_slenderness, supports, repeat, load0, load1):
    o = ["## Plate: accuracy against wall time (solid-shell and scikit-fem's Morley)", ""]
    o.append("Square plate a = 1, uniform load, E = 1e6, ν = 0.3; ratio = FE centre deflection / Kirchhoff "
             "(0.00406235 q a⁴/D simply supported, 0.00126532 q a⁴/D clamped). n × n squares, 2 triangles "
             "each (pattern \"right\"). Time = median of "
             f"{repeat} runs of assembly + solve (shell: `solve_static`, i.e. pattern, element kernels, "
             "assembly, lumped mass, constraints, factorisation, solve; Morley: Basis, `asm`, `condense`, "
             "solve), both with `LinearSolver(\"auto\")`. dofs = all unknowns before constraints "
             "(shell: 6 per vertex; Morley: one per vertex and one per edge). Morley is a Kirchhoff "
             "element, so its ratio is the same at every L/t. "
             f"Load average during the run: {load0} → {load1} on 2 shared cores (times are noisy). "
             "Produced by `benchmarks/plate_speed_accuracy.py`; chart: `docs/img/plate_speed_accuracy.png`.")
    o.append("")
    o.append("![plate error against time](img/plate_speed_accuracy.png)")
    o.append("")
    for support in supports:
        for s in slenderness_list:
            o.append(f"### {support.replace('_', ' ')}, L/t = {s:g}")
            o.append("")
            o.append("| mesh | elements | shell dofs | Morley dofs | plain: time (s) | plain: ratio "
                     "| ans: time (s) | ans: ratio | Morley: time (s) | Morley: ratio |")
            o.append("|---|---|---|---|---|---|---|---|---|---|")
            for r in rows:
                if r["support"] != support or r["L/t"] != s:
                    continue
                o.append(f"| {r['n']}×{r['n']} | {r['ans'][2]} | {r['ans'][3]} | {r['morley'][3]} "
                         f"| {r['plain'][0]:.3f} | {r['plain'][1]:.4g} | {r['ans'][0]:.3f} | {r['ans'][1]:.5f} "
                         f"| {r['morley'][0]:.3f} | {r['morley'][1]:.5f} |")
            o.append("")
    o.append("### Convergence of \"ans\"")
    o.append("")
    o.append("Ratio to Kirchhoff; rate = log₂(e_n / e_2n) of the error e = |ratio − 1| between successive "
             "meshes, and the overall rate between 8×8 and 64×64 (log(e_8/e_64)/log 8). A locking-free "
             "linear element should approach 2.")
    o.append("")
    # Reissner-Mindlin shear deflection of the simply supported plate: w_s = M / (kappa G t) with
    # -lap(M) = q, M = 0 on the edges; centre value of the unit Poisson problem on the square: 0.07367
    rm = {sup: 0.07367 / PLATE_COEFFICIENTS[sup] / (6 * (5 / 6) * (1 - NU)) for sup in supports}
    o.append("A solid-shell converges to the shear-deformable (Reissner–Mindlin-like) deflection, not to "
             "Kirchhoff's: w/w_K ≈ 1 + c (t/a)², with c = 0.07367/0.00406235/(6κ(1−ν)) = "
             f"{rm.get('simply_supported', rm[supports[0]]):.2f} for the simply supported plate (exact shear "
             "part for hard simple support, κ = 5/6) and, by the same leading-order estimate, "
             f"c ≈ {rm.get('clamped', rm[supports[-1]]):.1f} clamped: 1 + "
             + ", ".join(f"{rm[sup] / s**2:.1e}" for sup in supports for s in conv_slenderness)
             + f" ({', '.join(f'{sup.replace(chr(95), chr(32))} L/t = {s:g}' for sup in supports for s in conv_slenderness)}). "
             "So at L/t = 100 the error against Kirchhoff stops falling near that floor"
             + (f" (clamped, {meshes_n[-1]}×{meshes_n[-1]}: {conv[('clamped', 100.0, meshes_n[-1])]:.5f} against "
                f"the estimated {1 + rm['clamped'] / 1e4:.5f})" if ("clamped", 100.0, meshes_n[-1]) in conv else "")
             + ", and its \"rates\" there measure the floor, not the element.")
    o.append("")
    head = " | ".join(f"{n}×{n}" for n in meshes_n)
    o.append(f"| support | L/t | {head} | rates | rate 8→64 |")
    o.append("|---|---|" + "---|" * len(meshes_n) + "---|---|")
    for support in supports:
        for s in conv_slenderness:
            r = [conv[(support, s, n)] for n in meshes_n]
            e = [abs(x - 1) for x in r]
            rates = ", ".join(f"{rate(e[i], e[i + 1], meshes_n[i + 1] / meshes_n[i]):.2f}"
                              for i in range(len(meshes_n) - 1))
            overall = "–"
            if 8 in meshes_n and 64 in meshes_n:
                overall = f"{rate(e[meshes_n.index(8)], e[meshes_n.index(64)], 8):.2f}"
            o.append(f"| {support.replace('_', ' ')} | {s:g} | " + " | ".join(f"{x:.5f}" for x in r)
                     + f" | {rates} | {overall} |")
    o.append("")
    return "\n".join(o) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", type=int, nargs="+", default=[4, 8, 16, 32, 64])
    ap.add_argument("--slenderness", type=float, nargs="+", default=[100.0, 1000.0])
    ap.add_argument("--convergence-slenderness", type=float, nargs="+", default=[100.0, 1000.0, 10000.0])
    ap.add_argument("--supports", nargs="+", default=list(SUPPORTS), choices=SUPPORTS)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--doc", type=Path, default=DOC)
    ap.add_argument("--img", type=Path, default=IMG)
    args = ap.parse_args()
    # the benchmark's shell setup must be the verification module's
    for support in args.supports:
        mine = shell_case(8, 1000.0, support, "ans", 1)[1]
        ref = square_plate(8, 1000.0, support).ratio
        assert abs(mine - ref) <= 1e-10 * abs(ref), (support, mine, ref)
    load0 = loadavg()
    rows = run(args.meshes, args.slenderness, args.supports, args.repeat)
    # Morley must converge to the Kirchhoff value: the error falls monotonically, at O(h^2)
    # between the two finest meshes, and is below 1 % at 64 x 64
    for support in args.supports:
        sel = [r for r in rows if r["support"] == support and r["L/t"] == args.slenderness[0]]
        e = [abs(r["morley"][1] - 1) for r in sel]
        ok = all(b < a for a, b in zip(e, e[1:]))
        if len(e) > 1:
            ok &= rate(e[-2], e[-1], sel[-1]["n"] / sel[-2]["n"]) >= 1.7
        if sel[-1]["n"] >= 64:
            ok &= e[-1] < 0.01
        assert ok, ("Morley does not converge to Kirchhoff", support, e)
    known = {(r["support"], r["L/t"], r["n"]): r["ans"][1] for r in rows}
    conv = convergence(args.meshes, args.convergence_slenderness, args.supports, known)
    plot(rows, args.slenderness, args.supports, args.img, args.repeat)
    text = render(rows, conv, args.meshes, args.slenderness, args.convergence_slenderness, args.supports,
                  args.repeat, load0, loadavg())
    args.doc.parent.mkdir(parents=True, exist_ok=True)
    args.doc.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
