"""Delicate wrinkle pattern (thesis 4.3, fig. 4.3): a very thin, very soft sheet
grown in its centre wrinkles finely while the remesher refines the centre only.

Thesis code values (shared/reference/original-code-notes.md, "Demo scenes"):
1 x 1 sheet of 10 x 10 squares (200 elements), thickness 1e-4 (L/t = 1e4),
E = 100, growth morphogen held at 1.5 on r < 0.2 while t < 2 s, remeshing
every 0.25 s with edge lengths in [0.01, 0.1], 3 s, dt 0.01 s.  The diffusion
coefficient (1e-3, the basic shapes' value) is not given by the thesis.

One deliberate change: size_min = 0.005 instead of the thesis's 0.01.  With
0.01 the run stops at t = 2.84 s with an inverted wedge (GrowthError, the
last good state kept): not the remesher (it refuses operations that would
create invalid wedges; the failing step is a growth step) nor the time step
(dt 0.005 fails at the same element and time).  The smallest wedge Jacobian
cosine (director against facet, skfgrow.remesh.operations.wedge_cosine)
falls steadily once the sheet buckles, 0.5 at 1 s, 0.08 at 1.7 s, 0.01 at
2.2 s, also on a fixed 40 x 40 mesh without remeshing (0.14 at 2 s): at
L/t = 1e4 the natural wrinkle wavelength (a few mm) is below 0.01, the sheet
folds at the element scale and the directors lag behind the folds until a
wedge inverts.  Resolving the folds (0.005) removes the failure.  Turning
the rest directors toward the vertex normals after each embedding step (a
plastic relaxation of the transverse shear, tried at 10 % per step) made it
worse: an inverted wedge at t = 1.5 s.  ``--set size_min=0.01`` reproduces
the failure.

Plastic-strain metric s_max = 0.001 (RemeshConfig.refine_plastic; the thesis
text's 1.0 never refines here, its code's compression weight was 0.01): the
target edge is s_max / |residual strain|, so the compressed centre (residual
strain 0.05-0.09 at 1 s) asks for 0.01-0.02 before it buckles, as in the
thesis's fig. 4.3 B.  summary.json["history"] records the element density
(elements per unit template area) of the centre (r < 0.25) and of the
boundary band (within 0.1 of the edge) and their ratio.  Measured on
2026-12-25 (2-core machine, CHOLMOD, the default two BLAS threads): 200 ->
46 644 elements at 3 s, density ratio 227 (centre 197 954, boundary 871 per
unit area; the centre taken about the layout's area centroid since
2026-12-24, about the vertices' mean 230 and 200 322 before), height / size
0.040, 415 s wall on a slower day (SOLV 42 %, MTXF 33 %, MESH 5 %; 246 s on
2026-12-24).  The wrinkles are chaotic in round-off: the same code under
OPENBLAS_NUM_THREADS=1 ends with 46 705 elements (docs/method.md,
"Reproducing a run bit for bit"; until 2026-12-25 the page showed a run of
2026-12-24's code with 46 617).  **It needs CHOLMOD** (the
``cholmod`` extra, README) to finish in that time: with SciPy's SuperLU a
solve takes about 7 s at 47k elements instead of 1 and the run 730 s
(SOLV 595 s; 46 686 elements, height / size 0.0409, measured 2026-12-24).
Its last fold sits at the edge of inverting (directors up to 117 deg from
their normals at the end, 6737 elements past 60 deg, in the run above; one
step more, resumed from its checkpoint, inverts a wedge: element 4904, a
director 121 deg past its normal), so the solver's
round-off decides whether it finishes: with SuperLU it did not before the
diffusion's SuperLU ordering was preceded by reverse Cuthill-McKee (a wedge
inverted at step 299 of 300, t = 2.99 s, element 23583, a director 109 deg
past its normal; the same at commits aea091a and 898cb89), and it does
since.  A run without CHOLMOD says so before it starts
(``Scene.solver_advice``).

It runs the thesis's single damped step, and at L/t = 1e4 the sheet lags far
behind its growth (docs/method.md, "Thin sheets lag behind their growth"):
with two equilibrium corrections per step (``--set equilibrium_iterations=2``,
as the thin basic shapes use) it is 0.183 high (height / size) at 2.09 s
against 0.040 at 3 s here, and then a fold sharper than its mesh inverts a
wedge (16 691 elements, director at 105 deg; 29 corrections halved, none
dropped).  So this page's wrinkles are a picture of the dynamics, not of the
grown shape; a mesh that resolves the equilibrium folds is the next step.

The held set is the initial mesh's 11 vertices in r < 0.2, carried through
remeshing as a vertex flag, which shrinks as the rim refines and coarsens
(held template area 0.120 at the start, 0.041 at 1 s, against the disk's
0.126 and 0.125 with the disk re-evaluated; docs/method.md, "Held sets
through remeshing").  With the
disk re-evaluated on every new mesh instead (``--set source_region=True``,
the basic shapes' default) the sheet takes up more morphogen and a fold
inverts a wedge at t = 2.06 s (47 926 elements, a director 106 deg past its
normal; 174 s with CHOLMOD; with SuperLU 2.1 s), so this case keeps the flag
until its folds are resolved.

It keeps the remesher as it was before 2026-12-24, whose flips and
collapses may move the morphogen (``RemeshConfig(keep_integral=())``; docs/
method.md, "Morphogen through remeshing"): at its first refinement around
the held flag (0.25 s) they take 10.5 % of it, which the run's warning
reports.  With them kept (``--set keep_integral=True``, the remesher's
default) no remesh moves it by more than 0.19 %, and at 2.81 s a fold turns
a director 108 deg past its normal (GrowthError, the last good state kept;
51 333 elements, density ratio 238, 7373 elements past 60 deg): the fold
this case already finishes only narrowly.  Smaller elements do not save it,
unlike the ripple cascade's fold: with the morphogen kept and elements
down to 0.004 (``--set keep_integral=True --set size_min=0.004``) a wedge
inverts earlier, at 1.99 s (48 379 elements, a director 96 deg past its
normal, 3341 elements past 60 deg; measured 2026-12-25, 287 s): here
refining alone does not resolve the fold.

Run it:  skfgrow run cases/delicate_wrinkle.py --out runs/delicate_wrinkle
"""
import numpy as np

from skfgrow import mesh as meshes
from skfgrow.demos import BASIC_DIFFUSION, CaseOptions, THESIS_DEFAULTS
from skfgrow.growth import Species
from skfgrow.measures import boundary_region, centre_region, element_density, element_density_ratio
from skfgrow.remesh import RemeshConfig
from skfgrow.scene import MorphogenSource, Scene
from skfgrow.shell.geometry import Shell
from skfgrow.shell.material import LinearElastic

__all__ = ["build"]


def build(**overrides):
    """The scene; overrides: ``n``, ``thickness``, ``E``, ``diffusion``,
    ``source_value``, ``source_until``, ``source_region`` (default False: the
    initial mesh's vertices carried through remeshing as a flag; True: the disk
    r < 0.2 re-evaluated on every new mesh, which inverts at 2.06 s), ``size_min``, ``size_max``,
    ``refine_plastic``, ``imperfection`` and any :class:`SceneConfig` field."""
    overrides = CaseOptions(overrides, "delicate_wrinkle")
    n = int(overrides.pop("n", 10))
    thickness = float(overrides.pop("thickness", 1e-4))
    E = float(overrides.pop("E", 100.0))
    D = float(overrides.pop("diffusion", BASIC_DIFFUSION))
    value = float(overrides.pop("source_value", 1.5))
    until = float(overrides.pop("source_until", 2.0))
    size_min = float(overrides.pop("size_min", 0.005))
    size_max = float(overrides.pop("size_max", 0.1))
    refine_plastic = float(overrides.pop("refine_plastic", 0.001))
    imperfection = float(overrides.pop("imperfection", 1e-3 * thickness))
    # the held set as the initial mesh's vertices, carried as a flag (False), not the
    # disk re-evaluated on every new mesh (True, as the basic shapes): with the disk
    # the sheet takes up more morphogen (held template area 0.125 instead of 0.06 at
    # 1 s) and a fold inverts a wedge at 2.06 s (47926 elements, director 106 deg)
    by_region = overrides.pop("source_region", False)
    p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")

    def disk(X):
        return np.linalg.norm(X[:, :2], axis=1) < 0.2
    nodes = disk(p)
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(E, THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    species = [Species("growth", D, growth="ISO", subtype="stretch",
                       absorption=THESIS_DEFAULTS["absorption"])]
    # flips and collapses may move the morphogen (the remesher before 2026-12-24; see
    # the docstring): with keep_integral=True its fold inverts a wedge at 2.81 s
    keep = ("morphogen",) if overrides.pop("keep_integral", False) else ()
    remesh = RemeshConfig(size_min=size_min, size_max=size_max, refine_plastic=refine_plastic,
                          keep_integral=keep)
    cfg = dict(dt=THESIS_DEFAULTS["dt"], end_time=3.0, damping_alpha=THESIS_DEFAULTS["damping_alpha"],
               damping_beta=THESIS_DEFAULTS["damping_beta"], remesh=remesh, remesh_interval=0.25)
    # source_region: the held disk re-evaluated on every new mesh (MorphogenSource.region);
    # without it the initial mesh's vertices, which shrink towards their polygon
    source = MorphogenSource(nodes, {"growth": value}, 0.0, until, region=disk if by_region else None)
    scene = Scene(shell, mat, species, sources=[source],
                  config=overrides.config(**cfg), imperfection=imperfection, name="delicate_wrinkle",
                  options=overrides.used)
    scene.measure_options = {"kind": "sheet"}
    # measured 2026-12-24: with SuperLU the run takes 730 s (CHOLMOD 246 s); its last fold is
    # at the edge of inverting, and SuperLU's round-off inverted a wedge at 2.99 s until the
    # diffusion's SuperLU ordering changed
    scene.solver_advice = ("cholmod", "with SciPy's SuperLU a solve at 47k elements takes about 7 s "
                           "instead of 1 and the run 12 minutes instead of 4; its last fold is at "
                           "the edge of inverting, so the solver's round-off decides whether it "
                           "finishes")
    # mesh density in the centre (r < 0.25) over that in the boundary band
    # (within 0.1 of the edge), regions on the template layout as in
    # shape_summary; recorded in summary.json["history"] at every frame
    scene.probes.update({
        "element_density_centre": lambda sc: element_density(
            sc.state.triangles, sc.origin, centre_region(sc.origin, 0.5, triangles=sc.state.triangles)),
        "element_density_boundary": lambda sc: element_density(
            sc.state.triangles, sc.origin, boundary_region(sc.origin, sc.state.triangles, 0.2)),
        "element_density_ratio": lambda sc: element_density_ratio(sc.state.triangles, sc.origin),
        "elements": lambda sc: sc.state.n_elements,
    })
    return scene


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/delicate_wrinkle")["measures"])
