"""Batched element kernels of the triangular solid-shell.

Everything here is vectorised over elements.  The element's 18 unknowns are
*mid-surface* displacements ``m_a`` and *director* changes ``d_a`` (a = 0, 1, 2)::

    u(xi, zeta) = sum_a N_a(xi) (m_a + zeta/2 d_a),   m_a = (u_front + u_back)/2,
                                                        d_a = u_front - u_back.

This is the same space as the thesis's front/back nodes (an exact change of
basis, see :func:`front_back_transform`), but it keeps the thickness-stretch
mode (huge stiffness E A / t) on its own unknowns.  In front/back unknowns that
mode is the difference of two nodes, the bending deflection their sum, and at
L/t = 1e4 the two stiffnesses differ by ~1e12: a Cholesky factorisation then
loses most digits of the deflection.  In mid/director unknowns the ratio is
carried by the diagonal and a direct solver is unaffected (van der Sluis).

Strains are built from covariant components in the wedge's natural
coordinates ``(xi1, xi2, zeta)``, optionally replaced by assumed strains, then
rotated into a local orthonormal lamina frame ``(t1, t2, n)`` in Voigt form
``[e11, e22, e33, g12, g23, g13]``:

* transverse shear ``e13, e23``: MITC3 tying (Lee & Bathe 2004) at every
  Gauss level -- removes transverse-shear locking;
* thickness strain ``e33``: evaluated on the three vertex lines and
  interpolated with N_a -- removes curvature-thickness (trapezoidal) locking;
* plane-stress lamina law (:meth:`LinearElastic.voigt_shell`) -- removes
  Poisson thickness locking;
* Lyly-Stenberg-type shear scaling ``t^2 / (t^2 + alpha h^2)`` -- makes the
  element uniform in L/t on coarse meshes.

With all of these switched off (formulation ``"plain"``) the kernel is the
thesis's element and equals the scikit-fem form in :mod:`skfgrow.shell.forms`.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .material import LinearElastic
from .quadrature import SHAPE_DERIVATIVES, ShellQuadrature, shape_functions, shell_quadrature

__all__ = ["Formulation", "FORMULATIONS", "get_formulation", "ElementGeometry",
           "element_geometry", "element_stiffness", "element_forces",
           "strain_displacement", "front_back_transform", "to_front_back",
           "VOIGT_PAIRS"]

#: Voigt index -> (i, j) tensor index pair.
VOIGT_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2))

# MITC3 tying points (r, s): A = (1/2, 0) for e13, B = (0, 1/2) for e23, C = (1/2, 1/2) for both.
_TYING = np.array([[0.5, 0.0], [0.0, 0.5], [0.5, 0.5]])


@dataclass(frozen=True)
class Formulation:
    """Which strain treatments the element uses.

    shear : ``"displacement"`` (plain) or ``"mitc3"``.
    thickness : ``"displacement"`` (plain) or ``"ans"`` (assumed e33 from the vertex lines).
    constitutive : ``"3d"`` (isotropic 3D law) or ``"shell"`` (plane stress in the lamina).
    shear_stabilization : alpha of the shear scaling t^2 / (t^2 + alpha h^2); 0 = off.
    quadrature : ``"gauss"`` or ``"thesis"`` (the +-2/3 levels of the original code).
    """

    name: str
    shear: str = "displacement"
    thickness: str = "displacement"
    constitutive: str = "3d"
    shear_stabilization: float = 0.0
    quadrature: str = "gauss"

    def __post_init__(self):
        if self.shear not in ("displacement", "mitc3"):
            raise ValueError(f"Formulation: unknown shear treatment {self.shear!r}")
        if self.thickness not in ("displacement", "ans"):
            raise ValueError(f"Formulation: unknown thickness treatment {self.thickness!r}")
        if self.constitutive not in ("3d", "shell"):
            raise ValueError(f"Formulation: unknown constitutive law {self.constitutive!r}")
        if not (np.isfinite(self.shear_stabilization) and self.shear_stabilization >= 0):
            raise ValueError("Formulation: shear_stabilization must be finite and >= 0")

    @property
    def rule(self) -> ShellQuadrature:
        return shell_quadrature(self.quadrature)


FORMULATIONS = {
    "plain": Formulation("plain"),
    "ans": Formulation("ans", shear="mitc3", thickness="ans", constitutive="shell",
                       shear_stabilization=0.2),
}


def get_formulation(formulation) -> Formulation:
    """Return a :class:`Formulation` from a name or pass one through."""
    if isinstance(formulation, Formulation):
        return formulation
    try:
        return FORMULATIONS[formulation]
    except (KeyError, TypeError):
        raise ValueError(f"unknown formulation {formulation!r}; "
                         f"choose one of {sorted(FORMULATIONS)}") from None


@dataclass
class ElementGeometry:
    """Per-element, per-point quantities of a batch of wedges (rest configuration).

    B : (m, 9, 6, 18) local-frame Voigt strain per mid/director unknown.
    dV : (m, 9) volume weights det(J) w [m^3].
    frame : (m, 9, 3, 3) rows t1, t2, n of the lamina frame at each point.
    shear_factor : (m,) transverse-shear scaling (1 when unstabilised).
    """

    B: np.ndarray
    dV: np.ndarray
    frame: np.ndarray
    shear_factor: np.ndarray


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _covariant_B(G, psi):
    """d e_ij / d u_{A,c} for all Voigt pairs.

    G : (..., 3 i, 3 c) covariant basis vectors (rows).
    psi : (..., 6 A, 3 i) derivative of the shape function of unknown A w.r.t. xi_i.
    Returns (..., 6 p, 6 A, 3 c) with the tensor (not engineering) components.
    """
    out = np.empty(G.shape[:-2] + (6, psi.shape[-2], 3))
    for p, (i, j) in enumerate(VOIGT_PAIRS):
        out[..., p, :, :] = 0.5 * (G[..., None, i, :] * psi[..., :, j, None]
                                   + G[..., None, j, :] * psi[..., :, i, None])
    return out


def _psi(N, zeta):
    """Shape-function derivatives of the 6 mid/director unknowns, (k, 6, 3)."""
    k = N.shape[0]
    psi = np.zeros((k, 6, 3))
    psi[:, :3, :2] = SHAPE_DERIVATIVES
    psi[:, 3:, :2] = 0.5 * zeta[:, None, None] * SHAPE_DERIVATIVES
    psi[:, 3:, 2] = 0.5 * N
    return psi


def _covariant_basis(M, D, xi, zeta):
    """Rows G_1, G_2, G_3 at points (xi, zeta): (m, k, 3, 3)."""
    GM = np.einsum("ak,eax->ekx", SHAPE_DERIVATIVES, M)      # (m, 2, 3)
    GD = np.einsum("ak,eax->ekx", SHAPE_DERIVATIVES, D)
    N = shape_functions(xi)                                   # (k, 3)
    G = np.empty((M.shape[0], len(zeta), 3, 3))
    G[:, :, :2] = GM[:, None] + 0.5 * zeta[None, :, None, None] * GD[:, None]
    G[:, :, 2] = 0.5 * np.einsum("ka,eax->ekx", N, D)
    return G


def _voigt_rotation(T):
    """Q (..., 6, 6) mapping covariant tensor Voigt e_ij to local engineering Voigt.

    T[..., k, i] = t_k . G^i, so that eps_kl = T_ki T_lj e_ij.
    """
    Q = np.empty(T.shape[:-2] + (6, 6))
    for r, (k, l) in enumerate(VOIGT_PAIRS):
        eng = 1.0 if k == l else 2.0
        for p, (i, j) in enumerate(VOIGT_PAIRS):
            if i == j:
                Q[..., r, p] = eng * T[..., k, i] * T[..., l, i]
            else:
                Q[..., r, p] = eng * (T[..., k, i] * T[..., l, j] + T[..., k, j] * T[..., l, i])
    return Q


def _cross(a, b):
    """Cross product of (..., 3) arrays (faster than np.cross for small last axes)."""
    return np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                     a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                     a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)


def _dot(a, b):
    return np.einsum("...i,...i->...", a, b)


def _shear_factor(M, D, alpha):
    if alpha <= 0:
        return np.ones(M.shape[0])
    t = np.linalg.norm(D, axis=-1).mean(axis=1)
    h = np.linalg.norm(M[:, [1, 2, 0]] - M, axis=-1).max(axis=1)
    return t**2 / (t**2 + alpha * h**2)


def _assumed_minus_displacement(M, D, G, psi, rule, f):
    """Covariant corrections (assumed - displacement-based) of e33, e23, e13.

    Returns (m, 9, 3, 6, 3) for the components [e33, e23, e13] or None.
    """
    if f.thickness != "ans" and f.shear != "mitc3":
        return None
    m, nq = G.shape[0], G.shape[1]
    disp = np.empty((m, nq, 3, 6, 3))
    # e33 = G3 . u,zeta ; e_a3 = 1/2 (G_a . u,zeta + G3 . u,a)
    disp[:, :, 0] = G[:, :, None, 2, :] * psi[None, :, :, 2, None]
    for out, a in ((1, 1), (2, 0)):
        disp[:, :, out] = 0.5 * (G[:, :, None, a, :] * psi[None, :, :, 2, None]
                                 + G[:, :, None, 2, :] * psi[None, :, :, a, None])
    corr = np.zeros_like(disp)
    if f.thickness == "ans":
        # e33 on vertex line a: (D_a / 2) . (d_a / 2), interpolated with N_a.
        corr[:, :, 0, 3:, :] = 0.25 * rule.N[None, :, :, None] * D[:, None, :, :] - disp[:, :, 0, 3:, :]
        corr[:, :, 0, :3, :] = -disp[:, :, 0, :3, :]
    if f.shear == "mitc3":
        for z in np.unique(rule.zeta):
            sel = np.nonzero(rule.zeta == z)[0]
            zt = np.full(3, z)
            Gt = _covariant_basis(M, D, _TYING, zt)           # (m, 3 tying points, 3, 3)
            pt = _psi(shape_functions(_TYING), zt)            # (3, 6, 3)
            def e_a3(k, a):
                return 0.5 * (Gt[:, k, None, a, :] * pt[None, k, :, 2, None]
                              + Gt[:, k, None, 2, :] * pt[None, k, :, a, None])
            e13_A, e23_B = e_a3(0, 0), e_a3(1, 1)
            c = e_a3(2, 0) - e_a3(2, 1) - e13_A + e23_B        # (m, 6, 3)
            r = rule.xi[sel, 0][None, :, None, None]
            s = rule.xi[sel, 1][None, :, None, None]
            corr[:, sel, 2] = e13_A[:, None] + c[:, None] * s - disp[:, sel, 2]
            corr[:, sel, 1] = e23_B[:, None] - c[:, None] * r - disp[:, sel, 1]
    return corr


def strain_displacement(M, D, formulation="ans") -> ElementGeometry:
    """Strain-displacement operators of wedges with mid nodes M and directors D.

    Parameters
    ----------
    M : (m, 3, 3) rest mid-surface positions of the triangle vertices [m].
    D : (m, 3, 3) rest directors (front - back) at the vertices [m].
    formulation : name or :class:`Formulation`.

    The displacement-based strain is the symmetric part of the displacement
    gradient in the lamina frame, built from the local Cartesian gradients of
    the shape functions; assumed components enter as covariant corrections
    rotated with the 3 columns of the tensor transformation that they touch.
    """
    f = get_formulation(formulation)
    rule = f.rule
    M = np.asarray(M, dtype=float)
    D = np.asarray(D, dtype=float)
    m, nq = M.shape[0], rule.zeta.size
    G = _covariant_basis(M, D, rule.xi, rule.zeta)            # (m, 9, 3, 3) rows G_i
    psi = _psi(rule.N, rule.zeta)                             # (9, 6, 3)

    c12 = _cross(G[:, :, 0], G[:, :, 1])
    detJ = _dot(c12, G[:, :, 2])
    if np.any(detJ <= 0):
        bad = np.unique(np.nonzero(detJ <= 0)[0])
        raise ValueError(f"inverted or degenerate wedge(s) in the rest configuration: "
                         f"elements {bad[:10].tolist()}{' ...' if bad.size > 10 else ''}")
    contra = np.stack([_cross(G[:, :, 1], G[:, :, 2]), _cross(G[:, :, 2], G[:, :, 0]), c12],
                      axis=-2) / detJ[..., None, None]        # rows G^i
    n = c12 / np.linalg.norm(c12, axis=-1, keepdims=True)
    t1 = G[:, :, 0] / np.linalg.norm(G[:, :, 0], axis=-1, keepdims=True)
    frame = np.stack([t1, _cross(n, t1), n], axis=-2)        # (m, 9, 3, 3) rows t1, t2, n
    T = np.matmul(frame, np.swapaxes(contra, -1, -2))         # T_kl = t_k . G^l
    grad = np.matmul(psi[None], np.swapaxes(T, -1, -2))       # (m, 9, 6 A, 3 k) local gradients

    B = np.empty((m, nq, 6, 6, 3))
    for r, (k, l) in enumerate(VOIGT_PAIRS):
        B[:, :, r] = grad[:, :, :, k, None] * frame[:, :, None, l, :]
        if k != l:
            B[:, :, r] += grad[:, :, :, l, None] * frame[:, :, None, k, :]

    corr = _assumed_minus_displacement(M, D, G, psi, rule, f)
    if corr is not None:
        # Columns of the tensor rotation for the covariant pairs (2,2), (1,2), (0,2).
        for r, (k, l) in enumerate(VOIGT_PAIRS):
            eng = 1.0 if k == l else 2.0
            q33 = eng * T[:, :, k, 2] * T[:, :, l, 2]
            q23 = eng * (T[:, :, k, 1] * T[:, :, l, 2] + T[:, :, k, 2] * T[:, :, l, 1])
            q13 = eng * (T[:, :, k, 0] * T[:, :, l, 2] + T[:, :, k, 2] * T[:, :, l, 0])
            B[:, :, r] += (q33[..., None, None] * corr[:, :, 0] + q23[..., None, None] * corr[:, :, 1]
                           + q13[..., None, None] * corr[:, :, 2])
    return ElementGeometry(B=B.reshape(m, nq, 6, 18), dV=detJ * rule.weight, frame=frame,
                           shear_factor=_shear_factor(M, D, f.shear_stabilization))


def element_geometry(M, D, formulation="ans") -> ElementGeometry:
    """Alias of :func:`strain_displacement` (kept for readability at call sites)."""
    return strain_displacement(M, D, formulation)


def _material_matrices(geom: ElementGeometry, material: LinearElastic, formulation):
    """Per-element constitutive matrices (m, 6, 6) including the shear scaling."""
    f = get_formulation(formulation)
    C = material.voigt_shell() if f.constitutive == "shell" else material.voigt_3d()
    Ce = np.broadcast_to(C, (geom.B.shape[0], 6, 6)).copy()
    Ce[:, 4, 4] *= geom.shear_factor
    Ce[:, 5, 5] *= geom.shear_factor
    return Ce


def element_stiffness(geom: ElementGeometry, material: LinearElastic, formulation="ans"):
    """Element stiffness matrices (m, 18, 18) in mid/director unknowns [N/m]."""
    Ce = _material_matrices(geom, material, formulation)
    m, nq = geom.dV.shape
    CB = np.matmul(Ce[:, None] * geom.dV[:, :, None, None], geom.B)     # (m, 9, 6, 18)
    return np.matmul(geom.B.reshape(m, nq * 6, 18).transpose(0, 2, 1),
                     CB.reshape(m, nq * 6, 18))


def element_forces(geom: ElementGeometry, material: LinearElastic, strain, formulation="ans"):
    """Nodal forces of a prescribed strain field, (m, 18) in mid/director unknowns [N].

    ``f_A = sum_q B_q^T C strain_q dV_q`` -- the plastic forces of thesis 3.6
    when ``strain`` is the plastic strain.  ``strain`` is (m, 9, 6) local-frame
    engineering Voigt, or (m, 9, 3, 3) tensors in the local frames.
    """
    strain = np.asarray(strain, dtype=float)
    if strain.ndim == 4:
        strain = tensor_to_voigt(strain)
    Ce = _material_matrices(geom, material, formulation)
    stress = np.einsum("ers,eqs->eqr", Ce, strain) * geom.dV[:, :, None]
    return np.einsum("eqrk,eqr->ek", geom.B, stress)


def tensor_to_voigt(t):
    """(..., 3, 3) symmetric tensors -> (..., 6) engineering Voigt."""
    return np.stack([t[..., 0, 0], t[..., 1, 1], t[..., 2, 2],
                     t[..., 0, 1] + t[..., 1, 0], t[..., 1, 2] + t[..., 2, 1],
                     t[..., 0, 2] + t[..., 2, 0]], axis=-1)


def voigt_to_tensor(v):
    """(..., 6) engineering Voigt -> (..., 3, 3) symmetric tensors."""
    v = np.asarray(v)
    t = np.empty(v.shape[:-1] + (3, 3))
    t[..., 0, 0], t[..., 1, 1], t[..., 2, 2] = v[..., 0], v[..., 1], v[..., 2]
    t[..., 0, 1] = t[..., 1, 0] = 0.5 * v[..., 3]
    t[..., 1, 2] = t[..., 2, 1] = 0.5 * v[..., 4]
    t[..., 0, 2] = t[..., 2, 0] = 0.5 * v[..., 5]
    return t


def front_back_transform() -> np.ndarray:
    """(18, 18) S with u_middir = S u_frontback for one element.

    Element front/back order: front nodes 0-2 then back nodes 0-2 (3 comps each);
    mid/director order: m_0..m_2 then d_0..d_2.  m = (f + b)/2, d = f - b.
    """
    I9 = np.eye(9)
    return np.block([[0.5 * I9, 0.5 * I9], [I9, -I9]])


def to_front_back(K_md):
    """Transform (m, 18, 18) matrices from mid/director to front/back unknowns."""
    S = front_back_transform()
    return S.T @ K_md @ S
