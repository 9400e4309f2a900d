"""Half-edge adjacency and independent-set selection for the remesher.

``skfgrow.mesh`` gives edges and edge-triangle pairs; the remesher also needs,
per edge, the half-edge *slots* ``h = 3 f + c`` (face ``f``, local corner
``c``) on either side, so that the opposite vertices and the orientation are
at hand. Half-edge ``h`` runs from ``tris[f, c]`` to ``tris[f, (c+1) % 3]`` and
is opposite ``tris[f, (c+2) % 3]`` (the local edge convention of
``skfgrow.mesh``). :func:`build_topology` builds everything from the triangle
array by one sort, O(m log m); :func:`update_topology` gives the same result
after faces were rewritten or appended (splits, flips) from the previous
adjacency by merging, without a sort.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Topology", "build_topology", "update_topology", "select_independent"]


@dataclass
class Topology:
    """Adjacency of a manifold, consistently oriented triangle mesh.

    edges : (k, 2)       sorted vertex pairs (``edges[:, 0] < edges[:, 1]``), sorted by key
    keys : (k,)          ``edges[:, 0] * n + edges[:, 1]`` ascending (for lookups)
    tri_edges : (m, 3)   edge id of half-edge ``3 f + c``
    half : (k, 2)        the half-edge slots of each edge, ``-1`` in column 1 on the boundary
    boundary_edge : (k,) bool
    boundary_vertex : (n,) bool
    degree : (n,)        number of incident edges
    corner : (3 m,)      vertex ``tris[f, c]`` of half-edge slot ``3 f + c``
    n : int              number of vertices
    vf_ptr, vf_face      CSR map vertex -> incident faces (ascending)
    vv_ptr, vv_nbr       CSR map vertex -> neighbour vertices

    The two CSR maps are built on first use (flip and split rounds, which
    rebuild the adjacency most often, need neither).
    """

    edges: np.ndarray
    keys: np.ndarray
    tri_edges: np.ndarray
    half: np.ndarray
    boundary_edge: np.ndarray
    boundary_vertex: np.ndarray
    degree: np.ndarray
    corner: np.ndarray
    n: int

    def __post_init__(self):
        self._vf = self._vv = None

    def _vertex_faces(self):
        if self._vf is None:
            a = self.corner
            ptr = np.concatenate([[0], np.cumsum(np.bincount(a, minlength=self.n))])
            self._vf = (ptr, _stable_argsort(a, self.n) // 3)
        return self._vf

    def _vertex_vertices(self):
        if self._vv is None:
            e = self.edges
            order = _stable_argsort(e.T.ravel(), self.n)
            ptr = np.concatenate([[0], np.cumsum(self.degree)])
            self._vv = (ptr, e[:, ::-1].T.ravel()[order])
        return self._vv

    @property
    def vf_ptr(self):
        return self._vertex_faces()[0]

    @property
    def vf_face(self):
        return self._vertex_faces()[1]

    @property
    def vv_ptr(self):
        return self._vertex_vertices()[0]

    @property
    def vv_nbr(self):
        return self._vertex_vertices()[1]

    def has_edge(self, a, b):
        """Bool array: is ``(a[r], b[r])`` an edge?"""
        a = np.asarray(a, dtype=np.int64)
        b = np.asarray(b, dtype=np.int64)
        key = np.minimum(a, b) * self.n + np.maximum(a, b)
        pos = np.searchsorted(self.keys, key)
        pos = np.minimum(pos, len(self.keys) - 1)
        return self.keys[pos] == key

    def ring(self, vertices):
        """Neighbours of ``vertices (c,)``: ``(owner (r,), neighbour (r,))``, grouped by owner."""
        return _csr_rows(self.vv_ptr, self.vv_nbr, vertices)

    def star(self, vertices):
        """Incident faces of ``vertices (c,)``: ``(owner (r,), face (r,))``, grouped by owner."""
        return _csr_rows(self.vf_ptr, self.vf_face, vertices)


def _csr_rows(ptr, data, rows):
    v = np.asarray(rows, dtype=np.int64)
    start, stop = ptr[v], ptr[v + 1]
    count = stop - start
    owner = np.repeat(np.arange(len(v)), count)
    offs = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    return owner, data[np.repeat(start, count) + offs]


def _stable_argsort(key, bound):
    """``np.argsort(key, kind="stable")`` for int64 ``key`` in ``[0, bound)``.

    The position is folded into the key (``key * len + position``, unique),
    so that numpy's unstable SIMD sort of plain values gives the stable
    order several times faster than the stable argsort (the adjacency is
    rebuilt after every round of operations).
    """
    r = len(key)
    if r == 0 or bound * r >= 2 ** 62:
        return np.argsort(key, kind="stable")
    if bound * r < 2 ** 31:     # 32-bit keys sort about twice as fast
        r32 = np.int32(r)
        return (np.sort(key.astype(np.int32) * r32 + np.arange(r, dtype=np.int32)) % r32).astype(np.int64)
    return np.sort(key * r + np.arange(r, dtype=np.int64)) % r


def build_topology(tris, n):
    """:class:`Topology` of ``tris (m, 3)`` over ``n`` vertices.

    Raises ValueError for an edge shared by more than two faces or traversed
    twice in the same direction (inconsistent orientation), naming it.
    """
    t = np.asarray(tris, dtype=np.int64)
    m = len(t)
    a = t.ravel()
    b = np.concatenate([t[:, 1:], t[:, :1]], axis=1).ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * n + hi
    order = _stable_argsort(key, max(n * n, 1))
    ks = key[order]
    start = np.empty(3 * m, dtype=bool)
    start[0] = True
    np.not_equal(ks[1:], ks[:-1], out=start[1:])
    first_pos = np.flatnonzero(start)
    counts = np.diff(np.append(first_pos, 3 * m))
    if np.any(counts > 2):
        e = int(np.flatnonzero(counts > 2)[0])
        h = order[first_pos[e]]
        raise ValueError(f"non-manifold edge ({lo[h]}, {hi[h]}) shared by {counts[e]} faces")
    k = len(first_pos)
    eid = np.cumsum(start) - 1
    tri_edges = np.empty(3 * m, dtype=np.int64)
    tri_edges[order] = eid
    half = np.full((k, 2), -1, dtype=np.int64)
    half[:, 0] = order[first_pos]
    two = counts == 2
    half[two, 1] = order[first_pos[two] + 1]
    h01 = half[two]
    h0, h1 = h01[:, 0], h01[:, 1]
    same_dir = a[h0] == a[h1]
    if np.any(same_dir):
        h = h0[np.flatnonzero(same_dir)[0]]
        raise ValueError(f"inconsistent orientation across edge ({a[h]}, {b[h]})")
    edges = np.stack([lo[half[:, 0]], hi[half[:, 0]]], axis=1)
    bedge = ~two
    bvert = np.zeros(n, dtype=bool)
    bvert[edges[bedge].ravel()] = True
    degree = np.bincount(edges.ravel(), minlength=n)
    return Topology(edges=edges, keys=ks[first_pos], tri_edges=tri_edges.reshape(m, 3),
                    half=half, boundary_edge=bedge, boundary_vertex=bvert, degree=degree,
                    corner=a.copy(), n=n)    # (a copy: the caller edits tris in place)


def update_topology(old: Topology, tris, n, faces):
    """:class:`Topology` of ``tris (m, 3)`` over ``n`` vertices, from ``old``, that of
    the mesh before faces ``faces`` were rewritten or appended.

    The faces not in ``faces`` (all below ``old``'s face count) and the vertex
    numbering (``n`` may have grown) must be unchanged, as after splits and
    flips. Equal to :func:`build_topology` (which it calls when the result
    would be invalid, to raise its error), at the cost of the changed faces
    plus a few passes over the arrays instead of a sort.
    """
    t = np.asarray(tris, dtype=np.int64)
    m = len(t)
    F = np.unique(np.asarray(faces, dtype=np.int64))
    m0 = len(old.tri_edges)
    k0 = len(old.keys)
    if n * n >= 2 ** 62 or m < m0 or n < old.n or len(F) < m - m0 or (len(F) and (F[0] < 0 or F[-1] >= m)) \
            or np.any(np.arange(m0, m) != F[len(F) - (m - m0):]):
        return build_topology(t, n)
    changed = np.zeros(m, dtype=bool)
    changed[F] = True
    # slots of the changed faces with their new keys
    tf = t[F]
    a = tf.ravel()
    b = np.concatenate([tf[:, 1:], tf[:, :1]], axis=1).ravel()
    slots = (3 * F[:, None] + np.arange(3)).ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    skey = lo * n + hi
    # old edges (keys in the new numbering; same order): an old edge survives
    # if a slot of an unchanged face still uses it or a changed face does
    okeys = old.edges[:, 0] * n + old.edges[:, 1]
    oh = old.half

    def unchanged_slots(ids):
        h = oh[ids]
        return (h >= 0) & ~changed[np.maximum(h, 0) // 3]

    touched = np.unique(old.tri_edges[F[F < m0]].ravel())
    new_keys = np.unique(skey)
    dead = touched[~unchanged_slots(touched).any(axis=1)]
    dead = dead[~np.isin(okeys[dead], new_keys)]
    keep = np.ones(k0, dtype=bool)
    keep[dead] = False
    # merge: drop the dead keys, insert the new ones (both lists sorted)
    kept_keys = np.delete(okeys, dead)
    pos = np.minimum(np.searchsorted(kept_keys, new_keys), max(len(kept_keys) - 1, 0))
    exists = kept_keys[pos] == new_keys if len(kept_keys) else np.zeros(len(new_keys), dtype=bool)
    add = new_keys[~exists]
    ins = np.searchsorted(kept_keys, add)
    keys = np.insert(kept_keys, ins, add)
    k = len(keys)
    ids = np.arange(k0)
    kept_pos = ids - np.searchsorted(dead, ids)
    emap = np.where(keep, kept_pos + np.searchsorted(ins, kept_pos, side="right"), -1)
    tri_edges = np.empty(3 * m, dtype=np.int64)
    tri_edges[:3 * m0] = emap[old.tri_edges.ravel()]
    seid = np.searchsorted(keys, skey)
    tri_edges[slots] = seid
    # half-edge slots and vertex pairs of kept edges move with them (rows of
    # new edges are filled below)
    src = np.zeros(k, dtype=np.int64)
    src[emap[keep]] = np.flatnonzero(keep)
    half = np.take(oh, src, axis=0)
    edges = np.take(old.edges, src, axis=0)
    new_pos = ins + np.arange(len(ins))
    edges[new_pos, 0] = add // n
    edges[new_pos, 1] = add % n
    # old edges that changed faces used or use now (an existing edge that a
    # changed face now uses keeps its other slots)
    reused = np.flatnonzero(keep)[pos[exists]] if len(kept_keys) else pos[:0]
    aff_old = np.union1d(touched[keep[touched]], reused)
    pe = [seid, np.repeat(emap[aff_old], 2)]
    ps = [slots, np.where(unchanged_slots(aff_old), oh[aff_old], -1).ravel()]
    pe, ps = np.concatenate(pe), np.concatenate(ps)
    pe, ps = pe[ps >= 0], ps[ps >= 0]
    aff = np.unique(pe)
    order = np.lexsort((ps, pe))
    pe, ps = pe[order], ps[order]
    first = np.ones(len(pe), dtype=bool)
    first[1:] = pe[1:] != pe[:-1]
    cnt = np.diff(np.append(np.flatnonzero(first), len(pe)))
    if np.any(cnt > 2):
        return build_topology(t, n)
    half[aff] = -1
    half[aff, 0] = ps[first]
    two = cnt == 2
    half[aff[two], 1] = ps[np.flatnonzero(first)[two] + 1]
    corner = t.ravel().copy()
    h01 = half[aff[two]]
    if np.any(corner[h01[:, 0]] == corner[h01[:, 1]]):
        return build_topology(t, n)
    bedge = half[:, 1] < 0
    bvert = np.zeros(n, dtype=bool)
    bvert[edges[bedge].ravel()] = True
    degree = np.bincount(edges.ravel(), minlength=n)
    return Topology(edges=edges, keys=keys, tri_edges=tri_edges.reshape(m, 3), half=half,
                    boundary_edge=bedge, boundary_vertex=bvert, degree=degree, corner=corner, n=n)


def select_independent(priority, claim_item, claim_resource, n_resources, *,
                       fallback=False, secondary=None, rtol=1e-9):
    """Greedy-parallel independent set: items that are best at all their resources.

    Parameters
    ----------
    priority : (c,) float
        Lower is better.
    claim_item, claim_resource : (r,) int
        Item ``claim_item[q]`` needs resource ``claim_resource[q]``
        (duplicates allowed). Items sharing a resource conflict.
    secondary : sequence of (c,) float arrays in [-1, 1], optional
        Tie-break keys (lower wins): key ``k`` perturbs ``priority`` by
        ``10**-(4+k)`` relative (above ``rtol``), so the priority dominates, then earlier
        keys. The remesher passes keys that are invariant under the mirror
        symmetries of a symmetric mesh (edge direction, distance from the
        centre), so that parallel translates or diagonal-mirror images are
        ordered while true mirror images stay tied.
    fallback : bool
        If no item can be chosen otherwise, break ties by item index
        (guarantees progress, but not symmetry).
    rtol : float
        Priorities within ``rtol`` (relative) of the best at a resource are
        ties. Tied items are *deferred* (never chosen by index unless
        ``fallback``), and if nothing else wins they are set aside for this
        call so that the items they were blocking can go, which keeps
        mirror-symmetric configurations symmetric and still makes progress.

    Returns
    -------
    selected : (c,) bool
    """
    c = len(priority)
    if c == 0:
        return np.zeros(0, dtype=bool)
    priority = np.asarray(priority, dtype=float)
    p = priority.copy()
    for k, key in enumerate(secondary or ()):
        p = p + 10.0 ** -(4 + k) * np.abs(priority) * np.asarray(key, dtype=float)
    # Rounds of local winners (Luby-style) until the set is maximal: after
    # each round the winners' resources are taken and every item needing one
    # of them drops out; if a round has no winner, the tied items are set
    # aside (deferred) so that the items they were blocking can go.
    active = np.ones(c, dtype=bool)
    selected = np.zeros(c, dtype=bool)
    taken = np.zeros(n_resources, dtype=bool)
    for _ in range(64):
        rows = active[claim_item]
        if not rows.any():
            break
        win, tied = _deferring(p, claim_item[rows], claim_resource[rows], n_resources, rtol)
        win &= active
        if not win.any():
            if not (tied & active).any():
                break
            active &= ~tied
            continue
        selected |= win
        taken[claim_resource[win[claim_item]]] = True
        blocked = np.zeros(c, dtype=bool)
        blocked[claim_item[taken[claim_resource]]] = True
        active &= ~blocked & ~selected
    if fallback and not selected.any():
        rank = np.empty(c, dtype=np.int64)
        rank[np.lexsort((np.arange(c), p))] = np.arange(c)
        best_rank = np.full(n_resources, c, dtype=np.int64)
        np.minimum.at(best_rank, claim_resource, rank[claim_item])
        ok = rank[claim_item] == best_rank[claim_resource]
        selected[:] = True
        selected[claim_item[~ok]] = False
    return selected


def _deferring(priority, claim_item, claim_resource, n_resources, rtol):
    """``(selected, tied)``: items that are the unique (to ``rtol``) best at all
    their listed resources, and items tied for the best at some resource."""
    c = len(priority)
    p = priority[claim_item]
    best = np.full(n_resources, np.inf)
    np.minimum.at(best, claim_resource, p)
    near = p <= best[claim_resource] + rtol * np.abs(best[claim_resource]) + 1e-300
    lo = np.full(n_resources, c, dtype=np.int64)
    hi = np.full(n_resources, -1, dtype=np.int64)
    np.minimum.at(lo, claim_resource[near], claim_item[near])
    np.maximum.at(hi, claim_resource[near], claim_item[near])
    unique = lo[claim_resource] == hi[claim_resource]
    ok = near & unique
    selected = np.zeros(c, dtype=bool)
    selected[np.unique(claim_item)] = True
    selected[claim_item[~ok]] = False
    tied = np.zeros(c, dtype=bool)
    tied[claim_item[near & ~unique]] = True
    return selected, tied
