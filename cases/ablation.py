"""Ablation of plastic embedding and remeshing (thesis 4.6), on the ripple cascade's sheet.

Four runs, E = 1e6, 4.5 s of growth along the edge y = -0.5:

    A  neither: multiplicative decomposition (F = Fe Fp, rest fixed), fixed mesh
    B  plastic embedding alone (fixed mesh)
    C  remeshing alone (multiplicative decomposition)
    D  both (the ripple cascade)

The thesis reports one arc for A, several for B, more for C, and bends within
bends for D.  ``summary.json`` of each run counts the turning points of the
grown edge (``measures.edge_extrema``, ripples at least 10 thicknesses tall).
Measured here (2026-12-25, CHOLMOD): A 7, B 12, C 5, D 17 (4319 and 9820
elements for C and D) -- embedding plus remeshing ripples most, as in the
thesis.  A and C diffuse on their world surface, the grown one (before
2026-12-25 on the fixed rest sheet, the thesis code's bug: the same counts,
C 4796 elements, A's edge 0.363 high instead of 0.425).  C and D remesh as the ripple cascade does since 2026-12-25 (the
morphogen kept through flips and collapses, elements down to 0.007); with
the remesher before (the morphogen free, elements down to 0.01) they gave
C 8, D 17 (5091 and 6982 elements), and A 7, B 12 also with SciPy's SuperLU
(A gave 6 before the diffusion's SuperLU ordering was preceded by reverse
Cuthill-McKee: the solvers' round-off decides how its coarse sheet
crumples).  Unlike the thesis, remeshing alone (C) does not ripple
more than embedding alone (B): without embedding the rest sheet stays flat,
the plastic strain piles up in the multiplicative factor, and the sheet
folds into a few large arcs (A crumples on its coarse mesh).

One run:   skfgrow run cases/ablation.py --set variant="'D'" --out runs/ablation/D
All four and the figure (docs/img/cases/ablation.png):
           python cases/ablation.py [OUT_DIR]
"""
import sys
from pathlib import Path

from skfgrow.demos import ripple_cascade

VARIANTS = {"A": ("multiplicative", False), "B": ("embed", False),
            "C": ("multiplicative", True), "D": ("embed", True)}
TITLES = {"A": "A: neither", "B": "B: embedding", "C": "C: remeshing", "D": "D: both"}


def build(variant="D", **overrides):
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {sorted(VARIANTS)}, got {variant!r}")
    embedding, remeshed = VARIANTS[variant]
    overrides.setdefault("E", 1e6)
    overrides.setdefault("end_time", 4.5)
    if not remeshed:
        overrides["remesh"] = None
    scene = ripple_cascade(embedding=embedding, **overrides)
    scene.name = f"ablation_{variant}"
    return scene


def run_all(out_dir="runs/ablation", figure=None, **overrides):
    """Run the four variants into ``out_dir/<variant>``; return {variant: summary}."""
    import json
    from skfgrow.runner import run
    from skfgrow.scene import GrowthError
    summaries = {}
    for v in VARIANTS:
        out = Path(out_dir) / v
        try:
            summaries[v] = run(build(v, **overrides), out, progress=False)
        except GrowthError:
            # a variant may fail (the multiplicative decomposition at large
            # growth); its summary and last good state are on disk
            summaries[v] = json.loads((out / "summary.json").read_text())
    if figure is not None:
        render_figure(out_dir, figure)
    return summaries


def render_figure(out_dir, path):
    """Four panels (world red, rest cyan, rest topology grey) from the runs' final checkpoints."""
    from skfgrow.render import render_world_rest_panels
    from skfgrow.runner import load_run_checkpoint
    runs = []
    for v in VARIANTS:
        state, _, _, _ = load_run_checkpoint(Path(out_dir) / v / "checkpoint.npz")
        runs.append((state.world[0], state.rest[0], state.triangles, TITLES[v]))
    return render_world_rest_panels(runs, path)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "runs/ablation"
    root = Path(__file__).resolve().parents[1]
    result = run_all(out, figure=root / "docs" / "img" / "cases" / "ablation.png")
    for v, s in result.items():
        m = s["measures"]
        print(f"{TITLES[v]:14s} elements {s['elements']:6d}  edge turning points {m.get('edge_extrema')}  "
              f"edge height {m.get('edge_height', float('nan')):.4g}  wall {s['wall_time_s']:.0f} s")
