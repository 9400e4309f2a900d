"""Tests of skfgrow.growth: species, absorption, growth frames, growth tensor (thesis 3.5).

Oracles: hand computations (stated inline), exact floating-point identities,
and the analytic through-thickness integrals of a linear strain profile.
"""

import numpy as np
import pytest

from skfgrow import mesh
from skfgrow.growth import (Species, absorb, bend_curvature, finite_bend_curvature, growth_frames,
                            plastic_increment, thickness_profile)
from skfgrow.shell.quadrature import shell_quadrature

S35 = np.sqrt(3.0 / 5.0)


def elements(points, triangles):
    return np.asarray(points)[np.asarray(triangles)]


def element_frame(M):
    # Independent re-statement of docs/conventions.md (t1, t2, n rows).
    e1, e2 = M[:, 1] - M[:, 0], M[:, 2] - M[:, 0]
    t1 = e1 / np.linalg.norm(e1, axis=1)[:, None]
    n = np.cross(e1, e2)
    n /= np.linalg.norm(n, axis=1)[:, None]
    return np.stack([t1, np.cross(n, t1), n], axis=1)


def rotation(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def curved_mesh():
    # Irregular, curved, non-symmetric sheet: a perturbed grid lifted onto a bump.
    p, t = mesh.rectangle(6, 5, 1.0, 0.8, pattern="alternate")
    p = mesh.perturb(p, t, 0.04, seed=3)
    p[:, 2] = 0.3 * np.sin(2 * p[:, 0]) * np.cos(3 * p[:, 1]) + 0.2 * p[:, 0]
    return p, t


def assert_orthonormal_frames(Z, tol=1e-14):
    np.testing.assert_allclose(np.einsum("eij,ekj->eik", Z, Z), np.broadcast_to(np.eye(3), Z.shape),
                               atol=tol)
    # Right-handed: d_PER = d_NOR x d_PAR.
    np.testing.assert_allclose(np.linalg.det(Z), 1.0, atol=tol)


# ---------------------------------------------------------------- species

def test_species_defaults_and_iso_excludes_nor():
    s = Species("DF", diffusion=1e-5)
    assert (s.growth, s.subtype, s.absorption, s.gain) == ("ISO", "stretch", 0.001, 1.0)
    Z = growth_frames(np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]]))
    eps = plastic_increment(np.ones((3, 1)), [[0, 1, 2]], [s], Z)
    # ISO never includes NOR: no thickness strain.
    assert np.all(eps[..., 2, :] == 0) and np.all(eps[..., :, 2] == 0)


@pytest.mark.parametrize("kwargs, culprit", [
    (dict(name=""), "name"),
    (dict(name=3), "name"),
    (dict(diffusion=-1.0), "diffusion"),
    (dict(diffusion=np.nan), "diffusion"),
    (dict(diffusion="fast"), "diffusion"),
    (dict(growth="par"), "growth"),
    (dict(growth="XYZ"), "growth"),
    (dict(subtype="twist"), "subtype"),
    (dict(growth="NOR", subtype="bend"), "NOR"),
    (dict(absorption=-0.1), "absorption"),
    (dict(absorption=1.5), "absorption"),
    (dict(absorption=np.inf), "absorption"),
    (dict(gain=np.nan), "gain"),
    (dict(gain=True), "gain"),
])
def test_species_validation(kwargs, culprit):
    args = dict(name="A", diffusion=1.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=culprit):
        Species(**args)


def test_species_accepts_negative_gain_and_bounds():
    assert Species("S", 0.0, growth="PER", gain=-2.0, absorption=1.0).gain == -2.0
    assert Species("N", 0.0, growth="NOR", absorption=0.0).growth == "NOR"


# ---------------------------------------------------------------- absorb

@pytest.mark.parametrize("rates", [(0.001, 0.3), (0.5, 0.7), (1.0, 0.0), (0.999, 1e-9)])
def test_absorb_conserves_exactly_and_converts_the_fraction(rates):
    rng = np.random.default_rng(0)
    u = rng.standard_normal((500, 2)) * 10.0 ** rng.integers(-30, 30, (500, 2))
    u[:5] = 0.0
    sp = [Species("a", 1.0, absorption=rates[0]), Species("b", 1.0, absorption=rates[1])]
    u_new, ab = absorb(u, sp)
    # Exact conservation (bitwise), by Sterbenz's lemma (see absorb's docstring).
    assert np.array_equal(u_new + ab, u)
    # absorbed = a u up to 2 ulp of u (one rounding in a*u, one in u - a*u).
    a = np.array(rates)
    np.testing.assert_array_less(np.abs(ab - a * u), 2 * np.spacing(np.abs(u)) + 1e-300)
    # Negative concentrations: the absorbed amount follows the sign.
    assert np.all(np.sign(ab[a * u != 0]) == np.sign(u[a * u != 0]))


def test_absorb_thesis_rate_value():
    # Thesis code: x = 0.001 * DF; DF = 1 -> 0.999 left, 0.001 absorbed.
    u_new, ab = absorb([[1.0], [-2.0]], [Species("DF", 0.0)])
    np.testing.assert_allclose(ab[:, 0], [0.001, -0.002], rtol=1e-15)
    np.testing.assert_allclose(u_new[:, 0], [0.999, -1.998], rtol=1e-15)


def test_absorb_invalid():
    sp = [Species("a", 1.0)]
    with pytest.raises(ValueError, match=r"shape \(n, 1\)"):
        absorb(np.ones((4, 2)), sp)
    with pytest.raises(ValueError, match="node 2, species 0"):
        absorb([[1.0], [1.0], [np.nan]], sp)
    with pytest.raises(ValueError, match=r"species\[1\]"):
        absorb(np.ones((4, 2)), [sp[0], "b"])
    with pytest.raises(ValueError, match="duplicate name 'a'"):
        absorb(np.ones((4, 2)), [sp[0], Species("a", 2.0)])


# ---------------------------------------------------------------- growth frames

def test_growth_frame_hand_computed_tilted_triangle():
    # M0 = 0, M1 = (2,0,0), M2 = (0,1,1): t1 = x, n = (0,-1,1)/sqrt2, t2 = (0,1,1)/sqrt2.
    # Polarity (1,1,0): p.n = -1/sqrt2, projection p - (p.n) n = (1, 1/2, 1/2),
    # normalised (1, 1/2, 1/2)/sqrt(3/2) -> components t1: sqrt(2/3), t2: 1/sqrt3.
    M = np.array([[[0, 0, 0], [2, 0, 0], [0, 1, 1.0]]])
    Z = growth_frames(M, (1.0, 1.0, 0.0))
    a, b = np.sqrt(2 / 3), 1 / np.sqrt(3)
    np.testing.assert_allclose(Z[0], [[a, b, 0], [-b, a, 0], [0, 0, 1]], atol=1e-15)
    # In global coordinates d_PAR is the normalised projection.
    d_global = Z[0, 0] @ element_frame(M)[0]
    np.testing.assert_allclose(d_global, np.array([1, 0.5, 0.5]) / np.sqrt(1.5), atol=1e-15)


def test_growth_frames_orthonormal_and_projection_on_curved_mesh():
    p, t = curved_mesh()
    M = elements(p, t)
    pol = np.array([0.3, 1.0, -0.2])
    Z = growth_frames(M, pol)
    assert_orthonormal_frames(Z)
    np.testing.assert_array_equal(Z[:, 2], np.broadcast_to([0, 0, 1.0], (len(t), 3)))
    # Global d_PAR equals the normalised tangential projection (independent formula).
    n = mesh.triangle_normals(p, t)
    proj = pol - (n @ pol)[:, None] * n
    proj /= np.linalg.norm(proj, axis=1)[:, None]
    d_global = np.einsum("ei,eij->ej", Z[:, 0], element_frame(M))
    np.testing.assert_allclose(d_global, proj, atol=1e-14)
    # Same result from an (m, 3) field and from a callable.
    np.testing.assert_array_equal(growth_frames(M, np.tile(pol, (len(t), 1))), Z)
    np.testing.assert_array_equal(growth_frames(M, lambda c: np.tile(pol, (len(c), 1))), Z)


def test_growth_frame_fallback_at_sphere_poles():
    p, t = mesh.icosphere(1.0, 2)
    M = elements(p, t)
    n = mesh.triangle_normals(p, t)
    # Polarity exactly along each element's normal: every element degenerates.
    Z = growth_frames(M, n)
    assert np.isfinite(Z).all()
    assert_orthonormal_frames(Z)
    # Documented fallback: projection of global x, or of z where |proj x| < 1/2.
    E = element_frame(M)
    px = np.array([1.0, 0, 0]) - n[:, [0]] * n
    pz = np.array([0, 0, 1.0]) - n[:, [2]] * n
    use_x = np.linalg.norm(px, axis=1) >= 0.5
    assert use_x.any() and (~use_x).any()
    want = np.where(use_x[:, None], px, pz)
    want /= np.linalg.norm(want, axis=1)[:, None]
    np.testing.assert_allclose(np.einsum("ei,eij->ej", Z[:, 0], E), want, atol=1e-14)
    # A global polarity along one face's normal (that face's pole): finite everywhere.
    Zg = growth_frames(M, n[7])
    assert np.isfinite(Zg).all()
    assert_orthonormal_frames(Zg)
    np.testing.assert_allclose(np.einsum("i,ij->j", Zg[7, 0], E[7]), want[7], atol=1e-14)


def test_growth_frames_translation_and_rotation():
    p, t = curved_mesh()
    pol = np.array([0.2, 1.0, 0.4])
    Z = growth_frames(elements(p, t), pol)
    Zt = growth_frames(elements(p + [3.0, -7.0, 11.0], t), pol)
    np.testing.assert_allclose(Zt, Z, atol=1e-12)
    R = rotation([1.0, -2.0, 0.5], 1.1)
    Mr = elements(p @ R.T, t)
    Zr = growth_frames(Mr, R @ pol)
    # Components on the (rotating) element frame are unchanged ...
    np.testing.assert_allclose(Zr, Z, atol=1e-12)
    # ... so the global directions rotate with the mesh.
    Dg = np.einsum("eki,eij->ekj", Z, element_frame(elements(p, t)))
    Dgr = np.einsum("eki,eij->ekj", Zr, element_frame(Mr))
    np.testing.assert_allclose(Dgr, Dg @ R.T, atol=1e-12)
    # A callable field rotated with the mesh: p_r(x) = R p(R^T x).
    field = lambda c: np.c_[np.ones(len(c)), c[:, 0], c[:, 1] ** 2]
    Zf = growth_frames(elements(p, t), field)
    Zfr = growth_frames(Mr, lambda c: field(c @ R) @ R.T)
    np.testing.assert_allclose(Zfr, Zf, atol=1e-12)


def test_growth_frames_invalid():
    M = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0.0]]] * 2)
    with pytest.raises(ValueError, match="non-zero"):
        growth_frames(M, (0, 0, 0))
    with pytest.raises(ValueError, match="polarity"):
        growth_frames(M, np.ones((3, 3)))
    with pytest.raises(ValueError, match=r"polarity\(centroids\)"):
        growth_frames(M, lambda c: np.ones((1, 3)))
    with pytest.raises(ValueError, match="element 1"):
        growth_frames(M, np.array([[0, 1, 0], [np.nan, 0, 0]]))
    with pytest.raises(ValueError, match=r"M must have shape"):
        growth_frames(M[:, :2])
    bad = M.copy()
    bad[1, 2] = bad[1, 1]
    with pytest.raises(ValueError, match=r"degenerate .*\[1\]"):
        growth_frames(bad)
    with pytest.raises(ValueError, match="tol"):
        growth_frames(M, tol=0.0)


# ---------------------------------------------------------------- plastic increment

def _setup(polarity=(0.3, 1.0, 0.0)):
    p, t = curved_mesh()
    return p, t, growth_frames(elements(p, t), polarity)


def test_uniform_iso_stretch_is_g_times_in_plane_identity():
    p, t, Z = _setup()
    g = 0.0123
    eps = plastic_increment(np.full((len(p), 1), g / 2.0), t,
                            [Species("iso", 0.0, gain=2.0)], Z)
    assert eps.shape == (len(t), 9, 3, 3)
    want = g * np.diag([1.0, 1.0, 0.0])
    # Partition of unity: exact up to round-off of the 3-term sum (2 ulp).
    np.testing.assert_allclose(eps, np.broadcast_to(want, eps.shape), rtol=0, atol=4e-16 * g)
    assert np.all(eps[..., 2, :] == 0) and np.all(eps[..., :, 2] == 0)


def test_par_is_rank_one_along_d_par_and_per_nor_directions():
    p, t, Z = _setup()
    g = 0.05
    sp = [Species("par", 0.0, growth="PAR"), Species("per", 0.0, growth="PER"),
          Species("nor", 0.0, growth="NOR")]
    for j, s in enumerate(sp):
        A = np.zeros((len(p), 3))
        A[:, j] = g
        eps = plastic_increment(A, t, sp, Z)
        w, v = np.linalg.eigh(eps)
        # One eigenvalue g, two zero (rank 1) ...
        np.testing.assert_allclose(w, np.broadcast_to([0, 0, g], w.shape), atol=1e-16)
        # ... with eigenvector +-d (d_PAR, d_PER, or n = (0,0,1) for NOR).
        d = Z[:, j]
        np.testing.assert_allclose(np.abs(np.einsum("eqi,ei->eq", v[..., 2], d)), 1.0, atol=1e-14)


def test_linear_nodal_field_reproduced_exactly_at_in_plane_points():
    p, t, Z = _setup()
    rule = shell_quadrature()
    f = lambda x: 0.01 + 0.02 * x[..., 0] - 0.03 * x[..., 1] + 0.015 * x[..., 2]
    eps = plastic_increment(f(p)[:, None], t, [Species("par", 0.0, growth="PAR")], Z)
    # Physical positions of the points: M0 + xi1 (M1 - M0) + xi2 (M2 - M0).
    M = elements(p, t)
    X = (M[:, None, 0] + rule.xi[None, :, [0]] * (M[:, None, 1] - M[:, None, 0])
         + rule.xi[None, :, [1]] * (M[:, None, 2] - M[:, None, 0]))       # (m, 9, 3)
    dd = np.einsum("ei,ej->eij", Z[:, 0], Z[:, 0])
    np.testing.assert_allclose(eps, f(X)[..., None, None] * dd[:, None], rtol=0, atol=1e-16)


def test_superposition_and_negative_gain():
    p, t, Z = _setup()
    rng = np.random.default_rng(1)
    A = rng.uniform(0, 1e-3, (len(p), 2))
    s1 = Species("a", 0.0, growth="ISO")
    s2 = Species("b", 0.0, growth="PER", gain=-3.0, subtype="bend")
    both = plastic_increment(A, t, [s1, s2], Z)
    one = plastic_increment(A[:, [0]], t, [s1], Z)
    two = plastic_increment(A[:, [1]], t, [s2], Z)
    np.testing.assert_allclose(both, one + two, rtol=0, atol=1e-18)
    # Negative gain on a bend species: back level -3 a, front level +3 a (a interpolated).
    a_pts = np.einsum("qa,ea->eq", shell_quadrature().N, A[t, 1])
    dd = np.einsum("ei,ej->eij", Z[:, 1], Z[:, 1])
    np.testing.assert_allclose(two[:, :3], -3 * a_pts[:, :3, None, None] * dd[:, None], atol=1e-18)
    np.testing.assert_allclose(two[:, 6:], 3 * a_pts[:, 6:, None, None] * dd[:, None], atol=1e-18)
    assert np.all(two[:, 3:6] == 0)


@pytest.mark.parametrize("rule_name", ["gauss", "thesis"])
def test_bend_antisymmetric_profile_and_zero_mean(rule_name):
    rule = shell_quadrature(rule_name)
    p, t, Z = _setup()
    g = 0.02
    eps = plastic_increment(np.full((len(p), 1), g), t,
                            [Species("b", 0.0, growth="PAR", subtype="bend")], Z, rule=rule)
    val = np.einsum("eqij,eij->eq", eps, np.einsum("ei,ej->eij", Z[:, 0], Z[:, 0]))
    # Thesis code: +G back, 0 mid, -G front.
    for lvl, sign in enumerate([1.0, 0.0, -1.0]):
        # (eps : d d) = g (d.d)^2: a few ulp of round-off.
        np.testing.assert_allclose(val[:, rule.level == lvl], sign * g, rtol=0, atol=1e-16)
    # Gauss-weighted mean through the thickness is zero at every in-plane point.
    mean = np.einsum("q,eqij->eij", rule.weight, eps)
    np.testing.assert_allclose(mean, 0.0, atol=1e-18)
    # The text's reading keeps only the back layer.
    eps_back = plastic_increment(np.full((len(p), 1), g), t,
                                 [Species("b", 0.0, growth="PAR", subtype="bend")], Z,
                                 rule=rule, bend_profile="back")
    np.testing.assert_allclose(eps_back[:, :3], eps[:, :3], atol=1e-18)
    assert np.all(eps_back[:, 3:] == 0)


def test_thickness_profile_values():
    np.testing.assert_array_equal(thickness_profile("stretch"), np.ones(9))
    np.testing.assert_array_equal(thickness_profile("bend"), np.repeat([1.0, 0.0, -1.0], 3))
    np.testing.assert_array_equal(thickness_profile("bend", "back"), np.repeat([1.0, 0.0, 0.0], 3))
    # On the Gauss rule the antisymmetric profile is the linear profile -zeta / sqrt(3/5).
    np.testing.assert_allclose(thickness_profile("bend"), -shell_quadrature().zeta / S35,
                               atol=1e-15)


def test_plastic_increment_invalid():
    p, t, Z = _setup()
    sp = [Species("a", 0.0)]
    A = np.zeros((len(p), 1))
    with pytest.raises(ValueError, match="absorbed"):
        plastic_increment(np.zeros((len(p), 2)), t, sp, Z)
    with pytest.raises(ValueError, match=r"triangles\[2\]"):
        bad = t.copy()
        bad[2, 1] = len(p)
        plastic_increment(A, bad, sp, Z)
    with pytest.raises(ValueError, match="triangles must be integers"):
        plastic_increment(A, t.astype(float), sp, Z)
    with pytest.raises(ValueError, match="frames must have shape"):
        plastic_increment(A, t, sp, Z[:-1])
    Zb = Z.copy()
    Zb[4, 0] *= 1.1
    with pytest.raises(ValueError, match=r"frames\[4\]"):
        plastic_increment(A, t, sp, Zb)
    with pytest.raises(ValueError, match="bend_profile"):
        plastic_increment(A, t, sp, Z, bend_profile="front")
    with pytest.raises(ValueError, match="rule"):
        plastic_increment(A, t, sp, Z, rule=42)
    with pytest.raises(ValueError, match="unknown quadrature rule"):
        plastic_increment(A, t, sp, Z, rule="simpson")


# ---------------------------------------------------------------- bend curvature

def test_bend_curvature_hand_values():
    g, h = 0.01, 0.1
    e0, k = bend_curvature(g, h)
    # +g back / -g front, Gauss levels: kappa = -(10/3) sqrt(3/5) g / h (front concave:
    # the sheet bends towards its front). eps_mid = 0.
    assert e0 == pytest.approx(0.0, abs=1e-18)
    assert k == pytest.approx(-(10 / 3) * S35 * g / h, rel=1e-14)
    # Independent oracle: the exact integrals of the linear profile through +-g at
    # zeta = -+sqrt(3/5): eps(z) = -(2 g / (sqrt(3/5) h)) z -> kappa = -2 sqrt(5/3) g / h.
    assert k == pytest.approx(-2 * np.sqrt(5 / 3) * g / h, rel=1e-14)
    # Text reading (back layer only): eps_mid = (5/18) g, kappa = -(5/3) sqrt(3/5) g / h.
    e0b, kb = bend_curvature(g, h, "back")
    assert e0b == pytest.approx(5 / 18 * g, rel=1e-14)
    assert kb == pytest.approx(-(5 / 3) * S35 * g / h, rel=1e-14)
    # Thesis quadrature (zeta = +-2/3): kappa = -(6/h)(5/18)(2 g)(2/3) = -(20/9) g / h.
    assert bend_curvature(g, h, rule="thesis")[1] == pytest.approx(-20 / 9 * g / h, rel=1e-14)
    # Vectorised in g.
    np.testing.assert_allclose(bend_curvature(np.array([g, -2 * g]), h)[1],
                               [-(10 / 3) * S35 * g / h, (20 / 3) * S35 * g / h], rtol=1e-14)


def test_bend_curvature_matches_quadrature_of_plastic_increment():
    # The plastic strain from plastic_increment, integrated with the rule's own weights
    # (z = zeta h / 2), gives the same mid strain and curvature as bend_curvature.
    p, t, Z = _setup()
    rule, g, h = shell_quadrature(), 0.004, 0.05
    for prof in ("antisymmetric", "back"):
        eps = plastic_increment(np.full((len(p), 1), g), t,
                                [Species("b", 0.0, growth="PAR", subtype="bend")], Z,
                                bend_profile=prof)
        e_par = np.einsum("eqij,ei,ej->eq", eps, Z[:, 0], Z[:, 0])
        # (1/h) int f dz over the element's points = sum_q W_q f_q (W normalised to 1;
        # e_par is uniform in-plane here, so averaging over the in-plane points is harmless).
        W = rule.weight / rule.weight.sum()
        mid = np.einsum("q,eq->e", W, e_par)
        kap = 12 / h**3 * h * np.einsum("q,eq->e", W * rule.zeta * h / 2, e_par)
        e0, k = bend_curvature(g, h, prof)
        np.testing.assert_allclose(mid, e0, rtol=1e-13, atol=1e-18)
        np.testing.assert_allclose(kap, k, rtol=1e-13)


def test_bend_curvature_invalid():
    with pytest.raises(ValueError, match="thickness"):
        bend_curvature(0.1, 0.0)
    with pytest.raises(ValueError, match="thickness"):
        bend_curvature(0.1, np.nan)
    with pytest.raises(ValueError, match="bend_profile"):
        bend_curvature(0.1, 1.0, "middle")
    with pytest.raises(ValueError, match="g must be finite"):
        bend_curvature(np.inf, 1.0)


def test_finite_bend_curvature_is_bend_curvature_for_small_growth_and_departs_as_g2():
    # oracle: bend_curvature is its small-growth limit (exp(g) = 1 + g + O(g^2)); the
    # departure of the turn is even in g and quadratic (antisymmetric profile: -5.5e-4 at
    # g = 0.1, -2.1e-3 at 0.2;
    # against the element itself: tests/test_embedding.py, the strip rolled step by step)
    # The "back" profile also grows the mid-plane (by 5/18 g), so there the curvature (the
    # turn over the current length, turn / s0) is what departs as g^2: -8.3e-4 at 0.1.
    g = np.array([1e-5, 0.05, 0.1, 0.2])
    for profile in ("antisymmetric", "back"):
        s0, turn = finite_bend_curvature(g, 0.1, profile)
        mid, linear = bend_curvature(g, 0.1, profile)
        rel = turn / s0 / linear - 1
        assert abs(rel[0]) <= 1e-8 and s0[0] == pytest.approx(1 + mid[0], abs=1e-9)
        assert rel[3] / rel[2] == pytest.approx(4.0, rel=0.1)            # O(g^2)
        assert abs(rel[2]) > 1e-4
    s0, turn = finite_bend_curvature(-g, 0.1)
    assert np.allclose(turn, -finite_bend_curvature(g, 0.1)[1], rtol=1e-12)
    assert np.allclose(s0, finite_bend_curvature(g, 0.1)[0], rtol=1e-12)
    with pytest.raises(ValueError, match="thickness"):
        finite_bend_curvature(0.1, -1.0)
    with pytest.raises(ValueError, match="g must be finite"):
        finite_bend_curvature(np.nan, 1.0)


def test_finite_bend_curvature_of_n_steps_tends_to_the_limit_as_one_over_n():
    # oracle: n equal steps stretch level l by (1 + g p_l / n)^n.  One step is the linear
    # target 1 +- g at the outer Gauss levels and 1 at the middle, which a wedge (linear
    # through the thickness) meets exactly: bend_curvature to rounding.  Many steps tend
    # to exp(g p_l), the limit (steps=None), as 1/n: ln (1 + x/n)^n = x - x^2 / 2n + ...,
    # so the mid-plane stretch falls short by about (g^2 / 2n) sum_l W_l p_l^2 =
    # (g^2 / 2n) (10 / 18) (measured 5.652e-5 against 5.556e-5 at g = 0.2, n = 200: the
    # column's own O(g^2) couplings make the rest).
    g, th = 0.2, 0.1
    s1, turn1 = finite_bend_curvature(g, th, steps=1)
    assert s1 == pytest.approx(1.0, abs=1e-14)
    assert turn1 == pytest.approx(bend_curvature(g, th)[1], rel=1e-13)
    s_lim, turn_lim = finite_bend_curvature(g, th)
    short = {n: 1 - finite_bend_curvature(g, th, steps=n)[0] / s_lim for n in (100, 200, 400)}
    assert short[200] == pytest.approx(g**2 / 400 * 10 / 18, rel=0.03)
    assert short[100] / short[200] == pytest.approx(2.0, rel=0.01)
    assert short[200] / short[400] == pytest.approx(2.0, rel=0.01)
    assert finite_bend_curvature(g, th, steps=10**7)[1] == pytest.approx(turn_lim, rel=1e-8)
    for bad in (0, -3, 2.5, True, "3"):
        with pytest.raises(ValueError, match="steps"):
            finite_bend_curvature(g, th, steps=bad)
