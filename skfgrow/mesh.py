"""Triangle surface meshes in 3D: generators, topology, geometry, validation.

A surface mesh is a pair ``(points, triangles)``:

- ``points``: float array ``(n, 3)``, vertex coordinates (length units);
- ``triangles``: int array ``(m, 3)``, vertex indices, consistently oriented:
  the right-hand normal of ``(p0, p1, p2)`` points to the front of the sheet
  (see ``docs/conventions.md``).

Local edge convention used throughout this module: **edge ``j`` of a
triangle joins its local vertices ``j`` and ``(j + 1) % 3``** (so edge 0 is
``(v0, v1)``, edge 1 is ``(v1, v2)``, edge 2 is ``(v2, v0)``) and is
*opposite* local vertex ``(j + 2) % 3``.

Unreferenced vertices (rows of ``points`` used by no triangle) are allowed
everywhere; they have zero area, zero vertex normal and are never boundary
vertices.

All generators return ``(points, triangles)`` oriented counter-clockwise,
i.e. with normal ``+z`` for flat meshes and outward normals for closed or
curved ones.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "rectangle",
    "perturb",
    "disk",
    "icosphere",
    "open_cylinder",
    "arc_strip",
    "triangle_patch",
    "spherical_cap",
    "refine_uniform",
    "uniform_prolongation",
    "carry_flag",
    "edges",
    "edge_triangles",
    "boundary_edges",
    "boundary_vertices",
    "boundary_loops",
    "euler_characteristic",
    "triangle_areas",
    "triangle_normals",
    "vertex_normals",
    "triangle_quality",
    "edge_lengths",
    "validate_surface",
    "points_near_segments",
    "orient_consistently",
    "surface_report",
]

_PATTERNS = ("right", "left", "alternate", "crossed")


# --------------------------------------------------------------------------
# generators
# --------------------------------------------------------------------------

def _positive_int(value, name, minimum=1):
    if int(value) != value or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _positive_float(value, name):
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return value


def _grid_triangles(nx, ny, pattern):
    """Connectivity of an ``nx x ny`` grid of squares, CCW in the (i, j) plane.

    Grid vertex ``(i, j)`` has index ``j * (nx + 1) + i``. For ``"crossed"``
    the square centres are appended after the grid vertices, square
    ``(i, j)`` getting index ``(nx + 1) * (ny + 1) + j * nx + i``.
    """
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    i, j = i.ravel(), j.ravel()
    a = j * (nx + 1) + i          # (i, j)
    b = a + 1                     # (i + 1, j)
    c = a + nx + 2                # (i + 1, j + 1)
    d = a + nx + 1                # (i, j + 1)
    if pattern == "right":        # diagonal (i, j)-(i+1, j+1)
        t = np.stack([np.c_[a, b, c], np.c_[a, c, d]], axis=1)
    elif pattern == "left":       # diagonal (i+1, j)-(i, j+1)
        t = np.stack([np.c_[a, b, d], np.c_[b, c, d]], axis=1)
    elif pattern == "alternate":  # checkerboard of the two diagonals
        right = np.stack([np.c_[a, b, c], np.c_[a, c, d]], axis=1)
        left = np.stack([np.c_[a, b, d], np.c_[b, c, d]], axis=1)
        t = np.where(((i + j) % 2 == 0)[:, None, None], right, left)
    elif pattern == "crossed":
        e = (nx + 1) * (ny + 1) + j * nx + i
        t = np.stack([np.c_[a, b, e], np.c_[b, c, e],
                      np.c_[c, d, e], np.c_[d, a, e]], axis=1)
    else:
        raise ValueError(f"pattern must be one of {_PATTERNS}, got {pattern!r}")
    return t.reshape(-1, 3).astype(np.int64)


def _grid_params(nx, ny, pattern):
    """Parameters ``(s, t) in [0, 1]^2`` of the grid vertices (and centres)."""
    s, t = np.meshgrid(np.linspace(0.0, 1.0, nx + 1),
                       np.linspace(0.0, 1.0, ny + 1), indexing="xy")
    s, t = s.ravel(), t.ravel()
    if pattern == "crossed":
        sc, tc = np.meshgrid((np.arange(nx) + 0.5) / nx,
                             (np.arange(ny) + 0.5) / ny, indexing="xy")
        s, t = np.r_[s, sc.ravel()], np.r_[t, tc.ravel()]
    return s, t


def rectangle(nx, ny, lx=1.0, ly=1.0, pattern="right", center=True):
    """Flat rectangle ``lx x ly`` in the plane ``z = 0`` split into ``nx x ny`` squares.

    Parameters
    ----------
    nx, ny : int
        Number of squares along x and y.
    lx, ly : float
        Side lengths (length units).
    pattern : {"right", "left", "alternate", "crossed"}
        ``"right"``: every square cut along its diagonal from its lower-left
        to its upper-right corner; ``"left"``: along the other diagonal;
        ``"alternate"``: ``"right"`` where ``(i + j)`` is even and ``"left"``
        otherwise (checkerboard); ``"crossed"``: four triangles per square
        around an added centre vertex.
    center : bool
        If True the rectangle is ``[-lx/2, lx/2] x [-ly/2, ly/2]``, otherwise
        ``[0, lx] x [0, ly]``.

    Returns
    -------
    points : (n, 3) float
        ``n = (nx+1)(ny+1)`` (plus ``nx*ny`` centres for ``"crossed"``).
        Grid vertex ``(i, j)`` is row ``j*(nx+1) + i``.
    triangles : (m, 3) int
        ``m = 2*nx*ny`` (``4*nx*ny`` for ``"crossed"``), normal ``+z``.
    """
    nx = _positive_int(nx, "nx")
    ny = _positive_int(ny, "ny")
    lx = _positive_float(lx, "lx")
    ly = _positive_float(ly, "ly")
    if pattern not in _PATTERNS:
        raise ValueError(f"pattern must be one of {_PATTERNS}, got {pattern!r}")
    s, t = _grid_params(nx, ny, pattern)
    x, y = lx * s, ly * t
    if center:
        x, y = x - 0.5 * lx, y - 0.5 * ly
    points = np.c_[x, y, np.zeros_like(x)]
    return points, _grid_triangles(nx, ny, pattern)


def tangent_frames(normals):
    """Two unit tangents ``(t1, t2)`` per unit normal, each ``(n, 3)``.

    A zero normal (an unreferenced vertex) gets the xy plane.

    For a normal exactly ``+-z`` this gives ``t1 = x`` and ``t2 = +-y`` so
    flat meshes stay exactly flat.
    """
    normals = np.array(normals, dtype=float)
    normals[np.linalg.norm(normals, axis=1) == 0] = (0.0, 0.0, 1.0)
    helper = np.zeros_like(normals)
    use_x = np.abs(normals[:, 0]) < 0.9
    helper[use_x, 0] = 1.0
    helper[~use_x, 1] = 1.0
    t1 = helper - np.sum(helper * normals, axis=1)[:, None] * normals
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(normals, t1)
    return t1, t2


def perturb(points, triangles, amount, seed=0, keep_boundary=True):
    """Randomly move vertices within their tangent plane.

    Each moved vertex gets an offset drawn uniformly from the disk of radius
    ``amount`` (absolute length) in the plane orthogonal to its vertex
    normal (for a flat mesh in ``z = 0`` this is exactly the xy plane).
    The random numbers come from ``numpy.random.default_rng(seed)``.

    Parameters
    ----------
    points : (n, 3) float
    triangles : (m, 3) int
    amount : float
        Largest offset length (length units), ``>= 0``.
    seed : int
        Seed of the numpy Generator, so the result is reproducible.
    keep_boundary : bool
        If True boundary vertices are not moved.

    Returns
    -------
    new_points : (n, 3) float
        A new array; the input is not modified.

    Raises
    ------
    ValueError
        If the perturbation would invert or collapse a triangle (its normal
        flips with respect to the unperturbed one); the message names the
        first such triangle. Reduce ``amount``.
    """
    points = np.asarray(points, dtype=float)
    triangles = np.asarray(triangles)
    amount = float(amount)
    if not np.isfinite(amount) or amount < 0.0:
        raise ValueError(f"amount must be a finite number >= 0, got {amount!r}")
    n = points.shape[0]
    rng = np.random.default_rng(seed)
    radius = amount * np.sqrt(rng.random(n))   # sqrt: uniform in the disk
    phi = 2.0 * np.pi * rng.random(n)
    normals = vertex_normals(points, triangles)
    lonely = np.linalg.norm(normals, axis=1) == 0.0
    normals[lonely] = (0.0, 0.0, 1.0)           # unreferenced: any plane
    t1, t2 = tangent_frames(normals)
    offset = (radius * np.cos(phi))[:, None] * t1 + (radius * np.sin(phi))[:, None] * t2
    if keep_boundary:
        offset[boundary_vertices(triangles, n)] = 0.0
    new = points + offset

    old_cross = _cross(points, triangles)
    new_cross = _cross(new, triangles)
    # Not inverted: the new normal keeps a clearly positive component along
    # the old one (a collapsed triangle has zero cross product).
    old_len = np.linalg.norm(old_cross, axis=1)
    ok = np.sum(old_cross * new_cross, axis=1) > 1e-12 * old_len ** 2
    if not np.all(ok):
        bad = int(np.flatnonzero(~ok)[0])
        raise ValueError(
            f"perturb(amount={amount}) would invert triangle {bad} "
            f"({np.count_nonzero(~ok)} inverted in total); use a smaller amount")
    return new


def _ring_zipper(inner, outer, inner_angles, outer_angles):
    """Triangulate the annulus between two closed vertex rings (CCW about +z).

    ``inner``/``outer`` are vertex index arrays ordered by increasing angle,
    starting at angle 0 (``*_angles`` in ``[0, 2 pi)``). The strip is walked
    once around; at each step the ring whose next vertex has the smaller
    angle advances, giving one triangle per vertex of each ring.
    """
    a, b = len(inner), len(outer)
    next_in = np.r_[inner_angles[1:], 2.0 * np.pi]
    next_out = np.r_[outer_angles[1:], 2.0 * np.pi]
    events = np.r_[next_in, next_out]
    is_inner = np.r_[np.ones(a, bool), np.zeros(b, bool)]
    order = np.argsort(events, kind="stable")
    is_inner = is_inner[order]
    # Counters before each event: how many inner/outer advances happened.
    ci = np.cumsum(is_inner) - is_inner
    co = np.cumsum(~is_inner) - ~is_inner
    i0, o0 = inner[ci % a], outer[co % b]
    i1, o1 = inner[(ci + 1) % a], outer[(co + 1) % b]
    # Inner advance: (i, o, i+1); outer advance: (i, o, o+1); both CCW.
    third = np.where(is_inner, i1, o1)
    return np.c_[i0, o0, third]


def _disk_topology(n_rings):
    """Rings of a hexagon-like disk: ring ``k`` has ``6k`` vertices.

    Returns the polar parameters ``(rho in [0, 1], phi)`` of every vertex and
    the triangles (CCW about +z). Vertex 0 is the centre; ring ``k`` starts
    at index ``1 + 3k(k-1)``.
    """
    rho = [np.zeros(1)]
    phi = [np.zeros(1)]
    starts = [0]
    for k in range(1, n_rings + 1):
        starts.append(1 + 3 * k * (k - 1))
        rho.append(np.full(6 * k, k / n_rings))
        phi.append(2.0 * np.pi * np.arange(6 * k) / (6 * k))
    tris = []
    ring1 = np.arange(1, 7)
    tris.append(np.c_[np.zeros(6, np.int64), ring1, np.roll(ring1, -1)])
    for k in range(2, n_rings + 1):
        inner = np.arange(starts[k - 1], starts[k - 1] + 6 * (k - 1))
        outer = np.arange(starts[k], starts[k] + 6 * k)
        tris.append(_ring_zipper(inner, outer, phi[k - 1], phi[k]))
    return np.concatenate(rho), np.concatenate(phi), np.concatenate(tris).astype(np.int64)


def disk(radius, n_rings):
    """Flat disk of given radius in ``z = 0``, centred at the origin, normal ``+z``.

    Vertex 0 is the centre and ring ``k = 1..n_rings`` has ``6k`` equally
    spaced vertices at radius ``k * radius / n_rings``. The outer boundary is
    the regular ``6 n_rings``-gon inscribed in the circle, so the total area
    is ``0.5 * N * radius**2 * sin(2 pi / N)`` with ``N = 6 n_rings``.

    Returns ``points (1 + 3 n (n+1), 3)``, ``triangles (6 n**2, 3)``.
    """
    radius = _positive_float(radius, "radius")
    n_rings = _positive_int(n_rings, "n_rings")
    rho, phi, tris = _disk_topology(n_rings)
    r = radius * rho
    points = np.c_[r * np.cos(phi), r * np.sin(phi), np.zeros_like(r)]
    return points, tris


def spherical_cap(radius, opening_angle, n_rings):
    """Spherical cap around the pole ``+z`` of a sphere centred at the origin.

    ``opening_angle`` (radians, ``0 < opening_angle < pi``) is the polar
    half-angle of the cap measured from the pole, so ``pi/2`` gives a
    hemisphere. The topology is that of :func:`disk`; ring ``k`` lies at polar
    angle ``k * opening_angle / n_rings``. Normals point outward (away from
    the sphere centre). Vertices lie exactly on the sphere.
    """
    radius = _positive_float(radius, "radius")
    opening_angle = float(opening_angle)
    if not (0.0 < opening_angle < np.pi):
        raise ValueError(f"opening_angle must lie in (0, pi), got {opening_angle!r}")
    n_rings = _positive_int(n_rings, "n_rings")
    rho, phi, tris = _disk_topology(n_rings)
    theta = opening_angle * rho
    points = radius * np.c_[np.sin(theta) * np.cos(phi),
                            np.sin(theta) * np.sin(phi),
                            np.cos(theta)]
    return points, tris


def icosphere(radius, subdivisions):
    """Sphere of given radius centred at the origin, from a subdivided icosahedron.

    Each subdivision splits every triangle into four at the edge midpoints,
    which are then projected onto the sphere; all vertices lie exactly on the
    sphere. ``subdivisions = s`` gives ``10 * 4**s + 2`` vertices and
    ``20 * 4**s`` triangles (s = 4: 2562 vertices, 5120 triangles). Normals
    point outward.
    """
    radius = _positive_float(radius, "radius")
    subdivisions = _positive_int(subdivisions, "subdivisions", minimum=0)
    g = 0.5 * (1.0 + np.sqrt(5.0))
    pts = np.array([
        [-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0],
        [0, -1, g], [0, 1, g], [0, -1, -g], [0, 1, -g],
        [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1]], dtype=float)
    tris = np.array([
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    for _ in range(subdivisions):
        n0 = len(pts)
        pts, tris, _ = refine_uniform(pts, tris)
        pts[n0:] /= np.linalg.norm(pts[n0:], axis=1)[:, None]
    return radius * pts, tris


def open_cylinder(radius, height, n_around, n_along):
    """Lateral surface of a cylinder about the z axis, ``0 <= z <= height``.

    ``n_around`` vertices per ring (a regular polygon inscribed in the
    circle) and ``n_along`` segments along z (``n_along + 1`` rings). Ring
    ``j`` vertex ``i`` has index ``j * n_around + i`` and angle
    ``2 pi i / n_around``. Normals point outward (away from the axis). The
    area is ``n_around * 2 radius sin(pi / n_around) * height``.
    """
    radius = _positive_float(radius, "radius")
    height = _positive_float(height, "height")
    n_around = _positive_int(n_around, "n_around", minimum=3)
    n_along = _positive_int(n_along, "n_along")
    phi = 2.0 * np.pi * np.arange(n_around) / n_around
    z = np.linspace(0.0, height, n_along + 1)
    P, Z = np.meshgrid(phi, z, indexing="xy")
    points = np.c_[radius * np.cos(P.ravel()), radius * np.sin(P.ravel()), Z.ravel()]
    i, j = np.meshgrid(np.arange(n_around), np.arange(n_along), indexing="xy")
    i, j = i.ravel(), j.ravel()
    ip = (i + 1) % n_around
    a = j * n_around + i
    b = j * n_around + ip
    c = (j + 1) * n_around + ip
    d = (j + 1) * n_around + i
    # e_phi x e_z = e_r: (around, along) ordering gives outward normals.
    tris = np.stack([np.c_[a, b, c], np.c_[a, c, d]], axis=1).reshape(-1, 3)
    return points, tris.astype(np.int64)


def arc_strip(radius, angle, width, n_arc, n_width):
    """Curved strip: a circular arc in the x-z plane extruded along y.

    The arc has centre at the origin, radius ``radius`` and opening angle
    ``angle`` (radians, ``0 < angle <= 2 pi`` not closed) symmetric about the
    +z axis: points ``(R sin a, y, R cos a)`` with
    ``a in [-angle/2, angle/2]`` and ``y in [-width/2, width/2]``. ``n_arc``
    segments along the arc and ``n_width`` across. Normals point outward,
    away from the arc centre. Vertex ``(i, j)`` (i along the arc, j along y)
    has index ``j * (n_arc + 1) + i`` as in :func:`rectangle` (pattern
    ``"right"``).
    """
    radius = _positive_float(radius, "radius")
    angle = _positive_float(angle, "angle")
    if angle >= 2.0 * np.pi:
        raise ValueError(f"angle must be < 2 pi (the strip is open), got {angle!r}")
    width = _positive_float(width, "width")
    n_arc = _positive_int(n_arc, "n_arc")
    n_width = _positive_int(n_width, "n_width")
    s, t = _grid_params(n_arc, n_width, "right")
    a = angle * (s - 0.5)
    y = width * (t - 0.5)
    # d/da x d/dy = (sin a, 0, cos a): outward for increasing (a, y).
    points = np.c_[radius * np.sin(a), y, radius * np.cos(a)]
    return points, _grid_triangles(n_arc, n_width, "right")


def triangle_patch(corners, n):
    """A flat triangle ``corners (3, 3)`` split into ``n**2`` similar triangles.

    Vertex ``(i, j)`` with ``i + j <= n`` sits at ``c0 + i/n (c1 - c0) + j/n
    (c2 - c0)``; the normal is that of ``(c0, c1, c2)``.  Returns ``points
    ((n + 1)(n + 2)/2, 3)``, ``triangles (n**2, 3)``.
    """
    c = np.asarray(corners, dtype=float)
    if c.shape != (3, 3) or not np.isfinite(c).all():
        raise ValueError(f"corners must be a finite (3, 3) array, got shape {c.shape}")
    if np.linalg.norm(np.cross(c[1] - c[0], c[2] - c[0])) == 0:
        raise ValueError("corners are collinear: the triangle is degenerate")
    n = _positive_int(n, "n")
    ij = [(i, j) for j in range(n + 1) for i in range(n + 1 - j)]
    index = {key: k for k, key in enumerate(ij)}
    ij = np.array(ij, dtype=float)
    points = c[0] + ij[:, :1] / n * (c[1] - c[0]) + ij[:, 1:] / n * (c[2] - c[0])
    tris = []
    for j in range(n):
        for i in range(n - j):
            tris.append((index[i, j], index[i + 1, j], index[i, j + 1]))
            if i + j + 1 < n:
                tris.append((index[i + 1, j], index[i + 1, j + 1], index[i, j + 1]))
    return points, np.array(tris, dtype=np.int64)


# --------------------------------------------------------------------------
# topology
# --------------------------------------------------------------------------

def _half_edges(triangles):
    """Directed half-edges ``(m, 3, 2)``: edge j is (v_j, v_(j+1)%3)."""
    t = np.asarray(triangles)
    return np.stack([t, np.roll(t, -1, axis=1)], axis=2)


def edges(triangles):
    """Unique undirected edges of a triangle mesh.

    Returns
    -------
    edges : (k, 2) int
        Sorted rows with ``edges[:, 0] < edges[:, 1]``, in lexicographic order.
    triangle_edges : (m, 3) int
        ``triangle_edges[t, j]`` is the row of ``edges`` holding local edge
        ``j`` of triangle ``t``, which joins local vertices ``j`` and
        ``(j + 1) % 3`` (it is opposite local vertex ``(j + 2) % 3``).
    """
    t = np.asarray(triangles, dtype=np.int64)
    he = _half_edges(t).reshape(-1, 2)
    lo, hi = np.minimum(he[:, 0], he[:, 1]), np.maximum(he[:, 0], he[:, 1])
    base = np.int64(hi.max() + 1) if hi.size else np.int64(1)
    key = lo * base + hi
    uniq, inverse = np.unique(key, return_inverse=True)
    e = np.c_[uniq // base, uniq % base]
    return e, inverse.reshape(-1, 3)


def refine_uniform(points, triangles):
    """Split every triangle into four at its edge midpoints (one uniform refinement).

    Returns
    -------
    points : (n + k, 3) float
        The old vertices first (same indices), then the midpoint of every edge
        of :func:`edges`, in its row order.
    triangles : (4 m, 3) int
        Children of triangle ``t = (v0, v1, v2)`` at rows ``t, m + t, 2 m + t,
        3 m + t``: the corner triangles ``(v0, m01, m20)``, ``(v1, m12, m01)``,
        ``(v2, m20, m12)`` and the middle one ``(m01, m12, m20)``, all oriented
        as their parent (``mij`` the midpoint of edge ``(vi, vj)``).
    edges : (k, 2) int
        The parent edges (:func:`edges`); midpoint ``i`` is vertex ``n + i``.
        A vertex flag carries over as the remesher's splits carry it:
        ``np.r_[flag, flag[edges[:, 0]] & flag[edges[:, 1]]]``.

    Midpoints lie on the chords, so a curved surface is refined as the
    piecewise flat surface it is; a P1 field is refined exactly by averaging
    its two end values at each midpoint.
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    e, te = edges(t)
    m01, m12, m20 = (len(p) + te).T           # midpoint of local edge j = (v_j, v_j+1)
    v0, v1, v2 = t.T
    children = np.concatenate([np.c_[v0, m01, m20], np.c_[v1, m12, m01], np.c_[v2, m20, m12],
                               np.c_[m01, m12, m20]])
    return np.vstack([p, 0.5 * (p[e[:, 0]] + p[e[:, 1]])]), children, e


def uniform_prolongation(triangles, n_points, levels):
    """Interpolation from a mesh to its ``levels``-fold uniform refinement.

    Parameters
    ----------
    triangles : (m, 3) int, the coarse mesh; n_points : its number of vertices.
    levels : int >= 0, how many times :func:`refine_uniform` splits it.

    Returns
    -------
    P : (n_f, n_points) scipy.sparse CSR
        Linear interpolation of a P1 field: ``P @ u`` is ``u`` on the refined
        vertices (the coarse vertices first, identity rows; a midpoint averages
        its parents).  ``P @ points`` places the refined vertices on the coarse
        surface's flat triangles, as :func:`refine_uniform` does.  Rows sum to 1.
    triangles : (4**levels m, 3) int, the refined triangles.

    ``P.T @ vertex_areas(P @ points, fine, "barycentric")`` equals the coarse
    barycentric areas (a coarse hat function is the P-combination of the fine
    ones), so ``P.T`` carries an amount (concentration x area) to the coarse
    vertices without loss.
    """
    import scipy.sparse as sp
    levels = _positive_int(levels, "levels", minimum=0)
    n = _positive_int(n_points, "n_points")
    t = np.asarray(triangles, dtype=np.int64)
    P = sp.identity(n, format="csr")
    for _ in range(levels):
        _, t, e = refine_uniform(np.zeros((n, 3)), t)      # its topology only
        k = len(e)
        rows = np.r_[np.arange(n), n + np.arange(k), n + np.arange(k)]
        cols = np.r_[np.arange(n), e[:, 0], e[:, 1]]
        vals = np.r_[np.ones(n), np.full(2 * k, 0.5)]
        P = sp.csr_matrix((vals, (rows, cols)), shape=(n + k, n)) @ P
        n += k
    return P.tocsr(), t


def carry_flag(P, flag):
    """A coarse vertex flag on the refined vertices of :func:`uniform_prolongation`'s ``P``.

    A refined vertex is flagged where every coarse vertex it interpolates is
    (a midpoint where both ends are), as the remesher's splits carry a flag
    (:func:`refine_uniform`).  Returns ``(n_f,)`` bool.
    """
    flag = np.asarray(flag, bool)
    support = P.copy()
    support.data[:] = 1.0
    return np.asarray(support @ (~flag).astype(float) == 0.0)


def edge_triangles(triangles):
    """Triangles on either side of every edge of :func:`edges`.

    Returns ``(k, 2)`` int: the smaller triangle index first, the other one
    second, ``-1`` in the second column for boundary edges.

    Raises ValueError for an edge shared by more than two triangles.
    """
    t = np.asarray(triangles, dtype=np.int64)
    e, te = edges(t)
    flat = te.ravel()
    tri_of = np.repeat(np.arange(len(t)), 3)
    order = np.argsort(flat, kind="stable")    # groups by edge, tri ascending
    counts = np.bincount(flat, minlength=len(e))
    if np.any(counts > 2):
        k = int(np.flatnonzero(counts > 2)[0])
        raise ValueError(
            f"non-manifold edge ({e[k, 0]}, {e[k, 1]}) shared by {counts[k]} triangles")
    start = np.r_[0, np.cumsum(counts)[:-1]]
    out = np.full((len(e), 2), -1, dtype=np.int64)
    out[:, 0] = tri_of[order[start]]
    two = counts == 2
    out[two, 1] = tri_of[order[start[two] + 1]]
    return out


def boundary_edges(triangles):
    """Boundary edges ``(b, 2)``, oriented as in their triangle.

    With the counter-clockwise convention the surface lies to the left of
    each directed boundary edge, so outer boundaries run counter-clockwise
    and holes clockwise (seen from the front). Unlike :func:`edges` the rows
    are therefore *not* sorted.
    """
    t = np.asarray(triangles, dtype=np.int64)
    e, te = edges(t)
    counts = np.bincount(te.ravel(), minlength=len(e))
    is_b = counts[te] == 1                    # (m, 3)
    return _half_edges(t)[is_b]


def boundary_vertices(triangles, n_points=None):
    """Boolean mask ``(n_points,)``: True for vertices on a boundary edge.

    ``n_points`` defaults to ``triangles.max() + 1``; pass ``len(points)``
    when the mesh has trailing unreferenced vertices.
    """
    t = np.asarray(triangles, dtype=np.int64)
    n = int(t.max()) + 1 if n_points is None else int(n_points)
    mask = np.zeros(n, dtype=bool)
    mask[boundary_edges(t).ravel()] = True
    return mask


def pinched_vertices(triangles) -> np.ndarray:
    """Vertices where the surface is pinched: their triangles form two or more
    fans that share no edge at the vertex (two sheets touching at a point, a
    "bowtie"), sorted.  The surface is not a manifold there: its boundary, its
    normal and a remesher's edge operations are ambiguous.

    Exact for any edge-manifold mesh: corners (triangle, vertex) are joined
    across every interior edge at their vertex, and a vertex is pinched when its
    corners form more than one group.  Raises ValueError for a non-manifold edge.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    t = np.asarray(triangles, dtype=np.int64)
    e, _ = edges(t)
    et = edge_triangles(t)
    inner = et[:, 1] >= 0
    e, f, g = e[inner], et[inner, 0], et[inner, 1]
    rows, cols = [], []
    for end in (0, 1):
        v = e[:, end]
        # corner index 3 * triangle + local position of v in it
        rows.append(3 * f + np.argmax(t[f] == v[:, None], axis=1))
        cols.append(3 * g + np.argmax(t[g] == v[:, None], axis=1))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * len(t), 3 * len(t)))
    _, label = connected_components(graph, directed=False)
    fans = np.unique(np.c_[t.ravel(), label], axis=0)[:, 0]   # one row per (vertex, fan)
    vertex, count = np.unique(fans, return_counts=True)
    return vertex[count > 1]


def boundary_loops(triangles):
    """Closed boundary loops as a list of ordered vertex index arrays.

    Each loop follows the orientation of :func:`boundary_edges` (surface on
    the left) and lists every vertex once (the closing edge back to the first
    vertex is implied). Loops are sorted by their smallest vertex index. A
    closed surface gives an empty list.

    Raises ValueError if a vertex starts two boundary edges (the boundary is
    pinched there and the loops are ambiguous).
    """
    be = boundary_edges(triangles)
    if len(be) == 0:
        return []
    starts, counts = np.unique(be[:, 0], return_counts=True)
    if np.any(counts > 1):
        v = int(starts[np.flatnonzero(counts > 1)[0]])
        raise ValueError(f"boundary is pinched at vertex {v} (two outgoing boundary edges)")
    nxt = dict(zip(be[:, 0].tolist(), be[:, 1].tolist()))
    loops = []
    remaining = set(nxt)
    while remaining:
        first = min(remaining)
        loop = [first]
        v = nxt[first]
        while v != first:
            loop.append(v)
            v = nxt[v]
        remaining.difference_update(loop)
        loops.append(np.array(loop, dtype=np.int64))
    return loops


def euler_characteristic(triangles):
    """``V - E + F`` counting only referenced vertices."""
    t = np.asarray(triangles, dtype=np.int64)
    e, _ = edges(t)
    return len(np.unique(t)) - len(e) + len(t)


# --------------------------------------------------------------------------
# geometry
# --------------------------------------------------------------------------

def _cross(points, triangles):
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    return np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])


def triangle_areas(points, triangles):
    """Areas ``(m,)`` (length**2)."""
    return 0.5 * np.linalg.norm(_cross(points, triangles), axis=1)


def corner_angles(points, triangles):
    """Interior angles ``(m, 3)`` (radians); column ``k`` is the angle at local vertex ``k``.

    ``atan2(|u x v|, u . v)`` stays accurate for angles near 0 and pi.
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    out = np.empty(t.shape)
    for k in range(3):
        u = p[t[:, (k + 1) % 3]] - p[t[:, k]]
        v = p[t[:, (k + 2) % 3]] - p[t[:, k]]
        out[:, k] = np.arctan2(np.linalg.norm(np.cross(u, v), axis=1), np.sum(u * v, axis=1))
    return out


#: the kinds of :func:`vertex_areas`
VERTEX_AREA_KINDS = ("barycentric", "mixed")


def vertex_areas(points, triangles, kind="barycentric"):
    """Area per vertex ``(n,)`` (length**2); sums to the surface area, 0 where unused.

    ``"barycentric"``: one third of the incident triangle areas (the row sums
    of the P1 mass matrix, the thesis's lumped mass). ``"mixed"``: the mixed
    Voronoi area of Meyer et al. (2002), Fig. 4 -- the Voronoi part of each
    non-obtuse triangle, and half / a quarter of an obtuse triangle's area
    for its obtuse / other corners. No validation here (see
    :func:`skfgrow.measures.vertex_areas`).
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    area = triangle_areas(p, t)
    if kind == "barycentric":
        return np.bincount(t.ravel(), weights=np.repeat(area / 3.0, 3), minlength=len(p))
    if kind != "mixed":
        raise ValueError(f"vertex_areas: kind must be one of {VERTEX_AREA_KINDS}, got {kind!r}")
    ang = corner_angles(p, t)
    cot = 1.0 / np.tan(ang)
    obtuse = ang.max(axis=1) > 0.5 * np.pi
    out = np.zeros(len(p))
    for k in range(3):
        j1, j2 = (k + 1) % 3, (k + 2) % 3
        l1 = np.sum((p[t[:, j1]] - p[t[:, k]]) ** 2, axis=1)   # edge k-j1, opposite j2
        l2 = np.sum((p[t[:, j2]] - p[t[:, k]]) ** 2, axis=1)   # edge k-j2, opposite j1
        voronoi = (l1 * cot[:, j2] + l2 * cot[:, j1]) / 8.0
        a = np.where(obtuse, np.where(ang[:, k] > 0.5 * np.pi, 0.5 * area, 0.25 * area),
                     voronoi)
        out += np.bincount(t[:, k], weights=a, minlength=len(p))
    return out


def triangle_normals(points, triangles):
    """Unit right-hand normals ``(m, 3)`` of ``(p0, p1, p2)``; zero for degenerate triangles."""
    c = _cross(points, triangles)
    length = np.linalg.norm(c, axis=1)
    return np.divide(c, length[:, None], out=np.zeros_like(c), where=length[:, None] > 0)


def vertex_normals(points, triangles):
    """Area-weighted unit vertex normals ``(n, 3)``; zero for unreferenced vertices.

    The weight of each incident triangle is its area (the cross product is
    twice the area times the unit normal, so it is summed directly).
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    c = _cross(p, t)
    acc = np.zeros_like(p)
    for j in range(3):
        np.add.at(acc, t[:, j], c)
    length = np.linalg.norm(acc, axis=1)
    return np.divide(acc, length[:, None], out=np.zeros_like(acc), where=length[:, None] > 0)


def edge_lengths(points, edges_or_triangles):
    """Edge lengths.

    With a ``(k, 2)`` array of edges returns ``(k,)``; with a ``(m, 3)``
    array of triangles returns ``(m, 3)`` where column ``j`` is the length of
    local edge ``j`` (vertices ``j`` and ``(j + 1) % 3``).
    """
    p = np.asarray(points, dtype=float)
    a = np.asarray(edges_or_triangles)
    if a.ndim != 2 or a.shape[1] not in (2, 3):
        raise ValueError(f"expected (k, 2) edges or (m, 3) triangles, got shape {a.shape}")
    if a.shape[1] == 2:
        return np.linalg.norm(p[a[:, 1]] - p[a[:, 0]], axis=1)
    return np.linalg.norm(p[np.roll(a, -1, axis=1)] - p[a], axis=2)


def triangle_quality(points, triangles):
    """Shape quality ``12 sqrt(3) A / P**2`` ``(m,)``: 1 for equilateral, 0 for degenerate."""
    area = triangle_areas(points, triangles)
    perimeter = edge_lengths(points, triangles).sum(axis=1)
    return 12.0 * np.sqrt(3.0) * area / perimeter ** 2


def points_near_segments(x, a, b, radius):
    """``(k,) bool``: points ``x (k, 3)`` within ``radius`` (<=) of some segment ``a-b (s, 3)``.

    Every point of a segment is within half its length of its midpoint, so
    only segments whose midpoint is within ``radius + max half length`` of a
    point can be that close; a k-d tree of the midpoints finds them, and the
    exact point-segment distance is evaluated for those pairs only.
    """
    import math
    from scipy.spatial import cKDTree

    ab = b - a
    ab2 = np.sum(ab * ab, axis=1)
    reach = radius + 0.5 * math.sqrt(float(ab2.max()))
    pairs = cKDTree(0.5 * (a + b)).query_ball_point(x, reach)
    counts = np.fromiter((len(q) for q in pairs), dtype=np.int64, count=len(x))
    if counts.sum() == 0:
        return np.zeros(len(x), bool)
    pt = np.repeat(np.arange(len(x)), counts)
    sg = np.fromiter((j for q in pairs for j in q), dtype=np.int64, count=int(counts.sum()))
    ax = x[pt] - a[sg]
    u = np.clip(np.sum(ax * ab[sg], axis=1) / np.maximum(ab2[sg], 1e-300), 0.0, 1.0)
    d2 = np.sum((ax - u[:, None] * ab[sg]) ** 2, axis=1)
    out = np.zeros(len(x), bool)
    out[pt[d2 <= radius * radius]] = True
    return out


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

def validate_surface(points, triangles, *, name="mesh"):
    """Check that ``(points, triangles)`` is a valid oriented surface mesh.

    Raises ValueError (message prefixed by ``name``) naming the first culprit:

    - ``points`` not a floating ``(n, 3)`` array, ``triangles`` not an
      integer ``(m, 3)`` array with ``m >= 1``;
    - a non-finite point coordinate (vertex index);
    - a triangle index out of ``[0, n)`` or repeated within a triangle
      (triangle index);
    - a degenerate triangle, area ``<= 1e-14 * (bounding box diagonal)**2``
      (triangle index);
    - two triangles with the same three vertices, in either order (both
      triangle indices);
    - a non-manifold edge, shared by more than two triangles (its vertices);
    - inconsistent orientation: an interior edge traversed in the same
      direction by both of its triangles (both triangle indices).

    Unreferenced vertices are allowed. Vectorised: O(m log m).
    """
    p = np.asarray(points)
    t = np.asarray(triangles)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name}: points must have shape (n, 3), got {p.shape}")
    if not np.issubdtype(p.dtype, np.floating):
        raise ValueError(f"{name}: points must be floating point, got dtype {p.dtype}")
    if t.ndim != 2 or t.shape[1] != 3:
        raise ValueError(f"{name}: triangles must have shape (m, 3), got {t.shape}")
    if not np.issubdtype(t.dtype, np.integer):
        raise ValueError(f"{name}: triangles must be integer, got dtype {t.dtype}")
    if t.shape[0] == 0:
        raise ValueError(f"{name}: no triangles")
    n = p.shape[0]

    finite = np.isfinite(p).all(axis=1)
    if not finite.all():
        v = int(np.flatnonzero(~finite)[0])
        raise ValueError(f"{name}: vertex {v} has non-finite coordinates {p[v]}")

    out = ((t < 0) | (t >= n)).any(axis=1)
    if out.any():
        k = int(np.flatnonzero(out)[0])
        raise ValueError(f"{name}: triangle {k} has vertex indices {t[k]} outside [0, {n})")

    rep = (t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 2] == t[:, 0])
    if rep.any():
        k = int(np.flatnonzero(rep)[0])
        raise ValueError(f"{name}: triangle {k} repeats a vertex: {t[k]}")

    t = t.astype(np.int64, copy=False)
    used = p[np.unique(t)]
    diag2 = float(np.sum((used.max(axis=0) - used.min(axis=0)) ** 2))
    area = triangle_areas(p, t)
    degenerate = area <= 1e-14 * diag2
    if degenerate.any():
        k = int(np.flatnonzero(degenerate)[0])
        raise ValueError(f"{name}: triangle {k} is degenerate (area {area[k]:.3e})")

    # the same three vertices twice (either orientation): a doubled face, which the
    # edge checks below would call a non-manifold edge, an orientation clash, or --
    # for the two orientations of a lone triangle -- a closed surface
    corners = np.sort(t, axis=1)
    _, first, seen = np.unique(corners, axis=0, return_index=True, return_inverse=True)
    seen = seen.reshape(-1)
    twice = np.flatnonzero(first[seen] != np.arange(len(t)))
    if twice.size:
        k = int(twice[0])
        raise ValueError(f"{name}: triangles {int(first[seen[k]])} and {k} have the same three "
                         f"vertices {sorted(t[k].tolist())} (a duplicate face)")

    he = _half_edges(t).reshape(-1, 2)
    lo, hi = np.minimum(he[:, 0], he[:, 1]), np.maximum(he[:, 0], he[:, 1])
    base = np.int64(n)
    ukey, uinv, ucount = np.unique(lo * base + hi, return_inverse=True, return_counts=True)
    if np.any(ucount > 2):
        k = int(np.flatnonzero(ucount > 2)[0])
        a, b = divmod(int(ukey[k]), n)
        raise ValueError(
            f"{name}: non-manifold edge between vertices {a} and {b} "
            f"shared by {ucount[k]} triangles")

    # Consistent orientation: no directed half-edge may occur twice.
    dkey = he[:, 0] * base + he[:, 1]
    order = np.argsort(dkey, kind="stable")
    dup = np.flatnonzero(dkey[order][1:] == dkey[order][:-1])
    if dup.size:
        h0, h1 = order[dup[0]], order[dup[0] + 1]
        t0, t1 = sorted((int(h0 // 3), int(h1 // 3)))
        a, b = he[h0]
        raise ValueError(
            f"{name}: inconsistent orientation: triangles {t0} and {t1} both "
            f"traverse edge ({a}, {b}) in the same direction")


def _shared_edge_directions(t):
    """For every interior edge: its two triangles (k, 2) and whether both
    traverse it in the same direction (k,) -- an orientation conflict.
    Raises :func:`edge_triangles`'s ValueError for a non-manifold edge."""
    e = edges(t)[0]
    pairs = edge_triangles(t)
    inner = pairs[:, 1] >= 0
    a, b = e[inner, 0], e[inner, 1]
    pairs = pairs[inner]

    def forward(tri):
        # does the triangle run a -> b (rather than b -> a)?
        nxt = np.roll(tri, -1, axis=1)
        return np.any((tri == a[:, None]) & (nxt == b[:, None]), axis=1)

    return pairs, forward(t[pairs[:, 0]]) == forward(t[pairs[:, 1]])


def orient_consistently(triangles):
    """Turn triangles round so that neighbours agree on the orientation.

    Each connected piece (triangles joined across edges) keeps the orientation
    of its lowest-numbered triangle; every other triangle is turned round
    (``(a, b, c) -> (a, c, b)``) where it would traverse a shared edge in the
    same direction as the neighbour it is reached from (breadth first).

    Returns ``(triangles (m, 3) int64, flipped (m,) bool)``.  Raises ValueError
    for a non-manifold edge, or for a piece that no choice orients (a Möbius
    strip), naming two triangles that still disagree.
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order, connected_components

    t = np.array(triangles, dtype=np.int64)
    m = len(t)
    pairs, same = _shared_edge_directions(t)
    flipped = np.zeros(m, bool)
    if len(pairs):
        graph = sp.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m)).tocsr()
        piece = connected_components(graph, directed=False)[1]
        # parity of every neighbour pair, looked up by the key lo * m + hi
        keys = np.minimum(pairs[:, 0], pairs[:, 1]) * m + np.maximum(pairs[:, 0], pairs[:, 1])
        by_key = np.argsort(keys)
        # the lowest-numbered triangle of every piece of more than one triangle
        _, roots, sizes = np.unique(piece, return_index=True, return_counts=True)
        for root in roots[sizes > 1].tolist():
            order, pred = breadth_first_order(graph, root, directed=False, return_predecessors=True)
            child = order[1:]
            parent = pred[child]
            k = np.minimum(child, parent) * m + np.maximum(child, parent)
            conflict = same[by_key[np.searchsorted(keys, k, sorter=by_key)]]
            for c, q, x in zip(child.tolist(), parent.tolist(), conflict.tolist()):
                flipped[c] = flipped[q] ^ x
        t[flipped] = t[flipped][:, [0, 2, 1]]
        pairs, same = _shared_edge_directions(t)
        if same.any():
            a, b = pairs[np.flatnonzero(same)[0]]
            raise ValueError(f"the surface cannot be oriented (a Möbius strip?): triangles {int(a)} and "
                             f"{int(b)} disagree whichever way the piece is turned")
    return t, flipped


#: triangle quality (:func:`triangle_quality`) below which :func:`surface_report`
#: counts a triangle as a sliver (an isosceles needle's apex is then about 5 deg)
SLIVER_QUALITY = 0.2


def surface_report(points, triangles) -> dict:
    """What a surface mesh is made of, before a run on it (``skfgrow mesh FILE``).

    Parameters: ``points`` (n, 3) [m] and ``triangles`` (m, 3) of a valid
    surface (:func:`validate_surface`).

    Returns a dict of plain values: ``vertices``, ``triangles``, ``pieces``
    (connected components), ``boundary_loops`` and ``boundary_edges``,
    ``euler_characteristic`` (1 for a disk, 0 for an annulus or an open
    cylinder, 2 for a sphere), ``extent`` (3,) of the bounding box [m],
    ``area`` [m^2], ``edge_min``, ``edge_median``, ``edge_max`` [m],
    ``quality_min`` and ``slivers`` (triangles below :data:`SLIVER_QUALITY`),
    ``unused_vertices`` (vertices no triangle uses, which a scene refuses).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    validate_surface(p, t)
    used = np.unique(t)
    e = edges(t)[0]
    n = len(p)
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    labels = connected_components(graph, directed=False)[1]
    length = np.linalg.norm(p[e[:, 0]] - p[e[:, 1]], axis=1)
    quality = triangle_quality(p, t)
    return {"vertices": int(n), "triangles": int(len(t)),
            "pieces": int(len(np.unique(labels[used]))),
            "boundary_loops": len(boundary_loops(t)), "boundary_edges": int(len(boundary_edges(t))),
            "euler_characteristic": int(euler_characteristic(t)),
            "extent": np.ptp(p[used], axis=0).tolist(), "area": float(triangle_areas(p, t).sum()),
            "edge_min": float(length.min()), "edge_median": float(np.median(length)),
            "edge_max": float(length.max()), "quality_min": float(quality.min()),
            "slivers": int(np.sum(quality < SLIVER_QUALITY)),
            "unused_vertices": int(n - len(used))}
