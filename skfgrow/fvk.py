"""Independent oracle past the onset: the nonlinear Foppl-von Karman plate under growth.

:mod:`skfgrow.buckling` gives the onset of buckling and its mode; this module
follows the plate past it, so that a grown shape can be checked where the
sheet has buckled by a finite amount.  It shares no code with the solid-shell.

A flat plate of thickness ``t`` carries in-plane displacements ``u`` (P2,
scikit-fem ``ElementVector(ElementTriP2)``) and a deflection ``w`` (Morley).
An isotropic growth ``s * g`` (``s`` the load factor, ``g (n,)`` per vertex,
interpolated linearly) is an eigenstrain of the membrane:

    eps = sym grad u + (grad w grad w^T - grad w0 grad w0^T) / 2 - s g I
    N = t C eps          (plane stress, C of E and nu)          [force/length]
    M = D ((1 - nu) k + nu tr(k) I),   k = hess(w - w0),   D = E t^3 / (12 (1 - nu^2))

and the equilibrium is the stationary point of
``int (N : eps / 2 + M : k / 2) dA``.  ``w0`` is a small stress-free
imperfection (by default the first buckling mode of the same plate, from
:func:`skfgrow.buckling.plate_buckling`, scaled to ``imperfection``), which
puts the path on the buckled branch instead of the unstable flat one; the
mode is checked against a Mindlin plate's first load on the same mesh, and a
Morley mode far below it (a spurious soft mode of a coarse mesh) is reported
with a warning.  The load factor is raised along ``loads`` and each equilibrium is found by
Newton's method (exact tangent) from the previous one.  Each equilibrium's
stability is reported (the tangent's negative eigenvalues, counted by the
inertia of its LDL^T factors) and, on request, the direction in which an
unstable one would leave its branch (the tangent's most negative
eigenvector, with the L2 mass as the inner product).

Von Karman kinematics keep only the quadratic term of the slopes: the
theory holds for small strains and moderate rotations (slopes well below
1).  Checked in tests/test_fvk.py against the exact post-buckling of a
strip with immovable simply supported ends (``nu = 0``):
``w = A sin(pi x / L)``, ``A = (2 L / pi) sqrt(g - g_c)``,
``g_c = pi^2 t^2 / (12 L^2)`` (Timoshenko & Gere, Theory of Elastic
Stability, 2nd ed., section 2.7, the elastica's small-deflection limit with
the axial stretch of the immovable ends), and on the same strip's second
mode's branch, whose unstable direction is the first mode.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import Basis, BilinearForm, ElementTriMorley, ElementTriP1, ElementTriP2, ElementVector
from skfem import Functional, LinearForm, asm
from skfem.models import mass as scalar_mass
from skfem.helpers import dd, ddot, dot, eye, grad, sym_grad, trace

from . import mesh as _mesh
from .buckling import _free_pins, _growth_problem, _membrane_pins, plate_buckling

__all__ = ["FvkPath", "fvk_growth_path"]

INTORDER = 4        # exact for the P2 x P2 membrane terms on straight triangles
# Morley below Mindlin by more than this: the first mode is not resolved (measured
# on the arc ridge's band: 0.43 on 10 squares per unit, 0.76 on 20, 0.99 on 40)
MESH_GAP = 0.05


@dataclass
class FvkPath:
    """Equilibria of a growing plate along a load path.

    loads : (k,) load factors [-]: the growth is ``loads[i] * growth``.
    surfaces : (k, n, 3) deformed vertices ``(x + u_x, y + u_y, w)`` [length].
    heights : (k,) peak-to-peak deflection ``w`` at the vertices [length].
    iterations : (k,) Newton iterations to each equilibrium (sub-steps included).
    unstable_directions : (k,) negative eigenvalues of the tangent at each
        equilibrium, with the supports held (0: stable; -1: not known).
    onset : load factor of the first buckling mode about the flat state
        (the linear oracle's; the imperfect path bends smoothly through it;
        NaN where the flat state compresses nothing).
    onset_upper : the same load factor for a Mindlin plate on the same mesh,
        which approaches from above where Morley's approaches from below
        (:func:`skfgrow.buckling.onset_bracket`); NaN where not checked.
    curvatures : (k, m, 2, 2) element mean of ``hess w`` [1/length].
    areas : (m,) triangle areas [length^2].
    unstable_modes : (k, n) the deflection ``w`` at the vertices of the most
        negative direction of the tangent, scaled so that its largest |w| is
        +1 (an eigenvector's sign is arbitrary; this fixes it) [-]; NaN rows
        where the equilibrium is stable or where not asked for
        (``fvk_growth_path(unstable_modes=True)`` or the loads to look at).
    """

    loads: np.ndarray
    surfaces: np.ndarray
    heights: np.ndarray
    iterations: np.ndarray
    unstable_directions: np.ndarray
    onset: float
    curvatures: np.ndarray
    areas: np.ndarray
    onset_upper: float = float("nan")
    unstable_modes: np.ndarray | None = None

    def select(self, keep) -> "FvkPath":
        """The same path at ``loads[keep]`` only (``keep``: indices or a (k,) mask)."""
        return replace(self, loads=self.loads[keep], surfaces=self.surfaces[keep],
                       heights=self.heights[keep], iterations=self.iterations[keep],
                       unstable_directions=self.unstable_directions[keep],
                       curvatures=self.curvatures[keep],
                       unstable_modes=None if self.unstable_modes is None else self.unstable_modes[keep])


def _outer(a, b):
    return np.einsum("i...,j...->ij...", a, b)


def _sym(a):
    return 0.5 * (a + np.swapaxes(a, 0, 1))


def _matvec(A, b):
    return np.einsum("ij...,j...->i...", A, b)


def _solve(A, b):
    """Solve the symmetric ``A x = b``; also return the number of negative eigenvalues of A.

    SuperLU in symmetric mode (diagonal pivots, MMD ordering of A^T + A) keeps
    ``U = D L^T``, so by Sylvester's law of inertia the negative entries of
    diag(U) count A's negative eigenvalues (-1 where SuperLU had to leave the
    diagonal: then COLAMD with partial pivoting, count unknown).
    """
    A = sp.csc_matrix(A)
    try:
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options=dict(SymmetricMode=True))
        if np.array_equal(lu.perm_r, lu.perm_c):
            return lu.solve(b), int(np.sum(lu.U.diagonal() < 0))
    except RuntimeError:                   # a zero pivot on the diagonal
        pass
    return spla.spsolve(A, b, permc_spec="COLAMD"), -1


def _check_first_mode(p, t, N_el, onset, thickness, E, nu, supported, name):
    """The Mindlin plate's first load factor; warns where Morley's is far below it."""
    upper = float(plate_buckling(p, t, N_el, thickness=thickness, E=E, nu=nu, supported=supported,
                                 n_modes=1, theory="mindlin").factors[0])
    if upper > (1.0 + MESH_GAP) * onset:
        warnings.warn(f"{name}: on this mesh the first buckling mode of the Morley plate (load "
                      f"factor {onset:.4g}) is {1 - onset / upper:.0%} below a Mindlin plate's "
                      f"({upper:.4g}); it is probably a spurious soft mode of a mesh too coarse, "
                      f"and the path starts on it: refine the mesh "
                      f"(skfgrow.buckling.onset_bracket)", RuntimeWarning, stacklevel=3)
    return upper


def _held_dofs(ub, mesh, held, name):
    """In-plane dofs fixed at 0: component c at the vertices with ``held[:, c]`` and at the
    midpoints of the edges whose two vertices are held."""
    h = np.asarray(held, bool)
    if h.shape != (mesh.p.shape[1], 2):
        raise ValueError(f"{name}: held must be an (n, 2) bool mask, got shape {h.shape}")
    fixed = []
    for c in (0, 1):
        fixed.append(ub.nodal_dofs[c, np.flatnonzero(h[:, c])])
        edges = np.flatnonzero(h[mesh.facets, c].all(axis=0))
        fixed.append(ub.facet_dofs[c, edges])
    return np.concatenate(fixed)


def fvk_growth_path(points, triangles, growth, loads, *, thickness, E, nu, imperfection,
                    imperfection_shape=None, supported=None, held=None, tol=1e-10,
                    max_iterations=40, max_bisections=5, check_mesh=True,
                    unstable_modes=False) -> FvkPath:
    """Follow a growing Foppl-von Karman plate through ``loads``.

    points : (n, 2) or flat (n, 3) vertices [length]; triangles : (m, 3),
        counter-clockwise.
    growth : (n,) isotropic in-plane growth strain per vertex at load 1 [-].
    loads : (k,) increasing load factors > 0 [-].
    thickness, E, nu : [length], [force/length^2], [-].
    imperfection : amplitude of ``w0`` [length] (max |w0| at the vertices).
    imperfection_shape : None (the first buckling mode of the flat plate under
        ``growth``, same supports) or a callable ``f(x)`` of the (2, ...)
        coordinates, projected onto the Morley space and scaled to the amplitude.
    supported : (n,) bool, vertices held at ``w = w0`` (simple support); None
        = free (``w`` pinned at three far-apart vertices against rigid motion).
    held : (n, 2) bool, in-plane displacement components fixed at 0 (with
        the edge midpoints between held vertices); None = free (three
        components pinned against the rigid motions).
    tol : Newton stops where the energy norm of the step ``|dx . R|`` falls
        below ``tol`` times that of the first step of the path.
    max_iterations : Newton iterations per load at most.
    max_bisections : a load step whose Newton fails, or ends on an equilibrium
        less stable than the one it started from (more negative eigenvalues of
        the tangent: typically the flat state past the onset), is halved up to
        this many times.  What is still unstable is reported in
        ``FvkPath.unstable_directions``; an instability the path already had at
        the start of a step is not a reason to halve it (halving cannot remove
        it, and it would cost 2^max_bisections solves per step).
    check_mesh : with the default imperfection, also find the first load
        factor of a Mindlin plate (``FvkPath.onset_upper``) and warn
        (RuntimeWarning) where Morley's is more than ``MESH_GAP`` below it: on
        a coarse mesh Morley's first mode can be a spurious soft one, and the
        path would follow it.
    unstable_modes : True, or the loads (a subset of ``loads``) at which to
        look: at each unstable equilibrium there, also find the direction of
        the tangent's most negative eigenvalue (shift-invert Lanczos about
        0, among the ``negative + 4`` eigenvalues nearest it, with the L2
        mass of ``(u, w)`` as the inner product) and report its
        deflection in ``FvkPath.unstable_modes``: where the path could leave
        its branch, and which way.  Each is one eigensolve, so a fine load
        grid is cheaper with only the loads a caller keeps.

    Raises ValueError on bad input and RuntimeError where Newton does not
    converge at a load even in the smallest steps (the message names the load).
    """
    name = "fvk_growth_path"
    mesh, p, t, g = _growth_problem(points, triangles, growth, E, nu, thickness, name)
    loads = np.asarray(loads, float).reshape(-1)
    if len(loads) == 0 or not np.isfinite(loads).all() or loads[0] <= 0 or np.any(np.diff(loads) <= 0):
        raise ValueError(f"{name}: loads must be finite, positive and increasing, got {loads[:5]}...")
    if not np.isfinite(imperfection) or imperfection <= 0:
        raise ValueError(f"{name}: imperfection must be a positive length, got {imperfection!r}")
    if isinstance(unstable_modes, (bool, np.bool_)):
        look = np.full(len(loads), bool(unstable_modes))
    else:
        wanted = np.asarray(unstable_modes, float).reshape(-1)
        look = np.isin(loads, wanted)
        if not np.isin(wanted, loads).all():
            raise ValueError(f"{name}: unstable_modes must be True, False or loads out of "
                             f"`loads`; {wanted[~np.isin(wanted, loads)][:5]} are not among them")

    ub = Basis(mesh, ElementVector(ElementTriP2()), intorder=INTORDER)
    wb = Basis(mesh, ElementTriMorley(), intorder=INTORDER)
    g_q = Basis(mesh, ElementTriP1(), intorder=INTORDER).interpolate(g)
    lam = E * nu / (1.0 - nu**2)
    mu = E / (2.0 * (1.0 + nu))
    Dp = E * thickness**3 / (12.0 * (1.0 - nu**2))

    def S(e):                           # plane-stress law, per unit thickness
        return 2.0 * mu * e + lam * eye(trace(e), 2)

    def bending(k):
        return Dp * ((1.0 - nu) * k + nu * eye(trace(k), 2))

    # residual R(x) and tangent K(x); w["U"], w["W"], w["W0"] are the current fields
    def membrane_strain(w):
        gw, g0 = grad(w["W"]), grad(w["W0"])
        return sym_grad(w["U"]) + 0.5 * (_outer(gw, gw) - _outer(g0, g0)) - w["s"] * eye(w["g"], 2)

    @LinearForm
    def r_u(v, w):
        return thickness * ddot(S(membrane_strain(w)), sym_grad(v))

    @LinearForm
    def r_w(z, w):
        N = thickness * S(membrane_strain(w))
        return dot(_matvec(N, grad(w["W"])), grad(z)) + ddot(bending(dd(w["W"]) - dd(w["W0"])), dd(z))

    @BilinearForm
    def vector_mass(a, b, w):
        return dot(a, b)

    @BilinearForm
    def k_uu(du, v, w):
        return thickness * ddot(S(sym_grad(du)), sym_grad(v))

    @BilinearForm
    def k_wu(dw, v, w):                 # trial dw, test v
        return thickness * ddot(S(_sym(_outer(grad(w["W"]), grad(dw)))), sym_grad(v))

    @BilinearForm
    def k_ww(dw, z, w):
        gw = grad(w["W"])
        dN = thickness * S(_sym(_outer(gw, grad(dw))))
        N = thickness * S(membrane_strain(w))
        return (dot(_matvec(dN, gw), grad(z)) + dot(_matvec(N, grad(dw)), grad(z))
                + ddot(bending(dd(dw)), dd(z)))

    nu_, nw = ub.N, wb.N
    fixed_u = (_membrane_pins(ub, p) if held is None else _held_dofs(ub, mesh, held, name))
    if supported is None:
        fixed_w = wb.nodal_dofs[0, _free_pins(p)]
    else:
        s_mask = np.asarray(supported, bool)
        if s_mask.shape != (len(p),):
            raise ValueError(f"{name}: supported must be a ({len(p)},) bool mask, got {s_mask.shape}")
        fixed_w = wb.nodal_dofs[0, np.flatnonzero(s_mask)]
    free = np.setdiff1d(np.arange(nu_ + nw), np.r_[fixed_u, nu_ + fixed_w])

    # W0: the imperfection's field, interpolated once (it does not change along the path)
    def fields(x, W0, s):
        return dict(U=ub.interpolate(x[:nu_]), W=wb.interpolate(x[nu_:]), W0=W0, g=g_q, s=s)

    def residual(x, W0, s):
        f = fields(x, W0, s)
        return np.r_[asm(r_u, ub, **f), asm(r_w, wb, **f)]

    @Functional
    def potential(w):
        e = membrane_strain(w)
        k = dd(w["W"]) - dd(w["W0"])
        return 0.5 * thickness * ddot(S(e), e) + 0.5 * ddot(bending(k), k)

    def energy(x, W0, s):
        return float(asm(potential, wb, **fields(x, W0, s)))

    def tangent(x, W0, s):
        f = fields(x, W0, s)
        Kuu = asm(k_uu, ub, **f)
        Kwu = asm(k_wu, wb, ub, **f)            # (nu, nw): test u, trial w
        Kww = asm(k_ww, wb, **f)
        return sp.bmat([[Kuu, Kwu], [Kwu.T, Kww]], format="csr")

    # the flat membrane state at load 1 and its buckling mode: the default imperfection
    flat = wb.interpolate(np.zeros(nw))
    x_flat = np.zeros(nu_ + nw)
    f = fields(x_flat, flat, 1.0)
    free_u = free[free < nu_]
    x_flat[free_u] = _solve(asm(k_uu, ub, **f)[free_u][:, free_u], -asm(r_u, ub, **f)[free_u])[0]
    eps = membrane_strain(fields(x_flat, flat, 1.0))
    N_el = (thickness * S(eps)).mean(axis=3).transpose(2, 0, 1)
    try:
        mode = plate_buckling(p, t, N_el, thickness=thickness, E=E, nu=nu, supported=supported,
                              n_modes=1)
        onset = float(mode.factors[0])
    except ValueError as exc:
        if imperfection_shape is None:
            raise ValueError(f"{name}: no buckling mode to serve as the imperfection ({exc}); "
                             f"pass imperfection_shape") from None
        mode, onset = None, float("nan")
    onset_upper = float("nan")
    if imperfection_shape is None:
        shape = mode.dofs[0]
        if check_mesh:
            onset_upper = _check_first_mode(p, t, N_el, onset, thickness, E, nu, supported, name)
    else:
        shape = wb.project(imperfection_shape)
        shape = shape / np.abs(shape[wb.nodal_dofs[0]]).max()
    w0 = imperfection * shape
    W0 = wb.interpolate(w0)

    scale = {}                                 # the first Newton step's |dx . R|

    def newton(x, s):
        """Equilibrium at load s from x: (x, iterations, negative eigenvalues) or None."""
        R = residual(x, W0, s)
        for it in range(1, max_iterations + 1):
            dx = np.zeros_like(x)
            # LDL^T, not Cholesky: near the onset the tangent may be indefinite
            dx[free], negative = _solve(tangent(x, W0, s)[free][:, free], -R[free])
            size = abs(float(dx @ R))
            scale.setdefault("first", size)
            if size <= tol * scale["first"]:       # converged: the last step is round-off
                return x + dx, it, negative
            # backtrack on the energy (a free sheet's soft modes let a full Newton step
            # overshoot into another branch); not where the change is round-off against
            # the energy, nor along a direction that is not descent
            slope, alpha = float(dx @ R), 1.0
            e0 = energy(x, W0, s)
            if slope < -1e-12 * abs(e0):
                while energy(x + alpha * dx, W0, s) > e0 + 1e-4 * alpha * slope and alpha > 1.0 / 64:
                    alpha *= 0.5
            x = x + alpha * dx
            R = residual(x, W0, s)
        scale["failed"] = size
        return None

    def advance(s0, x0, negative0, s1, rate, depth=0):
        """Equilibrium at s1 from the one at s0 (``negative0`` negative eigenvalues there);
        ``rate`` = dx/ds at s0 (secant predictor).  A step that does not converge, or
        lands on a less stable equilibrium (the flat state past the onset), is split in
        two, down to 1/2^max_bisections of it."""
        found = newton(x0 + (s1 - s0) * rate, s1)
        if (found is None or found[2] > negative0) and depth < max_bisections:
            sm = 0.5 * (s0 + s1)
            xm, its_m, negative_m = advance(s0, x0, negative0, sm, rate, depth + 1)
            x1, its, negative = advance(sm, xm, max(negative_m, 0), s1, (xm - x0) / (sm - s0),
                                        depth + 1)
            return x1, its_m + its, negative
        if found is None:
            raise RuntimeError(f"{name}: Newton did not converge at load factor {s1:g} in "
                               f"{max_iterations} iterations (|dx . R| = {scale['failed']:.3e}), "
                               f"even in steps of 1/{2**max_bisections} of the load step")
        return found

    if look.any():                      # L2 mass of (u, w): a direction independent of the dofs
        mass = sp.block_diag([asm(vector_mass, ub), asm(scalar_mass, wb)]).tocsr()[free][:, free].tocsc()

    def most_negative_direction(x, s, negative):
        """w at the vertices of the tangent's most negative eigenvector, largest |w| = +1."""
        K = tangent(x, W0, s)[free][:, free]
        k = min(max(negative, 1) + 4, len(free) - 2)
        vals, vecs = spla.eigsh(K.tocsc(), k=k, M=mass, sigma=0.0, which="LM")
        if vals.min() >= 0.0:               # an unknown count (-1) that was no instability
            return np.full(len(p), np.nan)
        full = np.zeros(nu_ + nw)
        full[free] = vecs[:, int(np.argmin(vals))]
        w_v = full[nu_ + wb.nodal_dofs[0]]
        # the sign would otherwise follow ARPACK's random start vector, which depends on
        # how many eigensolves the process ran before: an imperfection built from it
        # (benchmarks/postbuckling.py) would change from run to run
        return w_v / w_v[np.argmax(np.abs(w_v))]

    out = {"surfaces": [], "iterations": [], "curvatures": [], "negative": [], "modes": []}
    s_prev, x, rate = 0.0, np.r_[np.zeros(nu_), w0], np.zeros(nu_ + nw)   # w0 rests at load 0
    negative = 0                              # the unloaded plate is stable
    for s, look_here in zip(loads, look):
        x_new, its, negative = advance(s_prev, x, max(negative, 0), s, rate)
        rate = (x_new - x) / (s - s_prev)
        s_prev, x = s, x_new
        u_v = x[ub.nodal_dofs].T                   # (n, 2)
        w_v = x[nu_ + wb.nodal_dofs[0]]
        out["surfaces"].append(np.c_[p + u_v, w_v])
        out["iterations"].append(its)
        out["negative"].append(negative)
        out["curvatures"].append(wb.interpolate(x[nu_:]).hess.mean(axis=3).transpose(2, 0, 1))
        out["modes"].append(most_negative_direction(x, s, negative)
                            if look_here and negative != 0 else np.full(len(p), np.nan))
    surfaces = np.array(out["surfaces"])
    return FvkPath(loads=loads, surfaces=surfaces, heights=np.ptp(surfaces[:, :, 2], axis=1),
                   iterations=np.array(out["iterations"]),
                   unstable_directions=np.array(out["negative"]), onset=onset,
                   curvatures=np.array(out["curvatures"]),
                   areas=_mesh.triangle_areas(np.c_[p, np.zeros(len(p))], t), onset_upper=onset_upper,
                   unstable_modes=np.array(out["modes"]))
