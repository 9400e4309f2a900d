"""Shape error against wall time for the growth loop (bulge case).

    python benchmarks/growth_speed_accuracy.py

Runs the bulge at several time steps and mesh sizes, compares its final
height ratio and centre Gaussian curvature with a fine-step, fine-mesh
reference run, and writes docs/img/growth_speed_accuracy.png and the table
docs/growth_speed_accuracy.md (merged into docs/benchmarks.md).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow.demos import basic_shape     # noqa: E402
from skfgrow.measures import shape_summary  # noqa: E402

MESHES = (8, 12, 16)
STEPS = (0.02, 0.01)
REFERENCE = (20, 0.005)


def bulge(n, dt):
    scene = basic_shape("centre", n=n, dt=dt)
    steps = int(round(scene.config.end_time / dt))
    t0 = time.perf_counter()
    for _ in range(steps):
        scene.step()
    wall = time.perf_counter() - t0
    s = scene.state
    m = shape_summary(s.world[0], s.triangles, scene.origin, kind="sheet")
    return {"n": n, "dt": dt, "elements": s.n_elements, "wall": wall,
            "height": m["height_ratio"], "K": m["gaussian_curvature_centre"]}


def main():
    ref = bulge(*REFERENCE)
    rows = []
    for n in MESHES:
        for dt in STEPS:
            r = bulge(n, dt)
            r["err"] = abs(r["height"] / ref["height"] - 1)
            rows.append(r)
            print(r, flush=True)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for dt in STEPS:
        sel = [r for r in rows if r["dt"] == dt]
        ax.loglog([r["wall"] for r in sel], [max(r["err"], 1e-6) for r in sel], "o-", label=f"dt = {dt} s")
        for r in sel:
            ax.annotate(f"{r['n']}", (r["wall"], max(r["err"], 1e-6)), fontsize=7)
    ax.set_xlabel("wall time of the run [s]")
    ax.set_ylabel("|height / height_ref - 1|")
    ax.set_title(f"bulge: error vs cost (labels: squares per side; ref n={REFERENCE[0]}, dt={REFERENCE[1]})")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    img = ROOT / "docs" / "img" / "growth_speed_accuracy.png"
    img.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(img, dpi=120)
    lines = ["| squares/side | elements | dt [s] | wall [s] | height ratio | centre ∫K | rel. height error |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['n']} | {r['elements']} | {r['dt']} | {r['wall']:.1f} | {r['height']:.4f} | "
                     f"{r['K']:.4f} | {r['err']:.3g} |")
    lines.append(f"| {ref['n']} (reference) | {ref['elements']} | {ref['dt']} | {ref['wall']:.1f} | "
                 f"{ref['height']:.4f} | {ref['K']:.4f} | 0 |")
    (ROOT / "docs" / "growth_speed_accuracy.md").write_text(
        "## Growth loop: bulge shape error against wall time\n\n"
        "![growth speed vs accuracy](img/growth_speed_accuracy.png)\n\n" + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
