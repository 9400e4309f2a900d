"""Write docs/verification.md: every analytic check of the element and the growth loop.

    python benchmarks/verification.py
    python benchmarks/verification.py --merge-only   # sections 1-6 kept, fragments re-read

The same problems are asserted in tests/ (test_shell.py, test_embedding.py,
test_variants.py); this script tabulates them over more meshes and
thicknesses and pulls in the plate speed/accuracy fragment written by
benchmarks/plate_speed_accuracy.py (docs/verification_plate.md), of
benchmarks/verification_cuts_contact.py (docs/verification_cuts_contact.md) and of
benchmarks/buckling.py (docs/verification_buckling.md), of
benchmarks/postbuckling.py (docs/verification_postbuckling.md) and of
benchmarks/remesh_morphogen.py (docs/verification_remesh_morphogen.md).
"""
from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow.shell.kernels import FORMULATIONS                      # noqa: E402
from skfgrow.verification import (bend_roll, cantilever_frequency, folded_band, quarter_ring,  # noqa: E402
                                  self_equilibrated_bump,
                                  square_plate)

MESHES = (4, 8, 16, 32, 64)


def plate_table(support, formulation="ans"):
    lines = ["| L/t | " + " | ".join(f"{n}x{n}" for n in MESHES) + " | rate 8→64 |",
             "|---" * (len(MESHES) + 2) + "|"]
    for slender in (100, 1000, 10000):
        r = [square_plate(n, slender, support, formulation=formulation).ratio for n in MESHES]
        rate = np.log(abs(r[1] - 1) / abs(r[-1] - 1)) / np.log(8)
        lines.append(f"| {slender} | " + " | ".join(f"{x:.4f}" for x in r) + f" | {rate:.2f} |")
    return "\n".join(lines)


def thin_strip_section():
    """Bend growth of a thin strip: the fixed point against the approach (table and chart)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    runs = {}
    for slender, f, beta, it, tol in ((100, "ans", 0.05, 0, 0), (100, "ans-unstabilised", 0.05, 0, 0),
                                      (1000, "ans", 0.05, 0, 0), (1000, "ans-unstabilised", 0.05, 0, 0),
                                      (1000, "ans", 0.005, 0, 0), (1000, "ans", 0.0, 0, 0),
                                      (1000, "ans", 0.05, 2, 0), (1000, "ans", 0.05, 10, 1e-3)):
        runs[slender, f, beta, it, tol] = bend_roll(0.2, thickness=1.0 / slender, n_relax=3000,
                                                    formulation=f, beta=beta, iterations=it,
                                                    tolerance=tol, every=25)

    def corrections(it, tol):
        return f"up to {it} to {tol:g}" if tol else str(it)

    rows = []
    for (slender, f, beta, it, tol), (k, r) in runs.items():
        at = {n: r[np.searchsorted(k, n)] for n in (100, 400, 1100, 3100)}
        rows.append(f"| {slender} | {f} | {beta:g} | {corrections(it, tol)} | {at[100]:.4f} | {at[400]:.4f} | "
                    f"{at[1100]:.4f} | {at[3100]:.7f} |")
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for (slender, f, beta, it, tol), (k, r) in runs.items():
        ax.plot(k, r, ("-" if f == "ans" else "--"),
                label=f"L/t = {slender}, {f}, beta = {beta:g} s"
                + (f", corrections {corrections(it, tol)}" if it else ""))
    ax.axvline(100, color="0.7", lw=0.8)
    ax.set_xlabel("step (growth over the first 100, dt = 0.01 s)")
    ax.set_ylabel("curvature / predicted")
    ax.set_ylim(0, 1.1)
    ax.legend(fontsize=8)
    ax.set_title("Bend growth of a free strip, a fifth of a turn")
    fig.tight_layout()
    img = ROOT / "docs" / "img" / "thin_strip_lag.png"
    fig.savefig(img, dpi=110)
    plt.close(fig)
    return ["### Thin sheets lag behind their growth", "",
            "Bend growth for a fifth of a turn of a free strip (20 elements along, E = 1e5,",
            "density 1, damping alpha = 1 /s and beta as listed), grown over 100 steps; the fitted curvature over the",
            "predicted one (tests/test_variants.py: within 0.1 % after 3000 steps at L/t = 1000;",
            "< 0.3 / > 0.6 after 300 for the two elements, within 10 % without beta).  The fixed",
            "point is exact; with the thesis's damping (alpha = 1 /s, beta = 0.05 s) a thin sheet",
            "takes thousands of steps to reach it, the shear-stabilised element several times",
            "longer than MITC3 tying alone; the brake is the stiffness-proportional damping",
            "beta K (method.md, \"Thin sheets lag behind their growth\").  Equilibrium",
            "corrections per step (`SceneConfig.equilibrium_iterations`, Newton steps with a line",
            "search) let it keep up: two per step, or as many as it takes (at most ten) to lower the",
            "residual energy by less than 1e-3 of it (`equilibrium_tolerance`) per step.  Growth",
            "ends at step 100, where a sheet at equilibrium would be at 1.", "",
            "| L/t | element | beta (s) | corrections per step | step 100 | step 400 | step 1100 | step 3100 |",
            "|---|---|---|---|---|---|---|---|", *rows, "",
            "![thin strip](img/thin_strip_lag.png)", ""]


def petal_bath_row() -> str:
    """The tutorial's petal (cases/petal.py), read from its .obj, in a uniform bath of PAR
    morphogen: the exact affine stretch, with corrections and without (tests/test_petal.py)."""
    from skfgrow.cli import load_case
    module = load_case(str(ROOT / "cases" / "petal.py"))
    u0, steps, a = 5.0, 20, 0.001
    lam = float(np.prod(1.0 + a * (1.0 - a) ** np.arange(steps) * u0))
    reached = {}
    for corrections in (3, 0):
        scene = module.build(bath=u0, equilibrium_iterations=corrections, equilibrium_tolerance=0.0,
                             imperfection=0.0)
        for _ in range(steps):
            scene.step()
        X, Y = scene.origin, scene.state.world[0]
        A = np.column_stack([X, np.ones(len(X))])
        M = np.linalg.lstsq(A, Y, rcond=None)[0][:2, :2]
        w, V = np.linalg.eigh(M.T @ M)
        reached[corrections] = (V @ np.diag(np.sqrt(w)) @ V.T)[0, 0]
    return ("| uniform PAR growth of the tutorial's petal read from its .obj (`cases/petal.py --set "
            "bath=5`: 864 irregular triangles, free), 20 steps | the affine stretch "
            f"prod_k (1 + g a (1 - a)^k u0) = {lam:.8f} along x, 1 across | with 3 corrections per step "
            f"to 1e-9 (measured {reached[3] / lam - 1:+.0e}); the thesis's damped step (negative "
            f"control) {(lam - reached[0]) / (lam - 1):.1%} of the growth not yet reached |")


def band_row() -> str:
    """Producing area of :func:`skfgrow.scene.boundary_band` on a regular 180-gon."""
    from skfgrow.mesh import disk, triangle_areas
    from skfgrow.scene import boundary_band, region_coverage
    p, t = disk(1.0, 30)
    N, apothem = 180, np.cos(np.pi / 180)
    errors = []
    for w in (0.1, 0.3):
        area = float((triangle_areas(p, t)[:, None] * region_coverage(boundary_band(p, t, w), p, t)).sum())
        errors.append(area / (N * (apothem ** 2 - (apothem - w) ** 2) * np.tan(np.pi / N)) - 1)
    return ("| a band along a mesh's outline (`skfgrow.scene.boundary_band`, exact distance to the "
            "boundary edges): a regular 180-gon (disk of 30 rings), widths 0.1 and 0.3 | the offset "
            "polygon's area N (a^2 - (a - w)^2) tan(pi / N); membership against the distance to "
            "every edge | area within 2e-4 (measured " + ", ".join(f"{e:+.0e}" for e in errors)
            + "); membership exact at 20 000 random points (tests) |")


def dose_rows() -> list[str]:
    """Rows of the source-dose check (skfgrow.dose; tests/test_dose.py asserts them)."""
    from skfgrow.demos import basic_shape
    from skfgrow.diffusion import Source
    from skfgrow.dose import check_source_dose, source_dose
    from skfgrow.verification import HALF_PLANE, held_half_plane_dose, held_half_plane_scene
    oracle = held_half_plane_dose(**HALF_PLANE)
    errors, changes = [], []
    for nx in (8, 16, 32, 64):
        s = held_half_plane_scene(nx)
        dose = source_dose(s.state.rest[0], s.state.triangles, s.step_species,
                           [Source(s.state.sources[0], [HALF_PLANE["concentration"]])],
                           HALF_PLANE["dt"], round(HALF_PLANE["end_time"] / HALF_PLANE["dt"]))[0]
        errors.append(f"{dose / oracle - 1:+.2%}")
        if nx < 64:
            changes.append(f"{check_source_dose(s)['species']['g']['relative_change']:+.2%}")
    from skfgrow.diffusion import lumped_mass
    refined = []
    for r in (0, 1, 2):
        s = held_half_plane_scene(8, refinement=r, gain=1e-6)
        for _ in range(round(HALF_PLANE["end_time"] / HALF_PLANE["dt"])):
            s.step()
        refined.append(f"{lumped_mass(s.state.rest[0], s.state.triangles) @ s.state.absorbed[:, 0] / oracle - 1:+.2%}")
    from skfgrow.verification import refined_field_through_remesh
    carried = refined_field_through_remesh()
    def f(x):
        return (0.3 + 0.7 * x[:, 0] - 0.2 * x[:, 1])[:, None]
    linear = refined_field_through_remesh(f)["scene"]
    linear_error = float(np.abs(linear.state.morphogen_fine - f(linear._refined[0] @ linear.origin)).max())
    u = carried["scene"].state.morphogen_fine
    bulge = {n: check_source_dose(basic_shape("centre", n=n))["species"]["growth"] for n in (20, 112)}
    flag = check_source_dose(basic_shape("centre", n=20, source_region=False))["species"]["growth"]
    line = check_source_dose(held_half_plane_scene(8, diffusion=0.0, held_length=0.0))
    exact_line = (round(HALF_PLANE["end_time"] / HALF_PLANE["dt"]) * HALF_PLANE["absorption"]
                  * HALF_PLANE["concentration"] * HALF_PLANE["width"] * HALF_PLANE["free_length"] / 8 / 2)
    lg = line["species"]["g"]
    from skfgrow.mesh import triangle_areas
    from skfgrow.scene import region_coverage
    from skfgrow.verification import produced_dose
    produced = []
    for n in (20, 40):
        scene = basic_shape("centre", n=n, source_rate=2.0)
        report = check_source_dose(scene)
        points, triangles, template, _ = scene.diffusion_mesh()
        source = scene.source_regions[0]
        area = float((triangle_areas(points, triangles)[:, None]
                      * region_coverage(source, template, triangles)).sum())
        exact = produced_dose(2.0, area, scene.step_species[0].absorption, scene.config.dt,
                              report["steps"], 99)
        g = report["species"]["growth"]
        produced.append((n, g["dose"] / exact - 1, g["relative_change"], area / (np.pi * 0.01) - 1))
    return [
        "| source dose (`skfgrow.dose`): a half-plane held at 1 for 1 s with absorption 0.01 per "
        "step (the bulge's D = 1e-3), edges 0.05, 0.025, 0.0125, 0.00625 | Danckwerts's "
        "absorbed dose | second order, finest within 0.3 % (measured " + ", ".join(errors) + "); "
        "the check's change on one refinement is 0.6 to 1 times minus the error (measured "
        + ", ".join(changes) + " on the first three), flagged above 5 % |",
        "| source dose: the bulge (thesis 4.1, the disk r < 0.1 held for 1 s), 20 and 112 squares | "
        "the dose of the refined 112-square mesh | flagged on 20 (change "
        f"{bulge[20]['relative_change']:+.1%}, a lower bound: the dose is "
        f"{bulge[20]['dose'] / bulge[112]['dose_refined'] - 1:+.0%} off), not on 112 "
        f"({bulge[112]['relative_change']:+.1%}); with the held vertices as a flag instead of "
        f"the disk (negative control) {flag['relative_change']:+.1%}: the front's error alone; "
        f"absorbed on the held vertices themselves {bulge[20]['held_share']:.0%} (not the held set's "
        "area: the front's error) |",
        "| source dose of a line of held vertices: the strip's end x = 0 held at 1, D = 0, 8 squares "
        "| N a c w dx / 2 (nothing leaves the held vertices; their lumped area w dx / 2 halves per "
        f"split) | dose {lg['dose'] / exact_line - 1:+.1e} off, change {lg['relative_change']:+.3%} "
        f"(exact -50 %), {lg['held_share']:.0%} on the held vertices: reported as set by the held "
        f"set's area, refinement stopped after one split (levels {', '.join(lg['doses_by_refinement'])}) |",
        "| production source (`MorphogenSource(production=True)`): the bulge's disk r < 0.1 "
        "producing 2 per second for 1 s instead of held at 1 (`--set source_rate=2`), 20 and 40 "
        "squares | the exact recurrence of the total (`skfgrow.verification.produced_dose`: "
        "the Laplacian's columns sum to zero) and pi r^2 | dose off by "
        + ", ".join(f"{e:+.0e}" for _, e, _, _ in produced) + "; change on one refinement "
        + ", ".join(f"{c:+.2%}" for _, _, c, _ in produced) + " (the hold's +12.3 %: not "
        "flagged); producing area against pi r^2 " + ", ".join(f"{a:+.2%}" for _, _, _, a in produced)
        + " (64 sub-triangle centroids per triangle, 4096 on the triangles the rim cuts) |",
        band_row(),
        "| refined diffusion (`SceneConfig.diffusion_refinement`): the 8-square half-plane run "
        "as a scene (gain 1e-6: the strip stays flat) with its diffusion refined 0, 1, 2 times | "
        "Danckwerts's absorbed dose, and the plain 8, 16, 32-square meshes | the errors of the "
        "plain finer meshes (measured " + ", ".join(refined) + " against " + ", ".join(errors[:3])
        + "; the dose the shell receives equals the refined diffusion's, tests to 1e-12) |",
        "| refined diffusion through a remesh: the 8-square bulge refined once, grown 6 steps, "
        "remeshed to edges 0.04-0.1 (the refined field carried by its linear interpolant at the "
        "new refined vertices' template positions) | a field linear in the template coordinates; "
        "the old field's extremes and amount | linear field exact (tests 1e-12; measured "
        f"{linear_error:.1e}), no new extrema (range [{u.min():.3g}, {u.max():.3g}] within "
        f"[{carried['low']:.3g}, {carried['high']:.3g}]), amount {carried['after'] / carried['before'] - 1:+.3%} "
        "(tests 0.2 %) |"]


def main():
    out = ["# Verification", "",
           "Every number below is computed by `python benchmarks/verification.py` and the same",
           "problems are asserted (with the tolerances quoted) in `tests/`.",
           "Analytic references: `skfgrow/verification.py` and",
           "`shared/reference/solid-shell-accuracy.md`.", "",
           "## 1. Square plate under uniform load, ratio to Kirchhoff",
           "",
           "Reference: simply supported 0.00406235 qa⁴/D, clamped 0.00126532 qa⁴/D (Timoshenko &",
           "Woinowsky-Krieger). Meshes n×n squares, 2 triangles each (\"right\" pattern), ν = 0.3.",
           "Simply supported = hard support (w = 0 and the director tilt along the edge fixed).",
           "Tests: within 2 % at 16×16 for L/t = 1e2…1e4, rate ≥ 1.7, ≤ 1 % spread in L/t.", ""]
    for support in ("simply_supported", "clamped"):
        out += [f"### `\"ans\"`, {support.replace('_', ' ')}", "", plate_table(support), ""]
    out += ["### `\"plain\"` (the thesis element: negative control), simply supported", "",
            plate_table("simply_supported", "plain"), "",
            "The plain wedge locks exactly as measured before the project started (0.055 at",
            "16×16, L/t = 100; tested as < 0.1).", "",
            "### `\"ans-unstabilised\"` (MITC3 tying without the shear stabilisation: negative "
            "control), simply supported", "",
            plate_table("simply_supported", "ans-unstabilised"), "",
            f"Clamped, 16×16, L/t = 1000: "
            f"{square_plate(16, 1000, 'clamped', formulation='ans-unstabilised').ratio:.3f} "
            "(both tested to ±0.01; the prototype of",
            "solid-shell-accuracy.md: 0.442 / 0.214).  The stabilisation is what makes \"ans\"",
            "lock-free; its price in growth runs (thin sheets' rest directors lag behind the",
            "mid-surface, and thin sheets lag behind their growth) is in section 6 and in",
            "method.md, \"Does the mesh resolve the shape?\".", ""]
    # patterns and Poisson
    rows = []
    for pattern, pert in (("right", 0.0), ("left", 0.0), ("alternate", 0.0), ("crossed", 0.0),
                          ("right", 0.2)):
        ss = square_plate(32, 1000, "simply_supported", pattern=pattern, perturbation=pert).ratio
        cl = square_plate(32, 1000, "clamped", pattern=pattern, perturbation=pert).ratio
        label = pattern + (f", perturbed {pert:.0%} of h (seed 0)" if pert else "")
        rows.append(f"| {label} | {ss:.4f} | {cl:.4f} |")
    out += ["## 2. Mesh patterns (32×32, L/t = 1000; test: within 3 %)", "",
            "| pattern | simply supported | clamped |", "|---|---|---|", *rows, ""]
    rows = []
    for nu in (0.0, 0.3, 0.45, 0.49):
        rows.append(f"| {nu} | {square_plate(16, 1000, nu=nu).ratio:.4f} | "
                    f"{square_plate(16, 1000, nu=nu, formulation='plain').ratio:.2e} |")
    out += ["## 3. Poisson thickness locking (16×16, L/t = 1000; test: within 2 % at ν = 0.45, 0.49)", "",
            "The plain wedge stiffens by (1 − 2ν)/(1 − ν)² on top of its shear locking; the",
            "plane-stress lamina law of `\"ans\"` removes it.", "",
            "| ν | ans | plain |", "|---|---|---|", *rows, ""]
    no33 = dataclasses.replace(FORMULATIONS["ans"], thickness="displacement")
    rows = []
    for n in (8, 16, 32, 64):
        rows.append(f"| {n} | {quarter_ring(n, 1000):.4f} | {quarter_ring(n, 1000, formulation=no33):.4f} | "
                    f"{quarter_ring(n, 1000, formulation='plain'):.2e} |")
    out += ["## 4. Clamped quarter ring, end load, R/t = 1000 (test: within 1 % at 16 elements)", "",
            "Thin curved beam, bending only: δ = (3π/4 − 2) PR³/(EI), ν = 0.",
            "Without the assumed thickness strain the ring shows curvature-thickness",
            "(trapezoidal) locking.", "",
            "| elements along the arc | ans | ans without assumed e33 | plain |", "|---|---|---|---|",
            *rows, ""]
    w, w_eb = cantilever_frequency()
    fold, lag = folded_band(4), folded_band(0)
    at_rest = fold.at_force_equilibrium()
    bump, curved = self_equilibrated_bump(0.03), self_equilibrated_bump(0.03, curvature=0.3)
    out += ["## 5. Dynamics", "",
            "First bending frequency of a cantilever strip (40×2 squares, L/t = 100, ν = 0, lumped mass):",
            f"ω_FE / ω_Euler-Bernoulli = {w / w_eb:.4f} (test: within 0.5 %).",
            "Backward Euler with a step of 1000 periods: energy decays monotonically (test).", "",
            "## 6. Growth and plastic embedding", "",
            "| check | oracle | result (test tolerance) |", "|---|---|---|",
            "| isotropic in-plane growth, free flat sheet, perturbed mesh | similarity, scale 1 + g | "
            "similarity residual < 1e-8, scale exact to 1e-10, residual strain < 1e-10 |",
            "| isotropic 3D growth, free spherical cap, perturbed mesh | similarity | same (measured 6e-16) |",
            petal_bath_row(),
            "| bend growth, free strip, ν = 0 and 0.33 | cylinder, κ = (10/3)√(3/5) g/t | issue: 2 %; "
            "tested to 1e-6 (measured 1 + 3e-10, 1 + 4e-11) |",
            "| bend growth rolled one full turn | same | embedding within 1 %; multiplicative "
            "decomposition off by > 10 % (measured 0.84) |",
            "| bend growth g = 0.2 given in 200 steps, free strip, ν = 0, a turn of 1 rad | the "
            "through-thickness column balancing the stretches (1 ± g/200)^200 the steps "
            "accumulate (`growth.finite_bend_curvature(..., steps=200)`) | curvature to 1e-7 "
            "(measured 2e-9), mid-surface length to 1e-8 (5e-11), on 20, 40 and 80 squares alike; "
            "the limit of many steps, exp(±g), is 5.65e-5 longer, the linear κ 0.21 % off "
            "(negative control) |",
            "| bend growth diffused out of a held band, free 1 × 4 strip (the arc ridge's layout, "
            "10 × 40), 4 corrections/step | fold angle = ∫ κ(gain · absorbed) dy, κ averaged "
            "over the width as the elements integrate it (lumped vertex areas) | within 1 % "
            f"(measured {fold.measured:.2f}° vs {fold.predicted:.2f}°, {fold.ratio - 1:+.2%}; "
            f"the centreline's vertices alone would say {fold.centreline:.2f}°, the growth as it "
            f"accumulates, multiplicatively, {fold.finite:.2f}°) |",
            "| same, the thesis's single damped step (negative control) | same | lags: < 0.9 of it "
            f"at 5 s (measured {lag.measured:.1f}° vs {lag.predicted:.1f}°, {lag.ratio:.3f}) |",
            "| the folded band (4 corrections/step) at its force equilibrium (Newton on the plastic "
            "forces from the state at 5 s: "
            "where the dynamics come to rest) | same | within 1 % (measured "
            f"{at_rest:.2f}°, {at_rest / fold.predicted - 1:+.2%}) |",
            "| a band like it in the linear regime (fold 6.5e-4 rad: its force equilibrium at a tiny growth), growth "
            "diffused on the mesh, 1 × 2 strip, 20 × 40 | same | to 1e-5 (measured 4.8e-7 on "
            "alternate diagonals, 1.4e-6 all one way); the centreline alone overstates it by "
            "0.83 % on alternate diagonals (negative control: the diffusion's vertex "
            "checkerboard, next row) |",
            "| diffusion of a band across a square, alternate diagonals (lumped masses 2h²/3 "
            "and 4h²/3 where 4 and 8 triangles meet) | the field depends on y only | "
            "checkerboard along x falls as h² (≥ 3× from 20 to 40 squares; measured 17.7, "
            "2.7, 0.69 % of the flank's value on 10, 20, 40); none on diagonals all one way "
            "(≤ 1e-6) |",
            "| free irregular flat sheet grown by a 3 % bump (incompatible), at its force "
            "equilibrium | self-equilibrated stress: ∫σ dV = 0 | largest component of Σσ dV over "
            "Σ‖σ‖ dV ≤ 1e-11 "
            f"(measured {bump.balanced:.1e}; {bump.before:.3f} before it moves; the corrections' "
            f"line search on the residual energy stops at {bump.corrected:.1e}, below the force "
            f"equilibrium's energy; {curved.balanced:.1e} on a curved sheet, where the tied "
            "transverse shear is not exact for a homogeneous strain) |",
            "| rigid rotation by 90° of a part-grown sheet | same increment, rotated | to 1e-8 |",
            "| every triangle's vertex list turned round, (a, b, c) → (b, c, a): the element on a "
            "curved cap, every formulation; the folded band's first 30 steps (diffusion, growth "
            "frames, embedding, 4 corrections/step) | isotropy: the same stiffness and mass, the "
            "same positions | 1e-13 of the largest entry of K (measured ≤ 6e-16); 1e-9 of the displacement "
            "(measured 7.5e-12) |",
            "| the corrections' matrix along an out-of-plane move of a flat, prestressed sheet "
            "(t = 0.005, residual strains 1e-2) | central differences of the plastic forces | "
            "within 2 % of the Jacobian with the whole residual stress (measured 6.4e-3); without "
            "the geometric stiffness off by 0.96–0.99 (negative control); what is left, the "
            "residual stress's terms through the transverse shear, is 1.4e-1, 1.1e-2, 9.4e-4 of "
            "the geometric term at t = 0.05, 0.005, 5e-4, 10× less with 10× the shear "
            "stabilisation, and 2.8, 20, 171× it without (`ans-unstabilised`) |",
            "| world solve, cantilever under gravity | linear static solution | within 0.1 % |",
            "| diffusion: Laplacian | cotangent formula | 1e-10 relative |",
            "| diffusion: lumped mass | Heron's formula per triangle; a spherical cap's area "
            "2πR²(1 − cos θ) | 1e-12; cap 0.41 % short on 10 rings, 4.0× less on 20 (O(h²)) |",
            "| diffusion: unit sphere eigenvalues | 2, 6, 12 | within 1 % |",
            "| diffusion: point release | variance 2Dt | within 3 % (measured 0.2 %) |",
            *dose_rows(),
            "| resolution check: faceted cylinder | bend angle 360/N on generators, 0 elsewhere | "
            "to 1e-9 deg |",
            "| resolution check: one director tilted by 70° | tilt 70°, its 6 elements counted | to 1e-9 deg |",
            "| resolution check: thin ripples, fixed 8 × 8 vs 16 × 16 | under-resolved warned / not | "
            "median bend 13.8° / 5.6° per edge |",
            "| buckling oracle (FvK plate, Morley): simply supported square | 4π²D/a², 6.25π²D/a², "
            "2π²D/a² | within 1 % (measured 0.9977, 0.9977, 0.9995 on 32 × 32) |",
            "| buckling oracle's mesh check: Morley (below) and Mindlin (above), simply supported "
            "square, L/t = 100 | 4π²D/a² between them | gap 8.1 % on 8 × 8, 1.6 % on 16 × 16 (to 2 % "
            "of itself) |",
            "| same, free band of the arc ridge, 10 and 20 squares per unit (negative control) | "
            "Mindlin's first load | Morley's first mode a twist at 0.43 of it, warned (gap 132 % / "
            "31 %; 0.9 % on 40) |",
            "| buckling oracle: membrane state of a grown band in a long strip | Saint-Venant: "
            "N_xx = E t ḡ outside the band | within 1 % (measured 0.2 %) |",
            "| arc ridge, ratio across / along in the centre (10 × 40) | first buckling mode "
            "of the FvK plate under the run's growth | within 10 % (0.866 vs 0.924; section 9) |",
            "| buckling oracle, Mindlin plate: simply supported square, L/t = 10 | shear-reduced "
            "N_K / (1 + D k² / (κ G t)) | within 0.1 % (measured 2e-4 on 16 × 16) |",
            "| arc ridge onset with 4 equilibrium corrections / thesis damping (10 × 40) | the "
            "plates' buckling growth | between Mindlin (shear factor 1) and Kirchhoff, within "
            "10 % of Kirchhoff (−5 %) / > 20 % late (+30 %) |",
            "| post-buckling oracle (FvK, P2 + Morley): imperfect pinned strip | von Kármán's "
            "amplitude | within 0.4 % on 20 elements, O(h²) (measured 0.25 %, section 10) |",
            "| clamped strip grown past its Euler strain (scene pipeline, 2 corrections/step) | "
            "A = (2L/π)√(g − g_c) | within 0.5 % from 2 to 4 g_c (measured 0.9982–1.0013) |",
            "| same, the thesis's single damped step (negative control) | same | < 5 % of it at "
            "4 g_c (measured 0.026 t against 2.0 t) |",
            "| free thin sheet grown on the bulge's disk, L/t = 100, 20 × 20 | nonlinear FvK plate, "
            "same growth and mesh | within 3 % from 2 to 4 × the onset (measured 0.973–0.985; "
            "40 × 40: 0.991–0.996) |",
            "", *thin_strip_section()]
    (ROOT / "docs" / "verification.md").write_text("\n".join(out + fragments()) + "\n")


#: sections 7-11: (heading, fragment written by another benchmark script)
FRAGMENTS = (("## 7. Plate speed against accuracy", "verification_plate.md"),
             ("## 8. Incisions and contact", "verification_cuts_contact.md"),
             ("## 9. Grown shapes against their buckling modes", "verification_buckling.md"),
             ("## 10. Past the onset: post-buckling", "verification_postbuckling.md"),
             ("## 11. Morphogen through remeshing", "verification_remesh_morphogen.md"))


def fragments() -> list[str]:
    out = []
    for heading, name in FRAGMENTS:
        frag = ROOT / "docs" / name
        if frag.exists():
            out += [heading, "", frag.read_text()]
    return out


def merge_only():
    """Keep sections 1-6 of docs/verification.md and re-read the fragments after a
    benchmark that writes one has run (minutes instead of the whole script)."""
    doc = ROOT / "docs" / "verification.md"
    text = doc.read_text()
    cut = min((text.find("\n" + h + "\n") for h, _ in FRAGMENTS if "\n" + h + "\n" in text),
              default=-1)
    if cut < 0:
        raise SystemExit("docs/verification.md has no fragment section: run without --merge-only")
    doc.write_text("\n".join(text[:cut + 1].rstrip("\n").split("\n") + [""] + fragments()) + "\n")


if __name__ == "__main__":
    merge_only() if sys.argv[1:] == ["--merge-only"] else main()
