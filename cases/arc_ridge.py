"""Arc ridge (thesis 4.1, fig. C1): a band of morphogen across a thick strip grows an arched ridge.

Layout of the thesis code: a 1 x 4 plane (20 x 80 squares), morphogen held on
|y| < 0.1, a band across the middle of the long strip.  The band grows, the
ungrown halves compress it along its length (x), and it arches into one
ridge along the band: an elongated bulge.

Not the target shape of issue 3 (curvature across the ridge >= 3x that
along it in the middle): at the default settings the centre disk (r < 0.25)
gives 1.73 across vs 1.88 along (1/m) on the mid-surface, a ratio of 0.917
(summary.json since 2026-12-24; the front face, which the figures below were
measured on, gives 1.86 / 2.06 = 0.90; the fold variant 4.15 instead of 4.81),
and the crest
(|y| < 0.05, |x| < 0.25) 1.56 -- the ridge arches along the band about as
strongly as it is curved across it.  Open target, recorded in
tests/test_cases.py.  **The independent oracle says why**: the first buckling
mode of a Foppl-von Karman plate under the growth this run absorbs
(skfgrow/buckling.py: Kirchhoff plate on scikit-fem's Morley element, no code
shared with the solid-shell) has the ratio 0.935 in the centre and 1.55 on
the crest (80 x 320 mesh; a Mindlin plate, with transverse shear: 0.91 and
1.70; docs/verification.md section 9, tests/test_buckling.py).  The mode does not depend on E or the thickness,
only on the layout, so at the onset no material changes it; after the onset
the measured variants below move the ratio down (a thinner sheet buckles
earlier and grows further past its onset), not up.  The nonlinear
Foppl-von Karman plate (skfgrow/fvk.py) says the same past the onset: under
this run's growth profile on a thin sheet (L/t = 100, 40 x 160 squares) its
centre ratio falls from 0.94 at the onset to about 0.7 from twice the onset
growth to six times it, and its crest ratio stays between 1.4 and 1.8
(docs/verification.md section 10).  Both models on one mesh (the band holding
its growth, L/t = 100, 40 x 160 squares): solid-shell 0.80, FvK 0.74 at 1.6
times the onset, 0.71 and 0.65 at 4 times it, heights within 6 % from twice
the onset on (benchmarks/postbuckling.py).
Variants measured with the solid-shell (centre, then crest): thickness 0.05:
0.55, crest 1.13; thickness 0.2: no buckling in 5 s; the crest ratio stays
<= 1.71 at every frame after buckling (t = 3.5 s on); a band along the long
axis instead (|x| < 0.1 of the 1 x 4 strip) buckles into a wavy ridge, 0.66;
a narrower band (diffusion 1e-4 or 0 instead of 1e-3): 0.91 / 0.92, crest
1.74 / 1.75; the diffusion's mixed Voronoi mass instead of the thesis's
lumped thirds (``--set diffusion_mass=mixed``: no vertex checkerboard in the
morphogen): 0.90 (1.86 across, 2.06 along); E = 1e8: 0.90, crest 1.65; a 4x finer mesh (40 x 160 squares,
12 800 elements, diffusion 0): 0.91, crest 1.60 (its largest crest ratio,
2.16, just after buckling at t = 3.2 s), so the shape is mesh-converged; the
band's source resolved (the dose check flags +6.1 % on the default mesh and
names ``--set diffusion_refinement=1``): on the mid-surface 0.928 with one
refinement of the diffusion, 0.934 with two (height / size 0.322, 0.328
against 0.319), next to the buckling mode's 0.935; the band producing
morphogen instead of held (``--set source_rate=2``, MorphogenSource
``production``: dose 0.144 against the hold's 0.098, the same on every mesh):
1.08 (2.16 across, 2.01 along), height / size 0.72.
Plate theory in one line: outside the grown band a mode cos(k x) obeys
D w'''' = 0, so it decays across over the same length 1/k as it varies
along, w ~ cos(k x) (1 + k|y|) exp(-k|y|), whose crest curvature across is
k^2 w -- the same as along; only the membrane tension of the stretched
ungrown halves sharpens the section (the oracle's 1.55 on the crest).  Not
the thesis's scene, only to bound the question: pinning the strip's far ends
(y = +-2) gives 1.06 (crest 1.84).  Nor is it the thesis's damped dynamics
lagging behind the growth: with up to four equilibrium corrections per step
(``--set equilibrium_iterations=4``) the centre gives 1.87 across, 2.12 along
(0.88).  A later version of this demo in the thesis code (a 1 x 1 sheet,
E = 1e7, source value 2) gives 1.05 at 5 s.

What does make the 3x ridge is a fold, not a finer solver: a second
morphogen on the same band that grows through the thickness (bend subtype)
across the band (``--set bend_gain=0.6``; not a thesis set-up, see
:func:`skfgrow.demos.basic_shape`) curls the band about its length and
flattens its arch.  Centre ratio at 20 x 80 squares: gain 0.3: 1.64,
0.45: 2.54, 0.6: 4.81 (3.91 across, 0.81 along), 1.0: 21.8; on 10 x 40
squares 1.59 / 4.88 / 18.5 for 0.3 / 0.6 / 1.0 (tests/test_cases.py).
The fold is a crest between flanks that bend back, not a hinge: on its own,
the bend growth the fold variant absorbs would fold a free band by 87 deg
(the oracle of skfgrow.verification.folded_band); with the band's stretch
growth the halves turn by 16 deg in all (20 x 80).  The fold variant lags
behind its growth under the thesis's dynamics: with up to four equilibrium
corrections per step (``--set equilibrium_iterations=4``) its centre ratio
on 10 x 40 squares is 6.10 (4.31 across, 0.71 along) instead of 4.88.

Run it:  skfgrow run cases/arc_ridge.py --out runs/arc_ridge
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import basic_shape

#: runs shown next to the default on the docs page (benchmarks/cases.py)
VARIANT_RUNS = {"fold": ({"bend_gain": 0.6}, "a second morphogen on the band bends it through the "
                         "thickness across the band (gain 0.6): a sharp ridge, ratio >= 3 in the centre")}


def build(**overrides):
    return basic_shape("strip", thin=False, **overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/arc_ridge")["measures"])
