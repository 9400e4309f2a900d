"""Shape measures of a grown sheet: height, curvatures, rolled angle, axes ratio.

Every function takes a triangle surface ``(points (n, 3), triangles (m, 3))``
-- the grown mid- or front surface -- oriented as in ``docs/conventions.md``
(right-hand normal of ``(p0, p1, p2)`` points to the front), and returns
floats or per-vertex / per-triangle arrays. Lengths are in the mesh's length
unit, curvatures in 1/length, angles in radians unless a name says ``deg``.

Sign convention for curvature (shared by :func:`mean_curvature`,
:func:`shape_operators`, :func:`directional_curvature` and the signed
:func:`rolled_angle`): a curvature is **positive where the surface bends away
from its normal**, i.e. a sphere with outward normals has ``H = kappa = +1/R``.
A dome grown on a sheet whose front faces ``+z`` and that bulges towards
``+z`` therefore has positive mean curvature.

Regions (the centre of the sheet, a band along its boundary, the centreline
of a curling sheet) are selected on the **rest / template layout**, never on
the deformed shape: the deformed shape is what is being measured, so a region
chosen on it would move with the result. Pass the template coordinates of the
same vertices (a remesher must carry them along as material coordinates).

Definitions and references:

- height ratio: see :func:`height_ratio`;
- angle defect (discrete Gaussian curvature, Gauss-Bonnet exact on any
  mesh): Meyer, Desbrun, Schroeder, Barr, "Discrete differential-geometry
  operators for triangulated 2-manifolds", VisMath 2002, section 5;
- mean curvature normal ``Delta x = -2 H n`` from the cotangent Laplacian with
  the mixed Voronoi area of the same paper (section 3.3);
- per-face shape operator from the vertex-normal gradient: Rusinkiewicz,
  "Estimating curvatures and their derivatives on triangle meshes",
  3DPVT 2004 (per face, from two edges), with the vertex normals of Max,
  J. Graphics Tools 4(2), 1999 (exact on a sphere).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from . import mesh as _mesh
from .mesh import corner_angles
from .diffusion import cotangent_laplacian

__all__ = [
    "height_ratio",
    "reference_plane",
    "sheet_size",
    "corner_angles",
    "angle_defect",
    "integrated_gaussian_curvature",
    "centre_region",
    "boundary_region",
    "vertex_areas",
    "mean_curvature",
    "vertex_normals_max",
    "shape_operators",
    "face_normal_curvature",
    "directional_curvature",
    "centreline",
    "rolled_angle",
    "principal_axes_ratio",
    "edge_profile",
    "count_extrema",
    "edge_ripples",
    "ripple_generations",
    "shape_summary",
    "SUMMARY_KINDS",
    "bend_angles",
    "face_bend_angles",
    "mesh_resolution",
    "wedge_director_tilts",
    "resolution_warnings",
    "UNRESOLVED_BEND_DEG",
]

SUMMARY_KINDS = ("sheet", "strip", "curl", "closed")


# --------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------

def _surface(points, triangles, validate, name):
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    if validate:
        _mesh.validate_surface(p, t, name=name)
    return p, t.astype(np.int64, copy=False)


def _rest(rest_points, n, name):
    r = np.asarray(rest_points, dtype=float)
    if r.ndim != 2 or r.shape[1] != 3:
        raise ValueError(f"{name}: rest_points must have shape (n, 3), got {r.shape}")
    if n is not None and r.shape[0] != n:
        raise ValueError(f"{name}: rest_points has {r.shape[0]} rows but the surface "
                         f"has {n} points")
    bad = ~np.isfinite(r).all(axis=1)
    if bad.any():
        raise ValueError(f"{name}: rest_points row {int(np.flatnonzero(bad)[0])} is not finite")
    return r


def _mask(mask, n, name, what="region_mask"):
    k = np.asarray(mask)
    if k.shape != (n,) or k.dtype != bool:
        raise ValueError(f"{name}: {what} must be a boolean array of shape ({n},), "
                         f"got dtype {k.dtype} shape {k.shape}")
    return k


def _fraction(value, name, what):
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name}: {what} must be a positive finite number, got {value!r}")
    return value


# --------------------------------------------------------------------------
# reference plane, sheet size and height
# --------------------------------------------------------------------------

def _weighted_plane(x, w):
    """Least-squares plane of points ``x (k, 3)`` with weights ``w (k,)``.

    Returns ``(centre (3,), axes (3, 3), variances (3,))``: rows of ``axes``
    are the principal directions by decreasing weighted variance, so
    ``axes[2]`` is the plane normal.
    """
    w = w / w.sum()
    c = w @ x
    d = x - c
    cov = (d * w[:, None]).T @ d
    var, vec = np.linalg.eigh(cov)           # ascending
    return c, vec[:, ::-1].T, var[::-1]


def _boundary_weights(p, t):
    """Boundary vertices and their weights: half the length of the two incident boundary edges.

    The weights make the least-squares fit a discrete line integral along the
    boundary, so it does not depend on how densely the boundary is meshed.
    """
    be = _mesh.boundary_edges(t)
    if len(be) == 0:
        return np.zeros(0, np.int64), np.zeros(0)
    length = np.linalg.norm(p[be[:, 1]] - p[be[:, 0]], axis=1)
    w = np.bincount(be.ravel(), weights=np.repeat(0.5 * length, 2), minlength=len(p))
    idx = np.flatnonzero(w > 0)
    return idx, w[idx]


def reference_plane(points, triangles, *, validate=True):
    """Plane against which the out-of-plane height of a sheet is measured.

    Open surface: the weighted least-squares plane through the boundary
    vertices (weights = boundary length per vertex). If the boundary is
    (nearly) collinear, or the surface is closed, the principal-axes plane of
    the whole surface (weights = one third of the incident triangle areas)
    is used instead.

    Returns
    -------
    centre : (3,) float
        A point on the plane (weighted centroid; length units).
    axes : (3, 3) float
        Orthonormal rows: two in-plane principal directions (decreasing
        spread) and the plane normal ``axes[2]`` (its sign is arbitrary).
    """
    p, t = _surface(points, triangles, validate, "reference_plane")
    idx, w = _boundary_weights(p, t)
    if len(idx) >= 3:
        c, axes, var = _weighted_plane(p[idx], w)
        if var[1] > 1e-12 * var[0]:
            return c, axes
    used = np.unique(t)
    w = np.bincount(t.ravel(), weights=np.repeat(_mesh.triangle_areas(p, t), 3),
                    minlength=len(p))[used]
    c, axes, _ = _weighted_plane(p[used], w)
    return c, axes


def _min_width_2d(xy):
    """Smallest caliper width of a planar point set ``(k, 2)``: the minimum over
    directions of its extent. It is attained with one side of the calipers
    flush with an edge of the convex hull, so checking hull edges suffices.
    """
    try:
        hull = ConvexHull(xy)
    except (QhullError, ValueError):
        return 0.0                            # collinear or too few points
    h = xy[hull.vertices]                     # counter-clockwise
    e = np.roll(h, -1, axis=0) - h
    normal = np.c_[e[:, 1], -e[:, 0]] / np.linalg.norm(e, axis=1)[:, None]
    best = math.inf
    step = max(1, 2**20 // len(h))            # bound memory to ~2**20 distances
    for s in range(0, len(h), step):
        # Depth of every hull vertex below edge lines s..s+step; widest per edge.
        depth = np.abs(np.einsum("ekd,ed->ek", h[None, :, :] - h[s:s + step, None, :],
                                 normal[s:s + step]))
        best = min(best, float(depth.max(axis=1).min()))
    return best


def sheet_size(points, triangles=None, *, validate=True):
    """Size of a sheet: its smallest caliper width in its reference plane (length units).

    The points (the boundary vertices if ``triangles`` is given and the
    surface is open, else all points) are projected onto the plane of
    :func:`reference_plane` (principal-axes plane of the points without
    triangles), and the minimum over in-plane directions of their extent is
    returned. It is the side of a square, the width of a strip and the
    diameter of a disk (``2 R cos(pi / N)`` for a regular ``N``-gon, ``N``
    even), and it is rotation invariant.
    """
    if triangles is None:
        x = np.asarray(points, dtype=float)
        if x.ndim != 2 or x.shape[1] != 3 or len(x) == 0:
            raise ValueError(f"sheet_size: points must have shape (n, 3), got {x.shape}")
        c, axes, _ = _weighted_plane(x, np.ones(len(x)))
    else:
        p, t = _surface(points, triangles, validate, "sheet_size")
        c, axes = reference_plane(p, t, validate=False)
        idx, _ = _boundary_weights(p, t)
        x = p[idx] if len(idx) >= 3 else p[np.unique(t)]
    return _min_width_2d((x - c) @ axes[:2].T)


def height_ratio(points, triangles, *, size=None, validate=True):
    """Out-of-plane height of a sheet divided by its size (dimensionless).

    Definition: ``height = max_i d_i - min_i d_i``, the span of the signed
    distances ``d_i`` of all vertices from the :func:`reference_plane` (the
    least-squares plane of the boundary), and ``size`` defaults to
    :func:`sheet_size` of the same (deformed) surface. A flat sheet gives 0;
    a spherical cap of height ``h`` over a disk of diameter ``L`` gives
    ``h / L`` (its boundary circle is the plane, the apex is at ``h``); a
    saddle counts both its rising and its falling parts.

    Parameters
    ----------
    size : float, optional
        Divide by this length instead (e.g. the rest size of the sheet).
    """
    p, t = _surface(points, triangles, validate, "height_ratio")
    c, axes = reference_plane(p, t, validate=False)
    d = (p[np.unique(t)] - c) @ axes[2]
    if size is None:
        size = sheet_size(p, t, validate=False)
        if size <= 0.0:
            raise ValueError("height_ratio: the sheet has zero size (collinear boundary)")
    else:
        size = _fraction(size, "height_ratio", "size")
    return float((d.max() - d.min()) / size)


# --------------------------------------------------------------------------
# Gaussian curvature: angle defect
# --------------------------------------------------------------------------

def angle_defect(points, triangles, *, validate=True):
    """Per-vertex angle defect and boundary flag.

    Interior vertex ``i``: ``2 pi - sum of its corner angles`` = the
    integrated Gaussian curvature ``K_i A_i`` of its dual cell.
    Boundary vertex: ``pi - sum of its corner angles`` = the turning
    (integrated geodesic curvature) of the boundary there; it is **not**
    Gaussian curvature, hence the separate flag. Discrete Gauss-Bonnet
    holds exactly on every mesh whose vertices each have one fan of
    triangles (no pinched vertex, :func:`skfgrow.mesh.pinched_vertices`;
    :func:`skfgrow.io.read_surface` refuses them):
    ``sum(interior defects) + sum(boundary defects) = 2 pi chi``.
    Unreferenced vertices get 0 and ``False``.

    Returns
    -------
    defect : (n,) float
        Radians.
    on_boundary : (n,) bool
    """
    p, t = _surface(points, triangles, validate, "angle_defect")
    n = len(p)
    total = np.bincount(t.ravel(), weights=corner_angles(p, t).ravel(), minlength=n)
    on_boundary = _mesh.boundary_vertices(t, n)
    used = np.zeros(n, bool)
    used[t.ravel()] = True
    defect = np.where(on_boundary, np.pi, 2.0 * np.pi) - total
    defect[~used] = 0.0
    return defect, on_boundary


def integrated_gaussian_curvature(points, triangles, region_mask=None, *, validate=True):
    """Integrated Gaussian curvature of a region (dimensionless, radians).

    The sum of the angle defects of the **interior** vertices selected by
    ``region_mask (n,) bool`` (all vertices if None); boundary vertices are
    skipped because their defect is boundary turning, not curvature.
    Positive for a dome, negative for a saddle.
    """
    p, t = _surface(points, triangles, validate, "integrated_gaussian_curvature")
    defect, on_boundary = angle_defect(p, t, validate=False)
    keep = ~on_boundary
    if region_mask is not None:
        keep &= _mask(region_mask, len(p), "integrated_gaussian_curvature")
    return float(defect[keep].sum())


def centre_region(rest_points, fraction, *, centre=None, size=None, triangles=None):
    """Vertices near the centre of the rest layout: ``(n,) bool``.

    Selects the vertices whose rest distance from ``centre`` is at most
    ``fraction * size / 2``; ``size`` defaults to :func:`sheet_size` of the
    rest points (the side of a square sheet, the width of a strip), so
    ``fraction = 1`` is the inscribed disk of a square and ``0.5`` the disk of
    half its radius.  ``centre`` defaults to the mean of the points, or, where
    ``triangles`` (m, 3) are given and the rest surface's area centroid lies
    farther than 1e-9 of the size from that mean, to the area centroid.  Pass
    the triangles for a mesh that is finer in some places than in others (a
    remeshed one): there the mean of the vertices moves towards the refined
    places (the ripple cascade's 11 630 vertices at 20 s: by 0.39 of the
    sheet's width, towards its rippled edge) and the area centroid does not.
    On a symmetric grid the two agree but for round-off, and the mean is kept
    so that the grid's vertices on the circle (the bulge's 20 squares: 12 at
    r = 0.25 exactly) fall in or out as they always have.
    """
    r = _rest(rest_points, None, "centre_region")
    fraction = _fraction(fraction, "centre_region", "fraction")
    half = 0.5 * (sheet_size(r) if size is None else _fraction(size, "centre_region", "size"))
    if centre is None:
        c = r.mean(axis=0)
        if triangles is not None:
            t = np.asarray(triangles, dtype=np.int64)
            area = _mesh.triangle_areas(r, t)
            by_area = (area[:, None] * r[t].mean(axis=1)).sum(axis=0) / area.sum()
            if np.linalg.norm(by_area - c) > 1e-9 * 2.0 * half:
                c = by_area
    else:
        c = np.asarray(centre, dtype=float)
        if c.shape != (3,) or not np.isfinite(c).all():
            raise ValueError(f"centre_region: centre must be a finite (3,) array, got {centre!r}")
    return np.linalg.norm(r - c, axis=1) <= fraction * half


def boundary_region(rest_points, triangles, fraction, *, size=None):
    """Vertices in a band along the boundary of the rest layout: ``(n,) bool``.

    Selects the vertices whose rest distance to the boundary polyline is at
    most ``fraction * size / 2`` (``size`` as in :func:`centre_region`), the
    boundary vertices included (their defect is ignored by
    :func:`integrated_gaussian_curvature`). A closed surface gives all False.
    """
    t = np.asarray(triangles, dtype=np.int64)
    r = _rest(rest_points, None, "boundary_region")
    fraction = _fraction(fraction, "boundary_region", "fraction")
    be = _mesh.boundary_edges(t)
    if len(be) == 0:
        return np.zeros(len(r), bool)
    half = 0.5 * (sheet_size(r) if size is None else _fraction(size, "boundary_region", "size"))
    return _mesh.points_near_segments(r, r[be[:, 0]], r[be[:, 1]], fraction * half)


# --------------------------------------------------------------------------
# mean curvature
# --------------------------------------------------------------------------

def vertex_areas(points, triangles, kind="mixed", *, validate=True):
    """Area per vertex ``(n,)`` (length**2); sums to the surface area.

    ``"barycentric"``: one third of the incident triangle areas (the lumped
    mass of :func:`skfgrow.diffusion.lumped_mass`). ``"mixed"``: the mixed
    Voronoi area of Meyer et al. (2002), Fig. 4 (:func:`skfgrow.mesh.vertex_areas`).
    The cotangent Laplacian divided by the mixed area is a
    pointwise-consistent mean-curvature estimate on irregular valences
    (icosphere level 4: 1e-5 relative error; the barycentric area gives up to
    14 % at the valence-5 vertices).
    """
    p, t = _surface(points, triangles, validate, "vertex_areas")
    return _mesh.vertex_areas(p, t, kind)


def mean_curvature(points, triangles, *, area="mixed", validate=True):
    """Per-vertex mean curvature ``H (n,)`` (1/length), NaN on boundary and unreferenced vertices.

    From the mean-curvature normal ``Delta x = -2 H n``: with the cotangent
    Laplacian ``L`` of :func:`skfgrow.diffusion.cotangent_laplacian` (negative
    semi-definite) and the vertex areas ``A_i`` of :func:`vertex_areas`,
    ``H_i = -(L x)_i . n_i / (2 A_i)``, ``n_i`` the vertex normal of
    :func:`vertex_normals_max` (``L x`` is nearly normal, so the normal
    mostly gives the sign). ``H = (kappa_1 + kappa_2) / 2``: a sphere of
    radius ``R`` with outward normals gives ``+1/R``, a cylinder
    ``+1/(2R)``. On the boundary
    ``L x`` is not a curvature (it contains the boundary's own curvature),
    hence NaN.
    """
    p, t = _surface(points, triangles, validate, "mean_curvature")
    Lx = cotangent_laplacian(p, t) @ p
    nrm = vertex_normals_max(p, t)
    A = vertex_areas(p, t, area, validate=False)
    bad = _mesh.boundary_vertices(t, len(p)) | (A <= 0.0)
    H = np.full(len(p), np.nan)
    H[~bad] = -np.sum(Lx[~bad] * nrm[~bad], axis=1) / (2.0 * A[~bad])
    return H


def _mean_curvature_region(p, t, mask, area="mixed"):
    """Area-weighted mean of ``H`` over the interior vertices in ``mask``."""
    H = mean_curvature(p, t, area=area, validate=False)
    A = vertex_areas(p, t, area, validate=False)
    keep = mask & np.isfinite(H)
    if not keep.any():
        return math.nan
    return float(np.sum(H[keep] * A[keep]) / np.sum(A[keep]))


# --------------------------------------------------------------------------
# shape operator and directional (normal) curvature
# --------------------------------------------------------------------------

def vertex_normals_max(points, triangles):
    """Unit vertex normals ``(n, 3)`` with the weights of Max (1999); zero if unreferenced.

    Each incident face contributes ``(u x v) / (|u|^2 |v|^2)``, ``u, v`` its
    two edges from the vertex (N. Max, "Weights for computing vertex normals
    from facet normals", J. Graphics Tools 4(2), 1999). The result is exact
    when the vertex and its neighbours lie on a sphere (the area-weighted
    normals of :func:`skfgrow.mesh.vertex_normals` are off by up to 0.34
    degrees on an icosphere of level 4), which matters because curvature is
    estimated from normal *differences* over one edge.
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles, dtype=np.int64)
    acc = np.zeros_like(p)
    for k in range(3):
        u = p[t[:, (k + 1) % 3]] - p[t[:, k]]
        v = p[t[:, (k + 2) % 3]] - p[t[:, k]]
        w = np.cross(u, v) / (np.sum(u * u, axis=1) * np.sum(v * v, axis=1))[:, None]
        for c in range(3):
            acc[:, c] += np.bincount(t[:, k], weights=w[:, c], minlength=len(p))
    length = np.linalg.norm(acc, axis=1)
    return np.divide(acc, length[:, None], out=np.zeros_like(acc), where=length[:, None] > 0)


def _face_frames(p, t):
    e1 = p[t[:, 1]] - p[t[:, 0]]
    e2 = p[t[:, 2]] - p[t[:, 0]]
    N = _mesh.triangle_normals(p, t)
    u = e1 / np.linalg.norm(e1, axis=1)[:, None]
    v = np.cross(N, u)
    return e1, e2, u, v, N


def shape_operators(points, triangles, *, validate=True):
    """Per-triangle shape operator ``S (m, 3, 3)`` (1/length), world coordinates.

    ``S`` is fitted to the change of the vertex normals
    (:func:`vertex_normals_max`) across the face: in the face's orthonormal
    tangent frame ``B = [u v]`` the 2x2 map ``X`` with ``dn_k = X e_k`` for
    two edge vectors ``e_k`` is solved exactly (the third edge is their sum,
    so Rusinkiewicz's least-squares fit over three edges gives the same
    result), symmetrised, and returned as ``B X_sym B^T``, so ``S N = 0``. Normal curvature along a unit tangent
    ``d``: ``d . S d``; ``trace(S) / 2`` is the mean curvature. Faces touching
    the boundary use one-sided (biased) vertex normals.
    """
    p, t = _surface(points, triangles, validate, "shape_operators")
    nv = vertex_normals_max(p, t)
    e1, e2, u, v, _ = _face_frames(p, t)
    B = np.stack([u, v], axis=2)                              # (m, 3, 2)
    E = np.stack([np.einsum("mi,mij->mj", e1, B), np.einsum("mi,mij->mj", e2, B)], axis=1)
    dn1 = nv[t[:, 1]] - nv[t[:, 0]]
    dn2 = nv[t[:, 2]] - nv[t[:, 0]]
    D = np.stack([np.einsum("mi,mij->mj", dn1, B), np.einsum("mi,mij->mj", dn2, B)], axis=1)
    # Rows: e_k^T X = dn_k^T, so dn = X^T e; X = E^-1 D.
    X = np.linalg.solve(E, D)
    S2 = 0.5 * (X + np.swapaxes(X, 1, 2))
    return np.einsum("mia,mab,mjb->mij", B, S2, B)


def _push_forward(p, t, rest, direction):
    """World image ``F d`` of rest directions ``d (m, 3)``, ``F`` the per-face deformation gradient."""
    r1 = rest[t[:, 1]] - rest[t[:, 0]]
    r2 = rest[t[:, 2]] - rest[t[:, 0]]
    w1 = p[t[:, 1]] - p[t[:, 0]]
    w2 = p[t[:, 2]] - p[t[:, 0]]
    # Least-squares rest-edge coordinates (a, b) of d: d ~ a r1 + b r2.
    G = np.stack([np.c_[np.sum(r1 * r1, 1), np.sum(r1 * r2, 1)],
                  np.c_[np.sum(r1 * r2, 1), np.sum(r2 * r2, 1)]], axis=1)
    det = G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] ** 2
    flat = det <= 1e-24 * (G[:, 0, 0] + G[:, 1, 1]) ** 2
    if flat.any():
        k = int(np.flatnonzero(flat)[0])
        raise ValueError(f"rest_points: triangle {k} is degenerate in the rest layout")
    rhs = np.c_[np.sum(r1 * direction, 1), np.sum(r2 * direction, 1)]
    ab = np.linalg.solve(G, rhs[:, :, None])[:, :, 0]
    return ab[:, :1] * w1 + ab[:, 1:] * w2


def face_normal_curvature(points, triangles, direction, *, rest_points=None, validate=True):
    """Normal curvature per triangle along a tangent direction ``(m,)`` (1/length).

    ``direction`` is a ``(3,)`` vector or a ``(m, 3)`` field. Without
    ``rest_points`` it is a world direction, projected onto each face's plane
    and normalised; with ``rest_points (n, 3)`` it is a direction of the rest
    layout (e.g. "across the strip" = rest x), mapped to the deformed face by
    the face's deformation gradient -- robust when the sheet has rolled far
    from its rest orientation. NaN where the direction has (almost) no
    in-plane component. Value: ``d . S d`` with ``S`` from
    :func:`shape_operators`.
    """
    p, t = _surface(points, triangles, validate, "face_normal_curvature")
    m = len(t)
    d = np.asarray(direction, dtype=float)
    if d.shape == (3,):
        d = np.broadcast_to(d, (m, 3))
    if d.shape != (m, 3) or not np.isfinite(d).all():
        raise ValueError(f"face_normal_curvature: direction must be a finite (3,) or "
                         f"({m}, 3) array, got shape {np.shape(direction)}")
    if rest_points is not None:
        rest = _rest(rest_points, len(p), "face_normal_curvature")
        d = _push_forward(p, t, rest, d)
    N = _mesh.triangle_normals(p, t)
    scale = np.linalg.norm(d, axis=1)
    d = d - np.sum(d * N, axis=1)[:, None] * N
    length = np.linalg.norm(d, axis=1)
    ok = length > 1e-8 * np.maximum(scale, 1e-300)
    d = np.divide(d, length[:, None], out=np.zeros_like(d), where=ok[:, None])
    kappa = np.einsum("mi,mij,mj->m", d, shape_operators(p, t, validate=False), d)
    kappa[~ok] = np.nan
    return kappa


def directional_curvature(points, triangles, direction, mask=None, *, rest_points=None,
                          validate=True):
    """Area-weighted mean normal curvature along ``direction`` over a region (1/length).

    The region is the triangles whose three vertices are all in the vertex
    mask ``mask (n,) bool`` (all triangles if None); faces where the
    direction is normal to the surface are skipped. Arguments as in
    :func:`face_normal_curvature`. Signed (see the module docstring); a
    ridge "across vs along" compares magnitudes.
    """
    p, t = _surface(points, triangles, validate, "directional_curvature")
    kappa = face_normal_curvature(p, t, direction, rest_points=rest_points, validate=False)
    faces = np.ones(len(t), bool)
    if mask is not None:
        faces = _mask(mask, len(p), "directional_curvature", "mask")[t].all(axis=1)
    faces &= np.isfinite(kappa)
    if not faces.any():
        raise ValueError("directional_curvature: the mask selects no triangle "
                         "(all three vertices must be in the mask)")
    area = _mesh.triangle_areas(p, t)[faces]
    return float(np.sum(kappa[faces] * area) / area.sum())


# --------------------------------------------------------------------------
# rolled angle of a curling sheet
# --------------------------------------------------------------------------

def centreline(rest_points, *, line_axis=0, line_value=0.0, path_axis=1, band=None,
               triangles=None):
    """Vertices on a straight line of the rest layout, ordered along it: ``(k,) int``.

    Selects the vertices with ``|rest[:, line_axis] - line_value| <= band``
    and sorts them by ``rest[:, path_axis]`` (stable). ``band`` defaults to
    0.45 x the median rest edge length (needs ``triangles``), which on a
    structured grid with a vertex column on the line picks that column only.
    """
    r = _rest(rest_points, None, "centreline")
    for name, ax in (("line_axis", line_axis), ("path_axis", path_axis)):
        if ax not in (0, 1, 2):
            raise ValueError(f"centreline: {name} must be 0, 1 or 2, got {ax!r}")
    if line_axis == path_axis:
        raise ValueError(f"centreline: line_axis and path_axis are both {line_axis}")
    if band is None:
        if triangles is None:
            raise ValueError("centreline: give band or triangles (for the default band)")
        e, _ = _mesh.edges(np.asarray(triangles, dtype=np.int64))
        band = 0.45 * float(np.median(np.linalg.norm(r[e[:, 1]] - r[e[:, 0]], axis=1)))
    band = _fraction(band, "centreline", "band")
    idx = np.flatnonzero(np.abs(r[:, line_axis] - line_value) <= band)
    return idx[np.argsort(r[idx, path_axis], kind="stable")]


def _end_slope(coord, theta, gap):
    """Least-squares slope of ``theta`` vs ``coord`` over the first points within
    ``2 gap`` (at least three, so one short step does not decide the slope)."""
    near = coord - coord[0] <= 2.0 * max(gap, 0.0)
    near[:3] = True
    c, th = coord[near], theta[near]
    c = c - c.mean()
    denom = np.sum(c * c)
    return 0.0 if denom == 0.0 else float(np.sum(c * (th - th.mean())) / denom)


def rolled_angle(points, triangles, rest_points=None, *, path=None, line_axis=0,
                 line_value=0.0, path_axis=1, band=None, signed=False, validate=True):
    """Total turning of the surface normal along a rest-layout centreline, in degrees.

    For the curling sheet (square sheet, edge ``y = -0.5`` pinned, rolling
    about an axis parallel to it): the path runs along the rest line
    ``x = line_value`` from the pinned to the free edge (see
    :func:`centreline`), or is given as ordered vertex indices ``path``.
    A flat sheet gives 0, a sheet rolled into a full cylinder 360, and the
    count goes on past 360 for a spiral.

    Method: the angles between consecutive vertex normals of the interior
    path vertices, each signed positive where the normal turns along the
    direction of travel (the sheet bends away from its normal) and negative
    against it, so a wrinkle that bends back partly cancels. Boundary
    vertex normals are one-sided (tilted by half an element towards the
    inside), so they are not used: the turning rate at each end is
    extrapolated (linearly in the rest path coordinate) over the gap to the
    first / last path vertex. For a sheet bent exactly into a circular arc on
    a structured grid the result is exact to round-off.

    Returns the absolute value unless ``signed``.
    """
    p, t = _surface(points, triangles, validate, "rolled_angle")
    n = len(p)
    if path is None:
        if rest_points is None:
            raise ValueError("rolled_angle: give rest_points (to find the centreline) or path")
        rest = _rest(rest_points, n, "rolled_angle")
        path = centreline(rest, line_axis=line_axis, line_value=line_value,
                          path_axis=path_axis, band=band, triangles=t)
        coord = rest[path, path_axis]
    else:
        path = np.asarray(path)
        if path.ndim != 1 or not np.issubdtype(path.dtype, np.integer):
            raise ValueError(f"rolled_angle: path must be a 1-D integer array, got {path.dtype} "
                             f"shape {path.shape}")
        if path.size and (path.min() < 0 or path.max() >= n):
            raise ValueError(f"rolled_angle: path index outside [0, {n})")
        # Without rest coordinates the path coordinate is the world arc length.
        coord = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(p[path], axis=0), axis=1))]
    on_b = _mesh.boundary_vertices(t, n)
    inner = np.flatnonzero(~on_b[path])
    if len(inner) < 2:
        raise ValueError(f"rolled_angle: the path has {len(inner)} interior vertices, "
                         "need at least 2 (widen band or refine the mesh)")
    nv = vertex_normals_max(p, t)[path[inner]]
    q = p[path[inner]]
    n0, n1 = nv[:-1], nv[1:]
    # Angle between consecutive normals, signed by whether the normal turns
    # towards (+) or against (-) the direction of travel. The sign is taken
    # from the travel step, which on an irregular band may zig-zag across
    # the line, but its component along the path is never negative because
    # the vertices are sorted by the path coordinate.
    turn = np.arctan2(np.linalg.norm(np.cross(n0, n1), axis=1), np.sum(n0 * n1, axis=1))
    dtheta = turn * np.sign(np.sum((n1 - n0) * (q[1:] - q[:-1]), axis=1))
    theta = np.r_[0.0, np.cumsum(dtheta)]
    c = coord[inner]
    gap0 = c[0] - coord[0]
    gap1 = coord[-1] - c[-1]
    total = theta[-1]
    total += _end_slope(c, theta, gap0) * gap0
    total += _end_slope(-c[::-1], -theta[::-1], gap1) * gap1
    deg = math.degrees(total)
    return deg if signed else abs(deg)


# --------------------------------------------------------------------------
# closed surfaces
# --------------------------------------------------------------------------

def principal_axes_ratio(points, triangles=None):
    """Largest over smallest principal standard deviation, minus one (dimensionless).

    Without ``triangles``: second moments of the points themselves (equal
    weights). With ``triangles``: exact second moments of the piecewise
    flat surface, ``int x x^T dA = A/12 (sum_i p_i p_i^T + s s^T)``,
    ``s = p_0 + p_1 + p_2`` per triangle, so the result does not depend on
    the vertex density. 0 for a sphere, ``a/c - 1`` for an ellipsoid with
    semi-axes ``a >= b >= c`` (point version on scaled sphere points).
    ``inf`` if the points are coplanar.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 2:
        raise ValueError(f"principal_axes_ratio: points must have shape (n >= 2, 3), got {p.shape}")
    if triangles is None:
        d = p - p.mean(axis=0)
        cov = d.T @ d / len(p)
    else:
        p, t = _surface(p, triangles, True, "principal_axes_ratio")
        A = _mesh.triangle_areas(p, t)
        P = p[t]                                              # (m, 3, 3)
        s = P.sum(axis=1)
        first = (A[:, None] * s / 3.0).sum(axis=0) / A.sum()
        second = (A[:, None, None] / 12.0 * (np.einsum("mki,mkj->mij", P, P)
                                              + np.einsum("mi,mj->mij", s, s))).sum(axis=0)
        cov = second / A.sum() - np.outer(first, first)
    var = np.linalg.eigvalsh(cov)
    if var[0] <= 1e-14 * var[-1]:
        return math.inf
    return float(math.sqrt(var[-1] / var[0]) - 1.0)


# --------------------------------------------------------------------------
# resolution: does the mesh resolve the shape?
# --------------------------------------------------------------------------

#: A median bend angle across the edges above this [degrees] means the shape
#: varies at the scale of one element: its measures then depend on the mesh.
UNRESOLVED_BEND_DEG = 10.0


def bend_angles(points, triangles, *, validate=True):
    """Angle between the normals of the two triangles at every interior edge, ``(k,)`` [degrees].

    0 where the surface is flat across the edge; a smooth surface of
    curvature ``kappa`` meshed with edges ``h`` turns by about
    ``degrees(kappa h)`` per edge, so the angle is the mesh's own measure of
    how well it resolves the shape (an exact cylinder of ``N`` facets: 360 / N).
    Boundary edges are left out.
    """
    p, t = _surface(points, triangles, validate, "bend_angles")
    return _edge_bends(p, t)[1]


def face_bend_angles(points, triangles, *, validate=True):
    """Largest :func:`bend_angles` over each triangle's interior edges, ``(m,)`` [degrees]."""
    p, t = _surface(points, triangles, validate, "face_bend_angles")
    pair, angle = _edge_bends(p, t)
    out = np.zeros(len(t))
    np.maximum.at(out, pair[:, 0], angle)
    np.maximum.at(out, pair[:, 1], angle)
    return out


def _edge_bends(p, t):
    """Triangle pairs ``(k, 2)`` of the interior edges and their bend angles ``(k,)`` [degrees]."""
    pair = _mesh.edge_triangles(t)
    pair = pair[pair[:, 1] >= 0]
    n = _mesh.triangle_normals(p, t)
    a, b = n[pair[:, 0]], n[pair[:, 1]]
    # atan2 of sine and cosine: accurate near 0 and 180, where arccos is not
    return pair, np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ki,ki->k", a, b)))


def mesh_resolution(front, back, triangles) -> dict:
    """How well a solid-shell mesh resolves its shape, as a JSON-friendly dict [degrees].

    ``front, back`` (n, 3): the wedges' front and back nodes; ``triangles``
    (m, 3).  ``bend_angle_{median,p99,max}_deg``: :func:`bend_angles` of the
    mid-surface.  ``director_tilt_{median,p99,max}_deg``: the angle between a
    vertex's director (back to front) and the normal of each element at that
    vertex (:func:`skfgrow.shell.inversion.director_tilt`); a wedge turns
    inside out near 90.  ``tilted_elements``: elements with a director past
    :data:`skfgrow.shell.inversion.TILT_LIMIT_DEG`.  ``inside_out_elements``:
    those with a director past 90 deg, whose wedge is inside out at that corner
    (the Jacobian's sign there is the sign of director . normal) although the
    run's inversion check, which evaluates the Jacobian at the element's
    integration points, can still pass.
    """
    from .shell.inversion import TILT_LIMIT_DEG
    t = np.asarray(triangles, dtype=np.int64)
    mid = 0.5 * (np.asarray(front, dtype=float) + np.asarray(back, dtype=float))
    bend = bend_angles(mid, t, validate=False)
    tilt = wedge_director_tilts(front, back, t)
    out = {}
    for name, a in (("bend_angle", bend), ("director_tilt", tilt.ravel())):
        q = np.percentile(a, [50, 99]) if a.size else (0.0, 0.0)
        out.update({f"{name}_median_deg": float(q[0]), f"{name}_p99_deg": float(q[1]),
                    f"{name}_max_deg": float(a.max()) if a.size else 0.0})
    out["tilted_elements"] = int(np.count_nonzero(tilt.max(axis=1) > TILT_LIMIT_DEG))
    out["inside_out_elements"] = int(np.count_nonzero(tilt.max(axis=1) > 90.0))
    return out


def wedge_director_tilts(front, back, triangles) -> np.ndarray:
    """:func:`skfgrow.shell.inversion.director_tilt` of every wedge, ``(m, 3)`` [degrees],
    from the front and back nodes ``(n, 3)`` of a solid-shell mesh."""
    from .shell.geometry import front_back_to_mid_dir
    from .shell.inversion import director_tilt
    M, D = front_back_to_mid_dir(np.stack([front, back])[:, np.asarray(triangles)])
    return director_tilt(M, D)


#: How each warning of :func:`resolution_warnings` begins, in its present and its
#: earlier wordings (summaries written by older runs keep theirs).
RESOLUTION_WARNING_MARKS = ("under-resolved: the mid-surface turns", "element(s) have a director ")


def is_resolution_warning(text: str) -> bool:
    """Whether a warning of a run's summary came from :func:`resolution_warnings`."""
    return any(mark in text for mark in RESOLUTION_WARNING_MARKS)


def resolution_warnings(resolution: dict) -> list:
    """Plain-language warnings from a :func:`mesh_resolution` dict (empty when all is well)."""
    from .shell.inversion import TILT_LIMIT_DEG
    out = []
    if resolution["bend_angle_median_deg"] > UNRESOLVED_BEND_DEG:
        out.append(f"under-resolved: the mid-surface turns by a median {resolution['bend_angle_median_deg']:.0f} "
                   f"deg across an edge (> {UNRESOLVED_BEND_DEG:.0f}): the shape varies at the scale of one "
                   f"element, so its measures depend on the mesh; refine it or remesh")
    if resolution["tilted_elements"]:
        out.append(f"{resolution['tilted_elements']} element(s) have a director leaning more than "
                   f"{TILT_LIMIT_DEG:.0f} deg from their normal (up to {resolution['director_tilt_max_deg']:.0f}; "
                   f"past 90 a wedge is inside out at that corner): there the shape bends faster than "
                   f"the mesh resolves or the transverse shear is extreme")
    inside_out = resolution["inside_out_elements"]
    if inside_out:
        out.append(f"{inside_out} element(s) have a director past 90 deg from their normal: each of "
                   f"those wedges is inside out at that corner, although its Jacobian is still positive "
                   f"at the integration points, where the run checks for inversion; the shape there is "
                   f"beyond what the element represents, so do not read stresses or strains there")
    return out


# --------------------------------------------------------------------------
# summary
# --------------------------------------------------------------------------

def _json_float(x):
    x = float(x)
    return x if math.isfinite(x) else None


def shape_summary(points, triangles, rest_points, kind="sheet", *, centre_fraction=0.5,
                  boundary_fraction=0.2, strip_axis=None, curl_line_axis=0,
                  curl_line_value=0.0, curl_path_axis=1, edge=None):
    """All shape measures relevant to a case, as a JSON-friendly dict.

    Parameters
    ----------
    points, triangles : the grown surface (mid or front).
    rest_points : (n, 3) float
        Rest/template coordinates of the same vertices (regions are chosen
        on them).
    kind : {"sheet", "strip", "curl", "closed"}
        ``"sheet"``: bulge, saddle, crater, ripples. ``"strip"``: arc ridge,
        grooves (adds the curvatures across / along). ``"curl"``: curling
        sheet (adds the rolled angle). ``"closed"``: fruit-like closed
        surface.
    centre_fraction, boundary_fraction : float
        Region sizes, as fractions of half the rest sheet size (see
        :func:`centre_region`, :func:`boundary_region`).
    strip_axis : int, optional
        Rest coordinate axis along the strip; default: the rest axis
        (0, 1 or 2) with the largest extent. "Across" is the other in-plane
        axis.
    curl_line_axis, curl_line_value, curl_path_axis :
        Rest centreline of the curling sheet (see :func:`rolled_angle`).
    edge : dict, optional
        Keyword arguments of :func:`edge_ripples` for a grown edge (ripple
        cascade); adds ``edge_extrema`` and ``edge_height`` (length).

    Returns
    -------
    dict
        Always: ``kind``, ``n_vertices``, ``n_triangles``, ``area``
        (length**2), ``gaussian_curvature_total`` (sum of interior defects,
        rad), ``boundary_turning`` (sum of boundary defects, rad).
        Open kinds add: ``size`` (sheet size, length), ``height`` (length),
        ``height_ratio``, ``centre_fraction``, ``boundary_fraction``,
        ``gaussian_curvature_centre`` and ``gaussian_curvature_boundary``
        (integrated over the centre region / boundary band, rad),
        ``mean_curvature_centre`` (area-weighted mean H there, 1/length).
        ``"strip"``: ``curvature_across_centre``,
        ``curvature_along_centre`` (signed area-weighted mean normal
        curvatures in the centre region, rest directions pushed forward,
        1/length). ``"curl"``: ``rolled_angle_deg``.
        ``"closed"``: ``principal_axes_ratio`` (area-weighted),
        ``mean_curvature_mean`` (1/length).
        Non-finite values are written as None (strict JSON has no NaN).
    """
    if kind not in SUMMARY_KINDS:
        raise ValueError(f"shape_summary: kind must be one of {SUMMARY_KINDS}, got {kind!r}")
    p, t = _surface(points, triangles, True, "shape_summary")
    rest = _rest(rest_points, len(p), "shape_summary")
    defect, on_b = angle_defect(p, t, validate=False)
    out = {
        "kind": kind,
        "n_vertices": int(len(np.unique(t))),
        "n_triangles": int(len(t)),
        "area": float(_mesh.triangle_areas(p, t).sum()),
        "gaussian_curvature_total": float(defect[~on_b].sum()),
        "boundary_turning": float(defect[on_b].sum()),
    }
    if kind == "closed":
        H = mean_curvature(p, t, validate=False)
        A = vertex_areas(p, t, validate=False)
        out["principal_axes_ratio"] = principal_axes_ratio(p, t)
        out["mean_curvature_mean"] = float(np.nansum(H * A) / A[np.isfinite(H)].sum())
        return {k: (_json_float(v) if isinstance(v, float) else v) for k, v in out.items()}

    size = sheet_size(p, t, validate=False)
    ratio = height_ratio(p, t, validate=False) if size > 0 else math.nan
    centre = centre_region(rest, centre_fraction, triangles=t)
    band = boundary_region(rest, t, boundary_fraction)
    out.update({
        "size": size,
        "height": ratio * size,
        "height_ratio": ratio,
        "centre_fraction": float(centre_fraction),
        "boundary_fraction": float(boundary_fraction),
        "gaussian_curvature_centre": float(defect[centre & ~on_b].sum()),
        "gaussian_curvature_boundary": float(defect[band & ~on_b].sum()),
        "mean_curvature_centre": _mean_curvature_region(p, t, centre),
    })
    if edge is not None:
        out["edge_extrema"], out["edge_height"] = edge_ripples(p, t, rest, **edge)
    if kind == "strip":
        extent = rest.max(axis=0) - rest.min(axis=0)
        along = int(np.argmax(extent)) if strip_axis is None else int(strip_axis)
        if along not in (0, 1, 2):
            raise ValueError(f"shape_summary: strip_axis must be 0, 1 or 2, got {strip_axis!r}")
        others = [a for a in range(3) if a != along]
        across = max(others, key=lambda a: extent[a])
        e_along, e_across = np.eye(3)[along], np.eye(3)[across]
        out["curvature_across_centre"] = directional_curvature(
            p, t, e_across, centre, rest_points=rest, validate=False)
        out["curvature_along_centre"] = directional_curvature(
            p, t, e_along, centre, rest_points=rest, validate=False)
    elif kind == "curl":
        out["rolled_angle_deg"] = rolled_angle(
            p, t, rest, line_axis=curl_line_axis, line_value=curl_line_value,
            path_axis=curl_path_axis, validate=False)
    return {k: (_json_float(v) if isinstance(v, float) else v) for k, v in out.items()}


# --------------------------------------------------------------------------
# ripples along an edge
# --------------------------------------------------------------------------

def edge_profile(points, triangles, rest_points, *, line_axis=1, line_value=-0.5, path_axis=0,
                 tol=1e-9):
    """Boundary vertices on a straight rest edge, ordered along it: ``(k,) int``.

    Selects the boundary vertices whose rest coordinate ``line_axis`` equals
    ``line_value`` (within ``tol`` times the rest extent) and sorts them by
    rest coordinate ``path_axis``.  Remeshing keeps boundary vertices on the
    old boundary polyline and gives split vertices the mean of their parents'
    rest coordinates, so the selection follows the refined edge.
    """
    p, t = _surface(points, triangles, False, "edge_profile")
    r = _rest(rest_points, len(p), "edge_profile")
    for name, ax in (("line_axis", line_axis), ("path_axis", path_axis)):
        if ax not in (0, 1, 2):
            raise ValueError(f"edge_profile: {name} must be 0, 1 or 2, got {ax!r}")
    extent = float(np.ptp(r, axis=0).max()) or 1.0
    on_edge = _mesh.boundary_vertices(t, len(p)) & (np.abs(r[:, line_axis] - line_value) <= tol * extent)
    idx = np.flatnonzero(on_edge)
    if len(idx) < 3:
        raise ValueError(f"edge_profile: only {len(idx)} boundary vertices lie on the rest line "
                         f"x[{line_axis}] = {line_value}")
    return idx[np.argsort(r[idx, path_axis], kind="stable")]


def count_extrema(values, threshold):
    """Interior turning points of a sequence, with hysteresis ``threshold`` (>= 0).

    A maximum (minimum) counts once the sequence has fallen (risen) by more
    than ``threshold`` after it and had risen (fallen) by more than
    ``threshold`` before it, so noise below the threshold does not count and
    the two ends never count.  Returns an int.
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or not np.all(np.isfinite(v)):
        raise ValueError("count_extrema: values must be a finite 1-d sequence")
    if not (np.isfinite(threshold) and threshold >= 0):
        raise ValueError(f"count_extrema: threshold must be finite and >= 0, got {threshold!r}")
    count, direction = 0, 0            # +1 rising, -1 falling, 0 undecided
    low = high = v[0] if len(v) else 0.0
    for x in v[1:]:
        if direction >= 0 and x > high:
            high = x
        if direction <= 0 and x < low:
            low = x
        if direction >= 0 and high - x > threshold:
            count += direction == 1        # a maximum after a rise
            direction, low = -1, x
        elif direction <= 0 and x - low > threshold:
            count += direction == -1       # a minimum after a fall
            direction, high = 1, x
    return int(count)


def edge_ripples(points, triangles, rest_points, *, threshold=None, relative_threshold=0.05,
                 height_axis=2, **edge):
    """Ripples of a grown edge: ``(extrema, height)``.

    ``extrema`` is :func:`count_extrema` of the out-of-plane coordinate
    ``points[:, height_axis]`` along :func:`edge_profile` ``(**edge)``, with
    a hysteresis of ``threshold`` (length; e.g. a few sheet thicknesses, so a
    ripple counts once it is that tall whatever the size of the ripples it
    sits on) or, if None, ``relative_threshold`` times the profile's height
    range; ``height`` (length) is that range.  A flat edge gives ``(0, 0.0)``.
    """
    idx = edge_profile(points, triangles, rest_points, **edge)
    z = np.asarray(points, float)[idx, height_axis]
    height = float(np.ptp(z))
    if height == 0.0:
        return 0, 0.0
    hysteresis = relative_threshold * height if threshold is None else float(threshold)
    return count_extrema(z, hysteresis), height


# --------------------------------------------------------------------------
# mesh resolution (adaptive remeshing)
# --------------------------------------------------------------------------

def element_density(triangles, rest_points, region_mask):
    """Elements per unit rest area of a region (1/length**2).

    The region is the set of faces whose three vertices lie in
    ``region_mask (n,) bool`` (e.g. :func:`centre_region`,
    :func:`boundary_region`); its density is their number over their total
    area in the rest / template layout ``rest_points (n, 3)``, i.e. the
    reciprocal of their mean material area. A remesher that refines a region
    raises it there. ``nan`` for an empty region.
    """
    t = np.asarray(triangles, dtype=np.int64)
    r = _rest(rest_points, None, "element_density")
    if t.ndim != 2 or t.shape[1] != 3 or (t.size and (t.min() < 0 or t.max() >= len(r))):
        raise ValueError(f"element_density: triangles must be an (m, 3) array indexing "
                         f"rest_points ({len(r)}), got {t.shape}")
    mask = _mask(region_mask, len(r), "element_density")
    faces = np.all(mask[t], axis=1)
    area = float(_mesh.triangle_areas(r, t[faces]).sum())
    return float(faces.sum() / area) if area > 0 else math.nan


def element_density_ratio(triangles, rest_points, *, centre_fraction=0.5, boundary_fraction=0.2):
    """Element density (:func:`element_density`) of the centre region over that of the
    boundary band (dimensionless), regions as in :func:`shape_summary`.

    ``> 1`` where a remesher refined the centre more than the boundary; 1 on
    a uniform mesh. ``nan`` if either region is empty.
    """
    r = _rest(rest_points, None, "element_density_ratio")
    centre = centre_region(r, centre_fraction, triangles=triangles)
    band = boundary_region(r, triangles, boundary_fraction)
    return element_density(triangles, r, centre) / element_density(triangles, r, band)


def ripple_generations(history, *, buckle_height, extrema_key="edge_extrema",
                       height_key="edge_height"):
    """Ripple generations of a grown edge from a run's probe history.

    ``history`` is ``summary.json["history"]`` (rows with ``time`` and the
    probes of :func:`skfgrow.demos.add_edge_probes`).  First buckling is the
    first row whose edge height reaches ``buckle_height`` (length); returns a
    dict with ``buckling_time`` (s), ``extrema_at_buckling``,
    ``extrema_final`` and their ``ratio`` (>= 2 means the ripples rippled
    again at least once more often than they first formed), or raises
    ValueError if the edge never buckles.
    """
    rows = [r for r in history if r.get(extrema_key) is not None and r.get(height_key) is not None]
    first = next((r for r in rows if r[height_key] >= buckle_height), None)
    if first is None:
        raise ValueError(f"ripple_generations: the edge never reaches the buckling height {buckle_height}")
    final = rows[-1]
    n0, n1 = int(first[extrema_key]), int(final[extrema_key])
    return {"buckling_time": float(first["time"]), "extrema_at_buckling": n0, "extrema_final": n1,
            "ratio": n1 / n0 if n0 else float("inf")}


def navel_depth(points, axis=1):
    """Mean depth of the two polar navels of a closed surface along ``axis`` (length).

    For each pole (the ``+axis`` and ``-axis`` halves of the surface, split
    at the mean ``axis`` coordinate), the depth is the surface's furthest
    extent along that direction minus the extent of its vertex nearest the
    axis line (through the mean point), i.e. how far the pole has sunk below
    the surrounding rim. 0 for a convex surface of revolution about
    ``axis`` (the pole is its extreme point), positive for a dimpled one
    (a biconcave, red-blood-cell-like shape); vertices only, no interpolation.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 4:
        raise ValueError(f"navel_depth: points must have shape (n >= 4, 3), got {p.shape}")
    if axis not in (0, 1, 2):
        raise ValueError(f"navel_depth: axis must be 0, 1 or 2, got {axis!r}")
    d = p - p.mean(axis=0)
    h = d[:, axis]
    radial = np.linalg.norm(np.delete(d, axis, axis=1), axis=1)
    depths = []
    for sign in (1.0, -1.0):
        half = sign * h > 0
        if not half.any():
            raise ValueError("navel_depth: the surface has no vertex on one side of its mean")
        hs = sign * h[half]
        depths.append(float(hs.max() - hs[np.argmin(radial[half])]))
    return 0.5 * (depths[0] + depths[1])
