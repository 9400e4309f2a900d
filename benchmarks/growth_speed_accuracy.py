"""Shape error against wall time for the growth loop (bulge case).

    python benchmarks/growth_speed_accuracy.py

Runs the bulge (thesis 4.1, its default settings but for ``n`` and ``dt``) at
several time steps and mesh sizes, with the thesis's lumped mass and with
the mixed Voronoi one (``SceneConfig.diffusion_mass``), compares its final
height ratio and centre Gaussian curvature with a reference run on a finer
mesh and step than any of them, and writes docs/img/growth_speed_accuracy.png
and the table docs/growth_speed_accuracy.md (merged into docs/benchmarks.md).
Wall times are medians of ``REPEATS`` runs, every configuration once per
round (:func:`sweep`; the shapes are deterministic: every repeat gives the same
numbers); the reference runs once.  About 45
minutes on 2 cores.
"""
from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow.demos import basic_shape     # noqa: E402
from skfgrow.diffusion import lumped_mass  # noqa: E402
from skfgrow.measures import shape_summary  # noqa: E402

MESHES = (10, 14, 20, 28, 40, 56)
STEPS = (0.02, 0.01)
MASSES = ("barycentric", "mixed")
#: (squares per side, dt [s]): finer than every run of the sweep, in mesh and step
#: (112, not 80: the bulge's diffusion alone releases 0.0211 on 80 squares, 0.0223 on
#: 112 and 0.0222 on 160, so an 80-square reference is 5 % short in dose)
REFERENCE = (112, 0.005)
REPEATS = 3


def run_bulge(n, dt, mass="barycentric", refinement=0, **overrides):
    """One run of the bulge on ``n`` squares per side, its diffusion on the mesh
    refined ``refinement`` times (``SceneConfig.diffusion_refinement``);
    ``overrides`` go to :func:`skfgrow.demos.basic_shape` (e.g. ``source_rate``).
    Returns its shape measures, its wall time [s] (the steps only, not the set-up)
    and its DIFF stage time [s]."""
    scene = basic_shape("centre", n=n, dt=dt, diffusion_mass=mass, diffusion_refinement=refinement,
                        **overrides)
    steps = int(round(scene.config.end_time / dt))
    t0 = time.perf_counter()
    for _ in range(steps):
        scene.step()
    wall = time.perf_counter() - t0
    s = scene.state
    m = shape_summary(s.world_mid, s.triangles, scene.origin, kind="sheet")
    # the area the held source nodes stand for (the thesis holds the vertices
    # inside r < 0.1: a disk of pi / 100 = 0.0314 that a coarse grid samples)
    held = scene.state.sources[0]
    areas = lumped_mass(scene.origin, s.triangles)
    area = float(lumped_mass(scene.origin, s.triangles, mass)[held].sum())
    # the growth dose: morphogen turned into growth over the run, integrated
    # over the sheet as the elements integrate it (template areas)
    dose = float(areas @ s.absorbed[:, 0])
    return {"n": n, "dt": dt, "mass": mass, "refinement": refinement, "elements": s.n_elements,
            "wall": wall, "diff": scene.timings["DIFF"], "height": m["height_ratio"],
            "K": m["gaussian_curvature_centre"], "held": area, "dose": dose}


def sweep(configs, repeats=REPEATS):
    """Run every configuration (a dict of :func:`run_bulge`'s arguments)
    ``repeats`` times, one round over all of them after another, forwards in even
    rounds and backwards in odd ones, so that a shared machine's drift falls on
    every configuration alike (run back to back, the same run differed by 17-30 %
    between the first and the second half of a sweep).  Returns one row per
    configuration: round one's shape measures, the medians of the wall and DIFF
    times (``walls``, ``diffs``: every round's), and ``height_spread``, the largest
    difference of a repeat's height ratio from round one's (the runs are
    deterministic on one machine: expected 0)."""
    runs = [[] for _ in configs]
    for k in range(repeats):
        order = range(len(configs)) if k % 2 == 0 else reversed(range(len(configs)))
        for i in order:
            runs[i].append(run_bulge(**configs[i]))
            r = runs[i][-1]
            print(f"round {k + 1}/{repeats}: n {r['n']} dt {r['dt']} {r['mass']} refinement "
                  f"{r['refinement']}: {r['wall']:.1f} s, height {r['height']:.4f}", flush=True)
    rows = []
    for done in runs:
        row = dict(done[0])
        row["walls"] = [r["wall"] for r in done]
        row["diffs"] = [r["diff"] for r in done]
        row["wall"] = statistics.median(row["walls"])
        row["diff"] = statistics.median(row["diffs"])
        row["height_spread"] = max(abs(r["height"] - done[0]["height"]) for r in done)
        rows.append(row)
    return rows


def bulge(n, dt, mass="barycentric", repeats=REPEATS, refinement=0, **overrides):
    """:func:`sweep` of one configuration: its row."""
    return sweep([dict(n=n, dt=dt, mass=mass, refinement=refinement, **overrides)], repeats)[0]


def same_height(rows):
    """'every repeat gave the same height', or how far one repeat's was from its first."""
    spread = max(r["height_spread"] for r in rows)
    return ("every repeat gave the same height" if spread == 0 else
            f"the repeats' heights differed by up to {spread:.2g}")


def save_chart(fig, ax, title, name, repeats):
    """Axes, title, legend and grid of a height-error-vs-wall-time chart (walls the
    median of ``repeats`` runs), saved as docs/img/``name``."""
    ax.set_xlabel(f"wall time of the run [s] (median of {repeats})")
    ax.set_ylabel("|height / height_ref - 1|")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    img = ROOT / "docs" / "img" / name
    img.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(img, dpi=120)


def main():
    ref = bulge(*REFERENCE, repeats=1)
    print(ref, flush=True)
    configs = [dict(n=n, dt=dt, mass=mass) for mass in MASSES for n in MESHES
               for dt in (STEPS if mass == "barycentric" else STEPS[1:])]
    rows = sweep(configs)
    for r in rows:
        r["err"] = abs(r["height"] / ref["height"] - 1)
        r["errK"] = abs(r["K"] / ref["K"] - 1)
        print(r, flush=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.0, 4.8))
    for mass in MASSES:
        for dt in STEPS:
            sel = [r for r in rows if r["dt"] == dt and r["mass"] == mass]
            if not sel:
                continue
            ax.loglog([r["wall"] for r in sel], [max(r["err"], 1e-5) for r in sel],
                      "o-" if mass == "barycentric" else "s--",
                      label=f"dt = {dt} s, {mass} mass")
            for r in sel:
                ax.annotate(f"{r['n']}", (r["wall"], max(r["err"], 1e-5)), fontsize=7)
    save_chart(fig, ax, f"bulge: error vs cost (labels: squares per side; "
               f"reference n = {REFERENCE[0]}, dt = {REFERENCE[1]} s)", "growth_speed_accuracy.png",
               REPEATS)
    lines = ["| squares/side | elements | dt [s] | mass | held area | growth dose | wall [s] | "
             "height ratio | centre ∫K | height error | ∫K error |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['n']} | {r['elements']} | {r['dt']} | {r['mass']} | {r['held']:.4f} | "
                     f"{r['dose']:.5f} | {r['wall']:.1f} | {r['height']:.4f} | {r['K']:.4f} | "
                     f"{r['err']:.3g} | {r['errK']:.3g} |")
    lines.append(f"| {ref['n']} (reference) | {ref['elements']} | {ref['dt']} | {ref['mass']} | "
                 f"{ref['held']:.4f} | {ref['dose']:.5f} | {ref['wall']:.1f} | {ref['height']:.4f} | "
                 f"{ref['K']:.4f} | 0 | 0 |")
    best = {}
    for r in rows:
        if r["dt"] == 0.01:
            best.setdefault(r["mass"], {})[r["n"]] = r
    bar, mix = best["barycentric"], best["mixed"]
    best_dt = {r["dt"]: r for r in rows if r["n"] == 20 and r["mass"] == "barycentric"}
    coarse_step = max((r for r in rows if r["mass"] == "barycentric" and r["dt"] == max(STEPS)),
                      key=lambda r: r["n"])
    rival = min((r for r in rows if r["mass"] == "barycentric" and r["dt"] == min(STEPS)),
                key=lambda r: abs(r["wall"] / coarse_step["wall"] - 1))
    close = [n for n in MESHES if bar[n]["err"] < 0.05]
    within = (f"from {close[0]} squares on (dt 0.01)" if close else
              f"none of the meshes up to {MESHES[-1]} squares")
    text = [
        "## Growth loop: bulge shape error against wall time", "",
        "![growth speed vs accuracy](img/growth_speed_accuracy.png)", "",
        f"The bulge at its default settings (thesis 4.1) but for the squares per side and the "
        f"time step, against a reference on {REFERENCE[0]} squares with dt = {REFERENCE[1]} s "
        f"({ref['elements']} elements, {ref['wall']:.0f} s); wall times are medians of {REPEATS} "
        "runs on a shared 2-core machine, every configuration once per round, the rounds "
        "alternately forwards and backwards through the table (before 2026-12-25 each "
        "configuration's repeats ran back to back and every barycentric run before every mixed "
        "one, which made the same work 17-30 % apart); "
        + same_height(rows) + ".  The mesh error is the growth dose's: the thesis "
        "holds the vertices inside r < 0.1 at 1 for 1 s, and how much morphogen they release "
        "(column *growth dose*: the absorbed morphogen integrated over the sheet at the end) "
        "depends on the grid, through the area the held vertices stand for (*held area*; the "
        "disk's is 0.0314) and the gradient the grid resolves at the edge of the held disk.  "
        f"The dose rises from {bar[20]['dose']:.4f} on the default 20 squares to "
        f"{ref['dose']:.4f} on {REFERENCE[0]} (the height from {bar[20]['height']:.3f} to "
        f"{ref['height']:.3f}: {bar[20]['err']:.0%} short on the default mesh); where the "
        f"held area dips (14 and 28 squares) so does the dose, and on 10 and 14 squares the "
        "dose is too small for the sheet to bulge at all.  The time step matters far less "
        f"(20 squares: height {best_dt[0.02]['height']:.4f} at dt 0.02 against "
        f"{bar[20]['height']:.4f} at 0.01), so at a given cost the larger step on a finer "
        f"grid is the better buy: {coarse_step['n']} squares at dt {coarse_step['dt']} take "
        f"{coarse_step['wall']:.0f} s and are {coarse_step['err']:.1%} off, {rival['n']} at dt "
        f"{rival['dt']} take {rival['wall']:.0f} s and are {rival['err']:.1%} off.  "
        "The mixed Voronoi mass (`--set "
        "diffusion_mass=mixed`; no vertex checkerboard on these alternate diagonals, "
        "docs/method.md) changes the held area and the dose with it: "
        f"{mix[20]['err']:.0%} short on 20 squares, {mix[40]['err']:.0%} on 40 (barycentric "
        f"{bar[40]['err']:.0%}); it is smoother, not more accurate.  Within 5 % of the "
        f"reference's height: {within}.  A scene that needs the height closer on a coarse "
        "grid needs a dose that does not depend on it: the diffusion on a refined copy of the "
        "mesh (`--set diffusion_refinement=r`, next section).  The run says so: before its first "
        "step it checks the dose on the mesh "
        "against the mesh split in four (`skfgrow.dose`; +12.3 % on 20 squares, +8.8 % on 56, "
        "warned; +4.8 % on 80, +1.4 % on 112, not).  The reference's dose is converged to about "
        "1 %: diffusion alone releases 0.0211 on 80 squares, 0.0223 on 112 and 0.0222 on 160 "
        "(an 80-square reference, used before, is 5 % short in dose; docs/method.md, \"Does the "
        "mesh resolve the source?\").  Heights are measured on the world mid-surface "
        "(`State.world_mid`), as run summaries are: the front face of a thick sheet is about 3 % wider or narrower "
        "depending on which way it buckled (tests/test_runner.py).",
        "",
    ] + lines
    (ROOT / "docs" / "growth_speed_accuracy.md").write_text("\n".join(text) + "\n")


if __name__ == "__main__":
    main()
