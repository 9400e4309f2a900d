"""Ripple cascade (thesis 4.2): growth along one edge of a thin sheet ripples, then ripples again.

Starts from 256 elements; the adaptive remesher refines the rippling edge.
Default run (20 s, dt = 0.04 s): 256 -> 33 825 elements; the edge first
buckles into 4 ripples (8 turning points at 10 sheet thicknesses,
t = 0.48 s), which ripple again and again: 40 turning points at the end
(5x, issue 4 asks >= 2x), height / size 0.405.  The rest mesh (second
picture) is finest along the rippling edge.  515 s wall on the 2 cores
alone (measured 2026-12-25, CHOLMOD; SOLV 33 %, MTXF 32 %, MESH 13 %);
later that day, on a slower machine, 581 s, and 559 s with the residual
strain, metric and tensile stress computed in cache-sized blocks (the same
end state bit for bit; docs/benchmarks.md, "Blocked component
arithmetic"): within issue 3's 10 minutes by 7 %.

One deliberate change: elements down to 0.007 instead of the thesis's 0.01
(changed 2026-12-25).  The remesher keeps the morphogen's integral through
its flips and collapses (``RemeshConfig.keep_integral``, the default since
2026-12-24; docs/method.md, "Morphogen through remeshing"): no remesh moves
it by more than 0.10 % (net factor over the run 1.005).  Without that
(``--set keep_integral=False``, the remesher before) the first refinement
along the held edge adds 7.3 % to the morphogen (net factor 1.106), the
edge grows higher with more turning points (height / size 0.445, 50
turning points, 22 039 elements, 334 s alone on 2026-12-25 with
``--set size_min=0.01``), and the run warns.  With the morphogen kept and
the thesis's 0.01 (``--set size_min=0.01``) the thinner, truer edge folds
past the mesh: at 18.2 s a director turns 108 deg past its normal
(GrowthError, the last good state kept; 19 885 elements, 31 turning
points, height / size 0.392).  0.007 resolves that fold at 1.54 times the
wall time of the old default; its last folds still lean (directors up to
107 deg from their normals at the end, 123 elements past 60 deg, as the
old default's 107 deg and 155), so the run finishes, but not with a margin.

It runs the thesis's single damped step, and at L/t = 1000 the edge lags
behind its growth: with two equilibrium corrections per step (``--set
equilibrium_iterations=2``; measured with the old default, the morphogen
free and elements of 0.01) it is 0.657 high at 19.2 s (0.446 at 18.72 s
without) with 43 turning points (32 without), but at 19.2 s three wedges on
its folds invert (directors at 109-140 deg, 20 368 elements, 643 s), so the
case keeps the thesis's dynamics (docs/method.md, "Thin sheets lag behind
their growth").

Run it:  skfgrow run cases/ripple_cascade.py --out runs/ripple_cascade
Parameters: skfgrow/demos.py (ripple_cascade); override with ``--set key=value``.
"""
from skfgrow.demos import ripple_cascade


def build(**overrides):
    return ripple_cascade(**overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/ripple_cascade")["measures"])
