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
  :class:`~skfgrow.remesh.operations.WorkMesh` (children of a split inherit
  their parent's values, flip/collapse patches share their patch total), so
  ``sum_f A_f * mean_inplane(level)`` over the rest front areas is conserved
  to rounding for every level and component; :func:`pack_face_points` /
  :func:`unpack_face_points` convert between the dict and that array.

In both options a face the remesher did not touch keeps its values
bit-for-bit.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

__all__ = ["INPLANE_POINTS", "integration_points", "idw_transfer",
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
