"""Ripple cascade (thesis 4.2): growth along one edge of a thin sheet ripples, then ripples again.

Starts from 256 elements; the adaptive remesher refines the rippling edge.
Default run (20 s, dt = 0.04 s): 256 -> ~22k elements; the edge first buckles
into 4 ripples (8 turning points at 10 sheet thicknesses, t = 0.48 s), which
ripple again and again: 48 turning points at the end (6x, issue 4 asks
>= 2x).  The rest mesh (second picture) is finest along the rippling edge.

Run it:  skfgrow run cases/ripple_cascade.py --out runs/ripple_cascade
Parameters: skfgrow/demos.py (ripple_cascade); override with ``--set key=value``.
"""
from skfgrow.demos import ripple_cascade


def build(**overrides):
    return ripple_cascade(**overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/ripple_cascade")["measures"])
