"""Ripple bouquet (thesis 4.8, fig. 4.8): five nested perforated caps ripple into each other.

Five spherical caps (radii 1, 1.33, ..., 2.33; polar angles 20 to 60
degrees, i.e. a hole at the pole), thickness 1e-3 (radius : thickness about
2000 : 1, the thesis's ratio), E = 1e5 (the thesis code; its text says
1e7).  Morphogen is held at 0.5 on both rims of every layer and diffuses;
the rims grow, ripple, and from about 15 s on the ripples of neighbouring
layers touch.  With contact (the default; skfgrow/collisions.py) the layers
stay at least one thickness apart; ``--set contact=False`` is the thesis's
bottom row, where they pass through each other.

The run ends at 22 s instead of the thesis's 25 s: on this fixed mesh (8
rings per cap, 1650 elements) a wedge of the inner layer, halfway between
its rims (polar angle 35 deg), inverts at 22.27 s, when the rims' edges
have grown 2.3-fold (median): the error reads its director leaning 101 deg
from its normal, a ripple creased across one element (reported, last good
state kept; run of 2026-12-25 to 23 s, element 78; with the code of
2026-12-24 morning 22.24 s and 93 deg).  The thesis remeshed this scene.  (An earlier contact pass,
without the barrier stiffness's pressing-force floor and the re-solve of
steps the CCD cuts, saw a rim wedge invert at 21.34 s; the run ended at
21 s.)

The mesh does not resolve this shell (docs/method.md, "Does the mesh
resolve the shape?"): at 22 s the surface turns by a median 27 deg across
an edge and the run's summary warns "under-resolved".  The ripples of a
sheet this thin are shorter than the elements, so a finer fixed mesh does
not help: on 12 rings (3840 elements) a wedge inverts already at 14.77 s;
the element without shear stabilisation (``--set
formulation=ans-unstabilised``) inverts at 18.81 s.  The end is the
element-scale crumpling, not the time step or the element.

With two equilibrium corrections per step (``--set
equilibrium_iterations=2``; they pass the CCD) the bouquet inverts sooner: a
wedge inverts at 10.69 s (re-run 2026-12-25: 1096 corrections, none dropped,
33 cut by the CCD), so the case keeps the thesis's dynamics.  Before
2026-12-25 the solvers' singular-factor test compared the smallest pivot with
the largest, a ratio that follows the scaling of the unknowns; it refused
every correction's matrix from 10.28 s on (dropped), and that run went on to
11.03 s (area 55.0 there against 54.5 without corrections).

Run it:  skfgrow run cases/ripple_bouquet.py --out runs/ripple_bouquet
Parameters: skfgrow/demos.py; override with ``--set key=value``.
"""
from pathlib import Path

from skfgrow.demos import ripple_bouquet

TITLES = ("A", "B", "C", "D")


def build(**overrides):
    return ripple_bouquet(**overrides)


def render_figure(run_dir, path, times=None):
    """Four panels (thesis fig. 4.8 A-D): the far half (y > 0) seen from -y, coloured by height."""
    from skfgrow.io import read_pvd
    from skfgrow.render import render_frame_panels
    if times is None:
        last = read_pvd(Path(run_dir) / "frame.pvd")[-1][0]
        times = (0.0, 0.4 * last, 0.75 * last, last)
    return render_frame_panels(run_dir, path, TITLES, times=times, scalars="height", camera="side",
                               keep=lambda k, template, tri: template[tri].mean(axis=1)[:, 1] > 0)
