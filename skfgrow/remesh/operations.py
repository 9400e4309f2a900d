"""Mesh modification (thesis 3.8.2): batched splits, flips and collapses.

Operations run in rounds. Each round evaluates the candidates vectorised
and applies a maximal independent set of them at once
(:func:`~skfgrow.remesh.topology.select_independent`: no two splits or flips
touch a common face, no two collapses a common vertex of their patches), then
brings the adjacency and geometry up to date (:meth:`WorkMesh._geometry`):
after splits and flips the adjacency is updated
(:func:`~skfgrow.remesh.topology.update_topology`), after collapses rebuilt
(:func:`~skfgrow.remesh.topology.build_topology`); face areas, normals and
wedge cosines are recomputed for the changed faces only, vertex normals and
sizing at their vertices, edge sizes at the edges there, each bit for bit
what a full recomputation gives, so that a round costs about the number of
changed faces rather than the mesh size.

- split: edges of size > 1, by longest-edge propagation (only edges longest
  in both their faces, in each face's metric, are bisected), so children keep
  a bounded shape quality; largest first;
- flip: the anisotropic Delaunay criterion of the thesis (Bossen-Heckbert),
  never on boundary edges, only on nearly planar quads, never creating an
  existing edge, an inverted or (unless it improves the smallest angle) a
  small face; followed after every split or collapse round, bounded rounds;
- collapse: edges of size <= 1 - h whose collapse creates no edge of size
  > 1 - h, no inverted face (rest and world), no face below the area limit or
  the aspect limit (unless the patch was worse), keeps the surface manifold
  (link condition), and removes no corner, flagged vertex or boundary vertex
  except along a boundary edge; endpoint or midpoint variants.

State carried by :class:`WorkMesh` (all plain arrays):

- vertex data ``V (n, K)``: every float vertex field side by side (rest and
  world positions first); new vertices get the mean of their two parents;
- vertex flags ``(n, F)``: a vertex with any flag (or a boundary corner) is
  never removed; a midpoint has a flag iff both parents have it;
- face sizing ``S (m, 3, 3)`` (tangent tensors from the analysis): split
  children inherit it, flipped faces get the area-weighted mean, faces
  changed by a collapse keep their own. Vertex sizing ``T`` is recomputed from
  it every round (area-weighted, as in the analysis) for splits and
  collapses, so that the final mesh conforms to the vertex sizing the next
  analysis gives; flips use a per-vertex copy frozen for the pass;
- optional conserved face data ``D (m, 9, C)`` (``transfer="conservative"``):
  split children take the parent's linear in-plane interpolant at their own
  points (:func:`_split_point_maps`: the level means are kept exactly, a
  midpoint split halving a triangle's area, and a linear field is carried
  exactly), flip and collapse patches receive the patch total of
  ``area * level mean`` spread uniformly over the new faces;
- provenance ``vorig``/``forig`` (index in the pass input, -1 when changed)
  and per-vertex dirty marks, so that candidates are re-evaluated only near
  changes.

Areas, normals and aspect checks use the rest front positions (material
space) and, for inversion, flatness and area, the world front positions too.
"""

from __future__ import annotations

import numpy as np

from .config import RemeshConfig
from .sizing import edge_sizes, vertex_tensors
from .topology import build_topology, select_independent, update_topology

__all__ = ["WorkMesh", "refine", "coarsen", "flip_until_stable", "metric_quality"]

_RF = slice(0, 3)     # rest front columns of V
_RB = slice(3, 6)     # rest back columns of V
_WF = slice(6, 9)     # world front columns of V
_WB = slice(9, 12)    # world back columns of V
_SQRT3_12 = 12.0 * np.sqrt(3.0)
#: relative slack of size thresholds: sizes within it of a threshold (often
#: exactly 1 in exact arithmetic on structured meshes) are decided the same
#: way for mirror-image edges, whatever their rounding.
_EPS = 1e-9


def _cross(a, b):
    """Row-wise cross products of ``(r, 3)`` arrays: the same operations as
    :func:`numpy.cross`, without its overhead on small batches."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    out = np.empty((len(a), 3))
    out[:, 0] = a1 * b2 - a2 * b1
    out[:, 1] = a2 * b0 - a0 * b2
    out[:, 2] = a0 * b1 - a1 * b0
    return out


def _cross_tri(p0, p1, p2):
    return _cross(p1 - p0, p2 - p0)


def _unit(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def _min_angle(p0, p1, p2):
    """Smallest interior angle (radians) of triangles ``p* (r, 3)``."""
    out = np.full(len(p0), np.pi)
    for a, b, c in ((p0, p1, p2), (p1, p2, p0), (p2, p0, p1)):
        u, v = _unit(b - a), _unit(c - a)
        out = np.minimum(out, np.arccos(np.clip(np.sum(u * v, axis=1), -1.0, 1.0)))
    return out


_SYM = ([0, 4, 8, 1, 2, 5])     # xx, yy, zz, xy, xz, yz of a flattened 3x3


def quad6(d, T6):
    """``d^T T d`` for ``d (r, 3)`` and packed symmetric ``T6 (r, 6)`` (see :data:`_SYM`)."""
    return (T6[:, 0] * d[:, 0] ** 2 + T6[:, 1] * d[:, 1] ** 2 + T6[:, 2] * d[:, 2] ** 2
            + 2.0 * (T6[:, 3] * d[:, 0] * d[:, 1] + T6[:, 4] * d[:, 0] * d[:, 2]
                     + T6[:, 5] * d[:, 1] * d[:, 2]))


def quad(d, T):
    """Quadratic forms ``d_r^T T_r d_r`` for ``d (r, 3)``, ``T (r, 3, 3)``."""
    return np.sum((T @ d[:, :, None])[:, :, 0] * d, axis=1)


#: integration points of the wedge elements (docs/conventions.md): through-thickness
#: levels and in-plane barycentric points (xi, eta)
_ZETA = (-np.sqrt(0.6), 0.0, np.sqrt(0.6))
_XI = ((1 / 6, 1 / 6), (2 / 3, 1 / 6), (1 / 6, 2 / 3))
# shape-function weights (vertex, 1, point, 1) and half level offsets (level, 1) of wedge_cosine
_XW = np.array([[1 - xi - eta for xi, eta in _XI], [xi for xi, _ in _XI],
                [eta for _, eta in _XI]])[:, None, :, None]
_HZ = np.array([0.5 * z for z in _ZETA])[:, None]


def _split_point_maps():
    """(3, 2, 3, 3): the in-plane point values of the two children of a face
    split on its edge ``c -> c + 1`` (child 0 ``(x, mid, o)``, child 1 ``(mid,
    y, o)``), from the parent's three, for ``c`` = 0, 1, 2: the parent's linear
    interpolant through its points, evaluated at the children's.  The children's
    area-weighted means are the parent's (the interpolant is linear and the
    points integrate a linear function exactly), and a field linear in the
    in-plane position is carried exactly."""
    lam = np.array([[1 - xi - eta, xi, eta] for xi, eta in _XI])    # (point, corner)
    inv = np.linalg.inv(lam)
    corners = np.eye(3)
    maps = np.empty((3, 2, 3, 3))
    for c in range(3):
        x, y, o = corners[c], corners[(c + 1) % 3], corners[(c + 2) % 3]
        mid = 0.5 * (x + y)
        for k, child in enumerate(((x, mid, o), (mid, y, o))):
            maps[c, k] = lam @ np.array(child) @ inv
    return maps


_SPLIT_MAPS = _split_point_maps()


def _field_change(before, after, area_before, area_after):
    """Change of a field's integral over a patch, ``before`` -> ``after`` (r, C),
    beyond what the change of the patch's area carries at the field's mean: a
    collapse on a curved boundary shortcuts the polyline and loses area, which
    the boundary tests bound, not the field's transfer (a constant field has no
    change)."""
    area_before = np.asarray(area_before, dtype=float)      # (an empty bincount is integer)
    scale = np.divide(area_after, area_before, out=np.ones_like(area_before), where=area_before > 0)
    return after - before * scale[:, None]


def wedge_cosine(front, back):
    """Smallest cosine, over the 9 integration points, between the level-surface
    normal ``G0 x G1`` and the thickness direction ``G2`` of linear wedges.

    ``front, back (r, 3, 3)``: front and back node positions of each wedge's
    three vertices. The wedge maps ``x = sum_k N_k (M_k + zeta/2 D_k)`` with
    mid nodes ``M = (f + b)/2`` and directors ``D = f - b``; its Jacobian
    ``det J = (G0 x G1) . G2`` is positive at an integration point iff the
    cosine is. The element kernels reject a rest wedge with ``det J <= 0`` at
    any of its points (:func:`skfgrow.shell.kernels.strain_displacement`), so a
    remeshing operation must not create one: a front triangle's orientation
    alone does not show it when the directors are tilted (a sharply folded
    thin sheet), and a child of a split samples the parent wedge at new points.
    Degenerate wedges give ``-inf``.
    """
    # All 9 points at once, component-major arrays and written-out cross and
    # dot products and norms: the same floating-point operations in the same
    # order as np.cross / np.sum / np.linalg.norm on (r, 3) rows, without
    # their overhead on the small batches of candidate faces.
    M = (0.5 * (front + back)).transpose(1, 2, 0)[:, :, None, :]     # (vertex, xyz, 1, r)
    D = (front - back).transpose(1, 2, 0)[:, :, None, :]
    a1, a2 = M[1] - M[0], M[2] - M[0]                                 # (xyz, 1, r)
    d1, d2 = D[1] - D[0], D[2] - D[0]
    g2 = 0.5 * (_XW[0] * D[0] + _XW[1] * D[1] + _XW[2] * D[2])         # (xyz, point, r)
    gn = np.sqrt(g2[0] * g2[0] + g2[1] * g2[1] + g2[2] * g2[2])        # (point, r)
    u, v = a1 + _HZ * d1, a2 + _HZ * d2                               # (xyz, level, r)
    c = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    cn = np.sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2])              # (level, r)
    den = cn[:, None] * gn[None]                                      # (level, point, r)
    dot = c[0][:, None] * g2[0][None] + c[1][:, None] * g2[1][None] + c[2][:, None] * g2[2][None]
    cos = np.divide(dot, den, out=np.full(den.shape, -np.inf), where=den > 0)
    return cos.min(axis=(0, 1)) if cos.shape[2] else np.full(0, np.inf)


def metric_quality(p0, p1, p2, T):
    """Metric-space quality ``12 sqrt(3) A_M / P_M**2`` of triangles.

    ``p* (r, 3)`` rest positions, ``T (r, 3, 3)`` the sizing tensor of each
    triangle. With edge vectors ``e1 = p1 - p0``, ``e2 = p2 - p0`` and their
    metric Gram matrix ``G``, ``A_M = sqrt(det G) / 2`` (the metric
    restricted to the triangle's plane) and the side lengths are
    ``sqrt(G11)``, ``sqrt(G22)``, ``sqrt(G11 + G22 - 2 G12)``.
    """
    e1, e2 = p1 - p0, p2 - p0
    Te1 = (T @ e1[:, :, None])[:, :, 0]
    g11 = np.sum(Te1 * e1, axis=1)
    g12 = np.sum(Te1 * e2, axis=1)
    g22 = quad(e2, T)
    area = 0.5 * np.sqrt(np.maximum(g11 * g22 - g12 ** 2, 0.0))
    per = np.sqrt(np.maximum(g11, 0)) + np.sqrt(np.maximum(g22, 0)) \
        + np.sqrt(np.maximum(g11 + g22 - 2 * g12, 0))
    return np.divide(_SQRT3_12 * area, per ** 2, out=np.zeros_like(area), where=per > 0)


class WorkMesh:
    """Mutable state of one remeshing pass (private to the remesher)."""

    def __init__(self, tris, V, flags, S, D=None, previous=None, resized=None):
        """``tris (m, 3)``, packed vertex data ``V (n, K)`` (rest front, rest back, world
        front, world back first), ``flags (n, F)`` bool, face sizing ``S (m, 3, 3)``,
        optional conserved face data ``D (m, 9, C)``; ``previous``: the work mesh of the
        pass that produced this mesh, whose adjacency and face geometry are reused,
        and with it ``resized``: the faces whose ``S`` may differ from ``previous.S``
        (None: all), the only ones near which the vertex sizing is recomputed."""
        self.tris = np.array(tris, dtype=np.int64)
        self.V = np.array(V, dtype=float)
        n, m = len(self.V), len(self.tris)
        self.flags = np.zeros((n, 0), bool) if flags is None else np.array(flags, dtype=bool)
        self.S = np.array(S, dtype=float).reshape(m, 3, 3)
        self.D = None if D is None else np.array(D, dtype=float)
        self.vorig = np.arange(n)
        self.forig = np.arange(m)
        # Vertices whose neighbourhood changed since collapses (column 0) and
        # flips (column 1) were last evaluated there; candidates elsewhere
        # keep their verdict and are skipped.
        self.dirty = np.ones((n, 2), dtype=bool)
        self.splits = self.flips = self.collapses = self.rounds = 0
        self.rejected = {}
        self.topo = None
        # set by the remesher for the next pass: the analysis ``S`` this pass
        # started from, the input's face count per vertex, the output's
        # integration points
        self._S0 = self._valence0 = self._points = None
        # A scene without a world solve has world == rest bit for bit (the
        # world mirrors the rest configuration); operations average both alike,
        # so it stays so, and every world-space test would repeat its rest-space
        # twin on the same numbers: they are skipped (same verdicts).
        self.mirror = bool(np.array_equal(self.V[:, _RF.start:_RB.stop], self.V[:, _WF.start:_WB.stop]))
        if not self._adopt_geometry(previous, resized):
            self._geometry()
        # Flips judge quads with a per-vertex metric frozen for the pass
        # (new vertices get their parents' mean), as ARCSim does: with the
        # recomputed metric, which flips themselves perturb, strongly
        # anisotropic sizing can make an edge flip back and forth.
        self.Tflip = self.T.copy()
        self.corner = np.zeros(n, dtype=bool)      # set by mark_corners
        self.straight = np.zeros(n, dtype=bool)
        # column of ``flags`` that holds faces (HOLD_FLAG), set by the driver
        self.hold = None
        # ``(columns of V, allowed change per area)`` of the fields whose integral
        # flips and collapses keep (RemeshConfig.keep_integral), set by the driver; None: off
        self.keep = None
        # the remesh call's IntegralBudget for those fields (shared by its passes); None: none
        self.keep_budget = None

    # ---------------------------------------------------------------- state
    @property
    def n(self):
        return len(self.V)

    @property
    def m(self):
        return len(self.tris)

    @property
    def rest(self):
        return self.V[:, _RF]

    @property
    def world(self):
        return self.V[:, _WF]

    @property
    def changed(self):
        return bool(self.splits or self.flips or self.collapses)

    _FACE_ARRAYS = ("_cr", "area", "area_w", "nrm", "nrm_w", "wedge", "_L")
    _VERTEX_ARRAYS = ("vnrm", "T", "T6")

    def _geometry(self, faces=None, face_keep=None, vertex_keep=None, vertices=None):
        """Rebuild adjacency, face areas/normals/wedges and vertex sizing.

        Without arguments everything is computed from scratch. After an
        operation (vertices never move, so only faces whose vertices changed
        change shape): ``faces`` lists the faces (current numbering) that are
        new or whose vertices changed; ``face_keep`` (previous ``m``,) and
        ``vertex_keep`` (previous ``n`` plus appended vertices,) mark the rows
        of the per-face and per-vertex arrays that survive, appended faces and
        vertices get new rows. Face geometry is then recomputed for
        ``faces`` only, vertex normals and sizing at their vertices (and
        ``vertices``) only, each summed over the incident faces in ascending
        order as :func:`numpy.bincount` over all faces does, so the result
        equals the full computation bit for bit at the cost of the changed
        faces; likewise the edge sizes at the edges touching those vertices.
        The adjacency is updated (:func:`update_topology`) after splits and
        flips, rebuilt after collapses (which renumber everything).
        """
        t = self.tris
        old_topo, old_size = self.topo, getattr(self, "size", None)
        if faces is not None and old_topo is not None and face_keep is None and vertex_keep is None:
            # splits and flips: faces rewritten or appended, numbering kept
            self.topo = update_topology(old_topo, t, self.n, faces)
        else:
            self.topo = build_topology(t, self.n)
        X, W = self.rest, self.world
        full = faces is None or getattr(self, "area", None) is None
        m, n = self.m, self.n
        names = self._face_arrays()
        if full:
            F = np.arange(m)
            for name in names:
                setattr(self, name, np.empty((m, 3) if name in ("_cr", "nrm", "nrm_w", "_L") else m))
        else:
            F = np.unique(np.asarray(faces, dtype=np.int64))
            for name in names:
                arr = getattr(self, name)
                if face_keep is not None:
                    arr = arr[face_keep]
                if len(arr) < m:
                    arr = np.concatenate([arr, np.empty((m - len(arr),) + arr.shape[1:])])
                setattr(self, name, arr)
        tf = t[F]
        cr = _cross_tri(X[tf[:, 0]], X[tf[:, 1]], X[tf[:, 2]])
        self._cr[F] = cr
        self.area[F] = 0.5 * np.linalg.norm(cr, axis=1)
        self.nrm[F] = _unit(cr)
        if self.mirror:
            self.area_w, self.nrm_w = self.area, self.nrm
            self.wedge[F] = self._wedge_of(tf, _RF, _RB)
        else:
            cw = _cross_tri(W[tf[:, 0]], W[tf[:, 1]], W[tf[:, 2]])
            self.area_w[F] = 0.5 * np.linalg.norm(cw, axis=1)
            self.nrm_w[F] = _unit(cw)
            self.wedge[F] = np.minimum(self._wedge_of(tf, _RF, _RB), self._wedge_of(tf, _WF, _WB))
        if full:
            A, Fs = None, np.arange(m)
        else:
            for name in self._VERTEX_ARRAYS:
                arr = getattr(self, name)
                if vertex_keep is not None:
                    if len(arr) < len(vertex_keep):
                        arr = np.concatenate([arr, np.zeros((len(vertex_keep) - len(arr),) + arr.shape[1:])])
                    arr = arr[vertex_keep]
                if len(arr) < n:
                    arr = np.concatenate([arr, np.zeros((n - len(arr),) + arr.shape[1:])])
                setattr(self, name, arr)
            A = tf.ravel() if vertices is None else np.r_[tf.ravel(), vertices]
            A = np.unique(A)
            Fs = self._faces_at(A)
        ts = t[Fs]
        idx = ts.ravel()
        vn = np.empty((n, 3))
        for c in range(3):
            vn[:, c] = np.bincount(idx, weights=np.repeat(self._cr[Fs, c], 3), minlength=n)
        if full:
            self.vnrm = _unit(vn)
        else:
            self.vnrm[A] = _unit(vn[A])
        self._sizing(A, Fs, None if full else (old_topo, old_size, vertex_keep))

    def _sizing(self, A=None, Fs=None, old=None):
        """Vertex sizing ``T``, ``T6`` at vertices ``A`` (all if None), the
        per-face edge lengths ``_L`` in the face metric of the faces ``Fs``
        around them (all if None) and the edge sizes, from the face arrays.

        ``old = (topology, sizes, vertex_keep)`` before the change: the edges
        with no end in ``A`` existed before (operations create edges only
        between vertices of changed faces, all in ``A``), as did those with
        no end among ``A`` and the removed vertices in the old numbering, in
        the same order (vertex renumbering is monotone); they keep their size.
        """
        t, X = self.tris, self.rest
        if A is None:
            self.T = vertex_tensors(X, t, self.S, self.area, self.vnrm)
            self.T6 = self.T.reshape(-1, 9)[:, _SYM]
            self._L = self._face_lengths(t)
        else:
            TA = vertex_tensors(X, t[Fs], self.S[Fs], self.area[Fs], self.vnrm, rows=A)
            self.T[A] = TA
            self.T6[A] = TA.reshape(-1, 9)[:, _SYM]
            self._L[Fs] = self._face_lengths(t[Fs])
        e = self.topo.edges
        redo = None
        if A is not None and old is not None and old[0] is not None and old[1] is not None:
            old_topo, old_size, vertex_keep = old
            hit = np.zeros(self.n, dtype=bool)
            hit[A] = True
            redo = hit[e[:, 0]] | hit[e[:, 1]]
            if vertex_keep is None:
                hit_old = np.zeros(max(self.n, old_topo.n), dtype=bool)
                hit_old[A] = True
            else:
                hit_old = ~vertex_keep
                hit_old[np.flatnonzero(vertex_keep)[A]] = True
            hit_old = hit_old[:old_topo.n]
            eo = old_topo.edges
            same = ~(hit_old[eo[:, 0]] | hit_old[eo[:, 1]])
            if np.count_nonzero(same) != len(e) - np.count_nonzero(redo):
                redo = None         # (cannot happen; full recomputation as a safeguard)
        if redo is None:
            du = X[e[:, 1]] - X[e[:, 0]]
            self.size = np.sqrt(np.maximum(0.5 * quad6(du, self.T6[e[:, 0]] + self.T6[e[:, 1]]), 0.0))
        else:
            size = np.empty(len(e))
            size[~redo] = old_size[same]
            er = e[redo]
            du = X[er[:, 1]] - X[er[:, 0]]
            size[redo] = np.sqrt(np.maximum(0.5 * quad6(du, self.T6[er[:, 0]] + self.T6[er[:, 1]]), 0.0))
            self.size = size

    def _faces_at(self, vertices):
        """Faces incident to any of ``vertices``, ascending."""
        hit = np.zeros(self.n, dtype=bool)
        hit[vertices] = True
        return np.flatnonzero(hit[self.tris].any(axis=1))

    def _face_lengths(self, t):
        """Squared lengths ``(r, 3)`` of the edges of faces ``t (r, 3)`` (local edge ``c``
        from corner ``c`` to ``c + 1``) in the face metric, the mean of its vertex tensors."""
        X = self.rest
        Tf = self.T[t].mean(axis=1)
        L = np.empty((len(t), 3))
        for c in range(3):
            d = X[t[:, (c + 1) % 3]] - X[t[:, c]]
            L[:, c] = quad(d, Tf)
        return L

    def _adopt_geometry(self, other, resized=None):
        """Take adjacency and face geometry from ``other``, a :class:`WorkMesh` whose final
        mesh is this one (the previous pass), and recompute the sizing only (only
        around the faces ``resized`` if given, whose ``S`` differs from ``other.S``).
        Returns False (and changes nothing) if the meshes differ."""
        if other is None or other.topo is None or other.tris.shape != self.tris.shape \
                or other.V.shape[0] != self.V.shape[0] or not np.array_equal(other.tris, self.tris) \
                or not np.array_equal(other.V[:, :12], self.V[:, :12]):
            return False
        self.topo = other.topo
        for name in self._face_arrays():
            setattr(self, name, getattr(other, name).copy())
        if self.mirror:
            self.area_w, self.nrm_w = self.area, self.nrm
        elif other.mirror:
            self.area_w, self.nrm_w = self.area.copy(), self.nrm.copy()
        self.vnrm = other.vnrm.copy()
        if resized is None:
            self._sizing()
            return True
        for name in ("T", "T6", "_L"):
            setattr(self, name, getattr(other, name).copy())
        A = np.unique(self.tris[resized].ravel())
        self._sizing(A, self._faces_at(A), (other.topo, other.size, None))
        return True

    def _face_arrays(self):
        """Names of the per-face arrays this mesh stores (world ones alias rest ones when mirrored)."""
        if self.mirror:
            return tuple(a for a in self._FACE_ARRAYS if a not in ("area_w", "nrm_w"))
        return self._FACE_ARRAYS

    def _spaces(self):
        """Column slices (front, back) of the configurations whose geometry is tested."""
        return ((_RF, _RB),) if self.mirror else ((_RF, _RB), (_WF, _WB))

    def _wedge_of(self, tris, front=_RF, back=_RB, V=None):
        """Wedge cosines (:func:`wedge_cosine`) of faces ``tris (r, 3)`` in ``V``'s rest or world columns."""
        V = self.V if V is None else V
        return wedge_cosine(V[:, front][tris], V[:, back][tris])

    def _wedge_ok(self, new_tris, old_worst, wedge_min, V=None):
        """New faces' wedges (rest and world) are valid: cosine above ``wedge_min``,
        or positive and no worse than ``old_worst`` (the patch before)."""
        q = np.min([self._wedge_of(new_tris, f, b, V) for f, b in self._spaces()], axis=0)
        return (q > 0) & (q >= np.minimum(wedge_min, old_worst) * (1.0 - 1e-9))

    def mark_corners(self, angle):
        """Flag boundary corners (turning angle >= ``angle``) and pinched boundary vertices."""
        topo, t = self.topo, self.tris
        h = topo.half[topo.boundary_edge, 0]
        f, c = h // 3, h % 3
        a, b = t[f, c], t[f, (c + 1) % 3]
        out_count = np.bincount(a, minlength=self.n)
        nxt = np.full(self.n, -1)
        prv = np.full(self.n, -1)
        nxt[a] = b
        prv[b] = a
        bv = np.flatnonzero(out_count == 1)
        bv = bv[prv[bv] >= 0]
        X = self.rest
        d1 = _unit(X[bv] - X[prv[bv]])
        d2 = _unit(X[nxt[bv]] - X[bv])
        turn = np.arccos(np.clip(np.sum(d1 * d2, axis=1), -1.0, 1.0))
        # inclusive with slack: a polygon turning by exactly ``angle`` (a 36-gon
        # for 10 degrees) keeps all its corners whatever the rounding
        self.corner[bv[turn > angle - 1e-9]] = True
        self.corner[out_count > 1] = True
        # boundary vertices on straight stretches: merging two of them keeps
        # the polyline exactly (the midpoint lies on the same line)
        self.straight = np.zeros(self.n, dtype=bool)
        self.straight[bv[turn <= 1e-8]] = True

    @property
    def removable(self):
        return ~(self.corner | self.flags.any(axis=1))

    def _held_edges(self, edges):
        """Mask ``(len(edges),)``: an edge next to a held face (all three
        vertices flagged :data:`HOLD_FLAG`) is neither split nor flipped.
        Collapses need no test: they change only faces around a removed
        vertex, and a flagged vertex is never removed."""
        if self.hold is None:
            return np.zeros(len(edges), dtype=bool)
        held_face = self.flags[:, self.hold][self.tris].all(axis=1)
        h = self.topo.half[edges]
        return np.any((h >= 0) & held_face[np.maximum(h, 0) // 3], axis=1)

    # ------------------------------------------------------------- helpers
    def _dirty_ring(self, col):
        """Dirty mask of column ``col`` grown by one ring; the column is then cleared."""
        d = self.dirty[:, col]
        e = self.topo.edges
        # (bincount, not d2[e0] |= ..., which keeps only the last of repeated indices)
        hits = np.bincount(e[:, 0], weights=d[e[:, 1]], minlength=self.n) \
            + np.bincount(e[:, 1], weights=d[e[:, 0]], minlength=self.n)
        d2 = d | (hits > 0)
        self.dirty[:, col] = False
        return d2

    def _tie_keys(self, edges):
        """Tie-break key in [-1, 1) for edges ``(k, 2)``: a hash of the distances
        ``|x - c|`` of the edge midpoint from the centre ``c`` of the rest bounding
        box along each axis (quantised to 2**-24 of the extent).

        It is invariant under mirrors about the coordinate planes through ``c``
        (mirror images stay tied, so symmetric meshes stay symmetric) but varies
        from edge to edge like a random number, so that regular meshes, whose
        candidates all tie on size, still get many local winners per round (a
        smooth key such as the distance from the centre would let only a few
        win: a wavefront).
        """
        X = self.rest
        lo, hi = X.min(axis=0), X.max(axis=0)
        extent = max(float(np.max(hi - lo)), 1e-300)
        off = np.abs(0.5 * (X[edges[:, 0]] + X[edges[:, 1]]) - 0.5 * (lo + hi)) / extent
        q = np.round(off * 2.0 ** 24).astype(np.int64)
        h = (q[:, 0] * 73856093) ^ (q[:, 1] * 19349663) ^ (q[:, 2] * 83492791)
        h = (h ^ (h >> 13)) * 1274126177
        h = (h ^ (h >> 16)) & 0x7FFFFFFF
        return [h / 2.0 ** 30 - 1.0]

    def _half_vertices(self, h):
        f, c = h // 3, h % 3
        t = self.tris
        return f, t[f, c], t[f, (c + 1) % 3], t[f, (c + 2) % 3]

    def _append_vertices(self, a, b):
        """Append midpoints of vertex pairs ``(a, b)``; return their indices."""
        k = len(a)
        new = np.arange(self.n, self.n + k)
        self.V = np.concatenate([self.V, 0.5 * (self.V[a] + self.V[b])])
        self.flags = np.concatenate([self.flags, self.flags[a] & self.flags[b]])
        self.corner = np.concatenate([self.corner, np.zeros(k, bool)])
        # a midpoint of a boundary edge between straight vertices is straight
        self.straight = np.concatenate([self.straight, self.straight[a] & self.straight[b]])
        self.vorig = np.concatenate([self.vorig, np.full(k, -1)])
        self.dirty = np.concatenate([self.dirty, np.ones((k, 2), bool)])
        self.Tflip = np.concatenate([self.Tflip, 0.5 * (self.Tflip[a] + self.Tflip[b])])
        return new

    def _level_means(self, faces):
        return self.D[faces].reshape(len(faces), 3, 3, -1).mean(axis=2)   # (r, 3, C)

    def _redistribute(self, old_faces, old_patch, old_area, new_faces, new_patch, new_area, npatch):
        """Give ``new_faces`` the patch totals of ``area * level mean`` of ``old_faces``."""
        if self.D is None:
            return
        lm = self._level_means(old_faces) * old_area[:, None, None]
        C = lm.shape[2]
        tot = np.zeros((npatch, 3, C))
        np.add.at(tot, old_patch, lm)
        anew = np.bincount(new_patch, weights=new_area, minlength=npatch)
        val = tot / anew[:, None, None]
        self.D[new_faces] = np.repeat(val[new_patch], 3, axis=1)

    # --------------------------------------------------------------- split
    def _face_longest(self):
        """Per face: mask ``(m, 3)`` of its longest edges in the face's own metric.

        The face metric is the mean of its three vertex tensors, so within a
        face the choice is that of longest-edge bisection in a uniform metric
        (Rivara), whose children keep a bounded shape quality. Near-ties
        (1e-9 relative) all count as longest.
        """
        L = self._L
        return L >= L.max(axis=1, keepdims=True) * (1.0 - 1e-9)

    def split_round(self, wedge_min=0.0):
        """Bisect an independent set of edges, refining every edge of size > 1.

        Longest-edge propagation (LEPP): a face with an edge of size > 1 asks
        for its longest edge to be split; if that edge is not also the longest
        of the face across it, that face joins the request, and so on. Only
        *terminal* edges (longest in all their faces) are split, largest
        size first, on faces no other split of the round touches. An edge
        whose children would have invalid wedges (:meth:`_wedge_ok`, against
        ``wedge_min``) is not split.
        """
        topo, s = self.topo, self.size
        te = topo.tri_edges
        big = s > 1.0 + _EPS
        if not big.any():
            return 0
        longest = self._face_longest()                      # (m, 3)
        half = topo.half
        # Propagate from the faces with a big edge one front of newly needed
        # faces at a time: the fixed point of "a needed face desires its
        # longest edges; a desired edge not longest in the face across makes
        # that face needed", at the cost of the faces it reaches.
        need = np.any(big[te], axis=1)
        desired = np.zeros(len(s), dtype=bool)
        front = np.flatnonzero(need)
        while len(front):
            e = te[front][longest[front]]
            e = np.unique(e[~desired[e]])
            desired[e] = True
            h = half[e].ravel()
            h = h[h >= 0]
            f, c = h // 3, h % 3
            front = np.unique(f[~longest[f, c] & ~need[f]])
            need[front] = True
        # terminal edges: desired and longest in all their faces
        cand = np.flatnonzero(desired)
        hc = half[cand]
        terminal = np.ones(len(cand), dtype=bool)
        for side in (0, 1):
            h = hc[:, side]
            has = h >= 0
            terminal[has] &= longest[h[has] // 3, h[has] % 3]
        cand = cand[terminal]
        cand = cand[~self._held_edges(cand)]
        if len(cand) == 0:
            return 0
        cand = cand[self._split_wedges_ok(cand, wedge_min)]
        if len(cand) == 0:
            return 0
        half = half[cand]
        item = np.repeat(np.arange(len(cand)), 2)
        res = (half // 3).ravel()
        ok = half.ravel() >= 0
        sel = select_independent(-s[cand], item[ok], res[ok], self.m, fallback=True,
                                 secondary=self._tie_keys(topo.edges[cand]))
        E = cand[sel]
        half = half[sel]
        a, b = topo.edges[E, 0], topo.edges[E, 1]
        mid = self._append_vertices(a, b)
        new_tris, new_S, new_D, changed = [], [], [], []
        for side in (0, 1):
            h = half[:, side]
            has = h >= 0
            f, x, y, o = self._half_vertices(h[has])
            mm = mid[has]
            new_tris.append(np.c_[mm, y, o])
            self.tris[f] = np.c_[x, mm, o]
            new_S.append(self.S[f])
            if self.D is not None:
                # the children's points in their own corner order: by position, not
                # copied in the parent's (a child starts at the parent's corner c)
                cols = self.D.shape[2]
                parent = self.D[f].reshape(len(f), 3, 3, cols)           # (face, level, point, C)
                maps = _SPLIT_MAPS[h[has] % 3]                             # (face, child, 3, 3)
                child = np.einsum("fkpq,flqc->kflpc", maps, parent).reshape(2, len(f), 9, cols)
                self.D[f] = child[0]
                new_D.append(child[1])
            changed.append(f)
        m0 = self.m
        self.tris = np.concatenate([self.tris] + new_tris)
        self.S = np.concatenate([self.S] + new_S)
        if self.D is not None:
            self.D = np.concatenate([self.D] + new_D)
        changed = np.concatenate(changed)
        self.forig[changed] = -1
        self.forig = np.concatenate([self.forig, np.full(self.m - m0, -1)])
        self.dirty[self.tris[changed].ravel()] = True
        self.dirty[self.tris[m0:].ravel()] = True
        self.splits += len(E)
        self.rounds += 1
        self._geometry(np.r_[changed, np.arange(m0, self.m)])
        return len(E)

    def _split_wedges_ok(self, cand, wedge_min):
        """Mask ``(len(cand),)``: bisecting each edge keeps all child wedges valid."""
        topo = self.topo
        a, b = topo.edges[cand, 0], topo.edges[cand, 1]
        Vm = np.concatenate([self.V, 0.5 * (self.V[a] + self.V[b])])
        mm = self.n + np.arange(len(cand))
        ok = np.ones(len(cand), dtype=bool)
        for side in (0, 1):
            h = topo.half[cand, side]
            has = np.flatnonzero(h >= 0)
            f, x, y, o = self._half_vertices(h[has])
            worst = self.wedge[f]
            for child in (np.c_[x, mm[has], o], np.c_[mm[has], y, o]):
                ok[has] &= self._wedge_ok(child, worst, wedge_min, Vm)
        self.rejected["split_wedge"] = self.rejected.get("split_wedge", 0) + int(np.count_nonzero(~ok))
        return ok

    # ---------------------------------------------------------------- flip
    def flip_round(self, config: RemeshConfig):
        """Flip an independent set of edges violating the anisotropic Delaunay criterion."""
        topo = self.topo
        d2 = self._dirty_ring(1)
        e = topo.edges
        inner = np.flatnonzero(~topo.boundary_edge & (d2[e[:, 0]] | d2[e[:, 1]]))
        inner = inner[~self._held_edges(inner)]
        if len(inner) == 0:
            return 0
        h0, h1 = topo.half[inner, 0], topo.half[inner, 1]
        f0, x, z, w = self._half_vertices(h0)
        f1, z1, x1, y = self._half_vertices(h1)
        X, T = self.rest, self.Tflip
        # Bossen-Heckbert: flip when the metric angles at y and w (opposite
        # the edge) sum to more than pi, i.e. sin(a_y + a_w) < 0. Each angle
        # is measured in the plane of its own face with the mean sizing of the
        # four vertices; sines come from metric Gram determinants, their sign
        # from the orientation about the mean normal (scale-free form of the
        # thesis criterion).
        nq = self.nrm[f0] + self.nrm[f1]
        Tm = 0.25 * (T[x] + T[z] + T[w] + T[y])

        def angle(u, v):
            Tu = (Tm @ u[:, :, None])[:, :, 0]
            guu, guv, gvv = np.sum(Tu * u, axis=1), np.sum(Tu * v, axis=1), quad(v, Tm)
            nn = np.sqrt(np.maximum(guu * gvv, 1e-300))
            sgn = np.sign(np.sum(_cross(u, v) * nq, axis=1))
            return sgn * np.sqrt(np.maximum(guu * gvv - guv ** 2, 0.0)) / nn, guv / nn

        sa, ca = angle(X[z] - X[y], X[x] - X[y])
        sb, cb = angle(X[x] - X[w], X[z] - X[w])
        sine = sa * cb + ca * sb
        cand = sine < -config.flip_tolerance
        cand &= (w != y) & ~topo.has_edge(w, y)
        if not cand.any():
            return 0
        idx = np.flatnonzero(cand)
        f0, f1, x, z, w, y, sine = f0[idx], f1[idx], x[idx], z[idx], w[idx], y[idx], sine[idx]
        W = self.world
        ok = np.ones(len(idx), dtype=bool)
        t = self.tris
        # Flipping a non-planar quad changes the surface (a ridge becomes a
        # valley), in rest and in world space: only nearly planar quads flip.
        cos_max = np.cos(config.flip_max_dihedral)
        ok &= np.sum(self.nrm[f0] * self.nrm[f1], axis=1) >= cos_max
        spaces = ((X, self.nrm, self.area),)
        if not self.mirror:
            ok &= np.sum(self.nrm_w[f0] * self.nrm_w[f1], axis=1) >= cos_max
            spaces += ((W, self.nrm_w, self.area_w),)
        for P, nrm, area in spaces:
            new_faces = ((w, x, y), (y, z, w))
            cr = [_cross_tri(P[u], P[v], P[q]) for u, v, q in new_faces]
            for cc in cr:
                nn = _unit(cc)
                ok &= np.sum(nn * nrm[f0], axis=1) > config.normal_dot_min
                ok &= np.sum(nn * nrm[f1], axis=1) > config.normal_dot_min
            # Small faces: allowed only if the flip raises the smallest angle
            # (a Euclidean Delaunay flip always does, Lawson); relative slack so
            # that equal-area flips (parallelograms) do not hinge on rounding.
            amin_new = np.minimum(*(0.5 * np.linalg.norm(cc, axis=1) for cc in cr))
            limit = np.minimum(config.area_min, np.minimum(area[f0], area[f1])) * (1.0 - 1e-9)
            # (angles only where they decide)
            r = np.flatnonzero(ok & ~(amin_new >= limit))
            if len(r):
                ang_new = np.minimum(*(_min_angle(P[u[r]], P[v[r]], P[q[r]]) for u, v, q in new_faces))
                ang_old = np.minimum(*(_min_angle(P[t[g[r], 0]], P[t[g[r], 1]], P[t[g[r], 2]])
                                       for g in (f0, f1)))
                ok[r] = ang_new > ang_old
        r = np.flatnonzero(ok)      # (wedges only where they decide)
        worst = np.minimum(self.wedge[f0[r]], self.wedge[f1[r]])
        for new in (np.c_[w, x, y], np.c_[y, z, w]):
            ok[r] &= self._wedge_ok(new[r], worst, config.wedge_min)
        s_old = edge_sizes(X, np.c_[x, z], T)
        s_new = edge_sizes(X, np.c_[w, y], T)
        ok &= s_new <= np.maximum(1.0, s_old) * (1 + _EPS)
        change = None
        if self.keep is not None and ok.any():
            within, change = self._flip_integral_changes(f0, f1, x, z, w, y)
            ok &= within
        if not ok.any():
            return 0
        keep = np.flatnonzero(ok)
        f0, f1, x, z, w, y, sine = (v[keep] for v in (f0, f1, x, z, w, y, sine))
        item = np.r_[np.arange(len(keep)), np.arange(len(keep))]
        sel = select_independent(sine, item, np.r_[f0, f1], self.m)
        # valid flips that lost to a neighbour are retried next round
        self.dirty[np.r_[x[~sel], z[~sel]], 1] = True
        if change is not None and self.keep_budget is not None:
            sel[sel] = self._within_budget(change[keep[sel]])
        if not sel.any():
            return 0
        f0, f1, x, z, w, y = (v[sel] for v in (f0, f1, x, z, w, y))
        k = len(f0)
        a0, a1_ = self.area[f0], self.area[f1]
        S_mean = (self.S[f0] * a0[:, None, None] + self.S[f1] * a1_[:, None, None]) \
            / (a0 + a1_)[:, None, None]
        old_faces = np.r_[f0, f1]
        old_area = np.r_[a0, a1_]
        self.tris[f0] = np.c_[w, x, y]
        self.tris[f1] = np.c_[y, z, w]
        self.S[f0] = S_mean
        self.S[f1] = S_mean
        if self.D is not None:
            Xr = self.rest
            new_area = 0.5 * np.linalg.norm(_cross_tri(*(Xr[self.tris[old_faces, j]] for j in range(3))),
                                            axis=1)
            patch = np.r_[np.arange(k), np.arange(k)]
            # _redistribute reads the old values before writing the same slots.
            self._redistribute(old_faces, patch, old_area, old_faces, patch, new_area, k)
        self.forig[old_faces] = -1
        self.dirty[np.r_[x, y, z, w]] = True   # both columns
        self.flips += k
        self.rounds += 1
        self._geometry(old_faces)
        return k

    def _flip_integral_changes(self, f0, f1, x, z, w, y):
        """``(within (k,) bool, change (k, C))``: flipping edge x-z of faces
        f0 = (x, z, w) and f1 = (z, x, y) into (w, x, y), (y, z, w) changes the
        P1 integral over the quad (rest front surface) of the fields of
        :attr:`keep` by ``change`` (:func:`_field_change`), within their
        allowed change per unit of quad area or not."""
        cols, allowed = self.keep
        X, U = self.rest, self.V[:, cols]
        a_old = self.area[f0], self.area[f1]
        a_new = [0.5 * np.linalg.norm(_cross_tri(X[u], X[v], X[q]), axis=1) for u, v, q in ((w, x, y), (y, z, w))]
        before = (a_old[0][:, None] * (U[x] + U[z] + U[w]) + a_old[1][:, None] * (U[z] + U[x] + U[y])) / 3.0
        after = (a_new[0][:, None] * (U[w] + U[x] + U[y]) + a_new[1][:, None] * (U[y] + U[z] + U[w])) / 3.0
        area = a_old[0] + a_old[1]
        change = _field_change(before, after, area, a_new[0] + a_new[1])
        return np.all(np.abs(change) <= allowed * area[:, None], axis=1), change

    def _within_budget(self, change):
        """(k,) bool: which of k independent operations, changing the kept
        integrals by ``change (k, C)``, the call's :attr:`keep_budget` admits;
        spends what they change.  Smallest changes (relative to the budget)
        first, so that a spent budget refuses the largest ones."""
        b = self.keep_budget
        if np.all(np.abs(b.spent) + np.abs(change).sum(axis=0) <= b.allowed):
            b.spent += change.sum(axis=0)
            return np.ones(len(change), dtype=bool)
        # (a field with no budget, identically zero, has no change either)
        rel = np.abs(change) / np.where(b.allowed > 0, b.allowed, np.inf)
        admit = np.zeros(len(change), dtype=bool)
        for r in np.argsort(rel.max(axis=1), kind="stable"):
            trial = b.spent + change[r]
            if np.all(np.abs(trial) <= b.allowed):
                b.spent = trial
                admit[r] = True
        self._count("integral_budget", ~admit)
        return admit

    # ------------------------------------------------------------ collapse
    def collapse_round(self, config: RemeshConfig):
        """Collapse an independent set of admissible short edges (shortest first).

        Candidates are edges of size <= 1 - h (collapsing a longer edge would
        practically always create a new edge longer than that) near vertices
        whose neighbourhood changed since their last evaluation. Admissible:
        see :meth:`_evaluate_collapses`. Conflicts: two collapses may not share
        a vertex of their patches (the faces around the removed vertices).
        """
        topo, t = self.topo, self.tris
        limit = 1.0 - config.hysteresis
        dirty2 = self._dirty_ring(0)
        e = topo.edges
        cand = np.flatnonzero((self.size <= limit * (1 + _EPS)) & (dirty2[e[:, 0]] | dirty2[e[:, 1]]))
        if len(cand) == 0:
            return 0
        rem = self.removable
        bv, be = topo.boundary_vertex, topo.boundary_edge
        a, b = e[cand, 0], e[cand, 1]
        # Directed candidates i -> j (endpoint: i removed, j kept) and, in
        # midpoint mode, merges of two removable vertices into their midpoint
        # (interior edges, or boundary edges on a straight stretch, so that
        # the polyline is kept exactly); a boundary vertex only moves along a
        # boundary edge.
        both = np.zeros(len(cand), dtype=bool)
        if config.collapse == "midpoint":
            st = self.straight
            both = rem[a] & rem[b] & ((~bv[a] & ~bv[b]) | (be[cand] & st[a] & st[b]))
        ci, cj, cedge, cmid = [a[both]], [b[both]], [cand[both]], [np.ones(both.sum(), bool)]
        for i, j in ((a, b), (b, a)):
            ok = rem[i] & (~bv[i] | be[cand]) & ~both
            ci.append(i[ok])
            cj.append(j[ok])
            cedge.append(cand[ok])
            cmid.append(np.zeros(ok.sum(), bool))
        ci, cj, cedge, cmid = (np.concatenate(v) for v in (ci, cj, cedge, cmid))
        if len(ci) == 0:
            return 0
        valid, quality, owner, faces, change = self._evaluate_collapses(ci, cj, cedge, cmid, config)
        if not valid.any():
            return 0
        # One candidate per edge: the direction giving the better worst face.
        vi = np.flatnonzero(valid)
        order = np.lexsort((vi, -quality[vi], cedge[vi]))
        vi = vi[order]
        first = np.r_[True, cedge[vi][1:] != cedge[vi][:-1]]
        vi = vi[first]
        pick = np.zeros(len(ci), bool)
        pick[vi] = True
        in_pick = pick[owner]
        pos = np.full(len(ci), -1)
        pos[vi] = np.arange(len(vi))
        c_owner = pos[owner[in_pick]]
        c_faces = faces[in_pick]
        claim_item = np.repeat(c_owner, 3)
        claim_res = t[c_faces].ravel()
        # Shortest first, but only coarsely (size bins of ratio 2**(1/4)),
        # ordered within a bin by a mirror-invariant hash: a strict order on a
        # smoothly varying size field would let only its few local minima win
        # each round. Tied conflicting candidates (mirror images) are
        # deferred; only the endpoint mode, which cannot preserve symmetry
        # anyway, breaks ties by index when nothing else can progress.
        s_vi = np.maximum(self.size[cedge[vi]], 1e-300)
        prio = np.floor(4.0 * np.log2(s_vi)) + 0.45 * self._tie_keys(topo.edges[cedge[vi]])[0]
        sel = select_independent(prio, claim_item, claim_res, self.n,
                                 fallback=config.collapse == "endpoint")
        if not sel.any():
            return 0
        # Valid but beaten candidates are retried next round.
        lost = vi[~sel]
        self.dirty[ci[lost], 0] = True
        self.dirty[cj[lost], 0] = True
        if change is not None and self.keep_budget is not None:
            sel[sel] = self._within_budget(change[vi[sel]])
            if not sel.any():
                return 0
        chosen = vi[sel]
        changes = self._apply_collapses(ci[chosen], cj[chosen], cmid[chosen], c_owner, c_faces, sel)
        self.collapses += len(chosen)
        self.rounds += 1
        self._geometry(**changes)
        return len(chosen)

    def _patch_faces(self, ci, cj, cmid):
        """Faces changed or removed by each candidate: ``(owner, face)`` grouped by owner."""
        topo = self.topo
        oi, fi = topo.star(ci)
        if not cmid.any():
            return oi, fi
        mids = np.flatnonzero(cmid)
        oj, fj = topo.star(cj[mids])
        oj = mids[oj]
        t = self.tris[fj]
        not_shared = ~np.any(t == ci[oj][:, None], axis=1)
        owner = np.r_[oi, oj[not_shared]]
        face = np.r_[fi, fj[not_shared]]
        order = np.argsort(owner, kind="stable")
        return owner[order], face[order]

    def _evaluate_collapses(self, ci, cj, cedge, cmid, config):
        """Admissibility of collapse candidates, cheapest tests first.

        Returns ``(valid (c,), worst new-face quality (c,), owner (r,), face (r,),
        change)`` where ``(owner, face)`` lists the patch faces of the valid
        candidates and ``change (c, C)`` their changes of the kept integrals
        (None without :attr:`keep`).
        Rejection counts per test accumulate in ``self.rejected``.
        """
        topo, t = self.topo, self.tris
        X, W, T = self.rest, self.world, self.T
        c = len(ci)
        quality = np.full(c, np.inf)
        deg, bvx = topo.degree, topo.boundary_vertex
        # -- topology: the vertices opposite the edge lose an edge, a
        # tetrahedron-like pair must not fold, a merged vertex needs valence.
        h = topo.half[cedge]
        opp = np.full((c, 2), -1)
        bad = np.zeros(c, dtype=bool)
        for side in (0, 1):
            hs = h[:, side]
            has = hs >= 0
            opp[has, side] = t[hs[has] // 3, (hs[has] % 3 + 2) % 3]
            ov = np.maximum(opp[:, side], 0)
            bad |= has & (deg[ov] < np.where(bvx[ov], 3, 4))
        bad |= ~bvx[ci] & ~bvx[cj] & (deg[ci] == 3) & (deg[cj] == 3)
        bad |= cmid & (deg[ci] + deg[cj] - 4 < 3)
        self._count("valence", bad)
        idx = np.flatnonzero(~bad)
        # Target state: j for endpoint collapses, the midpoint for merges.
        Xt = np.where(cmid[:, None], 0.5 * (X[ci] + X[cj]), X[cj])
        Wt = np.where(cmid[:, None], 0.5 * (W[ci] + W[cj]), W[cj])
        Tt = np.where(cmid[:, None, None], 0.5 * (T[ci] + T[cj]), T[cj])

        def rows(idx):
            o, f = self._patch_faces(ci[idx], cj[idx], cmid[idx])
            o = idx[o]
            tf = t[f]
            i, j = ci[o], cj[o]
            removed = np.any(tf == i[:, None], axis=1) & np.any(tf == j[:, None], axis=1)
            keep = ~removed
            o, f, tk = o[keep], f[keep], tf[keep]
            moved = (tk == ci[o][:, None]) | (cmid[o][:, None] & (tk == cj[o][:, None]))
            return o, f, tk, moved

        # -- new edges from the target to the rim (the neighbours of i, and
        # of j for merges): size limit with hysteresis, and the link condition
        # (a rim vertex adjacent to both ends must be opposite the edge,
        # otherwise the collapse pinches the surface).
        T6 = self.T6
        Tt6 = np.where(cmid[:, None], 0.5 * (T6[ci] + T6[cj]), T6[cj])
        ro, rv = topo.ring(ci[idx])
        ro = idx[ro]
        if cmid[idx].any():
            mids = idx[cmid[idx]]
            ro2, rv2 = topo.ring(cj[mids])
            ro, rv = np.r_[ro, mids[ro2]], np.r_[rv, rv2]
        keep = (rv != ci[ro]) & (rv != cj[ro])
        ro, rv = ro[keep], rv[keep]
        s_new = np.sqrt(np.maximum(0.5 * quad6(X[rv] - Xt[ro], Tt6[ro] + T6[rv]), 0.0))
        fail = s_new > (1.0 - config.hysteresis) * (1 + _EPS)
        self._count("size", fail, ro, c)
        bad[ro[fail]] = True
        rest_rows = ~bad[ro]
        ro, rv = ro[rest_rows], rv[rest_rows]
        is_opp = (rv == opp[ro, 0]) | (rv == opp[ro, 1])
        link_bad = ~is_opp & topo.has_edge(rv, ci[ro]) & topo.has_edge(rv, cj[ro])
        self._count("link", link_bad, ro, c)
        bad[ro[link_bad]] = True
        o, f, tk, moved = rows(np.flatnonzero(~bad))
        # -- geometry of the new faces in rest and world space: no inversion,
        # no face below the area limit (unless it was smaller before).
        spaces = (("rest", X, Xt, self.nrm, self.area),)
        if not self.mirror:
            spaces += (("world", W, Wt, self.nrm_w, self.area_w),)
        for name, P, Pt, nrm, area in spaces:
            q = np.where(moved[:, :, None], Pt[o][:, None, :], P[tk])
            cr = _cross_tri(q[:, 0], q[:, 1], q[:, 2])
            ar = 0.5 * np.linalg.norm(cr, axis=1)
            fail = np.sum(_unit(cr) * nrm[f], axis=1) <= config.normal_dot_min
            # relative slack so that mirror-image candidates are judged alike
            fail |= ar < np.minimum(config.area_min, area[f]) * (1.0 - 1e-9)
            self._count(name + "_geometry", fail, o, c)
            bad[o[fail]] = True
        change = None
        if self.keep is not None:
            rows_ok = ~bad[o]
            fail, change = self._collapse_integral_changes(ci, cj, cmid, o[rows_ok], tk[rows_ok],
                                                           moved[rows_ok], Xt, bad)
            self._count("integral", fail)
            bad |= fail
        # -- wedges of the new faces (front and back, rest and world): valid at
        # the element's integration points, unless the patch was worse before.
        keep_rows = ~bad[o]
        o, f, tk, moved = o[keep_rows], f[keep_rows], tk[keep_rows], moved[keep_rows]
        if len(o):
            V12 = self.V[:, :12]            # (positions only: the other fields are not needed)
            Vt = np.where(cmid[:, None], 0.5 * (V12[ci] + V12[cj]), V12[cj])
            worst = np.full(c, np.inf)
            np.minimum.at(worst, o, self.wedge[f])
            qmin = np.full(len(o), np.inf)
            for front, back in self._spaces():
                fr = np.where(moved[:, :, None], Vt[o][:, None, front], self.V[:, front][tk])
                bk = np.where(moved[:, :, None], Vt[o][:, None, back], self.V[:, back][tk])
                qmin = np.minimum(qmin, wedge_cosine(fr, bk))
            fail = ~((qmin > 0) & (qmin >= np.minimum(config.wedge_min, worst[o]) * (1.0 - 1e-9)))
            self._count("wedge", fail, o, c)
            bad[o[fail]] = True
        # -- metric quality of the new faces, unless the patch was worse before.
        keep_rows = ~bad[o]
        o, f, tk, moved = o[keep_rows], f[keep_rows], tk[keep_rows], moved[keep_rows]
        q = np.where(moved[:, :, None], Xt[o][:, None, :], X[tk])
        Tq = (T[tk].sum(axis=1) + Tt[o] - T[tk[moved]]) / 3.0
        np.minimum.at(quality, o, metric_quality(q[:, 0], q[:, 1], q[:, 2], Tq))
        idx = np.flatnonzero(~bad)
        oa, fa = self._patch_faces(ci[idx], cj[idx], cmid[idx])
        oa = idx[oa]
        tfa = t[fa]
        old_q = metric_quality(X[tfa[:, 0]], X[tfa[:, 1]], X[tfa[:, 2]], T[tfa].mean(axis=1))
        worst_old = np.full(c, np.inf)
        np.minimum.at(worst_old, oa, old_q)
        fail = ~bad & (quality < config.aspect_min) & (quality < worst_old - 1e-9)
        self._count("quality", fail)
        bad |= fail
        valid_rows = ~bad[oa]
        return ~bad, quality, oa[valid_rows], fa[valid_rows], change

    def _collapse_integral_changes(self, ci, cj, cmid, o, tk, moved, Xt, bad):
        """``(fail (c,) bool, change (c, C))``: the change of the P1 integral
        over each candidate's patch (rest front surface) of the fields of
        :attr:`keep` (:func:`_field_change`; 0 for candidates already
        ``bad``), and the candidates not yet ``bad`` whose change exceeds
        their allowed change per unit of patch area.  ``(o, tk, moved)``: the
        patch faces that remain (owner, vertices, which corners move to the
        target ``Xt``)."""
        cols, allowed = self.keep
        c = len(ci)
        U = self.V[:, cols]
        Ut = np.where(cmid[:, None], 0.5 * (U[ci] + U[cj]), U[cj])
        idx = np.flatnonzero(~bad)
        po, pf = self._patch_faces(ci[idx], cj[idx], cmid[idx])
        po = idx[po]
        before = np.zeros((c, len(cols)))
        np.add.at(before, po, self.area[pf][:, None] * U[self.tris[pf]].sum(axis=1) / 3.0)
        patch_area = np.bincount(po, weights=self.area[pf], minlength=c)
        q = np.where(moved[:, :, None], Xt[o][:, None, :], self.rest[tk])
        area_new = 0.5 * np.linalg.norm(_cross_tri(q[:, 0], q[:, 1], q[:, 2]), axis=1)
        Uq = np.where(moved[:, :, None], Ut[o][:, None, :], U[tk])
        after = np.zeros((c, len(cols)))
        np.add.at(after, o, area_new[:, None] * Uq.sum(axis=1) / 3.0)
        change = _field_change(before, after, patch_area, np.bincount(o, weights=area_new, minlength=c))
        change[bad] = 0.0
        return ~bad & np.any(np.abs(change) > allowed * patch_area[:, None], axis=1), change

    def _count(self, name, fail, owner=None, c=None):
        """Accumulate the number of candidates a test rejected (diagnostics)."""
        if owner is None:
            k = int(np.count_nonzero(fail))
        else:
            k = int(np.count_nonzero(np.bincount(owner[fail], minlength=c)))
        self.rejected[name] = self.rejected.get(name, 0) + k

    def _apply_collapses(self, i, j, mid, c_owner, c_faces, sel):
        """Apply chosen collapses; ``(c_owner, c_faces)`` their patches, ``sel`` the chosen mask.

        Returns the keyword arguments of :meth:`_geometry` describing the change.
        """
        t = self.tris
        n0 = self.n
        vmap = np.arange(n0)
        vmap[i[~mid]] = j[~mid]
        if mid.any():
            newv = self._append_vertices(i[mid], j[mid])
            vmap = np.r_[vmap, newv]
            vmap[i[mid]] = newv
            vmap[j[mid]] = newv
        # Patch faces of the chosen collapses.
        sel_idx = np.flatnonzero(sel)
        pos = np.full(len(sel), -1)
        pos[sel_idx] = np.arange(len(sel_idx))
        in_sel = sel[c_owner]
        patch = pos[c_owner[in_sel]]
        pfaces = c_faces[in_sel]
        old_area = self.area[pfaces]
        t_new = vmap[t]
        degenerate = (t_new[:, 0] == t_new[:, 1]) | (t_new[:, 1] == t_new[:, 2]) | \
            (t_new[:, 2] == t_new[:, 0])
        alive = ~degenerate[pfaces]
        Xn = self.V[:, _RF]
        q = Xn[t_new[pfaces[alive]]]
        new_area = 0.5 * np.linalg.norm(_cross_tri(q[:, 0], q[:, 1], q[:, 2]), axis=1)
        self.tris = t_new
        self._redistribute(pfaces, patch, old_area, pfaces[alive], patch[alive], new_area,
                           len(sel_idx))
        self.forig[pfaces] = -1
        self.dirty[t_new[pfaces[alive]].ravel()] = True
        # a boundary vertex next to a removed one has new neighbours: whether the
        # polyline is straight there is known again only at the next pass's
        # mark_corners (a stale flag let a later midpoint merge cut a kink's
        # chord, 6e-3 off the input boundary)
        self.straight[t_new[pfaces[alive]].ravel()] = False
        keepf = ~degenerate
        self.tris = self.tris[keepf]
        self.S = self.S[keepf]
        self.forig = self.forig[keepf]
        if self.D is not None:
            self.D = self.D[keepf]
        # drop exactly the collapsed vertices (unreferenced input vertices stay)
        used = np.ones(self.n, dtype=bool)
        used[i] = False
        used[j[mid]] = False
        newidx = np.cumsum(used) - 1
        self.tris = newidx[self.tris]
        self.V = self.V[used]
        self.flags = self.flags[used]
        self.corner = self.corner[used]
        self.straight = self.straight[used]
        self.vorig = self.vorig[used]
        self.dirty = self.dirty[used]
        self.Tflip = self.Tflip[used]
        moved = np.any(t_new != t, axis=1)
        return dict(faces=(np.cumsum(keepf) - 1)[moved & keepf], face_keep=keepf,
                    vertex_keep=used, vertices=newidx[t_new[moved].ravel()])


def flip_until_stable(work: WorkMesh, config: RemeshConfig):
    """Flip rounds until none fires or ``max_flip_rounds``; returns the count."""
    total = 0
    if not config.flip:
        return 0
    for _ in range(config.max_flip_rounds):
        k = work.flip_round(config)
        total += k
        if k == 0:
            break
    return total


def refine(work: WorkMesh, config: RemeshConfig):
    """Split rounds (each followed by flips) until no edge has size > 1."""
    flip_until_stable(work, config)
    if not config.split:
        return
    for _ in range(config.max_rounds):
        if work.split_round(config.wedge_min) == 0:
            break
        flip_until_stable(work, config)


def coarsen(work: WorkMesh, config: RemeshConfig):
    """Collapse rounds (each followed by flips) until nothing collapses."""
    if config.collapse == "none":
        return
    for _ in range(config.max_rounds):
        if work.collapse_round(config) == 0:
            break
        flip_until_stable(work, config)
