"""Saddle (thesis 4.1, fig. B1): morphogen on the boundary of a thick sheet grows a saddle.

Run it:  skfgrow run cases/saddle.py --out runs/saddle
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import basic_shape


def build(**overrides):
    return basic_shape("boundary", thin=False, **overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/saddle")["measures"])
