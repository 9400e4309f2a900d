"""Arc ridge (thesis 4.1, fig. C1): a band of morphogen across a thick strip grows an arched ridge.

Layout of the thesis code: a 1 x 4 plane (20 x 80 squares), morphogen held on
|y| < 0.1, a band across the middle of the long strip.  The band grows, the
ungrown halves compress it along its length (x), and it arches into one
ridge along the band: an elongated bulge.

Not yet the target shape of issue 3 (curvature across the ridge >= 3x that
along it in the middle): at the default settings the centre region gives
1.86 across vs 2.06 along (1/m) and the crest row 3.0 vs 1.9 -- the ridge is
arched along the band about as strongly as it is curved across it.  Open
target, recorded in tests/test_cases.py.  Variants measured (across / along
in the centre disk r < 0.25, then on the crest |y| < 0.05, |x| < 0.25):
thickness 0.05: 0.55, crest 1.13; thickness 0.1 (default): 0.92, crest 1.55;
thickness 0.2: no buckling in 5 s; the crest ratio stays <= 1.71 at every
frame after buckling (t = 3.5 s on); a band along the long axis instead
(|x| < 0.1 of the 1 x 4 strip) buckles into a wavy ridge, 0.66; a narrower
band (diffusion 1e-4 or 0 instead of 1e-3): 0.91 / 0.92, crest 1.74 / 1.75;
E = 1e8: 0.90, crest 1.65; a 4x finer mesh (40 x 160 squares, 12 800
elements, diffusion 0): 0.91, crest 1.60 (its largest crest ratio, 2.16,
just after buckling at t = 3.2 s), so the shape is mesh-converged.  The arch
along the band spans its whole length (1, i.e. 10 thicknesses) while the
section across it cannot be much sharper than a few thicknesses, so at L/t =
10 the ratio 3 looks out of reach of the thesis's layout.  Plate theory says
why: outside the grown band the deflection of a mode cos(k x) obeys
D w'''' = 0 away from the band, so it decays across over the same length
1/k as it varies along, w ~ cos(k x) (1 + k|y|) exp(-k|y|), whose crest
curvature across is k^2 w -- the same as along (ratio 1).  Only membrane
tension in the stretched ungrown halves sharpens the section (measured 1.6
to 2.2 on the crest).  Not the thesis's scene, only to bound the question:
pinning the strip's far ends (y = +-2), so that the band cannot widen in
the plane either, gives 1.06 (crest 1.84).  Nor is it the thesis's damped
dynamics lagging behind the growth: with up to four equilibrium corrections
per step (``--set equilibrium_iterations=4``) the centre gives 1.87 across,
2.12 along (0.88), so the ratio belongs to the equilibrium shape.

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
