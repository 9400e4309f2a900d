"""Crater (thesis 4.1, fig. A2): the bulge on a thin sheet (L/t = 1e4) forms a steep crater.

Thin sheet (thickness 1e-4, E = 1e5), growth morphogen held at 1 on r < 0.2
while t < 1 s, 5 s.  It starts on a coarse 10 x 10 grid and refines
adaptively (edge lengths in [0.01, 0.1], every 0.25 s; skfgrow/demos.py
basic_shape, thin path), first where the grown disk is compressed, then
where it buckles.  The summary's ``gaussian_curvature_centre`` (integrated
angle defect over r < 0.25) is positive: a dome-like crater (theorema
egregium); the history records the element count.

Like every thin case it grows while lagging behind its growth (docs/method.md,
"Thin sheets lag behind their growth"), so this is a dynamic shape, not an
equilibrium: at 1 s it is 0.0609 high (height / size); with the smaller
damping ``--set damping_beta=0.005`` 0.0726, with two quasi-static corrections
per step ``--set equilibrium_iterations=2`` 0.1004.  Either variant folds the
sheet faster than this mesh refines and inverts a wedge before 5 s (2.62 s,
3.42 s).

Run it:  skfgrow run cases/crater.py --out runs/crater
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import basic_shape


def build(**overrides):
    scene = basic_shape("centre", thin=True, **overrides)
    scene.probes["elements"] = lambda sc: sc.state.n_elements
    return scene


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/crater")["measures"])
