"""Bulge (thesis 4.1, fig. A1): morphogen in the centre of a thick sheet grows a dome.

Checked against an independent oracle (docs/verification.md section 9): the
first buckling mode of a plate under the growth this run absorbs is a dome
(positive Gaussian curvature in the centre), and the sheet rises (height >
10 % of the thickness) when the grown disk's peak growth is 0.348 with the
thesis's damped step, 0.296 with four equilibrium corrections per step --
between the buckling growth of a Mindlin plate (0.291, with transverse shear)
and of a Kirchhoff plate (0.343, without).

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
