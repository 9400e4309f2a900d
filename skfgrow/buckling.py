"""Independent oracle: linear buckling of a flat plate under growth.

The grown shapes of thesis 4.1 (bulge, arc ridge, ...) start as the buckling
of a flat sheet whose grown region is compressed by the ungrown rest.  Their
first shape can be checked against a model that shares no code with the
solid-shell: the Foppl-von Karman plate, linearised about the flat state.

1. **Pre-buckling membrane state.**  Plane stress on the flat template, P1
   displacements (scikit-fem ``ElementVector(ElementTriP1)``), an isotropic
   eigenstrain ``g I`` from the growth strain ``g`` (per vertex, its element
   mean), free edges (three displacement components pinned against the rigid
   motions; the stress is self-equilibrated, so they carry no reaction):
   ``N = t C (eps(u) - g I)``, constant per element [force/length].
2. **Buckling.**  Kirchhoff bending (scikit-fem's Morley element,
   ``D = E t^3 / (12 (1 - nu^2))``) and the geometric stiffness of the
   membrane force, ``K_g(w, v) = int N grad w . grad v``.  A growth ``lambda g``
   buckles where ``(K_b + lambda K_g) w = 0``; the smallest positive
   ``lambda`` (the load factor) and its mode ``w`` are returned.  The three
   rigid out-of-plane motions of a free plate are removed by pinning ``w`` at
   three far-apart vertices (they add a plane, which has no curvature).

The Kirchhoff mode's shape does not depend on ``E`` or on the thickness
(``K_b`` scales with ``t^3``, ``K_g`` with ``t``; only the load factor does,
as ``t^2``), and it is linear theory: it is the shape at the onset, not after
a finite post-buckling growth.  ``theory="mindlin"`` adds transverse shear
(Reissner-Mindlin plate, P2 deflection and rotations, shear stiffness
``shear_factor * G * t``), which lowers the load of thick sheets: for the
arc ridge's band at ``L/t = 10`` by 11-13 %.

3. **Mesh check.**  Morley's element is nonconforming and approaches the
   load from below; the Mindlin plate's P2 space is conforming and, for a
   thin plate, approaches it from above.  :func:`onset_bracket` computes
   both: their gap bounds the mesh error, and a large gap flags a spurious
   soft Morley mode (a coarse free band twists before it buckles).

Checked in tests/test_buckling.py against the classical loads of a simply
supported square (Timoshenko & Gere, Theory of Elastic Stability, 2nd ed.,
section 9.2: ``4 pi^2 D / a^2`` uniaxial, ``2 pi^2 D / a^2`` biaxial) and,
for the Mindlin plate, their shear-reduced values
``N_K / (1 + D k^2 / (kappa G t))`` (hard simple support).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla
from skfem import (Basis, BilinearForm, ElementComposite, ElementTriMorley, ElementTriP0,
                   ElementTriP1, ElementTriP2, ElementVector)
from skfem import LinearForm, MeshTri, asm, condense
from skfem.helpers import dd, ddot, dot, eye, grad, sym_grad, trace

from . import mesh as _mesh
from .shell.material import LinearElastic
from .solvers import LinearSolver

__all__ = ["THEORIES", "PlateBuckling", "OnsetBracket", "growth_membrane_force", "plate_buckling",
           "growth_buckling", "onset_bracket", "mode_surface", "AbsorbedGrowth"]


@dataclass
class PlateBuckling:
    """Buckling load factors and modes of a flat plate.

    factors : (k,) smallest positive load factors, ascending [-]: the load
        (membrane force or growth) times ``factors[j]`` buckles into mode j.
    modes : (k, n) deflection of each mode at the mesh vertices, scaled to
        ``max |w| = 1`` [length].
    curvatures : (k, m, 2, 2) element mean of each scaled mode's curvature
        [1/length]: the Hessian ``d^2 w / dx_i dx_j`` of a Kirchhoff plate
        (Morley: constant per element), the symmetric gradient of the rotation
        of a Mindlin plate.
    areas : (m,) triangle areas [length^2].
    dofs : (k, N) each scaled mode's whole dof vector (Morley: vertex values, then
        the normal slopes at the edge midpoints; Mindlin: the composite P2 dofs).
    """

    factors: np.ndarray
    modes: np.ndarray
    curvatures: np.ndarray
    areas: np.ndarray
    dofs: np.ndarray

    def mean_curvature_along(self, j: int, direction, elements=None) -> float:
        """Area-weighted mean of ``d^2 w / ds^2`` along a unit in-plane ``direction`` (2,).

        ``elements`` : (m,) bool, the region (all triangles if None).  The
        linearised normal curvature of the scaled mode j [1/length].
        """
        d = np.asarray(direction, float).reshape(2)
        d = d / np.linalg.norm(d)
        kappa = np.einsum("i,mij,j->m", d, self.curvatures[j], d)
        sel = np.ones(len(kappa), bool) if elements is None else np.asarray(elements, bool)
        return float(np.sum(kappa[sel] * self.areas[sel]) / self.areas[sel].sum())


def _mesh_tri(points, triangles, name):
    p = np.asarray(points, float)
    t = np.asarray(triangles, np.int64)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise ValueError(f"{name}: points must be (n, 2) or (n, 3), got shape {p.shape}")
    _mesh.validate_surface(p if p.shape[1] == 3 else np.c_[p, np.zeros(len(p))], t, name=name)
    if p.shape[1] == 3:
        if not np.allclose(p[:, 2], p[0, 2], rtol=0.0, atol=1e-12 * max(np.ptp(p[:, :2]), 1.0)):
            raise ValueError(f"{name}: the plate must be flat in a plane z = const")
        p = p[:, :2]
    e1, e2 = p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]
    area2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    if np.any(area2 <= 0):
        raise ValueError(f"{name}: triangles {np.flatnonzero(area2 <= 0)[:10].tolist()} are not "
                         f"counter-clockwise in the xy plane")
    return MeshTri(np.ascontiguousarray(p.T), np.ascontiguousarray(t.T)), p, t


def _material(E, nu, thickness, name):
    """Validate through LinearElastic (E > 0, nu in (-1, 0.5)) and check the thickness."""
    if not np.isfinite(thickness) or thickness <= 0:
        raise ValueError(f"{name}: thickness must be positive and finite, got {thickness!r}")
    try:
        LinearElastic(E, nu)
    except ValueError as exc:
        raise ValueError(f"{name}: {exc}") from None


def _growth_problem(points, triangles, growth, E, nu, thickness, name):
    """Checked (MeshTri, points (n, 2), triangles, growth (n,)) of a growing flat plate."""
    mesh, p, t = _mesh_tri(points, triangles, name)
    _material(E, nu, thickness, name)
    g = np.asarray(growth, float)
    if g.shape != (len(p),) or not np.isfinite(g).all():
        raise ValueError(f"{name}: growth must be finite with shape ({len(p)},), got {g.shape}")
    return mesh, p, t, g


def growth_membrane_force(points, triangles, growth, *, thickness, E, nu):
    """Membrane force of a free flat sheet under isotropic growth: ``(m, 2, 2)`` [force/length].

    points : (n, 2) or flat (n, 3) vertices [length]; triangles : (m, 3),
    counter-clockwise.  growth : (n,) in-plane growth strain per vertex [-]
    (its element mean is the eigenstrain ``g I``).  Negative = compression.
    """
    mesh, p, t, g = _growth_problem(points, triangles, growth, E, nu, thickness,
                                    "growth_membrane_force")
    g_el = g[t].mean(axis=1)
    lam = E * nu / (1.0 - nu**2)       # plane stress
    mu = E / (2.0 * (1.0 + nu))

    def stress(eps):
        return 2.0 * mu * eps + lam * eye(trace(eps), 2)

    vb = Basis(mesh, ElementVector(ElementTriP1()))
    gb = vb.with_element(ElementTriP0())
    g_q = gb.interpolate(g_el)

    @BilinearForm
    def membrane(u, v, w):
        return thickness * ddot(stress(sym_grad(u)), sym_grad(v))

    @LinearForm
    def eigenstrain(v, w):
        return thickness * ddot(stress(eye(w["g"], 2)), sym_grad(v))

    K = asm(membrane, vb)
    f = asm(eigenstrain, vb, g=g_q)
    A, rhs, u, interior = condense(K, f, D=_membrane_pins(vb, p))
    u = u.copy()
    u[interior] = LinearSolver("auto").factorize(A.tocsr()).solve(rhs)
    # P1: the displacement gradient is constant per element, [i, j, e] = d u_i / d x_j
    grad_u = vb.interpolate(u).grad.mean(axis=3)
    eps = 0.5 * (grad_u + grad_u.transpose(1, 0, 2)) - eye(g_el, 2)
    return (thickness * stress(eps)).transpose(2, 0, 1)


def _membrane_pins(vector_basis, p):
    """Three in-plane dofs that remove the rigid motions: both components at the vertex
    nearest the centroid, one at the vertex farthest from it (across the line between them)."""
    c = p.mean(axis=0)
    a = int(np.argmin(np.linalg.norm(p - c, axis=1)))
    b = int(np.argmax(np.linalg.norm(p - p[a], axis=1)))
    along = np.abs(p[b] - p[a])
    comp = 1 if along[0] >= along[1] else 0
    return np.array([vector_basis.nodal_dofs[0, a], vector_basis.nodal_dofs[1, a],
                     vector_basis.nodal_dofs[comp, b]])


THEORIES = ("kirchhoff", "mindlin")


def _free_pins(p):
    """Three far-apart vertices: pinning ``w`` there removes the rigid out-of-plane motions."""
    c = p.mean(axis=0)
    a = int(np.argmax(np.linalg.norm(p - c, axis=1)))
    b = int(np.argmax(np.linalg.norm(p - p[a], axis=1)))
    ab, r = p[b] - p[a], p - p[a]
    return np.array([a, b, int(np.argmax(np.abs(ab[0] * r[:, 1] - ab[1] * r[:, 0])))])


def _kirchhoff(mesh, N, Dp, nu):
    """(basis, K_b, K_g, curvature of a dof vector (m, 2, 2)): Morley element."""
    basis = Basis(mesh, ElementTriMorley())
    N_q = np.broadcast_to(N.transpose(1, 2, 0)[:, :, :, None], (2, 2, N.shape[0], basis.X.shape[1]))

    @BilinearForm
    def bending(u, v, w):
        k = dd(u)
        return Dp * ddot((1.0 - nu) * k + nu * eye(trace(k), 2), dd(v))

    @BilinearForm
    def geometric(u, v, w):
        return dot(np.einsum("ij...,j...->i...", w["N"], grad(u)), grad(v))

    def curvature(x):
        return basis.interpolate(x).hess.mean(axis=3).transpose(2, 0, 1)

    return basis, asm(bending, basis), asm(geometric, basis, N=N_q), curvature


def _mindlin(mesh, N, Dp, nu, shear_stiffness):
    """Reissner-Mindlin plate, P2 deflection and P2 rotations ``theta`` (shear strain
    ``grad w - theta``; no locking remedy, sound while the elements are not much larger
    than the thickness)."""
    basis = Basis(mesh, ElementComposite(ElementTriP2(), ElementVector(ElementTriP2())))
    N_q = np.broadcast_to(N.transpose(1, 2, 0)[:, :, :, None], (2, 2, N.shape[0], basis.X.shape[1]))

    @BilinearForm
    def stiffness(w, th, v, ps, _):
        k = sym_grad(th)
        bend = Dp * ddot((1.0 - nu) * k + nu * eye(trace(k), 2), sym_grad(ps))
        return bend + shear_stiffness * dot(grad(w) - th, grad(v) - ps)

    @BilinearForm
    def geometric(w, th, v, ps, p):
        return dot(np.einsum("ij...,j...->i...", p["N"], grad(w)), grad(v))

    def curvature(x):
        th = basis.interpolate(x)[1]
        g = th.grad.mean(axis=3)                          # (2, 2, m): d theta_i / d x_j
        return 0.5 * (g + g.transpose(1, 0, 2)).transpose(2, 0, 1)

    return basis, asm(stiffness, basis), asm(geometric, basis, N=N_q), curvature


def _supported_dofs(basis, mesh, p, supported, theory, name):
    """Dofs fixed by a simple support on the vertex mask ``supported``."""
    s = np.asarray(supported, bool)
    if s.shape != (len(p),):
        raise ValueError(f"{name}: supported must be a ({len(p)},) bool mask, got {s.shape}")
    fixed = [basis.nodal_dofs[0, np.flatnonzero(s)]]
    if theory == "mindlin":
        # w = 0 on the supported edges' midpoints too, and the hard condition: the
        # rotation along the edge is zero (dw/ds = 0), for axis-aligned edges
        f = mesh.boundary_facets()
        f = f[s[mesh.facets[:, f]].all(axis=0)]
        fixed.append(basis.facet_dofs[0, f])
        tangent = p[mesh.facets[1, f]] - p[mesh.facets[0, f]]
        tangent /= np.linalg.norm(tangent, axis=1)[:, None]
        for axis in (0, 1):
            along = np.abs(tangent[:, axis]) > 1.0 - 1e-9
            ends = mesh.facets[:, f[along]].ravel()
            fixed += [basis.nodal_dofs[1 + axis, ends], basis.facet_dofs[1 + axis, f[along]]]
        if not (np.abs(tangent).max(axis=1) > 1.0 - 1e-9).all():
            raise ValueError(f"{name}: a simple support of the Mindlin plate needs axis-aligned "
                             f"edges (its hard condition fixes the rotation along the edge)")
    return np.unique(np.concatenate(fixed))


def plate_buckling(points, triangles, membrane_force, *, thickness, E, nu, supported=None,
                   n_modes=4, theory="kirchhoff", shear_factor=5.0 / 6.0) -> PlateBuckling:
    """Linear buckling of a flat plate under a membrane force.

    points, triangles : as :func:`growth_membrane_force`.
    membrane_force : (2, 2) or (m, 2, 2) membrane force ``N`` [force/length],
        negative in compression; buckling where ``(K + lambda K_g) u = 0``.
    supported : (n,) bool, vertices held at ``w = 0`` (simply supported: the
        slopes stay free; a Mindlin plate also keeps the rotation along the
        edge at zero, the hard support, for axis-aligned edges); None = a
        free plate (``w`` pinned at three far-apart vertices against the
        rigid motions).
    n_modes : number of modes sought (at least 1).
    theory : ``"kirchhoff"`` (Morley element, no transverse shear) or
        ``"mindlin"`` (Reissner-Mindlin, P2 deflection and rotations, shear
        stiffness ``shear_factor * G * t``).
    shear_factor : [-] 5/6 (Reissner); the solid-shell's constant transverse
        shear strain corresponds to 1.

    Raises ValueError where fewer than one positive load factor exists (the
    force compresses nothing).
    """
    name = "plate_buckling"
    mesh, p, t = _mesh_tri(points, triangles, name)
    _material(E, nu, thickness, name)
    if theory not in THEORIES:
        raise ValueError(f"{name}: theory must be one of {THEORIES}, got {theory!r}")
    if not np.isfinite(shear_factor) or shear_factor <= 0:
        raise ValueError(f"{name}: shear_factor must be positive, got {shear_factor!r}")
    N = np.asarray(membrane_force, float)
    if N.shape == (2, 2):
        N = np.broadcast_to(N, (len(t), 2, 2))
    if N.shape != (len(t), 2, 2) or not np.isfinite(N).all():
        raise ValueError(f"{name}: membrane_force must be finite, (2, 2) or ({len(t)}, 2, 2), got "
                         f"shape {np.shape(membrane_force)}")
    if int(n_modes) < 1:
        raise ValueError(f"{name}: n_modes must be at least 1, got {n_modes!r}")
    Dp = E * thickness**3 / (12.0 * (1.0 - nu**2))
    if theory == "kirchhoff":
        basis, K, Kg, curvature = _kirchhoff(mesh, N, Dp, nu)
    else:
        G = E / (2.0 * (1.0 + nu))
        basis, K, Kg, curvature = _mindlin(mesh, N, Dp, nu, shear_factor * G * thickness)
    fixed = (basis.nodal_dofs[0, _free_pins(p)] if supported is None
             else _supported_dofs(basis, mesh, p, supported, theory, name))
    keep = np.setdiff1d(np.arange(basis.N), fixed)
    K_ = K[keep][:, keep].tocsc()
    G_ = (-Kg)[keep][:, keep].tocsc()
    k = min(int(n_modes) + 2, len(keep) - 2)
    # -K_g u = mu K u with K positive definite: the largest mu = 1 / lambda
    try:
        mu_, V = spla.eigsh(G_, k=k, M=K_, which="LA", ncv=min(len(keep) - 1, max(4 * k, 40)))
    except spla.ArpackNoConvergence as exc:
        # a force that compresses nothing leaves only the (many) zero eigenvalues of the
        # rotations, which ARPACK may not resolve; whatever converged is judged below
        mu_, V = exc.eigenvalues, exc.eigenvectors
    # round-off of a zero eigenvalue is small against the entry scale of -K_g / K
    scale = abs(G_).max() / abs(K_).max()
    pos = np.flatnonzero(mu_ > 1e-10 * scale) if len(mu_) else np.array([], int)
    if len(pos) == 0:
        raise ValueError(f"{name}: no positive load factor: the membrane force compresses nothing")
    order = pos[np.argsort(-mu_[pos])][: int(n_modes)]
    full = np.zeros((len(order), basis.N))
    full[:, keep] = V[:, order].T
    w_nodes = full[:, basis.nodal_dofs[0]]
    # scale to max |w| = 1 at the vertices, positive at the extreme
    scale = w_nodes[np.arange(len(order)), np.abs(w_nodes).argmax(axis=1)]
    full /= scale[:, None]
    return PlateBuckling(factors=1.0 / mu_[order], modes=w_nodes / scale[:, None],
                         curvatures=np.stack([curvature(x) for x in full]),
                         areas=_mesh.triangle_areas(np.c_[p, np.zeros(len(p))], t), dofs=full)


def growth_buckling(points, triangles, growth, *, thickness, E, nu, n_modes=4,
                    theory="kirchhoff", shear_factor=5.0 / 6.0) -> PlateBuckling:
    """Buckling of a free flat sheet under isotropic growth ``growth (n,)`` [-].

    ``factors[j] * growth`` is the growth at which mode j appears.  Arguments
    as :func:`growth_membrane_force` and :func:`plate_buckling`.
    """
    N = growth_membrane_force(points, triangles, growth, thickness=thickness, E=E, nu=nu)
    return plate_buckling(points, triangles, N, thickness=thickness, E=E, nu=nu, n_modes=n_modes,
                          theory=theory, shear_factor=shear_factor)


@dataclass(frozen=True)
class OnsetBracket:
    """The first load factor of a plate from below and from above.

    lower : Kirchhoff (Morley), which approaches from below [-].
    upper : Reissner-Mindlin (P2, conforming), which approaches from above
        for a thin plate [-].
    """

    lower: float
    upper: float

    @property
    def gap(self) -> float:
        """``upper / lower - 1`` [-]: for a thin plate a bound on the mesh error of either."""
        return self.upper / self.lower - 1.0


def onset_bracket(points, triangles, membrane_force, *, thickness, E, nu, supported=None,
                  shear_factor=5.0 / 6.0) -> OnsetBracket:
    """First buckling load factor by two discretisations that err on opposite sides.

    Morley's element is nonconforming, and its plate eigenvalues converge from
    below (Rannacher, Numer. Math. 33, 1979); the Mindlin plate's P2 space is
    conforming, so its Rayleigh quotient bounds the same plate's from above.
    For a thin plate (where transverse shear is negligible) the two bracket
    the exact load factor and their ``gap`` bounds the mesh error.  Measured
    (tests/test_buckling.py): a simply supported square under uniaxial
    compression at L/t = 1000 gives 0.965 / 1.052 of ``4 pi^2 D / a^2`` on
    8 x 8 and 0.9978 / 1.0031 on 32 x 32.  A large gap means that the
    Morley mode is a spurious soft one: the arc ridge's band (1 x 4, grown
    on |y| < 0.1, L/t = 100) on 10 squares per unit buckles, for Morley,
    first into a twist of the band at 0.43 of the Mindlin plate's first
    load; on 40 per unit the two agree to 1 %.  Arguments as
    :func:`plate_buckling`.  For a thick sheet transverse shear lowers the
    upper value below the Kirchhoff load, so ``gap`` can be negative.
    """
    common = dict(thickness=thickness, E=E, nu=nu, supported=supported, n_modes=1)
    lower = plate_buckling(points, triangles, membrane_force, theory="kirchhoff", **common)
    upper = plate_buckling(points, triangles, membrane_force, theory="mindlin",
                           shear_factor=shear_factor, **common)
    return OnsetBracket(float(lower.factors[0]), float(upper.factors[0]))


def mode_surface(points, mode, amplitude=1e-4):
    """A flat mesh lifted by ``amplitude * mode``: (n, 3) points [length].

    With a small amplitude the surface measures of :mod:`skfgrow.measures`
    (e.g. ``directional_curvature``) read the mode's linearised curvature
    times ``amplitude`` from the same operator as a simulated shape.
    """
    p = np.asarray(points, float)[:, :2]
    w = np.asarray(mode, float)
    if w.shape != (len(p),):
        raise ValueError(f"mode_surface: mode must have shape ({len(p)},), got {w.shape}")
    return np.c_[p, amplitude * w]


class AbsorbedGrowth:
    """Callback for :func:`skfgrow.runner.run`: the growth a scene absorbed, per template vertex.

    For a scene with one isotropic stretch species on a fixed mesh (no
    remeshing).  Reads the state's record of absorbed morphogen
    (:attr:`skfgrow.state.State.absorbed`): what a step absorbed, times the
    species' gain, stretches the target metric by ``1 + gain * absorbed``
    (compounded over the steps).

    Attributes after the run: ``times (k,)`` [s], ``heights (k,)`` (peak to
    peak z of the mid-surface [length]) and ``growth (k, n)`` (the in-plane
    growth strain ``stretch - 1`` per vertex [-]) after each step.
    """

    def __init__(self, scene):
        if len(scene.species) != 1 or scene.species[0].growth != "ISO" \
                or scene.species[0].subtype != "stretch":
            raise ValueError("AbsorbedGrowth: the scene must have one species of growth 'ISO', "
                             f"subtype 'stretch'; got {[(s.name, s.growth, s.subtype) for s in scene.species]}")
        if scene.config.remesh is not None:
            raise ValueError("AbsorbedGrowth: the scene must not remesh (the record is per vertex "
                             "of the template)")
        self.gain = scene.species[0].gain
        self._absorbed = scene.state.absorbed[:, 0].copy()
        self._log_stretch = np.zeros(scene.state.n_nodes)
        self.times, self.heights, self.growth = [], [], []

    def __call__(self, scene):
        s = scene.state
        step = s.absorbed[:, 0] - self._absorbed
        self._absorbed = s.absorbed[:, 0].copy()
        self._log_stretch += np.log1p(self.gain * step)
        mid = 0.5 * (s.rest[0] + s.rest[1])
        self.times.append(float(s.time))
        self.heights.append(float(np.ptp(mid[:, 2])))
        self.growth.append(np.expm1(self._log_stretch))
