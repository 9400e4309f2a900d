"""Static solves and the implicit backward-Euler step (thesis eq. 3.10).

Internally every solve uses the mid/director unknowns of
:mod:`skfgrow.shell.kernels` (exact change of basis from front/back, far
better conditioned for thin shells).  The public API speaks front/back:
arrays of shape ``(2, n, 3)`` with index 0 = front, 1 = back.

Prescribed dofs are given on front/back nodes.  Where a component is fixed on
both nodes of a vertex, mid and director components are fixed; where it is
fixed on one node only, that vertex component is solved in front/back
unknowns instead (a 2x2 change of basis, :func:`solve_basis`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .shell.geometry import (Shell, element_dofs, forces_to_mid_dir, front_back_to_mid_dir,
                             mid_dir_to_front_back)
from .shell.kernels import element_stiffness, get_formulation, strain_displacement
from .shell.material import LinearElastic
from .solvers import LinearSolver, SparsePattern

__all__ = ["TopologySolver", "implicit_velocity", "pinned_mask", "StaticResult", "ShellOperators", "solve_static", "solve_basis",
           "BackwardEuler", "mass_matrix", "kinetic_energy", "strain_energy"]


def _check_nodal(name, a, n, dtype=float):
    if dtype is bool and np.asarray(a).dtype != bool:
        # a float or integer array cast to bool would fix every nonzero entry
        raise ValueError(f"{name} must be a bool array of shape (2, {n}, 3), got dtype {np.asarray(a).dtype}")
    a = np.asarray(a, dtype=dtype)
    if a.shape != (2, n, 3):
        raise ValueError(f"{name} must have shape (2, {n}, 3) (front/back, node, xyz), got {a.shape}")
    if dtype is float:
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            layer, node, comp = bad[0]
            raise ValueError(f"{name} is not finite at {('front', 'back')[layer]} node {node}, component {comp}")
    return a


def solve_basis(fixed):
    """Unknowns in which the prescribed dofs are plain dof constraints.

    Parameters
    ----------
    fixed : (2, n, 3) bool, front/back.

    Returns
    -------
    P : (6n, 6n) sparse or None
        u_middir = P y.  None when every constrained component is fixed on
        both nodes (then y = u_middir).
    fixed_y : (6n,) bool, the constrained entries of y.
    mixed : (n, 3) bool, vertex components solved in front/back unknowns.
    """
    fixed = np.asarray(fixed, dtype=bool)
    n = fixed.shape[1]
    mixed = fixed[0] ^ fixed[1]
    both = fixed[0] & fixed[1]
    fixed_y = np.concatenate([(both | (mixed & fixed[0])).ravel(),
                              (both | (mixed & fixed[1])).ravel()])
    if not mixed.any():
        return None, fixed_y, mixed
    idx = np.arange(3 * n)
    mx = mixed.ravel()
    keep = idx[~mx]
    mi = idx[mx]
    # rows: mid dofs (0..3n), director dofs (3n..6n); cols: y dofs in the same layout
    rows = np.concatenate([keep, keep + 3 * n, mi, mi, mi + 3 * n, mi + 3 * n])
    cols = np.concatenate([keep, keep + 3 * n, mi, mi + 3 * n, mi, mi + 3 * n])
    vals = np.concatenate([np.ones(2 * keep.size), np.full(mi.size, 0.5), np.full(mi.size, 0.5),
                           np.ones(mi.size), -np.ones(mi.size)])
    P = sp.csr_matrix((vals, (rows, cols)), shape=(6 * n, 6 * n))
    return P, fixed_y, mixed


def _y_values(prescribed, mixed):
    """Prescribed front/back values -> values of the y unknowns (6n,)."""
    md = front_back_to_mid_dir(prescribed)
    y = md.copy()
    y[0][mixed] = prescribed[0][mixed]
    y[1][mixed] = prescribed[1][mixed]
    return y.reshape(-1)


def _y_to_fb(y, mixed):
    y = y.reshape(2, -1, 3)
    md = y.copy()
    md[0][mixed] = 0.5 * (y[0][mixed] + y[1][mixed])
    md[1][mixed] = y[0][mixed] - y[1][mixed]
    return mid_dir_to_front_back(md)


def mass_matrix(lumped: np.ndarray) -> sp.csr_matrix:
    """Mass matrix (6n, 6n) in mid/director unknowns from (2, n) lumped front/back masses.

    With u_f = m + d/2, u_b = m - d/2:  M = [[mf+mb, (mf-mb)/2], [(mf-mb)/2, (mf+mb)/4]]
    per vertex component.
    """
    mf = np.repeat(lumped[0], 3)
    mb = np.repeat(lumped[1], 3)
    n3 = mf.size
    i = np.arange(n3)
    rows = np.concatenate([i, i, i + n3, i + n3])
    cols = np.concatenate([i, i + n3, i, i + n3])
    vals = np.concatenate([mf + mb, 0.5 * (mf - mb), 0.5 * (mf - mb), 0.25 * (mf + mb)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(2 * n3, 2 * n3))


@dataclass
class ShellOperators:
    """Stiffness and mass of a shell in mid/director unknowns, with cached pattern.

    Build once per topology; call :meth:`update` when the rest geometry changes.
    """

    shell: Shell
    material: LinearElastic
    formulation: object = "ans"
    pattern: SparsePattern = field(init=False)

    def __post_init__(self):
        self.formulation = get_formulation(self.formulation)
        n = self.shell.n_nodes
        self.pattern = SparsePattern(element_dofs(self.shell.triangles, n), 6 * n)
        self.update(self.shell)

    def update(self, shell: Shell):
        """Recompute K and M for a new rest geometry with the same triangles."""
        self.shell = shell
        M, D = shell.element_arrays()
        self.geometry = strain_displacement(M, D, self.formulation)
        self.K = self.pattern.assemble(element_stiffness(self.geometry, self.material, self.formulation))
        self.lumped = shell.lumped_mass(self.material.density, self.formulation.quadrature)
        self.M = mass_matrix(self.lumped)
        return self


@dataclass
class StaticResult:
    """Displacements of a static solve, front/back (n, 3) each [m]."""

    front: np.ndarray
    back: np.ndarray
    solver: str = ""

    @property
    def displacement(self) -> np.ndarray:
        """(2, n, 3) front/back displacement."""
        return np.stack([self.front, self.back])

    @property
    def mid(self) -> np.ndarray:
        return 0.5 * (self.front + self.back)


def _solve_constrained(A, b_md, fixed, prescribed, solver):
    """Solve A u = b in mid/director unknowns with front/back constraints."""
    n = fixed.shape[1]
    P, fixed_y, mixed = solve_basis(fixed)
    if P is not None:
        A = (P.T @ A @ P).tocsr()
        b = P.T @ b_md
    else:
        b = b_md
    values = _y_values(prescribed, mixed)
    free = ~fixed_y
    if not free.any():
        return prescribed
    A = sp.csr_matrix(A)
    Aff = A[free][:, free]
    rhs = b[free] - (A[free][:, fixed_y] @ values[fixed_y] if fixed_y.any() else 0.0)
    y = values.copy()
    y[free] = solver.factorize(Aff.tocsr()).solve(rhs)
    return _y_to_fb(y, mixed).reshape(2, n, 3)


def pinned_mask(pinned, n: int) -> np.ndarray:
    """(2, n, 3) fixed mask of vertices whose front and back nodes are pinned."""
    fixed = np.zeros((2, n, 3), bool)
    if pinned is not None:
        fixed[:, np.asarray(pinned, bool)] = True
    return fixed


def implicit_velocity(M, K, v0, f, h, alpha, beta, fixed, solver):
    """New velocity (2, n, 3) of one backward-Euler step (thesis eq. 3.10).

    ``(M + h (alpha M + beta K) + h^2 K) v1 = M v0 + h f`` in mid/director
    unknowns; ``v0`` and ``f`` are flat mid/director vectors, ``fixed`` a
    (2, n, 3) front/back mask of zero velocities.
    """
    A = (1.0 + h * alpha) * M + (h * beta + h * h) * K
    b = M @ v0 + h * f
    return _solve_constrained(A, b, fixed, np.zeros(fixed.shape), solver)


class TopologySolver:
    """What an implicit step caches for one mesh topology.

    The sparsity pattern of the 18-dof wedges and a direct solver that keeps
    its symbolic analysis while the pattern is unchanged; build a new one
    after a remesh.  Base of :class:`skfgrow.embedding.EmbeddingSolver` and
    :class:`skfgrow.corotation.CorotatedWorld`.

    Parameters
    ----------
    triangles : (m, 3) topology; n_nodes : number of vertices.
    material, formulation : element definition.
    alpha, beta : Rayleigh damping C = alpha M + beta K [1/s], [s].
    solver : backend for :class:`skfgrow.solvers.LinearSolver`.
    """

    def __init__(self, triangles, n_nodes, material, formulation="ans", *,
                 alpha=1.0, beta=0.05, solver="auto"):
        self.triangles = np.asarray(triangles)
        self.n_nodes = int(n_nodes)
        self.material = material
        self.formulation = get_formulation(formulation)
        self.alpha, self.beta = float(alpha), float(beta)
        self.pattern = SparsePattern(element_dofs(self.triangles, self.n_nodes), 6 * self.n_nodes)
        self.linear = LinearSolver(solver)
        self._contact_linear = None
        self._mass_slots = None

    def mass_slots(self) -> np.ndarray:
        """(4, 3n) slots in the pattern's ``data`` of the mass-matrix entries.

        Rows of :func:`mass_matrix`'s four diagonals: (mid, mid), (mid, dir),
        (dir, mid), (dir, dir) of every vertex component.  A vertex's front and
        back nodes are in every element that holds it, so they are in the
        stiffness pattern, and the step matrix needs no sparse sum.
        """
        if self._mass_slots is None:
            p = self.pattern
            n3 = 3 * self.n_nodes
            i = np.arange(n3)
            rows = np.concatenate([i, i, i + n3, i + n3])
            cols = np.concatenate([i, i + n3, i, i + n3])
            # rows are sorted and so are the columns within a row: (row, col) keys are sorted
            keys = (np.repeat(np.arange(p.n_dofs, dtype=np.int64), np.diff(p.indptr)) * p.n_dofs
                    + p.indices)
            want = rows.astype(np.int64) * p.n_dofs + cols
            slots = np.minimum(np.searchsorted(keys, want), keys.size - 1)
            if not np.array_equal(keys[slots], want):
                raise ValueError("the stiffness pattern lacks a mass-matrix entry (a vertex in no element?)")
            self._mass_slots = slots.reshape(4, n3)
        return self._mass_slots

    def implicit_velocity(self, lumped, K, v0, f, h, pinned=None, contact=None) -> np.ndarray:
        """:func:`implicit_velocity` with the mass ``lumped`` (2, n) and ``K`` on this pattern.

        ``(M + h (alpha M + beta K) + h^2 K) v1 = M v0 + h f`` in mid/director
        unknowns, v = 0 on the ``pinned`` (n,) vertices; ``K`` a CSR matrix of
        :attr:`pattern`, ``v0``, ``f`` flat (6n,).  Returns (2, n, 3) front/back.
        The step matrix is formed in the pattern's ``data`` (no sparse sum, no
        pattern change, so the solver always reuses its analysis) and the
        pinned rows are dropped with the pattern's cached
        :class:`~skfgrow.solvers.DirichletReduction`.  Same values as
        :func:`implicit_velocity`.

        ``contact``: optional ``(force (6n,), stiffness (6n, 6n))`` in the same
        unknowns (barrier forces, :class:`skfgrow.collisions.Contact`), added
        as ``h f_c`` and ``h^2 K_c``; the pattern then grows, and a second
        solver keeps the element pattern's analysis for the contact-free steps.
        """
        n = self.n_nodes
        alpha, beta = self.alpha, self.beta
        mf = np.repeat(lumped[0], 3)
        mb = np.repeat(lumped[1], 3)
        diag = (mf + mb, 0.5 * (mf - mb), 0.5 * (mf - mb), 0.25 * (mf + mb))
        data = (h * beta + h * h) * K.data
        slots = self.mass_slots()
        for k in range(4):
            data[slots[k]] += (1.0 + h * alpha) * diag[k]
        A = self.pattern.matrix(data)
        vm, vd = v0[:3 * n], v0[3 * n:]
        b = np.concatenate([diag[0] * vm + diag[1] * vd, diag[2] * vm + diag[3] * vd]) + h * f
        fixed = pinned_mask(pinned, n)
        if contact is not None and contact[1] is not None:
            fc, Kc = contact
            b += h * fc
            A = (A + h * h * Kc).tocsr()
            free = ~fixed.reshape(-1)
            y = np.zeros(6 * n)
            if self._contact_linear is None:
                self._contact_linear = LinearSolver(self.linear.options)
            y[free] = self._contact_linear.factorize(A[free][:, free]).solve(b[free])
            return mid_dir_to_front_back(y.reshape(2, n, 3))
        if fixed.any():
            red = self.pattern.reduction(fixed.reshape(-1))
            y = red.expand(self.linear.factorize(red.matrix(A)).solve(red.rhs(A, b)))
        else:
            y = self.linear.factorize(A).solve(b)
        return mid_dir_to_front_back(y.reshape(2, n, 3))


def solve_static(shell: Shell, material: LinearElastic, *, formulation="ans", fixed, forces,
                 prescribed=None, solver="auto") -> StaticResult:
    """Linear static solve K u = f of a solid-shell sheet.

    Parameters
    ----------
    shell : the rest geometry.
    material : :class:`LinearElastic`.
    formulation : ``"ans"`` (default, locking-free) or ``"plain"`` (thesis element).
    fixed : (2, n, 3) bool, True where a front/back displacement component is prescribed.
    forces : (2, n, 3) nodal forces on front/back nodes [N] (see :meth:`Shell.area_load`).
    prescribed : optional (2, n, 3) prescribed displacements at fixed dofs [m] (default 0).
    solver : backend name for :class:`skfgrow.solvers.LinearSolver`.
    """
    n = shell.n_nodes
    fixed = _check_nodal("fixed", fixed, n, dtype=bool)
    forces = _check_nodal("forces", forces, n)
    prescribed = np.zeros((2, n, 3)) if prescribed is None else _check_nodal("prescribed", prescribed, n)
    ops = ShellOperators(shell, material, formulation)
    lin = LinearSolver(solver)
    u = _solve_constrained(ops.K, forces_to_mid_dir(forces).reshape(-1), fixed, prescribed, lin)
    return StaticResult(front=u[0], back=u[1], solver=lin.method)


def kinetic_energy(M, v_md):
    return 0.5 * float(v_md @ (M @ v_md))


def strain_energy(K, u_md):
    return 0.5 * float(u_md @ (K @ u_md))


class BackwardEuler:
    """Implicit backward-Euler integrator of a linear solid-shell (thesis eq. 3.10).

    ``(M + h C + h^2 K) v1 = M v0 + h (f_ext - K u0)``, ``u1 = u0 + h v1`` with
    Rayleigh damping ``C = alpha M + beta K`` (thesis code: alpha = 1, beta = 0.05).
    Unconditionally stable: for a linear system the discrete energy
    ``1/2 v.Mv + 1/2 u.Ku`` never increases without external work.

    State (front/back, (2, n, 3) each): ``displacement``, ``velocity``.
    """

    def __init__(self, operators: ShellOperators, *, fixed=None, alpha: float = 1.0,
                 beta: float = 0.05, solver="auto"):
        n = operators.shell.n_nodes
        for name, value in (("alpha", alpha), ("beta", beta)):
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"BackwardEuler: {name} = {value!r} must be finite and >= 0")
        self.ops = operators
        self.fixed = np.zeros((2, n, 3), bool) if fixed is None else _check_nodal("fixed", fixed, n, bool)
        self.alpha, self.beta = float(alpha), float(beta)
        self.solver = LinearSolver(solver)
        self.displacement = np.zeros((2, n, 3))
        self.velocity = np.zeros((2, n, 3))

    def energy(self) -> float:
        u = front_back_to_mid_dir(self.displacement).reshape(-1)
        v = front_back_to_mid_dir(self.velocity).reshape(-1)
        return kinetic_energy(self.ops.M, v) + strain_energy(self.ops.K, u)

    def step(self, h: float, f_ext=None):
        """Advance by one step of length h [s]; f_ext (2, n, 3) nodal forces [N]."""
        if not (np.isfinite(h) and h > 0):
            raise ValueError(f"time step h = {h!r} must be finite and > 0")
        n = self.ops.shell.n_nodes
        K, M = self.ops.K, self.ops.M
        u0 = front_back_to_mid_dir(self.displacement).reshape(-1)
        v0 = front_back_to_mid_dir(self.velocity).reshape(-1)
        f = np.zeros(6 * n) if f_ext is None else forces_to_mid_dir(_check_nodal("f_ext", f_ext, n)).reshape(-1)
        v1 = implicit_velocity(M, K, v0, f - K @ u0, h, self.alpha, self.beta, self.fixed, self.solver)
        if not np.all(np.isfinite(v1)):
            raise FloatingPointError("backward Euler produced non-finite velocities")
        self.velocity = v1
        self.displacement = self.displacement + h * v1
        return self
