"""Builders of the thesis's chapter 4 scenes; the scripts in ``cases/`` call these.

Parameters follow what the thesis's code actually ran
(shared/reference/original-code-notes.md): time step 0.01 s, Rayleigh
damping 1.0 M + 0.05 K, density 100, Poisson ratio 0.33, morphogen absorbed
at 0.001 of the concentration per step.  Values the thesis leaves open are
chosen here and documented where they are set.
"""
from __future__ import annotations

import difflib

import numpy as np

from . import mesh as meshes
from .checks import is_count, is_real
from .growth import Species
from .scene import Incision, MorphogenSource, Scene, SceneConfig
from .shell.geometry import Shell
from .shell.material import LinearElastic

__all__ = ["CaseOptions", "basic_shape", "curling_sheet", "ripple_cascade", "incision", "confined_growth",
           "ripple_bouquet", "residual_stress_mean", "THESIS_DEFAULTS"]

#: Numbers the thesis's code used in every demo.
THESIS_DEFAULTS = dict(dt=0.01, damping_alpha=1.0, damping_beta=0.05, density=100.0, nu=0.33,
                       absorption=0.001)

#: Diffusion coefficient of the growth morphogen [m^2/s]; the thesis does not
#: state it for the basic shapes.  1e-3 spreads a source by about
#: sqrt(2 D t) = 0.1 m over 5 s, i.e. a soft edge to the morphogen patch.
BASIC_DIFFUSION = 1e-3


class CaseOptions(dict):
    """The keyword overrides of a case's ``build(**overrides)``.

    The builder pops the options it understands (:meth:`pop` remembers them
    and the values used in :attr:`used`), then :meth:`config` makes the
    :class:`SceneConfig` from its defaults and the rest.  Anything neither
    took is a typo or an option of another case; running on without it would
    run a different scene than asked for, so it is a ValueError naming the
    option, the nearest known name, and what the case takes.
    """

    def __init__(self, overrides, case: str):
        super().__init__(overrides)
        self.case = case
        #: the case's own options it read, name -> value (given or default), in
        #: reading order: pass it on as ``Scene(options=...)`` for the record
        self.used: dict = {}

    def pop(self, key, *default):
        """The option ``key`` (or the default), recorded in :attr:`used`.

        Where the default is a number the value given must be one too, and
        where it is an integer (a count: squares, subdivisions) a whole
        number: ``--set E=1e8x`` or ``--set n=2.5`` is refused here, naming
        the option, instead of failing inside the builder or being truncated;
        where it is True or False (a switch), True or False.
        """
        value = super().pop(key, *default)
        if default and isinstance(default[0], (bool, np.bool_)):
            # a switch: --set contact=1 or ='no' must not be read as bool(value)
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{self.case}: option {key} takes True or False "
                                 f"(default {default[0]!r}), got {value!r}")
        elif default and is_real(default[0]):
            whole = is_count(default[0])
            if not is_real(value) or (whole and not float(value).is_integer()):
                raise ValueError(f"{self.case}: option {key} takes "
                                 f"{'a whole number' if whole else 'a number'} "
                                 f"(default {default[0]!r}), got {value!r}")
        self.used[key] = value
        return value

    def config(self, **defaults) -> SceneConfig:
        """SceneConfig of the builder's ``defaults`` updated by the remaining options."""
        fields = set(SceneConfig.__dataclass_fields__)
        unknown = sorted(k for k in self if k not in fields)
        if unknown:
            known = sorted(set(self.used) | fields)
            hints = [f"{k!r}" + (f" (did you mean {close[0]!r}?)"
                                 if (close := difflib.get_close_matches(str(k), known, n=1)) else "")
                     for k in unknown]
            own = ", ".join(sorted(self.used, key=str.lower)) or "no options of its own"
            raise ValueError(f"{self.case}: unknown option{'s' * (len(unknown) > 1)} {', '.join(hints)}; "
                             f"this case takes {own}, and any SceneConfig field ({', '.join(sorted(fields))})")
        return SceneConfig(**{**defaults, **self})


def _edge_band(width):
    """Region of the unit square's points within ``width`` [m] of its edge."""
    def band(X):
        return np.max(np.abs(X[:, :2]), axis=1) > 0.5 - width
    return band


def basic_shape(placement: str, *, thin: bool = False, **overrides) -> Scene:
    """Basic shapes of thesis 4.1.

    placement : ``"centre"`` (bulge / crater), ``"boundary"`` (saddle / ripples)
        or ``"strip"`` (arc ridge / grooves).
    thin : the thin-sheet variant (thickness 1e-4 instead of 0.1).  A thin
        sheet starts coarse (default ``n`` 10) and refines adaptively (thesis
        3.8): remeshing every 0.25 s with edge lengths in [0.01, 0.1] (the
        thesis's sizes) and a strong plastic-strain metric, so that the
        compressed regions refine before they buckle; time step 0.02 s; two
        equilibrium corrections per step (``equilibrium_iterations``).
    overrides : ``n`` (squares along the short side, default 20, thin 10),
        ``thickness``, ``E``, ``diffusion``, ``source_value``, ``source_until``,
        ``imperfection``, ``bend_gain``, ``source_region``, ``source_rate``,
        for the boundary placement ``source_band``, for thin sheets
        ``size_min``, ``size_max``, ``refine_plastic``
        (:class:`skfgrow.remesh.RemeshConfig`), and any
        :class:`SceneConfig` field (``remesh=None`` switches remeshing off).

    ``source_region`` (default True): every remesh re-evaluates the disk or band
    on the new vertices' template coordinates
    (:class:`skfgrow.scene.MorphogenSource` ``region``), so the held set stays
    the disk or band as the mesh refines.  False: the held set is the initial
    mesh's vertices, carried through remeshing as a vertex flag, and shrinks as
    its rim refines (the thin crater at 1 s: held template area 0.060 instead
    of the disk's 0.126, dose 0.0127 instead of 0.0175, centre Gaussian
    curvature 0.335 instead of 0.666).  Only remeshed runs (thin sheets) differ.

    ``source_rate`` (default 0: the thesis's hold of ``source_value``): the disk
    or band **produces** the morphogen at this rate [concentration / s] during
    the window instead of holding it (:class:`skfgrow.scene.MorphogenSource`
    ``production``), so its dose does not depend on the mesh.  The boundary
    placement then produces in the band within ``source_band`` (default 0.05 m,
    one element of the thesis's grid) of the edge, since a rate needs an area
    and the thesis's held boundary is a line of vertices.

    ``bend_gain`` (default 0: the thesis's demos, one stretch species) adds a
    second species ``"bend"``, held on the same source nodes and with the same
    diffusion and absorption, of the bend subtype along the polarity (PAR = y:
    across the strip's band) with that gain [-/concentration]: it curls the
    grown region about the x axis.  Not a thesis set-up; it is how the arc
    ridge's band becomes a sharp ridge (docs/cases/arc_ridge.md).
    """
    if placement not in ("centre", "boundary", "strip"):
        raise ValueError(f"placement must be 'centre', 'boundary' or 'strip', got {placement!r}")
    name = {("centre", False): "bulge", ("centre", True): "crater",
            ("boundary", False): "saddle", ("boundary", True): "ripples",
            ("strip", False): "arc_ridge", ("strip", True): "grooves"}[placement, bool(thin)]
    overrides = CaseOptions(overrides, name)
    n = int(overrides.pop("n", 10 if thin else 20))
    remeshing = {}
    if thin:
        from .remesh import RemeshConfig
        # every 0.25 s as in the thesis's paper demos (its code's default 0.03 s
        # multiplies the remeshing cost by 8 for the same sizes); plastic-strain
        # metric s_max = 0.001: target edge s_max / |residual strain|, so a region
        # compressed by 5 % asks for 0.02 before it buckles (the thesis text's
        # 1.0 would not refine it at all; its code's compression weight: 0.01).
        # dt 0.02 s instead of the thesis's 0.01 s so that the refined runs
        # (15-18k elements at the end) fit in 15 minutes on 2 shared cores;
        # absorption is converted per step (Scene).  Measured on the thin crater
        # at t = 1 s: height 0.0608 (dt 0.02) vs 0.0585 (dt 0.01), +4 %; centre
        # integrated Gaussian curvature 0.280 vs 0.286.
        # Two equilibrium corrections per step (the thesis: none): a sheet this thin
        # otherwise lags hundreds of steps behind its growth under the thesis's
        # damping, so its shape at a given time is not the grown shape (the thin
        # strip's roll: docs/method.md, "Thin sheets lag behind their growth").
        # Measured on the thin crater at 1 s, height / size (held region, 2026-12-25,
        # benchmarks/equilibrium.py): 0.0534 without, 0.1168 with two, 0.1176 / 0.1073
        # with up to four / eight; --set equilibrium_iterations=0 runs the thesis's
        # dynamics.
        remeshing = dict(dt=0.02, remesh_interval=0.25, equilibrium_iterations=2, remesh=RemeshConfig(
            size_min=float(overrides.pop("size_min", 0.01)), size_max=float(overrides.pop("size_max", 0.1)),
            refine_plastic=float(overrides.pop("refine_plastic", 0.001))))
    if placement == "strip":
        # thesis: a 1 x 4 plane (20 x 80 squares), morphogen on |y| < 0.1 -- a band
        # across the middle of the long strip, so the band (length 1) is
        # compressed along x by the ungrown halves and arches into one ridge
        p, t = meshes.rectangle(n, 4 * n, 1.0, 4.0, pattern="alternate")
    else:
        p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
    thickness = overrides.pop("thickness", 1e-4 if thin else 0.1)
    # thesis: E = 1e8 for the thick bulge, 1e5 otherwise
    E = overrides.pop("E", 1e8 if (placement == "centre" and not thin) else 1e5)
    D = overrides.pop("diffusion", BASIC_DIFFUSION)
    value = overrides.pop("source_value", 1.0)
    until = overrides.pop("source_until", 1.0)
    imperfection = overrides.pop("imperfection", 1e-3 * thickness)
    bend_gain = overrides.pop("bend_gain", 0.0)
    if not np.isfinite(bend_gain):                 # a number: CaseOptions.pop checked that
        raise ValueError(f"basic_shape: bend_gain must be a finite number, got {bend_gain!r}")
    by_region = overrides.pop("source_region", True)
    rate = overrides.pop("source_rate", 0.0)
    if not (np.isfinite(rate) and rate >= 0.0):
        raise ValueError(f"basic_shape: source_rate must be a finite number >= 0, got {rate!r}")
    radius = 0.2 if thin else 0.1
    if placement == "boundary":
        band = overrides.pop("source_band", 0.05)
        if not (np.isfinite(band) and 0.0 < band < 0.5):
            raise ValueError(f"basic_shape: source_band must be a number in (0, 0.5) [m], got {band!r}")
        # the thesis holds the boundary's vertices, a line (no region); a rate
        # needs an area: the band within source_band of the edge
        region = _edge_band(band) if rate else None
    else:
        region = {"centre": lambda X: np.linalg.norm(X[:, :2], axis=1) < radius,
                  "strip": lambda X: np.abs(X[:, 1]) < 0.1}[placement]
    nodes = meshes.boundary_vertices(t, len(p)) if region is None else region(p)
    if rate and not by_region:
        raise ValueError("basic_shape: source_rate needs the source's region (source_region=True)")
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(E, THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    # the thesis code adds the absorbed amount to PAR and PER: isotropic in-plane growth
    species = [Species("growth", D, growth="ISO", subtype="stretch",
                       absorption=THESIS_DEFAULTS["absorption"])]
    # a production source releases source_rate per unit area and second instead of holding
    held = {"growth": rate if rate else value}
    if bend_gain != 0.0:
        species.append(Species("bend", D, growth="PAR", subtype="bend",
                               absorption=THESIS_DEFAULTS["absorption"], gain=bend_gain))
        held["bend"] = held["growth"]
    defaults = dict(dt=THESIS_DEFAULTS["dt"], end_time=5.0, damping_alpha=THESIS_DEFAULTS["damping_alpha"],
                    damping_beta=THESIS_DEFAULTS["damping_beta"])
    defaults.update(remeshing)
    config = overrides.config(**defaults)
    # the held set is a shape, not the initial mesh's sample of it: a remesh
    # re-evaluates the disk or band on the new vertices (MorphogenSource.region)
    source = MorphogenSource(nodes, held, 0.0, until, region=region if by_region else None,
                             production=bool(rate))
    scene = Scene(shell, mat, species, sources=[source],
                  config=config, imperfection=imperfection, name=name, options=overrides.used)
    if placement == "strip":
        scene.measure_options = {"kind": "strip", "strip_axis": 0}
    return scene


def curling_sheet(**overrides) -> Scene:
    """Curling sheet of thesis 4.5: bend + shrink morphogen on one half, one edge pinned.

    1 x 1 sheet, L/t = 100, E = 1e5; morphogen held at 0.4 on y > 0 while
    t < 1 s; the edge y = -0.5 is pinned.  Two species on the same nodes: a
    bending morphogen (back expands, front shrinks) and a stretch morphogen
    with negative gain (shrinks), both of type PER.  The polarity is the
    global x axis, so PER = n x x = y: the free half rolls up about an axis
    parallel to the pinned edge.  A roll past 360 degrees needs contact:
    ``contact=True`` (e.g. with ``gain=0.3``, two turns) keeps the layers at
    least one thickness apart; without it the sheet passes through itself.

    Gain 0.1 (strain per absorbed unit) instead of the thesis's implicit 1:
    with gain 1 the absorbed 0.34 of morphogen asks for a curvature
    kappa = (10/3) sqrt(3/5) g / t = 88 1/m, a roll of 44 rad whose radius
    (1 cm) is smaller than one element (5 cm) -- the run inverts elements near
    t = 14 s.  Gain 0.1 gives about 270 degrees with < 0.5 rad per element.
    """
    overrides = CaseOptions(overrides, "curling_sheet")
    n = int(overrides.pop("n", 20))
    p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
    thickness = overrides.pop("thickness", 0.01)
    value = overrides.pop("source_value", 0.4)
    imperfection = overrides.pop("imperfection", 0.0)
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(overrides.pop("E", 1e5), THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    a = THESIS_DEFAULTS["absorption"]
    D = overrides.pop("diffusion", 0.0)
    gain = overrides.pop("gain", 0.1)
    if overrides.pop("contact", False):
        # rolls past a full turn (e.g. gain 0.3: two turns) need it; 270 degrees do not
        from .collisions import CollisionConfig
        overrides.setdefault("collisions", CollisionConfig())
    species = [Species("bend", D, growth="PER", subtype="bend", absorption=a, gain=gain),
               Species("shrink", D, growth="PER", subtype="stretch", absorption=a, gain=-gain)]
    nodes = p[:, 1] > 0.0
    pinned = np.isclose(p[:, 1], -0.5)
    config = overrides.config(dt=THESIS_DEFAULTS["dt"], end_time=15.0,
                              damping_alpha=THESIS_DEFAULTS["damping_alpha"],
                              damping_beta=THESIS_DEFAULTS["damping_beta"])
    scene = Scene(shell, mat, species,
                  sources=[MorphogenSource(nodes, {"bend": value, "shrink": value}, 0.0, 1.0)],
                  pinned=pinned, polarity=(1.0, 0.0, 0.0), config=config, imperfection=imperfection,
                  name="curling_sheet", options=overrides.used)
    scene.measure_options = {"kind": "curl", "curl_line_axis": 0, "curl_line_value": 0.0,
                             "curl_path_axis": 1}
    return scene


def ripple_cascade(**overrides) -> Scene:
    """Ripple cascade of thesis 4.2 (and the sheet of the ablation, 4.6).

    A 2 x 1 sheet of 16 x 8 squares (256 elements), thickness 1e-3
    (L/t = 2000), E = 1e5 (the thesis code; its text says 1e6).  Morphogen
    is held at 1.0 on the edge y = -0.5 for the whole run and barely diffuses
    (D = 1e-5); it grows the sheet along that edge only (type PER with the
    default polarity y, i.e. along x), so the edge lengthens, buckles into
    ripples, and the ripples ripple again.  Adaptive remeshing (sizes
    0.007-1.0, every 0.25 s; the thesis: 0.01-1.0) refines where the sheet
    bends and strains.

    overrides : ``nx``, ``ny`` (squares, default 16 x 8), ``thickness``,
        ``E``, ``diffusion``, ``source_value``, ``imperfection``,
        ``size_min`` (0.007; the thesis: 0.01), ``keep_integral`` (True:
        the remesher's default, flips and collapses may not move the
        morphogen, :attr:`skfgrow.remesh.RemeshConfig.keep_integral`; False:
        they may, the remesher before 2026-12-24), ``remesh`` (a
        :class:`skfgrow.remesh.RemeshConfig` instead, None = fixed mesh) and
        any :class:`SceneConfig` field.
    """
    overrides = CaseOptions(overrides, "ripple_cascade")
    from .remesh import RemeshConfig
    nx, ny = int(overrides.pop("nx", 16)), int(overrides.pop("ny", 8))
    p, t = meshes.rectangle(nx, ny, 2.0, 1.0, pattern="alternate")
    thickness = overrides.pop("thickness", 1e-3)
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(overrides.pop("E", 1e5), THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    species = [Species("growth", overrides.pop("diffusion", 1e-5), growth="PER", subtype="stretch",
                       absorption=THESIS_DEFAULTS["absorption"])]
    edge = np.isclose(p[:, 1], -0.5)
    value = overrides.pop("source_value", 1.0)
    imperfection = overrides.pop("imperfection", 1e-3 * thickness)
    # With the morphogen kept through remeshing its first refinement no longer adds
    # 7 % to it, and the thinner, truer edge folds past elements of the thesis's
    # 0.01 at 18.2 s; 0.007 resolves it (cases/ripple_cascade.py)
    keep = ("morphogen",) if overrides.pop("keep_integral", True) else ()
    overrides.setdefault("remesh", RemeshConfig(size_min=float(overrides.pop("size_min", 0.007)), size_max=1.0,
                                                keep_integral=keep))
    # dt = 0.04 s (the thesis: 0.01 s) keeps the 20-s run within 15 minutes here;
    # absorption is converted per step, so the growth per second is the thesis's.
    # Measured at t = 5 s, dt 0.01 vs 0.04: edge height 0.220 vs 0.239 (9 %), 19 vs
    # 13 turning points -- the first ripples' number depends on the step (the
    # wavelength is picked during the fast buckling), the cascade itself does not.
    config = overrides.config(dt=0.04, end_time=20.0, remesh_interval=0.25, output_interval=0.48,
                              checkpoint_interval=50,
                              damping_alpha=THESIS_DEFAULTS["damping_alpha"],
                              damping_beta=THESIS_DEFAULTS["damping_beta"])
    scene = Scene(shell, mat, species, sources=[MorphogenSource(edge, {"growth": value})],
                  config=config, imperfection=imperfection, name="ripple_cascade", options=overrides.used)
    # a ripple counts once it is 10 sheet thicknesses tall (well above the
    # imperfection and mesh noise, small against the first ripples)
    grown_edge = {"line_axis": 1, "line_value": -0.5, "path_axis": 0, "threshold": 10 * thickness}
    scene.measure_options = {"kind": "sheet", "edge": grown_edge}
    add_edge_probes(scene, grown_edge)
    return scene


def add_edge_probes(scene: Scene, edge: dict) -> None:
    """Record the ripple count and height of a grown edge at every frame.

    Adds ``edge_extrema`` and ``edge_height`` to ``scene.probes`` (see
    :func:`skfgrow.measures.edge_ripples`); the runner writes their series
    into ``summary.json["history"]``, from which the ripple generations are
    read (count at first buckling vs at the end).
    """
    from .measures import edge_ripples
    last = {}

    def ripples(s):
        # both probes read one evaluation per frame
        key = (s.state.step, id(s.state.triangles))
        if last.get("key") != key:
            last["key"] = key
            last["value"] = edge_ripples(s.state.world[0], s.state.triangles, s.origin, **edge)
        return last["value"]

    scene.probes["edge_extrema"] = lambda s: ripples(s)[0]
    scene.probes["edge_height"] = lambda s: ripples(s)[1]


def residual_stress_mean(scene: Scene) -> float:
    """Area-weighted mean of the residual stress magnitude over the sheet [Pa].

    The magnitude is the per-element ``residual_stress`` of
    :meth:`Scene.cell_data` (Frobenius norm of the stress of the residual
    plastic strain, averaged over the element's integration points),
    weighted by the element's rest front area.
    """
    from .mesh import triangle_areas
    s = scene.state
    area = triangle_areas(s.rest[0], s.triangles)
    return float(np.sum(scene.cell_data()["residual_stress"] * area) / area.sum())


def incision(**overrides) -> Scene:
    """Tissue incision and residual stress (thesis 4.7, fig. 4.7).

    An open cylinder (radius 1, height 5, axis z, thickness 0.1, E = 1e5)
    grows isotropically where morphogen is held at 0.5 on the band |x| < 0.31
    (two vertical stripes, at y = +-1) during the first second and is then
    absorbed until ``grow_time``; the grown
    stripes are longer than the rest of the wall, which holds them back:
    residual stress.  At ``grow_time`` the cylinder is cut vertically in half
    along the plane x = 0 (through both stripes), at ``grow_time +
    relax_time`` the left half (x < 0) is cut horizontally at mid-height, and
    the run relaxes for another ``relax_time``.  From ``grow_time`` on every
    node is held at zero morphogen, so that the relaxations show the release
    of residual stress alone, not further growth.

    overrides : ``n_around``, ``n_along`` (default 32 x 32; the thesis: 16 x
        16, on which the band holds a single column of vertices), ``thickness``,
        ``E``, ``diffusion``, ``source_value``, ``source_until`` [s],
        ``grow_time``, ``relax_time`` [s], ``imperfection`` and any
        :class:`SceneConfig` field.
    """
    overrides = CaseOptions(overrides, "incision")
    n_around = int(overrides.pop("n_around", 32))
    n_along = int(overrides.pop("n_along", 32))
    if n_around % 4 or n_along % 2:
        raise ValueError(f"incision: n_around must be a multiple of 4 and n_along even (the cuts "
                         f"follow the generators at x = 0 and the ring at mid-height), got "
                         f"{n_around} x {n_along}")
    radius, height = 1.0, 5.0
    p, t = meshes.open_cylinder(radius, height, n_around, n_along)
    thickness = overrides.pop("thickness", 0.1)
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(overrides.pop("E", 1e5), THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    species = [Species("growth", overrides.pop("diffusion", BASIC_DIFFUSION), growth="ISO",
                       subtype="stretch", absorption=THESIS_DEFAULTS["absorption"])]
    grow = float(overrides.pop("grow_time", 10.0))
    relax = float(overrides.pop("relax_time", 10.0))
    if not (grow > 0 and relax > 0):
        raise ValueError(f"incision: grow_time and relax_time must be > 0, got {grow!r}, {relax!r}")
    # held at 0.5 during the first second (the basic shapes hold 1.0 for 1 s; the
    # thesis does not give this demo's value): the stripes then grow by about
    # 30 %.  With 1.0 (about 60 %) the rims between the stripes pull into cusps
    # where, on this fixed mesh, a few elements reach strains of 100 (stress
    # 3e7 Pa at E = 1e5) and the run breaks down after the first cut; the
    # thesis remeshed this scene (sizes 0.25 - 25).
    value = overrides.pop("source_value", 0.5)
    until = float(overrides.pop("source_until", 1.0))
    imperfection = overrides.pop("imperfection", 1e-3 * thickness)
    band = np.abs(p[:, 0]) < 0.31
    everywhere = np.ones(len(p), bool)
    sources = [MorphogenSource(band, {"growth": value}, 0.0, min(until, grow)),
               MorphogenSource(everywhere, {"growth": 0.0}, grow, np.inf)]
    inf = np.inf
    cuts = [Incision(grow, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
            Incision(grow + relax, (0.0, 0.0, height / 2), (0.0, 0.0, 1.0),
                     box=((-inf, -inf, -inf), (0.0, inf, inf)))]
    config = overrides.config(dt=THESIS_DEFAULTS["dt"], end_time=grow + 2 * relax,
                              output_interval=0.5, checkpoint_interval=200,
                              damping_alpha=THESIS_DEFAULTS["damping_alpha"],
                              damping_beta=THESIS_DEFAULTS["damping_beta"])
    scene = Scene(shell, mat, species, sources=sources, config=config, incisions=cuts,
                  imperfection=imperfection, name="incision", options=overrides.used)
    # the generic measures (area, total curvature, principal axes): the sheet
    # measures (centre and boundary regions of a flat layout) mean nothing here
    scene.measure_options = {"kind": "closed"}
    scene.probes["residual_stress_mean"] = residual_stress_mean
    scene.probes["residual_stress_median"] = lambda sc: float(np.median(sc.cell_data()["residual_stress"]))
    return scene


def leaflets(n_per_layer=4, layers=2, *, inner=0.15, outer=1.0, half_angle=np.radians(30.0),
             gap=0.05, n=8):
    """Flat triangular leaflets in horizontal layers around the z axis (thesis 4.9).

    Leaflet ``k`` of layer ``l`` has its tip at radius ``inner`` and its base
    edge at radius ``outer`` spanning ``+-half_angle`` about the angle
    ``2 pi k / n_per_layer`` (layer ``l`` turned by half a spacing per layer),
    at height ``z = (l - (layers - 1) / 2) gap``; ``n`` segments per side.
    Returns ``points, triangles, tips (p,) bool, bases (p,) bool, layer (p,) int``.
    """
    pts, tris, tips, bases, layer_of = [], [], [], [], []
    offset = 0
    for layer in range(layers):
        z = (layer - 0.5 * (layers - 1)) * gap
        for k in range(n_per_layer):
            a = 2 * np.pi * (k + 0.5 * layer) / n_per_layer
            tip = inner * np.array([np.cos(a), np.sin(a), 0.0]) + [0, 0, z]
            left = outer * np.array([np.cos(a - half_angle), np.sin(a - half_angle), 0.0]) + [0, 0, z]
            right = outer * np.array([np.cos(a + half_angle), np.sin(a + half_angle), 0.0]) + [0, 0, z]
            p, t = meshes.triangle_patch([tip, left, right], n)
            on_base = np.isclose(np.cross(right - left, p - left)[:, 2], 0.0, atol=1e-12)
            pts.append(p)
            tris.append(t + offset)
            tips.append(np.linalg.norm(p - tip, axis=1) < 1e-12)
            bases.append(on_base)
            layer_of.append(np.full(len(p), layer))
            offset += len(p)
    return (np.concatenate(pts), np.concatenate(tris), np.concatenate(tips),
            np.concatenate(bases), np.concatenate(layer_of))


def confined_growth(**overrides) -> Scene:
    """Confined growth (thesis 4.9, fig. 4.9): leaflets grow inside a fixed sphere.

    Eight flat triangular leaflets in two layers (four each, the upper layer
    turned by 45 degrees, 0.05 apart) lie inside a fixed sphere of radius 2;
    the tips of the bottom layer are pinned.  Morphogen is held at 1.1 on the
    outer (base) edges and diffuses; the leaflets grow outwards, meet the
    sphere and are deflected along it, and press on each other.  Thickness
    1e-3 (sphere radius : thickness = 2000 : 1), E = 1e5, contact on (mid-
    surfaces at least one thickness apart, and from the sphere).

    overrides : ``n`` (segments per leaflet side, default 8), ``thickness``,
        ``E``, ``diffusion``, ``source_value``, ``sphere_subdivisions``,
        ``contact`` (False: no contact pass at all, the thesis's bottom row),
        ``adaptive`` (True: remesh every 0.25 s with edges in [``size_min``,
        ``size_max``] = [0.1, 0.35]) and any :class:`SceneConfig` field.
    """
    overrides = CaseOptions(overrides, "confined_growth")
    from .collisions import CollisionConfig
    n = int(overrides.pop("n", 8))
    thickness = float(overrides.pop("thickness", 1e-3))
    p, t, tips, bases, layer = leaflets(n=n)
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(overrides.pop("E", 1e5), THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    # the thesis: a constant concentration on the outer nodes "that diffuses
    # throughout"; D = 1e-2 spreads it sqrt(2 D t) = 0.9 in 40 s, the leaflet's size
    species = [Species("growth", overrides.pop("diffusion", 1e-2), growth="ISO",
                       subtype="stretch", absorption=THESIS_DEFAULTS["absorption"])]
    value = overrides.pop("source_value", 1.1)
    sphere = meshes.icosphere(2.0, int(overrides.pop("sphere_subdivisions", 3)))
    contact = overrides.pop("contact", True)
    if overrides.pop("adaptive", False):
        from .remesh import RemeshConfig
        overrides.setdefault("remesh", RemeshConfig(size_min=float(overrides.pop("size_min", 0.1)),
                                                    size_max=float(overrides.pop("size_max", 0.35))))
    imperfection = overrides.pop("imperfection", 0.1 * thickness)
    # 23 s instead of the thesis's 40 s: on this fixed mesh the leaflets jammed
    # against the sphere keep growing until a wedge inverts at 23.32 s (the thesis
    # remeshed; ``adaptive=True`` remeshes here too, at several times the cost)
    defaults = dict(dt=THESIS_DEFAULTS["dt"], end_time=23.0, output_interval=0.5, checkpoint_interval=200,
                    damping_alpha=THESIS_DEFAULTS["damping_alpha"],
                    damping_beta=THESIS_DEFAULTS["damping_beta"])
    if contact:
        defaults["collisions"] = CollisionConfig(obstacles=(sphere,))
    config = overrides.config(**defaults)
    scene = Scene(shell, mat, species, sources=[MorphogenSource(bases, {"growth": value})],
                  pinned=tips & (layer == 0), config=config, imperfection=imperfection,
                  name="confined_growth", options=overrides.used)
    scene.measure_options = {"kind": "closed"}
    scene.obstacle = sphere

    def reach(sc):
        mid = 0.5 * (sc.state.rest[0] + sc.state.rest[1])
        return float(np.linalg.norm(mid, axis=1).max())

    scene.probes["max_radius"] = reach
    return scene


def perforated_caps(n_layers=5, *, opening=np.radians(60.0), hole=np.radians(20.0), n_rings=12):
    """Nested spherical caps about +z with a hole at the pole (thesis 4.8).

    Layer ``i`` lies on the sphere of radius ``1 + i / 3``; each cap spans the
    polar angles ``[hole, opening]`` (rings of :func:`skfgrow.mesh.spherical_cap`
    inside the hole are removed).  Returns ``points, triangles, layer (p,)``.
    """
    pts, tris, layer_of = [], [], []
    offset = 0
    for i in range(n_layers):
        p, t = meshes.spherical_cap(1.0 + i / 3.0, opening, n_rings)
        polar = np.arccos(np.clip(p[:, 2] / np.linalg.norm(p, axis=1), -1, 1))
        keep = np.all(polar[t] >= hole - 1e-9, axis=1)
        t = t[keep]
        used = np.unique(t)
        index = np.full(len(p), -1)
        index[used] = np.arange(len(used))
        pts.append(p[used])
        tris.append(index[t] + offset)
        layer_of.append(np.full(len(used), i))
        offset += len(used)
    return np.concatenate(pts), np.concatenate(tris), np.concatenate(layer_of)


def ripple_bouquet(**overrides) -> Scene:
    """Ripple bouquet (thesis 4.8, fig. 4.8): five nested perforated caps ripple into each other.

    Five spherical caps (radii 1 to 2.33, polar angles 20 to 60 degrees,
    thickness 1e-3: radius : thickness about 2000 : 1 as in the thesis), morphogen held
    at 0.5 on both rims of every layer; the rims grow, ripple, and the
    ripples of neighbouring layers collide.  E = 1e5 (the thesis code; its
    text says 1e7).  Contact on unless ``contact=False`` (the thesis's bottom
    row: the layers pass through each other).

    overrides : ``n_rings`` (default 8), ``thickness``, ``E``, ``diffusion``,
        ``source_value``, ``contact``, ``imperfection`` and any
        :class:`SceneConfig` field.
    """
    overrides = CaseOptions(overrides, "ripple_bouquet")
    from .collisions import CollisionConfig
    p, t, layer = perforated_caps(n_rings=int(overrides.pop("n_rings", 8)))
    thickness = float(overrides.pop("thickness", 1e-3))
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(overrides.pop("E", 1e5), THESIS_DEFAULTS["nu"], density=THESIS_DEFAULTS["density"])
    species = [Species("growth", overrides.pop("diffusion", BASIC_DIFFUSION), growth="ISO",
                       subtype="stretch", absorption=THESIS_DEFAULTS["absorption"])]
    rims = meshes.boundary_vertices(t, len(p))
    value = overrides.pop("source_value", 0.5)
    contact = overrides.pop("contact", True)
    imperfection = overrides.pop("imperfection", 0.1 * thickness)
    # 22 s instead of the thesis's 25 s: on this fixed mesh a wedge of the inner
    # layer creases and inverts at 22.27 s (the rims' edges have grown 2.3-fold;
    # the thesis remeshed this scene); the layers' ripples touch from about 15 s on
    defaults = dict(dt=THESIS_DEFAULTS["dt"], end_time=22.0, output_interval=0.5, checkpoint_interval=200,
                    damping_alpha=THESIS_DEFAULTS["damping_alpha"],
                    damping_beta=THESIS_DEFAULTS["damping_beta"])
    if contact:
        defaults["collisions"] = CollisionConfig()
    config = overrides.config(**defaults)
    scene = Scene(shell, mat, species, sources=[MorphogenSource(rims, {"growth": value})],
                  config=config, imperfection=imperfection, name="ripple_bouquet", options=overrides.used)
    scene.measure_options = {"kind": "closed"}
    return scene
