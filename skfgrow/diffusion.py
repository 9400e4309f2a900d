"""Morphogen diffusion on the current (deformed) surface, thesis section 3.4.

Each morphogen species ``s`` obeys the heat equation ``du/dt = D_s Lap u`` on
the surface, with no-flux (natural) boundary conditions. Space: P1 finite
elements, i.e. the lumped mass ``A`` (1/3 of the incident triangle areas per
vertex) and the cotangent Laplacian ``L``. Time: backward Euler,

    (A - h D_s L) u_1 = A u_0,

factorised once per (mesh, h, D_s, set of held nodes) and reused.

Sign convention: ``L`` is **negative semi-definite**, with off-diagonal
entries ``L_ij = (cot a + cot b) / 2`` and ``L_ii = -sum_j L_ij`` (thesis
eq. 3.15), so ``-L`` is the P1 stiffness matrix of the Laplace-Beltrami
operator.

The operators must be built on the *current* deformed surface (the thesis'
code used the template mesh); :meth:`Diffusion.update_mesh` rebuilds them.

``surface_operators`` assembles ``L`` inside scikit-fem. ``MeshTri`` with 3D
points is not supported by scikit-fem, so the surface is made the bottom cap
of a thin layer of wedges (``MeshWedge1``), split into tetrahedra
(``to_meshtet``), and the stiffness is integrated with a ``FacetBasis`` on the
tetrahedron facets that are the surface triangles, using the tangential
gradient ``g - (g.n) n``. On those facets the P1 trace is the linear
interpolant of the three surface values, so the result is independent of the
layer thickness and equals the cotangent formula to round-off
(:func:`cotangent_laplacian` is the independent oracle).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from skfem import BilinearForm, ElementTetP1, FacetBasis, MeshWedge1
from skfem.helpers import dot

from . import mesh as _mesh

__all__ = [
    "lumped_mass",
    "cotangent_laplacian",
    "surface_operators",
    "Source",
    "Diffusion",
]


def lumped_mass(points, triangles):
    """Lumped mass ``(n,)``: one third of the summed area of the incident triangles (length**2)."""
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    third = _mesh.triangle_areas(p, t) / 3.0
    return np.bincount(t.ravel(), weights=np.repeat(third, 3), minlength=len(p))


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
def _tangential_stiffness(u, v, w):
    # Surface gradients (3D gradient minus its normal component), dotted:
    # (gu - (gu.n) n) . (gv - (gv.n) n) = gu.gv - (gu.n)(gv.n) for a unit n.
    return dot(u.grad, v.grad) - dot(u.grad, w.n) * dot(v.grad, w.n)


def surface_operators(points, triangles, *, validate=True):
    """Lumped mass and Laplace-Beltrami matrix of a surface, assembled in scikit-fem.

    Parameters
    ----------
    points : (n, 3) float
        Current vertex positions (length units).
    triangles : (m, 3) int
        Consistently oriented triangles.
    validate : bool
        Run :func:`skfgrow.mesh.validate_surface` first (O(m log m)).

    Returns
    -------
    mass : (n,) float
        Lumped mass (length**2), 1/3 of the incident triangle areas;
        zero for unreferenced vertices.
    laplacian : (n, n) scipy.sparse.csr_matrix
        Symmetric, negative semi-definite, exactly zero row sums
        (dimensionless); equals :func:`cotangent_laplacian` to round-off.
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    if validate:
        _mesh.validate_surface(p, t, name="surface_operators")
    return _SurfaceLayer(p, t).operators(p)


class _SurfaceLayer:
    """The wedge layer of :func:`surface_operators`, split into tetrahedra, for one topology.

    Thin wedge layer behind the surface: surface = bottom cap (nodes 0..n-1),
    offset copy = top cap (nodes n..2n-1); ``to_meshtet`` cuts wedge
    (b0 b1 b2 t0 t1 t2) into (b0 b1 b2 t0), (b1 b2 t0 t1), (b2 t0 t1 t2), so
    the bottom triangle is a facet of the first tetrahedron, and it is the
    only kind of facet with all three nodes on the surface.

    The tetrahedra, their facets (a sort of 12 m node triples, the largest
    cost of a fresh mesh) and the surface facets depend on the triangles
    only and are kept; :meth:`operators` gives scikit-fem a mesh on the new
    points that already knows them, so only the geometry (mapping, basis,
    assembly) is evaluated again.
    """

    def __init__(self, points, triangles):
        t = np.asarray(triangles).astype(np.int64)
        self.n, self.m = len(points), len(t)
        self.triangles = t
        tets = MeshWedge1(self._layer_points(points),
                          np.ascontiguousarray(np.r_[t.T, t.T + self.n])).to_meshtet()
        n = self.n
        facets = tets.facets
        on_surface = np.flatnonzero((facets < n).all(axis=0))
        found = np.sort(facets[:, on_surface].T, axis=1)
        expected = np.sort(t, axis=1)
        if len(on_surface) != self.m or not np.array_equal(
                found[np.lexsort(found.T[::-1])], expected[np.lexsort(expected.T[::-1])]):
            raise RuntimeError("wedge-to-tetrahedron split did not keep the surface "
                               "triangles as facets (scikit-fem changed to_meshtet?)")
        self._mesh_type = type(tets)
        self._tets = tets.t
        self._entities = {"_facets": tets.facets, "_t2f": tets.t2f, "_f2t": tets.f2t}
        self.on_surface = on_surface
        self._used = np.unique(t)

    def check_geometry(self, points, name="surface_operators"):
        """The geometric part of :func:`skfgrow.mesh.validate_surface` (same messages).

        The topological checks (indices, manifold edges, orientation) hold for
        the triangles this layer was built from; only finite coordinates and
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

    def _layer_points(self, p):
        # The thickness only has to keep the tetrahedra non-degenerate; the
        # facet integral does not depend on it.
        t = self.triangles
        thickness = 0.1 * _mesh.edge_lengths(p, t).mean()
        back = p - thickness * _mesh.vertex_normals(p, t)
        return np.ascontiguousarray(np.r_[p, back].T)

    def _mesh(self, p):
        tets = self._mesh_type(self._layer_points(p), self._tets, validate=False)
        # topology-only entities of scikit-fem's mesh (lazily built and cached
        # under these names); if a version names them differently it simply
        # builds them again
        for name, value in self._entities.items():
            setattr(tets, name, value)
        return tets

    def operators(self, points):
        """(mass (n,), laplacian (n, n) CSR) on ``points`` (n, 3); see :func:`surface_operators`."""
        p = np.asarray(points, dtype=float)
        n = self.n
        # P1 gradients and the facet normal are constant on a facet: the
        # one-point rule (intorder 0) integrates the form exactly
        basis = FacetBasis(self._mesh(p), ElementTetP1(), facets=self.on_surface, intorder=0)
        stiffness = _tangential_stiffness.assemble(basis)[:n, :n]
        # Tetrahedron node i is surface vertex i, so the block maps directly.
        # Exact symmetry and zero row sums (conservation) up to round-off in
        # the off-diagonals only.
        off = -stiffness.tocoo()
        keep = off.row != off.col
        off = sp.coo_matrix((off.data[keep], (off.row[keep], off.col[keep])), shape=(n, n)).tocsr()
        off = 0.5 * (off + off.T)
        laplacian = (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()
        laplacian.sum_duplicates()
        return lumped_mass(p, self.triangles), laplacian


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
        ``1e-9 h`` of round-off in accumulated times.
    """

    nodes: np.ndarray
    values: np.ndarray
    t_start: float = 0.0
    t_end: float = np.inf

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
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "values", values)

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
        All other boundaries are no-flux.

    Concentrations ``u`` are arrays ``(n, n_species)``. Without sources the
    total ``sum(mass * u)`` is conserved to round-off (``L`` has zero row
    and column sums). Negative values are *not* clamped: backward Euler with
    the cotangent Laplacian is positivity preserving only when
    ``A - h D L`` is an M-matrix (no cotangent weight negative, i.e. no
    pair of obtuse angles opposite an edge); clamping would break
    conservation, so small undershoots on bad meshes are left visible.

    Factorisations (``scipy.sparse.linalg.splu``) are cached per
    ``(dt, D, held node set)`` and reused across steps; at most
    ``max_factorizations`` are kept (least recently used dropped).
    :meth:`update_mesh` rebuilds the operators on the deformed surface and
    clears the cache.
    """

    def __init__(self, points, triangles, coefficients, dt, sources=(), *,
                 max_factorizations=16):
        coefficients = np.atleast_1d(np.asarray(coefficients, dtype=float))
        if coefficients.ndim != 1 or coefficients.size == 0:
            raise ValueError(f"coefficients must be a non-empty 1-D array, got shape "
                             f"{coefficients.shape}")
        bad = np.flatnonzero(~np.isfinite(coefficients) | (coefficients < 0.0))
        if bad.size:
            raise ValueError(f"diffusion coefficient of species {bad[0]} must be finite "
                             f"and >= 0, got {coefficients[bad[0]]}")
        self.coefficients = coefficients
        self.dt = self._check_dt(dt)
        self.sources = tuple(sources)
        self.max_factorizations = int(max_factorizations)
        self._cache = OrderedDict()
        self.n_factorizations = 0       # total splu calls, for inspection
        self._layer = None
        self._points = None
        self.triangles = np.asarray(triangles, dtype=np.int64)
        self.update_mesh(points, triangles)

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

    def update_mesh(self, points, triangles=None):
        """Rebuild mass and Laplacian on new vertex positions (and optionally connectivity).

        Call this after every deformation so diffusion acts on the current
        surface. Clears the cached factorisations, unless neither the points
        nor the triangles changed since the last call (then nothing is redone).
        """
        p = np.asarray(points, dtype=float)
        same = self._layer is not None and (triangles is None or (
            np.shape(triangles) == self.triangles.shape and np.array_equal(triangles, self.triangles)))
        t = self.triangles if triangles is None else np.asarray(triangles)
        if same and self._points is not None and np.array_equal(p, self._points):
            # the same surface again (the first step after a remesh or a resume
            # rebuilt the operators on these very points): operators and cached
            # factorisations are still exact
            return
        if same and self._layer.n == len(p):
            self._layer.check_geometry(p)
        else:
            # the wedge layer's topology is built (and fully validated) once per triangle set
            _mesh.validate_surface(p, t, name="surface_operators")
            self._layer = _SurfaceLayer(p, t)
        self._points = None
        self.mass, self.laplacian = self._layer.operators(p)
        self.triangles = np.asarray(t, dtype=np.int64)
        self._cache.clear()
        n = len(self.mass)
        lonely = np.flatnonzero(self.mass == 0.0)
        if lonely.size:
            # Zero mass and an empty Laplacian row would make A - hDL singular.
            raise ValueError(f"vertex {lonely[0]} is not used by any triangle; "
                             f"Diffusion needs every vertex referenced")
        for k, src in enumerate(self.sources):
            if src.nodes.shape != (n,):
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
            if not src.active(t, tol):
                continue
            for s in np.flatnonzero(~np.isnan(src.values)):
                mask[src.nodes, s] = True
                values[src.nodes, s] = src.values[s]
        return mask, values

    def _factor(self, dt, D, held):
        key = (dt, D, held.tobytes())
        lu = self._cache.get(key)
        if lu is not None:
            self._cache.move_to_end(key)
            return lu
        S = (sp.diags(self.mass) - (dt * D) * self.laplacian).tocsr()
        if held.any():
            free = (~held).astype(float)
            S = sp.diags(free) @ S + sp.diags(held.astype(float))
        lu = splu(S.tocsc(), permc_spec="MMD_AT_PLUS_A")
        self.n_factorizations += 1
        self._cache[key] = lu
        while len(self._cache) > self.max_factorizations:
            self._cache.popitem(last=False)
        return lu

    def step(self, u, t):
        """Advance ``u`` (concentrations at time ``t``) by one step ``dt``.

        Returns the new ``(n, n_species)`` array at ``t + dt``; ``u`` is not
        modified. Sources active at ``t + dt`` hold their nodes.
        """
        u = self._check_u(u)
        t_new = float(t) + self.dt
        mask, values = self.held(t_new)
        rhs = self.mass[:, None] * u
        rhs[mask] = values[mask]
        out = np.empty_like(u)
        # Species with equal D and held set share one factorisation.
        groups = {}
        for s in range(self.n_species):
            groups.setdefault((self.coefficients[s], mask[:, s].tobytes()), []).append(s)
        for (D, _), species in groups.items():
            lu = self._factor(self.dt, D, mask[:, species[0]])
            out[:, species] = lu.solve(np.ascontiguousarray(rhs[:, species]))
        return out

    def run(self, u, t, n_steps):
        """Take ``n_steps`` steps from time ``t``; returns ``(u, t_end)``."""
        for k in range(int(n_steps)):
            u = self.step(u, t + k * self.dt)
        return u, t + int(n_steps) * self.dt
