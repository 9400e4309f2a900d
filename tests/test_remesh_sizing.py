"""Mesh analysis of skfgrow.remesh (thesis 3.8.1) against analytic sizing fields."""

import numpy as np
import pytest

from skfgrow import mesh as M
from skfgrow.remesh import MeshFields, RemeshConfig, analyse
from skfgrow.remesh.sizing import clamp_metric, edge_sizes, face_frames, face_metric


def make_fields(p, t, world=None, plastic=None, velocity=None, back_offset=0.01):
    world = p.copy() if world is None else world
    normal = M.vertex_normals(p, t)
    vertex = {"rest_front": p, "rest_back": p - back_offset * normal,
              "world_front": world, "world_back": world - back_offset * normal}
    if velocity is not None:
        vertex["velocity_front"] = velocity
    fp = {} if plastic is None else {"plastic": plastic}
    return MeshFields(t, vertex, {}, fp)


def uniform_plastic(m, eps):
    return np.broadcast_to(np.asarray(eps, float), (m, 9, 3, 3)).copy()


def eig2(M2):
    return np.linalg.eigvalsh(0.5 * (M2 + np.swapaxes(M2, 1, 2)))


BIG = dict(size_min=1e-6, size_max=1e6)     # clamp bounds that never bind


def test_curvature_metric_of_cylinder_is_one_over_radius_squared():
    # Open cylinder, radius R: the unit normal turns by |du| / R along the
    # circumference and not at all along the axis, so M_crv has eigenvalues
    # (0, 1/R^2) (thesis eq. 3.16). On the inscribed polygon the vertex normals of
    # interior rings are exactly radial and the chord/angle ratio makes the P1
    # gradient exactly 1/R: tolerance 1e-10.
    R, dn = 0.7, 0.2
    p, t = M.open_cylinder(R, 2.0, 24, 8)
    cfg = RemeshConfig(refine_angle=dn, refine_plastic=None, **BIG)
    Mf = face_metric(make_fields(p, t), cfg)
    ring = np.round(p[:, 2] / (2.0 / 8)).astype(int)
    inner = np.all((ring[t] > 0) & (ring[t] < 8), axis=1)
    lam = eig2(Mf[inner]) * dn ** 2
    assert inner.sum() > 200
    np.testing.assert_allclose(lam[:, 0], 0.0, atol=1e-10)
    np.testing.assert_allclose(lam[:, 1], 1.0 / R ** 2, rtol=1e-10)


def test_curvature_metric_uses_world_normals_by_default():
    # A flat rest sheet bent in the world onto a cylinder of radius R (x -> arc):
    # curvature_from="world" sees 1/R^2 (along x), "rest" sees nothing.
    R = 2.0
    p, t = M.rectangle(20, 10, 1.0, 0.5, pattern="alternate")
    a = p[:, 0] / R
    world = np.c_[R * np.sin(a), p[:, 1], R * np.cos(a) - R]
    f = make_fields(p, t, world=world)
    lam_w = eig2(face_metric(f, RemeshConfig(refine_plastic=None, refine_angle=1.0, **BIG)))
    lam_r = eig2(face_metric(f, RemeshConfig(refine_plastic=None, refine_angle=1.0,
                                             curvature_from="rest", **BIG)))
    np.testing.assert_allclose(lam_r, 0.0, atol=1e-20)
    # faces away from the bent ends (whose vertex normals see one side only):
    # max eigenvalue 1/R^2 to 1 % (chord vs arc of the discrete bend)
    inner = np.all(np.abs(p[t, 0]) < 0.5 - 1e-9, axis=1)
    np.testing.assert_allclose(lam_w[inner, 1], 1.0 / R ** 2, rtol=1e-2)
    np.testing.assert_allclose(lam_w[:, 0], 0.0, atol=1e-6)


def test_velocity_metric_of_linear_shear_field():
    # v = (c y, 0, 0): grad v = c e_x (x) e_y, so M_vel = c^2 e_y e_y^T / dv^2 exactly
    # for P1 (thesis 3.8.1.2), on a randomly perturbed mesh.
    c, dv = 3.0, 0.5
    p, t = M.rectangle(8, 8, pattern="right")
    p = M.perturb(p, t, 0.03, seed=3)
    v = np.c_[c * p[:, 1], np.zeros(len(p)), np.zeros(len(p))]
    cfg = RemeshConfig(refine_angle=None, refine_plastic=None, refine_velocity=dv, **BIG)
    f = make_fields(p, t, velocity=v)
    U, Dinv, _, _ = face_frames(p, t)
    S = U @ face_metric(f, cfg) @ np.swapaxes(U, 1, 2)       # 3D tangent tensors
    expect = np.zeros((3, 3))
    expect[1, 1] = c ** 2 / dv ** 2
    np.testing.assert_allclose(S, np.broadcast_to(expect, S.shape), atol=1e-10)


@pytest.mark.parametrize("mode", ["spectral", "elementwise"])
def test_plastic_metric_of_uniform_strain(mode):
    # eps = diag(e1, e2, e3) in a flat sheet: P^T P = diag(e1^2, e2^2, e3^2), so the
    # in-plane metric is diag(e1^2, e2^2) / s_max^2 in both modes (thesis 3.8.1.3).
    e1, e2, e3, s = 0.3, -0.1, 0.5, 0.5
    p, t = M.rectangle(4, 4, pattern="crossed")
    pl = uniform_plastic(len(t), np.diag([e1, e2, e3]))
    cfg = RemeshConfig(refine_angle=None, refine_plastic=s, strain_abs=mode, **BIG)
    U, _, _, _ = face_frames(p, t)
    S = U @ face_metric(make_fields(p, t, plastic=pl), cfg) @ np.swapaxes(U, 1, 2)
    np.testing.assert_allclose(S, np.broadcast_to(np.diag([e1 ** 2, e2 ** 2, 0]) / s ** 2, S.shape),
                               atol=1e-12)


def test_spectral_plastic_metric_is_rotation_invariant_but_elementwise_is_not():
    # Rotate sheet and strain by the same rotation Q: the spectral metric's
    # eigenvalues are unchanged (to 1e-12); the literal element-wise abs (global
    # axes) changes them for a sheared strain, which is why it is not the default.
    p, t = M.rectangle(3, 3, pattern="alternate")
    eps = np.array([[0.2, 0.15, 0.0], [0.15, -0.1, 0.0], [0.0, 0.0, 0.05]])
    ang = 0.7
    Q = np.array([[np.cos(ang), -np.sin(ang), 0], [np.sin(ang), np.cos(ang), 0], [0, 0, 1]])
    lam = {}
    for mode in ("spectral", "elementwise"):
        cfg = RemeshConfig(refine_angle=None, strain_abs=mode, **BIG)
        a = eig2(face_metric(make_fields(p, t, plastic=uniform_plastic(len(t), eps)), cfg))
        b = eig2(face_metric(make_fields(p @ Q.T, t, plastic=uniform_plastic(len(t), Q @ eps @ Q.T)), cfg))
        lam[mode] = (a, b)
    np.testing.assert_allclose(lam["spectral"][0], lam["spectral"][1], atol=1e-12)
    assert np.max(np.abs(lam["elementwise"][0] - lam["elementwise"][1])) > 1e-3


def test_elastic_metric_of_uniform_stretch():
    # world = lam * rest: Green strain E = (lam^2 - 1)/2 I, M = E^2 / s_el^2.
    lam, s_el = 1.2, 0.1
    p, t = M.rectangle(5, 5, pattern="right")
    p = M.perturb(p, t, 0.02, seed=1)
    cfg = RemeshConfig(refine_angle=None, refine_plastic=None, refine_elastic=s_el, **BIG)
    Mf = face_metric(make_fields(p, t, world=lam * p), cfg)
    E = 0.5 * (lam ** 2 - 1.0)
    np.testing.assert_allclose(Mf, np.broadcast_to(np.eye(2) * E ** 2 / s_el ** 2, Mf.shape),
                               rtol=1e-10, atol=1e-10)


def test_clamp_bounds_eigenvalues_and_aspect():
    # Eigenvalues clamped to [size_max^-2, size_min^-2], then lam_min >= aspect^2 lam_max
    # (thesis 3.8.1.6); eigenvectors kept.
    cfg = RemeshConfig(size_min=0.1, size_max=1.0, aspect_min=0.5)
    rng = np.random.default_rng(2)
    A = rng.normal(size=(200, 2, 2)) * 30
    Mraw = A @ np.swapaxes(A, 1, 2)
    Mc = clamp_metric(Mraw, cfg)
    lam = eig2(Mc)
    assert lam.min() >= 1.0 - 1e-9 and lam.max() <= 100.0 * (1 + 1e-12)
    assert np.all(lam[:, 0] >= 0.25 * lam[:, 1] * (1 - 1e-12))
    # a metric already inside the bounds is unchanged
    inside = np.array([[[4.0, 1.0], [1.0, 5.0]]])
    np.testing.assert_allclose(clamp_metric(inside, cfg), inside, rtol=1e-12)
    # eigenvectors are preserved: the clamped matrix commutes with the raw one
    np.testing.assert_allclose(Mc @ Mraw, Mraw @ Mc, atol=1e-8 * np.abs(Mraw).max() * 100)


def test_vertex_sizing_is_rest_area_weighted_mean_and_edge_size_formula():
    # Two strain levels on a perturbed sheet: the vertex tensor must equal the
    # rest-area-weighted mean of incident face tensors (thesis 3.8.1.7) for a
    # flat sheet (projection is the identity in-plane), and the edge size
    # s = sqrt(du^T (M_i + M_j) du / 2) (3.8.1.8).
    p, t = M.rectangle(6, 6, pattern="alternate")
    p = M.perturb(p, t, 0.03, seed=5)
    cen = p[t].mean(axis=1)
    e = np.where(cen[:, 0] < 0, 20.0, 5.0)
    pl = np.zeros((len(t), 9, 3, 3))
    pl[:, :, 0, 0] = e[:, None]
    pl[:, :, 1, 1] = 0.5 * e[:, None]
    cfg = RemeshConfig(size_min=0.001, size_max=10.0, aspect_min=0.1, refine_angle=None)
    sz = analyse(make_fields(p, t, plastic=pl), cfg)
    A = M.triangle_areas(p, t)
    v = 17
    inc = np.any(t == v, axis=1)
    expect = np.einsum("f,fij->ij", A[inc], sz.face_tensor[inc]) / A[inc].sum()
    np.testing.assert_allclose(sz.vertex_tensor[v], expect, rtol=1e-12, atol=1e-12)
    edges, _ = M.edges(t)
    du = p[edges[:, 1]] - p[edges[:, 0]]
    T = sz.vertex_tensor
    s_ref = np.sqrt(np.array([0.5 * d @ (T[a] + T[b]) @ d for d, (a, b) in zip(du, edges)]))
    np.testing.assert_allclose(edge_sizes(p, edges, T), s_ref, rtol=1e-12)
    # 2D vertex sizing in the vertex frame reproduces the 3D tensor
    V = sz.vertex_frames
    np.testing.assert_allclose(V @ sz.vertex @ np.swapaxes(V, 1, 2), T, atol=1e-9)


def test_uniform_metric_edge_sizes():
    # No metric at all: everything is clamped to size_max^-2, so s = |du| / size_max.
    p, t = M.rectangle(5, 3, 2.0, 1.0, pattern="right")
    cfg = RemeshConfig(size_min=0.01, size_max=0.25, refine_angle=None)
    sz = analyse(make_fields(p, t), cfg)
    edges, _ = M.edges(t)
    np.testing.assert_allclose(sz.edge_sizes(p, edges),
                               M.edge_lengths(p, edges) / 0.25, rtol=1e-12)


def test_bad_input_raises_value_error_naming_culprit():
    with pytest.raises(ValueError, match="size_min"):
        RemeshConfig(size_min=-1.0, size_max=1.0)
    with pytest.raises(ValueError, match="size_min"):
        RemeshConfig(size_min=2.0, size_max=1.0)
    with pytest.raises(ValueError, match="aspect_min"):
        RemeshConfig(size_min=0.1, size_max=1.0, aspect_min=1.5)
    with pytest.raises(ValueError, match="collapse"):
        RemeshConfig(size_min=0.1, size_max=1.0, collapse="sideways")
    p, t = M.rectangle(2, 2)
    f = make_fields(p, t)
    del f.vertex["world_back"]
    with pytest.raises(ValueError, match="world_back"):
        f.validate()
    f = make_fields(p, t, plastic=np.zeros((len(t), 9, 3)))
    with pytest.raises(ValueError, match="plastic"):
        f.validate()
    bad = t.copy()
    bad[3, 1] = 99
    f = make_fields(p, t)
    f.triangles = bad
    with pytest.raises(ValueError, match=r"triangles\[3\]"):
        f.validate()
    f = make_fields(p, t)
    f.flags["pinned"] = np.zeros(len(p), int)
    with pytest.raises(ValueError, match="pinned"):
        f.validate()
