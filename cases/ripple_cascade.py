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

Run it:  skfgrow run cases/ripple_cascade.py --out runs/ripple_cascade
Parameters: skfgrow/demos.py (ripple_cascade); override with ``--set key=value``.
"""
from skfgrow.demos import ripple_cascade


def build(**overrides):
    return ripple_cascade(**overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/ripple_cascade")["measures"])
