"""Refined diffusion on the bulge: shape error against wall time.

    python benchmarks/diffusion_refinement.py

The bulge (thesis 4.1) at dt = 0.02 s on several meshes, its diffusion on the
shell's own mesh (``diffusion_refinement = 0``, the thesis) and on that mesh
split in four once, twice and three times (``SceneConfig.diffusion_refinement``,
docs/method.md "Refined diffusion"), against the reference of
benchmarks/growth_speed_accuracy.py (112 squares, dt 0.005, plain diffusion;
read from its table docs/growth_speed_accuracy.md, so run that one first).
Writes docs/img/diffusion_refinement.png and docs/diffusion_refinement.md
(merged into docs/benchmarks.md by merge_docs.py) and the rows as
docs/diffusion_refinement.json (``--render`` redraws from it).  Wall times are medians of
``REPEATS`` runs (the shapes are deterministic).  About 15 minutes on 2 cores.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from growth_speed_accuracy import REFERENCE, same_height, save_chart, sweep  # noqa: E402

#: squares per side -> refinement levels run (the diffusion mesh kept <= ~50k triangles)
PLAN = {20: (0, 1, 2, 3), 28: (0, 1, 2), 40: (0, 1, 2), 56: (0, 1)}
DT = 0.02
REPEATS = 3


def reference():
    """(height ratio, dose, elements, wall) of the reference row of docs/growth_speed_accuracy.md."""
    text = (ROOT / "docs" / "growth_speed_accuracy.md").read_text()
    row = next(line for line in text.splitlines() if "(reference)" in line)
    cells = [c.strip() for c in row.strip("|").split("|")]
    n = int(re.match(r"\d+", cells[0]).group())
    if (n, float(cells[2])) != REFERENCE:
        raise SystemExit(f"docs/growth_speed_accuracy.md has reference {cells[0]}, dt {cells[2]}; "
                         f"growth_speed_accuracy.py says {REFERENCE}: run it again first")
    return {"height": float(cells[7]), "dose": float(cells[5]), "elements": int(cells[1]),
            "wall": float(cells[6])}


#: the mechanics alone: a prescribed smooth morphogen field c0 exp(-r^2 / 2 s^2) on
#: every mesh, no diffusion and no source, so that every mesh absorbs the same dose
SMOOTH = {"sigma": 0.08, "c0": 1.5, "meshes": (20, 28, 40, 56, 80)}


def smooth_bulge(n, equilibrium_iterations=0):
    """The bulge's sheet growing from the prescribed field of :data:`SMOOTH` (dt = DT)."""
    import numpy as np
    from skfgrow.demos import basic_shape
    from skfgrow.diffusion import lumped_mass
    from skfgrow.measures import reference_plane, shape_summary, sheet_size
    scene = basic_shape("centre", n=n, dt=DT, diffusion=0.0, source_until=1e-6,
                        equilibrium_iterations=equilibrium_iterations)
    r2 = (scene.origin[:, :2] ** 2).sum(axis=1)
    scene.state.morphogen[:, 0] = SMOOTH["c0"] * np.exp(-r2 / (2 * SMOOTH["sigma"] ** 2))
    for _ in range(round(scene.config.end_time / DT)):
        scene.step()
    s = scene.state
    m = shape_summary(s.world_mid, s.triangles, scene.origin, kind="sheet")
    # the dome alone: its centre above the ring 0.35 < r < 0.4 (template radius),
    # along the reference plane's normal -- free of the sheet's in-plane size
    c, axes = reference_plane(s.world_mid, s.triangles)
    d = (s.world_mid - c) @ axes[2]
    r = np.sqrt(r2)
    dome = abs(d[np.argmin(r)] - d[(r > 0.35) & (r < 0.4)].mean())
    return {"n": n, "corrections": equilibrium_iterations, "height": m["height_ratio"],
            "K": m["gaussian_curvature_centre"], "size": sheet_size(s.world_mid, s.triangles),
            "dome": float(dome), "dose": float(lumped_mass(scene.origin, s.triangles) @ s.absorbed[:, 0])}


def main(render=False):
    ref = reference()
    data = ROOT / "docs" / "diffusion_refinement.json"
    if render:
        stored = json.loads(data.read_text())
        rows, smooth = stored["rows"], stored["smooth"]
    else:
        rows = sweep([dict(n=n, dt=DT, refinement=r) for n, levels in PLAN.items() for r in levels],
                     REPEATS)
        for row in rows:
            print({k: v for k, v in row.items() if k not in ("walls", "diffs")}, flush=True)
        smooth = [smooth_bulge(n) for n in SMOOTH["meshes"]] + [smooth_bulge(40, 2)]
        print(smooth, flush=True)
        data.write_text(json.dumps({"rows": rows, "smooth": smooth}, indent=1) + "\n")
    for row in rows:
        row["err"] = abs(row["height"] / ref["height"] - 1)
        row["dose_err"] = row["dose"] / ref["dose"] - 1
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.0, 4.8))
    for r in sorted({row["refinement"] for row in rows}):
        sel = [row for row in rows if row["refinement"] == r]
        ax.loglog([row["wall"] for row in sel], [max(row["err"], 1e-4) for row in sel], "o-",
                  label=f"diffusion refined {r}x" if r else "diffusion on the shell's mesh (thesis)")
        for row in sel:
            ax.annotate(f"{row['n']}", (row["wall"], max(row["err"], 1e-4)), fontsize=7)
    ax.axhline(0.05, color="0.6", lw=0.8, ls=":")
    save_chart(fig, ax, f"bulge, dt = {DT} s: error vs cost (labels: squares per side; reference "
               f"{REFERENCE[0]} squares, dt {REFERENCE[1]} s)", "diffusion_refinement.png", REPEATS)
    lines = ["| squares/side | elements | diffusion refinement | diffusion triangles | growth dose | "
             "dose error | wall [s] | DIFF [s] | height ratio | centre ∫K | height error |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        lines.append(f"| {row['n']} | {row['elements']} | {row['refinement']} | "
                     f"{row['elements'] * 4 ** row['refinement']} | {row['dose']:.5f} | "
                     f"{row['dose_err']:+.1%} | {row['wall']:.1f} | {row['diff']:.1f} | "
                     f"{row['height']:.4f} | {row['K']:.4f} | {row['err']:.3g} |")
    lines.append(f"| {REFERENCE[0]} (reference, dt {REFERENCE[1]}) | {ref['elements']} | 0 | "
                 f"{ref['elements']} | {ref['dose']:.5f} | 0 | {ref['wall']:.0f} | | "
                 f"{ref['height']:.4f} | | 0 |")
    plain = [row for row in rows if row["refinement"] == 0]
    within = [row for row in rows if row["err"] < 0.05]
    cheapest = min(within, key=lambda row: row["wall"]) if within else None
    best_plain = min(plain, key=lambda row: row["err"])
    default = {row["refinement"]: row for row in rows if row["n"] == 20}
    resolved = sorted((row for row in rows if abs(row["dose_err"]) < 0.01), key=lambda row: row["n"])
    steady = all(a["err"] > b["err"] for a, b in zip(resolved, resolved[1:]))
    text = [
        "## Refined diffusion: bulge shape error against wall time", "",
        "![refined diffusion](img/diffusion_refinement.png)", "",
        f"The bulge at dt = {DT} s with its diffusion on the shell's mesh (the thesis) and on "
        "that mesh split in four r times (`--set diffusion_refinement=r`; the mechanics keeps "
        "its mesh and receives each step's absorbed morphogen projected onto its vertices, the "
        f"dose kept exactly), against the reference of the growth-loop table ({REFERENCE[0]} "
        f"squares, dt {REFERENCE[1]} s, plain diffusion: height {ref['height']:.4f}, dose "
        f"{ref['dose']:.4f}).  Wall and DIFF times are medians of {REPEATS} runs on a shared 2-core machine, every "
        "configuration once per round (" + same_height(rows) + ").  On the "
        f"default 20 squares the dose goes from {default[0]['dose_err']:+.0%} of the reference's "
        f"to {default[2]['dose_err']:+.1%} with r = 2 and {default[3]['dose_err']:+.1%} with "
        f"r = 3, and the height error from {default[0]['err']:.0%} to {default[2]['err']:.0%} "
        f"and {default[3]['err']:.0%} (wall {default[0]['wall']:.0f} -> {default[2]['wall']:.0f} "
        f"and {default[3]['wall']:.0f} s): what stays is the mechanics mesh's own error, the "
        "growth spread over its coarse elements.  "
        + (f"Cheapest run within 5 % of the reference height: {cheapest['n']} squares with r = "
           f"{cheapest['refinement']}, {cheapest['err']:.1%} off in {cheapest['wall']:.0f} s; "
           if cheapest else "No run within 5 % of the reference height; ")
        + f"the best plain run here is {best_plain['n']} squares, {best_plain['err']:.1%} off in "
        f"{best_plain['wall']:.0f} s.  With the dose within 1 % of the reference's the height "
        "error is the mechanics mesh's, the growth smeared over its coarse hat functions, and it "
        + ("falls steadily with the mesh (" if steady else "is not monotone in the mesh (")
        + ", ".join(f"{row['n']} squares r = {row['refinement']}: {row['err']:.1%}" for row in resolved)
        + ("; the mechanics alone, below, converges alike).  " if steady else
           "): where the dome's rim falls on the grid moves its height, so one grid proves no "
           "convergence.  ")
        + "The refinement a run needs is printed by its source-dose "
        "check (`summary.json[\"source_dose\"][\"suggested_refinement\"]`, docs/method.md).  "
        "Heights are measured on the world mid-surface (`State.world_mid`), as run summaries "
        "are: the front face of a thick sheet is about 3 % wider or narrower "
        "depending on which way it buckled (tests/test_runner.py).", "",
    ] + lines
    finest = max((row for row in smooth if not row["corrections"]), key=lambda row: row["n"])
    text += ["", "### The mechanics alone", "",
             f"The same sheet growing from a prescribed smooth field, c = {SMOOTH['c0']} exp(-r² / "
             f"2 · {SMOOTH['sigma']}²) at t = 0, no diffusion and no source, so that every mesh absorbs "
             "the same dose (column *dose*); errors against the finest mesh here.  Measured on the "
             "mid-surface, the height ratio and the dome itself (*dome*: its centre above the ring "
             "0.35 < r < 0.4) converge together ("
             + ", ".join(f"{row['n']}: {row['height'] / finest['height'] - 1:+.1%} / "
                         f"{row['dome'] / finest['dome'] - 1:+.1%}"
                         for row in smooth if not row["corrections"] and row is not finest)
             + f" squares against {finest['n']}, height / dome).  On the front face, which the "
             "benchmarks measured before 2026-12-24, the ratio jumped instead: the front face's "
             "width was 0.967 on 28, 56 and 80 "
             "squares and 1.027 on 20 and 40, because there the dome popped up and elsewhere down (the "
             "seeded imperfection differs with the mesh) and the front face of the bent outer sheet "
             "is 3 % narrower or wider than its mid-surface (column *size*, the mid-surface's)."
             "  The refined diffusion removes the dose's error, not this one.", "",
             "| squares/side | corrections/step | dose | size | dome | dome vs finest | height ratio | "
             "height vs finest | centre ∫K |",
             "|---|---|---|---|---|---|---|---|---|"]
    text += [f"| {row['n']} | {row['corrections']} | {row['dose']:.5f} | {row['size']:.4f} | "
             f"{row['dome']:.4f} | {row['dome'] / finest['dome'] - 1:+.1%} | {row['height']:.4f} | "
             f"{row['height'] / finest['height'] - 1:+.1%} | {row['K']:.4f} |" for row in smooth]
    (ROOT / "docs" / "diffusion_refinement.md").write_text("\n".join(text) + "\n")


if __name__ == "__main__":
    main(render="--render" in sys.argv[1:])
