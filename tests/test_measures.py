"""Tests of skfgrow.measures against analytic shapes (flat sheet, sphere, cap,
cylinder, saddle, bent sheet, ellipsoid) and exact identities (Gauss-Bonnet)."""

import json

import numpy as np
import pytest

from skfgrow import mesh as M
from skfgrow import measures as S


def tilted_flat_sheet():
    # Irregular flat sheet, rigidly rotated and shifted out of z = 0.
    p, t = M.rectangle(12, 9, 1.3, 1.0, pattern="alternate")
    p = M.perturb(p, t, 0.02, seed=4)
    rot = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0]
    return p @ rot.T + [0.3, -1.0, 2.0], t


def bend(rest, phi):
    """Square [-0.5, 0.5]^2 bent isometrically about an axis parallel to x into an
    arc of angle ``phi`` (radians, arc length 1); the edge y = -0.5 stays put and
    the sheet curls towards its front (+z)."""
    s = rest[:, 1] + 0.5
    r = 1.0 / phi
    return np.c_[rest[:, 0], r * np.sin(phi * s) - 0.5, r * (1.0 - np.cos(phi * s))]


def cylinder_on_surface(radius, perturbed):
    p, t = M.open_cylinder(radius, 3.0, 48, 24)
    if perturbed:
        # Tangential jitter, then back onto the cylinder: irregular but exact surface.
        p = M.perturb(p, t, 0.03, seed=3)
        p[:, :2] *= radius / np.hypot(p[:, 0], p[:, 1])[:, None]
    return p, t


# ------------------------------------------------------------------ flat sheet

def test_flat_sheet_has_zero_height_and_curvature():
    p, t = tilted_flat_sheet()
    interior = ~M.boundary_vertices(t, len(p))
    # Oracle: a plane has no height and no curvature; tolerances are round-off.
    assert S.height_ratio(p, t) < 1e-12
    defect, on_b = S.angle_defect(p, t)
    assert np.array_equal(on_b, ~interior)
    assert np.abs(defect[interior]).max() < 1e-12
    # Boundary turning of a polygon = 2 pi (Gauss-Bonnet with chi = 1).
    assert abs(defect[on_b].sum() - 2 * np.pi) < 1e-12
    H = S.mean_curvature(p, t)
    assert np.isnan(H[~interior]).all()
    assert np.abs(H[interior]).max() < 1e-12
    assert abs(S.directional_curvature(p, t, [1.0, 0.2, 0.0])) < 1e-12
    rest, _ = M.rectangle(12, 9, 1.3, 1.0, pattern="alternate")
    assert S.rolled_angle(p, t, rest, line_value=0.0) < 1e-9


# ------------------------------------------------------------------ Gaussian curvature

@pytest.mark.parametrize("theta", [0.6, 1.0, 2.0])
def test_cap_gauss_bonnet_and_interior_curvature(theta):
    R, n = 2.0, 20
    p, t = M.spherical_cap(R, theta, n)
    defect, on_b = S.angle_defect(p, t)
    # Discrete Gauss-Bonnet (Meyer et al. 2002): interior defects + boundary
    # turning = 2 pi chi = 2 pi exactly, to round-off.
    assert abs(defect.sum() - 2 * np.pi) < 1e-11
    # Smooth Gauss-Bonnet: the interior defects integrate K = 1/R^2 over the
    # dual cells of the interior vertices (2 %, the task's tolerance).
    A = S.vertex_areas(p, t)
    assert S.integrated_gaussian_curvature(p, t) == pytest.approx(A[~on_b].sum() / R**2, rel=0.02)
    # Centre region chosen on the rest layout (the flat disk of the same topology).
    rest, _ = M.disk(1.0, n)
    centre = S.centre_region(rest, 0.5)
    assert 0 < centre.sum() < len(p) // 2
    assert S.integrated_gaussian_curvature(p, t, centre) == pytest.approx(
        A[centre].sum() / R**2, rel=0.02)


def test_cap_height_ratio():
    R, theta = 2.0, 1.0
    p, t = M.spherical_cap(R, theta, 20)
    h, L = R * (1 - np.cos(theta)), 2 * R * np.sin(theta)
    # Oracle: cap height over its base diameter (1 % tolerance; the 120-gon's
    # smallest width differs from L by 3e-4 relative).
    assert S.height_ratio(p, t) == pytest.approx(h / L, rel=0.01)
    assert S.height_ratio(p, t, size=L) == pytest.approx(h / L, rel=1e-12)


def test_closed_sphere_total_defect_is_4pi():
    p, t = M.icosphere(1.5, 4)
    defect, on_b = S.angle_defect(p, t)
    assert not on_b.any()
    # Gauss-Bonnet, chi = 2.
    assert abs(defect.sum() - 4 * np.pi) < 1e-10
    assert S.integrated_gaussian_curvature(p, t) == pytest.approx(4 * np.pi, abs=1e-10)


def test_saddle_negative_gaussian_curvature():
    a = 0.5
    p, t = M.rectangle(40, 40, pattern="alternate")
    p = M.perturb(p, t, 0.006, seed=1)
    rest = p.copy()
    p[:, 2] = a * (p[:, 0] ** 2 - p[:, 1] ** 2)
    centre = S.centre_region(rest, 0.3)              # r <= 0.15
    A = S.vertex_areas(p, t)
    total = S.integrated_gaussian_curvature(p, t, centre)
    # K(0) = -4 a^2 for z = a (x^2 - y^2) (task tolerance 5 %).
    assert total / A[centre].sum() == pytest.approx(-4 * a**2, rel=0.05)
    # Sharper: exact K = -4a^2 / (1 + 4a^2 r^2)^2 integrated with the vertex areas.
    r2 = rest[:, 0] ** 2 + rest[:, 1] ** 2
    exact = np.sum((-4 * a**2 / (1 + 4 * a**2 * r2) ** 2 * A)[centre])
    assert total == pytest.approx(exact, rel=0.01)
    # Principal curvatures at the origin: the surface rises towards its +z
    # normal along x (kappa = -2a in the module's sign convention) and falls
    # away along y (+2a); 5 %.
    assert S.directional_curvature(p, t, [1, 0, 0], centre) == pytest.approx(-2 * a, rel=0.05)
    assert S.directional_curvature(p, t, [0, 1, 0], centre) == pytest.approx(2 * a, rel=0.05)
    summary = S.shape_summary(p, t, rest, kind="sheet", centre_fraction=0.3)
    assert summary["gaussian_curvature_centre"] == pytest.approx(total, rel=1e-12)
    assert summary["gaussian_curvature_centre"] < 0


# ------------------------------------------------------------------ mean curvature

def test_sphere_mean_curvature():
    R = 1.5
    p, t = M.icosphere(R, 4)
    H = S.mean_curvature(p, t)
    # H = 1/R for outward normals, every vertex within 1 % (task tolerance).
    assert np.abs(H * R - 1).max() < 0.01
    # Per-face shape operator with Max normals: trace/2 = 1/R, any direction 1/R.
    Sh = S.shape_operators(p, t)
    assert np.abs(np.trace(Sh, axis1=1, axis2=2) * R / 2 - 1).max() < 0.01
    k = S.face_normal_curvature(p, t, [0.3, -1.0, 0.5])
    assert np.abs(k[np.isfinite(k)] * R - 1).max() < 0.01


@pytest.mark.parametrize("perturbed", [False, True])
def test_cylinder_mean_and_directional_curvature(perturbed):
    R = 1.5
    p, t = cylinder_on_surface(R, perturbed)
    middle = (p[:, 2] > 0.5) & (p[:, 2] < 2.5)
    H = S.mean_curvature(p, t)
    A = S.vertex_areas(p, t)
    if not perturbed:   # pointwise on the structured mesh, 1 %
        assert np.abs(H[middle] * 2 * R - 1).max() < 0.01
    # Area-weighted mean over the middle band, 2 % (cotangent curvature is
    # only consistent in the mean on irregular meshes).
    assert np.sum((H * A)[middle]) / A[middle].sum() == pytest.approx(1 / (2 * R), rel=0.02)
    centroid = p[t].mean(axis=1)
    e_phi = np.c_[-centroid[:, 1], centroid[:, 0], np.zeros(len(t))]
    # Normal curvature 1/R around, 0 along the axis (2 % of 1/R).
    assert S.directional_curvature(p, t, e_phi, middle) == pytest.approx(1 / R, rel=0.02)
    assert abs(S.directional_curvature(p, t, [0, 0, 1.0], middle)) < 0.02 / R


def test_directional_curvature_with_rest_directions():
    # Arc strip (outward normals) and its unrolled rest layout share the grid:
    # rest x runs around the arc, rest y along the straight generator.
    R, angle, width = 1.2, 2.5, 2.0
    p, t = M.arc_strip(R, angle, width, 40, 20)
    rest, _ = M.rectangle(40, 20, R * angle, width)
    middle = S.centre_region(rest, 0.6)
    across = S.directional_curvature(p, t, [1, 0, 0], middle, rest_points=rest)
    along = S.directional_curvature(p, t, [0, 1, 0], middle, rest_points=rest)
    assert across == pytest.approx(1 / R, rel=0.02)
    assert abs(along) < 0.02 / R
    s = S.shape_summary(p, t, rest, kind="strip", centre_fraction=0.6, strip_axis=0)
    # strip_axis=0 declares rest x "along": the two values swap.
    assert s["curvature_along_centre"] == pytest.approx(across, rel=1e-12)
    assert s["curvature_across_centre"] == pytest.approx(along, abs=1e-12)
    s = S.shape_summary(p, t, rest, kind="strip", centre_fraction=0.6, strip_axis=1)
    assert abs(s["curvature_across_centre"]) >= 3 * abs(s["curvature_along_centre"])


# ------------------------------------------------------------------ rolled angle

@pytest.mark.parametrize("degrees", [90.0, 270.0, 400.0])
@pytest.mark.parametrize("pattern", ["right", "crossed"])
def test_rolled_angle_of_exact_arc(degrees, pattern):
    rest, t = M.rectangle(20, 20, pattern=pattern)
    w = bend(rest, np.radians(degrees))
    # Structured grid: interior vertex normals are exact, the end extrapolation
    # recovers the half element at each edge -> round-off.
    assert S.rolled_angle(w, t, rest, validate=False) == pytest.approx(degrees, rel=1e-9)
    # Curling towards the front normal counts negative when signed.
    assert S.rolled_angle(w, t, rest, signed=True, validate=False) == pytest.approx(
        -degrees, rel=1e-9)
    # Irregular rest mesh: 1 % (the task's tolerance).
    rest_p = M.perturb(rest, t, 0.012, seed=5)
    w = bend(rest_p, np.radians(degrees))
    assert S.rolled_angle(w, t, rest_p, validate=False) == pytest.approx(degrees, rel=0.01)
    s = S.shape_summary(w, t, rest_p, kind="curl")
    assert s["rolled_angle_deg"] == pytest.approx(degrees, rel=0.01)


def test_rolled_angle_explicit_path_matches_centreline():
    rest, t = M.rectangle(20, 20)
    w = bend(rest, np.radians(200.0))
    path = S.centreline(rest, triangles=t)
    assert np.allclose(rest[path, 0], 0.0) and np.all(np.diff(rest[path, 1]) > 0)
    assert S.rolled_angle(w, t, path=path) == pytest.approx(200.0, rel=1e-9)


# ------------------------------------------------------------------ closed surfaces

def test_principal_axes_ratio():
    p, t = M.icosphere(0.5, 3)
    # Icosahedral symmetry makes every second-moment tensor isotropic.
    assert S.principal_axes_ratio(p) < 1e-12
    assert S.principal_axes_ratio(p, t) < 1e-12
    q = p * [1.5, 1.0, 0.8]
    # Scaling scales the point covariance exactly: ratio a/c - 1.
    assert S.principal_axes_ratio(q) == pytest.approx(1.5 / 0.8 - 1, rel=1e-12)
    # Surface version against an independent oracle: the edge-midpoint rule,
    # exact for quadratics on each triangle.
    P = q[t]
    A = M.triangle_areas(q, t)
    mids = 0.5 * (P + np.roll(P, -1, axis=1))
    first = np.einsum("m,mkd->d", A, mids) / 3 / A.sum()
    second = np.einsum("m,mki,mkj->ij", A, mids, mids) / 3 / A.sum()
    var = np.linalg.eigvalsh(second - np.outer(first, first))
    assert S.principal_axes_ratio(q, t) == pytest.approx(np.sqrt(var[-1] / var[0]) - 1, rel=1e-10)
    s = S.shape_summary(q, t, p, kind="closed")
    assert s["principal_axes_ratio"] == pytest.approx(S.principal_axes_ratio(q, t), rel=1e-12)
    assert s["gaussian_curvature_total"] == pytest.approx(4 * np.pi, abs=1e-10)


# ------------------------------------------------------------------ regions and sizes

def test_regions_on_rest_layout():
    p, t = M.rectangle(24, 24, pattern="alternate")
    rest = M.perturb(p, t, 0.01, seed=8)
    centre = S.centre_region(rest, 0.5)          # size 1 -> radius 0.25
    r = np.linalg.norm(rest - rest.mean(axis=0), axis=1)
    assert np.array_equal(centre, r <= 0.25)
    band = S.boundary_region(rest, t, 0.2)       # width 0.1 from the square's edges
    # Oracle: distance to the boundary of the square (its boundary vertices are unperturbed).
    dist = np.minimum(0.5 - np.abs(rest[:, 0]), 0.5 - np.abs(rest[:, 1]))
    assert np.array_equal(band, dist <= 0.1 + 1e-12)
    assert S.sheet_size(rest) == pytest.approx(1.0, rel=1e-12)
    assert S.sheet_size(*M.rectangle(5, 20, 1.0, 4.0)) == pytest.approx(1.0, rel=1e-12)
    # Regular 60-gon: smallest width 2 R cos(pi / 60).
    assert S.sheet_size(*M.disk(1.0, 10)) == pytest.approx(2 * np.cos(np.pi / 60), rel=1e-12)
    assert not S.boundary_region(*M.icosphere(1.0, 1), 0.2).any()


def test_shape_summary_of_a_dome_is_json_and_consistent():
    p, t = M.rectangle(24, 24, pattern="alternate")
    rest = p.copy()
    h = 0.1
    p[:, 2] = h * np.exp(-8 * (p[:, 0] ** 2 + p[:, 1] ** 2))
    s = S.shape_summary(p, t, rest)
    text = json.dumps(s, allow_nan=False)              # strict JSON
    assert json.loads(text) == s
    assert s["gaussian_curvature_centre"] > 0 and s["mean_curvature_centre"] > 0
    assert s["height_ratio"] == pytest.approx(S.height_ratio(p, t), rel=1e-12)
    # By symmetry the boundary plane is horizontal: height = apex - corner
    # = h (1 - e^-4); the size is the side, 1.
    assert s["size"] == pytest.approx(1.0, rel=1e-12)
    assert s["height"] == pytest.approx(h * (1 - np.exp(-4)), rel=1e-9)
    assert s["gaussian_curvature_total"] + s["boundary_turning"] == pytest.approx(2 * np.pi,
                                                                                abs=1e-11)


# ------------------------------------------------------------------ errors

def test_bad_input_is_named():
    p, t = M.rectangle(4, 4)
    with pytest.raises(ValueError, match="region_mask"):
        S.integrated_gaussian_curvature(p, t, np.ones(3, bool))
    with pytest.raises(ValueError, match="kind"):
        S.shape_summary(p, t, p, kind="bulge")
    with pytest.raises(ValueError, match="rest_points"):
        S.shape_summary(p, t, p[:-1])
    with pytest.raises(ValueError, match="fraction"):
        S.centre_region(p, -1.0)
    with pytest.raises(ValueError, match="mask selects no triangle"):
        S.directional_curvature(p, t, [1, 0, 0], np.zeros(len(p), bool))
    with pytest.raises(ValueError, match="interior vertices"):
        S.rolled_angle(p, t, path=np.array([0, 1, 2]))
    with pytest.raises(ValueError, match="direction"):
        S.face_normal_curvature(p, t, [1.0, 0.0])
    with pytest.raises(ValueError, match="triangle 0"):
        S.angle_defect(p, np.r_[[[0, 0, 1]], t])


# ---------------------------------------------------------------------------
# ripples along a grown edge (ripple cascade, issue 4)
# ---------------------------------------------------------------------------

def test_count_extrema_of_a_sine_and_its_noise():
    from skfgrow.measures import count_extrema
    x = np.linspace(0.0, 1.0, 401)
    # sin(2 pi k x) on [0, 1] has 2k interior turning points (k maxima, k minima)
    for k in (1, 3, 7):
        assert count_extrema(np.sin(2 * np.pi * k * x), 0.05) == 2 * k
    # noise below the hysteresis never counts; above it, it does
    rng = np.random.default_rng(0)
    noisy = np.sin(2 * np.pi * 3 * x) + 0.01 * rng.standard_normal(len(x))
    assert count_extrema(noisy, 0.05) == 6
    assert count_extrema(noisy, 0.0) > 6
    # a second generation: small ripples on big ones add turning points
    cascade = np.sin(2 * np.pi * 2 * x) + 0.2 * np.sin(2 * np.pi * 20 * x)
    assert count_extrema(cascade, 0.05) > 2 * count_extrema(np.sin(2 * np.pi * 2 * x), 0.05)
    with pytest.raises(ValueError, match="threshold"):
        count_extrema(x, -1.0)


def test_edge_ripples_on_a_rippled_edge():
    from skfgrow.measures import edge_ripples
    p, t = M.rectangle(64, 8, 2.0, 1.0)
    rest = p.copy()
    grown = p.copy()
    # 5 full waves along the edge y = -0.5, decaying into the sheet: 10 turning points
    decay = np.exp(-(p[:, 1] + 0.5) / 0.1)
    grown[:, 2] = 0.03 * np.sin(2 * np.pi * 5 * (p[:, 0] + 1.0) / 2.0) * decay
    count, height = edge_ripples(grown, t, rest, line_axis=1, line_value=-0.5, path_axis=0)
    assert count == 10
    assert height == pytest.approx(0.06, rel=0.01)
    # an absolute hysteresis: ripples 6 cm tall count at 1 cm, not at 7 cm
    edge = dict(line_axis=1, line_value=-0.5, path_axis=0)
    assert edge_ripples(grown, t, rest, threshold=0.01, **edge)[0] == 10
    assert edge_ripples(grown, t, rest, threshold=0.07, **edge)[0] == 0
    # a flat edge has no ripples
    assert edge_ripples(p, t, rest, line_axis=1, line_value=-0.5, path_axis=0) == (0, 0.0)
    with pytest.raises(ValueError, match="boundary vertices"):
        edge_ripples(grown, t, rest, line_axis=1, line_value=0.123, path_axis=0)


def test_ripple_generations_from_a_history():
    from skfgrow.measures import ripple_generations
    history = [{"time": 0.0, "step": 0, "edge_extrema": 0, "edge_height": 0.0},
               {"time": 0.5, "step": 50, "edge_extrema": 9, "edge_height": 0.001},
               {"time": 1.0, "step": 100, "edge_extrema": 13, "edge_height": 0.03},
               {"time": 2.0, "step": 200, "edge_extrema": 30, "edge_height": 0.2}]
    g = ripple_generations(history, buckle_height=0.01)
    assert (g["buckling_time"], g["extrema_at_buckling"], g["extrema_final"]) == (1.0, 13, 30)
    assert g["ratio"] == pytest.approx(30 / 13)
    with pytest.raises(ValueError, match="never"):
        ripple_generations(history, buckle_height=1.0)


# ------------------------------------------------------------------ resolution

def test_bend_angles_of_a_faceted_cylinder_are_its_facet_angle():
    # an open cylinder of N facets: adjacent facets meet at exactly 360 / N deg along the
    # generators; the diagonals (inside one planar facet) and the ring edges bend by 0
    from skfgrow.measures import bend_angles, face_bend_angles
    for n_around in (8, 24):
        p, t = M.open_cylinder(1.0, 2.0, n_around, 5)
        a = bend_angles(p, t)
        # interior edges: 4 inner rings, 5 rows of generators and 5 of diagonals, N each
        assert len(a) == 14 * n_around
        facet = 360.0 / n_around
        assert a.max() == pytest.approx(facet, abs=1e-9)
        assert np.all((np.abs(a) < 1e-9) | (np.abs(a - facet) < 1e-9))
        assert np.count_nonzero(np.abs(a - facet) < 1e-9) == 5 * n_around   # the generator edges
        # per face: each triangle of a quad has one of the quad's sides (a generator) as an
        # edge, so every face's largest bend is the facet angle
        assert np.allclose(face_bend_angles(p, t), facet, atol=1e-9)


def test_mesh_resolution_reads_a_leaning_director_and_a_crumpled_sheet():
    from skfgrow.embedding import rest_geometry
    from skfgrow.measures import UNRESOLVED_BEND_DEG, mesh_resolution, resolution_warnings
    from skfgrow.shell.inversion import TILT_LIMIT_DEG, InvertedWedgeError
    p, t = M.rectangle(8, 8, 1.0, 1.0)
    d = np.tile([0.0, 0.0, 0.01], (len(p), 1))
    flat = mesh_resolution(p + 0.5 * d, p - 0.5 * d, t)
    assert flat["bend_angle_max_deg"] == 0.0 and flat["director_tilt_max_deg"] == pytest.approx(0, abs=1e-6)
    assert flat["tilted_elements"] == 0 and resolution_warnings(flat) == []
    # one director tilted by 70 deg about x: it leans 70 deg from each of its elements'
    # normals (all +z), the others 0; every element at that vertex counts as tilted
    v = 40
    theta = np.radians(70.0)
    d2 = d.copy()
    d2[v] = 0.01 * np.array([0.0, np.sin(theta), np.cos(theta)])
    r = mesh_resolution(p + 0.5 * d2, p - 0.5 * d2, t)
    assert r["director_tilt_max_deg"] == pytest.approx(70.0, abs=1e-9)
    assert r["tilted_elements"] == np.count_nonzero((t == v).any(axis=1)) == 6
    assert 70.0 > TILT_LIMIT_DEG
    (warning,) = resolution_warnings(r)
    assert "6 element(s)" in warning and "up to 70" in warning
    assert r["inside_out_elements"] == 0
    # past 90 deg the wedge is inside out at that corner (director . normal < 0), yet its
    # Jacobian is still positive at the integration points where the element and the run's
    # inversion check evaluate it (for 100 deg: 2/3 cos 100 + 1/3 > 0 at the worst point):
    # the check passes and the resolution says so instead
    theta = np.radians(100.0)
    d2[v] = 0.01 * np.array([0.0, np.sin(theta), np.cos(theta)])
    front, back = p + 0.5 * d2, p - 0.5 * d2
    rest_geometry(np.stack([front, back]), t)                 # no InvertedWedgeError
    r = mesh_resolution(front, back, t)
    assert r["inside_out_elements"] == r["tilted_elements"] == 6
    tilted, inside_out = resolution_warnings(r)
    assert "6 element(s) have a director past 90 deg" in inside_out and "integration points" in inside_out
    # at 150 deg the integration points see it too: the check raises
    theta = np.radians(150.0)
    d2[v] = 0.01 * np.array([0.0, np.sin(theta), np.cos(theta)])
    with pytest.raises(InvertedWedgeError):
        rest_geometry(np.stack([p + 0.5 * d2, p - 0.5 * d2]), t)
    # a sheet crumpled at the element scale (vertices raised at random by up to half an
    # edge): most edges bend by far more than the limit -> "under-resolved"
    q = p.copy()
    q[:, 2] = 0.5 / 8 * np.random.default_rng(0).random(len(p))
    nrm = M.vertex_normals(q, t) * 0.01
    c = mesh_resolution(q + 0.5 * nrm, q - 0.5 * nrm, t)
    assert c["bend_angle_median_deg"] > UNRESOLVED_BEND_DEG
    assert any(w.startswith("under-resolved") for w in resolution_warnings(c))


def test_resolution_warnings_are_told_from_the_runs_other_warnings():
    # the case pages list the resolution check's warnings in the present wording and
    # the run's other warnings as printed; a warning sorted into the wrong list would
    # vanish from its page or appear twice.  All three kinds, and the tilt warning's
    # wording before 2026-12-25 (in summaries written then), against a warning of each
    # other check a run prints
    from skfgrow.measures import is_resolution_warning, resolution_warnings
    crumpled = {"bend_angle_median_deg": 90.0, "tilted_elements": 3, "director_tilt_max_deg": 100.0,
                "inside_out_elements": 1}
    ours = resolution_warnings(crumpled)
    assert len(ours) == 3 and all(is_resolution_warning(w) for w in ours)
    assert is_resolution_warning("308 element(s) have a director leaning more than 60 deg from their "
                                 "normal (up to 109; a wedge inverts near 90): there the shape bends")
    others = ["under-resolved source: the dose of morphogen 'growth' changes by +12.3 % when every "
              "triangle is split in four (more than 5 %)",
              "remeshing changed the amount of morphogen 'growth' on the sheet by -10.45 % in one remesh",
              "this case needs the cholmod solver to finish as documented"]
    assert not any(is_resolution_warning(w) for w in others)


def test_the_centre_region_stays_put_on_a_mesh_refined_on_one_side():
    # oracle: the unit square's area centroid is its centre however it is meshed.  Its
    # right half split in four twice (16x the triangles there) pulls the mean of the
    # vertices 0.21 to the right; with the triangles the region is the disk about the
    # centre, without them it is not (negative control).  On a symmetric grid, where
    # the two centres agree but for round-off, the region is the mean's as before
    # (the 20-square grid has 12 vertices on the circle r = 0.25 exactly).
    p, t = M.rectangle(8, 8, 1.0, 1.0)
    right = p[t].mean(axis=1)[:, 0] > 0
    fine_p, fine_t = p, t[right]
    for _ in range(2):
        fine_p, fine_t = M.refine_uniform(fine_p, fine_t)[:2]
    # the coarse left half and the refined right half meet at x = 0 in hanging
    # nodes: enough for a centroid (nothing is solved on it)
    q = np.vstack([p, fine_p])
    tri = np.vstack([t[~right], fine_t + len(p)])
    used = np.unique(tri)
    q, tri = q[used], np.searchsorted(used, tri)
    assert q.mean(axis=0)[0] > 0.1
    disk = np.linalg.norm(q[:, :2], axis=1) <= 0.25
    np.testing.assert_array_equal(S.centre_region(q, 0.5, triangles=tri), disk)
    assert np.sum(S.centre_region(q, 0.5) != disk) > 10

    g, gt = M.rectangle(20, 20, 1.0, 1.0)
    assert np.isclose(np.linalg.norm(g[:, :2], axis=1), 0.25, rtol=0, atol=1e-12).sum() == 12
    np.testing.assert_array_equal(S.centre_region(g, 0.5, triangles=gt), S.centre_region(g, 0.5))
