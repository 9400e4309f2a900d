"""The folded band against its oracle, one thing varied at a time (docs/verification_fold.md).

    python benchmarks/fold_study.py            (about 17 minutes on 2 cores)

The folded band (:func:`skfgrow.verification.folded_band`, tests/test_embedding.py)
folds by the integral of the bend curvature its absorbed growth implies, averaged
over the width as the elements integrate it (the lumped vertex areas).  This
varies one thing at a time on a 1 x 2 strip and measures:

* the fold between the mean normals of the last row of elements at each end
  (no vertex normals, no extrapolation), over the oracle, at 5 s and at the
  force equilibrium reached from there (Newton on the plastic forces,
  :meth:`skfgrow.embedding.EmbeddingSolver.force_equilibrium`: where the
  dynamics come to rest; the difference was lag), and there over the oracle
  with the growth taken as it accumulates (multiplicatively: the stretch of
  each level is exp(g), not 1 + g);
* the same at the force equilibrium over the inner |x| < 0.2 and over the
  edges |x| > 0.4 of the strip's width;
* on the arc ridge's alternate diagonals and on diagonals all one way, and the
  oracle taken from the centreline's vertices alone (the diffusion leaves a
  vertex checkerboard on alternate diagonals, which that sample misreads);
* with and without the test's seeded random imperfection (up to 1e-3 t along
  the normals), which the sheet keeps: it tilts the end rows by up to 0.1 deg;
* the swing once the growth stops: the largest fold over 1 s of steps
  without growth (the band carries its growth's momentum past the force
  equilibrium and comes back);
* the residual strain along y in the crease |y| < 0.1 at 5 s, split into its
  part symmetric through the thickness, (front + back) / 2 - mid, and its
  antisymmetric (bending) part, (front - back) / 2.
"""
from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine import describe  # noqa: E402

OUT = ROOT / "docs" / "verification_fold.md"

#: Steps without growth over which the swing is followed [s]
SWING = 1.0

#: (label, keyword arguments of folded_band); 1 x 2 strip, gain 0.6,
#: t = 0.1, up to 4 corrections per step stopped at 1e-3 of the energy, no imperfection,
#: alternate diagonals, unless named
RUNS = [
    ("40 squares across", dict(n=40)),
    ("10 squares across", dict(n=10)),
    ("20 squares across (the reference row)", dict(n=20)),
    ("20 across, gain / 4 (0.15)", dict(n=20, gain=0.15)),
    ("20 across, dt / 2 (0.005 s)", dict(n=20, dt=0.005)),
    ("20 across, nu = 0", dict(n=20, nu=0.0)),
    ("20 across, diffusion x 4 (4e-3 m^2/s)", dict(n=20, diffusion=4e-3)),
    ("20 across, t / 2 (0.05), gain / 2: the same fold", dict(n=20, thickness=0.05, gain=0.3)),
    ("20 across, t / 4 (0.025), gain / 4: the same fold", dict(n=20, thickness=0.025, gain=0.15)),
    ("20 across, 8 corrections, no tolerance", dict(n=20, corrections=8, tolerance=0.0)),
    ("10 across, 8 corrections, no tolerance", dict(n=10, corrections=8, tolerance=0.0)),
    ("10 across, 16 corrections, no tolerance", dict(n=10, corrections=16, tolerance=0.0)),
    ("20 across, diagonals all one way (pattern \"right\")", dict(n=20, pattern="right")),
    ("20 across, pattern \"right\", gain / 4", dict(n=20, pattern="right", gain=0.15)),
    ("20 across, pattern \"right\", gain / 2", dict(n=20, pattern="right", gain=0.3)),
    ("20 across, gain / 100 (0.006): the linear regime", dict(n=20, gain=0.006)),
    ("20 across, the test's imperfection (1e-3 t, seed 0)", dict(n=20, imperfection=1e-3)),
    ("20 across, gain / 4, the test's imperfection (seed 0)",
     dict(n=20, gain=0.15, imperfection=1e-3)),
    ("20 across, imperfection 1e-3 t, seed 2", dict(n=20, imperfection=1e-3, seed=2)),
]


def end_angle(scene, x_mask=None, front=None) -> float:
    """:func:`skfgrow.verification.end_rows_fold` of the scene's world front, or of ``front``."""
    from skfgrow.verification import end_rows_fold
    s = scene.state
    return end_rows_fold(s.world[0] if front is None else front, s.triangles, scene.origin, x_mask)


def crease_residual(scene) -> tuple[float, float]:
    """(symmetric, antisymmetric) parts of the residual strain along y in |y| < 0.1 [-]."""
    from skfgrow.embedding import residual_in_element_frame, rest_geometry
    s = scene.state
    eps = residual_in_element_frame(rest_geometry(s.rest, s.triangles), s.target)[..., 1, 1]
    crease = np.abs(scene.origin[s.triangles].mean(axis=1)[:, 1]) < 0.1
    back, mid, front = eps[crease].reshape(-1, 3, 3).mean(axis=(0, 2))   # q = 3 level + point
    return float((front + back) / 2 - mid), float((front - back) / 2)


def study(label, kwargs):
    from skfgrow.verification import folded_band
    kwargs = dict(kwargs)
    corrections = kwargs.pop("corrections", 4)
    kwargs.setdefault("imperfection", 0.0)
    t0 = time.perf_counter()
    fold = folded_band(corrections, length=2.0, **kwargs)
    scene = fold.scene
    s = scene.state
    at_end = end_angle(scene) / fold.predicted
    symmetric, antisymmetric = crease_residual(scene)
    balanced, residuals = fold.force_equilibrium()
    front = balanced[0]                        # the world mirrors the rest configuration
    balanced_fold = end_angle(scene, front=front)
    row = dict(label=label, oracle=fold.predicted, centreline=fold.centreline / fold.predicted,
               at_end=at_end, finite=balanced_fold / fold.finite,
               balanced=balanced_fold / fold.predicted, iterations=len(residuals) - 1,
               inner=end_angle(scene, lambda x: np.abs(x) < 0.2, front) / fold.predicted,
               edges=end_angle(scene, lambda x: np.abs(x) > 0.4, front) / fold.predicted,
               symmetric=symmetric, antisymmetric=antisymmetric)
    # swing: without morphogen (its source stopped at 1 s) nothing more is absorbed, so
    # the target is fixed and the band only moves towards its force equilibrium
    s.morphogen[:] = 0.0
    peak, when = at_end, 0.0
    for k in range(1, int(round(SWING / scene.config.dt)) + 1):
        scene.step()
        fold_now = end_angle(scene) / fold.predicted if k % 5 == 0 else -np.inf
        if fold_now > peak:
            peak, when = fold_now, k * scene.config.dt
    row.update(peak=peak, when=when, after=end_angle(scene) / fold.predicted,
               wall=time.perf_counter() - t0)
    print(f"{label}: {row}", flush=True)
    return row


def pct(ratio):
    return f"{100 * (ratio - 1):+.2f} %"


def main():
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as pool:
        rows = list(pool.map(study, *zip(*RUNS)))
    lines = [
        "# The folded band against its oracle",
        "",
        "Generated by `python benchmarks/fold_study.py` "
        f"({describe()}; {time.perf_counter() - t0:.0f} s, two runs at a time).",
        "",
        "The folded band (verification.md section 6, `skfgrow.verification.folded_band`) "
        "against its oracle, the integral of the bend curvature its absorbed growth implies, "
        "averaged over the width as the elements integrate it ((1 / width) sum_i A_i kappa_i, "
        "lumped vertex areas; column \"centreline\": the same integral of the centreline's "
        "vertices alone, over it), on a free 1 x 2 strip (gain 0.6, t = 0.1, up to 4 equilibrium corrections per step "
        "stopped at 1e-3 of the residual energy, no imperfection, alternate diagonals, unless the row says "
        "otherwise; the test's band starts with a seeded random offset of up to 1e-3 t along "
        "the normals, which stays in the shape: the last three rows).  Fold "
        "angle between the mean front normals of the last row of elements at each end, "
        "over the oracle, minus 1: at 5 s; at the force equilibrium reached from there "
        "(Newton on the plastic forces, `EmbeddingSolver.force_equilibrium`, iterations in "
        "brackets: where the dynamics come to rest, so the difference was lag); the same "
        "over the oracle with the growth taken as it accumulates, multiplicatively "
        "(`FoldedBand.finite`, `skfgrow.growth.finite_bend_curvature`); there, over "
        "the inner |x| < 0.2 and the edges |x| > 0.4 of the width only; and the swing once "
        f"the growth stops: the largest fold over {SWING:g} s of steps without growth (sampled every "
        "5 steps; when, in s) and the fold after that second.  "
        "Residual strain along y in the crease (|y| < 0.1) at 5 s: its part symmetric "
        "through the thickness, (front + back) / 2 - mid, and its bending part, "
        "(front - back) / 2.",
        "",
        "| run | oracle [deg] | centreline | at 5 s | force equilibrium | against finite growth | "
        "inner | edges | swing: peak (s) | "
        f"after {SWING:g} s | residual: symmetric | bending | wall s |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r['label']} | {r['oracle']:.2f} | {pct(r['centreline'])} | {pct(r['at_end'])} | "
                     f"{pct(r['balanced'])} ({r['iterations']}) | {pct(r['finite'])} | "
                     f"{pct(r['inner'])} | {pct(r['edges'])} | "
                     f"{pct(r['peak'])} ({r['when']:.2f}) | {pct(r['after'])} | "
                     f"{100 * r['symmetric']:.3f} % | {100 * r['antisymmetric']:+.3f} % | {r['wall']:.0f} |")
    lines += [
        "",
        "What the rows mean is discussed in [method.md](method.md), \"Thin sheets lag "
        "behind their growth\"; the oracle is in `skfgrow/verification.py`'s docstring.",
        "",
    ]
    OUT.write_text("\n".join(lines))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
