"""Arc ridge (thesis 4.1, fig. C1): a band of morphogen along a thick strip grows a ridge.

Not yet the thesis's shape: the middle band buckles into about three waves
along the strip (curvature across 1.25, along 2.03 1/m in the middle), not one
ridge -- an open target (tests/test_cases.py records it).

Run it:  skfgrow run cases/arc_ridge.py --out runs/arc_ridge
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import basic_shape


def build(**overrides):
    return basic_shape("strip", thin=False, **overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/arc_ridge")["measures"])
