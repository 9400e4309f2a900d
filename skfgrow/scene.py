"""A growth scene and its time loop (thesis Algorithm 1).

A :class:`Scene` owns the :class:`~skfgrow.state.State` and the caches that
depend on the topology; :meth:`Scene.step` is Algorithm 1, one stage per call:

    remesh -> diffuse -> grow (absorb morphogen into the target metric)
    -> embed (plastic forces, implicit rest update) -> world -> collide

preceded, at the steps a scene schedules them, by incisions (thesis 4.7: the
user cuts the tissue; not a stage of Algorithm 1).

A scene switches on only what it needs: no world solve without external
forces (the world mirrors the rest configuration, as in the thesis), no
collision pass without contact, no remesh without a remesher.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, replace
from typing import Callable, Sequence

import numpy as np

from . import growth as _growth
from .blocks import block_ranges
from .checks import is_count, is_real
from .diffusion import MASS_KINDS, Diffusion, Source, lumped_mass
from .corotation import CorotatedWorld
from .embedding import (EmbeddingSolver, add_growth, initial_target, residual_in_element_frame,
                        residual_stress, rest_geometry)
from .shell.geometry import Shell, check_every_vertex_used, front_back_to_mid_dir
from .shell.inversion import InvertedWedgeError, describe_wedges
from .shell.kernels import get_formulation
from .shell.material import LinearElastic
from .state import State

__all__ = ["SceneConfig", "Scene", "MorphogenSource", "region_mask", "region_coverage", "boundary_band",
           "Incision", "GrowthError", "STAGES"]

#: Step length [s] at which :attr:`Species.absorption` is the absorbed fraction.
#: The thesis absorbs 0.001 of the morphogen per 0.01-s step; another step h
#: absorbs 1 - (1 - a)^(h / 0.01), so the absorption *rate* does not depend on
#: the step (needed for time-step convergence).
ABSORPTION_REFERENCE_DT = 0.01

#: largest ``SceneConfig.diffusion_refinement``: each level costs the diffusion 4x
#: (the bulge's 800 elements: 3 levels = 51200 diffusion triangles, 67 ms a step)
MAX_DIFFUSION_REFINEMENT = 4

#: Timing columns of the thesis's Table 4.1.
STAGES = ("DIFF", "MESH", "MTXF", "SOLV", "DECT", "RESO", "MISC")

#: :attr:`Scene.equilibrium_counts` keys and the :class:`EmbeddingSolver` counters they sum
EQUILIBRIUM_COUNTS = {"corrections": "corrections", "halved": "halved_corrections",
                      "dropped": "dropped_corrections", "converged_steps": "converged_steps",
                      "cut_by_ccd": "cut_corrections"}


class GrowthError(RuntimeError):
    """A run stopped because the state became invalid (inversion, NaN)."""


@dataclass(frozen=True)
class SceneConfig:
    """Time stepping and method options of a scene.

    dt : mechanics time step [s] (thesis: 0.01).
    end_time : simulated end time [s].
    formulation : element formulation name (``"ans"`` default, ``"plain"`` = thesis element).
    damping_alpha, damping_beta : Rayleigh damping alpha M + beta K of the
        rest-configuration solve [1/s], [s] (thesis code: 1.0, 0.05).
    diffusion_substeps : diffusion steps per mechanics step.
    diffusion_mass : lumped mass of the diffusion, ``"barycentric"`` (a third
        of the incident triangle areas, the thesis's) or ``"mixed"`` (mixed
        Voronoi areas: on alternate diagonals the barycentric mass leaves a
        vertex checkerboard in the morphogen, 17.7 / 2.7 % of a band's flank
        on 10 / 20 squares, which the mixed one does not;
        :func:`skfgrow.diffusion.lumped_mass`, docs/method.md).
    diffusion_refinement : run the diffusion (and the absorption) on the
        shell's mesh split in four this many times (:func:`skfgrow.mesh.refine_uniform`;
        0 = on the shell's own vertices, the thesis's).  A held source releases
        a dose of morphogen that depends on the grid at its rim (the bulge's
        20 squares: 23 % short of the converged dose; :mod:`skfgrow.dose`);
        on the refined mesh it is resolved at 4**r times the diffusion's cost
        and none of the mechanics', which receives each step's absorbed
        morphogen as the lumped L2 projection onto its own vertices (the dose
        is kept exactly).  The morphogen then lives in
        ``State.morphogen_fine``; ``State.morphogen`` and ``State.absorbed``
        stay on the shell's vertices.  A remesh carries the refined field by
        linear interpolation in the template coordinates (exact where the mesh
        is unchanged and for linear fields; it does not keep the amount exactly),
        an incision, which only duplicates vertices, by copying it;
        docs/method.md, "Refined diffusion".
    bend_profile : through-thickness profile of bend morphogen
        (see :func:`skfgrow.growth.thickness_profile`).
    output_interval : simulated time between written frames [s].
    checkpoint_interval : steps between checkpoints (0 = only at the end).
    solver : sparse solver backend (:class:`skfgrow.solvers.LinearSolver`) of
        the element solves and of diffusion ("auto": CHOLMOD when installed;
        "cholmod-simplicial": the same bits under any BLAS thread count, at
        up to 1.9 times the cost per step; docs/method.md, "Reproducing a run
        bit for bit").
    embedding : ``"embed"`` (plastic embedding: growth moves the rest
        configuration, the thesis's method) or ``"multiplicative"`` (F = Fe Fp:
        the rest configuration stays the template and the world is solved with
        the accumulated plastic strain as eigenstrain; the ablation of thesis 4.6).
    remesh : optional :class:`skfgrow.remesh.RemeshConfig`; None = no remeshing.
    remesh_interval : simulated time between remeshes [s] (thesis demos: 0.25;
        compared as an integer number of steps, never by a float modulo).
    gravity : optional acceleration (3,) [m/s^2].  Only a scene with external
        forces (gravity, or the multiplicative variant) solves the world
        configuration; otherwise the world mirrors the rest configuration.
    collisions : optional :class:`skfgrow.collisions.CollisionConfig`: contact
        of the sheet with itself and with fixed obstacles, inside the
        embedding solve (barrier forces, CCD-shortened step).  None = no
        contact code at all.  Not combined with a world solve yet.
    equilibrium_iterations : at most this many quasi-static corrections of
        the rest configuration after each embedding step (0 = the thesis's
        single damped step).  Each is a Newton step on the plastic forces with
        a line search on the residual energy
        (:meth:`skfgrow.embedding.EmbeddingSolver.step`); they let a thin sheet
        (L/t >= 1000) keep up with its growth, which it otherwise follows
        hundreds of steps late (docs/method.md, "Thin sheets lag behind their
        growth").  That energy is the potential of the plastic forces only
        to first order in the residual strain, and its minimum is not quite
        where the forces vanish and the dynamics come to rest
        (:meth:`~skfgrow.embedding.EmbeddingSolver.force_equilibrium`): a
        state past the force equilibrium, on the side of lower energy, is
        not corrected back.  A thick folded band (1.4 % residual strain)
        swings up to 0.2 % of its fold past it once its growth stops, and
        the damped dynamics, not the corrections, bring it back (within
        1 s on 10 squares across; docs/verification_fold.md).  Each
        costs about one more step.  With collisions each is cut by the CCD and
        its line search includes the barrier energy.  Not with
        the multiplicative variant (no embedding solve).
    equilibrium_tolerance : the corrections of a step stop once one lowers
        the residual elastic energy (with collisions: plus the barrier energy)
        by no more than this fraction of it (dimensionless; 0 = always make
        ``equilibrium_iterations``).
    """

    dt: float = 0.01
    end_time: float = 5.0
    formulation: str = "ans"
    damping_alpha: float = 1.0
    damping_beta: float = 0.05
    diffusion_substeps: int = 1
    diffusion_mass: str = "barycentric"
    diffusion_refinement: int = 0
    bend_profile: str = "antisymmetric"
    output_interval: float = 0.1
    checkpoint_interval: int = 100
    solver: str = "auto"
    embedding: str = "embed"
    gravity: tuple | None = None
    remesh: object = None
    remesh_interval: float = 0.25
    collisions: object = None
    equilibrium_iterations: int = 0
    equilibrium_tolerance: float = 1e-3

    def __post_init__(self):
        if self.collisions is not None:
            from .collisions import CollisionConfig
            if not isinstance(self.collisions, CollisionConfig):
                raise ValueError(f"SceneConfig.collisions must be a CollisionConfig or None, "
                                 f"got {type(self.collisions).__name__}")
            if self.embedding == "multiplicative" or self.gravity is not None:
                raise ValueError("SceneConfig.collisions acts on the embedding solve; with gravity "
                                 "or the multiplicative variant the world has its own solve, which "
                                 "has no contact yet")
        if self.embedding not in ("embed", "multiplicative"):
            raise ValueError(f"SceneConfig.embedding must be 'embed' or 'multiplicative', "
                             f"got {self.embedding!r}")
        if self.gravity is not None:
            g = np.asarray(self.gravity, float)
            if g.shape != (3,) or not np.all(np.isfinite(g)):
                raise ValueError(f"SceneConfig.gravity must be a finite 3-vector, got {self.gravity!r}")
        if self.remesh is not None:
            from .remesh import RemeshConfig
            if not isinstance(self.remesh, RemeshConfig):
                raise ValueError(f"SceneConfig.remesh must be a RemeshConfig or None, "
                                 f"got {type(self.remesh).__name__}")
        for name in ("dt", "end_time", "output_interval", "remesh_interval"):
            value = getattr(self, name)
            if not (is_real(value) and np.isfinite(value) and value > 0):
                raise ValueError(f"SceneConfig.{name} = {value!r} must be a finite number > 0 [s]")
        for name in ("damping_alpha", "damping_beta"):
            value = getattr(self, name)
            if not (is_real(value) and np.isfinite(value) and value >= 0):
                raise ValueError(f"SceneConfig.{name} = {value!r} must be a finite number >= 0")
        if self.bend_profile not in _growth.BEND_PROFILES:
            raise ValueError(f"SceneConfig.bend_profile must be one of {_growth.BEND_PROFILES}, "
                             f"got {self.bend_profile!r}")
        k = self.equilibrium_iterations
        if not is_count(k) or k < 0:
            raise ValueError(f"SceneConfig.equilibrium_iterations must be an integer >= 0, got {k!r}")
        if k and self.embedding == "multiplicative":
            raise ValueError("SceneConfig.equilibrium_iterations corrects the embedding solve, which "
                             "the multiplicative variant does not have (its rest configuration is fixed)")
        tol = self.equilibrium_tolerance
        if not is_real(tol) or not (np.isfinite(tol) and 0 <= tol < 1):
            raise ValueError(f"SceneConfig.equilibrium_tolerance must be a number in [0, 1), got {tol!r}")
        if not is_count(self.diffusion_substeps) or self.diffusion_substeps < 1:
            raise ValueError(f"SceneConfig.diffusion_substeps must be an integer >= 1, "
                             f"got {self.diffusion_substeps!r}")
        r = self.diffusion_refinement
        if not is_count(r) or not 0 <= r <= MAX_DIFFUSION_REFINEMENT:
            raise ValueError(f"SceneConfig.diffusion_refinement must be an integer in "
                             f"[0, {MAX_DIFFUSION_REFINEMENT}], got {r!r}")
        if self.diffusion_mass not in MASS_KINDS:
            raise ValueError(f"SceneConfig.diffusion_mass must be one of {MASS_KINDS}, "
                             f"got {self.diffusion_mass!r}")
        if not is_count(self.checkpoint_interval) or self.checkpoint_interval < 0:
            raise ValueError(f"SceneConfig.checkpoint_interval must be an integer number of steps "
                             f">= 0, got {self.checkpoint_interval!r}")
        get_formulation(self.formulation)


def region_mask(region, points, name="source") -> np.ndarray:
    """``region(points)`` of a :class:`MorphogenSource` as a checked ``(n,)`` bool
    mask (``points`` (n, 3) template coordinates [m]); ``name`` for the error."""
    inside = np.asarray(region(np.asarray(points, dtype=float)))
    if inside.shape != (len(points),) or inside.dtype != bool:
        raise ValueError(f"{name}.region must return a ({len(points)},) bool mask, got dtype "
                         f"{inside.dtype} shape {inside.shape}")
    return inside


#: sub-triangles per edge of :func:`region_coverage`'s rule (k**2 points per
#: triangle), and of its second pass on the triangles the first finds cut by
#: the region's rim
COVERAGE_SUBDIVISIONS = 8
RIM_SUBDIVISIONS = 64


def _subtriangle_centroids(k):
    """Barycentric coordinates ``(k**2, 3)`` of the centroids of the k**2 congruent
    sub-triangles of a triangle split k times along each edge (equal weights)."""
    i, j = np.meshgrid(np.arange(k), np.arange(k), indexing="ij")
    up = (i + j) <= k - 1                       # (i, j), (i+1, j), (i, j+1)
    down = (i + j) <= k - 2                     # (i+1, j), (i, j+1), (i+1, j+1)
    x = np.concatenate([(i[up] + 1 / 3) / k, (i[down] + 2 / 3) / k])
    y = np.concatenate([(j[up] + 1 / 3) / k, (j[down] + 2 / 3) / k])
    return np.column_stack([1.0 - x - y, x, y])


def _sampled_coverage(region, corners, k, name):
    """(c, 3) coverage of the triangles ``corners`` (c, 3, 3) by k**2 centroids,
    and (c,) whether the samples of each were all inside or all outside."""
    bary = _subtriangle_centroids(k)                                  # (q, 3)
    out = np.empty((len(corners), 3))
    uniform = np.empty(len(corners), bool)
    chunk = max(1, 2_000_000 // len(bary))     # about 2M points per call of region
    for a, b in block_ranges(len(corners), chunk):
        c = corners[a:b]
        points = np.einsum("qa,cak->cqk", bary, c).reshape(-1, 3)
        inside = region_mask(region, points, name).reshape(len(c), len(bary))
        out[a:b] = inside @ bary / len(bary)
        count = inside.sum(axis=1)
        uniform[a:b] = (count == 0) | (count == len(bary))
    return out, uniform


def region_coverage(region, template, triangles, name="source") -> np.ndarray:
    """``(m, 3)`` shares ``(1/|T|) int_T phi_a chi dA`` of a region over each triangle.

    ``region(points (k, 3)) -> (k,) bool`` in template coordinates (a
    :class:`MorphogenSource` ``region``), ``template`` (n, 3) [m] the vertices'
    template coordinates, ``triangles`` (m, 3).  ``phi_a`` is the hat function
    of corner ``a`` and ``chi`` the region's indicator, evaluated at the
    centroids of the 64 sub-triangles of each triangle (equal weights; exact
    where a triangle is wholly inside or outside), and of 4096 on the triangles
    whose 64 samples are not all inside or all outside, or disagree with one of
    its corners (the rim's; a band narrower than the samples' spacing along an
    outline of vertices is found by its corners): a straight
    rim parallel to the grid lines, where the errors of the triangles it cuts
    add up, then stays within ~0.1 % of its band's area (measured: a band
    0.05 wide along a 28-square sheet's edge, -1.7 % with 64 points alone).
    Row sums are the produced share of each triangle's area; a production
    source's load is ``sum_T |T| coverage[T, a]`` on the current surface
    (:meth:`skfgrow.diffusion.Diffusion.production`).  Dimensionless.
    """
    X = np.asarray(template, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    corners = X[t]                                                    # (m, 3, 3)
    out, uniform = _sampled_coverage(region, corners, COVERAGE_SUBDIVISIONS, name)
    # a triangle whose samples agree but whose corners do not is cut by a sliver
    # of the region (or of its outside) thinner than the samples' spacing
    inside = out.sum(axis=1) > 0
    at_corners = region_mask(region, X, name)[t]
    rim = np.flatnonzero(~uniform | np.any(at_corners != inside[:, None], axis=1))
    if rim.size:
        out[rim] = _sampled_coverage(region, corners[rim], RIM_SUBDIVISIONS, name)[0]
    return out


def boundary_band(template, triangles, width: float):
    """Region of the points within ``width`` [m] of the boundary of a surface.

    ``template`` (n, 3) [m] and ``triangles`` (m, 3): the surface whose
    boundary edges (every loop: outline and holes) the distance is measured to,
    in template coordinates (a scene's initial front, :attr:`Scene.origin`).
    Returns ``region(points (k, 3)) -> (k,) bool`` for
    :class:`MorphogenSource` ``region``: True where the Euclidean distance to
    the nearest boundary edge is at most ``width``, so a band along the margin
    of any mesh, e.g. one read with :func:`skfgrow.io.read_surface`.  The test
    is exact, not sampled (:func:`skfgrow.mesh.points_near_segments`, the
    measures' boundary band).
    """
    from .mesh import boundary_edges, points_near_segments

    X = np.asarray(template, dtype=float)
    if not (is_real(width) and np.isfinite(width) and width > 0):
        raise ValueError(f"boundary_band: width must be a finite number > 0 [m], got {width!r}")
    e = boundary_edges(np.asarray(triangles, dtype=np.int64))
    if len(e) == 0:
        raise ValueError("boundary_band: the surface is closed (it has no boundary edges)")
    a, b = X[e[:, 0]], X[e[:, 1]]

    def band(points):
        return points_near_segments(np.asarray(points, dtype=float), a, b, float(width))

    return band


def diffusion_sources(masks, specs, production, regions, template, triangles, now=-np.inf) -> list:
    """:class:`skfgrow.diffusion.Source` list of a scene's sources on a diffusion mesh:
    ``masks`` (s, n_d) bool, ``specs`` ``(values, t_start, t_end)`` per source,
    ``production`` and ``regions`` per source, ``template`` (n_d, 3) [m] and
    ``triangles`` (m_d, 3) of the mesh; a production source gets its
    :func:`region_coverage` there, except where its window has closed by the
    time ``now`` [s] (every later step is past ``t_end``, so it releases nothing):
    zeros, which saves the sampling (0.4 s at 47k triangles) on every later remesh."""
    def coverage(k, region, t_end):
        if t_end <= now:
            return np.zeros((len(triangles), 3))
        c = region_coverage(region, template, triangles, f"sources[{k}]")
        if not c.any():
            # it would produce nothing, silently
            raise ValueError(
                f"sources[{k}]: its region has no area on the surface that the coverage's samples "
                f"find ({RIM_SUBDIVISIONS ** 2} per triangle it crosses): it is empty, or a line or "
                f"a point; give it a width (a production rate is per unit area) or hold its vertices "
                f"instead (production=False)")
        return c
    return [Source(mask, vals, t0, t1, coverage=coverage(k, region, t1) if prod else None)
            for k, (mask, (vals, t0, t1), prod, region) in enumerate(zip(masks, specs, production, regions))]


@dataclass
class MorphogenSource:
    """Vertices that hold species concentrations during a time window, or a
    region that produces them (``production``).

    nodes : (n,) bool mask on the initial mesh.
    values : dict species name -> concentration held (a production source:
        rate produced, below).
    t_start, t_end : window [s]: a step acts when its end time lies in
        ``[t_start, t_end)`` (:class:`skfgrow.diffusion.Source`: a window of
        length T acts for T - dt).
    region : optional ``region(points (k, 3)) -> (k,) bool``, the held set as a
        shape in template coordinates (``Scene.origin``, the initial layout
        [m]); ``nodes`` must equal it on the initial mesh.  Without it a remesh
        carries the mask as a vertex flag (a new midpoint is held where both
        ends are), so the held set stays the initial mesh's sample of the
        shape: a disk held on a coarse grid shrinks towards the polygon of its
        fully held triangles as the rim refines (the thin crater's r < 0.2 on
        10 squares: lumped template area 0.120 at the start, 0.060 at 1 s; the
        disk's is 0.126).  With it every remesh re-evaluates the
        region on the new vertices' template coordinates.
    production : False (default, the thesis's): the vertices are held at
        ``values``.  True: the region **produces** morphogen instead, ``values``
        being rates [concentration / s] (amount per unit of current area per
        second, >= 0) and nothing held: each step of ``dt`` releases ``dt`` x rate
        x the region's area (the triangles' shares of it,
        :func:`region_coverage`), so the released dose does not depend on the
        mesh or on the diffusion, which a hold's does (the bulge's: +12.3 % on
        one refinement, ``skfgrow.dose``).  Needs ``region``; ``nodes`` must still
        equal it on the template (the mask is carried as for a hold).  The rate
        is per unit of *current* area because a concentration is not diluted
        when the sheet grows (the thesis's model): every point of the region
        raises its concentration at the rate given, however far it has grown.
        A rate per template area would dilute the new morphogen and not the old.
    """

    nodes: np.ndarray
    values: dict
    t_start: float = 0.0
    t_end: float = np.inf
    region: Callable | None = None
    production: bool = False


@dataclass(frozen=True)
class Incision:
    """A cut of the sheet along a plane of the template layout (thesis 4.7).

    time : when to cut [s]; done at the start of step ``round(time / dt)``
        (an integer step count, so a resumed run cuts at the same step).
    point, normal : the plane, in template coordinates (``Scene.origin``, the
        initial layout) [m], so the cut follows material lines however the
        sheet has deformed or been remeshed.
    box : optional ``(lower (3,), upper (3,))`` in template coordinates [m]:
        only edges inside it are cut (e.g. only the left half, or a slit).

    The mesh must have a line of edges in the plane
    (:func:`skfgrow.incision.plane_cut_edges`); a cut never splits a triangle.
    """

    time: float
    point: tuple = (0.0, 0.0, 0.0)
    normal: tuple = (1.0, 0.0, 0.0)
    box: tuple | None = None


def _same_interpolation(new, old, parent) -> np.ndarray:
    """For every row of the prolongation ``new`` (n_f', n') the row of ``old``
    (n_f, n) that interpolates the same vertices, ``parent`` (n',) mapping the
    new coarse vertices to the old (a cut duplicates vertices, never moves
    them).  Returns ``(n_f',)`` int.  Weights are exact binary fractions, so
    rows match exactly."""
    def keys(P, index):
        P = P.tocsr()
        return [tuple(sorted(zip(index[P.indices[a:b]].tolist(), P.data[a:b].tolist())))
                for a, b in zip(P.indptr[:-1], P.indptr[1:])]
    row = {key: i for i, key in enumerate(keys(old, np.arange(old.shape[1])))}
    try:
        return np.array([row[key] for key in keys(new, np.asarray(parent))], dtype=np.int64)
    except KeyError:
        raise RuntimeError("incision: a refined diffusion vertex of the cut mesh has no "
                           "counterpart on the mesh before the cut") from None


def bool_mask(value, n: int, name: str) -> np.ndarray:
    """``value`` as an ``(n,)`` bool mask, or ValueError naming ``name``.  Integers
    are refused rather than cast: an array of vertex ids of length n would
    otherwise become a mask holding every vertex but those with id 0."""
    mask = np.asarray(value)
    if mask.dtype != bool:
        raise ValueError(f"{name} must be a ({n},) bool mask, got dtype {mask.dtype}"
                         + (f" (vertex ids? mask = np.zeros({n}, bool); mask[ids] = True)"
                            if np.issubdtype(mask.dtype, np.integer) else ""))
    if mask.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {mask.shape}")
    return mask


def _check_parts(shell, material, species, sources, config):
    """The kinds of :class:`Scene`'s arguments, named where wrong."""
    if not isinstance(shell, Shell):
        raise ValueError(f"shell must be a skfgrow.Shell (Shell.from_surface), got {type(shell).__name__}")
    if not isinstance(material, LinearElastic):
        raise ValueError(f"material must be a skfgrow.LinearElastic, got {type(material).__name__}")
    if not isinstance(config, SceneConfig):
        raise ValueError(f"config must be a SceneConfig, got {type(config).__name__}")
    species = tuple(species)
    if not species:
        raise ValueError("species: a scene needs at least one morphogen species (skfgrow.growth.Species)")
    for k, sp in enumerate(species):
        if not isinstance(sp, _growth.Species):
            raise ValueError(f"species[{k}] must be a skfgrow.growth.Species, got {type(sp).__name__}")
    # each species is a frame's point field, beside its absorbed part and the
    # frame's own fields: a name that is one of them would overwrite it
    names = [sp.name for sp in species]
    taken = {"displacement": "the frames' displacement", "normal": "the frames' normal",
             "pinned": "the frames' pinned flag"}
    for name in names:
        taken.setdefault(f"{name}_absorbed", f"the absorbed part of species {name!r}")
    for k, name in enumerate(names):
        if name in names[:k]:
            raise ValueError(f"species[{k}]: the name {name!r} is already species[{names.index(name)}]'s")
        if name in taken:
            raise ValueError(f"species[{k}]: the name {name!r} is {taken[name]} in the output frames; "
                             f"choose another")
    for k, src in enumerate(sources):
        if not isinstance(src, MorphogenSource):
            raise ValueError(f"sources[{k}] must be a MorphogenSource, got {type(src).__name__}")


def _check_source(k, src, mask):
    """A :class:`MorphogenSource`'s values, window and kind (its mask is checked)."""
    if not isinstance(src.production, (bool, np.bool_)):
        raise ValueError(f"sources[{k}].production must be True or False, got {src.production!r}")
    if not isinstance(src.values, dict) or not src.values:
        raise ValueError(f"sources[{k}].values must be a non-empty dict species name -> "
                         f"{'rate' if src.production else 'concentration'}, got {src.values!r}")
    for key, v in src.values.items():
        # NaN marks a species a source does not hold: a NaN given would switch it off
        if not (is_real(v) and np.isfinite(v)):
            raise ValueError(f"sources[{k}].values[{key!r}] must be a finite number, got {v!r}")
    for name in ("t_start", "t_end"):
        v = getattr(src, name)
        if not is_real(v) or np.isnan(v):
            raise ValueError(f"sources[{k}].{name} must be a number [s], got {v!r}")
    if not src.t_start < src.t_end:
        raise ValueError(f"sources[{k}]: t_start ({src.t_start}) must be before t_end ({src.t_end})")
    if not src.production and not mask.any():
        raise ValueError(f"sources[{k}] holds no vertex (its nodes mask is all False on the initial "
                         f"mesh): it would release nothing; a held region needs vertices in it "
                         f"(refine the mesh there or widen the region)")


def _initial_values(key, values, n) -> np.ndarray:
    """``initial[key]`` of a :class:`Scene` as ``(n,)`` finite concentrations."""
    try:
        u = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"initial[{key!r}] must be a number or an ({n},) array, got {values!r}") from None
    if u.shape not in ((), (n,)):
        raise ValueError(f"initial[{key!r}] must be a number or an ({n},) array, got shape {u.shape}")
    u = np.broadcast_to(u, (n,))
    bad = np.flatnonzero(~np.isfinite(u))
    if bad.size:
        raise ValueError(f"initial[{key!r}] is not finite at vertex {int(bad[0])} ({bad.size} vertices)")
    return u


def _check_incision(k, cut):
    """An :class:`Incision`'s time and plane (its edges are looked for on the mesh)."""
    if not isinstance(cut, Incision):
        raise ValueError(f"incisions[{k}] must be an Incision, got {type(cut).__name__}")
    if not (is_real(cut.time) and np.isfinite(cut.time) and cut.time >= 0):
        raise ValueError(f"incisions[{k}].time must be a finite time >= 0 [s], got {cut.time!r}")

    def vector(value, what, finite=True):
        try:
            v = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            v = None
        if v is None or v.shape != (3,) or np.isnan(v).any() or (finite and not np.isfinite(v).all()):
            raise ValueError(f"incisions[{k}].{what} must be a {'finite ' if finite else ''}3-vector "
                             f"[m], got {value!r}")
        return v

    vector(cut.point, "point")
    if not np.linalg.norm(vector(cut.normal, "normal")) > 0:
        raise ValueError(f"incisions[{k}].normal must not be zero")
    if cut.box is not None:
        if len(cut.box) != 2:
            raise ValueError(f"incisions[{k}].box must be (lower (3,), upper (3,)), got {cut.box!r}")
        # infinite bounds leave a side open (a half-space)
        lower = vector(cut.box[0], "box lower corner", finite=False)
        upper = vector(cut.box[1], "box upper corner", finite=False)
        if np.any(lower > upper):
            raise ValueError(f"incisions[{k}].box: lower corner {lower.tolist()} above upper "
                             f"corner {upper.tolist()}")


class Scene:
    """A growing sheet: geometry, material, morphogens and the time loop.

    Parameters
    ----------
    shell : initial rest geometry.
    material : :class:`LinearElastic` (E [Pa], nu, density [kg/m^3]).
    species : morphogen species (:class:`skfgrow.growth.Species`).
    sources : :class:`MorphogenSource` list.
    initial : optional dict species name -> (n,) initial concentration.
    pinned : optional (n,) bool, vertices held fixed.
    polarity : growth polarity, a global 3-vector, (m, 3) or callable (see
        :func:`skfgrow.growth.growth_frames`).
    config : :class:`SceneConfig`.
    incisions : :class:`Incision` list, cuts made during the run.
    imperfection : amplitude [m] of a seeded random displacement of every
        vertex along its normal.  A perfectly flat, symmetric sheet can only
        buckle from round-off; a small imperfection makes the buckling onset
        reproducible.
    seed : seed of the imperfection.
    name : label used in outputs.
    options : the options of the case that built it, name -> value (given or
        default; :attr:`skfgrow.demos.CaseOptions.used`), kept for the record:
        summary.json's ``case_options``, ``skfgrow options``.
    """

    def __init__(self, shell: Shell, material: LinearElastic, species: Sequence, *,
                 sources: Sequence[MorphogenSource] = (), initial=None, pinned=None,
                 polarity=_growth.DEFAULT_POLARITY, config: SceneConfig = SceneConfig(),
                 incisions: Sequence[Incision] = (), imperfection: float = 0.0, seed: int = 0,
                 name: str = "scene", options=None):
        _check_parts(shell, material, species, sources, config)
        self.material = material
        self.species = tuple(species)
        names = [s.name for s in self.species]
        self.config = config
        self.name = name
        self.options = dict(options or {})
        self.polarity = polarity
        self.incisions = tuple(incisions)
        if self.incisions and config.collisions is not None:
            raise ValueError("a scene with incisions cannot have collisions yet: the two lips of a "
                             "fresh cut touch (distance 0 < min_distance), so the barrier is infinite")
        for k, cut in enumerate(self.incisions):
            _check_incision(k, cut)
        n = shell.n_nodes
        # a Shell built from its layers may have them (Shell.from_surface refuses them)
        check_every_vertex_used(n, shell.triangles, "shell")
        morph = np.zeros((n, len(self.species)))
        for key, values in (initial or {}).items():
            morph[:, self._species_index(key)] = _initial_values(key, values, n)
        self.source_specs = []
        #: ``MorphogenSource.production`` of each source
        self.source_production = []
        #: ``MorphogenSource.region`` of each source (None: its mask is a remeshed flag)
        self.source_regions = [src.region for src in sources]
        masks = []
        for k, src in enumerate(sources):
            mask = bool_mask(src.nodes, n, f"sources[{k}].nodes")
            _check_source(k, src, mask)
            vals = np.full(len(self.species), np.nan)
            for key, v in src.values.items():
                vals[self._species_index(key)] = float(v)
            if src.production and src.region is None:
                raise ValueError(f"sources[{k}]: a production source needs a region (its rate is "
                                 f"per unit area of that shape)")
            rates = vals[~np.isnan(vals)]
            if src.production and not np.all(np.isfinite(rates) & (rates >= 0.0)):
                raise ValueError(f"sources[{k}]: production rates must be finite and >= 0, got "
                                 f"{src.values}")
            self.source_specs.append((vals, float(src.t_start), float(src.t_end)))
            self.source_production.append(bool(src.production))
            if src.region is not None:
                inside = region_mask(src.region, shell.front, f"sources[{k}]")
                if not np.array_equal(inside, mask):
                    bad = np.flatnonzero(inside != mask)
                    raise ValueError(f"sources[{k}]: nodes differ from region(template points) at "
                                     f"{bad.size} vertices (first {bad[:5].tolist()})")
            masks.append(mask)
        pinned = np.zeros(n, bool) if pinned is None else bool_mask(pinned, n, "pinned")
        rest = np.stack([shell.front, shell.back])
        if not (is_real(imperfection) and np.isfinite(imperfection) and imperfection >= 0):
            raise ValueError(f"imperfection must be a finite amplitude >= 0 [m], got {imperfection!r}")
        if not is_count(seed):
            raise ValueError(f"seed must be an integer, got {seed!r}")
        if imperfection:
            from .mesh import vertex_normals
            rng = np.random.default_rng(seed)
            offset = imperfection * rng.uniform(-1.0, 1.0, n)[:, None] * vertex_normals(shell.mid, shell.triangles)
            rest = rest + offset[None]
        rg = rest_geometry(rest, shell.triangles, config.formulation)
        # the growth frames are made at every step; a bad polarity fails here, before a run
        _growth.growth_frames(rg.M, polarity)
        #: mean initial thickness [m]
        self.thickness = float(np.mean(np.linalg.norm(shell.front - shell.back, axis=1)))
        # non-adjacent elements of one sheet are about one altitude apart, and
        # the barrier zone (1.5 x the contact distance) must stay well clear of
        # them, or neighbours in the material repel: the distance is capped at
        # 0.2 of the smallest triangle altitude of the initial mesh (and 0.1 of
        # the remesher's size_min: refinement brings altitudes down to ~0.87
        # size_min; measured on the fruit: with 0.3 size_min every barrier pair
        # joined elements < 0.072 apart in the template, i.e. material neighbours)
        from .mesh import triangle_areas, edge_lengths
        longest = edge_lengths(shell.mid, shell.triangles).max(axis=1)
        altitude = float(np.min(2.0 * triangle_areas(shell.mid, shell.triangles) / longest))
        cap = 0.2 * altitude
        if config.remesh is not None:
            cap = min(cap, 0.1 * float(config.remesh.size_min))
        #: contact surface, ``"mid"`` or ``"faces"`` (:mod:`skfgrow.collisions`):
        #: ``CollisionConfig.surface``, where "auto" = "mid" if the thickness fits
        #: under the cap above or ``min_distance`` is given (a mid-surface
        #: distance), else the front and back faces
        self.contact_surface = "mid"
        if config.collisions is not None:
            c = config.collisions
            self.contact_surface = (c.surface if c.surface != "auto" else "mid"
                                    if self.thickness <= cap or c.min_distance is not None else "faces")
        #: default contact distance [m]: on the mid-surface the thickness (layers
        #: touch as solids), on the faces a third of it (the front and back of one
        #: element stay out of each other's barrier zone); both capped as above
        self.contact_distance = min(self.thickness if self.contact_surface == "mid"
                                    else self.thickness / 3.0, cap)
        #: :class:`skfgrow.collisions.ContactReport` of every step with contact
        self.contact_reports = []
        #: remeshes undone because they would have brought two elements closer
        #: than the contact distance
        self.remesh_rejected = 0
        #: remeshes redone with the faces around contact pairs held (:meth:`_contact_zone`)
        self.remesh_held = 0
        #: equilibrium corrections (``equilibrium_iterations``) over the run: made,
        #: cut short by the line search, dropped, and steps that met the tolerance
        self.equilibrium_counts = dict.fromkeys(EQUILIBRIUM_COUNTS, 0)
        self.state = State(rest=rest, world=rest.copy(), velocity=np.zeros_like(rest),
                           world_velocity=np.zeros_like(rest), morphogen=morph,
                           absorbed=np.zeros_like(morph), pinned=pinned,
                           sources=np.array(masks, bool).reshape(len(masks), n),
                           triangles=shell.triangles.copy(), target=initial_target(rg),
                           plastic=np.zeros_like(rg.metric))
        self.origin = shell.front.copy()
        if config.remesh is None and self.incisions:
            from .incision import plane_cut_edges
            for k, cut in enumerate(self.incisions):
                try:
                    plane_cut_edges(self.origin, shell.triangles, cut.point, cut.normal, box=cut.box)
                except ValueError as exc:
                    raise ValueError(f"incisions[{k}]: {exc}") from None
        #: ``(P (n_f, n) sparse, triangles (m_f, 3))`` of the refined diffusion mesh
        #: (:func:`skfgrow.mesh.uniform_prolongation`) of the triangles ``_refined_of``;
        #: None without refinement
        self._refined = self._refined_of = None
        if config.diffusion_refinement:
            self._refresh_refinement()
            self.state.morphogen_fine = self._refined[0] @ morph
        #: keyword arguments of :func:`skfgrow.measures.shape_summary` for this scene
        self.measure_options = {"kind": "sheet"}
        #: :class:`skfgrow.remesh.RemeshReport` of every remesh call
        self.remesh_reports = []
        #: ``(1 + 2 k,)`` per remesh that changed the mesh: its time [s] and
        #: :meth:`morphogen_amount` just before and just after it [concentration x m^2]
        self.remesh_amounts = []
        #: name -> ``probe(scene) -> float``: scalar measures that
        #: :func:`skfgrow.runner.run` records at every frame time into
        #: ``summary.json["history"]`` (e.g. the ripple count of a growing edge)
        self.probes = {}
        #: optional ``(method, why)``: the solver backend (a name of
        #: :data:`skfgrow.solvers.PREFERENCE`) this scene needs to finish as its
        #: case documents, and why; a run on another backend warns before it starts
        self.solver_advice = None
        self.timings = {s: 0.0 for s in STAGES}
        self._names = names
        ratio = config.dt / ABSORPTION_REFERENCE_DT
        #: the species with ``absorption`` converted to the fraction per step of ``dt``
        self.step_species = tuple(replace(sp, absorption=1.0 - (1.0 - sp.absorption) ** ratio)
                                  for sp in self.species)
        self._rebuild_topology(rg)
        if self._contact is not None:
            self._check_contact_start()

    # ------------------------------------------------------------------ set-up
    def _check_contact_start(self):
        """Refuse a contact set-up that cannot run: on the faces surface a barrier
        zone reaching across the sheet (the front and back of one element would
        repel each other for ever, thickening it), or a first state already
        within ``min_distance`` (the barrier is undefined there)."""
        c, s = self._contact, self.state
        if c.surface == "faces":
            thinnest = float(np.linalg.norm(s.rest[0] - s.rest[1], axis=1).min())
            if not c.dmin + c.dhat < thinnest:
                raise ValueError(f"CollisionConfig: on the faces surface min_distance + activation "
                                 f"({c.dmin:.4g} + {c.dhat:.4g} m) must stay below the sheet's "
                                 f"thickness ({thinnest:.4g} m at its thinnest): the front and back "
                                 f"of one element would be in contact; lower them, or use "
                                 f"surface='mid'")
        if not c.minimum_distance(s.rest) > c.dmin:
            raise ValueError(f"CollisionConfig: at the start {c.overlap_message(s.rest)}")

    def _species_index(self, key) -> int:
        names = [s.name for s in self.species]
        if key not in names:
            raise ValueError(f"unknown species {key!r}; scene has {names}")
        return names.index(key)

    def _rebuild_topology(self, rg=None, remeshed=False):
        """(Re)build every cache that depends only on the triangles (``remeshed``:
        they come from the remesher, manifold and consistently oriented by construction)."""
        s = self.state
        self._embedder = EmbeddingSolver(s.triangles, s.n_nodes, self.material, self.config.formulation,
                                         alpha=self.config.damping_alpha, beta=self.config.damping_beta,
                                         solver=self.config.solver)
        self._rg = rg
        self._world = None
        if self.solves_world:
            self._world = CorotatedWorld(s.triangles, s.n_nodes, self.material, self.config.formulation,
                                         alpha=self.config.damping_alpha, beta=self.config.damping_beta,
                                         solver=self.config.solver)
        self._contact = None
        if self.config.collisions is not None:
            from .collisions import Contact
            self._contact = Contact(s.triangles, s.n_nodes, self.config.collisions,
                                    self.contact_distance, surface=self.contact_surface,
                                    reference=self._contact_reference(self.origin, s.triangles))
        self._refresh_refinement()
        points, triangles, template, masks = self.diffusion_mesh()
        sources = diffusion_sources(masks, self.source_specs, self.source_production,
                                    self.source_regions, template, triangles, now=float(s.time))
        h = self.config.dt / self.config.diffusion_substeps
        self._diffusion = Diffusion(points, triangles, [sp.diffusion for sp in self.species], h,
                                    sources, solver=self.config.solver, validate=not remeshed,
                                    mass=self.config.diffusion_mass)

    def _refresh_refinement(self):
        """Build the refined diffusion mesh of the state's triangles, unless it is
        built already (a cut or a remesh builds it to carry the field; a resume or
        a failed step's restore swaps the triangles)."""
        s = self.state
        if not self.config.diffusion_refinement or self._refined_of is s.triangles:
            return
        from .mesh import uniform_prolongation
        self._refined = uniform_prolongation(s.triangles, s.n_nodes, self.config.diffusion_refinement)
        self._refined_of = s.triangles

    def diffusion_mesh(self):
        """The surface the diffusion runs on now: ``(points (n_d, 3) [m],
        triangles (m_d, 3), template points (n_d, 3) [m], source masks (s, n_d) bool)``.

        The grown front surface (:meth:`grown_front`) and the state's held sets, or with
        ``SceneConfig.diffusion_refinement`` their uniform refinement: a source
        with a ``region`` holds that shape on the refined vertices' template
        coordinates, one without its flag as a remesh carries it
        (:func:`skfgrow.mesh.carry_flag`).
        """
        s = self.state
        if self._refined is None:
            return self.grown_front(), s.triangles, self.origin, s.sources
        from .mesh import carry_flag
        P, triangles = self._refined
        template = P @ self.origin
        masks = np.array([carry_flag(P, mask) if region is None else
                          region_mask(region, template, f"sources[{k}]")
                          for k, (mask, region) in enumerate(zip(s.sources, self.source_regions))],
                         bool).reshape(len(s.sources), len(template))
        return self._diffusion_points(), triangles, template, masks

    def grown_front(self) -> np.ndarray:
        """(n, 3) [m] the front surface of the grown sheet, where the morphogen
        diffuses: the rest configuration's, which the plastic embedding grows
        (thesis 3.6-3.7), or with ``embedding="multiplicative"``, whose rest
        configuration stays the template (F = Fe Fp), the world's."""
        s = self.state
        return s.world[0] if self.config.embedding == "multiplicative" else s.rest[0]

    def _diffusion_points(self):
        """Vertices of the diffusion mesh on the grown front surface (n_d, 3) [m]."""
        front = self.grown_front()
        return front if self._refined is None else self._refined[0] @ front

    def morphogen_amount(self) -> np.ndarray:
        """Amount of each species on the sheet now, ``sum_i A_i u_i`` over the
        diffusion mesh's vertices with its lumped masses on the grown front
        surface (:meth:`grown_front`), (k,) [concentration x m^2]: what the diffusion conserves
        without sources (:class:`skfgrow.diffusion.Diffusion`), and with the
        barycentric mass the integral of the P1 field."""
        triangles = self.state.triangles if self._refined is None else self._refined[1]
        mass = lumped_mass(self._diffusion_points(), triangles, self.config.diffusion_mass)
        return mass @ self._diffusion_field()

    def _diffusion_field(self):
        """Concentrations on the diffusion mesh's vertices (n_d, k)."""
        s = self.state
        return s.morphogen if self._refined is None else s.morphogen_fine

    def _to_shell(self, amount):
        """Per-vertex ``amount`` (n_d, k) of the diffusion mesh on the shell's vertices:
        the lumped L2 projection ``P^T (A_f a) / (P^T A_f)``, which keeps
        ``sum A a`` (concentration x area) exactly."""
        if self._refined is None:
            return amount
        P = self._refined[0]
        # the masses of the current surface (a no-op after this step's diffusion)
        self._diffusion.update_mesh(self._diffusion_points())
        mass = self._diffusion.mass
        return (P.T @ (mass[:, None] * amount)) / (P.T @ mass)[:, None]

    @property
    def solves_world(self) -> bool:
        """Whether the world configuration needs its own solve (external forces)."""
        return self.config.embedding == "multiplicative" or self.config.gravity is not None

    # ------------------------------------------------------------------ Algorithm 1
    def step(self) -> None:
        """Advance one time step (thesis Algorithm 1).

        If anything raises during the step (GrowthError, KeyboardInterrupt, ...)
        the state of the last complete step is restored before re-raising.
        """
        s = self.state
        good, good_origin = s.copy(), self.origin
        counted = self._counts()
        try:
            self._incise()
            self._remesh()
            self._diffuse()
            self._grow()
            self._embed()
            self._advance_world()
            self._collide()
            self._check()
        except BaseException:
            # any failure or interrupt mid-step (GrowthError, Ctrl-C, a solver
            # error) leaves the scene at the last complete step
            topology_changed = self.state.triangles is not good.triangles and (
                self.state.triangles.shape != good.triangles.shape
                or not np.array_equal(self.state.triangles, good.triangles))
            self.state, self.origin = good, good_origin
            # and counts what was done only (a resumed run repeats the step)
            self._restore_counts(counted)
            if topology_changed:
                self._rebuild_topology()
            else:
                self._rg = None
            raise
        s = self.state
        s.step += 1
        s.time = s.step * self.config.dt

    def _failing_step(self) -> str:
        """'step k (t = t0 s)': the step being made (the state holds k - 1 complete
        steps and the time t0 it started from), as the runner names other failures."""
        return f"step {self.state.step + 1} (t = {self.state.time:.6g} s)"

    def _counts(self):
        """What :meth:`step` counts (wall times aside), to undo a failed step's share."""
        return (len(self.remesh_reports), len(self.remesh_amounts), len(self.contact_reports),
                self.remesh_rejected, self.remesh_held, dict(self.equilibrium_counts))

    def _restore_counts(self, counted):
        n_remesh, n_amounts, n_contact, self.remesh_rejected, self.remesh_held, counts = counted
        del self.remesh_reports[n_remesh:], self.remesh_amounts[n_amounts:], self.contact_reports[n_contact:]
        self.equilibrium_counts.update(counts)

    def _timed(self, stage, t0):
        self.timings[stage] += _time.perf_counter() - t0

    @property
    def remesh_every(self) -> int:
        """Steps between remeshes (>= 1)."""
        return max(1, int(round(self.config.remesh_interval / self.config.dt)))

    def _incise(self):
        """Scheduled cuts (thesis 4.7), before Algorithm 1 proper; timed as MESH."""
        s = self.state
        due = [c for c in self.incisions
               if int(round(c.time / self.config.dt)) == s.step]
        if not due:
            return
        from .incision import plane_cut_edges
        t0 = _time.perf_counter()
        for cut in due:
            # each cut sees the topology the previous one left (incise replaces the state)
            try:
                edges = plane_cut_edges(self.origin, self.state.triangles, cut.point, cut.normal,
                                        box=cut.box)
            except ValueError as exc:
                raise GrowthError(f"{self._failing_step()}: incision {cut}: {exc}") from None
            self.incise(edges)
        self._timed("MESH", t0)

    def incise(self, edges) -> int:
        """Cut the sheet along ``edges (k, 2)`` (interior edges) now.

        Vertices on the cut are split (:func:`skfgrow.incision.incise`):
        every per-vertex array of the state and the template coordinates are
        copied to the new vertices; the elements and their integration-point
        data are unchanged (a cut moves no material).  Returns the number of
        vertices added.
        """
        from .incision import incise
        s = self.state
        triangles, parent = incise(s.triangles, s.n_nodes, edges)
        fine = s.morphogen_fine
        if self._refined is not None:
            # the refined diffusion mesh of the cut mesh: each of its vertices is one
            # of the old refined mesh's (the same interpolation of parent vertices)
            from .mesh import uniform_prolongation
            old = self._refined[0]
            self._refined = uniform_prolongation(triangles, len(parent), self.config.diffusion_refinement)
            self._refined_of = triangles
            fine = fine[_same_interpolation(self._refined[0], old, parent)]
        self.state = State(rest=s.rest[:, parent], world=s.world[:, parent],
                           velocity=s.velocity[:, parent], world_velocity=s.world_velocity[:, parent],
                           morphogen=s.morphogen[parent], absorbed=s.absorbed[parent],
                           pinned=s.pinned[parent],
                           sources=s.sources[:, parent], triangles=triangles, target=s.target,
                           plastic=s.plastic, time=s.time, step=s.step, morphogen_fine=fine)
        self.origin = self.origin[parent]
        self._rebuild_topology()
        return len(parent) - len(s.rest[0])

    def _remesh(self):
        """Line 2: strain-aware remeshing, every ``remesh_every`` steps when configured."""
        cfg = self.config.remesh
        s = self.state
        if cfg is None or s.step % self.remesh_every:
            return
        from .remesh import HOLD_FLAG, MeshFields, remesh
        from .embedding import residual_strain
        from .shell.metric import local_to_covariant
        t0 = _time.perf_counter()
        rg = self._rest_geometry()
        F = rg.geom.frame                                        # (m, 9, 3, 3) rows t1, t2, n
        Ft = np.swapaxes(F, -1, -2)
        face_points = {"plastic": Ft @ residual_strain(rg, s.target) @ F}
        if self.config.embedding == "multiplicative":
            E = rg.frame[:, None]
            face_points["accumulated"] = np.swapaxes(E, -1, -2) @ s.plastic @ E
        vertex = {"rest_front": s.rest[0], "rest_back": s.rest[1],
                  "world_front": s.world[0], "world_back": s.world[1],
                  "velocity_front": s.velocity[0], "velocity_back": s.velocity[1],
                  "world_velocity_front": s.world_velocity[0], "world_velocity_back": s.world_velocity[1],
                  "morphogen": s.morphogen, "absorbed": s.absorbed, "origin": self.origin}
        flags = {"pinned": s.pinned}
        flags.update({f"source{k}": mask for k, mask in enumerate(s.sources)})
        new, report = remesh(MeshFields(s.triangles, vertex, flags, face_points), cfg)
        if report.changed and self._contact is not None and not self._remesh_keeps_contact(new):
            # Smaller elements turn material neighbours into non-adjacent pairs,
            # a flip or a collapse moves the surface: on touching layers that can
            # bring two elements closer than min_distance, where the barrier is
            # undefined.  Remesh again with the faces around every pair within
            # reach held as they are (the rest of the sheet still adapts); if
            # even that comes too close, keep the old mesh.
            flags[HOLD_FLAG] = self._contact_zone(s)
            new, report = remesh(MeshFields(s.triangles, vertex, flags, face_points), cfg)
            if report.changed and not self._remesh_keeps_contact(new):
                self.remesh_reports.append(report)
                self.remesh_rejected += 1
                self._timed("MESH", t0)
                return
            self.remesh_held += int(report.changed)
        self.remesh_reports.append(report)
        if report.changed:
            before = self.morphogen_amount()
            v = new.vertex
            rest = np.stack([v["rest_front"], v["rest_back"]])
            try:
                rg_new = rest_geometry(rest, new.triangles, self.config.formulation)
            except ValueError as exc:
                raise GrowthError(f"{self._failing_step()}: remeshing produced {exc}") from None
            # A face identical to an input face (same vertices, same order,
            # values copied bit for bit) keeps its target metric exactly; only
            # the changed faces go through the frame -> covariant conversion.
            origin = report.face_origin
            todo = np.flatnonzero(origin < 0)
            target = s.target[np.maximum(origin, 0)]
            Fn = rg_new.geom.frame[todo]
            eps = Fn @ new.face_points["plastic"][todo] @ np.swapaxes(Fn, -1, -2)
            target[todo] = rg_new.metric[todo] + 2.0 * local_to_covariant(eps, rg_new.G[todo], Fn)
            plastic = np.zeros_like(target)
            if "accumulated" in new.face_points:
                plastic = s.plastic[np.maximum(origin, 0)]
                E = rg_new.frame[todo, None]
                plastic[todo] = E @ new.face_points["accumulated"][todo] @ np.swapaxes(E, -1, -2)
            sources = np.array([new.flags[f"source{k}"] if region is None else
                                region_mask(region, v["origin"], f"sources[{k}]")
                                for k, region in enumerate(self.source_regions)], bool)
            morphogen = v["morphogen"].reshape(len(rest[0]), -1)
            fine, refined = self._remesh_fine(new.triangles, v["origin"])
            if refined is not None:
                morphogen = fine[:len(rest[0])].copy()
            self.state = State(rest=rest, world=np.stack([v["world_front"], v["world_back"]]),
                               velocity=np.stack([v["velocity_front"], v["velocity_back"]]),
                               world_velocity=np.stack([v["world_velocity_front"], v["world_velocity_back"]]),
                               morphogen=morphogen,
                               absorbed=v["absorbed"].reshape(len(rest[0]), -1),
                               pinned=new.flags["pinned"],
                               sources=sources.reshape(len(s.sources), len(rest[0])),
                               triangles=new.triangles, target=target, plastic=plastic,
                               time=s.time, step=s.step, morphogen_fine=fine)
            self.origin = v["origin"]
            if refined is not None:
                self._refined, self._refined_of = refined, self.state.triangles
            self._rebuild_topology(rg_new, remeshed=True)
            # what the transfer made of the morphogen (the run's summary reports it)
            self.remesh_amounts.append(np.concatenate([[s.time], before, self.morphogen_amount()]))
        self._timed("MESH", t0)

    def _remesh_fine(self, triangles, origin):
        """The refined field carried to the refined mesh of a remeshed shell
        (``triangles (m', 3)``, template points ``origin (n', 3)``): ``(field
        (n_f', k), (P', refined triangles))``, or ``(State.morphogen_fine, None)``
        without refinement.  Each new refined vertex takes the old refined field's linear
        interpolant at its template position
        (:func:`skfgrow.remesh.transfer.p1_transfer`): a vertex the remesh left
        in place keeps its value exactly, and a field linear in the template
        coordinates is carried exactly."""
        s = self.state
        if self._refined is None:
            return s.morphogen_fine, None
        from .mesh import uniform_prolongation
        from .remesh.transfer import p1_transfer
        P, fine = self._refined
        P_new, fine_new = uniform_prolongation(triangles, len(origin), self.config.diffusion_refinement)
        return p1_transfer(P @ self.origin, fine, s.morphogen_fine, P_new @ origin), (P_new, fine_new)

    def _contact_reference(self, origin, triangles):
        """Reference configuration of the collision mesh from the template
        coordinates ``origin (n, 3)`` (None before the template exists): the
        template itself on the mid-surface; for the faces, a back layer one
        thickness behind it."""
        if origin.shape != (triangles.max() + 1, 3):
            return None
        if self.contact_surface == "mid":
            return origin
        from .mesh import vertex_normals
        return np.stack([origin, origin - self.thickness * vertex_normals(origin, triangles)])

    def _contact_zone(self, s) -> np.ndarray:
        """(n,) bool: vertices of the faces that touch a contact pair within
        ``min_distance + 2 activation`` (the margin covers the pairs that finer
        elements and the small motions of flips and collapses bring closer)."""
        near = self._contact.vertices_in_reach(s.rest, 2.0 * self._contact.dhat)
        zone = np.zeros_like(near)
        zone[s.triangles[near[s.triangles].any(axis=1)].ravel()] = True
        return zone

    def _remesh_keeps_contact(self, new) -> bool:
        """Whether a remeshed state keeps every pair of elements beyond min_distance."""
        from .collisions import Contact
        v = new.vertex
        rest = np.stack([v["rest_front"], v["rest_back"]])
        probe = Contact(new.triangles, rest.shape[1], self.config.collisions, self.contact_distance,
                        surface=self.contact_surface,
                        reference=self._contact_reference(v["origin"], new.triangles))
        return probe.minimum_distance(rest) > probe.dmin and not probe.has_intersections(rest)

    def _diffuse(self):
        """Line 3: morphogen diffusion on the current front surface."""
        t0 = _time.perf_counter()
        s = self.state
        if np.any([sp.diffusion > 0 for sp in self.species]) or len(self.source_specs):
            self._diffusion.update_mesh(self._diffusion_points())
            h = self.config.dt / self.config.diffusion_substeps
            t = s.time
            u = self._diffusion_field()
            for _ in range(self.config.diffusion_substeps):
                u = self._diffusion.step(u, t)
                t += h
            self._set_morphogen(u)
        self._timed("DIFF", t0)

    def _set_morphogen(self, u):
        """Store the diffusion mesh's concentrations ``u`` (n_d, k); the shell's
        vertices are the refined mesh's first ones."""
        s = self.state
        if self._refined is None:
            s.morphogen = u
        else:
            s.morphogen_fine = u
            s.morphogen = u[:s.n_nodes].copy()

    def _grow(self):
        """Line 4: absorb a fraction of each morphogen into the target metric."""
        t0 = _time.perf_counter()
        s = self.state
        u, absorbed = _growth.absorb(self._diffusion_field(), self.step_species)
        self._set_morphogen(u)
        absorbed = self._to_shell(absorbed)
        s.absorbed = s.absorbed + absorbed
        if np.any(absorbed):
            rg = self._rest_geometry()
            frames = _growth.growth_frames(rg.M, self.polarity)
            inc = _growth.plastic_increment(absorbed, s.triangles, self.step_species, frames,
                                            rule=get_formulation(self.config.formulation).quadrature,
                                            bend_profile=self.config.bend_profile)
            if self.config.embedding == "multiplicative":
                s.plastic = s.plastic + inc          # F = Fe Fp: Fp accumulates, rest stays
            else:
                s.target = add_growth(rg, s.target, inc)
        self._timed("MISC", t0)

    def _rest_geometry(self):
        if self._rg is None:
            s = self.state
            try:
                self._rg = rest_geometry(s.rest, s.triangles, self.config.formulation)
            except InvertedWedgeError as exc:
                bad = exc.elements
                M, D = front_back_to_mid_dir(s.rest[:, s.triangles[bad]])
                why = describe_wedges(M, D, vertices=s.triangles[bad], elements=bad)
                raise GrowthError(f"{self._failing_step()}: {exc}. {why}") from None
            except ValueError as exc:
                raise GrowthError(f"{self._failing_step()}: {exc}") from None
        return self._rg

    def _embed(self):
        """Lines 5-6: plastic forces and the implicit advance of the rest configuration."""
        s = self.state
        if self.config.embedding == "multiplicative":
            return                                   # the rest configuration is the fixed template
        rg = self._rest_geometry()
        embedder = self._embedder
        before = {k: getattr(embedder, attr) for k, attr in EQUILIBRIUM_COUNTS.items()}
        try:
            s.rest, s.velocity, _ = embedder.step(s.rest, s.velocity, s.target, self.config.dt,
                                                  iterations=self.config.equilibrium_iterations,
                                                  tolerance=self.config.equilibrium_tolerance,
                                                  pinned=s.pinned, rg=rg, timings=self.timings,
                                                  contact=self._contact)
        except RuntimeError as exc:
            from .collisions import ContactError
            if isinstance(exc, ContactError):
                raise GrowthError(f"{self._failing_step()}: contact: {exc}") from None
            raise
        for k, attr in EQUILIBRIUM_COUNTS.items():
            self.equilibrium_counts[k] += getattr(embedder, attr) - before[k]
        # the corrections already built the new rest geometry (None without them)
        self._rg = embedder.last_geometry

    def _advance_world(self):
        """Line 7: world configuration; mirrors the rest shape unless external forces act."""
        s = self.state
        if not self.solves_world:
            t0 = _time.perf_counter()
            s.world = s.rest.copy()
            self._timed("MISC", t0)
            return
        f_ext = None
        if self.config.gravity is not None:
            lumped = self._embedder_masses()
            f_ext = lumped[..., None] * np.asarray(self.config.gravity, float)
        plastic = s.plastic if self.config.embedding == "multiplicative" else None
        s.world, s.world_velocity = self._world.step(s.rest, s.world, s.world_velocity, self.config.dt,
                                                     plastic=plastic, f_ext=f_ext, pinned=s.pinned,
                                                     timings=self.timings)

    def _embedder_masses(self):
        from .embedding import lumped_masses
        s = self.state
        return lumped_masses(s.rest, s.triangles, self.material.density,
                             get_formulation(self.config.formulation).quadrature)

    def _collide(self):
        """Line 8: collisions.  The barrier and the CCD filter act inside the
        embedding solve (line 6), where the sheet moves; here the step's
        contact report is kept.  No contact configured -> nothing at all."""
        if self._contact is not None and self._embedder.last_contact is not None:
            self.contact_reports.append(self._embedder.last_contact)

    def _check(self):
        s = self.state
        try:
            s.check_finite()
        except FloatingPointError as exc:
            raise GrowthError(f"{self._failing_step()}: {exc}; the step was undone") from None
        self._rest_geometry()     # raises GrowthError naming inverted elements

    # ------------------------------------------------------------------ diagnostics
    def residual_strain(self) -> np.ndarray:
        """(m, 9, 3, 3) residual plastic strain in element frames."""
        return residual_in_element_frame(self._rest_geometry(), self.state.target)

    def point_data(self) -> dict:
        s = self.state
        from .mesh import vertex_normals
        data = {sp.name: s.morphogen[:, k] for k, sp in enumerate(self.species)}
        data.update({f"{sp.name}_absorbed": s.absorbed[:, k] for k, sp in enumerate(self.species)})
        data["displacement"] = s.world[0] - self.origin if self.origin.shape == s.world[0].shape \
            else np.zeros_like(s.world[0])
        data["normal"] = vertex_normals(s.world[0], s.triangles)
        data["pinned"] = s.pinned.astype(np.uint8)
        return data

    def cell_data(self) -> dict:
        from .mesh import triangle_quality
        s = self.state
        eps = self.residual_strain()
        mag = np.sqrt(np.einsum("eqij,eqij->eq", eps, eps)).mean(axis=1)
        # the stress the plastic forces integrate, with the element's own law (plane
        # stress and the transverse-shear scaling for "ans"; a 3-D law, used before
        # 2026-12-25, overstated it by up to 63 %)
        sigma = residual_stress(self._rest_geometry(), s.target, self.material, self.config.formulation)
        smag = np.sqrt(np.einsum("eqij,eqij->eq", sigma, sigma)).mean(axis=1)
        # where the mesh does not resolve the shape: the largest director tilt
        # of each rest wedge and the largest bend angle across its edges [deg]
        from .measures import face_bend_angles, wedge_director_tilts
        tilt = wedge_director_tilts(s.rest[0], s.rest[1], s.triangles).max(axis=1)
        bend = face_bend_angles(0.5 * (s.rest[0] + s.rest[1]), s.triangles, validate=False)
        return {"plastic_strain": mag, "residual_stress": smag,
                "quality": triangle_quality(s.world[0], s.triangles),
                "director_tilt": tilt, "bend_angle": bend}
