"""Arc ridge (thesis 4.1, fig. C1): a band of morphogen across a thick strip grows an arched ridge.

Layout of the thesis code: a 1 x 4 plane (20 x 80 squares), morphogen held on
|y| < 0.1, a band across the middle of the long strip.  The band grows, the
ungrown halves compress it along its length (x), and it arches into one
ridge along the band: an elongated bulge.

Not yet the target shape of issue 3 (curvature across the ridge >= 3x that
along it in the middle): at the default settings the centre region gives
1.86 across vs 2.06 along (1/m) and the crest row 3.0 vs 1.9 -- the ridge is
arched along the band about as strongly as it is curved across it.  Open
target, recorded in tests/test_cases.py.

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
