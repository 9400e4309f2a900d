"""Incisions: cutting the sheet open along a path of edges (thesis 4.7).

A cut separates the two triangles of every cut edge.  In an indexed triangle
mesh that means splitting vertices: around each vertex, the triangles that
stay connected through *uncut* edges form one fan, and every fan gets its own
copy of the vertex.  This one rule covers every kind of cut:

- a cut from boundary to boundary (or all around a closed surface) splits
  every vertex on it and separates the mesh into pieces;
- a slit that ends inside the sheet leaves its tip vertices whole (the fan
  around a tip is still connected), so it opens like a buttonhole;
- a single cut edge between two interior vertices changes nothing, because a
  zero-width slit cannot open.

Faces keep their order and their integration-point data (a cut does not move
any material); per-vertex fields follow ``parent``: ``new_field =
field[parent]``.

:func:`plane_cut_edges` picks the edges that lie in a plane of the template
layout, so a scheduled cut (:class:`skfgrow.scene.Incision`) follows material
lines however the sheet has deformed.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .mesh import edge_triangles, edges

__all__ = ["incise", "plane_cut_edges"]


def _edge_keys(e, n):
    e = np.sort(np.asarray(e, dtype=np.int64), axis=1)
    return e[:, 0] * np.int64(n) + e[:, 1]


def incise(triangles, n_vertices, cut_edges):
    """Cut a triangle mesh along ``cut_edges``.

    Parameters
    ----------
    triangles : (m, 3) int
    n_vertices : int, number of vertices the triangles index.
    cut_edges : (k, 2) int, vertex pairs; each must be an interior edge of
        the mesh (two triangles).

    Returns
    -------
    new_triangles : (m, 3) int, same faces in the same order.
    parent : (n_new,) int, the original vertex of every new vertex; the first
        ``n_vertices`` entries are ``arange(n_vertices)`` (a vertex keeps its
        index for the fan holding its lowest corner), the copies follow,
        ordered by original vertex.

    Raises ValueError naming the first cut edge that is not an edge of the
    mesh, or is a boundary edge (nothing to separate).
    """
    t = np.asarray(triangles, dtype=np.int64)
    n = int(n_vertices)
    if t.ndim != 2 or t.shape[1] != 3 or len(t) == 0:
        raise ValueError(f"incise: triangles must be a non-empty (m, 3) array, got shape {t.shape}")
    if t.min() < 0 or t.max() >= n:
        raise ValueError(f"incise: triangles index vertices outside 0..{n - 1}")
    cut = np.asarray(cut_edges)
    if cut.size == 0:
        cut = np.zeros((0, 2), np.int64)
    if cut.ndim != 2 or cut.shape[1] != 2 or cut.dtype.kind not in "iu":
        raise ValueError(f"incise: cut_edges must be a (k, 2) array of vertex ids, got "
                         f"shape {cut.shape}, dtype {cut.dtype}")
    cut = cut.astype(np.int64)
    outside = (cut < 0) | (cut >= n)
    if outside.any():
        # (the edge keys a * n + b would alias such a pair with a real edge)
        a, b = cut[np.flatnonzero(outside.any(axis=1))[0]]
        raise ValueError(f"incise: cut edge ({a}, {b}) names a vertex outside 0..{n - 1}")
    e, _ = edges(t)
    et = edge_triangles(t)
    keys = _edge_keys(e, n)
    cut_keys = _edge_keys(cut, n)
    where = np.searchsorted(keys, cut_keys)
    where = np.minimum(where, len(keys) - 1)
    missing = keys[where] != cut_keys
    if missing.any():
        a, b = cut[np.flatnonzero(missing)[0]]
        raise ValueError(f"incise: ({a}, {b}) is not an edge of the mesh")
    on_boundary = et[where, 1] < 0
    if on_boundary.any():
        a, b = cut[np.flatnonzero(on_boundary)[0]]
        raise ValueError(f"incise: ({a}, {b}) is a boundary edge; there is nothing to cut apart")
    is_cut = np.zeros(len(e), bool)
    is_cut[where] = True
    # Corners (face f, local slot j) are the graph's nodes, 3 f + j; the two
    # faces of an uncut interior edge join their corners at both end vertices.
    keep = (et[:, 1] >= 0) & ~is_cut
    f, g = et[keep, 0], et[keep, 1]
    rows, cols = [], []
    for end in (0, 1):
        v = e[keep, end]
        rows.append(3 * f + np.argmax(t[f] == v[:, None], axis=1))
        cols.append(3 * g + np.argmax(t[g] == v[:, None], axis=1))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * len(t), 3 * len(t)))
    n_fans, fan = connected_components(graph, directed=False)
    corner_vertex = t.ravel()
    # one vertex per fan: the fan holding a vertex's lowest corner keeps its
    # index, the others become copies numbered n, n + 1, ... by vertex
    first_corner = np.full(n_fans, len(corner_vertex))
    np.minimum.at(first_corner, fan, np.arange(len(corner_vertex)))
    fan_vertex = corner_vertex[first_corner]
    order = np.lexsort((first_corner, fan_vertex))
    keeps = np.r_[True, fan_vertex[order][1:] != fan_vertex[order][:-1]]
    new_index = np.empty(n_fans, np.int64)
    new_index[order[keeps]] = fan_vertex[order[keeps]]
    copies = order[~keeps]
    new_index[copies] = n + np.arange(len(copies))
    parent = np.r_[np.arange(n), fan_vertex[copies]]
    return new_index[fan].reshape(-1, 3), parent


def plane_cut_edges(points, triangles, point, normal, *, box=None, tol=0.05):
    """Interior edges lying in a plane, whose two triangles lie on opposite sides.

    points : (n, 3) float, the layout the plane refers to (e.g. the template).
    point, normal : (3,) a point of the plane and its normal (any length).
    box : optional ``(lower (3,), upper (3,))``: only edges whose end points
        both lie in the box (bounds included) [m].
    tol : distance to the plane counted as "in it", relative to the median
        edge length (the template front surface of a curved shell sits off a
        generating plane by a fraction of an edge where the vertex normals
        tilt, e.g. on the rim of a cylinder).

    Returns (k, 2) int edges.  Raises ValueError if none qualifies (the
    mesh needs edges along the cut: a cut never splits a triangle).
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    nrm = np.asarray(normal, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
        raise ValueError(f"plane_cut_edges: points must be a finite (n, 3) array, got shape {p.shape}")
    if nrm.shape != (3,) or not np.isfinite(nrm).all() or np.linalg.norm(nrm) == 0:
        raise ValueError(f"plane_cut_edges: normal must be a non-zero finite 3-vector, got {normal!r}")
    nrm = nrm / np.linalg.norm(nrm)
    e, _ = edges(t)
    scale = float(np.median(np.linalg.norm(p[e[:, 1]] - p[e[:, 0]], axis=1)))
    dist = (p - np.asarray(point, dtype=float)) @ nrm
    on_plane = np.abs(dist) <= tol * scale
    if box is not None:
        lo, hi = (np.asarray(b, dtype=float) for b in box)
        slack = tol * scale
        on_plane &= np.all((p >= lo - slack) & (p <= hi + slack), axis=1)
    et = edge_triangles(t)
    interior = et[:, 1] >= 0
    candidate = interior & on_plane[e[:, 0]] & on_plane[e[:, 1]]
    side = p[t].mean(axis=1) @ nrm - np.asarray(point, dtype=float) @ nrm
    f, g = et[:, 0], np.maximum(et[:, 1], 0)
    crossing = candidate & (side[f] * side[g] < 0)
    if not crossing.any():
        raise ValueError("plane_cut_edges: no interior edge of the mesh lies in the plane "
                         f"through {np.round(np.asarray(point, float), 6).tolist()} with normal "
                         f"{np.round(nrm, 6).tolist()}"
                         + (" inside the box" if box is not None else "")
                         + "; a cut follows mesh edges, so the mesh needs a line of edges there")
    return e[crossing]
