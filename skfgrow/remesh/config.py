"""Configuration, input state and report of the adaptive remesher.

All lengths are in model units (the units of the rest positions); sizing
tensors are in length**-2; strains and normal changes are dimensionless;
``refine_velocity`` is a velocity (length/time): the velocity difference
allowed across one target edge.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..checks import is_count, is_real

__all__ = ["RemeshConfig", "MeshFields", "RemeshReport", "REQUIRED_VERTEX_FIELDS", "HOLD_FLAG"]

#: vertex arrays every :class:`MeshFields` must carry, each ``(n, 3)``.
REQUIRED_VERTEX_FIELDS = ("rest_front", "rest_back", "world_front", "world_back")

#: vertex flag that also holds faces (see :class:`MeshFields`)
HOLD_FLAG = "hold"


@dataclass(frozen=True)
class RemeshConfig:
    """Parameters of the strain-aware adaptive remesher (thesis 3.8).

    Sizing (3.8.1)
    --------------
    size_min, size_max : float
        Smallest and largest target edge length (model length units); the
        sizing eigenvalues are clamped to ``[size_max**-2, size_min**-2]``.
    aspect_min : float
        Smallest admitted aspect ratio, in ``(0, 1]``: the smaller sizing
        eigenvalue is raised to ``aspect_min**2`` times the larger (thesis
        text 0.5; the thesis code forced 1, a defect), and collapses/flips may
        not create faces whose metric-space quality ``12 sqrt(3) A / P**2``
        is below it unless the patch was worse before.
    refine_angle : float
        ``Delta n_max`` (dimensionless normal change per target edge) of the
        curvature metric; ``None`` switches the metric off.
    refine_velocity : float
        ``Delta v_max`` (length/time) of the velocity-gradient metric, used
        only when the vertex fields contain ``"velocity_front"``.
    refine_plastic : float
        ``s_max`` (dimensionless strain per target edge) of the plastic-strain
        metric, used when ``face_points`` contains ``"plastic"``; ``None``
        switches it off.
    refine_elastic : float or None
        Strain scale of the elastic (Green-Lagrange, world vs rest) metric;
        off by default.
    curvature_from : {"world", "rest"}
        Which front surface's vertex normals give the normal gradient
        (always taken with respect to rest coordinates). The thesis (3.8.1.1)
        and ARCSim use the world normals, so buckles in the world shape
        refine; ``"rest"`` measures the curvature of the rest configuration.
    strain_abs : {"spectral", "elementwise"}
        How ``abs`` in ``P = abs(mean sym(eps))`` is taken. ``"spectral"``
        (default) takes absolute eigenvalues, which is rotation and mirror
        invariant (then ``P^T P = sym(eps)^2``); ``"elementwise"`` is the
        thesis text literally, in the global axes, and depends on the axes.

    Operations (3.8.2)
    ------------------
    hysteresis : float
        ``h``: a collapse may not create an edge of size ``> 1 - h``.
    collapse : {"endpoint", "midpoint", "none"}
        ``"endpoint"`` moves one vertex onto the other (thesis default);
        ``"midpoint"`` merges both into their midpoint (symmetry preserving,
        and it coarsens regular grids further; on the boundary only along
        straight stretches; falls back to endpoint towards a boundary,
        corner or flagged vertex); ``"none"`` disables coarsening.
    split, flip : bool
        Enable bisection / edge flips.
    flip_tolerance : float
        A flip fires when the metric-space sine of the sum of the two angles
        opposite the edge is below ``-flip_tolerance`` (Bossen-Heckbert
        criterion of the thesis, normalised to be scale free), i.e. the
        angles sum to more than about ``pi + flip_tolerance``.
    keep_integral : tuple of str
        Vertex fields (names in :attr:`MeshFields.vertex`; absent ones are
        skipped) whose P1 integral flips and collapses must keep.  A flip
        keeps the vertex values and re-triangulates its quad, a collapse
        moves a vertex and its value, and both change the integral of a field
        that is not linear across the faces they change (next to a source
        that holds a line of vertices: measured up to 10 % of a morphogen's
        amount in one remesh, docs/verification.md section 11).  Refused where,
        in any component, ``|change| > keep_integral_tolerance * area *
        max |field|`` (the faces' area before, the field's largest magnitude on
        the whole mesh, so that where a field is absent nothing is refused).
        Splits keep every integral exactly.  Default ``("morphogen",)``, the
        scene's concentrations; ``()`` switches it off.
    keep_integral_tolerance : float
        See ``keep_integral``.  Default 0.01.  A tighter tolerance refuses
        the flips of smooth fields too: on a perturbed 12 x 12 grid a
        Gaussian bump 3.6 elements wide (1/e radius) keeps 92-96 % of its
        flips at 0.01 and about half at 0.003, one 6 elements wide all of
        them at 0.01.  A looser one lets sharp fields move.
    keep_integral_budget : float or None
        The bound on the operations of one remesh call together: their net
        change of a field's integral stays within ``keep_integral_budget *
        integral of |field|`` (at the call's start, rest front surface; each
        component).  Per operation the bound above holds, but many small
        changes of one sign add up: about 250 midpoint collapses around a
        one-vertex peak, each within it, moved the peak's integral by +14 %
        at keep_integral_tolerance 0.01 (tests/test_scene_remesh.py).  Once
        the budget is spent, the operations that would spend more are
        refused (smallest changes first admitted; counted as
        ``"integral_budget"`` in :attr:`RemeshReport.rejected`).  Default 0.01,
        the run's warning threshold (skfgrow.runner.REMESH_AMOUNT_TOLERANCE);
        None: no budget (as before 2026-12-25).  Neither bound counts the change
        that the area a boundary shortcut cuts off carries at the field's mean
        (a collapse on a curved boundary; the boundary tests bound that area):
        coarsening a 12-ring disk to ``size_max`` 0.5 lowers the integral of a
        constant field by 6.2 % (endpoint collapses) with no refusal.
    flip_max_dihedral : float
        Only quads whose two faces' normals differ by at most this angle
        (radians, in rest and in world space) may flip: flipping a non-planar
        quad changes the surface, a ridge becoming a valley, which on a
        faceted curved surface feeds the curvature metric and would refine
        without end.
    area_min_factor : float
        Faces created by collapses and flips must have an area of at least
        ``area_min_factor * size_min**2`` in rest and world space (thesis
        code 0.1 for collapses; 0.01 here so that longest-edge bisection of
        admissible faces, which halves areas, never produces faces below it).
    corner_angle : float
        Boundary vertices where the boundary turns by this angle or more
        (radians) are corners and are never removed. Other boundary vertices
        may be removed along a boundary edge, which shortcuts the polyline by
        at most ``|edge| * sin(corner_angle)``; surviving and new boundary
        vertices always lie on the old polyline.
    wedge_min : float
        Smallest cosine, at the element's integration points, between a
        wedge's level-surface normal and its thickness direction (the sign of
        its Jacobian; see :func:`skfgrow.remesh.operations.wedge_cosine`) that
        splits, flips and collapses may create, in rest and world space,
        unless the faces they replace were worse (never below 0, which the
        element kernels reject). Directors (front - back) tilt against the
        faces of a sharply folded thin sheet; its front triangles alone do not
        show an inverted wedge.
    normal_dot_min : float
        A collapse or flip is refused if a changed face's unit normal (rest or
        world) has a dot product below this with its normal before.
    max_rounds : int
        Upper bound on split rounds and collapse rounds per pass.
    max_flip_rounds : int
        Upper bound on flip rounds after each split/collapse round.
    max_passes : int
        The remesher repeats analysis + operations on its own output until a
        pass changes nothing (then a second call is a no-op) or this many
        passes ran (curvature sizing on a coarse, faceted surface can need
        several: new midpoints sit on chords).  Default 3: on a rippled
        surface the analysis of a flipped or split pair differs from its
        parents', and passes can enter a limit cycle.  Measured on the ripple
        cascade's last state (22k faces): after 3, 6 or 12 passes the mesh has
        the same 21 923 faces and one more pass would still do 3 splits,
        5 flips and 2 collapses; with 6 passes (the default until 2026-12-18),
        77 of its 84 remesh calls ran all 6.  :attr:`RemeshReport.converged` tells, and
        ``summary.json["remesh"]["calls_not_converged"]`` counts such calls.
    transfer : {"idw", "conservative"}
        Resampling of ``face_points`` (3.8.3).
    idw_neighbours : int
        Number of nearest old integration points of the thesis's IDW (6).
    """

    size_min: float
    size_max: float
    aspect_min: float = 0.5
    refine_angle: float | None = 0.2
    refine_velocity: float | None = 0.01
    refine_plastic: float | None = 1.0
    refine_elastic: float | None = None
    curvature_from: str = "world"
    strain_abs: str = "spectral"
    hysteresis: float = 0.2
    collapse: str = "endpoint"
    split: bool = True
    flip: bool = True
    flip_tolerance: float = 0.01
    keep_integral: tuple = ("morphogen",)
    keep_integral_tolerance: float = 0.01
    keep_integral_budget: float | None = 0.01
    flip_max_dihedral: float = 0.05
    area_min_factor: float = 0.01
    corner_angle: float = float(np.radians(10.0))
    normal_dot_min: float = 0.0
    wedge_min: float = 0.1
    max_rounds: int = 200
    max_flip_rounds: int = 20
    max_passes: int = 3
    transfer: str = "idw"
    idw_neighbours: int = 6

    def __post_init__(self):
        for name in ("size_min", "size_max", "aspect_min", "refine_angle", "refine_velocity",
                     "refine_plastic", "refine_elastic", "hysteresis", "flip_tolerance",
                     "keep_integral_tolerance", "flip_max_dihedral", "area_min_factor", "corner_angle",
                     "keep_integral_budget", "wedge_min", "normal_dot_min"):
            v = getattr(self, name)
            if v is not None and not is_real(v):
                raise ValueError(f"RemeshConfig.{name} must be a number, got {v!r}")

        def positive(name):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"RemeshConfig.{name} must be positive and finite, got {v!r}")

        for name in ("size_min", "size_max"):
            positive(name)
        if self.size_min > self.size_max:
            raise ValueError(f"RemeshConfig.size_min ({self.size_min}) > size_max ({self.size_max})")
        if not (0.0 < self.aspect_min <= 1.0):
            raise ValueError(f"RemeshConfig.aspect_min must lie in (0, 1], got {self.aspect_min!r}")
        for name in ("refine_angle", "refine_velocity", "refine_plastic", "refine_elastic"):
            if getattr(self, name) is not None:
                positive(name)
        if not (0.0 <= self.hysteresis < 1.0):
            raise ValueError(f"RemeshConfig.hysteresis must lie in [0, 1), got {self.hysteresis!r}")
        choices = {"collapse": ("endpoint", "midpoint", "none"), "transfer": ("idw", "conservative"),
                   "curvature_from": ("world", "rest"), "strain_abs": ("spectral", "elementwise")}
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise ValueError(f"RemeshConfig.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        for name in ("max_rounds", "max_flip_rounds", "max_passes", "idw_neighbours"):
            v = getattr(self, name)
            if not (is_count(v) and v >= 1):
                raise ValueError(f"RemeshConfig.{name} must be a positive integer, got {v!r}")
        if isinstance(self.keep_integral, str) or not all(isinstance(k, str) for k in self.keep_integral):
            raise ValueError(f"RemeshConfig.keep_integral must be a tuple of vertex field names, "
                             f"got {self.keep_integral!r}")
        object.__setattr__(self, "keep_integral", tuple(self.keep_integral))
        for name in ("flip_tolerance", "keep_integral_tolerance", "flip_max_dihedral", "area_min_factor",
                     "corner_angle"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"RemeshConfig.{name} must be >= 0, got {v!r}")
        if self.keep_integral_budget is not None and not (np.isfinite(self.keep_integral_budget)
                                                          and self.keep_integral_budget >= 0):
            raise ValueError(f"RemeshConfig.keep_integral_budget must be >= 0 or None, "
                             f"got {self.keep_integral_budget!r}")
        if not (0.0 <= self.wedge_min < 1.0):
            raise ValueError(f"RemeshConfig.wedge_min must lie in [0, 1), got {self.wedge_min!r}")
        if not (-1.0 <= self.normal_dot_min < 1.0):
            raise ValueError(f"RemeshConfig.normal_dot_min must lie in [-1, 1), got {self.normal_dot_min!r}")

    @property
    def area_min(self) -> float:
        """Smallest face area (length**2) collapses and flips may create."""
        return self.area_min_factor * self.size_min ** 2


@dataclass
class MeshFields:
    """Everything the remesher carries, as plain arrays.

    Attributes
    ----------
    triangles : (m, 3) int
        Consistently oriented faces (see ``docs/conventions.md``).
    vertex : dict[str, ndarray (n, ...)] of floats
        Must contain ``"rest_front"``, ``"rest_back"``, ``"world_front"``,
        ``"world_back"`` (each ``(n, 3)``). Any other per-vertex float array
        (``"velocity_front"``, morphogen ``(n, k)``, ...) is carried along and
        averaged at splits. ``"velocity_front"`` drives the velocity metric.
    flags : dict[str, ndarray (n,) bool]
        E.g. ``"pinned"``, ``"source"``. A vertex with any flag set is never
        removed; a new midpoint gets a flag iff both parents have it.
        :data:`HOLD_FLAG` (``"hold"``) also holds faces: a face whose three
        vertices all carry it is never split, flipped or collapsed, so it
        comes out exactly as it went in (the scene holds the faces in
        contact this way).
    face_points : dict[str, ndarray (m, 9, ...)] of floats
        Per integration point ``q = 3 * level + inplane``. ``"plastic"``
        (``(m, 9, 3, 3)``, in GLOBAL axes) drives the plastic-strain metric.
    """

    triangles: np.ndarray
    vertex: dict
    flags: dict = field(default_factory=dict)
    face_points: dict = field(default_factory=dict)

    @property
    def n_vertices(self) -> int:
        return int(self.vertex["rest_front"].shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.triangles.shape[0])

    def validate(self):
        """Raise ValueError naming the first malformed array; return self."""
        t = np.asarray(self.triangles)
        if t.ndim != 2 or t.shape[1] != 3 or not np.issubdtype(t.dtype, np.integer):
            raise ValueError(f"MeshFields.triangles must be an integer (m, 3) array, got "
                             f"{t.dtype} {t.shape}")
        for name in REQUIRED_VERTEX_FIELDS:
            if name not in self.vertex:
                raise ValueError(f"MeshFields.vertex is missing {name!r}")
        n = self.vertex["rest_front"].shape[0]
        for name, a in self.vertex.items():
            a = np.asarray(a)
            if a.shape[:1] != (n,):
                raise ValueError(f"MeshFields.vertex[{name!r}] has shape {a.shape}, expected ({n}, ...)")
            if not np.issubdtype(a.dtype, np.floating):
                raise ValueError(f"MeshFields.vertex[{name!r}] must be floating point (booleans "
                                 f"go in flags), got {a.dtype}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"MeshFields.vertex[{name!r}] has non-finite values")
        for name in REQUIRED_VERTEX_FIELDS:
            if self.vertex[name].shape != (n, 3):
                raise ValueError(f"MeshFields.vertex[{name!r}] must be ({n}, 3), got "
                                 f"{self.vertex[name].shape}")
        if t.size and (t.min() < 0 or t.max() >= n):
            bad = int(np.flatnonzero((t < 0).any(1) | (t >= n).any(1))[0])
            raise ValueError(f"MeshFields.triangles[{bad}] = {t[bad]} indexes outside [0, {n})")
        for name, a in self.flags.items():
            a = np.asarray(a)
            if a.shape != (n,) or a.dtype != bool:
                raise ValueError(f"MeshFields.flags[{name!r}] must be a bool ({n},) array, got "
                                 f"{a.dtype} {a.shape}")
        m = t.shape[0]
        for name, a in self.face_points.items():
            a = np.asarray(a)
            if a.shape[:2] != (m, 9) or not np.issubdtype(a.dtype, np.floating):
                raise ValueError(f"MeshFields.face_points[{name!r}] must be a float ({m}, 9, ...) "
                                 f"array, got {a.dtype} {a.shape}")
            if not np.all(np.isfinite(a)):
                bad = int(np.flatnonzero(~np.isfinite(a.reshape(m, -1)).all(axis=1))[0])
                raise ValueError(f"MeshFields.face_points[{name!r}] has non-finite values "
                                 f"(face {bad})")
        if "plastic" in self.face_points and self.face_points["plastic"].shape[2:] != (3, 3):
            raise ValueError(f"MeshFields.face_points['plastic'] must be (m, 9, 3, 3), got "
                             f"{self.face_points['plastic'].shape}")
        return self


@dataclass
class RemeshReport:
    """What one :func:`skfgrow.remesh.remesh` call did.

    Attributes
    ----------
    splits, flips, collapses : int
        Operation counts over all passes.
    rounds : int
        Split + collapse + flip rounds that changed something.
    passes : int
        Analysis/operation passes run.
    analysis_time, operations_time, transfer_time : float
        Wall seconds over all passes: analysis = face metrics, vertex sizing,
        adjacency and edge sizes of each pass's input; operations = split,
        flip and collapse rounds; transfer = face-field resampling.
    changed : bool
        True if the topology (or any vertex) changed.
    converged : bool
        True if the last pass changed nothing (a fixed point: a second call
        with the same state is a no-op); False if ``max_passes`` ran out.
    rejected : dict[str, int]
        Collapse candidates refused, per test (valence, size, link,
        rest_geometry, world_geometry, wedge, integral, quality; and
        split_wedge: splits refused because a child wedge would be worse
        than ``wedge_min`` and its parent allow): diagnostics of
        coarsening; and ``integral_budget``, the flips and collapses refused
        because the call's ``keep_integral_budget`` was spent.
    vertex_origin : (n_new,) int
        Index of the input vertex each output vertex is (bit-identical state),
        ``-1`` for vertices created by splits or midpoint collapses.
    face_origin : (m_new,) int
        Index of the input face each output face is unchanged from (same
        vertices, same values), ``-1`` for changed faces.
    """

    splits: int = 0
    flips: int = 0
    collapses: int = 0
    rounds: int = 0
    passes: int = 0
    analysis_time: float = 0.0
    operations_time: float = 0.0
    transfer_time: float = 0.0
    changed: bool = False
    converged: bool = False
    rejected: dict = field(default_factory=dict, repr=False)
    vertex_origin: np.ndarray | None = field(default=None, repr=False)
    face_origin: np.ndarray | None = field(default=None, repr=False)
