"""Half-edge adjacency and independent-set selection for the remesher.

``skfgrow.mesh`` gives edges and edge-triangle pairs; the remesher also needs,
per edge, the half-edge *slots* ``h = 3 f + c`` (face ``f``, local corner
``c``) on either side, so that the opposite vertices and the orientation are
at hand. Half-edge ``h`` runs from ``tris[f, c]`` to ``tris[f, (c+1) % 3]`` and
is opposite ``tris[f, (c+2) % 3]`` (the local edge convention of
``skfgrow.mesh``). Everything is rebuilt from the triangle array by one sort,
O(m log m), after each batch of operations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Topology", "build_topology", "select_independent"]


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
    vf_ptr, vf_face      CSR map vertex -> incident faces
    vv_ptr, vv_nbr       CSR map vertex -> neighbour vertices
    n : int              number of vertices
    """

    edges: np.ndarray
    keys: np.ndarray
    tri_edges: np.ndarray
    half: np.ndarray
    boundary_edge: np.ndarray
    boundary_vertex: np.ndarray
    degree: np.ndarray
    vf_ptr: np.ndarray
    vf_face: np.ndarray
    vv_ptr: np.ndarray
    vv_nbr: np.ndarray
    n: int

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


def build_topology(tris, n):
    """:class:`Topology` of ``tris (m, 3)`` over ``n`` vertices.

    Raises ValueError for an edge shared by more than two faces or traversed
    twice in the same direction (inconsistent orientation), naming it.
    """
    t = np.asarray(tris, dtype=np.int64)
    m = len(t)
    a = t.ravel()
    b = t[:, [1, 2, 0]].ravel()
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key = lo * n + hi
    order = np.argsort(key, kind="stable")
    ks = key[order]
    start = np.empty(3 * m, dtype=bool)
    start[0] = True
    np.not_equal(ks[1:], ks[:-1], out=start[1:])
    first_pos = np.flatnonzero(start)
    counts = np.diff(np.r_[first_pos, 3 * m])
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
    h0, h1 = half[two, 0], half[two, 1]
    same_dir = a[h0] == a[h1]
    if np.any(same_dir):
        h = h0[np.flatnonzero(same_dir)[0]]
        raise ValueError(f"inconsistent orientation across edge ({a[h]}, {b[h]})")
    edges = np.c_[lo[half[:, 0]], hi[half[:, 0]]]
    bedge = ~two
    bvert = np.zeros(n, dtype=bool)
    bvert[edges[bedge].ravel()] = True
    degree = np.bincount(edges.ravel(), minlength=n)
    vorder = np.argsort(a, kind="stable")
    vf_ptr = np.r_[0, np.cumsum(np.bincount(a, minlength=n))]
    src = np.r_[edges[:, 0], edges[:, 1]]
    dst = np.r_[edges[:, 1], edges[:, 0]]
    order = np.argsort(src, kind="stable")
    vv_ptr = np.r_[0, np.cumsum(degree)]
    return Topology(edges=edges, keys=ks[first_pos], tri_edges=tri_edges.reshape(m, 3),
                    half=half, boundary_edge=bedge, boundary_vertex=bvert, degree=degree,
                    vf_ptr=vf_ptr, vf_face=vorder // 3, vv_ptr=vv_ptr, vv_nbr=dst[order], n=n)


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
