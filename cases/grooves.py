"""Grooves (thesis 4.1, fig. C2): the arc ridge on a thin strip forms grooves.

On its fixed 20 x 20 mesh this thin sheet (L/t = 1e4) is under-resolved: its
wrinkle wavelength is far below the element size, so it folds at the grid
scale (see the picture).  Adaptive remeshing (issue 4) is what this case needs.

Run it:  skfgrow run cases/grooves.py --out runs/grooves
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import basic_shape


def build(**overrides):
    return basic_shape("strip", thin=True, **overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/grooves")["measures"])
