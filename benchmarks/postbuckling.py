"""Past the onset: grown shapes against post-buckling oracles (docs/verification_postbuckling.md).

    python benchmarks/postbuckling.py          (about 10 minutes; then python benchmarks/verification.py)
    python benchmarks/postbuckling.py --quick  (coarse meshes, writes /tmp: checks the script)

The buckling oracle (benchmarks/buckling.py) checks the onset and the first
mode; this checks the amplitude and the shape after a finite post-buckling
growth:

1. The nonlinear Foppl-von Karman oracle (:mod:`skfgrow.fvk`) against von
   Karman's exact imperfect strip (pinned, immovable ends, nu = 0).
2. The solid-shell scene pipeline against the exact post-buckling amplitude
   of a clamped strip (:func:`skfgrow.verification.clamped_strip_buckling`),
   with and without quasi-static corrections.
3. The solid-shell against the FvK oracle in two dimensions: a free thin
   sheet (L/t = 100, nu = 0.33) growing on the bulge's disk, with the same
   growth field on the same mesh (no diffusion: the source nodes absorb, so
   the profile keeps its shape and the load factor is the growth).
4. The arc ridge's ratio (curvature across the band over along it, issue 3's
   target >= 3) along the FvK path of the case's own growth profile: does it
   rise past the onset?
5. The same ratio from both models on one mesh: the arc ridge's band (1 x 4,
   growth held on |y| < 0.1, L/t = 100, 40 x 160 squares) grown by the
   solid-shell and followed by the FvK plate (about 10 minutes each); where
   the plate's ridge turns unstable, which way, and the branch it leaves for.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import LinearNDInterpolator

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from buckling import crest_ratio                                   # noqa: E402
from machine import describe                                       # noqa: E402
from skfgrow import mesh as meshes                                 # noqa: E402
from skfgrow.buckling import AbsorbedGrowth, growth_buckling      # noqa: E402
from skfgrow.cli import load_case                                  # noqa: E402
from skfgrow.fvk import fvk_growth_path                            # noqa: E402
from skfgrow.measures import shape_summary                         # noqa: E402
from skfgrow.runner import run                                     # noqa: E402
from skfgrow.verification import (clamped_strip_buckling, free_sheet_buckling,   # noqa: E402
                                  fvk_path_through_onset)

DOC = ROOT / "docs" / "verification_postbuckling.md"
IMG = ROOT / "docs" / "img" / "postbuckling.png"
THIN = 0.01                 # L/t = 100: strains stay below 2 %, von Karman holds
E, NU = 1e5, 0.33
STRIP_OPTIONS = {"kind": "strip", "strip_axis": 0}   # the arc ridge case's measures


# ------------------------------------------------------------------ 1. oracle vs exact
def fvk_strip(nx):
    """The FvK oracle on von Karman's imperfect pinned strip: worst relative error of the height."""
    L, width, t = 1.0, 0.2, 0.01
    k = np.pi / L
    g_c = t**2 * k**2 / 12.0
    a0 = 0.05 * t

    def exact(s):
        r = np.roots([k**2 / 4, 0.0, g_c - s - k**2 * a0**2 / 4, -g_c * a0])
        r = r[np.abs(r.imag) < 1e-12].real
        return r[r > 0].max()

    p, tri = meshes.rectangle(nx, max(2, nx // 5), L, width, pattern="alternate")
    ends = np.abs(np.abs(p[:, 0]) - L / 2) < 1e-9
    held = np.zeros((len(p), 2), bool)
    held[ends, 0] = True
    held[np.argmin(np.linalg.norm(p[:, :2], axis=1)), 1] = True
    loads = g_c * np.array([0.5, 1.0, 1.5, 2.0, 3.0, 4.0])
    t0 = time.perf_counter()
    path = fvk_growth_path(p, tri, np.ones(len(p)), loads, thickness=t, E=E, nu=0.0,
                           imperfection=a0, supported=ends, held=held)
    wall = time.perf_counter() - t0
    err = np.abs(path.heights / np.array([exact(s) for s in loads]) - 1.0)
    return {"nx": nx, "onset": path.onset / g_c, "err": err.max(), "err_4": err[-1], "wall": wall}


# ------------------------------------------------------------------ 3. shell vs FvK in 2-D
def shell_against_fvk(n):
    """Heights of the solid-shell and of the FvK path on the bulge's disk."""
    d = free_sheet_buckling("disk", n, thickness=THIN, E=E, nu=NU)
    rows = [{"load": s, "shell": np.ptp(shell[:, 2]) / THIN, "fvk": h / THIN, "unstable": int(u)}
            for s, shell, h, u in zip(d.loads, d.shell, d.fvk.heights, d.fvk.unstable_directions)]
    return {"n": n, "elements": len(d.triangles), "g_c": d.onset, "rows": rows,
            "wall_shell": d.wall_shell, "wall_fvk": d.wall_fvk}


# ------------------------------------------------------------------ 4. the arc ridge's own profile
def arc_ridge_path(n=40):
    """The FvK path of the arc ridge's absorbed growth profile (thin sheet): ratios vs overshoot."""
    module = load_case(str(ROOT / "cases" / "arc_ridge.py"))
    scene = module.build()
    rec = AbsorbedGrowth(scene)
    summary = run(scene, None, progress=False, callback=rec, measures=scene.measure_options)
    m = summary["measures"]
    run_ratio = m["curvature_across_centre"] / m["curvature_along_centre"]
    p, t = meshes.rectangle(n, 4 * n, 1.0, 4.0, pattern="alternate")
    g = LinearNDInterpolator(scene.origin[:, :2], rec.growth[-1])(p[:, :2])
    g = g / g.max()
    s_c = growth_buckling(p, t, g, thickness=THIN, E=E, nu=NU, n_modes=1).factors[0]
    over = np.r_[0.5, np.linspace(0.8, 1.6, 17), np.geomspace(1.7, 6.0, 10)]
    t0 = time.perf_counter()
    path = fvk_growth_path(p, t, g, s_c * over, thickness=THIN, E=E, nu=NU, imperfection=0.05 * THIN)
    wall = time.perf_counter() - t0
    rest = np.c_[p[:, :2], np.zeros(len(p))]
    rows = []
    for o, surf, unstable in zip(over, path.surfaces, path.unstable_directions):
        mm = shape_summary(surf, t, rest_points=rest, **STRIP_OPTIONS)
        rows.append({"over": o, "centre": mm["curvature_across_centre"] / mm["curvature_along_centre"],
                     "crest": crest_ratio(surf, t, rest, 0.05), "height": np.ptp(surf[:, 2]) / THIN,
                     "unstable": int(unstable)})
    return {"rows": rows, "wall": wall, "run_ratio": run_ratio, "s_c": s_c,
            "peak_growth_end": float(rec.growth[-1].max())}


def band_shell_against_fvk(n=40):
    """Ratios, crest ratios and heights of the solid-shell and the FvK plate on the band.

    Where the plate's symmetric ridge turns unstable, the plate is followed once more
    from an imperfection that adds the unstable direction to the first mode (as large
    as it): the branch it leaves for, and whether the ridge's ratios change there.
    """
    d = free_sheet_buckling("band", n, thickness=THIN, E=E, nu=NU, unstable_modes=True)
    p, t = d.points, d.triangles
    rest = np.c_[p[:, :2], np.zeros(len(p))]
    unstable = np.flatnonzero(d.fvk.unstable_directions > 0)
    switched = None
    if len(unstable):
        first = d.fvk.surfaces[0][:, 2]                    # w0 and its small response
        shape = first / np.abs(first).max() + d.fvk.unstable_modes[unstable[0]]
        f = LinearNDInterpolator(p[:, :2], shape, fill_value=0.0)
        path, wall = fvk_path_through_onset(p, t, d.growth, d.loads * d.onset, d.onset,
                                            thickness=THIN, E=E, nu=NU, imperfection=0.01 * THIN,
                                            imperfection_shape=lambda x: f(x[0], x[1]))
        switched = {"surfaces": path.surfaces, "unstable": path.unstable_directions, "wall": wall}
    rows = []
    for i, (s, shell, surf, u) in enumerate(zip(d.loads, d.shell, d.fvk.surfaces,
                                                d.fvk.unstable_directions)):
        r = {"load": s, "unstable": int(u)}
        shapes = [("shell", shell), ("fvk", surf)]
        if switched is not None:
            shapes.append(("switched", switched["surfaces"][i]))
            r["switched_unstable"] = int(switched["unstable"][i])
        for name, x in shapes:
            m = shape_summary(x, t, rest_points=rest, **STRIP_OPTIONS)
            r[name] = m["curvature_across_centre"] / m["curvature_along_centre"]
            r[name + "_crest"] = crest_ratio(x, t, rest, 0.05)
            r[name + "_height"] = np.ptp(x[:, 2]) / THIN
        r["mode_rigid"], r["mode_rigid_twist"] = (rigid_share(p, d.fvk.unstable_modes[i]) if u > 0
                                                  else (float("nan"), float("nan")))
        rows.append(r)
    return {"n": n, "elements": len(t), "g_c": d.onset, "rows": rows,
            "onset_upper": d.fvk.onset_upper, "wall_shell": d.wall_shell, "wall_fvk": d.wall_fvk,
            "wall_switched": switched["wall"] if switched else float("nan")}


def rigid_share(p, w):
    """Shares of w's variance over the vertices fitted by a rigid motion a + b x + c y,
    and by that plus a twist x y (least squares)."""
    x, y = p[:, 0], p[:, 1]
    spread = float(((w - w.mean()) ** 2).sum())
    shares = []
    for cols in ((np.ones_like(x), x, y), (np.ones_like(x), x, y, x * y)):
        A = np.column_stack(cols)
        r = w - A @ np.linalg.lstsq(A, w, rcond=None)[0]
        shares.append(1.0 - float(r @ r) / spread)
    return tuple(shares)


def span(values):
    """'a' or 'a–b' as percentages."""
    lo, hi = f"{min(values):.0%}", f"{max(values):.0%}"
    return lo if lo == hi else f"{lo}–{hi}"


def band_section(band):
    """Markdown lines of section 5."""
    past = [r for r in band["rows"] if r["load"] >= 1.5]
    o = ["### The arc ridge's band: solid-shell against the FvK plate", "",
          f"Both models on one mesh ({band['n']} × {4 * band['n']} squares, {band['elements']} "
          f"triangles): the band |y| < 0.1 of the 1 × 4 strip holds its growth (no diffusion, "
          f"so the profile keeps its shape), L/t = 100, ν = {NU}; onset growth {band['g_c']:.4g} "
          f"(Morley; Mindlin: {band['onset_upper']:.4g}); 2 corrections per step for the "
          "solid-shell, imperfection 0.01 t in the first mode for the oracle.  Wall: solid-shell "
          f"{band['wall_shell']:.0f} s, oracle {band['wall_fvk']:.0f} s.  Column \"stable\": yes where the "
          "oracle's tangent has no negative eigenvalue; \"rigid\": the share of the unstable "
          "direction's deflection (its variance over the vertices) that a rigid motion "
          "a + b x + c y fits (least squares), and in brackets with a twist x y added; "
          "\"FvK, switched\": the oracle "
          "followed again from the first mode plus, as large, the unstable direction at its first "
          "unstable growth " + (f"({band['wall_switched']:.0f} s)." if np.isfinite(band["wall_switched"])
                                else "(not run: the oracle's path stays stable)."), "",
          "| growth / onset | ratio, centre: shell | FvK | FvK, switched | crest: shell | FvK | "
          "FvK, switched | height / t: shell | FvK | FvK, switched | stable: FvK | switched | "
          "rigid |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    def stable(n):
        return {None: "–", -1: "not known", 0: "yes"}.get(n, "no")

    for r in past:
        sw = ((f"{r['switched']:.3f}", f"{r['switched_crest']:.3f}", f"{r['switched_height']:.2f}")
              if "switched" in r else ("–", "–", "–"))
        rigid = ("–" if np.isnan(r["mode_rigid"])
                 else f"{r['mode_rigid']:.0%} ({r['mode_rigid_twist']:.0%})")
        o.append(f"| {r['load']:.2f} | {r['shell']:.3f} | {r['fvk']:.3f} | {sw[0]} | "
                 f"{r['shell_crest']:.3f} | {r['fvk_crest']:.3f} | {sw[1]} | "
                 f"{r['shell_height']:.2f} | {r['fvk_height']:.2f} | {sw[2]} | "
                 f"{stable(r['unstable'])} | {stable(r.get('switched_unstable'))} | {rigid} |")
    worst = max(abs(r["shell"] / r["fvk"] - 1) for r in past)
    h = [r["shell_height"] / r["fvk_height"] for r in past if r["load"] >= 2.0]
    o += ["", f"From 1.5 times the onset on, the centre ratio goes from {past[0]['shell']:.3f} to "
          f"{past[-1]['shell']:.3f} for the solid-shell and from {past[0]['fvk']:.3f} to "
          f"{past[-1]['fvk']:.3f} for the oracle (at most {worst:.1%} apart), the crest's stays "
          f"below {max(max(r['shell_crest'], r['fvk_crest']) for r in past):.2f}, and from twice "
          f"the onset the heights agree to {min(h):.3f}–{max(h):.3f} (shell / FvK).  The held "
          "profile is sharper than the case's diffused one, so the values differ a little from "
          "the previous table.  Closer to the onset the solid-shell, with its 1e-4 t "
          "imperfection, has not yet buckled (as for the disk)."]
    modes = [r for r in past if r["unstable"] > 0]
    sw = [r for r in past if "switched" in r]
    if modes and sw:
        o += ["", f"Where the oracle's symmetric ridge turns unstable (from {modes[0]['load']:.2f} "
              "times the onset), its unstable direction is "
              f"{span([r['mode_rigid'] for r in modes])} "
              f"a rigid rotation of the sheet (with a twist, {span([r['mode_rigid_twist'] for r in modes])}), "
              "the twist being what the three "
              "vertices pinned against rigid motion leave of it.  Von Kármán's strain is invariant "
              "under a rotation only to first order in the slopes (a rotation by θ about its "
              "long axis adds θ w_x + θ²/2 to ε_xx), so on a buckled free sheet a rotation is no "
              "longer a null direction of its energy and can come out slightly negative: most likely an "
              "artefact of the oracle's kinematics, not a secondary buckling of the ridge.  "
              "Followed from an imperfection that contains that direction, the oracle stays stable "
              f"({'at every growth' if all(r['switched_unstable'] == 0 for r in sw) else 'not everywhere'}), "
              "the sheet rotates (its height, over the whole sheet, grows to "
              f"{max(r['switched_height'] for r in sw):.1f} t), and the ridge keeps its ratios: centre "
              f"{min(r['switched'] for r in sw):.3f}–{max(r['switched'] for r in sw):.3f}, crest "
              f"{min(r['switched_crest'] for r in sw):.3f}–{max(r['switched_crest'] for r in sw):.3f}.  "
              "The solid-shell, with its 1e-4 t random imperfection, stays on the symmetric branch "
              "within the run (its heights follow the symmetric oracle's); either way issue 3's "
              "ratio of 3 is far off."]
    o += [""]
    return o


def picture(strip, strip_lag, disk, arc, band):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    g = np.linspace(1.0, 4.2, 200)
    ax[0].plot(g, 2 / np.pi * np.sqrt((g - 1) * np.pi**2 * THIN**2 / 3) / THIN, "k-", label="exact (von Kármán)")
    ax[0].plot(strip.growth, strip.amplitude, "o", label="solid-shell, 2 corrections/step")
    ax[0].plot(strip_lag.growth, strip_lag.amplitude, "x", label="solid-shell, thesis's damped step")
    ax[0].set(xlabel="growth / Euler strain", ylabel="amplitude / thickness", title="clamped strip")
    ax[0].legend(fontsize=8)
    for d in disk:
        r = [row for row in d["rows"] if row["load"] > 0.9]
        ax[1].plot([x["load"] for x in r], [x["fvk"] for x in r], "-", label=f"FvK oracle, {d['n']}×{d['n']}")
        ax[1].plot([x["load"] for x in r], [x["shell"] for x in r], "o", label=f"solid-shell, {d['n']}×{d['n']}")
    ax[1].set(xlabel="growth / onset growth", ylabel="height / thickness", title="bulge disk, L/t = 100")
    ax[1].legend(fontsize=8)
    ax[2].plot([x["over"] for x in arc["rows"]], [x["centre"] for x in arc["rows"]], "-", label="centre disk")
    ax[2].plot([x["over"] for x in arc["rows"]], [x["crest"] for x in arc["rows"]], "--", label="crest")
    past = [r for r in band["rows"] if r["load"] >= 1.5]
    ax[2].plot([r["load"] for r in past], [r["fvk"] for r in past], "kx",
               label="band, held growth: FvK, centre")
    ax[2].plot([r["load"] for r in past], [r["shell"] for r in past], "ko", mfc="none",
               label="band, held growth: solid-shell, centre")
    ax[2].axhline(3.0, color="r", lw=0.8, label="issue 3's target")
    ax[2].set(xlabel="growth / onset growth", ylabel="curvature across / along",
              title="arc ridge profile, FvK path", ylim=(0, 3.5))
    ax[2].legend(fontsize=8)
    fig.tight_layout()
    IMG.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(IMG, dpi=110)
    plt.close(fig)


def main(quick=False):
    """``quick``: coarse meshes, output to /tmp (a smoke test of the script, not the docs)."""
    t_start = time.perf_counter()
    fine = 20 if quick else 40
    fvk = [fvk_strip(nx) for nx in ((10, 20) if quick else (10, 20, 40))]
    print(fvk, flush=True)
    strips = {(nx, c): clamped_strip_buckling(nx, corrections=c, every=40)
              for nx, c in ((20, 2), (fine, 2), (fine, 8), (fine, 0))}
    chart_strip = clamped_strip_buckling(fine, corrections=2, every=10)
    chart_lag = clamped_strip_buckling(fine, corrections=0, every=10)
    print({k: (v.amplitude / np.maximum(v.exact, 1e-300))[-1] for k, v in strips.items()}, flush=True)
    disk = [shell_against_fvk(n) for n in ((10, 20) if quick else (20, 40))]
    print(disk, flush=True)
    arc = arc_ridge_path(20 if quick else 40)
    print(arc, flush=True)
    band = band_shell_against_fvk(20 if quick else 40)
    print(band, flush=True)
    global DOC, IMG
    if quick:
        DOC, IMG = Path("/tmp/verification_postbuckling.md"), Path("/tmp/postbuckling.png")
    picture(chart_strip, chart_lag, disk, arc, band)

    o = ["Produced by `python benchmarks/postbuckling.py` "
         f"({(time.perf_counter() - t_start) / 60:.0f} minutes on {describe()}).  Chart: "
         "[img/postbuckling.png](img/postbuckling.png).", "",
         "![post-buckling](img/postbuckling.png)", "",
         "### Oracle: `skfgrow.fvk` against von Kármán's strip", "",
         "Nonlinear Föppl–von Kármán plate (P2 membrane, Morley deflection, Newton with the exact "
         "tangent) on a 1 × 0.2 strip, pinned at immovable ends, ν = 0, L/t = 100, imperfection "
         "0.05 t in the first mode; exact: g_c (A − a) = (s − k²(A² − a²)/4) A "
         "(tests/test_fvk.py).", "",
         "| elements along | onset / g_c (Morley) | worst height error, 0.5–4 g_c | at 4 g_c | wall (s) |",
         "|---|---|---|---|---|"]
    for r in fvk:
        o.append(f"| {r['nx']} | {r['onset']:.5f} | {r['err']:.2e} | {r['err_4']:.2e} | {r['wall']:.1f} |")
    o += ["", "### Solid-shell: clamped strip grown past its Euler strain", "",
          "The whole scene pipeline (morphogen, absorption, plastic embedding, pinned end rows = "
          "clamped and immovable), 1 × 0.05 strip, L/t = 100, ν = 0, growth to 4 g_c in 400 steps "
          "of 0.01 s, random imperfection 1e-4 t.  Exact: A = (2L/π) √(g − g_c), "
          "g_c = π² t² / (3 L²) (tests/test_postbuckling.py).", "",
          "| elements along | corrections per step | A / A_exact at 2.0 g_c | 3.2 g_c | 4.0 g_c | wall (s) |",
          "|---|---|---|---|---|---|"]
    for (nx, c), r in strips.items():
        ratio = r.amplitude / np.maximum(r.exact, 1e-300)
        at = [ratio[np.argmin(np.abs(r.growth - g))] for g in (2.0, 3.2, 4.0)]
        label = f"{c}" + (" (the thesis's damped step)" if c == 0 else "")
        o.append(f"| {nx} | {label} | " + " | ".join(f"{x:.4f}" for x in at) + f" | {r.wall:.1f} |")
    main_run, lag = strips[(fine, 2)], strips[(fine, 0)]
    k12 = int(np.argmin(np.abs(main_run.growth - 1.2)))
    o += ["", "Near the onset the solid-shell is late: its imperfection is 1e-4 t, so the onset is "
          f"sharp (at {main_run.growth[k12]:.1f} g_c: {main_run.amplitude[k12]:.3f} t against the perfect "
          f"strip's {main_run.exact[k12]:.2f} t).  Without corrections the strip lags its growth by "
          f"hundreds of steps: {lag.amplitude[-1] / lag.exact[-1]:.1%} of the exact amplitude at "
          f"{lag.growth[-1]:.1f} g_c.", "",
          "### Solid-shell against the FvK oracle on free thin sheets", "",
          f"Free sheet, L/t = 100, ν = {NU}, E = {E:g}, growth held on the bulge's disk (r < 0.2, "
          "1 × 1) without diffusion, so the profile "
          "keeps its shape; the same nodal growth field (linear in each triangle) on the same "
          "mesh for both; 2 corrections per step for the solid-shell, imperfection 0.01 t in the "
          "first mode for the oracle.  Stability of the oracle's equilibria (negative eigenvalues "
          "of its tangent): " + ("none anywhere." if all(r["unstable"] == 0 for d in disk
                                                           for r in d["rows"]) else "see the tables.")
          + "  Height = peak-to-peak out-of-plane deflection / t.", ""]
    for d in disk:
        o += [f"**{d['n']} × {d['n']} ({d['elements']} triangles)**: onset growth {d['g_c']:.4g}; "
              f"wall: solid-shell {d['wall_shell']:.0f} s, oracle {d['wall_fvk']:.0f} s.", "",
              "| growth / onset | height shell | height FvK | shell / FvK |", "|---|---|---|---|"]
        for r in d["rows"]:
            if r["load"] >= 1.5:
                o.append(f"| {r['load']:.2f} | {r['shell']:.3f} | {r['fvk']:.3f} | "
                         f"{r['shell'] / r['fvk']:.4f} |")
        o.append("")
    rows = arc["rows"]
    o += ["### The arc ridge past its onset", "",
          "The growth profile the arc ridge case absorbs by its end (its default run: peak "
          f"growth {arc['peak_growth_end']:.3f}, centre ratio {arc['run_ratio']:.3f}), scaled, on a "
          "thin sheet (L/t = 100, where von Kármán holds), 40 × 160 squares, followed by the oracle "
          f"from half its onset to 6 times it ({arc['wall']:.0f} s).", "",
          "| growth / onset | height / t | ratio, centre disk | crest | stable |", "|---|---|---|---|---|"]
    for r in rows:
        o.append(f"| {r['over']:.2f} | {r['height']:.2f} | {r['centre']:.3f} | {r['crest']:.3f} | "
                 f"{'yes' if r['unstable'] == 0 else 'no'} |")
    cmax = max(r["centre"] for r in rows)
    kmax = max(r["crest"] for r in rows)
    o += ["", f"Along the whole path the centre ratio is at most {cmax:.3f} (its value at the "
          f"onset is the first mode's) and the crest's at most {kmax:.3f}: past the onset the ridge does "
          "not sharpen towards issue 3's target of 3; the centre ratio falls as the band arches along "
          "its length.", ""]
    o += band_section(band)
    DOC.write_text("\n".join(o) + "\n")
    print("wrote", DOC)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:])
