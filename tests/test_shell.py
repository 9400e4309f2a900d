"""Verification of the solid-shell element against analytic plate and beam theory.

References (see skfgrow/verification.py): Kirchhoff plate coefficients from
Timoshenko & Woinowsky-Krieger; thin curved beam by Castigliano; Euler-Bernoulli
cantilever frequency; locking figures of the plain wedge measured in
shared/reference/solid-shell-accuracy.md.
"""
import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from skfgrow import mesh as meshes
from skfgrow.dynamics import BackwardEuler, ShellOperators, solve_static, mass_matrix
from skfgrow.shell import kernels
from skfgrow.shell.forms import assemble_plain
from skfgrow.shell.geometry import Shell, element_dofs
from skfgrow.shell.material import LinearElastic
from skfgrow.verification import cantilever_frequency, quarter_ring, square_plate


# ---------------------------------------------------------------- plates
@pytest.mark.parametrize("support", ["simply_supported", "clamped"])
@pytest.mark.parametrize("slenderness", [100, 1000, 10000])
def test_plate_within_2_percent_of_kirchhoff(support, slenderness):
    # 16x16 squares, "ans": |w/w_K - 1| <= 2 % (issue 2)
    r = square_plate(16, slenderness, support).ratio
    assert abs(r - 1) <= 0.02, r


@pytest.mark.parametrize("support", ["simply_supported", "clamped"])
def test_plate_uniform_in_thickness(support):
    # at 16x16 the ratio may vary by <= 1 % between L/t = 1e2 and 1e4
    r = [square_plate(16, s, support).ratio for s in (100, 1000, 10000)]
    assert max(r) - min(r) <= 0.01 * min(r), r


@pytest.mark.parametrize("support", ["simply_supported", "clamped"])
def test_very_thin_plate_is_solved_by_the_default_solver(support):
    # L/t = 1e5 on 8 x 8 squares: the thickness stretch and the bending sit ~1e16 apart
    # on the diagonal, which a smallest-to-largest pivot test called "numerically
    # singular" (before 2026-12-25); the locking-free element gives the L/t = 1e4 answer
    # (a review's case; measured 0.973259 / 1.002955 with every backend)
    thin = square_plate(8, 1e5, support).ratio
    assert thin == pytest.approx(square_plate(8, 1e4, support).ratio, rel=1e-6)
    assert thin == pytest.approx(square_plate(8, 1e5, support, solver="spsolve").ratio, rel=1e-9)


@pytest.mark.parametrize("support", ["simply_supported", "clamped"])
def test_plate_convergence_rate(support):
    # locking-free linear element: deflection error ~ O(h^2); rate >= 1.7 between 8 and 64
    e8 = abs(square_plate(8, 1000, support).ratio - 1)
    e64 = abs(square_plate(64, 1000, support).ratio - 1)
    rate = np.log(e8 / e64) / np.log(8)
    assert rate >= 1.7, (e8, e64, rate)


@pytest.mark.parametrize("support", ["simply_supported", "clamped"])
@pytest.mark.parametrize("pattern,perturbation", [("right", 0.0), ("alternate", 0.0), ("right", 0.2)])
def test_plate_mesh_patterns(support, pattern, perturbation):
    # two regular patterns and one mesh perturbed by up to 20 % of h (seed 0): within 3 % at 32x32
    r = square_plate(32, 1000, support, pattern=pattern, perturbation=perturbation, seed=0).ratio
    assert abs(r - 1) <= 0.03, r


@pytest.mark.parametrize("nu", [0.45, 0.49])
def test_no_poisson_thickness_locking(nu):
    # the plain wedge would stiffen by (1-2nu)/(1-nu)^2 = 0.331 / 0.078
    r = square_plate(16, 1000, nu=nu).ratio
    assert abs(r - 1) <= 0.02, r


def test_plain_wedge_locks():
    # negative control: the thesis element at L/t = 100, 16x16 gives 0.055 (measured)
    r = square_plate(16, 100, formulation="plain").ratio
    assert r < 0.1, r
    assert r == pytest.approx(0.055, abs=0.003)


def test_unstabilised_mitc3_locks_at_large_slenderness():
    # negative control for the shear stabilisation: MITC3 tying alone on 16x16 at L/t = 1000
    # gives 0.429 (simply supported) and 0.214 (clamped) of Kirchhoff (measured; the
    # prototype in solid-shell-accuracy.md: 0.442 / 0.214), while "ans" is within 2 %
    assert square_plate(16, 1000, formulation="ans-unstabilised").ratio == pytest.approx(0.429, abs=0.01)
    assert square_plate(16, 1000, "clamped", formulation="ans-unstabilised").ratio == pytest.approx(
        0.214, abs=0.01)


# ---------------------------------------------------------------- curved shells
def test_quarter_ring_free_of_trapezoidal_locking():
    # R/t = 1000, 16 elements along the arc: within 1 % of thin-beam theory
    assert abs(quarter_ring(16, 1000) - 1) <= 0.01


def test_quarter_ring_locks_without_assumed_thickness_strain():
    # negative control: MITC3 shear alone still locks on the curved ring (measured 0.536 at
    # 16; 0.313 without the shear stabilisation too, "ans-unstabilised")
    f = dataclasses.replace(kernels.FORMULATIONS["ans"], thickness="displacement")
    assert quarter_ring(16, 1000, formulation=f) < 0.7
    with pytest.raises(ValueError, match="unknown quadrature 'gaus'"):
        dataclasses.replace(f, quadrature="gaus")
    with pytest.raises(ValueError, match="shear_stabilization must be a finite number"):
        dataclasses.replace(f, shear_stabilization="0.2")


def _cap_shell(thickness=0.02):
    p, t = meshes.spherical_cap(1.0, 0.6, 3)
    return Shell.from_surface(p, t, thickness)


@pytest.mark.parametrize("formulation", ["plain", "ans"])
def test_free_curved_shell_has_six_rigid_modes(formulation):
    shell = _cap_shell()
    ops = ShellOperators(shell, LinearElastic(1e5, 0.3, density=10.0), formulation)
    lam = sla.eigh(ops.K.toarray(), ops.M.toarray(), eigvals_only=True)
    scale = lam[-1]
    assert np.all(np.abs(lam[:6]) < 1e-10 * scale), lam[:7]
    # clear gap: the first deformation (bending) mode is many orders above round-off
    assert lam[6] > 1e6 * np.abs(lam[:6]).max(), lam[:8]


@pytest.mark.parametrize("formulation", sorted(kernels.FORMULATIONS))
def test_the_element_does_not_depend_on_the_vertex_numbering(formulation):
    # oracle: isotropy (MITC3 is built to be independent of the node numbering: its tied
    # shear strains sit on all three edges alike).  Turning every triangle's vertex list
    # round, (a, b, c) -> (b, c, a), permutes the element's quadrature points and tying
    # points among themselves, so the assembled stiffness and mass must not change.
    # Measured <= 6e-16 of max |K| on the curved cap, every formulation; with the in-plane
    # points of the rule scaled by 0.9 about a vertex (no longer symmetric) it fails.
    p, t = meshes.spherical_cap(1.0, 0.6, 3)
    mat = LinearElastic(1e5, 0.3, density=10.0)
    ops = [ShellOperators(Shell.from_surface(p, np.roll(t, shift, axis=1), 0.02), mat, formulation)
           for shift in (0, 1, 2)]
    K, M = ops[0].K.toarray(), ops[0].M.toarray()
    for other in ops[1:]:
        assert np.abs(other.K.toarray() - K).max() <= 1e-13 * np.abs(K).max()
        assert np.abs(other.M.toarray() - M).max() <= 1e-13 * np.abs(M).max()


@pytest.mark.parametrize("formulation", ["plain", "ans"])
def test_membrane_patch_test_on_distorted_mesh(formulation):
    # a constant membrane strain field must be reproduced to round-off
    p, t = meshes.rectangle(5, 4, 1.0, 0.8, pattern="alternate")
    p = meshes.perturb(p, t, 0.25 * 0.2, seed=3)
    th = 0.05
    shell = Shell.from_surface(p, t, th)
    mat = LinearElastic(2e3, 0.3)
    eps = np.array([[1e-3, 4e-4], [4e-4, -6e-4]])
    lam, mu = mat.lame
    # plane stress in the lamina: the plain 3D law needs the Poisson thickness strain,
    # the shell law keeps sigma_33 decoupled (eps_33 = 0 is stress-free)
    e33 = -lam / (lam + 2 * mu) * np.trace(eps) if formulation == "plain" else 0.0
    exact = np.zeros((2, shell.n_nodes, 3))
    for layer, X in enumerate((shell.front, shell.back)):
        exact[layer, :, :2] = X[:, :2] @ eps.T
        exact[layer, :, 2] = e33 * X[:, 2]
    fixed = np.zeros((2, shell.n_nodes, 3), bool)
    fixed[:, meshes.boundary_vertices(t, shell.n_nodes)] = True
    res = solve_static(shell, mat, formulation=formulation, fixed=fixed,
                       forces=np.zeros((2, shell.n_nodes, 3)), prescribed=exact)
    err = np.abs(res.displacement - exact).max() / np.abs(exact).max()
    assert err < 1e-10, err


# ---------------------------------------------------------------- kernel against scikit-fem
def test_plain_kernel_equals_scikit_fem_form():
    rng = np.random.default_rng(1)
    p, t = meshes.rectangle(3, 3, 1.0, 1.0, pattern="alternate")
    p[:, 2] = 0.2 * np.sin(p[:, 0] + 2 * p[:, 1])
    front = p + [0, 0, 0.05] + 0.01 * rng.standard_normal(p.shape)
    back = p - [0, 0, 0.04]
    mat = LinearElastic(1e3, 0.3)
    K_ref, _ = assemble_plain(front, back, t, mat)
    geom = kernels.strain_displacement(0.5 * (front + back)[t], (front - back)[t], "plain")
    Ke = kernels.to_front_back(kernels.element_stiffness(geom, mat, "plain"))
    dofs = element_dofs(t, len(p))
    rows, cols = np.repeat(dofs, 18, axis=1).ravel(), np.tile(dofs, (1, 18)).ravel()
    K = sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=K_ref.shape).tocsr()
    assert abs(K - K_ref).max() <= 1e-13 * abs(K_ref).max()


def test_thesis_quadrature_is_softer_in_bending():
    # the original code's +-2/3 levels integrate zeta^2 as 40/81 instead of 2/3
    f = dataclasses.replace(kernels.FORMULATIONS["ans"], quadrature="thesis")
    r = square_plate(16, 1000, formulation=f).ratio / square_plate(16, 1000).ratio
    assert r == pytest.approx((2 / 3) / (40 / 81), rel=0.01)


# ---------------------------------------------------------------- dynamics
def test_cantilever_first_frequency():
    omega, omega_eb = cantilever_frequency()
    # measured 0.99962 of Euler-Bernoulli's 3.516 sqrt(EI / (rho A L^4))
    assert abs(omega / omega_eb - 1) <= 0.005, (omega, omega_eb)


def test_backward_euler_huge_step_is_bounded_and_dissipative():
    length, width, th = 1.0, 0.05, 0.01
    p, t = meshes.rectangle(20, 2, length, width, pattern="alternate", center=False)
    shell = Shell.from_surface(p, t, th)
    mat = LinearElastic(1e6, 0.0, density=100.0)
    omega, _ = cantilever_frequency(20, 2)
    period = 2 * np.pi / omega
    fixed = np.zeros((2, shell.n_nodes, 3), bool)
    fixed[:, np.isclose(p[:, 0], 0.0)] = True
    tip = np.isclose(p[:, 0], length)
    load = np.zeros((2, shell.n_nodes, 3))
    load[:, tip, 2] = 1e-3
    static = solve_static(shell, mat, fixed=fixed, forces=load)
    be = BackwardEuler(ShellOperators(shell, mat), fixed=fixed, alpha=0.0, beta=0.0)
    be.displacement = static.displacement
    energies = [be.energy()]
    for _ in range(20):
        be.step(1000 * period)
        energies.append(be.energy())
    energies = np.array(energies)
    assert np.all(np.isfinite(energies))
    assert np.all(np.diff(energies) <= 1e-12 * energies[0]), energies
    assert energies[-1] < 1e-3 * energies[0]


# ---------------------------------------------------------------- loads and mass
def test_area_load_and_lumped_mass_totals():
    p, t = meshes.rectangle(4, 3, 2.0, 1.5)
    shell = Shell.from_surface(p, t, 0.1)
    f = shell.area_load([0.0, 1.0, -2.0])
    assert f.shape == (2, shell.n_nodes, 3)
    assert np.allclose(f.sum(axis=(0, 1)), [0.0, 3.0, -6.0], rtol=1e-13)
    m = shell.lumped_mass(7.0)
    assert m.sum() == pytest.approx(7.0 * 2.0 * 1.5 * 0.1, rel=1e-13)
    assert np.allclose(m[0], m[1])           # flat sheet: front and back share equally
    for bad in (-3.0, 0.0, np.nan, "1"):      # before: a negative total mass came back
        with pytest.raises(ValueError, match="density must be a finite number > 0"):
            shell.lumped_mass(bad)
    M = mass_matrix(m)
    ones = np.zeros((2, shell.n_nodes, 3)); ones[0, :, 0] = 1.0   # rigid translation in md unknowns
    v = ones.reshape(-1)
    assert v @ (M @ v) == pytest.approx(m.sum(), rel=1e-13)


# ---------------------------------------------------------------- validation
def _square():
    return meshes.rectangle(2, 2)


@pytest.mark.parametrize("case,match", [
    ("nan", r"points\[3, 1\] is not finite"),
    ("shape", r"points must have shape"),
    ("degenerate", "triangle 1"),
    ("nonmanifold", "non-manifold|shared by"),
    ("orientation", "orient"),
    ("thickness", "thickness must be > 0; node 2"),
    ("surface", "surface must be"),
    # these three were accepted or failed later, naming something else
    ("complex", "points must be real"),
    ("text thickness", r"thickness must be a number \[m\] or an \(9,\) array, got 'abc'"),
    ("lonely vertex", "surface vertex 9 is used by no triangle"),
])
def test_shell_validation(case, match):
    p, t = _square()
    th = 0.1
    kw = {}
    if case == "nan":
        p = p.copy(); p[3, 1] = np.nan
    elif case == "shape":
        p = p[:, :2]
    elif case == "degenerate":
        p = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]])
        t = np.array([[0, 1, 2], [1, 3, 0]])        # triangle 1 is collinear
    elif case == "nonmanifold":
        p = np.vstack([p, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
        e = t[0, :2]
        t = np.vstack([t, [[e[1], e[0], len(p) - 2], [e[1], e[0], len(p) - 1]]])
    elif case == "orientation":
        t = t.copy(); t[0] = t[0, ::-1]
    elif case == "thickness":
        th = np.full(len(p), 0.1); th[2] = -0.1
    elif case == "surface":
        kw["surface"] = "back"
    elif case == "complex":
        p = p + 1e-3j
    elif case == "text thickness":
        th = "abc"
    elif case == "lonely vertex":
        p = np.vstack([p, [[5.0, 5.0, 0.0]]])     # solve_static: "not positive definite"
    with pytest.raises(ValueError, match=match):
        Shell.from_surface(p, t, th, **kw)


@pytest.mark.parametrize("kwargs,match", [
    (dict(E=0.0, nu=0.3), "E = 0.0"),
    (dict(E=1.0, nu=0.5), "nu = 0.5"),
    (dict(E=1.0, nu=-1.0), "nu = -1.0"),
    (dict(E=np.nan, nu=0.3), "E = nan"),
    (dict(E=1.0, nu=0.3, density=-1.0), "density"),
    (dict(E="1e5", nu=0.3), "E must be a real number, got '1e5'"),
    (dict(E=1.0, nu=None), "nu must be a real number, got None"),
    (dict(E=1.0, nu=0.3, density=True), "density must be a real number"),
])
def test_material_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LinearElastic(**kwargs)


def test_solve_static_validates_arrays():
    p, t = _square()
    shell = Shell.from_surface(p, t, 0.1)
    mat = LinearElastic(1.0, 0.3)
    n = shell.n_nodes
    with pytest.raises(ValueError, match=r"fixed must have shape \(2, 9, 3\)"):
        solve_static(shell, mat, fixed=np.zeros((n, 3), bool), forces=np.zeros((2, n, 3)))
    f = np.zeros((2, n, 3)); f[1, 4, 2] = np.inf
    with pytest.raises(ValueError, match="back node 4, component 2"):
        solve_static(shell, mat, fixed=np.ones((2, n, 3), bool), forces=f)
    with pytest.raises(ValueError, match="unknown formulation"):
        solve_static(shell, mat, formulation="mitc9", fixed=np.ones((2, n, 3), bool),
                     forces=np.zeros((2, n, 3)))
    # 0.5 everywhere was cast to True everywhere: every dof fixed, no error
    with pytest.raises(ValueError, match="fixed must be a bool array .* got dtype float64"):
        solve_static(shell, mat, fixed=np.full((2, n, 3), 0.5), forces=np.zeros((2, n, 3)))


# ---------------------------------------------------------------- fast kernel against the direct construction
def _curved_wedges():
    rng = np.random.default_rng(5)
    p, t = meshes.rectangle(6, 5, 1.0, 0.8, pattern="alternate")
    p = meshes.perturb(p, t, 0.03, seed=5)
    p[:, 2] = 0.15 * np.sin(2 * p[:, 0]) * np.cos(p[:, 1])
    d = meshes.vertex_normals(p, t) * 0.05 + 0.01 * rng.standard_normal(p.shape)   # non-normal directors
    return p[t], d[t]


@pytest.mark.parametrize("formulation", ["plain", "ans"])
def test_batched_kernel_equals_direct_construction(formulation):
    # the batched, cache-blocked kernel against the plain per-point construction it replaced
    M, D = _curved_wedges()
    mat = LinearElastic(1e4, 0.3)
    fast = kernels.strain_displacement(M, D, formulation)
    ref = kernels._strain_displacement_reference(M, D, formulation)
    assert np.abs(fast.B - ref.B).max() <= 1e-13 * np.abs(ref.B).max()
    K_fast = kernels.element_stiffness(fast, mat, formulation)
    K_ref = kernels.element_stiffness(ref, mat, formulation)     # explicit-B general path
    assert np.abs(K_fast - K_ref).max() <= 1e-13 * np.abs(K_ref).max()


@pytest.mark.parametrize("formulation", ["plain", "ans"])
def test_numba_kernel_equals_numpy(formulation):
    nb = pytest.importorskip("skfgrow.shell._numba_kernels")
    if not nb.AVAILABLE:
        pytest.skip("numba not installed")
    M, D = _curved_wedges()
    mat = LinearElastic(1e4, 0.3)
    K = kernels.element_stiffness(kernels.strain_displacement(M, D, formulation), mat, formulation)
    assert np.abs(nb.element_stiffness(M, D, mat, formulation) - K).max() <= 1e-12 * np.abs(K).max()


@pytest.mark.parametrize("formulation", ["plain", "ans"])
@pytest.mark.parametrize("write_B", [False, True])
def test_the_kernel_numba_compiles_equals_numpy_as_plain_python(formulation, write_B):
    # numba is optional and neither the dev venv nor CI installs it, so the test
    # above skips everywhere: the same source, run as plain Python on a few
    # wedges, is checked here (both branches: K with the split lamina law, and B)
    from skfgrow.shell import _numba_kernels as nb
    M, D = _curved_wedges()
    M, D = M[:3], D[:3]
    mat = LinearElastic(1e4, 0.3)
    f = kernels.get_formulation(formulation)
    ops = kernels.strain_displacement(M, D, formulation)
    if write_B:
        B = nb._run(M, D, f, np.eye(6), True, kernel=nb._kernel)[1]
        assert np.abs(B - ops.B).max() <= 1e-12 * np.abs(ops.B).max()
    else:
        C = mat.voigt_shell() if f.constitutive == "shell" else mat.voigt_3d()
        K = nb._run(M, D, f, C, False, kernel=nb._kernel)[0]
        K_ref = kernels.element_stiffness(ops, mat, formulation)
        assert np.abs(K - K_ref).max() <= 1e-12 * np.abs(K_ref).max()


# ---------------------------------------------------------------- fused stiffness + forces, rotation, metric
@pytest.mark.parametrize("formulation", ["plain", "ans"])
def test_stiffness_and_forces_equal_the_separate_kernels(formulation):
    # oracle: element_stiffness and element_forces (themselves checked against the
    # direct construction and the scikit-fem form above); "ans" takes the fused
    # covariant-contraction path, "plain" (3D law) the fallback
    M, D = _curved_wedges()
    mat = LinearElastic(1e4, 0.3)
    geom = kernels.strain_displacement(M, D, formulation)
    strain = np.random.default_rng(3).standard_normal((len(M), 9, 6))
    K, f = kernels.element_stiffness_and_forces(geom, mat, strain, formulation)
    K_ref = kernels.element_stiffness(geom, mat, formulation)
    f_ref = kernels.element_forces(geom, mat, strain, formulation)
    assert np.abs(K - K_ref).max() <= 1e-13 * np.abs(K_ref).max()
    assert np.abs(f - f_ref).max() <= 1e-12 * np.abs(f_ref).max()
    with pytest.raises(ValueError, match="strain must have shape"):
        kernels.element_stiffness_and_forces(geom, mat, strain[:, :3], formulation)
    with pytest.raises(ValueError, match="strain must have shape"):
        kernels.element_forces(geom, mat, strain[:, :3], formulation)
    # (m, 9, 3, 3) local-frame tensors are the same strain as their Voigt form
    f_tensor = kernels.element_forces(geom, mat, kernels.voigt_to_tensor(strain), formulation)
    assert np.abs(f_tensor - f_ref).max() <= 1e-14 * np.abs(f_ref).max()


def test_lamina_rotation_is_frame_times_inverse_basis():
    # oracle: T_ki = t_k . G^i with the contravariant basis from a LAPACK inverse
    from skfgrow.shell.metric import covariant_basis
    M, D = _curved_wedges()
    f = kernels.get_formulation("ans")
    geom = kernels.strain_displacement(M, D, f)
    G = covariant_basis(M, D, f.rule.xi, f.rule.zeta)
    ref = np.matmul(geom.frame, np.linalg.inv(G))
    T = kernels.lamina_rotation(M, D, f)
    assert np.abs(T - ref).max() <= 1e-12 * np.abs(ref).max()
    assert not np.any(T[..., 0, 1:]) and not np.any(T[..., 1, 2])     # exactly lower triangular


@pytest.mark.parametrize("formulation", ["plain", "ans"])
def test_level_metric_equals_point_by_point_metric(formulation):
    # oracle: covariant_basis / assumed_metric, which evaluate every point separately
    from skfgrow.shell.metric import assumed_metric, covariant_basis, level_metric
    M, D = _curved_wedges()
    f = kernels.get_formulation(formulation)
    G, g = level_metric(M, D, f)
    G_ref = covariant_basis(M, D, f.rule.xi, f.rule.zeta)
    g_ref = assumed_metric(M, D, f)
    assert np.abs(G - G_ref).max() <= 1e-15 * np.abs(G_ref).max()
    assert np.abs(g - g_ref).max() <= 1e-14 * np.abs(g_ref).max()
    # blocks of any size give the same values as one pass
    from skfgrow.shell import metric
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(metric, "METRIC_BLOCK", 3)
        assert len(M) > 3
        G3, g3 = level_metric(M, D, f)
    assert np.array_equal(G3, G) and np.array_equal(g3, g)


# ---------------------------------------------------------------- inverted wedges: what the error says
def _wedge(size=0.05, thickness=0.1):
    """One right triangle (legs ``size``) in z = 0 with straight directors (0, 0, thickness)."""
    M = np.array([[0.0, 0, 0], [size, 0, 0], [0, size, 0]])
    D = np.tile([0.0, 0, thickness], (3, 1))
    return M, D


def _lean(D, vertex, degrees, towards):
    """Turn the director of ``vertex`` by ``degrees`` from the normal towards unit ``towards``."""
    D = D.copy()
    a = np.radians(degrees)
    length = np.linalg.norm(D[vertex])
    D[vertex] = length * (np.cos(a) * np.array([0, 0, 1.0]) + np.sin(a) * np.asarray(towards))
    return D


def test_inverted_wedge_error_names_the_elements_and_the_cause():
    from skfgrow.shell.inversion import InvertedWedgeError, describe_wedges
    from skfgrow.shell.kernels import strain_displacement
    M, D = _wedge()
    # each broken wedge, built so that its cause is known exactly
    leaning = _lean(D, 1, 80.0, [-1.0, 0, 0])             # tall wedge, director of vertex 1 leans 80 deg
    reversed_ = D.copy(); reversed_[2] *= -1              # director of vertex 2 through the mid-surface
    swapped = D.copy()                                     # back face = the triangle with vertices 1, 2 swapped
    swapped[1, :2] = 2 * (M[1, :2] - M[2, :2])
    swapped[2, :2] = 2 * (M[2, :2] - M[1, :2])
    flat = M.copy(); flat[2] = [0.1, 0, 0]                 # collinear mid-surface vertices
    Ms = np.stack([M, M, M, M, flat])
    Ds = np.stack([D, leaning, reversed_, swapped, D])
    strain_displacement(M[None], D[None])                  # the straight wedge is fine
    with pytest.raises(InvertedWedgeError, match=r"elements \[1, 2, 3, 4\]") as err:
        strain_displacement(Ms, Ds)
    assert err.value.elements.tolist() == [1, 2, 3, 4]
    text = describe_wedges(Ms[1:], Ds[1:], vertices=np.array([[10, 11, 12]] * 4),
                           elements=[1, 2, 3, 4], limit=4)
    parts = text.split("; element ")
    assert "director at vertex 11 leans 80 deg" in parts[0]
    assert "thickness / shortest edge 2" in parts[0]        # 0.1 / 0.05
    assert "director at vertex 12 leans 180 deg from the element's normal (past 90 deg: it points " \
           "through the mid-surface)" in parts[1]
    # signed area of the swapped triangle: minus the mid-surface's 0.05^2 / 2
    assert "back face is turned over (area -0.00125 m^2 against 0.00125" in parts[2]
    assert "mid-surface triangle is degenerate" in parts[3]
    # past the limit the rest are counted, not described
    assert "and 1 more" in describe_wedges(Ms[1:], Ds[1:], limit=3)


def test_describe_wedges_blames_the_lean_only_past_the_limit():
    from skfgrow.shell.inversion import TILT_LIMIT_DEG, describe_wedges
    M, D = _wedge()
    below = describe_wedges(M[None], _lean(D, 0, TILT_LIMIT_DEG - 5, [1.0, 0, 0])[None])
    above = describe_wedges(M[None], _lean(D, 0, TILT_LIMIT_DEG + 5, [1.0, 0, 0])[None])
    assert "Jacobian changes sign inside (largest director lean 55 deg" in below
    assert "director at vertex 0 leans 65 deg" in above
