"""Tests of skfgrow.mesh against analytic areas, topology invariants and hand-made meshes."""

import re

import numpy as np
import pytest

from skfgrow import mesh as M


def polygon_area(n_sides, radius):
    # Regular n-gon inscribed in a circle of the given radius (exact formula).
    return 0.5 * n_sides * radius ** 2 * np.sin(2.0 * np.pi / n_sides)


# ---------------------------------------------------------------- generators

@pytest.mark.parametrize("pattern", ["right", "left", "alternate", "crossed"])
@pytest.mark.parametrize("center", [True, False])
def test_rectangle_area_counts_orientation(pattern, center):
    nx, ny, lx, ly = 5, 3, 2.0, 0.7
    p, t = M.rectangle(nx, ny, lx, ly, pattern=pattern, center=center)
    M.validate_surface(p, t)
    per_square = 4 if pattern == "crossed" else 2
    assert t.shape == (per_square * nx * ny, 3)
    # Exact area lx*ly up to round-off (sum of m positive terms).
    assert M.triangle_areas(p, t).sum() == pytest.approx(lx * ly, rel=1e-13)
    np.testing.assert_allclose(M.triangle_normals(p, t), [[0, 0, 1]] * len(t), atol=1e-15)
    lo = [-lx / 2, -ly / 2] if center else [0.0, 0.0]
    np.testing.assert_allclose(p[:, :2].min(axis=0), lo, atol=1e-15)
    np.testing.assert_allclose(p[:, :2].max(axis=0) - p[:, :2].min(axis=0), [lx, ly], rtol=1e-15)
    assert M.euler_characteristic(t) == 1
    loops = M.boundary_loops(t)
    assert len(loops) == 1 and len(loops[0]) == 2 * (nx + ny)


def _has_edge(t, a, b):
    e, _ = M.edges(t)
    return np.any((e[:, 0] == min(a, b)) & (e[:, 1] == max(a, b)))


def test_rectangle_diagonal_patterns():
    # Square (0, 0) has corners 0, 1, nx+2, nx+1; square (1, 0) has 1, 2, nx+3, nx+2.
    nx = 2
    _, t = M.rectangle(nx, 1, pattern="right")
    assert _has_edge(t, 0, nx + 2) and _has_edge(t, 1, nx + 3)
    _, t = M.rectangle(nx, 1, pattern="left")
    assert _has_edge(t, 1, nx + 1) and _has_edge(t, 2, nx + 2)
    _, t = M.rectangle(nx, 1, pattern="alternate")
    assert _has_edge(t, 0, nx + 2) and _has_edge(t, 2, nx + 2)
    assert not _has_edge(t, 1, nx + 1) and not _has_edge(t, 1, nx + 3)


def test_rectangle_bad_arguments():
    with pytest.raises(ValueError, match="pattern"):
        M.rectangle(2, 2, pattern="diagonal")
    with pytest.raises(ValueError, match="nx"):
        M.rectangle(0, 2)
    with pytest.raises(ValueError, match="ly"):
        M.rectangle(2, 2, ly=-1.0)


def test_disk():
    radius, n = 1.5, 6
    p, t = M.disk(radius, n)
    M.validate_surface(p, t)
    assert p.shape == (1 + 3 * n * (n + 1), 3) and t.shape == (6 * n * n, 3)
    # Exact: the disk is the inscribed regular 6n-gon.
    assert M.triangle_areas(p, t).sum() == pytest.approx(polygon_area(6 * n, radius), rel=1e-13)
    assert M.triangle_normals(p, t)[:, 2].min() == pytest.approx(1.0, abs=1e-15)
    assert M.euler_characteristic(t) == 1
    loops = M.boundary_loops(t)
    assert len(loops) == 1 and len(loops[0]) == 6 * n
    # The outer loop runs counter-clockwise (positive shoelace area).
    x, y = p[loops[0], 0], p[loops[0], 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(
        polygon_area(6 * n, radius), rel=1e-13)
    np.testing.assert_allclose(np.linalg.norm(p[loops[0]], axis=1), radius, rtol=1e-15)
    assert M.triangle_quality(p, t).min() > 0.7


def test_icosphere_level4():
    r = 2.0
    p, t = M.icosphere(r, 4)
    M.validate_surface(p, t)
    assert t.shape == (5120, 3) and p.shape == (2562, 3)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), r, rtol=1e-14)
    assert M.euler_characteristic(t) == 2
    assert M.boundary_loops(t) == [] and not M.boundary_vertices(t).any()
    # Outward normals.
    centroids = p[t].mean(axis=1)
    assert np.all(np.sum(M.triangle_normals(p, t) * centroids, axis=1) > 0.99 * r)
    # Area bound: a flat triangle with circumradius rho inscribed in the sphere
    # lies at distance d0 = sqrt(r^2 - rho^2) from the centre; radial
    # projection scales area by at most r^2/d0^2, so
    # 0 < 1 - A_h / (4 pi r^2) <= max(rho)^2 / r^2.
    area = M.triangle_areas(p, t)
    L = M.edge_lengths(p, t)
    rho = L.prod(axis=1) / (4.0 * area)
    deficit = 1.0 - area.sum() / (4.0 * np.pi * r ** 2)
    assert 0.0 < deficit <= (rho.max() / r) ** 2
    # Measured 1.19e-3 at level 4 (O(h^2) convergence); guard the value.
    assert deficit == pytest.approx(1.19e-3, rel=0.01)
    # Level 5 reduces the deficit by ~4 (second order).
    p5, t5 = M.icosphere(r, 5)
    deficit5 = 1.0 - M.triangle_areas(p5, t5).sum() / (4.0 * np.pi * r ** 2)
    assert deficit / deficit5 == pytest.approx(4.0, rel=0.02)
    # Area-weighted vertex normals are exactly radial at the 12 symmetric
    # valence-5 vertices (rows 0..11) and O(h) close elsewhere (h ~ 0.07 r:
    # measured max angle 5.5e-3 rad).
    vn = M.vertex_normals(p, t)
    np.testing.assert_allclose(vn[:12], p[:12] / r, atol=1e-14)
    assert np.arccos(np.clip(np.sum(vn * p / r, axis=1), -1, 1)).max() < 1e-2


def test_open_cylinder():
    r, h, na, nz = 0.5, 2.0, 24, 7
    p, t = M.open_cylinder(r, h, na, nz)
    M.validate_surface(p, t)
    assert t.shape == (2 * na * nz, 3)
    # Lateral area of the inscribed prism, exact.
    exact = na * 2.0 * r * np.sin(np.pi / na) * h
    assert M.triangle_areas(p, t).sum() == pytest.approx(exact, rel=1e-13)
    assert M.euler_characteristic(t) == 0
    loops = M.boundary_loops(t)
    assert len(loops) == 2 and all(len(lp) == na for lp in loops)
    assert sorted(np.unique(p[lp, 2]).item() for lp in loops) == [0.0, h]
    n = M.triangle_normals(p, t)
    radial = p[t].mean(axis=1) * [1, 1, 0]
    radial /= np.linalg.norm(radial, axis=1)[:, None]
    assert np.sum(n * radial, axis=1).min() > 0.99
    assert np.abs(n[:, 2]).max() < 1e-14


def test_arc_strip():
    R, angle, width, na, nw = 2.0, 1.2, 0.8, 12, 4
    p, t = M.arc_strip(R, angle, width, na, nw)
    M.validate_surface(p, t)
    # Chord length per segment 2 R sin(angle / (2 na)), exact polygonal area.
    exact = width * na * 2.0 * R * np.sin(angle / (2 * na))
    assert M.triangle_areas(p, t).sum() == pytest.approx(exact, rel=1e-13)
    np.testing.assert_allclose(np.hypot(p[:, 0], p[:, 2]), R, rtol=1e-15)
    # End angles +-angle/2 about +z.
    a = np.arctan2(p[:, 0], p[:, 2])
    np.testing.assert_allclose([a.min(), a.max()], [-angle / 2, angle / 2], rtol=1e-14)
    # Normal points away from the arc centre (the y axis).
    c = p[t].mean(axis=1) * [1, 0, 1]
    c /= np.linalg.norm(c, axis=1)[:, None]
    assert np.sum(M.triangle_normals(p, t) * c, axis=1).min() > 0.999
    assert M.euler_characteristic(t) == 1 and len(M.boundary_loops(t)) == 1


def test_spherical_cap():
    R, theta, n = 1.3, 1.0, 10
    p, t = M.spherical_cap(R, theta, n)
    M.validate_surface(p, t)
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), R, rtol=1e-15)
    assert M.euler_characteristic(t) == 1
    loops = M.boundary_loops(t)
    assert len(loops) == 1 and len(loops[0]) == 6 * n
    np.testing.assert_allclose(np.arccos(p[loops[0], 2] / R), theta, rtol=1e-13)
    # Inscribed polyhedral cap: area below the exact 2 pi R^2 (1 - cos theta), O(h^2) close.
    exact = 2.0 * np.pi * R ** 2 * (1.0 - np.cos(theta))
    area = M.triangle_areas(p, t).sum()
    assert 0.0 < 1.0 - area / exact < 0.01
    assert np.all(np.sum(M.triangle_normals(p, t) * p[t].mean(axis=1), axis=1) > 0)
    with pytest.raises(ValueError, match="opening_angle"):
        M.spherical_cap(1.0, np.pi, 3)


# ---------------------------------------------------------------- topology

def test_edges_convention():
    # Unit square split along (0, 2): triangles (0,1,2), (0,2,3).
    t = np.array([[0, 1, 2], [0, 2, 3]])
    e, te = M.edges(t)
    np.testing.assert_array_equal(e, [[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]])
    # Edge j of a triangle joins local vertices j and (j+1)%3.
    for k in range(2):
        for j in range(3):
            assert set(e[te[k, j]]) == {t[k, j], t[k, (j + 1) % 3]}
    et = M.edge_triangles(t)
    np.testing.assert_array_equal(et, [[0, -1], [0, 1], [1, -1], [0, -1], [1, -1]])
    be = M.boundary_edges(t)
    assert sorted(map(tuple, be.tolist())) == [(0, 1), (1, 2), (2, 3), (3, 0)]
    np.testing.assert_array_equal(M.boundary_vertices(t, 5), [True] * 4 + [False])
    loops = M.boundary_loops(t)
    assert len(loops) == 1
    np.testing.assert_array_equal(loops[0], [0, 1, 2, 3])


def test_annulus_has_two_loops():
    # Disk with the central 6 triangles removed: an annulus, Euler 0.
    p, t = M.disk(1.0, 4)
    t = t[6:]
    assert M.euler_characteristic(t) == 0
    loops = M.boundary_loops(t)
    assert sorted(len(lp) for lp in loops) == [6, 24]


def test_edge_triangles_rejects_nonmanifold():
    t = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(ValueError, match=r"\(0, 1\)"):
        M.edge_triangles(t)


# ---------------------------------------------------------------- geometry

def test_quality_and_lengths():
    p = np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0], [0, 1, 0]], float)
    t = np.array([[0, 1, 2], [0, 1, 3]])
    q = M.triangle_quality(p, t)
    assert q[0] == pytest.approx(1.0, rel=1e-15)
    # Right isosceles with legs 1: 12 sqrt3 * 1/2 / (2 + sqrt2)^2.
    assert q[1] == pytest.approx(6 * np.sqrt(3) / (2 + np.sqrt(2)) ** 2, rel=1e-15)
    np.testing.assert_allclose(M.edge_lengths(p, t), [[1, 1, 1], [1, np.sqrt(2), 1]], rtol=1e-15)
    np.testing.assert_allclose(M.edge_lengths(p, np.array([[1, 3]])), [np.sqrt(2)], rtol=1e-15)
    np.testing.assert_allclose(M.triangle_areas(p, t), [np.sqrt(3) / 4, 0.5], rtol=1e-15)


def test_vertex_normals_area_weighted():
    # Two triangles folded at 90 degrees about the x axis; areas 1/2 and 1.
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 2]], float)
    t = np.array([[0, 1, 2], [0, 3, 1]])
    n = M.triangle_normals(p, t)
    np.testing.assert_allclose(n, [[0, 0, 1], [0, 1, 0]], atol=1e-15)
    expected = np.array([0.0, 1.0, 0.5]) / np.hypot(1.0, 0.5)   # 1*(0,1,0) + 0.5*(0,0,1)
    vn = M.vertex_normals(p, t)
    np.testing.assert_allclose(vn[0], expected, rtol=1e-15)
    np.testing.assert_allclose(vn[2], [0, 0, 1], atol=1e-15)


def test_perturb():
    p, t = M.rectangle(10, 8, 1.0, 0.8)
    amount = 0.02
    q = M.perturb(p, t, amount, seed=3)
    M.validate_surface(q, t)
    d = q - p
    b = M.boundary_vertices(t, len(p))
    assert np.all(d[b] == 0.0)
    assert np.all(d[:, 2] == 0.0)                        # in-plane
    length = np.linalg.norm(d, axis=1)
    assert length.max() <= amount and length[~b].min() > 0
    assert length[~b].max() > 0.8 * amount               # fills the disk (63 samples)
    np.testing.assert_array_equal(q, M.perturb(p, t, amount, seed=3))
    assert not np.array_equal(q, M.perturb(p, t, amount, seed=4))
    assert M.perturb(p, t, amount, keep_boundary=False)[b].tolist() != p[b].tolist()
    with pytest.raises(ValueError, match="invert triangle"):
        M.perturb(p, t, 0.2)


def test_perturb_curved_stays_tangent():
    p, t = M.spherical_cap(1.0, 1.0, 6)
    q = M.perturb(p, t, 0.01, seed=1)
    n = M.vertex_normals(p, t)
    assert np.abs(np.sum((q - p) * n, axis=1)).max() < 1e-15


# ---------------------------------------------------------------- validation

def _square():
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    t = np.array([[0, 1, 2], [0, 2, 3]])
    return p, t


def test_validate_accepts_unreferenced_vertex():
    p, t = _square()
    M.validate_surface(np.r_[p, [[5.0, 5.0, 5.0]]], t)


def test_validate_shapes_and_dtypes():
    p, t = _square()
    with pytest.raises(ValueError, match=r"sheet: points must have shape \(n, 3\)"):
        M.validate_surface(p[:, :2], t, name="sheet")
    with pytest.raises(ValueError, match="points must be floating"):
        M.validate_surface(p.astype(int), t)
    with pytest.raises(ValueError, match=r"triangles must have shape \(m, 3\)"):
        M.validate_surface(p, t[:, :2])
    with pytest.raises(ValueError, match="triangles must be integer"):
        M.validate_surface(p, t.astype(float))
    with pytest.raises(ValueError, match="no triangles"):
        M.validate_surface(p, t[:0])


def test_validate_nonfinite_vertex():
    p, t = _square()
    p[2, 1] = np.nan
    with pytest.raises(ValueError, match="vertex 2 has non-finite"):
        M.validate_surface(p, t)


def test_validate_index_out_of_range():
    p, t = _square()
    t[1, 2] = 4
    with pytest.raises(ValueError, match=r"triangle 1 has vertex indices .* outside \[0, 4\)"):
        M.validate_surface(p, t)
    t[1, 2] = -1
    with pytest.raises(ValueError, match="triangle 1 has vertex indices"):
        M.validate_surface(p, t)


def test_validate_repeated_vertex():
    p, t = _square()
    t[1] = [0, 3, 3]
    with pytest.raises(ValueError, match="triangle 1 repeats a vertex"):
        M.validate_surface(p, t)


def test_validate_degenerate():
    p, t = _square()
    p = np.r_[p, [[2.0, 0.0, 0.0]]]
    t = np.r_[t, [[0, 1, 4]]]               # collinear points 0, 1, 4
    with pytest.raises(ValueError, match="triangle 2 is degenerate"):
        M.validate_surface(p, t)


def test_validate_nonmanifold():
    p, t = _square()
    p = np.r_[p, [[0.5, 0.5, 1.0]]]
    t = np.r_[t, [[2, 0, 4]]]               # third triangle on edge 0-2
    with pytest.raises(ValueError, match="non-manifold edge between vertices 0 and 2"):
        M.validate_surface(p, t)


def test_validate_orientation():
    p, t = _square()
    t[1] = [0, 3, 2]                        # flipped: both triangles now traverse 2->0
    with pytest.raises(ValueError, match="triangles 0 and 1 both traverse edge"):
        M.validate_surface(p, t)


def test_validate_duplicate_face_either_way_round():
    # a face given twice: reversed, the pair passed every edge check (each edge
    # has two triangles traversing it oppositely: a closed two-triangle surface)
    # and the shell failed later with "front and back coincide"; the same way
    # round it was called a non-manifold edge
    p, t = _square()
    for twin in (t[0, ::-1], t[0]):
        with pytest.raises(ValueError, match=r"triangles 0 and 2 have the same three vertices"):
            M.validate_surface(p, np.r_[t, [twin]])


def test_pinched_vertices_finds_fans_that_share_no_edge():
    # oracle: constructed meshes.  A bowtie (two triangles at one vertex), two
    # closed tetrahedra sharing a vertex (two closed fans there: T == E_inner, so
    # counting alone would miss it) and a fan wrapped round its vertex twice are
    # pinched at that vertex only; a grid, a sphere and a disk are not
    bow = np.array([[0, 1, 2], [0, 3, 4]])
    assert M.pinched_vertices(bow).tolist() == [0]
    tet = np.array([[0, 2, 1], [0, 3, 2], [0, 1, 3], [1, 2, 3]])
    cones = np.r_[tet, np.where(tet == 0, 0, tet + 3)]
    assert M.pinched_vertices(cones).tolist() == [0]
    assert M.pinched_vertices(M.rectangle(6, 5)[1]).size == 0
    assert M.pinched_vertices(M.icosphere(1.0, 2)[1]).size == 0
    assert M.pinched_vertices(M.disk(1.0, 3)[1]).size == 0


def test_validate_orientation_large_mesh_names_triangles():
    p, t = M.icosphere(1.0, 3)
    M.validate_surface(p, t)
    t = t.copy()
    k = 777
    t[k] = t[k, ::-1]
    with pytest.raises(ValueError, match=r"triangles (\d+) and (\d+) both traverse") as info:
        M.validate_surface(p, t)
    a, b = map(int, re.search(r"triangles (\d+) and (\d+)", str(info.value)).groups())
    # One culprit is the flipped triangle, the other one of its edge neighbours.
    other = b if a == k else a
    assert k in (a, b) and len(set(t[k]) & set(t[other])) == 2


def test_triangle_patch_tiles_its_triangle():
    corners = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 1.0]])
    p, t = M.triangle_patch(corners, 5)
    assert (len(p), len(t)) == (21, 25)                       # (n+1)(n+2)/2, n^2
    whole = 0.5 * np.linalg.norm(np.cross(corners[1] - corners[0], corners[2] - corners[0]))
    assert M.triangle_areas(p, t).sum() == pytest.approx(whole, rel=1e-12)
    n = np.cross(corners[1] - corners[0], corners[2] - corners[0])
    assert np.allclose(M.triangle_normals(p, t), n / np.linalg.norm(n))
    assert np.allclose(M.triangle_areas(p, t), whole / 25)  # similar triangles
    M.validate_surface(p, t)
    with pytest.raises(ValueError, match="collinear"):
        M.triangle_patch([[0, 0, 0], [1, 0, 0], [2, 0, 0]], 2)
