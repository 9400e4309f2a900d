"""Petal: a scene of your own, from a mesh file (the tutorial of docs/your_scene.md).

Not a thesis demo: this script shows how to build a scene from your own
surface mesh and your own morphogen pattern with the public API, and it is
the tutorial's worked example.  The petal (cases/data/petal.obj, 1 m long
along x from its base at x = 0, 0.55 m wide; any mesh file meshio reads will
do: ``--set mesh=my_leaf.ply``, its axis along x, its base at the smallest x)
is held at its base and grows by two morphogens.  Every length defaults to
a fraction of the sheet's extent L along x (thickness L/100, the basal
``base_length`` L/4, ``margin_band`` L/20, ``pin_length`` L/50, D = 1e-3 L^2
per second), so a mesh of another size gets the same scene:

- ``elongation`` (PAR along the petal's axis x, stretch): produced in the
  basal quarter (``base_length``) at ``base_rate`` per unit area and second, it
  diffuses towards the tip; the base lengthens along the axis (by 5 % where
  most was absorbed, the axis by 3.5 % at 5 s);
- ``margin`` (ISO, stretch): produced along the distal margin (within
  ``margin_band`` of the outline, :func:`skfgrow.scene.boundary_band`, and
  farther than ``margin_from`` = 0.4 L from the base) at ``margin_rate``:
  the rim grows (by up to 24 % at 5 s) more than the blade inside it, which
  can only follow by curving with negative Gaussian curvature -- the distal
  half buckles into a saddle whose margin waves up and down, as the thesis's
  saddle does on a square (-0.267 rad in the centre, height / size 0.74 at
  5 s on 864 elements, 37-46 s of wall time on 2 cores; half the thickness,
  ``--set thickness=0.005``, gives the same saddle, 0.74 and -0.220 rad).
  Not mesh-converged: the same map with 24 rings (3456 elements) gives 0.7815
  and -0.245 rad, 4.8 % taller (docs/your_scene.md, "Is the mesh fine
  enough?").

Each step makes two Newton corrections (``equilibrium_iterations=2``), so the
shape at each time is the equilibrium of the growth so far (four change the
height by 0.1 %) and does not depend on the unit the mesh was drawn in: the
same petal scaled to 3 cm (``--set scale=0.03``) takes the same shape,
height / size 0.7438 against 0.7439.  The thesis's single damped step
(``--set equilibrium_iterations=0``, 15 s) lags behind its growth, 0.41 at
5 s, and by how much depends on the absolute size, through the damping and
the density, which have units: 0.61 for the 3-cm petal.

Both sources *produce* their morphogen at a rate (``MorphogenSource(...,
production=True)``), so the amount released does not depend on the mesh
(the run's source-dose check: within 0.03 % on the mesh split in four).
Without pins and sources, ``bath`` > 0 fills the petal with elongation
morphogen at that concentration instead: the growth is then uniform and compatible, and
the petal must stretch along x by exactly ``prod_k (1 + gain a (1 - a)**k
bath)``; tests/test_petal.py checks it to 1e-9 with equilibrium corrections
(``--set bath=5 --set equilibrium_iterations=3``), a check to run on a mesh
of your own.

``--set size_min=0.01`` remeshes adaptively every 0.25 s (edges 0.01 to
``size_max`` = 0.035 L, about the shipped mesh's median edge), refining where
the sheet bends: 1876 elements at 5 s, height / size 0.7703 and -0.266 rad,
125 s (docs/your_scene.md).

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
    points, triangles = read_surface(o.pop("mesh", str(MESH)), scale=o.pop("scale", 1.0),
                                     orient=o.pop("orient", False))
    # lengths default to fractions of the sheet's extent along x, its axis (1 m for
    # the shipped petal), so that a mesh of any size gets the same scene
    base_x = float(points[:, 0].min())
    length = float(points[:, 0].max()) - base_x
    thickness = o.pop("thickness", 0.01 * length)
    shell = Shell.from_surface(points, triangles, thickness)
    material = LinearElastic(o.pop("E", 1e5), THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    a = o.pop("absorption", THESIS_DEFAULTS["absorption"])
    gain = o.pop("gain", 1.0)
    diffusion = o.pop("diffusion", 1e-3 * length ** 2)          # [m^2/s]
    species = [Species("elongation", diffusion, growth="PAR", absorption=a, gain=gain),
               Species("margin", diffusion, growth="ISO", absorption=a, gain=gain)]
    bath = o.pop("bath", 0.0)
    base_rate, margin_rate = o.pop("base_rate", 0.05), o.pop("margin_rate", 0.3)
    base_length = o.pop("base_length", 0.25 * length)           # [m] from the base
    margin_from = o.pop("margin_from", 0.4 * length)
    template = shell.front             # regions see template points: Scene.origin, the initial front
    rim = boundary_band(template, triangles, o.pop("margin_band", 0.05 * length))

    def base(X):                       # (k, 3) template points [m] -> (k,) bool
        return X[:, 0] - base_x < base_length

    def margin(X):
        return rim(X) & (X[:, 0] - base_x > margin_from)

    sources = [] if bath else [
        MorphogenSource(base(template), {"elongation": base_rate}, region=base, production=True),
        MorphogenSource(margin(template), {"margin": margin_rate}, region=margin, production=True)]
    pin_length = o.pop("pin_length", 0.02 * length)
    pinned = None if bath else points[:, 0] - base_x < pin_length
    imperfection = o.pop("imperfection", 0.01 * thickness)
    # adaptive remeshing (thesis 3.8) when size_min > 0: edges between size_min
    # and size_max [m], refined where the sheet bends and strains
    size_min, size_max = o.pop("size_min", 0.0), o.pop("size_max", 0.035 * length)
    if size_min > 0:
        from skfgrow.remesh import RemeshConfig
        o.setdefault("remesh", RemeshConfig(size_min=size_min, size_max=size_max))
    # two Newton corrections per step: the shape at each time is the equilibrium of
    # the growth so far, and does not depend on the unit the mesh was drawn in (the
    # thesis's damped step, equilibrium_iterations=0, lags, by how much depends on it)
    config = o.config(dt=THESIS_DEFAULTS["dt"], end_time=5.0, output_interval=0.25,
                      damping_alpha=THESIS_DEFAULTS["damping_alpha"],
                      damping_beta=THESIS_DEFAULTS["damping_beta"], equilibrium_iterations=2)
    return Scene(shell, material, species, sources=sources, pinned=pinned,
                 initial={"elongation": bath} if bath else None, polarity=(1.0, 0.0, 0.0),
                 config=config, imperfection=imperfection, name="petal", options=o.used)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/petal")["measures"])
