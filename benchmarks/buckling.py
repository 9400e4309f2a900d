"""Grown shapes against an independent oracle: docs/verification_buckling.md.

    python benchmarks/buckling.py [n]     (then python benchmarks/verification.py)

Runs cases/arc_ridge.py (``n`` squares across the strip, default 20: the
case's default) and records the growth it absorbs at every vertex.  The same
growth, on the flat template, is handed to the Foppl-von Karman buckling
oracle of :mod:`skfgrow.buckling` (Kirchhoff plate, Morley element: no code
shared with the solid-shell).  Both shapes are measured by the same function
(:func:`skfgrow.measures.shape_summary` with the case's options), the
oracle's on its mode lifted by a small amplitude.  The table compares the
ratio that issue 3 asks to be >= 3: mean curvature across the band over
that along it, in the centre disk and on the crest.  A second table puts the
onset of the bulge (cases/bulge.py) next to the plate's buckling growth.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import LinearNDInterpolator

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow import mesh as meshes                     # noqa: E402
from skfgrow.buckling import AbsorbedGrowth, growth_buckling, mode_surface   # noqa: E402
from skfgrow.cli import load_case                      # noqa: E402
from skfgrow.measures import directional_curvature, shape_summary   # noqa: E402
from skfgrow.runner import run                         # noqa: E402

DOC = ROOT / "docs" / "verification_buckling.md"
IMG = ROOT / "docs" / "img" / "arc_ridge_buckling.png"
BULGE_N = (40, 80)           # oracle squares per side for the 1 x 1 bulge
#: the plate with transverse shear; shear factor 1 = the solid-shell's constant shear strain
MINDLIN = {"theory": "mindlin", "shear_factor": 1.0}
MINDLIN_N = 40               # P2 Mindlin: 40 -> 20 per unit changes the load by 1.6 %
ORACLE_N = (40, 80)          # oracle squares per unit length (mesh convergence)
ONSET_HEIGHT = 0.01          # [m] = 10 % of the thickness: "buckled"


def crest_ratio(points, triangles, rest, half):
    """Across / along mean curvature on the crest: |x| < 0.25, |y| < half of the template."""
    crest = (np.abs(rest[:, 1]) < half + 1e-9) & (np.abs(rest[:, 0]) < 0.25 + 1e-9)
    across = directional_curvature(points, triangles, [0, 1, 0], crest, rest_points=rest)
    along = directional_curvature(points, triangles, [1, 0, 0], crest, rest_points=rest)
    return across / along


def oracle(template, growth, n, measure_options, crest, *, thickness, E, nu, **theory):
    """Buckling factor, centre and crest ratios of the oracle's first mode on an n-per-unit mesh
    (``theory``: keyword arguments of :func:`skfgrow.buckling.growth_buckling`)."""
    p, t = meshes.rectangle(n, 4 * n, 1.0, 4.0, pattern="alternate")
    g = LinearNDInterpolator(template[:, :2], growth)(p[:, :2])
    t0 = time.perf_counter()
    res = growth_buckling(p, t, g, thickness=thickness, E=E, nu=nu, n_modes=2, **theory)
    wall = time.perf_counter() - t0
    lifted = mode_surface(p, res.modes[0], 1e-4)
    m = shape_summary(lifted, t, rest_points=np.c_[p[:, :2], np.zeros(len(p))], **measure_options)
    return {"n": n, "factor": float(res.factors[0]), "peak_growth": float(res.factors[0] * g.max()),
            "ratio_centre": m["curvature_across_centre"] / m["curvature_along_centre"],
            "ratio_crest": crest_ratio(lifted, t, np.c_[p[:, :2], np.zeros(len(p))], crest),
            "wall": wall, "points": p, "mode": res.modes[0]}


def sections(points, height, ends=(0.5, 0.5)):
    """Normalised sections along the crest line (y = 0) and across the band (x = 0).

    points : (n, 2) template coordinates; height : (n,) out-of-plane height.
    Returns ((x, h), (y, h)): on each line up to ``|coordinate| = ends[axis]``,
    the height above the chord between its two end points, divided by that at
    the centre (1 at the centre, 0 at the ends), so that rigid tilts drop out
    and only the arch / section shape remains.
    """
    tol = 1e-9
    out = []
    for axis in (0, 1):
        on = np.flatnonzero(np.abs(points[:, 1 - axis]) < tol)
        on = on[np.argsort(points[on, axis])]
        c, h = points[on, axis], height[on]
        keep = np.abs(c) <= ends[axis] + tol
        c, h = c[keep], h[keep]
        base = np.interp(c, [c[0], c[-1]], [h[0], h[-1]])     # the chord: tilts drop out
        i0 = np.argmin(np.abs(c))
        out.append((c, (h - base) / (h[i0] - base[i0])))
    return out


def picture(runs, modes):
    """Crest-line and cross-band sections of the runs and of the oracle's mode."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    curves = [(label, r["scene"].origin[:, :2],
               0.5 * (r["scene"].state.rest[0] + r["scene"].state.rest[1])[:, 2], "-")
              for label, r in runs.items()]
    curves += [(label, p[:, :2], w, "--") for label, (p, w) in modes.items()]
    for label, p, h, style in curves:
        for ax, (c, v) in zip(axes, sections(p, h)):
            ax.plot(c, v, style, label=label)
    axes[0].set(xlabel="x along the band (template) [m]", ylabel="height / centre height",
                title="along the crest (y = 0)")
    axes[1].set(xlabel="y across the band (template) [m]", title="across the band (x = 0)")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(IMG, dpi=120)
    plt.close(fig)


def simulate(n, **overrides):
    """Run the arc ridge; its ratios at the end, its onset and the growth it absorbed."""
    module = load_case(str(ROOT / "cases" / "arc_ridge.py"))
    scene = module.build(n=n, **overrides)
    rec = AbsorbedGrowth(scene)
    thickness = float(np.linalg.norm(scene.state.rest[0] - scene.state.rest[1], axis=1).mean())
    t0 = time.perf_counter()
    summary = run(scene, None, progress=False, callback=rec, measures=scene.measure_options)
    wall = time.perf_counter() - t0
    s, rest = scene.state, scene.origin
    mid = 0.5 * (s.rest[0] + s.rest[1])
    m = summary["measures"]
    # the crest: |y| < 0.05 or, on a coarser mesh, one row of triangles either side of y = 0
    crest = max(0.05, float(np.median(meshes.edge_lengths(rest, s.triangles))))
    onset = next((i for i, h in enumerate(rec.heights) if h > ONSET_HEIGHT), None)
    return {"scene": scene, "rec": rec, "wall": wall, "crest": crest, "onset": onset,
            "time": s.time, "thickness": thickness,
            "centre": m["curvature_across_centre"] / m["curvature_along_centre"],
            "crest_ratio": crest_ratio(mid, s.triangles, rest, crest)}


def bulge_section():
    """Onset of the bulge (default mesh) against the plate's buckling growth."""
    from scipy.interpolate import LinearNDInterpolator
    rows = []
    for label, overrides, end in (("thesis's damped step", {}, 5.0),
                                  ("4 equilibrium corrections per step", {"equilibrium_iterations": 4},
                                   3.5)):
        scene = load_case(str(ROOT / "cases" / "bulge.py")).build(**overrides)
        rec = AbsorbedGrowth(scene)
        thickness = float(np.linalg.norm(scene.state.rest[0] - scene.state.rest[1], axis=1).mean())
        run(scene, None, end_time=end, progress=False, callback=rec, measures=False)
        k = next((i for i, h in enumerate(rec.heights) if h > ONSET_HEIGHT), None)
        if k is None:
            rows.append(f"| {label} | no onset by t = {end:g} s | | | | | |")
            continue
        loads, domes = [], []
        for nn, theory in [(nn, {}) for nn in BULGE_N] + [(MINDLIN_N, MINDLIN)]:
            p, t = meshes.rectangle(nn, nn, 1.0, 1.0, pattern="alternate")
            g = LinearNDInterpolator(scene.origin[:, :2], rec.growth[k])(p[:, :2])
            res = growth_buckling(p, t, g, thickness=thickness, E=scene.material.E,
                                  nu=scene.material.nu, n_modes=1, **theory)
            m = shape_summary(mode_surface(p, res.modes[0], 1e-3), t,
                              rest_points=np.c_[p[:, :2], np.zeros(len(p))], kind="sheet")
            loads.append(res.factors[0] * g.max())
            domes.append(m["gaussian_curvature_centre"] > 0)
        peak = rec.growth[k].max()
        rows.append(f"| {label} | t = {rec.times[k]:.2f} s: {peak:.3f} | "
                    f"{loads[0]:.3f} / {loads[1]:.3f} | {peak / loads[1] - 1:+.1%} | "
                    f"{loads[2]:.3f} | {peak / loads[2] - 1:+.1%} | "
                    f"{'dome' if all(domes) else 'not a dome'} |")
    return ["### The bulge's onset", "",
            "cases/bulge.py (20 x 20 squares, disk of growth r < 0.1, L/t = 10, E = 1e8): "
            "the peak growth when the height first exceeds 0.01 against the plate's buckling "
            "growth for the profile the run has absorbed by then.", "",
            "| dynamics | onset: peak growth | Kirchhoff plate's buckling growth "
            f"({BULGE_N[0]} x {BULGE_N[0]} / {BULGE_N[1]} x {BULGE_N[1]}) | run vs Kirchhoff | "
            f"Mindlin plate, shear factor 1 ({MINDLIN_N} x {MINDLIN_N}) | run vs Mindlin | "
            "plates' first modes |", "|---|---|---|---|---|---|---|", *rows, "",
            "The disk of growth has the radius of one thickness, so transverse shear (absent "
            "from the Kirchhoff plate) matters more than for the arc ridge's mode: the "
            "quasi-static sheet buckles well before the Kirchhoff plate and close to the "
            "Mindlin plate. The thesis's damped step "
            "lags behind the quasi-static onset (about 0.6 s here); that it lands near the "
            "Kirchhoff plate's load is the lag and the shear softening cancelling, not "
            "agreement.", ""]


def bracket_section():
    """The oracle's own mesh check: Morley (from below) against Mindlin (from above)."""
    from skfgrow.buckling import growth_membrane_force, onset_bracket
    E, nu, t_ = 1e6, 0.3, 0.01
    exact = 4 * np.pi**2 * E * t_**3 / (12 * (1 - nu**2))
    rows = []
    for n in (4, 8, 16, 32):
        p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
        t0 = time.perf_counter()
        b = onset_bracket(p, t, [[-1.0, 0.0], [0.0, 0.0]], thickness=t_, E=E, nu=nu,
                          supported=meshes.boundary_vertices(t, len(p)))
        rows.append(f"| simply supported square, uniaxial, L/t = 100 | {n} x {n} | "
                    f"{b.lower / exact:.4f} | {b.upper / exact:.4f} | {b.gap:.1%} | first mode | "
                    f"{time.perf_counter() - t0:.1f} |")
    for n in (10, 20, 40):
        p, t = meshes.rectangle(n, 4 * n, 1.0, 4.0, pattern="alternate")
        g = (np.abs(p[:, 1]) < 0.1 + 1e-9).astype(float)
        t0 = time.perf_counter()
        N = growth_membrane_force(p, t, g, thickness=0.01, E=1e5, nu=0.33)
        b = onset_bracket(p, t, N, thickness=0.01, E=1e5, nu=0.33)
        wall = time.perf_counter() - t0
        w = growth_buckling(p, t, g, thickness=0.01, E=1e5, nu=0.33, n_modes=1).modes[0]
        corner = np.argmin(np.linalg.norm(p[:, :2] - [-0.5, 2.0], axis=1))
        kind = "twist of the band (a corner rises)" if abs(w[corner]) > 0.5 else "ridge"
        rows.append(f"| arc ridge's band, 1 x 4, L/t = 100 | {n} x {4 * n} | {b.lower:.5f} | "
                    f"{b.upper:.5f} | {b.gap:.1%} | {kind} | {wall:.1f} |")
    return ["### The oracle's mesh check", "",
            "Morley's element is nonconforming and its plate eigenvalues converge from below "
            "(Rannacher 1979); the Mindlin plate's P2 space is conforming and bounds the same "
            "load from above for a thin plate. `skfgrow.buckling.onset_bracket` computes both; "
            "their gap bounds the mesh error, and `skfgrow.fvk.fvk_growth_path` warns where "
            "Morley is more than 5 % below (tests/test_buckling.py). Square: ratio to "
            "4 pi^2 D / a^2 (Timoshenko & Gere 9.2). Band: load factors of the held band "
            "growth (1 on |y| <= 0.1).", "",
            "| plate | mesh | Morley (lower) | Mindlin (upper) | gap | Morley's first mode | "
            "seconds |", "|---|---|---|---|---|---|---|", *rows, "",
            "On a coarse free band Morley's first mode is a spurious soft twist of the band; "
            "the Mindlin plate never shows it below its ridge. From 40 squares per unit the "
            "two agree, which is why the arc ridge's oracle runs on 40 and 80.", ""]


def main(n=20):
    runs = {"thesis's damped step": simulate(n),
            "4 equilibrium corrections per step (quasi-static)":
                simulate(n, equilibrium_iterations=4)}
    first = runs["thesis's damped step"]
    crest = first["crest"]
    lines = [f"Computed by `python benchmarks/buckling.py {n}` (arc ridge on {n} x "
             f"{4 * n} squares: {first['wall']:.0f} s with the thesis's damped step, "
             f"{runs['4 equilibrium corrections per step (quasi-static)']['wall']:.0f} s with "
             "corrections; the bulge on its default mesh).", "",
             "### The arc ridge's shape", "",
             "The arc ridge (cases/arc_ridge.py) against the linear buckling mode of a "
             "Foppl-von Karman plate under the same growth (skfgrow/buckling.py: Kirchhoff "
             "plate, scikit-fem's Morley element, or a Mindlin plate with transverse shear; "
             "the membrane state of the grown flat sheet; it shares no code with the "
             "solid-shell and is checked against the classical 4 pi^2 D / a^2 and "
             "2 pi^2 D / a^2 of a simply supported square and their shear-reduced values in "
             "tests/test_buckling.py). The oracle gets the growth the run has absorbed at every "
             f"vertex, at the onset (the height first exceeds {ONSET_HEIGHT} = 10 % of the "
             "thickness) and at the end; both shapes are measured by `shape_summary` with the "
             "case's options (the mode lifted by 1e-4). Ratio = mean curvature across the band / "
             "along it; issue 3 asks for >= 3 in the centre. Centre disk: r < 0.25; crest: "
             f"|x| < 0.25, |y| < {crest:g}. Buckling growth: the peak growth of the band at the "
             "onset (run) or the plate's load factor times the peak (oracle).", "",
             "| shape | growth profile | mesh | ratio, centre disk | ratio, crest | "
             "buckling growth (peak) |",
             "|---|---|---|---|---|---|"]
    for label, r in runs.items():
        rec, k = r["rec"], r["onset"]
        onset = (f"onset at t = {rec.times[k]:.2f} s: {rec.growth[k].max():.3f}"
                 if k is not None else "no onset")
        lines.append(f"| solid-shell, {label}, t = {r['time']:g} s | its own | {n} x {4 * n} | "
                     f"{r['centre']:.3f} | {r['crest_ratio']:.3f} | {onset} |")
    mat = first["scene"].material
    args = dict(thickness=first["thickness"], E=mat.E, nu=mat.nu)
    opts = first["scene"].measure_options
    modes = {}
    for label, r in runs.items():
        rec, k = r["rec"], r["onset"]
        profiles = ([("at its onset", rec.growth[k])] if k is not None else []) + \
            [("at its end", rec.growth[-1])]
        for when, g in profiles:
            for nn in ORACLE_N:
                o = oracle(r["scene"].origin, g, nn, opts, crest, **args)
                if label == "thesis's damped step" and when == "at its end" and nn == ORACLE_N[-1]:
                    modes[f"oracle: first mode ({nn} x {4 * nn})"] = (o["points"], o["mode"])
                lines.append(f"| Kirchhoff plate, first mode | {label.split(' (')[0]}, {when} | "
                             f"{nn} x {4 * nn} | {o['ratio_centre']:.3f} | {o['ratio_crest']:.3f} | "
                             f"{o['peak_growth']:.3f} |")
            if when == "at its onset":
                o = oracle(r["scene"].origin, g, MINDLIN_N, opts, crest, **args, **MINDLIN)
                lines.append(f"| Mindlin plate (shear factor 1), first mode | "
                             f"{label.split(' (')[0]}, {when} | {MINDLIN_N} x {4 * MINDLIN_N} | "
                             f"{o['ratio_centre']:.3f} | {o['ratio_crest']:.3f} | "
                             f"{o['peak_growth']:.3f} |")
    lines += ["",
              "The oracle's mode is the shape at the onset of buckling, the runs' are after a "
              f"finite post-buckling growth (the band's peak growth reaches "
              f"{first['rec'].growth[-1].max():.3f} at the end); the ratio of the "
              "runs stays near the mode's, so the ridge is the first buckling mode of this "
              "layout: it arches along the band about as strongly as it curves across it. The "
              "mode does not depend on E or the thickness (both stiffnesses scale together), "
              "only on the layout (band profile, sheet, nu), so at the onset no material changes "
              "it (after the onset a thinner sheet, t = 0.05, measured 0.55: lower, not higher; "
              "cases/arc_ridge.py). "
              "Onset: with equilibrium corrections the sheet buckles between the Kirchhoff "
              "plate's load (no transverse shear) and the Mindlin plate's (shear factor 1, as "
              "the solid-shell's constant transverse shear strain); the thesis's single damped "
              "step lags behind the growth and rises well after both. The oracle is linear "
              "about the flat state while the band buckles at a growth of about 25 %, so its "
              "load is approximate.", ""]
    picture({f"solid-shell, {k.split(' (')[0]}, t = {r['time']:g} s": r for k, r in runs.items()},
             modes)
    lines += [f"![sections](img/{IMG.name})", "",
              "Sections of the runs' mid-surfaces at the end and of the oracle's mode: along "
              "the crest line to the band's free ends (x = +-0.5) and across the band to "
              "y = +-0.5, each as the height above the chord between its two end points, scaled to 1 "
              "at the centre (so rigid tilts drop out). After the post-buckling growth the runs' "
              "section across the band is narrower than the mode's and their arch along it a "
              "little fuller; both sharpen together.", ""]
    lines += bulge_section()
    lines += bracket_section()
    DOC.write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
