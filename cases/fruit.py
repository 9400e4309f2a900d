"""Fruit-like shape (thesis 4.4, fig. 4.4): a thick spherical shell grown
everywhere widens at its equator and develops two polar navels.

Thesis code values (shared/reference/original-code-notes.md, "Demo scenes"):
icosphere of radius 0.5 with 4 subdivisions (5120 faces), thickness 0.1
(thickness : radius = 1 : 5), E = 1e5 (the text says 1e6), morphogen held at
0.5 on every node for the whole run, remeshing every 0.25 s with edge lengths
in [0.05, 5], 20 s, dt 0.01 s.  Changed here: 3 subdivisions (1280 faces)
(the 5120-face start cost 0.65 s per step before any refinement, 22 min for
the run), and the run ends at 19 s instead of 20 s.  Between 17 and 18 s
the over-long equator snaps through, the mesh grows from 4k to 17k
elements and the shell folds onto itself, so the case has contact on (the
thesis's collision pass, 3.9): the fold becomes a deep navel whose walls
touch as solids instead of passing through each other (on the world
mid-surface, as summary and history measure it; run of 2026-12-25 with the
default two BLAS threads on 2 CPUs: navel depth 0.0093 at 16.5 s, 0.30 at
18 s, 0.42 at 19 s; axes ratio 2.05, 1.61, 1.20; 200 steps in contact, one
cut short by the CCD, to 0.98 of its motion; 17 092 elements, 24 of them
with a director more than 60 deg from their normal, up to 89; 526 s wall).
The fold after the snap-through has no oracle and its path moves with
round-off: the same code under OPENBLAS_NUM_THREADS=1 (docs/method.md,
"Reproducing a run bit for bit") gives navel depth 0.010, 0.14, 0.35 and
axes ratio 2.05, 1.77, 0.90 (16 880 elements, none past 60 deg; the run
this page showed before, 347 s wall on 2026-12-24), identical before the
snap-through to three digits; the run of 2026-12-18 agreed
with that one to three digits up to 16.5 s but reached a front-face navel
depth of 0.42 at 18 s and 0.52 at 19 s (axes ratio 0.416; 17 306
elements), where the one-thread run has 0.14 and 0.35 on its front face.  Once the
walls touch, each remesh holds the faces around the contact pairs as they
are and adapts the rest (4 such remeshes).  Before it could, the remesher's
first attempt brought elements too close and the whole remesh was undone,
which froze the mesh at 14886 elements from 17.6 s on; on 2026-12-18 the
shape at 19 s differed by 1 % from the holding remesh's (navel depth 0.516
both ways, axes ratio 0.416 against 0.420).  The shell is thick (0.1)
against its refined elements (size_min 0.05), so the contact acts on the
front and back faces (skfgrow/collisions.py), held 0.005 apart (0.1 of
size_min).  Pressed on by the growing shell, a wedge in the fold inverted
(2026-12-18) at 19.10 s (GrowthError, last good state kept; 19.12 s on the frozen mesh;
measured there also with the barrier's reference gap at 0.03 instead of
0.1 of the activation: 19.19 s).  The error says why: the director at one
vertex of the crease leans 78 deg from the element's normal, on a wedge 4
times taller (0.1) than its shortest edge (0.025); with dt halved the same
element inverts at 19.11 s, so it is the fold's geometry, not the step
(the element lies in the held contact zone, so remeshing does not touch it).
Before the barrier stiffness had its pressing-force floor the run reached
20 s, with 230 steps cut short by the CCD (to 0.002 of their motion at
worst): the fold was partly frozen against its contact, not at rest.
Without contact (``--set contact=False``) the shell passes through itself
and at t = 18.03 s a rest wedge inverts; it ran to 17 s only until contact
existed (237 s wall, 1280 -> 4002 elements, axes ratio 1.71 at 17 s).  With
a mid-surface contact at the same distance (``CollisionConfig(surface=
"mid")``) the walls' solids could overlap by 95 % of the thickness (a deeper
navel, depth 0.33 at 20 s).  An earlier version of the code happened to
reach 20 s without contact (axes ratio 0.13, "the rim rises above the
poles"); max_passes 6 or 3 fails at the same step.

Mesh sensitivity (no oracle exists for the shape after the snap-through;
measured 2026-12-18 on the front face), at 19 s for size_min 0.1 / 0.05 (default) / 0.035: navel depth 0.066 /
0.516 / 0.517, axes ratio 0.67 / 0.416 / 0.392 (4.7k / 17.3k / 19.2k
elements; 411 s wall for 0.035).  The default's deep navel holds on the
finer mesh; at 0.1 (edges as long as the thickness, contact distance
0.01) the equator snaps through later (18-18.5 s against 17.3-17.6 s) and
folds far less, though that run reaches the thesis's 20 s (4800
elements, 181 s; navel depth 0.048, axes ratio 0.52).  Before the
snap-through all three agree (16.5 s: navel depth 0.0091 / 0.0099 /
0.0100, axes ratio 1.63 / 1.66 / 1.66).

Why anisotropic growth.  Isotropic in-plane growth of a closed sphere with
plastic embedding is a pure similarity: the grown rest shape is a larger
sphere, there is no residual stress and no shape change (tested).  The
thesis's code converted each absorbed unit into PAR and PER growth along the
frame ``[polDir, n x polDir, n]`` with the global ``polDir = (0, 1, 0)`` NOT
projected onto the surface.  At polar angle ``theta`` from the y axis that is
in-plane growth ``sin^2(theta)`` times isotropic plus thickness and
through-thickness shear growth: what breaks the symmetry is the polar axis y.
Reproducing that literally (``growth="ISO", profile="sin2"``: isotropic growth
weighted by sin^2 theta) gives an oblate ellipsoid without navels (measured:
axes ratio 0.85, pole still the highest point at t = 16 s).  Type PER with the
thesis's polarity (0, 1, 0), projected onto the surface
(:func:`skfgrow.growth.growth_frames`), i.e. growth along the circles of
latitude only, gives the thesis's picture: each circle of latitude lengthens
by (1 + g) while the meridians keep their length.  That target metric keeps
the Gaussian curvature 1/R^2 but has no embedding as a surface of revolution
near the poles (|dr/ds| = (1 + g) cos(s/R) > 1), so the equator bulges, the
poles flatten and then sink in: an oblate ellipsoid with two polar navels on
the y axis.  Measured on the default run (summary.json history, world
mid-surface): principal axes ratio 0.15 at 2 s, 1.05 at 10 s, 1.98 at 16 s
(a thick disc); navel depth 0.003 at 10 s, 0.009 (2 % of the radius) at
16 s.  Then the over-long equator buckles out of plane (the
thesis's "bulges form when grown further"), which needs contact (see
above).  PAR would lengthen the
meridians instead (prolate, lemon-like).  At the poles the projected
polarity degenerates; growth_frames falls back to a fixed tangent direction
there (one element ring; no tangent field on a sphere is continuous).

Every node is a source, so every vertex carries the source flag and the
remesher never removes one: it only refines.

Run it:  skfgrow run cases/fruit.py --out runs/fruit
"""
from pathlib import Path

import numpy as np

from skfgrow import mesh as meshes
from skfgrow.demos import CaseOptions, THESIS_DEFAULTS
from skfgrow.growth import Species
from skfgrow.measures import navel_depth, principal_axes_ratio
from skfgrow.remesh import RemeshConfig
from skfgrow.scene import MorphogenSource, Scene
from skfgrow.shell.geometry import Shell
from skfgrow.shell.material import LinearElastic

__all__ = ["build"]


def build(**overrides):
    """The scene; overrides: ``subdivisions``, ``radius``, ``thickness``, ``E``,
    ``growth`` (``"PER"`` default, ``"PAR"`` or ``"ISO"``), ``profile``
    (``"uniform"`` default or ``"sin2"``: source value times sin^2 of the polar
    angle about y, held on ``bands`` bands), ``diffusion``, ``source_value``,
    ``size_min``, ``size_max``, ``remesh`` (False = no remeshing), ``contact``
    (default True: contact on, skfgrow/collisions.py) and any :class:`SceneConfig` field."""
    overrides = CaseOptions(overrides, "fruit")
    sub = int(overrides.pop("subdivisions", 3))
    radius = float(overrides.pop("radius", 0.5))
    thickness = float(overrides.pop("thickness", 0.1))
    E = float(overrides.pop("E", 1e5))
    growth = str(overrides.pop("growth", "PER"))
    value = float(overrides.pop("source_value", 0.5))
    size_min = float(overrides.pop("size_min", 0.05))
    size_max = float(overrides.pop("size_max", 5.0))
    remesh = overrides.pop("remesh", True)
    profile = str(overrides.pop("profile", "uniform"))
    bands = int(overrides.pop("bands", 20))
    D = float(overrides.pop("diffusion", 0.0))
    if overrides.pop("contact", True):
        from skfgrow.collisions import CollisionConfig
        overrides.setdefault("collisions", CollisionConfig())
    if profile not in ("uniform", "sin2"):
        raise ValueError(f"fruit: profile must be 'uniform' or 'sin2', got {profile!r}")
    p, t = meshes.icosphere(radius, sub)
    shell = Shell.from_surface(p, t, thickness, surface="front")
    mat = LinearElastic(E, THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    species = [Species("growth", D, growth=growth, subtype="stretch",
                       absorption=THESIS_DEFAULTS["absorption"])]
    cfg = dict(dt=THESIS_DEFAULTS["dt"], end_time=19.0, damping_alpha=THESIS_DEFAULTS["damping_alpha"],
               damping_beta=THESIS_DEFAULTS["damping_beta"], remesh_interval=0.25,
               remesh=RemeshConfig(size_min=size_min, size_max=size_max) if remesh else None)
    if profile == "uniform":
        sources = [MorphogenSource(np.ones(len(p), bool), {"growth": value})]
    else:
        # value * sin^2(theta) about the y axis, held on bands of equal rounded
        # value (sources are masks with one value each)
        w = np.round(bands * (1.0 - (p[:, 1] / np.linalg.norm(p, axis=1)) ** 2)) / bands
        sources = [MorphogenSource(w == v, {"growth": value * v}) for v in np.unique(w)]
    scene = Scene(shell, mat, species, sources=sources,
                  polarity=(0.0, 1.0, 0.0), config=overrides.config(**cfg), name="fruit",
                  options=overrides.used)
    scene.measure_options = {"kind": "closed"}
    # shape history in summary.json["history"]: flattening and navel depth about y, on the
    # world mid-surface as the summary's measures
    scene.probes.update({
        "principal_axes_ratio": lambda sc: principal_axes_ratio(sc.state.world_mid, sc.state.triangles),
        "navel_depth": lambda sc: navel_depth(sc.state.world_mid, axis=1),
        "elements": lambda sc: sc.state.n_elements,
    })
    return scene


def render_figure(run_dir, png):
    """The last frame whole and cut open at x = 0 (the navel's touching walls), coloured by y."""
    import meshio

    from skfgrow.io import read_pvd
    from skfgrow.render import render_panels

    t, frame = read_pvd(Path(run_dir) / "frame.pvd")[-1]
    m = meshio.read(frame)
    p, tri = m.points, m.cells_dict["triangle"]
    half = tri[p[tri].mean(axis=1)[:, 0] < 0.0]
    return render_panels([(p, tri, p[:, 1], f"fruit, t = {t:g} s"),
                          (p, half, p[:, 1], "the same, cut open at x = 0")], png, shape=(1, 2),
                         panel_size=(500, 500), camera="iso", scalar_name="y")


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/fruit")["measures"])
