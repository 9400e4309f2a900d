"""Grooves (thesis 4.1, fig. C2): the arc ridge on a thin strip forms grooves.

Thesis layout: a 1 (x) by 4 (y) thin strip (thickness 1e-4, E = 1e5), growth
morphogen held at 1 on the band |y| < 0.1 across its middle while t < 1 s,
5 s.  The band, held at length 1 along x by the ungrown halves, is
compressed along x and buckles into grooves across it.  The strip starts on
a coarse 10 x 40 grid and refines adaptively in and near the band (edge
lengths in [0.01, 0.1], every 0.25 s; skfgrow/demos.py basic_shape, thin
path).  The history records ``band_extrema``: turning points of the height
along the band's centre line y = 0 (5 % hysteresis) -- a row of grooves --
and ``band_height``, their height range.

The held band is re-evaluated on every new mesh (``source_region``, default
True; docs/method.md, "Held sets through remeshing"): on the coarse start
|y| < 0.1 is a single row of vertices, which the remesher would carry as a
line; re-evaluated, it is the band (template area 0.1996 of 0.2 at 1 s).

Two equilibrium corrections per step (``equilibrium_iterations=2``; docs/
method.md, "Thin sheets lag behind their growth") keep the sheet near its
grown shape.  At 5 s: 7 turning points along the band (three to four longer
grooves), height / size 0.163, 17713 elements, median director tilt 8.6 deg
(261 past 60 deg); 490 s on 2 shared cores; remeshing changed its morphogen
by at most -0.07 % in one remesh.  Before flips and collapses kept the
morphogen's integral (``RemeshConfig.keep_integral``, 2026-12-24; docs/
method.md, "Morphogen through remeshing"; -0.27 % then): 7, 0.162, 17713
elements, 8.6 deg (192).  Measured before the held region
(the row as a flag, ``--set source_region=False``): 7 turning points, 0.149,
13123 elements, 7.2 deg; under the thesis's single damped step (``--set
equilibrium_iterations=0``) the lagging band showed 20 turning points (short
grooves), 0.087, 21892 elements and 13.7 deg.  Which wavelength a growing
band picks depends on how it is driven: the damped dynamics select the fast
short modes.

Run it:  skfgrow run cases/grooves.py --out runs/grooves
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
import numpy as np

from skfgrow.demos import basic_shape
from skfgrow.measures import count_extrema


def band_profile(scene, threshold=0.05):
    """``(extrema, height)`` of the height along the rest line y = 0: turning
    points with hysteresis ``threshold`` times the height range, and that
    range (``(0, 0.0)`` for a flat line)."""
    s = scene.state
    rest = scene.origin
    on = np.flatnonzero(np.abs(rest[:, 1]) <= 1e-9)
    z = s.world[0][on[np.argsort(rest[on, 0], kind="stable")], 2]
    height = float(np.ptp(z))
    return (count_extrema(z, threshold * height), height) if height > 0 else (0, 0.0)


def build(**overrides):
    scene = basic_shape("strip", thin=True, **overrides)
    scene.probes.update({"band_extrema": lambda sc: band_profile(sc)[0],
                         "band_height": lambda sc: band_profile(sc)[1],
                         "elements": lambda sc: sc.state.n_elements})
    return scene


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/grooves")["measures"])
