"""Field transfer across a remesh (thesis 3.8.3).

Two options for per-integration-point face fields ``(m, 9, ...)``
(``q = 3 * level + inplane``):

- ``"idw"`` (the thesis): every integration point of a changed face gets the
  inverse-distance-weighted mean (weights ``1/d``) of the ``k = 6`` nearest
  old integration points of the same thickness level, component-wise. Points
  are the in-plane integration points mapped on the rest mid-surface
  ``(rest_front + rest_back) / 2``; all levels share these positions, so one
  k-d tree query serves the three levels.
- ``"conservative"``: the values are carried through the operations by
  :class:`~skfgrow.remesh.operations.WorkMesh` (children of a split take
  their parent's linear interpolant at their points, flip/collapse patches
  share their patch total), so
  ``sum_f A_f * mean_inplane(level)`` over the rest front areas is conserved
  to rounding for every level and component; :func:`pack_face_points` /
  :func:`unpack_face_points` convert between the dict and that array.

In both options a face the remesher did not touch keeps its values
bit-for-bit.

A vertex field that lives on a mesh of its own (the refined diffusion's,
``SceneConfig.diffusion_refinement``) goes to the new one by
:func:`p1_transfer`: its linear interpolant at the new vertices.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

__all__ = ["INPLANE_POINTS", "integration_points", "idw_transfer", "p1_transfer",
           "pack_face_points", "unpack_face_points"]

#: in-plane integration points ``(xi, eta)`` of the solid-shell (docs/conventions.md)
INPLANE_POINTS = np.array([[1.0 / 6.0, 1.0 / 6.0], [2.0 / 3.0, 1.0 / 6.0], [1.0 / 6.0, 2.0 / 3.0]])


def integration_points(rest_front, rest_back, triangles):
    """In-plane integration points on the rest mid-surface, ``(m, 3, 3)`` (face, point, xyz)."""
    mid = 0.5 * (np.asarray(rest_front) + np.asarray(rest_back))
    t = np.asarray(triangles)
    xi, eta = INPLANE_POINTS[:, 0], INPLANE_POINTS[:, 1]
    N = np.stack([1.0 - xi - eta, xi, eta], axis=1)          # (3 points, 3 nodes)
    return np.einsum("pa,fac->fpc", N, mid[t])


def idw_transfer(old_points, old_values, new_points, changed, k=6, *, tree=None):
    """Inverse-distance resampling of per-integration-point fields.

    Parameters
    ----------
    old_points : (m_old, 3, 3)  old in-plane integration points (face, point, xyz)
    old_values : dict[str, (m_old, 9, ...)]
    new_points : (m_new, 3, 3)
    changed : (m_new,) int
        ``face_origin``: the old face index a new face is identical to, or -1.
        Identical faces copy their values; the others are resampled.
    k : int
        Number of nearest old points (6 in the thesis); old points tied
        (to 1e-9 relative) with the k-th nearest are included as well.
        A new point coinciding with an old one (to 1e-12 of the mesh extent)
        copies its value.
    tree : optional ``cKDTree`` of ``old_points.reshape(-1, 3)`` (built here
        if None; the remesher builds one per call and shares it by its passes).

    Returns
    -------
    dict[str, (m_new, 9, ...)]
    """
    m_new = len(new_points)
    origin = np.asarray(changed)
    same = origin >= 0
    out = {}
    todo = np.flatnonzero(~same)
    if len(todo):
        if tree is None:
            tree = points_tree(old_points)
        kk = min(k, tree.n)
        # extent of the old points (a component-major copy reduces ten times faster)
        pts_t = np.ascontiguousarray(old_points.reshape(-1, 3).T)
        scale = (pts_t.max(axis=1) - pts_t.min(axis=1)).max()
        query = new_points[todo].reshape(-1, 3)
        # Points tied with the k-th nearest are all included: on structured
        # meshes equidistant points are common, and picking some of them by
        # index would break symmetry. One spare neighbour detects a tie; the
        # (few) tied rows are queried again with more neighbours.
        kq = min(kk + 1, tree.n)
        dist, idx = tree.query(query, k=kq, workers=-1)
        dist, idx = dist.reshape(-1, kq), idx.reshape(-1, kq)
        if kq > kk:
            tie = dist[:, kk] <= dist[:, kk - 1] * (1.0 + 1e-9) + 1e-15 * scale
            dist, idx = dist[:, :kk], idx[:, :kk]
        else:
            tie = np.zeros(len(query), dtype=bool)
        W = _idw_weights(dist[~tie], idx[~tie], kk, scale, len(query), tree.n, ~tie)
        if tie.any():
            kt = min(4 * kk, tree.n)
            d2, i2 = tree.query(query[tie], k=kt, workers=-1)
            W = W + _idw_weights(d2.reshape(-1, kt), i2.reshape(-1, kt), kk, scale,
                                 len(query), tree.n, tie)
        # Only the old faces with a weight enter the products: the columns of
        # those faces, renumbered in order (so every row sums its terms in
        # the same order as with all columns).
        W = W.tocsr()
        used_f = np.unique(W.indices // 3)
        cols = (3 * used_f[:, None] + np.arange(3)).ravel()
        Wu = sp.csr_matrix((W.data, np.searchsorted(cols, W.indices), W.indptr),
                           shape=(W.shape[0], len(cols)))
    for name, arr in old_values.items():
        arr = np.asarray(arr)
        tail = arr.shape[2:]
        # (a row gather of the flattened array: several times faster than
        # boolean-mask assignment; the resampled rows are overwritten below)
        if arr.shape[0]:
            new = np.take(arr.reshape(arr.shape[0], -1), np.maximum(origin, 0), axis=0)
            new = new.reshape((m_new, 9) + tail)
        else:
            new = np.empty((m_new, 9) + tail, dtype=arr.dtype)
        if len(todo):
            flat = arr.reshape(arr.shape[0], 3, 3, -1)                  # (m, level, inplane, C)
            res = np.empty((len(todo) * 3, 3, flat.shape[3]))
            for level in range(3):
                res[:, level] = Wu @ flat[used_f, level].reshape(-1, flat.shape[3])
            # rows are (face, inplane); reorder to (face, level, inplane)
            res = res.reshape(len(todo), 3, 3, -1).transpose(0, 2, 1, 3)
            new[todo] = res.reshape((len(todo), 9) + tail)
        out[name] = new
    return out


def closest_barycentric(points, a, b, c):
    """Closest points of the triangles ``(a, b, c)`` to ``points``, all ``(..., 3)``.

    Returns ``(weights (..., 3), distance (...,))``: the barycentric
    coordinates of the closest point of each (closed) triangle, non-negative
    and summing to 1, and its distance [m].  A degenerate triangle counts by
    its edges.
    """
    e0, e1, v = b - a, c - a, points - a
    d00, d01, d11 = (e0 * e0).sum(-1), (e0 * e1).sum(-1), (e1 * e1).sum(-1)
    d20, d21 = (v * e0).sum(-1), (v * e1).sum(-1)
    den = d00 * d11 - d01 ** 2
    ok = den > 1e-14 * np.maximum(d00 * d11, 1e-300)
    den = np.where(ok, den, 1.0)
    l1 = (d11 * d20 - d01 * d21) / den
    l2 = (d00 * d21 - d01 * d20) / den
    weights = np.stack([1.0 - l1 - l2, l1, l2], axis=-1)
    inside = ok & (weights.min(axis=-1) >= 0.0)
    foot = a + l1[..., None] * e0 + l2[..., None] * e1
    dist = np.where(inside, np.linalg.norm(points - foot, axis=-1), np.inf)
    corners = (a, b, c)
    # outside the triangle the closest point lies on an edge: try all three
    for i, j in ((0, 1), (1, 2), (2, 0)):
        p, q = corners[i], corners[j]
        e = q - p
        s = np.clip(((points - p) * e).sum(-1) / np.maximum((e * e).sum(-1), 1e-300), 0.0, 1.0)
        d = np.linalg.norm(points - p - s[..., None] * e, axis=-1)
        better = ~inside & (d < dist)
        w = np.zeros(weights.shape)
        w[..., i], w[..., j] = 1.0 - s, s
        weights = np.where(better[..., None], w, weights)
        dist = np.where(better, d, dist)
    return weights, dist


def p1_transfer(old_points, old_triangles, old_values, new_points, k=12):
    """Linear (P1) interpolation of a vertex field onto other points of the same surface.

    Parameters
    ----------
    old_points : (n, 3) vertices of the old mesh [m]; old_triangles : (m, 3) int.
    old_values : (n, ...) floats, the P1 field.
    new_points : (n', 3) where to evaluate it [m].
    k : how many old triangles, by nearest centroid, are tried for each point.

    Returns ``(n', ...)``: at each new point the field's interpolant on the old
    triangle closest to it (among the ``k`` candidates), so a field linear in
    the coordinates is carried exactly on a flat mesh; a new point that
    coincides with an old vertex (to 1e-12 of the mesh's extent) copies its
    value bit for bit.
    """
    x = np.asarray(old_points, dtype=float)
    t = np.asarray(old_triangles, dtype=np.int64)
    u = np.asarray(old_values, dtype=float)
    y = np.asarray(new_points, dtype=float)
    flat = u.reshape(len(u), -1)
    out = np.empty((len(y), flat.shape[1]))
    scale = float(np.ptp(x, axis=0).max()) if len(x) else 0.0
    dist, nearest = cKDTree(x).query(y)
    same = dist <= 1e-12 * scale
    out[same] = flat[nearest[same]]
    todo = np.flatnonzero(~same)
    tree = cKDTree(x[t].mean(axis=1)) if len(todo) else None
    # most points lie inside one of the few triangles with the nearest
    # centroids; the others try all k
    for kk in sorted({min(4, k, len(t)), min(k, len(t))}):
        if not len(todo):
            break
        _, cand = tree.query(y[todo], k=kk)
        cand = cand.reshape(len(todo), kk)
        corners = x[t[cand]]                                    # (q, k, 3 corners, 3)
        w, d = closest_barycentric(y[todo, None, :], corners[..., 0, :], corners[..., 1, :],
                                   corners[..., 2, :])
        best = np.argmin(d, axis=1)
        rows = np.arange(len(todo))
        tri, wb = t[cand[rows, best]], w[rows, best]            # (q, 3), (q, 3)
        # found: the point projects inside the triangle (no weight clipped to 0)
        done = (wb > 0.0).all(axis=1) | (kk == min(k, len(t)))
        out[todo[done]] = np.einsum("qa,qac->qc", wb[done], flat[tri[done]])
        todo = todo[~done]
    return out.reshape((len(y),) + u.shape[1:])


def points_tree(points):
    """k-d tree of integration points ``(m, 3, 3)`` for :func:`idw_transfer`."""
    # (a sliding-midpoint tree without node shrinking builds in half the
    # time; the few queries of a remesh do not repay a balanced one)
    return cKDTree(np.asarray(points).reshape(-1, 3), balanced_tree=False, compact_nodes=False)


def _idw_weights(dist, idx, k, scale, n_rows, n_cols, rows):
    """Sparse ``(n_rows, n_cols)`` IDW weights (1/d, normalised) for the selected rows.

    ``dist, idx`` are the neighbour distances/indices of ``rows`` (a mask),
    nearest first; neighbours farther than the k-th (beyond a 1e-9 tie
    tolerance) get no weight; a coincident point (1e-12 of the extent) takes
    all of it.
    """
    r = np.flatnonzero(rows)
    w = 1.0 / np.where(dist > 0, dist, 1.0)
    w[dist > dist[:, k - 1:k] * (1.0 + 1e-9) + 1e-15 * scale] = 0.0
    exact = dist[:, 0] <= 1e-12 * scale
    w[exact] = 0.0
    w[exact, 0] = 1.0
    w /= w.sum(axis=1, keepdims=True)
    nz = w > 0
    row = np.broadcast_to(r[:, None], w.shape)[nz]
    return sp.csr_matrix((w[nz], (row, idx[nz])), shape=(n_rows, n_cols))


def pack_face_points(face_points, m):
    """Concatenate face fields into ``(m, 9, C)``; returns the array and the layout."""
    layout, cols = [], []
    offset = 0
    for name, arr in face_points.items():
        arr = np.asarray(arr, dtype=float)
        flat = arr.reshape(m, 9, -1)
        layout.append((name, arr.shape[2:], offset, offset + flat.shape[2]))
        offset += flat.shape[2]
        cols.append(flat)
    D = np.concatenate(cols, axis=2) if cols else np.zeros((m, 9, 0))
    return D, layout


def unpack_face_points(D, layout):
    """Inverse of :func:`pack_face_points`."""
    m = D.shape[0]
    return {name: np.ascontiguousarray(D[:, :, a:b]).reshape((m, 9) + tuple(shape))
            for name, shape, a, b in layout}
