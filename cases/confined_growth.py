"""Confined growth (thesis 4.9, fig. 4.9): eight leaflets grow inside a fixed sphere.

Two layers of four flat triangular leaflets (0.05 apart, the upper layer
turned by 45 degrees) lie in a fixed sphere of radius 2; the tips of the
bottom layer are pinned.  Morphogen held at 1.1 on the leaflets' outer edges
diffuses inwards and grows them; they meet the sphere, are deflected along
it, and press on each other.  Thickness 1e-3 (radius : thickness = 2000 : 1,
the thesis's), E = 1e5, contact on (skfgrow/collisions.py: mid-surfaces stay
at least one thickness apart and from the sphere).  ``--set contact=False``
is the thesis's bottom row: no contact, the leaflets pass through each other
and through the sphere.

The run ends at 23 s instead of the thesis's 40 s: on this fixed mesh (8
segments per leaflet side, 512 elements) the leaflets reach the sphere at
about 18 s and, jammed against it and against each other, keep growing
until a wedge inverts at 23.32 s (reported, last good state kept; the
error reads a director leaning 104 deg from its element's normal, element
55; run of 2026-12-25 with the default two BLAS threads; 23.34 s and 99 deg
on 2026-12-24 morning's code, the same element; in both its neighbours'
normals are turned by up to 120 deg: the leaflet creases across one 0.3 m
element).  In
contact the steps keep their motion (40 of 2076 contact steps shortened, the
shortest to 0.046; run of 2026-12-25).  Until the barrier stiffness had its pressing-force floor
(skfgrow/collisions.py) the run went on to 28.9 s, but only because the
leaflets had frozen against their contacts from about 19 s on (steps kept
1e-4 of their motion while the growth went on).  The thesis remeshed this
scene; ``--set adaptive=True`` does too (edges 0.1 to
0.35), but it had refined to 8758 elements by 20 s and took over 20 minutes
for those 20 s on the shared 2 cores.

The mesh does not resolve this shell (docs/method.md, "Does the mesh
resolve the shape?"): at 23 s the surface turns by a median 31 deg across
an edge and the run's summary warns "under-resolved".  A finer fixed mesh
inverts earlier (``--set n=16``, 2048 elements: 16.19 s), and so does the
element without shear stabilisation (``--set
formulation=ans-unstabilised``: 19.71 s): the jammed leaflets crumple at
the element scale on any fixed mesh affordable here.

With two equilibrium corrections per step (``--set
equilibrium_iterations=2``; they pass the CCD) the leaflets do not lag in
the plane (area 17.94 at 14.79 s against 17.97 without) and a wedge inverts
already at 14.79 s, so the case keeps the thesis's dynamics.

Run it:  skfgrow run cases/confined_growth.py --out runs/confined_growth
Parameters: skfgrow/demos.py; override with ``--set key=value``.
"""
from skfgrow.demos import confined_growth

TITLES = ("A", "B", "C", "D")


def build(**overrides):
    return confined_growth(**overrides)


def render_figure(run_dir, path, times=None):
    """Four panels (thesis fig. 4.9 A-D) from the frame series, coloured by morphogen."""
    from skfgrow.render import render_frame_panels
    return render_frame_panels(run_dir, path, TITLES, times=times, scalars="growth",
                               scalar_name="morphogen")
