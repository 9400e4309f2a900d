"""Saddle (thesis 4.1, fig. B1): morphogen on the boundary of a thick sheet grows a saddle.

The boundary's source is under-resolved on the thesis's 20 x 20 grid, and
too generous there: the dose check (skfgrow.dose) gives -13.4 % on one
refinement and names ``--set diffusion_refinement=1`` (-3.9 % on the next).
With the diffusion refined (the shell's 800 elements kept) the saddle is
flatter: height / size (mid-surface) 0.364, 0.309, 0.295 and centre
Gaussian curvature -0.468, -0.344, -0.314 rad with 0, 1, 2 refinements (9,
10, 16 s); the default overstates the height by about a quarter.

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
