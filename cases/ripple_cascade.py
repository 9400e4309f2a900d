"""Ripple cascade (thesis 4.2): growth along one edge of a thin sheet ripples, then ripples again.

Starts from 256 elements; the adaptive remesher refines the rippling edge.
Default run (20 s, dt = 0.04 s): 256 -> ~22k elements; the edge first buckles
into 4 ripples (8 turning points at 10 sheet thicknesses, t = 0.48 s), which
ripple again and again: 48 turning points at the end on the front face
(the history's probe; 50 on the mid-surface, the summary's measure; 6x,
issue 4 asks >= 2x).  The rest mesh (second picture) is finest along the rippling edge.

It runs the thesis's single damped step, and at L/t = 1000 the edge lags
behind its growth: with two equilibrium corrections per step (``--set
equilibrium_iterations=2``) it is 0.657 high at 19.2 s (0.446 at 18.72 s
here) with 43 turning points (32 here), but at 19.2 s three wedges on its
folds invert (directors at 109-140 deg, 20 368 elements, 643 s), so the
case keeps the thesis's dynamics (docs/method.md, "Thin sheets lag behind
their growth").

It also keeps the remesher as it was before 2026-12-24, whose flips and
collapses may move the morphogen (``RemeshConfig(keep_integral=())``; docs/
method.md, "Morphogen through remeshing"): its first refinement along the
held edge adds 7.3 % to the morphogen on the sheet, which the run's warning
reports.  With them kept (``--set keep_integral=True``, the remesher's
default) no remesh moves it by more than 0.16 %, the edge grows 11 % less
high (edge height 0.389 against 0.435 at 17.28 s) with more turning points
(31 against 27), and at 18.2 s a fold turns a director 108 deg past its normal
(GrowthError, the last good state kept; 19 885 elements, 31 turning points,
height / size 0.392).  With smaller elements there too (``--set
keep_integral=True --set size_min=0.007``) it finishes: 40 turning points at
20 s, height / size 0.405, 33 825 elements, 660 s beside two other runs on
the 2 cores.  The fine folds of the last seconds need that mesh; the
thesis's 0.01 is kept until its cost is measured alone.

Run it:  skfgrow run cases/ripple_cascade.py --out runs/ripple_cascade
Parameters: skfgrow/demos.py (ripple_cascade); override with ``--set key=value``.
"""
from skfgrow.demos import ripple_cascade


def build(**overrides):
    return ripple_cascade(**overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/ripple_cascade")["measures"])
