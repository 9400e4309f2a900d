"""Bulge (thesis 4.1, fig. A1): morphogen in the centre of a thick sheet grows a dome.

Run it:  skfgrow run cases/bulge.py --out runs/bulge
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import basic_shape


def build(**overrides):
    return basic_shape("centre", thin=False, **overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/bulge")["measures"])
