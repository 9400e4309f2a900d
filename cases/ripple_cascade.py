"""Ripple cascade (thesis 4.2): growth along one edge of a thin sheet ripples, then ripples again.

Starts from 256 elements; the adaptive remesher refines the rippling edge.

Run it:  skfgrow run cases/ripple_cascade.py --out runs/ripple_cascade
Parameters: skfgrow/demos.py (ripple_cascade); override with ``--set key=value``.
"""
from skfgrow.demos import ripple_cascade


def build(**overrides):
    return ripple_cascade(**overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/ripple_cascade")["measures"])
