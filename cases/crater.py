"""Crater (thesis 4.1, fig. A2): the bulge on a thin sheet (L/t = 1e4) forms a steep crater.

Thin sheet (thickness 1e-4, E = 1e5), growth morphogen held at 1 on r < 0.2
while t < 1 s, 5 s.  It starts on a coarse 10 x 10 grid and refines
adaptively (edge lengths in [0.01, 0.1], every 0.25 s; skfgrow/demos.py
basic_shape, thin path), first where the grown disk is compressed, then
where it buckles.  The summary's ``gaussian_curvature_centre`` (integrated
angle defect over r < 0.25) is positive: a dome-like crater (theorema
egregium); the history records the element count.

The held disk is re-evaluated on every new mesh (``source_region``, default
True; docs/method.md, "Held sets through remeshing"): as a flag carried by the
remesher the 11 vertices of the coarse start held only 0.060 of template
area at 1 s instead of the disk's 0.126.

Two equilibrium corrections per step (Newton steps with a line search,
``equilibrium_iterations=2``; docs/method.md, "Thin sheets lag behind their
growth") keep the sheet near its grown shape; under the thesis's single damped
step (``--set equilibrium_iterations=0``) it lags far behind its growth: at
1 s 0.0546 high (height / size) against 0.1218 with two corrections.  At 5 s
with the corrections: 0.278 high, centre Gaussian curvature 3.68 rad, 13 925
elements, rest directors tilted by a median 9.9 deg (308 past 60 deg: the
folds of the crater wall are still sharper than its mesh, see the warning
below); 517 s on 2 shared cores; remeshing changed its morphogen by at most
+0.12 % in one remesh.  Before flips and collapses kept the morphogen's
integral (``RemeshConfig.keep_integral``, 2026-12-24; docs/method.md,
"Morphogen through remeshing"): 0.294 high, 3.70 rad (3.76 with the vertex
mean as the centre), 12 769 elements, 10.2 deg (298): the remesher's choices
alone move this unconverged crater by 5 % in height.  Measured before the held region (with the
flag, ``--set source_region=False``): at 1 s 0.0609 / 0.1095 without / with
the corrections (0.1051 / 0.1056 with up to four / eight); at 5 s the
thesis's dynamics 0.169 high, 1.58 rad, 18270 elements, 20.7 deg (386 past
60 deg), the corrections 0.239, 2.05 rad, 9224 elements, 8.8 deg (173).

Not mesh-converged, and a finer mesh fails sooner (measured 2026-12-24):
with edges in [0.005, 0.05] from a 20-square start the crater is 0.173 high
(2.12 rad, 22 179 elements) at 2.34 s, where a fold inverts a wedge (a
director 101 deg past its normal), against 0.2015 (2.02 rad, 12 626 elements)
at 2.3 s at the defaults: 14 % apart in height.  Its source is resolved
(absorbed dose at 1.5 s 0.02273 here, 0.02318 with edges up to 0.025 from a
40-square start: +2.0 %; 0.02309 with ``--set diffusion_refinement=1``,
the refined field carried through every remesh), so the difference is the
thin sheet's buckling, which folds at the scale of the finer mesh, as the
resolution warning says.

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
