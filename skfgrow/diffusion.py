"""Morphogen diffusion on the current (deformed) surface, thesis section 3.4.

Each morphogen species ``s`` obeys the heat equation ``du/dt = D_s Lap u`` on
the surface, with no-flux (natural) boundary conditions. Space: P1 finite
elements, i.e. the lumped mass ``A`` (1/3 of the incident triangle areas per
vertex; or, with ``mass="mixed"``, the mixed Voronoi areas, which leave no
vertex checkerboard on alternate diagonals) and the cotangent Laplacian
``L``. Time: backward Euler,

    (A - h D_s L) u_1 = A u_0,

solved with a symmetric positive definite direct solver
(:class:`skfgrow.solvers.LinearSolver`: CHOLMOD when installed, else SuperLU
in symmetric mode); held nodes are eliminated symmetrically, so the matrix
keeps its pattern and the fill-reducing ordering is computed once per mesh
topology and reused at every step.

Sign convention: ``L`` is **negative semi-definite**, with off-diagonal
entries ``L_ij = (cot a + cot b) / 2`` and ``L_ii = -sum_j L_ij`` (thesis
eq. 3.15), so ``-L`` is the P1 stiffness matrix of the Laplace-Beltrami
operator.

The operators must be built on the *current* deformed surface (the thesis'
code used the template mesh); :meth:`Diffusion.update_mesh` rebuilds them.

``surface_operators`` assembles ``L`` inside scikit-fem. ``MeshTri`` with 3D
points is not supported by scikit-fem, but the P1 stiffness of a triangle
depends only on its intrinsic (2D) geometry: every triangle is laid flat in
its own plane (an isometry: its edge lengths are kept), the copies form one
disconnected ``MeshTri1``, the form ``grad u . grad v`` is integrated there with
a ``Basis(ElementTriP1)``, and the element matrices are summed into the
surface's vertices through a cached :class:`~skfgrow.solvers.SparsePattern`.
The result equals the cotangent formula to round-off
(:func:`cotangent_laplacian` is the independent oracle). An earlier version
integrated the tangential gradient on the facets of a tetrahedral layer
behind the surface (``MeshWedge1.to_meshtet`` + ``FacetBasis``, the route of
shared/reference/solid-shell-accuracy.md). It is kept as
:func:`layer_laplacian`, the independent check: same matrix to 3e-15; the
earlier cached version of it took 0.18 s per rebuild at 22k triangles against
0.036 s now, and rebuilt from scratch it is 11-15x slower
(benchmarks/diffusion.py, docs/benchmarks.md).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from skfem import Basis, BilinearForm, ElementTetP1, ElementTriP1, FacetBasis, MeshTri1, MeshWedge1
from skfem.helpers import dot, grad

from . import mesh as _mesh
from .solvers import LinearSolver, SparsePattern

__all__ = [
    "lumped_mass",
    "cotangent_laplacian",
    "surface_operators",
    "layer_laplacian",
    "Source",
    "Diffusion",
]


#: the lumped masses :class:`Diffusion` can use (``mass=``)
MASS_KINDS = _mesh.VERTEX_AREA_KINDS


def lumped_mass(points, triangles, kind="barycentric"):
    """Lumped mass ``(n,)`` (length**2).

    ``"barycentric"`` (default, the thesis's): one third of the summed area of
    the incident triangles, the row sums of the P1 mass matrix.  ``"mixed"``:
    the mixed Voronoi area (:func:`skfgrow.mesh.vertex_areas`), which gives
    every vertex of a grid of right-isoceles triangles h^2 whatever its
    diagonals (the barycentric mass gives 2 h^2 / 3 and 4 h^2 / 3 on
    alternate diagonals: a vertex checkerboard, module docstring).
    """
    return _mesh.vertex_areas(points, triangles, kind)


def cotangent_laplacian(points, triangles):
    """Cotangent Laplacian ``(n, n)`` CSR from the formula, thesis eq. (3.15).

    ``L_ij = (cot a_ij + cot b_ij) / 2`` for every edge ``i-j`` (a, b the
    angles opposite the edge; one term on a boundary edge),
    ``L_ii = -sum_j L_ij``. Symmetric, negative semi-definite, zero row sums.
    Dimensionless (invariant under uniform scaling of the mesh).
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    n = len(p)
    rows, cols, vals = [], [], []
    for k in range(3):                     # angle at local vertex k
        o, i, j = t[:, k], t[:, (k + 1) % 3], t[:, (k + 2) % 3]
        u, v = p[i] - p[o], p[j] - p[o]
        half_cot = 0.5 * np.sum(u * v, axis=1) / np.linalg.norm(np.cross(u, v), axis=1)
        rows += [i, j, i, j]
        cols += [j, i, i, j]
        vals += [half_cot, half_cot, -half_cot, -half_cot]
    L = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n, n))
    return L.tocsr()


@BilinearForm
def _stiffness(u, v, w):
    return dot(grad(u), grad(v))


@BilinearForm
def _tangential_stiffness(u, v, w):
    # Surface gradients (3D gradient minus its normal component), dotted:
    # (gu - (gu.n) n) . (gv - (gv.n) n) = gu.gv - (gu.n)(gv.n) for a unit n.
    return dot(u.grad, v.grad) - dot(u.grad, w.n) * dot(v.grad, w.n)


def layer_laplacian(points, triangles):
    """Reference route for the Laplacian (n, n): the tangential-gradient form on a tetrahedral layer.

    The surface is the front cap of a thin layer of wedges (``MeshWedge1``)
    split into tetrahedra (``to_meshtet``); ``FacetBasis`` integrates
    ``grad_s u . grad_s v`` (``grad_s = grad - (grad . n) n``) on the facets
    that are surface triangles, where the P1 trace is the linear interpolant
    of the surface values (shared/reference/solid-shell-accuracy.md). The
    computation shares nothing with :func:`surface_operators` but scikit-fem
    itself, so it serves as an independent check; it is 11-15x slower
    (benchmarks/diffusion.py).
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    n = len(p)
    # the layer's thickness only has to keep the tetrahedra non-degenerate
    back = p - 0.1 * _mesh.edge_lengths(p, t).mean() * _mesh.vertex_normals(p, t)
    tets = MeshWedge1(np.ascontiguousarray(np.r_[p, back].T),
                      np.ascontiguousarray(np.r_[t.T, t.T + n])).to_meshtet()
    on_surface = np.flatnonzero((tets.facets < n).all(axis=0))
    basis = FacetBasis(tets, ElementTetP1(), facets=on_surface, intorder=0)
    return -_tangential_stiffness.assemble(basis)[:n, :n].tocsr()


def surface_operators(points, triangles, *, validate=True, mass="barycentric"):
    """Lumped mass and Laplace-Beltrami matrix of a surface, assembled in scikit-fem.

    Parameters
    ----------
    points : (n, 3) float
        Current vertex positions (length units).
    triangles : (m, 3) int
        Consistently oriented triangles.
    validate : bool
        Run :func:`skfgrow.mesh.validate_surface` first (O(m log m)).
    mass : ``"barycentric"`` or ``"mixed"`` (:func:`lumped_mass`).

    Returns
    -------
    mass : (n,) float
        Lumped mass (length**2), by default 1/3 of the incident triangle
        areas; zero for unreferenced vertices.
    laplacian : (n, n) scipy.sparse.csr_matrix
        Symmetric, negative semi-definite, exactly zero row sums
        (dimensionless); equals :func:`cotangent_laplacian` to round-off.
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    if validate:
        _mesh.validate_surface(p, t, name="surface_operators")
    return _SurfaceTopology(p, t).operators(p, mass)


class _SurfaceTopology:
    """The topology-only part of :func:`surface_operators` for one triangle set.

    Keeps the connectivity of the flattened copies (triangle ``k`` -> planar
    nodes ``3k, 3k+1, 3k+2``) and the scatter of their 3 x 3 element
    matrices into the (n, n) CSR pattern of the surface, with the slots of
    the diagonal; :meth:`operators` then evaluates only geometry (flattening,
    mapping, the form) on new points.
    """

    def __init__(self, points, triangles):
        t = np.asarray(triangles).astype(np.int64)
        self.n, self.m = len(points), len(t)
        self.triangles = t
        self._flat_t = np.ascontiguousarray(np.arange(3 * self.m).reshape(self.m, 3).T)
        self._pattern = SparsePattern(t, self.n)
        rows = np.repeat(np.arange(self.n), np.diff(self._pattern.indptr))
        self._diagonal = np.flatnonzero(rows == self._pattern.indices)
        self._rows = rows
        self._used = np.unique(t)

    def check_geometry(self, points, name="surface_operators"):
        """The geometric part of :func:`skfgrow.mesh.validate_surface` (same messages).

        The topological checks (indices, manifold edges, orientation) hold for
        the triangles this was built from; only finite coordinates and
        non-degenerate triangles can change with the points.
        """
        p = np.asarray(points)
        if p.shape != (self.n, 3) or not np.issubdtype(p.dtype, np.floating):
            raise ValueError(f"{name}: points must be a floating ({self.n}, 3) array, got "
                             f"{p.dtype} {p.shape}")
        finite = np.isfinite(p).all(axis=1)
        if not finite.all():
            v = int(np.flatnonzero(~finite)[0])
            raise ValueError(f"{name}: vertex {v} has non-finite coordinates {p[v]}")
        used = p[self._used]
        diag2 = float(np.sum((used.max(axis=0) - used.min(axis=0)) ** 2))
        area = _mesh.triangle_areas(p, self.triangles)
        degenerate = area <= 1e-14 * diag2
        if degenerate.any():
            k = int(np.flatnonzero(degenerate)[0])
            raise ValueError(f"{name}: triangle {k} is degenerate (area {area[k]:.3e})")

    def _flat_points(self, p):
        """(2, 3m) planar copies: vertex 0 at the origin, edge 0-1 on the x axis."""
        t = self.triangles
        e1 = p[t[:, 1]] - p[t[:, 0]]
        e2 = p[t[:, 2]] - p[t[:, 0]]
        l1 = np.sqrt(np.einsum("ij,ij->i", e1, e1))
        x2 = np.einsum("ij,ij->i", e1, e2) / l1
        # |e1 x e2| / l1 > 0 keeps every copy counter-clockwise
        y2 = np.linalg.norm(np.cross(e1, e2), axis=1) / l1
        flat = np.zeros((2, self.m, 3))
        flat[0, :, 1] = l1
        flat[0, :, 2] = x2
        flat[1, :, 2] = y2
        return flat.reshape(2, 3 * self.m)

    def operators(self, points, mass="barycentric"):
        """(mass (n,), laplacian (n, n) CSR) on ``points`` (n, 3); see :func:`surface_operators`."""
        p = np.asarray(points, dtype=float)
        flat = MeshTri1(self._flat_points(p), self._flat_t, validate=False)
        # P1 gradients are constant on a triangle: one point integrates exactly
        basis = Basis(flat, ElementTriP1(), intorder=0)
        coo = _stiffness.elemental(basis)
        # data[a, b, k] couples local dofs a, b of copy k; the copies' nodes
        # are numbered 3k + local vertex, so element_dofs tells the local vertex
        local = basis.element_dofs - 3 * np.arange(self.m)           # (3, m)
        Ke = np.empty((self.m, 3, 3))
        k = np.arange(self.m)
        data = coo.data.reshape(3, 3, self.m)
        for a in range(3):
            for b in range(3):
                Ke[k, local[a], local[b]] = data[a, b]
        # -K: the Laplacian is negative semi-definite. The diagonal is set to
        # minus the off-diagonal row sum, so the row sums (conservation) are
        # exactly zero; the element matrices are exactly symmetric and their
        # scatter adds (i, j) and (j, i) in the same order, so L is too.
        lap = -self._pattern.assemble(Ke).data
        lap[self._diagonal] = 0.0
        lap[self._diagonal] = -np.bincount(self._rows, weights=lap, minlength=self.n)[self._rows[self._diagonal]]
        laplacian = sp.csr_matrix((lap, self._pattern.indices.copy(), self._pattern.indptr.copy()),
                                  shape=(self.n, self.n))
        return lumped_mass(p, self.triangles, mass), laplacian


@dataclass(frozen=True, eq=False)
class Source:
    """Nodes held at fixed concentrations during a time window.

    Attributes
    ----------
    nodes : (n,) bool
        Mask of the held surface vertices.
    values : (n_species,) float
        Concentration imposed on the held nodes for each species; ``nan``
        means this source does not hold that species.
    t_start, t_end : float
        Window ``[t_start, t_end)`` (time units). A backward Euler step from
        ``t`` to ``t + h`` holds the nodes if ``t + h`` lies in the window
        (the scheme is implicit at ``t + h``); the comparison tolerates
        ``1e-9 h`` of round-off in accumulated times.  So a window
        ``[0, T)`` on steps of ``h`` acts in ``T / h - 1`` of them (the
        step ending at ``T`` is outside): it holds or produces for
        ``T - h``, not ``T`` (the bulge's 1 s at dt 0.01: 0.99 s; at 0.25:
        0.75 s), an error of first order in ``h`` like backward Euler's own.
    coverage : optional (m, 3) float
        Makes this a **production** source instead of a hold: ``values`` are
        then production rates ``q_s >= 0`` (concentration / time, i.e. amount
        per unit area per unit time) and nothing is held.  ``coverage[T, a] =
        (1/|T|) int_T phi_a chi dA``, the share of triangle ``T``'s area that
        produces, weighted by the hat function of its corner ``a``
        (:func:`skfgrow.scene.region_coverage`); the step adds ``h q_s f`` to
        the right-hand side, ``f_i = sum_T |T| coverage[T, a(i)]`` on the
        current surface, so one step releases exactly ``h q_s`` times the
        producing area, whatever the mesh and ``D``.  ``nodes`` is not used
        (still a bool mask of the vertices, checked like a hold's).
    """

    nodes: np.ndarray
    values: np.ndarray
    t_start: float = 0.0
    t_end: float = np.inf
    coverage: np.ndarray | None = None

    def __post_init__(self):
        nodes = np.asarray(self.nodes)
        if nodes.ndim != 1 or nodes.dtype != bool:
            raise ValueError(f"Source.nodes must be a 1-D bool mask, got dtype {nodes.dtype} "
                             f"shape {nodes.shape}")
        values = np.atleast_1d(np.asarray(self.values, dtype=float))
        if values.ndim != 1:
            raise ValueError(f"Source.values must be 1-D (n_species,), got shape {values.shape}")
        if np.any(np.isinf(values)):
            raise ValueError(f"Source.values must be finite or nan, got {values}")
        if not (self.t_start < self.t_end) or np.isnan(self.t_start):
            raise ValueError(f"Source window must have t_start < t_end, got "
                             f"[{self.t_start}, {self.t_end})")
        if self.coverage is not None:
            coverage = np.asarray(self.coverage, dtype=float)
            if coverage.ndim != 2 or coverage.shape[1] != 3:
                raise ValueError(f"Source.coverage must have shape (m, 3), got {coverage.shape}")
            if (not np.all(np.isfinite(coverage)) or np.any(coverage < 0.0)
                    or np.any(coverage.sum(axis=1) > 1.0 + 1e-12)):
                raise ValueError("Source.coverage must be finite, >= 0, with row sums <= 1 (shares of "
                                 "each triangle's area)")
            if np.any(values[~np.isnan(values)] < 0.0):
                raise ValueError(f"Source.values of a production source are rates >= 0, got {values}")
            object.__setattr__(self, "coverage", coverage)
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "values", values)

    @property
    def produces(self) -> bool:
        """Whether this source produces (``coverage`` given) rather than holds."""
        return self.coverage is not None

    def active(self, t, tol=0.0):
        """Whether the nodes are held at time ``t``."""
        return self.t_start - tol <= t < self.t_end - tol


class Diffusion:
    """Backward Euler diffusion of several morphogen species on a surface mesh.

    Parameters
    ----------
    points : (n, 3) float
        Current vertex positions (length units).
    triangles : (m, 3) int
    coefficients : (n_species,) float
        Diffusion coefficient ``D_s >= 0`` of each species (length**2 / time).
    dt : float
        Time step ``h > 0`` (time units).
    sources : sequence of :class:`Source`
        Held nodes (Dirichlet rows: the row of a held node in
        ``A - h D L`` is replaced by the identity and its right-hand side by
        the value). Where sources overlap, the later one in the list wins.
        Production sources (``Source.coverage``) add ``h f(t + h)`` to the
        right-hand side instead (:meth:`production`); a held node keeps its
        value. All other boundaries are no-flux.
    mass : ``"barycentric"`` (default: a third of the incident triangle areas,
        the thesis's) or ``"mixed"`` (mixed Voronoi areas: no vertex
        checkerboard on alternate diagonals); see :func:`lumped_mass`.

    Concentrations ``u`` are arrays ``(n, n_species)``. Without sources the
    total ``sum(mass * u)`` is conserved to round-off (``L`` has zero row
    and column sums). Negative values are *not* clamped: backward Euler with
    the cotangent Laplacian is positivity preserving only when
    ``A - h D L`` is an M-matrix (no cotangent weight negative, i.e. no
    pair of obtuse angles opposite an edge); clamping would break
    conservation, so small undershoots on bad meshes are left visible.

    Held nodes are eliminated symmetrically (their rows and columns become
    the identity and the right-hand side of the free nodes takes their
    coupling), so every system is symmetric positive definite on the
    pattern of ``L``. One :class:`skfgrow.solvers.LinearSolver` (method
    ``solver``) per ``(dt, D, held node set)`` keeps its symbolic analysis
    (CHOLMOD) or ordering (SuperLU) while the triangles stay the same; its
    factorisation is reused until :meth:`update_mesh` moves the surface.
    At most ``max_factorizations`` are kept (least recently used dropped).
    The previous ``splu`` call (MMD_AT_PLUS_A ordering, partial pivoting) took
    13 s per factorisation on a graded 24k-vertex wrinkle mesh where the
    symmetric mode takes 0.15 s (docs/benchmarks.md).
    """

    def __init__(self, points, triangles, coefficients, dt, sources=(), *,
                 max_factorizations=16, solver="auto", validate=True, mass="barycentric"):
        coefficients = np.atleast_1d(np.asarray(coefficients, dtype=float))
        if coefficients.ndim != 1 or coefficients.size == 0:
            raise ValueError(f"coefficients must be a non-empty 1-D array, got shape "
                             f"{coefficients.shape}")
        bad = np.flatnonzero(~np.isfinite(coefficients) | (coefficients < 0.0))
        if bad.size:
            raise ValueError(f"diffusion coefficient of species {bad[0]} must be finite "
                             f"and >= 0, got {coefficients[bad[0]]}")
        if mass not in MASS_KINDS:
            raise ValueError(f"Diffusion: mass must be one of {MASS_KINDS}, got {mass!r}")
        self.mass_kind = mass
        self.coefficients = coefficients
        self.dt = self._check_dt(dt)
        self.sources = tuple(sources)
        self.max_factorizations = int(max_factorizations)
        self.solver = solver
        self._cache = OrderedDict()     # key -> [LinearSolver, factored on the current points]
        self.n_factorizations = 0       # total numeric factorisations, for inspection
        self._topology = None
        self._points = None
        self.triangles = np.asarray(triangles, dtype=np.int64)
        self.update_mesh(points, triangles, validate=validate)

    @staticmethod
    def _check_dt(dt):
        dt = float(dt)
        if not np.isfinite(dt) or dt <= 0.0:
            raise ValueError(f"dt must be a positive finite number, got {dt!r}")
        return dt

    @property
    def n_species(self):
        return len(self.coefficients)

    @property
    def n_points(self):
        return len(self.mass)

    def update_mesh(self, points, triangles=None, *, validate=True):
        """Rebuild mass and Laplacian on new vertex positions (and optionally connectivity).

        Call this after every deformation so diffusion acts on the current
        surface. Clears the cached factorisations, unless neither the points
        nor the triangles changed since the last call (then nothing is redone).
        ``validate=False`` skips the topological checks of new triangles (for
        meshes already checked, e.g. a remesher's output; the geometry is
        checked either way).
        """
        p = np.asarray(points, dtype=float)
        same = self._topology is not None and (triangles is None or (
            np.shape(triangles) == self.triangles.shape and np.array_equal(triangles, self.triangles)))
        t = self.triangles if triangles is None else np.asarray(triangles)
        if same and self._points is not None and np.array_equal(p, self._points):
            # the same surface again (the first step after a remesh or a resume
            # rebuilt the operators on these very points): operators and cached
            # factorisations are still exact
            return
        if same and self._topology.n == len(p):
            self._topology.check_geometry(p)
            for entry in self._cache.values():
                entry[1] = False        # same pattern: keep the analysis, refactor
        else:
            # the topology is built (and fully validated) once per triangle set
            if validate:
                _mesh.validate_surface(p, t, name="surface_operators")
            self._topology = _SurfaceTopology(p, t)
            if not validate:
                self._topology.check_geometry(p)
            self._cache.clear()
        self._points = None
        self.mass, self.laplacian = self._topology.operators(p, self.mass_kind)
        self.triangles = np.asarray(t, dtype=np.int64)
        n = len(self.mass)
        lonely = np.flatnonzero(self.mass == 0.0)
        if lonely.size:
            # Zero mass and an empty Laplacian row would make A - hDL singular.
            raise ValueError(f"vertex {lonely[0]} is not used by any triangle; "
                             f"Diffusion needs every vertex referenced")
        # the production sources' load needs the current areas; nothing else does
        self._areas = _mesh.triangle_areas(p, t) if any(src.produces for src in self.sources) else None
        for k, src in enumerate(self.sources):
            if src.produces and src.coverage.shape != (len(t), 3):
                raise ValueError(f"sources[{k}].coverage has shape {src.coverage.shape}, "
                                 f"expected ({len(t)}, 3)")
            if not src.produces and src.nodes.shape != (n,):
                raise ValueError(f"sources[{k}].nodes has shape {src.nodes.shape}, "
                                 f"expected ({n},)")
            if src.values.shape != (self.n_species,):
                raise ValueError(f"sources[{k}].values has shape {src.values.shape}, "
                                 f"expected ({self.n_species},)")
        self._points = p.copy()          # only a fully checked surface is reused

    def total(self, u):
        """Total amount ``sum_i mass_i u_is`` per species ``(n_species,)``."""
        return self.mass @ self._check_u(u)

    def _check_u(self, u):
        u = np.asarray(u, dtype=float)
        if u.shape != (self.n_points, self.n_species):
            raise ValueError(f"u must have shape ({self.n_points}, {self.n_species}), "
                             f"got {u.shape}")
        return u

    def held(self, t):
        """Held nodes and values at time ``t``: ``(mask (n, n_species), values (n, n_species))``."""
        n, ns = self.n_points, self.n_species
        mask = np.zeros((n, ns), dtype=bool)
        values = np.zeros((n, ns))
        tol = 1e-9 * self.dt
        for src in self.sources:
            if src.produces or not src.active(t, tol):
                continue
            for s in np.flatnonzero(~np.isnan(src.values)):
                mask[src.nodes, s] = True
                values[src.nodes, s] = src.values[s]
        return mask, values

    def production(self, t):
        """Production ``(n, n_species)`` at time ``t`` [amount / time]: ``sum_T |T|
        coverage[T, a] q_s`` of the production sources active at ``t``, on the
        current surface (its areas), each vertex's share of the producing area."""
        out = np.zeros((self.n_points, self.n_species))
        tol = 1e-9 * self.dt
        for src in self.sources:
            if not (src.produces and src.active(t, tol)):
                continue
            load = np.bincount(self.triangles.ravel(), minlength=self.n_points,
                               weights=(self._areas[:, None] * src.coverage).ravel())
            out += load[:, None] * np.nan_to_num(src.values)[None, :]
        return out

    def _system(self, dt, D):
        """Data of ``A - dt D L`` on the pattern of ``L`` (CSR slot order)."""
        data = (-(dt * D)) * self.laplacian.data
        data[self._topology._diagonal] += self.mass
        return data

    def _factor(self, dt, D, held, system=None):
        """Solver of ``A - dt D L`` with the held rows and columns set to the identity
        (``system``: :meth:`_system` of ``(dt, D)`` if already evaluated)."""
        key = (dt, D, held.tobytes())
        entry = self._cache.get(key)
        if entry is None:
            # reverse Cuthill-McKee before SuperLU's MMD: on a uniformly refined
            # mesh's numbering (the source-dose check's) MMD alone took 37-63 s
            # (skfgrow.solvers.SolverOptions.preorder; other backends ignore it)
            entry = self._cache[key] = [LinearSolver(self.solver, preorder="rcm"), False]
            while len(self._cache) > self.max_factorizations:
                self._cache.popitem(last=False)
        self._cache.move_to_end(key)
        if not entry[1]:
            topo = self._topology
            data = self._system(dt, D) if system is None else system.copy()
            if held.any():
                data[held[topo._rows] | held[topo._pattern.indices]] = 0.0
                data[topo._diagonal[held]] = 1.0
            entry[0].factorize(topo._pattern.matrix(data))
            entry[1] = True
            self.n_factorizations += 1
        return entry[0]

    def step(self, u, t):
        """Advance ``u`` (concentrations at time ``t``) by one step ``dt``.

        Returns the new ``(n, n_species)`` array at ``t + dt``; ``u`` is not
        modified. Sources active at ``t + dt`` hold their nodes.
        """
        u = self._check_u(u)
        t_new = float(t) + self.dt
        mask, values = self.held(t_new)
        rhs = self.mass[:, None] * u
        if any(src.produces for src in self.sources):
            # implicit in the production too: (A - h D L) u1 = A u0 + h f(t + h)
            rhs = rhs + self.dt * self.production(t_new)
        out = np.empty_like(u)
        # Species with equal D and held set share one factorisation.
        groups = {}
        for s in range(self.n_species):
            groups.setdefault((self.coefficients[s], mask[:, s].tobytes()), []).append(s)
        for (D, _), species in groups.items():
            held = mask[:, species[0]]
            b = rhs[:, species]
            system = None
            if held.any():
                # free rows: A u_f - dt D (L_ff u_f + L_fh u_h) = A u0_f
                system = self._system(self.dt, D)
                uh = np.where(held[:, None], values[:, species], 0.0)
                b = b - self._topology._pattern.matrix(system) @ uh
                b[held] = values[held][:, species]
            out[:, species] = self._factor(self.dt, D, held, system).solve(np.ascontiguousarray(b))
        return out

    def run(self, u, t, n_steps):
        """Take ``n_steps`` steps from time ``t``; returns ``(u, t_end)``."""
        for k in range(int(n_steps)):
            u = self.step(u, t + k * self.dt)
        return u, t + int(n_steps) * self.dt
