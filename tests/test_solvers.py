"""Tests of skfgrow.solvers: cached-pattern assembly, Dirichlet elimination,
direct solvers with symbolic reuse.

Oracles: scipy's own COO -> CSR assembly and np.add.at (independent
implementations of the same sums), the relative residual |Ax - b| / |b|,
dense numpy solves, and the exact (linear) solution of the 1D Laplace
equation with nonzero Dirichlet values.
"""

import numpy as np
import pytest
import scipy.sparse as sp

from skfgrow.solvers import (
    METHODS as ALL_METHODS,
    PREFERENCE,
    DirichletReduction,
    LinearSolver,
    SolverError,
    SolverOptions,
    SparsePattern,
    available_methods,
    reduce,
)

METHODS = available_methods()


def grid_triangles(nx, ny, rng=None):
    """Structured triangle grid, vertex numbers randomly permuted when rng is
    given so that the connectivity looks like an unstructured mesh."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    v = lambda a, b: (a * (ny + 1) + b).ravel()  # noqa: E731
    p0, p1, p2, p3 = v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)
    tri = np.concatenate([np.stack([p0, p1, p2], 1), np.stack([p0, p2, p3], 1)])
    n = (nx + 1) * (ny + 1)
    if rng is not None:
        tri = rng.permutation(n)[tri][rng.permutation(len(tri))]
    return tri, n


def shell_dofs(tri, n):
    """(m, 18) solid-shell dofs: dof = layer*3n + 3*node + comp, local order
    front vertices 0,1,2 then back 0,1,2 (docs/conventions.md)."""
    nodes = np.concatenate([tri, tri + n], axis=1)
    return (3 * nodes[:, :, None] + np.arange(3)).reshape(len(tri), 18)


def random_spd_blocks(m, k, rng, shift=0.05):
    B = rng.standard_normal((m, k, k))
    return B @ B.transpose(0, 2, 1) / k + shift * np.eye(k)


def coo_reference(dofs, Ke, n_dofs):
    k = dofs.shape[1]
    rows = np.repeat(dofs, k, axis=1).ravel()
    cols = np.tile(dofs, (1, k)).ravel()
    A = sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=(n_dofs, n_dofs)).tocsr()
    A.sum_duplicates()
    return A


@pytest.fixture(scope="module")
def shell_system():
    rng = np.random.default_rng(42)
    tri, n = grid_triangles(14, 11, rng)
    dofs = shell_dofs(tri, n)
    pattern = SparsePattern(dofs, 6 * n)
    Ke = random_spd_blocks(len(tri), 18, rng)
    return pattern, Ke, rng


# -- assembly ---------------------------------------------------------------


def test_shell_pattern_assembly_equals_scipy_coo(shell_system):
    pattern, Ke, _ = shell_system
    assert pattern.block_size == 3  # solid-shell dofs come in node triples
    A = pattern.assemble(Ke)
    ref = coo_reference(pattern.element_dofs, Ke, pattern.n_dofs)
    # identical structure, values equal to round-off of the summation order
    np.testing.assert_array_equal(A.indptr, ref.indptr)
    np.testing.assert_array_equal(A.indices, ref.indices)
    np.testing.assert_allclose(A.data, ref.data, rtol=1e-13, atol=1e-13 * abs(ref.data).max())
    assert A.indices.dtype == np.int32 and pattern.scatter.dtype == np.int32


def test_scalar_pattern_assembly_equals_scipy_coo():
    # random non-blocked connectivity with repeated dofs inside one element
    rng = np.random.default_rng(3)
    n_dofs, m, k = 97, 300, 5
    dofs = rng.integers(0, n_dofs, size=(m, k))
    pattern = SparsePattern(dofs, n_dofs)
    assert pattern.block_size == 1
    Ke = rng.standard_normal((m, k, k))
    A = pattern.assemble(Ke)
    ref = coo_reference(dofs, Ke, n_dofs)
    np.testing.assert_array_equal(A.indptr, ref.indptr)
    np.testing.assert_array_equal(A.indices, ref.indices)
    np.testing.assert_allclose(A.toarray(), ref.toarray(), rtol=0, atol=1e-12)


def test_blocked_detection_falls_back_when_components_are_swapped(shell_system):
    pattern, Ke, _ = shell_system
    perm = np.arange(18)
    perm[[0, 1]] = perm[[1, 0]]  # dofs 3i+1, 3i+0, ...: not node-blocked in order
    dofs = pattern.element_dofs[:, perm]
    p1 = SparsePattern(dofs, pattern.n_dofs)
    assert p1.block_size == 1
    A = p1.assemble(Ke)
    ref = coo_reference(dofs, Ke, pattern.n_dofs)
    np.testing.assert_array_equal(A.indices, ref.indices)
    np.testing.assert_allclose(A.data, ref.data, rtol=1e-13, atol=1e-13 * abs(ref.data).max())


def test_assemble_vector_equals_add_at(shell_system):
    pattern, _, rng = shell_system
    fe = rng.standard_normal(pattern.element_dofs.shape)
    expected = np.zeros(pattern.n_dofs)
    np.add.at(expected, pattern.element_dofs, fe)
    np.testing.assert_allclose(pattern.assemble_vector(fe), expected, rtol=0, atol=1e-13)


def test_pattern_arrays_are_shared_and_read_only(shell_system):
    pattern, Ke, rng = shell_system
    A = pattern.assemble(Ke)
    assert np.shares_memory(A.indices, pattern.indices)
    with pytest.raises(ValueError):
        A.indices[0] = 1  # would corrupt every matrix of the pattern
    # ordinary scipy operations still work on the read-only structure
    x = rng.standard_normal(pattern.n_dofs)
    p = rng.permutation(pattern.n_dofs)
    np.testing.assert_allclose((A + A) @ x, 2 * (A @ x), rtol=1e-13)
    np.testing.assert_allclose(A[p][:, p] @ x[p], (A @ x)[p], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(A.T @ x, A @ x, rtol=1e-12)  # symmetric blocks


def test_bad_input_names_the_culprit(shell_system):
    pattern, Ke, _ = shell_system
    dofs = pattern.element_dofs.copy()
    dofs[7, 4] = pattern.n_dofs
    with pytest.raises(ValueError, match=r"element_dofs\[7, 4\]"):
        SparsePattern(dofs, pattern.n_dofs)
    with pytest.raises(ValueError, match="Ke must have shape"):
        pattern.assemble(Ke[:-1])
    with pytest.raises(ValueError, match="fe must have shape"):
        pattern.assemble_vector(Ke[:, 0, :-1])
    with pytest.raises(ValueError, match="integers"):
        SparsePattern(dofs.astype(float), pattern.n_dofs)
    with pytest.raises(ValueError, match="method"):
        LinearSolver("umfpack")


# -- solvers ----------------------------------------------------------------


def test_available_and_auto():
    ranked = tuple(m for m in METHODS if m in PREFERENCE)
    assert ranked[-2:] == ("splu", "spsolve")  # scipy backends always work
    assert LinearSolver().method == METHODS[0]  # auto = first available in PREFERENCE
    assert set(METHODS) <= set(ALL_METHODS) and METHODS[:len(ranked)] == ranked
    with pytest.raises(ValueError, match="cholmod-simplicial"):  # the error lists every name
        LinearSolver("umfpack")


@pytest.mark.parametrize("method", METHODS)
def test_backends_solve_spd_and_agree(shell_system, method):
    pattern, Ke, rng = shell_system
    A = pattern.assemble(Ke)
    b = rng.standard_normal((pattern.n_dofs, 2))
    solver = LinearSolver(method)
    assert solver.method == method
    x = solver.factorize(A).solve(b)
    # backward stable direct solve: relative residual at round-off level
    assert np.linalg.norm(A @ x - b) <= 1e-10 * np.linalg.norm(b)
    x1 = solver.solve(b[:, 0])
    assert x1.shape == (pattern.n_dofs,)
    # all backends agree with a dense LAPACK solve (cond(A) ~ 1e3 here)
    x_dense = np.linalg.solve(A.toarray(), b)
    np.testing.assert_allclose(x, x_dense, rtol=0, atol=1e-9 * abs(x_dense).max())
    np.testing.assert_allclose(x1, x_dense[:, 0], rtol=0, atol=1e-9 * abs(x_dense).max())


@pytest.mark.parametrize("method", METHODS)
def test_refactor_with_same_pattern_reuses_symbolic(shell_system, method):
    pattern, Ke, rng = shell_system
    b = rng.standard_normal(pattern.n_dofs)
    solver = LinearSolver(method)
    x1 = solver.factorize(pattern.assemble(Ke)).solve(b)
    scale = 1.0 + rng.random(len(Ke))[:, None, None]  # new values, same pattern
    A2 = pattern.assemble(Ke * scale)
    x2 = solver.factorize(A2).solve(b)
    fresh = LinearSolver(method).factorize(A2).solve(b)
    assert np.linalg.norm(x2 - x1) > 1e-3 * np.linalg.norm(x1)  # the new values were used
    np.testing.assert_allclose(x2, fresh, rtol=0, atol=1e-12 * abs(fresh).max())
    assert np.linalg.norm(A2 @ x2 - b) <= 1e-10 * np.linalg.norm(b)
    assert solver.n_factorizations == 2
    assert solver.n_analyses == (2 if method == "spsolve" else 1)


@pytest.mark.parametrize("method", METHODS)
def test_new_pattern_triggers_new_analysis(shell_system, method):
    pattern, Ke, rng = shell_system
    solver = LinearSolver(method)
    solver.factorize(pattern.assemble(Ke))
    tri, n = grid_triangles(6, 5)
    p2 = SparsePattern(shell_dofs(tri, n), 6 * n)
    A2 = p2.assemble(random_spd_blocks(len(tri), 18, rng))
    b = rng.standard_normal(p2.n_dofs)
    x = solver.factorize(A2).solve(b)
    assert solver.n_analyses == 2
    assert np.linalg.norm(A2 @ x - b) <= 1e-10 * np.linalg.norm(b)


def test_splu_preorder_rcm_on_a_refined_mesh():
    # A uniformly refined mesh numbered as skfgrow.mesh.uniform_prolongation
    # numbers it (coarse vertices first, then each level's midpoints) is where
    # SuperLU's MMD is slow (docs/benchmarks_solvers.md: 37-63 s against 0.7-1.2 s
    # on the 16 x 8 sheet refined five times); preorder="rcm" (the diffusion's
    # systems) orders after reverse Cuthill-McKee.  Time is the benchmark's; this
    # test checks the orderings by numbers an ordering change moves: with "rcm" the
    # factor's fill is 7 % below SuperLU's MMD on the matrix as numbered (three
    # refinements; measured 444 160 against 476 912 entries of L + U), with the
    # default "none" it is MMD's exactly; both solve to round-off (relative residual)
    # and agree with each other.
    import scipy.sparse.linalg as spla

    from skfgrow.mesh import edges, rectangle, uniform_prolongation

    p0, t0 = rectangle(16, 8, 2.0, 1.0, pattern="alternate")
    _, t = uniform_prolongation(t0, len(p0), 3)
    n = int(t.max()) + 1
    e = edges(t)[0]
    ones = np.ones(len(e))
    L = sp.coo_matrix((np.r_[ones, ones], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n))
    A = (sp.diags(np.asarray(L.sum(axis=1)).ravel() + 1.0) - L).tocsr()
    plain = spla.splu(A.T.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                      options=dict(SymmetricMode=True))
    plain_fill = plain.L.nnz + plain.U.nnz
    b = np.random.default_rng(3).standard_normal(n)
    fills, x = {}, {}
    for preorder in ("rcm", "none"):
        solver = LinearSolver("splu", preorder=preorder).factorize(A)
        lu = solver._backend._lu
        fills[preorder] = lu.L.nnz + lu.U.nnz
        assert sorted(solver._backend._perm) == list(range(n))      # a permutation
        x[preorder] = solver.solve(b)
        assert np.linalg.norm(A @ x[preorder] - b) <= 1e-13 * np.linalg.norm(b)
    np.testing.assert_allclose(x["rcm"], x["none"], rtol=0, atol=1e-12 * np.abs(x["none"]).max())
    assert fills["rcm"] <= 0.95 * plain_fill and fills["none"] == plain_fill
    with pytest.raises(ValueError, match="preorder"):
        SolverOptions(preorder="amd")


def grid_laplacian(nx):
    """Neumann graph Laplacian of an nx x nx grid: SPSD, null space = constants."""
    T = sp.diags([-np.ones(nx - 1), np.r_[1.0, 2 * np.ones(nx - 2), 1.0], -np.ones(nx - 1)], [-1, 0, 1])
    return (sp.kron(T, sp.eye(nx)) + sp.kron(sp.eye(nx), T)).tocsr()


@pytest.mark.parametrize("method", METHODS)
def test_singular_and_indefinite_raise(method):
    L = grid_laplacian(15)
    n = L.shape[0]
    b = np.random.default_rng(1).standard_normal(n)
    # a dof coupled to nothing: exactly singular for every backend
    Z = (L + sp.eye(n)).tolil()
    Z[5, :] = 0
    Z[:, 5] = 0
    Z = Z.tocsr()
    Z.eliminate_zeros()
    with pytest.raises(SolverError, match=method) as info:
        LinearSolver(method).factorize(Z).solve(b)
    assert info.value.method == method
    if method == "spsolve":
        return  # general LU: accepts indefinite matrices, cannot see round-off singularity
    # singular only up to round-off (pivot ~ 1e-15 relative)
    with pytest.raises(SolverError, match=method):
        LinearSolver(method).factorize(L).solve(b)
    # indefinite with a full diagonal: eigenvalues in [-3.5, 4.5]
    with pytest.raises(SolverError, match="positive definite"):
        LinearSolver(method).factorize(L - 3.5 * sp.eye(n)).solve(b)
    # ... also when it arrives as a refactorisation of an SPD pattern
    solver = LinearSolver(method).factorize((L + 0.5 * sp.eye(n)).tocsr())
    with pytest.raises(SolverError, match="positive definite"):
        solver.factorize((L - 3.5 * sp.eye(n)).tocsr())
    assert solver.n_analyses == 1
    with pytest.raises(SolverError, match="before"):
        solver.solve(b)  # the failed factorisation is not used
    A = (L + 0.5 * sp.eye(n)).tocsr()  # and the solver recovers on the same pattern
    x = solver.factorize(A).solve(b)
    assert np.linalg.norm(A @ x - b) <= 1e-10 * np.linalg.norm(b)


def test_solve_before_factorize_and_residual_check():
    with pytest.raises(SolverError, match="before"):
        LinearSolver("splu").solve(np.ones(3))
    # the pivot test is relative to each pivot's own diagonal entry, so it does not
    # depend on how the unknowns are scaled: diag(1, 1e-9) is as well posed as the
    # identity (the smallest-to-largest pivot ratio, used before, refused it at 1e-6)
    A = sp.csr_matrix(np.diag([1.0, 1e-9]))
    x = LinearSolver("splu", singular_tol=1e-6).factorize(A).solve(np.ones(2))
    np.testing.assert_allclose(x, [1.0, 1e9], rtol=1e-14)
    # a pivot left at 2e-9 of its diagonal by cancellation (cond 1e9) passes the
    # default (1e-14) but not a strict one, for every backend that reads its pivots
    near = sp.csr_matrix(np.array([[1.0, 1 - 1e-9], [1 - 1e-9, 1.0]]))
    for method in [m for m in ("splu", "cholmod", "cholmod-simplicial") if m in available_methods()]:
        LinearSolver(method).factorize(near)
        with pytest.raises(SolverError, match=r"is 2.0\d*e-09 of its diagonal entry 1.000e\+00"):
            LinearSolver(method, singular_tol=1e-6).factorize(near)
    for bad in (-1.0, 1.0, np.inf, "0"):
        with pytest.raises(ValueError, match="singular_tol"):
            SolverOptions(singular_tol=bad)
    with pytest.raises(ValueError, match="residual_tol"):
        SolverOptions(residual_tol=-1.0)
    # spsolve has no pivots to inspect: a Laplacian singular up to round-off
    # returns a huge finite x (|x| ~ 1e16) whose residual |Ax - b| ~ 10 |b|
    # exposes it when residual_tol is set; a regular system passes
    L = grid_laplacian(15)
    b = np.random.default_rng(1).standard_normal(L.shape[0])
    with pytest.raises(SolverError, match="residual"):
        LinearSolver("spsolve", residual_tol=1e-8).factorize(L).solve(b)
    A = L + sp.eye(L.shape[0])
    x = LinearSolver("spsolve", residual_tol=1e-8).factorize(A).solve(b)
    assert np.linalg.norm(A @ x - b) <= 1e-8 * np.linalg.norm(b)


# -- constraints ------------------------------------------------------------


def laplace_1d(n_el):
    """Linear 1D elements on [0, 1]: stiffness (1/h) [[1, -1], [-1, 1]]."""
    h = 1.0 / n_el
    dofs = np.stack([np.arange(n_el), np.arange(1, n_el + 1)], axis=1)
    Ke = np.broadcast_to(np.array([[1.0, -1.0], [-1.0, 1.0]]) / h, (n_el, 2, 2))
    return SparsePattern(dofs, n_el + 1), Ke


@pytest.mark.parametrize("method", METHODS)
def test_dirichlet_1d_laplace_linear_solution(method):
    # -u'' = 0, u(0) = 1, u(1) = 3: exact solution 1 + 2x, reproduced exactly
    # by linear elements at the nodes
    pattern, Ke = laplace_1d(40)
    A = pattern.assemble(Ke)
    fixed = np.zeros(pattern.n_dofs, dtype=bool)
    fixed[[0, -1]] = True
    values = np.zeros(pattern.n_dofs)
    values[0], values[-1] = 1.0, 3.0
    red = reduce(pattern, fixed)
    Af, bf = red.reduce(A, np.zeros(pattern.n_dofs), values)
    u = red.expand(LinearSolver(method).factorize(Af).solve(bf), values)
    x = np.linspace(0.0, 1.0, pattern.n_dofs)
    np.testing.assert_allclose(u, 1.0 + 2.0 * x, rtol=0, atol=1e-12)


def test_dirichlet_manufactured_solution_and_cache(shell_system):
    pattern, Ke, rng = shell_system
    A = pattern.assemble(Ke)
    u_exact = rng.standard_normal(pattern.n_dofs)
    b = A @ u_exact
    fixed = rng.random(pattern.n_dofs) < 0.2
    b[fixed] = 1e6 * rng.standard_normal(fixed.sum())  # fixed rows must be ignored
    red = pattern.reduction(fixed)
    assert pattern.reduction(fixed.copy()) is red  # cached while the mask is unchanged
    Af, bf = red.reduce(A, b, u_exact)
    free = ~fixed
    # the free-free block is exactly A[free][:, free]
    np.testing.assert_array_equal(Af.toarray(), A[free][:, free].toarray())
    u = red.expand(LinearSolver("splu").factorize(Af).solve(bf), u_exact)
    np.testing.assert_allclose(u, u_exact, rtol=0, atol=1e-10 * abs(u_exact).max())
    # same reduction from the matrix itself, and reduced matrices share a pattern
    red_m = reduce(A, fixed)
    assert isinstance(red_m, DirichletReduction)
    np.testing.assert_array_equal(red_m.matrix(A).indices, Af.indices)
    assert np.shares_memory(red.matrix(pattern.assemble(2 * Ke)).indices, Af.indices)
    # a different mask gives a new reduction
    fixed2 = fixed.copy()
    fixed2[np.flatnonzero(~fixed)[0]] = True
    assert pattern.reduction(fixed2) is not red


def test_reduction_bad_input(shell_system):
    pattern, Ke, _ = shell_system
    with pytest.raises(ValueError, match="fixed_mask must have shape"):
        pattern.reduction(np.zeros(3, dtype=bool))
    with pytest.raises(ValueError, match="boolean"):
        pattern.reduction(np.zeros(pattern.n_dofs))
    red = pattern.reduction(np.zeros(pattern.n_dofs, dtype=bool))
    with pytest.raises(ValueError, match="pattern"):
        red.matrix(sp.eye(pattern.n_dofs, format="csr"))
    with pytest.raises(ValueError, match="prescribed values"):
        red.expand(np.zeros(pattern.n_dofs), np.zeros(4))


def test_layered_node_blocks_equal_the_full_node_graph(shell_system, monkeypatch):
    # The solid-shell fast path (vertex pairs repeated over the two layers)
    # must give exactly the pattern and scatter of the unique over all node
    # pairs; a non-layered blocked graph (layers not offset by n) falls back.
    import skfgrow.solvers as S
    pattern = shell_system[0]
    assert S._layered_node_blocks(pattern.element_dofs[:, ::3] // 3, pattern.n_dofs // 3) is not None
    monkeypatch.setattr(S, "_layered_node_blocks", lambda nodes, nn: None)
    generic = SparsePattern(pattern.element_dofs, pattern.n_dofs)
    for name in ("indptr", "indices", "scatter"):
        a, b = getattr(pattern, name), getattr(generic, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    monkeypatch.undo()
    shuffled = pattern.element_dofs.copy()
    shuffled[:, 9:] = shuffled[::-1, 9:]          # back layer of other elements: not layered
    assert S._layered_node_blocks(shuffled[:, ::3] // 3, pattern.n_dofs // 3) is None
