"""Petal: a scene of your own, from a mesh file (the tutorial of docs/your_scene.md).

Not a thesis demo: this script shows how to build a scene from your own
surface mesh and your own morphogen pattern with the public API, and it is
the tutorial's worked example.  The petal (cases/data/petal.obj, 1 m long
along x from its base at x = 0, 0.6 m wide; any mesh file meshio reads will
do: ``--set mesh=my_leaf.ply``) is held at its base and grows by two
morphogens:

- ``elongation`` (PAR along the petal's axis x, stretch): produced in the
  basal quarter (x < 0.25 m) at ``base_rate`` per unit area and second, it
  diffuses towards the tip; the base lengthens along the axis (by 5 % where
  most was absorbed, the axis by 3.4 % at 5 s);
- ``margin`` (ISO, stretch): produced along the distal margin (within
  ``margin_band`` of the outline, :func:`skfgrow.scene.boundary_band`, and
  x > 0.4 m) at ``margin_rate``: the rim grows (by up to 24 % at 5 s) more
  than the blade inside it, which can only follow by curving with negative
  Gaussian curvature -- the distal half buckles into a saddle whose margin
  waves up and down, as the thesis's saddle does on a square (-0.235 rad in
  the centre, height / size 0.41 at 5 s on 864 elements, 18 s of wall time;
  a thinner petal, ``--set thickness=0.005``, waves more often).

Both sources *produce* their morphogen at a rate (``MorphogenSource(...,
production=True)``), so the amount released does not depend on the mesh
(the run's source-dose check: within 0.004 % on the mesh split in four).  Without
pins and sources, ``bath`` > 0 fills the petal with elongation morphogen at
that concentration instead: the growth is then uniform and compatible, and
the petal must stretch along x by exactly ``prod_k (1 + gain a (1 - a)**k
bath)``; tests/test_petal.py checks it to 1e-9 with equilibrium corrections
(``--set bath=5 --set equilibrium_iterations=3``), a check to run on a mesh
of your own.

Run it:  skfgrow run cases/petal.py --out runs/petal
Options: ``skfgrow options cases/petal.py``.
"""
from pathlib import Path

from skfgrow import LinearElastic, Shell
from skfgrow.demos import THESIS_DEFAULTS, CaseOptions
from skfgrow.growth import Species
from skfgrow.io import read_surface
from skfgrow.scene import MorphogenSource, Scene, boundary_band

MESH = Path(__file__).with_name("data") / "petal.obj"


def build(**overrides):
    o = CaseOptions(overrides, "petal")
    points, triangles = read_surface(o.pop("mesh", str(MESH)), scale=o.pop("scale", 1.0))
    shell = Shell.from_surface(points, triangles, o.pop("thickness", 0.01))
    material = LinearElastic(o.pop("E", 1e5), THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    a = o.pop("absorption", THESIS_DEFAULTS["absorption"])
    gain = o.pop("gain", 1.0)
    diffusion = o.pop("diffusion", 1e-3)
    species = [Species("elongation", diffusion, growth="PAR", absorption=a, gain=gain),
               Species("margin", diffusion, growth="ISO", absorption=a, gain=gain)]
    bath = o.pop("bath", 0.0)
    base_rate, margin_rate = o.pop("base_rate", 0.05), o.pop("margin_rate", 0.3)
    template = shell.front             # regions see template points: Scene.origin, the initial front
    rim = boundary_band(template, triangles, o.pop("margin_band", 0.05))

    def base(X):                       # (k, 3) template points [m] -> (k,) bool
        return X[:, 0] < 0.25

    def margin(X):
        return rim(X) & (X[:, 0] > 0.4)

    sources = [] if bath else [
        MorphogenSource(base(template), {"elongation": base_rate}, region=base, production=True),
        MorphogenSource(margin(template), {"margin": margin_rate}, region=margin, production=True)]
    pin_length = o.pop("pin_length", 0.02)
    pinned = None if bath else points[:, 0] < pin_length
    imperfection = o.pop("imperfection", 1e-4)
    config = o.config(dt=THESIS_DEFAULTS["dt"], end_time=5.0, output_interval=0.25,
                      damping_alpha=THESIS_DEFAULTS["damping_alpha"],
                      damping_beta=THESIS_DEFAULTS["damping_beta"])
    return Scene(shell, material, species, sources=sources, pinned=pinned,
                 initial={"elongation": bath} if bath else None, polarity=(1.0, 0.0, 0.0),
                 config=config, imperfection=imperfection, name="petal", options=o.used)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/petal")["measures"])
