"""Tests of skfgrow.diffusion (thesis section 3.4) against analytic solutions and the cotangent formula."""

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh

from skfgrow import mesh as M
from skfgrow.diffusion import (Diffusion, Source, cotangent_laplacian, layer_laplacian,
                               lumped_mass, surface_operators)


def rel_diff(A, B):
    return sp.linalg.norm(A - B) / sp.linalg.norm(B)


def bumpy_sheet():
    # Perturbed flat grid lifted onto z = 0.2 sin(3x) cos(2y): curved, irregular.
    p, t = M.rectangle(14, 11, 2.0, 1.5, pattern="alternate")
    p = M.perturb(p, t, 0.03, seed=7)
    p[:, 2] = 0.2 * np.sin(3 * p[:, 0]) * np.cos(2 * p[:, 1])
    return p, t


def perturbed_cap():
    p, t = M.spherical_cap(1.0, 1.3, 10)
    return M.perturb(p, t, 0.02, seed=11), t


# ------------------------------------------------------------------ operators

@pytest.mark.parametrize("make", [bumpy_sheet, perturbed_cap])
def test_assembled_laplacian_equals_cotangent_formula(make):
    p, t = make()
    mass, L = surface_operators(p, t)
    C = cotangent_laplacian(p, t)
    # Issue tolerance: 1e-10 relative in the Frobenius norm (oracle: eq. 3.15).
    assert rel_diff(L, C) < 1e-10
    assert abs(L - L.T).max() == 0.0                       # symmetric
    # Negative semi-definite: largest eigenvalue of the symmetric L is ~0.
    assert eigsh(L, k=1, which="LA", return_eigenvectors=False)[0] < 1e-10
    # Lumped mass: one third of the incident areas.  Oracle: Heron's formula from
    # the edge lengths (the code uses cross products), in its stable ordering.
    e = np.sort(np.linalg.norm(p[t[:, [1, 2, 0]]] - p[t], axis=2), axis=1)[:, ::-1]
    a, b, c = e.T
    heron = 0.25 * np.sqrt((a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c)))
    expected = np.bincount(t.ravel(), np.repeat(heron / 3.0, 3), minlength=len(p))
    np.testing.assert_allclose(mass, expected, rtol=1e-12)


def test_lumped_mass_sums_to_the_area_of_a_spherical_cap():
    # oracle: a cap of radius 1 and polar half-angle 1.3 has the area 2 pi (1 - cos 1.3);
    # the inscribed mesh of 10 rings is 0.41 % short of it (O(h^2))
    p, t = M.spherical_cap(1.0, 1.3, 10)
    exact = 2.0 * np.pi * (1.0 - np.cos(1.3))
    area = surface_operators(p, t)[0].sum()
    assert -0.006 < area / exact - 1.0 < -0.002
    p20, t20 = M.spherical_cap(1.0, 1.3, 20)
    # halving h quarters the shortfall: measured ratio 4.0
    assert (1.0 - area / exact) / (1.0 - surface_operators(p20, t20)[0].sum() / exact) \
        == pytest.approx(4.0, rel=0.1)


@pytest.mark.parametrize("make", [bumpy_sheet, perturbed_cap])
def test_flattened_triangles_equal_the_tetrahedral_layer_route(make):
    # independent scikit-fem oracle: the tangential-gradient form on the facets
    # of a tetrahedral layer (layer_laplacian) shares no code with the
    # flattened-triangle assembly but scikit-fem; both are exact for P1
    p, t = make()
    assert rel_diff(surface_operators(p, t)[1], layer_laplacian(p, t)) < 1e-12


def test_cotangent_laplacian_hand_values():
    # Right isosceles triangle (0,0),(1,0),(0,1): angles 90, 45, 45 degrees.
    # Edge 1-2 is opposite the right angle (cot = 0); edges 0-1 and 0-2 are
    # opposite 45 degrees (cot = 1), so L_01 = L_02 = 1/2, L_12 = 0.
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    t = np.array([[0, 1, 2]])
    expected = np.array([[-1.0, 0.5, 0.5], [0.5, -0.5, 0.0], [0.5, 0.0, -0.5]])
    np.testing.assert_allclose(cotangent_laplacian(p, t).toarray(), expected, atol=1e-15)
    np.testing.assert_allclose(surface_operators(p, t)[1].toarray(), expected, atol=1e-14)
    np.testing.assert_allclose(lumped_mass(p, t), [1 / 6] * 3, rtol=1e-15)


def test_laplacian_annihilates_linear_functions_on_flat_mesh():
    # Linear precision of the cotangent Laplacian at interior vertices.
    p, t = M.rectangle(9, 7, pattern="alternate")
    p = M.perturb(p, t, 0.02, seed=5)
    _, L = surface_operators(p, t)
    interior = ~M.boundary_vertices(t, len(p))
    f = 2.0 * p[:, 0] - 3.0 * p[:, 1] + 1.0
    assert np.abs((L @ f)[interior]).max() < 1e-13


@pytest.mark.parametrize("kind", ["barycentric", "mixed"])
def test_sphere_laplace_beltrami_eigenvalues(kind):
    # Unit sphere: eigenvalues l(l+1) = 0, 2, 6, 12 with multiplicities 1, 3, 5, 7.
    p, t = M.icosphere(1.0, 5)                # 10242 vertices
    mass, L = surface_operators(p, t, mass=kind)
    # a fixed start vector and a wide Krylov space: ARPACK's random default start
    # once returned only 6 of the 7 eigenvalues 12 (a 20 in their place)
    v0 = np.random.default_rng(0).standard_normal(len(p))
    lam = eigsh(-L, k=16, M=sp.diags(mass), sigma=-0.5, which="LM", v0=v0, ncv=64,
                return_eigenvectors=False)
    lam = np.sort(lam)
    assert abs(lam[0]) < 1e-8
    expected = np.repeat([2.0, 6.0, 12.0], [3, 5, 7])
    # Issue tolerance 1 %; measured errors 3e-8, 3.6e-4, 9e-4.
    np.testing.assert_allclose(lam[1:], expected, rtol=1e-2)


def test_laplacian_scale_invariant_mass_scales():
    p, t = perturbed_cap()
    m1, L1 = surface_operators(p, t)
    m2, L2 = surface_operators(3.0 * p, t)
    np.testing.assert_allclose(m2, 9.0 * m1, rtol=1e-13)
    assert rel_diff(L2, L1) < 1e-12


# ------------------------------------------------------------------ time stepping

@pytest.mark.parametrize("kind", ["barycentric", "mixed"])
def test_conservation_without_sources(kind):
    p, t = bumpy_sheet()
    rng = np.random.default_rng(0)
    u0 = rng.random((len(p), 2))
    d = Diffusion(p, t, [0.5, 2.0], dt=0.01, mass=kind)
    total0 = d.total(u0)
    u, t_end = d.run(u0, 0.0, 50)
    assert t_end == pytest.approx(0.5)
    # Issue tolerance: 1e-12 relative over 50 steps.
    np.testing.assert_allclose(d.total(u), total0, rtol=1e-12)
    # It did diffuse (the test can fail): the spread shrank markedly.
    assert np.all(u.std(axis=0) < 0.5 * u0.std(axis=0))
    # One factorisation per distinct D, reused for all 50 steps.
    assert d.n_factorizations == 2


def test_equal_coefficients_share_factorisation_and_d0_is_identity():
    p, t = perturbed_cap()
    u0 = np.random.default_rng(1).random((len(p), 3))
    d = Diffusion(p, t, [1.0, 1.0, 0.0], dt=0.1)
    u = d.step(u0, 0.0)
    assert d.n_factorizations == 2
    np.testing.assert_allclose(u[:, 2], u0[:, 2], rtol=1e-13)   # D = 0: nothing moves
    # Species 0 equals a direct sparse solve of (A - h D L) u1 = A u0.
    A = sp.diags(d.mass)
    direct = sp.linalg.spsolve((A - 0.1 * d.laplacian).tocsc(), d.mass * u0[:, 0])
    np.testing.assert_allclose(u[:, 0], direct, rtol=1e-10)


@pytest.mark.parametrize("pattern,amount,kind", [("right", 0.0, "barycentric"),
                                                ("alternate", 0.3, "barycentric"),
                                                ("alternate", 0.3, "mixed")])
def test_point_release_variance_grows_as_2Dt(pattern, amount, kind):
    # Free-space heat kernel: per-axis variance of a point release is 2 D t.
    # For P1 with lumped mass the second moment grows by exactly 2 D h per
    # step on uniform interior stars; perturbed meshes deviate slightly.
    nx, length = 80, 2.0
    p, t = M.rectangle(nx, nx, length, length, pattern=pattern)
    if amount:
        p = M.perturb(p, t, amount * length / nx, seed=2)
    c = int(np.argmin(np.linalg.norm(p, axis=1)))
    D, dt, n_steps = 1.0, 4e-4, 50
    d = Diffusion(p, t, [D], dt=dt, mass=kind)
    u = np.zeros((len(p), 1))
    u[c] = 1.0 / d.mass[c]                     # unit amount at one node
    u, T = d.run(u, 0.0, n_steps)
    # At T = 0.02, sigma = 0.2: the boundary at 1.0 is 5 sigma away.
    w = d.mass * u[:, 0]
    mean = w @ p / w.sum()
    var = w @ (p - mean) ** 2 / w.sum()
    # Issue tolerance 3 %; measured within 0.2 %.
    np.testing.assert_allclose(var[:2], 2.0 * D * T, rtol=0.03)
    assert w.sum() == pytest.approx(1.0, rel=1e-12)


def test_lumped_diffusion_on_alternate_diagonals_leaves_a_checkerboard_that_falls_as_h2():
    # oracle: a band released across a square, u0 = 1 on |y| < 0.1, depends on y only, and
    # so does the exact solution.  With right-isoceles triangles the cotangent weights are
    # the 5-point stencil whatever the diagonals, but the lumped masses are not: on
    # diagonals all one way every interior vertex has h^2, on alternate diagonals the
    # vertices where 4 and where 8 triangles meet have 2 h^2 / 3 and 4 h^2 / 3, so the two
    # kinds diffuse at different rates and the field alternates along x.  The Galerkin
    # scheme is still second-order accurate: the checkerboard falls as h^2.  Measured on
    # the flank y = 0.2 after 0.5 s (D = 1e-2): (max - min) / mean 17.7 %, 2.7 %, 0.69 % on
    # 10, 20, 40 squares (6.5x, 4.0x); diagonals all one way <= 2.5e-6 (the free edges).
    # The growth the elements take integrates it with the same lumped weights (the folded
    # band's oracle, tests/test_embedding.py).
    def flank_spread(n, pattern):
        p, t = M.rectangle(n, n, 1.0, 1.0, pattern=pattern)
        d = Diffusion(p, t, [1e-2], dt=0.01)
        u, _ = d.run((np.abs(p[:, 1]) < 0.1 + 1e-9).astype(float)[:, None], 0.0, 50)
        flank = u[np.abs(p[:, 1] - 0.2) < 1e-9, 0]
        return np.ptp(flank) / flank.mean()

    coarse, fine = flank_spread(20, "alternate"), flank_spread(40, "alternate")
    assert coarse > 0.01                                # a real checkerboard
    assert coarse / fine >= 3.0                         # O(h^2): 4.0 measured
    assert flank_spread(20, "right") <= 1e-6


def test_mixed_voronoi_mass_removes_the_checkerboard_of_alternate_diagonals():
    # oracle: on right-isoceles triangles the mixed Voronoi areas are h^2 per interior
    # vertex (h^2 / 2 on an edge, h^2 / 4 at a corner) whatever the diagonals, and the
    # cotangent weights are the 5-point stencil either way, so the band of the test above
    # diffuses through the same linear system on both layouts: the fields agree to
    # round-off and depend on y only.  Measured: 2e-15 between the layouts, flank spread
    # 5e-15 on 10 squares (the barycentric mass: 17.7 %).
    fields = {}
    for pattern in ("alternate", "right"):
        p, t = M.rectangle(10, 10, 1.0, 1.0, pattern=pattern)
        d = Diffusion(p, t, [1e-2], dt=0.01, mass="mixed")
        edges = (np.abs(np.abs(p[:, :2]) - 0.5) < 1e-12).sum(axis=1)  # 0 inside, 1 edge, 2 corner
        assert d.mass == pytest.approx(0.01 / 2.0**edges, rel=1e-12)
        fields[pattern], _ = d.run((np.abs(p[:, 1]) < 0.1 + 1e-9).astype(float)[:, None], 0.0, 50)
        flank = fields[pattern][np.abs(p[:, 1] - 0.2) < 1e-9, 0]
        assert np.ptp(flank) / flank.mean() < 1e-12, pattern
    assert np.abs(fields["alternate"] - fields["right"]).max() < 1e-12
    barycentric = Diffusion(p, t, [1e-2], dt=0.01)                  # the right layout
    assert np.abs(barycentric.mass - d.mass).max() > 0.05 * d.mass.max()   # corners differ
    with pytest.raises(ValueError, match="mass must be one of"):
        Diffusion(p, t, [1e-2], dt=0.01, mass="voronoi")
    with pytest.raises(ValueError, match="kind must be one of"):
        lumped_mass(p, t, "voronoi")


def test_source_holds_nodes_only_inside_window():
    p, t = M.rectangle(12, 12, pattern="crossed")
    nodes = np.linalg.norm(p[:, :2], axis=1) < 0.1
    assert nodes.sum() >= 1
    src = Source(nodes, [1.0, np.nan], t_start=0.2, t_end=0.5)
    d = Diffusion(p, t, [0.1, 0.1], dt=0.1, sources=[src])
    u = np.zeros((len(p), 2))
    u[:, 1] = 0.3
    history = []
    time = 0.0
    for _ in range(8):
        u = d.step(u, time)
        time += 0.1                            # accumulated: 0.30000000000000004 etc.
        history.append((time, u.copy()))
    for time, v in history:
        inside = 0.2 <= time + 1e-12 and time + 1e-12 < 0.5
        if inside:                             # steps ending at 0.2, 0.3, 0.4
            assert np.all(v[nodes, 0] == 1.0)
        else:
            assert np.all(v[nodes, 0] < 0.999)
        # Species 1 (nan value) is never held: uniform field stays uniform.
        np.testing.assert_allclose(v[:, 1], 0.3, rtol=1e-12)
    assert sum(0.2 <= h[0] + 1e-12 < 0.5 for h in history) == 3
    # Before the window nothing has been released.
    assert np.all(history[0][1][:, 0] == 0.0)
    # After the window the released amount is conserved.
    totals = [d.total(v)[0] for time, v in history if time > 0.5 + 1e-12]
    np.testing.assert_allclose(totals, totals[0], rtol=1e-12)
    assert totals[0] > 0
    # Two factorisations: the free system (shared by both species, D equal) and
    # the one with species-0 rows held; reused when the window closes.
    assert d.n_factorizations == 2


def test_update_mesh_uses_deformed_surface():
    p, t = M.rectangle(8, 8)
    u0 = np.zeros((len(p), 1))
    u0[40] = 1.0
    d = Diffusion(p, t, [1.0], dt=0.01)
    u_flat = d.step(u0, 0.0)
    d.update_mesh(2.0 * p)                     # uniform stretch: area x4
    np.testing.assert_allclose(d.mass, 4.0 * lumped_mass(p, t), rtol=1e-13)
    u_big = d.step(u0, 0.0)
    # Same L, 4x mass: equivalent to a 4x smaller time step, so less spreading.
    assert u_big[40, 0] > u_flat[40, 0]
    d_small = Diffusion(p, t, [1.0], dt=0.0025)
    np.testing.assert_allclose(u_big, d_small.step(u0, 0.0), rtol=1e-10, atol=1e-15)


def test_invalid_input_raises():
    p, t = M.rectangle(3, 3)
    with pytest.raises(ValueError, match="species 1"):
        Diffusion(p, t, [1.0, -0.1], dt=0.1)
    with pytest.raises(ValueError, match="species 0"):
        Diffusion(p, t, [np.nan], dt=0.1)
    with pytest.raises(ValueError, match="dt"):
        Diffusion(p, t, [1.0], dt=0.0)
    d = Diffusion(p, t, [1.0, 2.0], dt=0.1)
    with pytest.raises(ValueError, match=r"u must have shape \(16, 2\)"):
        d.step(np.zeros((16, 3)), 0.0)
    with pytest.raises(ValueError, match=r"u must have shape"):
        d.step(np.zeros(16), 0.0)
    with pytest.raises(ValueError, match=r"sources\[0\].nodes has shape"):
        Diffusion(p, t, [1.0], dt=0.1, sources=[Source(np.zeros(5, bool), [1.0])])
    with pytest.raises(ValueError, match=r"sources\[0\].values has shape"):
        Diffusion(p, t, [1.0], dt=0.1, sources=[Source(np.zeros(16, bool), [1.0, 2.0])])
    with pytest.raises(ValueError, match="bool mask"):
        Source(np.zeros(16), [1.0])
    with pytest.raises(ValueError, match="t_start < t_end"):
        Source(np.zeros(16, bool), [1.0], t_start=1.0, t_end=1.0)
    with pytest.raises(ValueError, match="vertex 16 is not used"):
        Diffusion(np.r_[p, [[9.0, 9.0, 0.0]]], t, [1.0], dt=0.1)
    with pytest.raises(ValueError, match="surface_operators: triangle 0 repeats"):
        surface_operators(p, np.r_[[[0, 0, 1]], t])


def test_operators_independent_of_orientation():
    # Offset side flips with the normal; the tangential gradient does not care.
    p, t = bumpy_sheet()
    m1, L1 = surface_operators(p, t)
    m2, L2 = surface_operators(p, t[:, ::-1])
    np.testing.assert_allclose(m2, m1, rtol=1e-15)
    assert rel_diff(L2, L1) < 1e-12


def test_update_mesh_reuses_topology_and_matches_fresh_operators():
    # oracle: surface_operators on the same points (a fresh topology) and the cotangent formula
    p, t = bumpy_sheet()
    d = Diffusion(p, t, [1.0], dt=0.01)
    layer = d._topology
    q = p + 0.05 * np.sin(p[:, [1, 2, 0]])
    d.update_mesh(q)
    assert d._topology is layer                      # same triangles: topology kept
    mass, L = surface_operators(q, t)
    np.testing.assert_allclose(d.mass, mass, rtol=1e-15)
    assert rel_diff(d.laplacian, L) < 1e-14
    assert rel_diff(d.laplacian, cotangent_laplacian(q, t)) < 1e-12
    # new triangles rebuild the layer
    t2 = t[:, [1, 2, 0]]
    d.update_mesh(q, t2)
    assert d._topology is not layer
    assert rel_diff(d.laplacian, cotangent_laplacian(q, t2)) < 1e-12


def test_update_mesh_checks_the_new_geometry():
    # a reused layer still rejects non-finite points and collapsed triangles by index
    p, t = bumpy_sheet()
    d = Diffusion(p, t, [1.0], dt=0.01)
    q = p.copy()
    q[5, 1] = np.nan
    with pytest.raises(ValueError, match="surface_operators: vertex 5 has non-finite"):
        d.update_mesh(q)
    q = p.copy()
    q[t[7]] = q[t[7, 0]]                       # triangle 7 collapses to a point
    with pytest.raises(ValueError, match=r"surface_operators: triangle \d+ is degenerate"):
        d.update_mesh(q)


def test_update_mesh_on_the_same_surface_reuses_operators_and_factorisations():
    # after a remesh the scene builds Diffusion on the rest surface and the next
    # step updates it on the same points: nothing may be redone, and the result
    # must equal a fresh operator on those points (oracle: a new Diffusion)
    from skfgrow import mesh as M
    from skfgrow.diffusion import Diffusion
    p, t = M.rectangle(6, 6)
    p = M.perturb(p, t, 0.05, seed=1)
    d = Diffusion(p, t, [0.01], 0.01)
    u = np.zeros((len(p), 1))
    u[len(p) // 2] = 1.0
    d.step(u, 0.0)
    n_fact, lap = d.n_factorizations, d.laplacian
    d.update_mesh(p.copy())
    assert d.laplacian is lap
    d.step(u, 0.0)
    assert d.n_factorizations == n_fact          # the cached factorisation was reused
    moved = p + np.array([0.0, 0.0, 0.1]) * p[:, :1]
    d.update_mesh(moved)                         # a real change rebuilds
    fresh = Diffusion(moved, t, [0.01], 0.01)
    assert abs(d.laplacian - fresh.laplacian).max() < 1e-14
    d.step(u, 0.0)
    assert d.n_factorizations == n_fact + 1


def test_held_nodes_eliminated_symmetrically_equal_row_replacement():
    # Oracle: the unsymmetric system of thesis 3.4 with the held rows replaced
    # by the identity, solved by scipy's spsolve (LU with partial pivoting).
    # The solver eliminates the held nodes symmetrically instead (an SPD system
    # on the same pattern); the two must agree to round-off.
    p, t = bumpy_sheet()
    held = np.linalg.norm(p[:, :2] - [0.3, 0.2], axis=1) < 0.25
    assert 3 <= held.sum() < len(p) // 4
    d = Diffusion(p, t, [0.02, 0.005], dt=0.05, sources=[Source(held, [0.7, np.nan])])
    rng = np.random.default_rng(3)
    u0 = rng.random((len(p), 2))
    u1 = d.step(u0, 0.0)
    A, L = lumped_mass(p, t), cotangent_laplacian(p, t)
    for s, D in enumerate((0.02, 0.005)):
        S = (sp.diags(A) - 0.05 * D * L).tolil()
        b = A * u0[:, s]
        if s == 0:
            for i in np.flatnonzero(held):
                S.rows[i], S.data[i] = [i], [1.0]
            b[held] = 0.7
        ref = sp.linalg.spsolve(S.tocsc(), b)
        np.testing.assert_allclose(u1[:, s], ref, rtol=1e-11, atol=1e-13)
    assert np.all(u1[held, 0] == 0.7)


def test_moving_surface_refactors_with_the_kept_analysis():
    # A new surface with the same triangles keeps each LinearSolver (its
    # ordering / symbolic analysis): one analysis, one numeric factorisation
    # per step; a new topology starts over.
    p, t = bumpy_sheet()
    d = Diffusion(p, t, [0.01], 0.01)
    u = np.ones((len(p), 1))
    for k in range(3):
        d.update_mesh(p * (1.0 + 0.01 * k))
        d.step(u, 0.0)
    (solver, _), = d._cache.values()
    assert (solver.n_analyses, solver.n_factorizations) == (1, 3)
    assert d.n_factorizations == 3
    q, s = M.rectangle(5, 5)
    d.update_mesh(q, s)
    assert len(d._cache) == 0
