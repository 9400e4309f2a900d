"""Equilibrium corrections: shape error against wall time (thin strip, thin crater).

    python benchmarks/equilibrium.py

How many equilibrium corrections per step (``SceneConfig.equilibrium_iterations``,
Newton steps with a line search) a thin sheet needs, and what they cost:

* the thin strip (L/t = 1000) rolled by bend growth for a fifth of a turn
  over 100 steps (:func:`skfgrow.verification.bend_roll`), read when its growth
  ends: the error is against the analytic cylinder (exact oracle), wall time
  the median of 3 runs;
* the thin crater to 1 s (its case, remeshed): height / size and centre
  Gaussian curvature against the run with the most corrections (no analytic
  reference: a self-convergence check), one run each, the wall time that of
  its steps (``seconds_per_step`` x ``steps`` of its summary: without the
  source-dose check before them and the output).

Writes docs/img/equilibrium_speed_accuracy.png and docs/benchmarks_equilibrium.md
(merged into docs/benchmarks.md by benchmarks/merge_docs.py).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow.cli import load_case               # noqa: E402
from skfgrow.runner import run                  # noqa: E402
from skfgrow.verification import bend_roll      # noqa: E402

#: (corrections at most, tolerance) per step
STRIP = ((0, 0.0), (1, 0.0), (2, 0.0), (4, 0.0), (10, 1e-3), (20, 1e-4))
CRATER = (0, 1, 2, 4, 8)
REPEATS = 3


def strip_rows():
    """The strip at every setting of :data:`STRIP`, ``REPEATS`` rounds over all of
    them (alternately forwards and backwards, so that a shared machine's drift falls
    on every setting alike); the wall time the median of the rounds."""
    walls = {k: [] for k in range(len(STRIP))}
    ratios = {}
    for r in range(REPEATS):
        for i in (range(len(STRIP)) if r % 2 == 0 else reversed(range(len(STRIP)))):
            k, tol = STRIP[i]
            t0 = time.perf_counter()
            ratios[i] = bend_roll(0.2, thickness=1e-3, n_relax=0, iterations=k, tolerance=tol)
            walls[i].append(time.perf_counter() - t0)
    return [{"k": k, "tol": tol, "ratio": ratios[i], "error": abs(1.0 - ratios[i]),
             "wall": float(np.median(walls[i]))} for i, (k, tol) in enumerate(STRIP)]


def crater_rows(out):
    module = load_case(str(ROOT / "cases" / "crater.py"))
    rows = []
    for k in CRATER:
        scene = module.build(equilibrium_iterations=k)
        s = run(scene, out / f"k{k}", end_time=1.0, progress=False, checkpoint_interval=0)
        rows.append({"k": k, "height": s["measures"]["height_ratio"],
                     "K": s["measures"]["gaussian_curvature_centre"], "elements": s["elements"],
                     "tilt": s["resolution"]["director_tilt_median_deg"],
                     # the steps only: not the source-dose check before them nor the output
                     "wall": s["seconds_per_step"] * s["steps"],
                     "corrections": s.get("equilibrium", {}).get("corrections", 0)})
    ref = rows[-1]
    for r in rows:
        r["height_error"] = abs(r["height"] / ref["height"] - 1.0)
        r["K_error"] = abs(r["K"] / ref["K"] - 1.0)
    return rows


def chart(strip, crater, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.6, 3.8))
    for r in strip:
        a.loglog(r["wall"], max(r["error"], 1e-6), "o", color="C0")
        a.annotate(f"{r['k']}" + (f" to {r['tol']:g}" if r["tol"] else ""), (r["wall"], max(r["error"], 1e-6)),
                   textcoords="offset points", xytext=(4, 4), fontsize=8)
    a.set_xlabel("wall time (s, median of 3)")
    a.set_ylabel("|curvature / analytic - 1| when growth ends")
    a.set_title("thin strip, L/t = 1000 (label: corrections per step)", fontsize=9)
    for r in crater[:-1]:
        b.semilogy(r["wall"], r["height_error"], "o", color="C1")
        b.annotate(str(r["k"]), (r["wall"], r["height_error"]), textcoords="offset points",
                   xytext=(4, 4), fontsize=8)
    b.set_xlabel("wall time of the steps (s, one run)")
    b.set_ylabel(f"|height / height(k = {crater[-1]['k']}) - 1| at 1 s")
    b.set_title("thin crater to 1 s (label: corrections per step)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    import tempfile
    strip = strip_rows()
    with tempfile.TemporaryDirectory() as tmp:
        crater = crater_rows(Path(tmp))
    img = ROOT / "docs" / "img" / "equilibrium_speed_accuracy.png"
    chart(strip, crater, img)
    lines = ["## Equilibrium corrections: error against wall time", "",
             "`python benchmarks/equilibrium.py`.  Thin sheets lag behind their growth under the",
             "thesis's single damped step (method.md, \"Thin sheets lag behind their growth\");",
             "each equilibrium correction is one more implicit solve per step.  Left: the thin",
             "strip's roll against its analytic cylinder when its growth ends (median wall of",
             f"{REPEATS} runs).  Right: the thin crater at 1 s against its run with the most",
             "corrections (a self-convergence check; one run each, so its wall times carry the",
             "machine's noise; the steps' time, without the source-dose check and the output).",
             f"The strip's settings run in {REPEATS} rounds, alternately forwards and backwards.", "",
             "| strip: corrections per step | curvature / analytic | error | wall (s) |",
             "|---|---|---|---|"]
    for r in strip:
        label = f"up to {r['k']}, tolerance {r['tol']:g}" if r["tol"] else str(r["k"])
        lines.append(f"| {label} | {r['ratio']:.4f} | {r['error']:.1e} | {r['wall']:.2f} |")
    lines += ["", "| crater: corrections per step (at most, tolerance 1e-3) | height / size | "
              "centre Gaussian curvature (rad) | elements | median director tilt (deg) | "
              "corrections made | wall of the steps (s) |", "|---|---|---|---|---|---|---|"]
    for r in crater:
        lines.append(f"| {r['k']} | {r['height']:.4f} | {r['K']:.3f} | {r['elements']} | {r['tilt']:.1f} | "
                     f"{r['corrections']} | {r['wall']:.0f} |")
    lines += ["", "![equilibrium corrections](img/equilibrium_speed_accuracy.png)", ""]
    (ROOT / "docs" / "benchmarks_equilibrium.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
