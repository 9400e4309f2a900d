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

Speed (benchmarks/assembly.py, docs/benchmarks_element.md).  Every covariant
strain component is linear in the element's rest vectors with constant
coefficients: dN is constant, so G_1, G_2 depend on the Gauss level only and
G_3 on the in-plane point only, and the in-plane strains of a level are the
same at its three points.  The lamina frame makes t_k . G^i lower triangular,
so the tensor rotation has 20 instead of 36 terms.  Work is done in batches
of :data:`BATCH` elements so that intermediates stay in cache, and
:class:`ElementGeometry` builds its full ``B`` (0.4 GB at 50k elements) only
when it is read: :func:`element_stiffness` and :func:`element_forces` rebuild
B batch by batch instead.  The direct, unbatched construction is kept as
:func:`_strain_displacement_reference`, the oracle of the batched one.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..blocks import block_ranges
from ..checks import is_real
from .inversion import InvertedWedgeError
from .material import LinearElastic
from .quadrature import SHAPE_DERIVATIVES, ShellQuadrature, shape_functions, shell_quadrature

__all__ = ["Formulation", "FORMULATIONS", "get_formulation", "ElementGeometry",
           "element_geometry", "element_stiffness", "element_forces", "element_stiffness_and_forces",
           "lamina_rotation",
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
        if not (is_real(self.shear_stabilization) and np.isfinite(self.shear_stabilization)
                and self.shear_stabilization >= 0):
            raise ValueError(f"Formulation: shear_stabilization must be a finite number >= 0, got "
                             f"{self.shear_stabilization!r}")
        if self.quadrature not in ("gauss", "thesis"):
            raise ValueError(f"Formulation: unknown quadrature {self.quadrature!r}; use 'gauss' or 'thesis'")

    @property
    def rule(self) -> ShellQuadrature:
        return shell_quadrature(self.quadrature)


FORMULATIONS = {
    "plain": Formulation("plain"),
    "ans": Formulation("ans", shear="mitc3", thickness="ans", constitutive="shell",
                       shear_stabilization=0.2),
    # the same without the shear stabilisation: locks in bending at L/t >= 1000 on coarse
    # meshes, but its directors follow the mid-surface normal (docs/method.md, director tilt)
    "ans-unstabilised": Formulation("ans-unstabilised", shear="mitc3", thickness="ans",
                                    constitutive="shell", shear_stabilization=0.0),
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


#: Elements per batch: a batch's B (9 x 6 x 18 doubles per element) then stays in L2.
BATCH = 256


class ElementGeometry:
    """Per-element, per-point quantities of a batch of wedges (rest configuration).

    B : (m, 9, 6, 18) local-frame Voigt strain per mid/director unknown.
    dV : (m, 9) volume weights det(J) w [m^3].
    frame : (m, 9, 3, 3) rows t1, t2, n of the lamina frame at each point.
    shear_factor : (m,) transverse-shear scaling (1 when unstabilised).

    :func:`strain_displacement` keeps the rest vectors (M, D) and builds ``B``
    on first access (then caches it); the stiffness and force kernels rebuild
    it batch by batch (:meth:`batches`), so it never has to be held in full.
    Constructing one from an explicit ``B`` (the original fields) still works.
    """

    def __init__(self, B=None, dV=None, frame=None, shear_factor=None, *,
                 M=None, D=None, formulation=None):
        if B is None and (M is None or D is None or formulation is None):
            raise ValueError("ElementGeometry needs B, or the rest vectors M, D and a formulation")
        self._B = B
        self.dV = dV
        self.frame = frame
        self.shear_factor = shear_factor
        self._M, self._D = M, D
        self._formulation = None if formulation is None else get_formulation(formulation)

    @property
    def B(self) -> np.ndarray:
        if self._B is None:
            B = np.empty((self.n_elements, 9, 6, 18))
            for s0, s1, Bb in self.batches():
                B[s0:s1] = Bb
            self._B = B
        return self._B

    @B.setter
    def B(self, value):
        # an explicitly set B is what the kernels must use: forget the rest vectors
        self._B = value
        self._M = self._D = None

    @property
    def n_elements(self) -> int:
        return int(self.dV.shape[0])

    def batches(self, size: int | None = None):
        """Yield ``(start, stop, B[start:stop])`` over the elements.

        Slices the cached full B where it exists, else rebuilds each batch into
        one reused buffer (valid until the next iteration).
        """
        size = BATCH if size is None else int(size)
        m = self.n_elements
        if self._B is not None:
            for s0, s1 in block_ranges(m, size):
                yield s0, s1, self._B[s0:s1]
            return
        f = self._formulation
        zl, xi = _rule_structure(f.rule)
        buf = np.empty((min(size, m), 9, 6, 18))
        for s0, s1 in block_ranges(m, size):
            Bb = buf[:s1 - s0]
            _batch_B(self._M[s0:s1], self._D[s0:s1], f, zl, xi, Bb)
            yield s0, s1, Bb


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


def _rule_structure(rule: ShellQuadrature):
    """(zeta of the 3 levels (3,), the 3 in-plane points (3, 2)) of a 3 x 3 rule."""
    if not (np.array_equal(rule.level, np.repeat(np.arange(3), 3))
            and np.array_equal(rule.inplane, np.tile(np.arange(3), 3))):
        raise ValueError("the shell rule must be ordered q = 3 * level + inplane")
    return rule.zeta[::3].copy(), rule.xi[:3].copy()


def _level_basis(M, D, zl, xi):
    """Covariant basis split by what it depends on.

    Returns G0, G1 (mb, 3 levels, 3): in-plane vectors per Gauss level (dN is
    constant, so they do not depend on the in-plane point); G2 (mb, 3 points, 3):
    the thickness vector per in-plane point (it does not depend on zeta).
    """
    GM = M[:, 1:] - M[:, :1]
    GD = D[:, 1:] - D[:, :1]
    hz = 0.5 * zl[None, :, None]
    G0 = GM[:, None, 0] + hz * GD[:, None, 0]
    G1 = GM[:, None, 1] + hz * GD[:, None, 1]
    G2 = np.matmul(0.5 * shape_functions(xi), D)
    return G0, G1, G2


def _norm(v):
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def _rotation_terms(G0, G1, G2):
    """Non-zero entries of T_ki = t_k . G^i (lower triangular) from the level basis.

    G0, G1 (m, 3 l, 3), G2 (m, 3 j, 3) as returned by :func:`_level_basis`.
    Returns T00, T10, T11 (m, 3 l) and T20, T21, T22 (m, 3 l, 3 j).
    """
    # dot products by components: einsum's generic loops are slower on these short axes
    def dot(u, v):
        return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]
    c12 = _cross(G0, G1)
    a12, l0 = np.sqrt(dot(c12, c12)), np.sqrt(dot(G0, G0))
    n = c12 / a12[..., None]
    G2j = G2[:, None]                                          # (m, 1, 3 j, 3)
    inv = 1.0 / dot(c12[:, :, None], G2j)                      # 1 / det J, (m, 3 l, 3 j)
    T00 = 1.0 / l0
    T10 = -dot(G0, G1) / (l0 * a12)
    T11 = l0 / a12
    T20 = dot(_cross(n, G1)[:, :, None], G2j) * inv            # n . (G2 x G3) / det J
    T21 = dot(_cross(G0, n)[:, :, None], G2j) * inv            # n . (G3 x G1) / det J
    T22 = a12[:, :, None] * inv
    return T00, T10, T11, T20, T21, T22


def lamina_rotation(M, D, formulation="ans") -> np.ndarray:
    """T (m, 9, 3, 3) with T[e, q, k, i] = t_k . G^i at the integration points.

    The rotation from covariant tensor components to the lamina frames
    (eps_kl = T_ki T_lj e_ij) that the element kernels use; lower triangular
    because t1 || G_1 and n || G^3, and computed from the same formulas, so
    strains rotated with it match the element's B to the last bit.
    """
    f = get_formulation(formulation)
    zl, xi = _rule_structure(f.rule)
    M = np.asarray(M, dtype=float)
    D = np.asarray(D, dtype=float)
    T00, T10, T11, T20, T21, T22 = _rotation_terms(*_level_basis(M, D, zl, xi))
    m = M.shape[0]
    T = np.zeros((m, 3, 3, 3, 3))
    T[:, :, :, 0, 0] = T00[:, :, None]
    T[:, :, :, 1, 0] = T10[:, :, None]
    T[:, :, :, 1, 1] = T11[:, :, None]
    T[:, :, :, 2, 0] = T20
    T[:, :, :, 2, 1] = T21
    T[:, :, :, 2, 2] = T22
    return T.reshape(m, 9, 3, 3)


def _tied_rows(D, G0x, G1x, k0, k1):
    """MITC3 rows e13 at A, e23 at B and c = e13(C) - e23(C) - e13(A) + e23(B), (mb, 3 l, 18).

    The assumed shears of the points are e13 = e13(A) + c s, e23 = e23(B) - c r.
    """
    Nt = shape_functions(_TYING)
    wt = np.zeros((3, 18))
    wt[:, 9:] = np.repeat(0.5 * Nt, 3, axis=-1)
    G2t = np.tile(np.matmul(0.5 * Nt, D), 6)                   # G_3 at the tying points

    def ea3(Gax, k, p):
        return 0.5 * (wt[p] * Gax + k * G2t[:, None, p])      # (mb, 3 l, 18)
    e13A, e23B = ea3(G0x, k0, 0), ea3(G1x, k1, 1)
    c = ea3(G0x, k0, 2) - ea3(G1x, k1, 2) - e13A + e23B
    return e13A, e23B, c


def _batch_covariant(M, D, f: Formulation, zl, xi, level_rows=False):
    """Covariant strain rows and frame rotation of one batch (see :func:`_batch_B`).

    Returns T00, T10, T11 (mb, 3 l, 1, 1), T20, T21, T22 (mb, 3 l, 3 j, 1) and the
    covariant rows e00, e11, e01 (mb, 3 l, 1, 18), e22 (mb, 1, 3 j, 18),
    e02, e12 (mb, 3 l, 3 j, 18) over the flat 18 = (A, c) unknown axis.

    Covariant components e_ij (with the assumed ones substituted) are rotated
    to the lamina frame, eps_kl = T_ki T_lj e_ij with T_ki = t_k . G^i.  Since
    t1 || G_1 and n || G^3, T is lower triangular, and its in-plane block
    depends on the level only:  T00 = 1/|G1|, T10 = -G1.G2 / (|G1| |G1 x G2|),
    T11 = |G1| / |G1 x G2|.

    Every covariant row is an outer product of a constant coefficient over
    the 6 unknowns A and a geometric vector over the 3 components c; both are
    expanded once to the flat 18 = (A, c) axis ("x" arrays) so that all the
    arithmetic runs along contiguous rows of 18.
    """
    mb = M.shape[0]
    dN = SHAPE_DERIVATIVES
    G0, G1, G2 = _level_basis(M, D, zl, xi)
    T00, T10, T11, T20, T21, T22 = _rotation_terms(G0, G1, G2)

    def x(v):                      # (..., 3 c) -> (..., 18): v[c] at every (A, c)
        return np.tile(v, 6)

    def coef(k):                   # (..., 6 A) -> (..., 18): k[A] at every (A, c)
        return np.repeat(k, 3, axis=-1)

    # psi_{A,a} per level: dN for mid unknowns, zeta/2 dN for directors
    s = np.ones((3, 6))
    s[:, 3:] = 0.5 * zl[:, None]
    k0 = coef(s * np.tile(dN[:, 0], 2))                       # (3 l, 18)
    k1 = coef(s * np.tile(dN[:, 1], 2))
    G0x, G1x = x(G0), x(G1)                                   # (mb, 3 l, 18)
    e00 = k0 * G0x
    e11 = k1 * G1x
    e01 = 0.5 * (k1 * G0x + k0 * G1x)
    # psi_{A,3}: 0 for mid unknowns, N_a / 2 for directors
    Nj = shape_functions(xi)                                  # (3 j, 3 a)
    w2 = np.zeros((3, 18))
    w2[:, 9:] = coef(0.5 * Nj)
    G2x = x(G2)                                               # (mb, 3 j, 18)
    # thickness strain, in-plane point only
    if f.thickness == "ans":
        # E_33 on the vertex lines, (D_a / 2) . (d_a / 2), interpolated with N_a
        e22 = np.zeros((mb, 3, 18))
        e22[:, :, 9:] = (0.5 * w2[:, 9:]) * D.reshape(mb, 1, 9)
    else:
        e22 = w2 * G2x
    # transverse shears e_a3 = 1/2 (G_a psi_{A,3} + G_3 psi_{A,a})
    if f.shear == "mitc3":
        e13A, e23B, c = _tied_rows(D, G0x, G1x, k0, k1)
        if level_rows:
            return (T00, T10, T11, T20, T21, T22), (e00, e01, e11, e13A, e23B, c), e22
        c = c[:, :, None]
        e02 = e13A[:, :, None] + c * xi[None, None, :, 1, None]
        e12 = e23B[:, :, None] - c * xi[None, None, :, 0, None]
    else:
        e02 = 0.5 * (w2[None, None] * G0x[:, :, None] + k0[None, :, None] * G2x[:, None])
        e12 = 0.5 * (w2[None, None] * G1x[:, :, None] + k1[None, :, None] * G2x[:, None])
    T00, T10, T11 = (t[:, :, None, None] for t in (T00, T10, T11))
    return (T00, T10, T11, T20[..., None], T21[..., None], T22[..., None],
            e00[:, :, None], e11[:, :, None], e01[:, :, None], e22[:, None], e02, e12)


def _transverse_rows(a, b, cc, e00, e11, e01, e22, e02, e12):
    """f_2j = T_2i e_ij (j = 0, 1, 2): the third row of T applied first."""
    y = a * e00 + b * e01 + cc * e02
    z = a * e01 + b * e11 + cc * e12
    w = a * e02 + b * e12 + cc * e22
    return y, z, w


def _batch_B(M, D, f: Formulation, zl, xi, out):
    """Write the (mb, 9, 6, 18) strain-displacement operators of one batch into ``out``.

    eps_kl = T_ki T_lj e_ij with T lower triangular (see :func:`_batch_covariant`).
    """
    _fill_B(_batch_covariant(M, D, f, zl, xi), out)


def _fill_B(cov, out):
    """B (mb, 9, 6, 18) into ``out`` from the terms of :func:`_batch_covariant`."""
    T00, T10, T11, a, b, cc, e00, e11, e01, e22, e02, e12 = cov
    B = out.reshape(out.shape[0], 3, 3, 6, 18)
    y, z, w = _transverse_rows(a, b, cc, e00, e11, e01, e22, e02, e12)
    B[:, :, :, 2] = a * y + b * z + cc * w
    B[:, :, :, 4] = (2.0 * T10) * y + (2.0 * T11) * z
    B[:, :, :, 5] = (2.0 * T00) * y
    B[:, :, :, 0] = (T00 * T00) * e00
    B[:, :, :, 1] = (T10 * T10) * e00 + (T11 * T11) * e11 + (2.0 * T10 * T11) * e01
    B[:, :, :, 3] = (2.0 * T00) * (T10 * e00 + T11 * e01)


_IN_PLANE, _TRANSVERSE = [0, 1, 3], [2, 4, 5]


def _splits_by_rows(C) -> bool:
    """True if C couples neither {e11, e22, g12} with {e33, g23, g13} nor the latter among themselves."""
    return (not np.any(C[np.ix_(_IN_PLANE, _TRANSVERSE)])
            and not np.any(C[np.ix_(_TRANSVERSE, _TRANSVERSE)] - np.diag(np.diag(C)[_TRANSVERSE])))


def _batch_weighted_rows(M, D, f: Formulation, zl, xi, dV, sf, C, out):
    """Rows X (mb, 36, 18) with K_e = X^T X, for a C that :func:`_splits_by_rows`.

    The in-plane rows (e11, e22, g12) are the same at the three points of a
    level, so their share of K is B_l^T C B_l summed over dV of the level:
    3 x 3 rows weighted by the Cholesky factor of that block of C.  The other
    three rows meet a diagonal C and are scaled by sqrt(C_rr dV_q) per point
    (27 rows).  36 rows instead of 54, no separate C B pass, no full B.
    (With MITC3 and the vertex-line e33, :func:`_batch_level_rows` builds the
    same rows faster.)
    """
    _weighted_rows(_batch_covariant(M, D, f, zl, xi), dV, sf, C, out)


def _weighted_rows(cov, dV, sf, C, out):
    """:func:`_batch_weighted_rows` from the terms of :func:`_batch_covariant`."""
    T00, T10, T11, a, b, cc, e00, e11, e01, e22, e02, e12 = cov
    mb = out.shape[0]
    d = dV.reshape(mb, 3, 3)
    s2 = np.sqrt(C[2, 2] * d)[..., None]
    s4 = np.sqrt(C[4, 4] * d * sf[:, None, None])[..., None]
    s5 = np.sqrt(C[5, 5] * d * sf[:, None, None])[..., None]
    y, z, w = _transverse_rows(a, b, cc, e00, e11, e01, e22, e02, e12)
    Xp = out[:, 9:].reshape(mb, 3, 3, 3, 18)
    Xp[:, :, :, 0] = (a * s2) * y + (b * s2) * z + (cc * s2) * w
    Xp[:, :, :, 1] = (2.0 * T10 * s4) * y + (2.0 * T11 * s4) * z
    Xp[:, :, :, 2] = (2.0 * T00 * s5) * y
    # in-plane rows per level, then sqrt(sum_j dV) L^T
    T00, T10, T11 = T00[:, :, 0], T10[:, :, 0], T11[:, :, 0]    # (mb, 3 l, 1)
    e00, e11, e01 = e00[:, :, 0], e11[:, :, 0], e01[:, :, 0]    # (mb, 3 l, 18)
    r0 = (T00 * T00) * e00
    r1 = (T10 * T10) * e00 + (T11 * T11) * e11 + (2.0 * T10 * T11) * e01
    r3 = (2.0 * T00) * (T10 * e00 + T11 * e01)
    rows = (r0, r1, r3)
    Lt = np.linalg.cholesky(C[np.ix_(_IN_PLANE, _IN_PLANE)]).T
    sw = np.sqrt(d.sum(axis=2))[:, :, None]                   # (mb, 3 l, 1)
    Xl = out[:, :9].reshape(mb, 3, 3, 18)
    for k in range(3):
        acc = Lt[k, k] * rows[k]
        for r in range(k + 1, 3):
            if Lt[k, r]:
                acc = acc + Lt[k, r] * rows[r]
        Xl[:, :, k] = sw * acc


def strain_displacement(M, D, formulation="ans") -> ElementGeometry:
    """Strain-displacement operators of wedges with mid nodes M and directors D.

    Parameters
    ----------
    M : (m, 3, 3) rest mid-surface positions of the triangle vertices [m].
    D : (m, 3, 3) rest directors (front - back) at the vertices [m].
    formulation : name or :class:`Formulation`.

    The strains are the covariant components in the wedge's natural
    coordinates (assumed ones substituted where the formulation says so),
    rotated into the lamina frame.  ``B`` is built lazily, see
    :class:`ElementGeometry`; ``dV``, ``frame`` and ``shear_factor`` at once.
    Raises :class:`~skfgrow.shell.inversion.InvertedWedgeError` (a ValueError)
    naming the elements whose rest wedge is inverted.
    """
    f = get_formulation(formulation)
    rule = f.rule
    M = np.ascontiguousarray(M, dtype=np.float64)
    D = np.ascontiguousarray(D, dtype=np.float64)
    if M.ndim != 3 or M.shape[1:] != (3, 3) or D.shape != M.shape:
        raise ValueError(f"M and D must both have shape (m, 3, 3), got {M.shape} and {D.shape}")
    m = M.shape[0]
    zl, xi = _rule_structure(rule)
    G0, G1, G2 = _level_basis(M, D, zl, xi)
    c12 = _cross(G0, G1)
    detJ = np.einsum("eli,eji->elj", c12, G2).reshape(m, 9)
    if np.any(detJ <= 0):
        bad = np.unique(np.nonzero(detJ <= 0)[0])
        raise InvertedWedgeError(f"inverted or degenerate wedge(s) in the rest configuration: "
                                 f"elements {bad[:10].tolist()}{' ...' if bad.size > 10 else ''}", bad)
    n = c12 / _norm(c12)[..., None]
    t1 = G0 / _norm(G0)[..., None]
    frame = np.repeat(np.stack([t1, _cross(n, t1), n], axis=-2), 3, axis=1)   # level-only
    return ElementGeometry(dV=detJ * rule.weight, frame=frame,
                           shear_factor=_shear_factor(M, D, f.shear_stabilization),
                           M=M, D=D, formulation=f)


def _strain_displacement_reference(M, D, formulation="ans") -> ElementGeometry:
    """Direct, unbatched construction of :func:`strain_displacement`: its oracle.

    Slow (broadcasts over tiny trailing axes and 0.4 GB temporaries at 50k
    elements); kept only to check the batched kernel against.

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
        raise InvertedWedgeError(f"inverted or degenerate wedge(s) in the rest configuration: "
                                 f"elements {bad[:10].tolist()}{' ...' if bad.size > 10 else ''}", bad)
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
    Ce = np.broadcast_to(C, (geom.n_elements, 6, 6)).copy()
    Ce[:, 4, 4] *= geom.shear_factor
    Ce[:, 5, 5] *= geom.shear_factor
    return Ce


def _apply_material(C, Bb, w, ws, out):
    """out[:, q, r] = sum_s C_rs w_q B[:, q, s] for one batch (C's zeros skipped).

    C : (6, 6).  Bb, out : (mb, 9, 6, 18).  w : (mb, 9, 1) weights; ws : the
    same times the shear factor, used for the transverse-shear diagonal (4, 4), (5, 5).
    """
    tmp = np.empty(Bb.shape[:2] + Bb.shape[3:])
    for r in range(6):
        first = True
        for s in np.flatnonzero(C[r]):
            weight = (ws if r == s and r >= 4 else w) * C[r, s]
            if first:
                np.multiply(weight, Bb[:, :, s], out=out[:, :, r])
                first = False
            else:
                np.multiply(weight, Bb[:, :, s], out=tmp)
                out[:, :, r] += tmp
        if first:
            out[:, :, r] = 0.0


def element_stiffness(geom: ElementGeometry, material: LinearElastic, formulation="ans"):
    """Element stiffness matrices (m, 18, 18) in mid/director unknowns [N/m].

    ``K = sum_q B_q^T C B_q dV_q``, batch by batch so that a batch's operators
    stay in cache.  With the plane-stress lamina law (``"ans"``) and a geometry
    from :func:`strain_displacement`, ``K = X^T X`` with 36 weighted rows per
    element (:func:`_batch_level_rows` for MITC3 with the vertex-line e33, else
    :func:`_batch_weighted_rows`); otherwise B, C B and B^T (C B).
    """
    f = get_formulation(formulation)
    C = material.voigt_shell() if f.constitutive == "shell" else material.voigt_3d()
    m, nq = geom.dV.shape
    K = np.empty((m, 18, 18))
    if geom._M is not None and _splits_by_rows(C):
        # plane-stress lamina law: in-plane rows per level, no full B (see _batch_weighted_rows)
        fg = geom._formulation
        zl, xi = _rule_structure(fg.rule)
        X = np.empty((min(BATCH, m), 36, 18))
        rows = _batch_level_rows if _level_rows_apply(fg, C) else _batch_weighted_rows
        for s0, s1 in block_ranges(m, BATCH):
            Xb = X[:s1 - s0]
            rows(geom._M[s0:s1], geom._D[s0:s1], fg, zl, xi, geom.dV[s0:s1],
                 geom.shear_factor[s0:s1], C, Xb)
            np.matmul(Xb.transpose(0, 2, 1), Xb, out=K[s0:s1])
        return K
    CB = None
    for s0, s1, Bb in geom.batches():
        mb = s1 - s0
        if CB is None or CB.shape[0] != mb:
            CB = np.empty((mb, nq, 6, 18))
        w = geom.dV[s0:s1, :, None]
        _apply_material(C, Bb, w, w * geom.shear_factor[s0:s1, None, None], CB)
        np.matmul(Bb.reshape(mb, nq * 6, 18).transpose(0, 2, 1), CB.reshape(mb, nq * 6, 18),
                  out=K[s0:s1])
    return K


def _level_rows_apply(f: Formulation, C) -> bool:
    """Whether :func:`_batch_level_rows` applies: MITC3 shear, vertex-line e33, plane-stress law."""
    return f.shear == "mitc3" and f.thickness == "ans" and _splits_by_rows(C)


def _batch_level_rows(M, D, f: Formulation, zl, xi, dV, sf, C, out, stress=None, forces=None):
    """Weighted rows X (mb, 36, 18) with K_e = X^T X as a product Gamma Q per level.

    With MITC3 shear and the vertex-line thickness strain every covariant row
    of a point is a combination of nine rows per Gauss level, Q_l =
    [e00, e01, e11, e13(A), e23(B), c, e33_0, e33_1, e33_2] (the first six
    constant over the level, e33_j constant over the levels):
    e13 = e13(A) + c s_j, e23 = e23(B) - c r_j.  The 12 weighted rows of a
    level (3 in-plane rows, as in :func:`_batch_weighted_rows`, and 3
    transverse rows at each of its 3 points) are then X_l = Gamma_l Q_l with
    a small coefficient matrix Gamma_l (12 x 9) per level: one batched
    product instead of full-width arithmetic on every point's rows.

    If ``stress`` (mb, 9, 6) is given, ``forces`` (mb, 18) receives B^T stress
    (see :func:`_batch_forces`), contracted on the same nine rows.
    """
    (T00, T10, T11, T20, T21, T22), rows, e22 = _batch_covariant(M, D, f, zl, xi, level_rows=True)
    mb = M.shape[0]
    Q = np.empty((mb, 3, 9, 18))
    for k, r in enumerate(rows):
        Q[:, :, k] = r
    Q[:, :, 6:] = e22[:, None]
    r_, s_ = xi[:, 0], xi[:, 1]                               # in-plane points (r_j, s_j)
    d = dV.reshape(mb, 3, 3)
    s2 = np.sqrt(C[2, 2] * d)
    s4 = np.sqrt(C[4, 4] * d * sf[:, None, None])
    s5 = np.sqrt(C[5, 5] * d * sf[:, None, None])
    a, b, cc = T20, T21, T22                                  # (mb, 3 l, 3 j)
    A0, A1, A2 = T00[:, :, None], T10[:, :, None], T11[:, :, None]
    # coefficients over Q of f_2j rows y = T_2i e_i0, z = T_2i e_i1, w = T_2i e_i2 (mb, 3 l, 3 j, 9)
    y = np.zeros((mb, 3, 3, 9))
    z = np.zeros((mb, 3, 3, 9))
    w = np.zeros((mb, 3, 3, 9))
    y[..., 0], y[..., 1], y[..., 3], y[..., 5] = a, b, cc, cc * s_
    z[..., 1], z[..., 2], z[..., 4], z[..., 5] = a, b, cc, -cc * r_
    w[..., 3], w[..., 4], w[..., 5] = a, b, a * s_ - b * r_
    for j in range(3):
        w[:, :, j, 6 + j] = cc[:, :, j]
    Gam = np.empty((mb, 3, 12, 9))
    Gt = Gam[:, :, 3:].reshape(mb, 3, 3, 3, 9)               # (l, j, row 2 | 4 | 5, k)
    Gt[:, :, :, 0] = s2[..., None] * (a[..., None] * y + b[..., None] * z + cc[..., None] * w)
    Gt[:, :, :, 1] = s4[..., None] * (2.0 * A1[..., None] * y + 2.0 * A2[..., None] * z)
    Gt[:, :, :, 2] = s5[..., None] * (2.0 * A0[..., None] * y)
    # in-plane rows e11, e22, g12 of a level over (e00, e01, e11), weighted by sqrt(sum_j dV) L^T
    T00, T10, T11 = T00[..., None], T10[..., None], T11[..., None]
    zero = np.zeros_like(T00)
    ip = (np.concatenate([T00 * T00, zero, zero], axis=-1),
          np.concatenate([T10 * T10, 2.0 * T10 * T11, T11 * T11], axis=-1),
          np.concatenate([2.0 * T00 * T10, 2.0 * T00 * T11, zero], axis=-1))   # (mb, 3 l, 3)
    Lt = np.linalg.cholesky(C[np.ix_(_IN_PLANE, _IN_PLANE)]).T
    sw = np.sqrt(d.sum(axis=2))[:, :, None]
    Gam[:, :, :3, 3:] = 0.0
    for k in range(3):
        acc = Lt[k, k] * ip[k]
        for r in range(k + 1, 3):
            if Lt[k, r]:
                acc = acc + Lt[k, r] * ip[r]
        Gam[:, :, k, :3] = sw * acc
    np.matmul(Gam, Q, out=out.reshape(mb, 3, 12, 18))
    if stress is not None:
        st = stress.reshape(mb, 3, 3, 6)
        S00, S11, S22, S01, S12, S02 = _pull_back(A0, A1, A2, a, b, cc, tuple(st[..., r] for r in range(6)))
        phi = np.empty((mb, 3, 9))
        phi[..., 0] = S00.sum(axis=2)
        phi[..., 1] = 2.0 * S01.sum(axis=2)
        phi[..., 2] = S11.sum(axis=2)
        phi[..., 3] = 2.0 * S02.sum(axis=2)
        phi[..., 4] = 2.0 * S12.sum(axis=2)
        phi[..., 5] = 2.0 * (S02 @ s_ - S12 @ r_)
        phi[..., 6:] = S22
        np.matmul(phi.reshape(mb, 1, 27), Q.reshape(mb, 27, 18), out=forces[:, None])


def _voigt_strain(geom: ElementGeometry, strain) -> np.ndarray:
    """``strain`` as (m, nq, 6) engineering Voigt: given so, or as (m, nq, 3, 3)
    tensors in the local frames; ValueError naming both accepted shapes otherwise."""
    strain = np.asarray(strain, dtype=float)
    if strain.ndim == 4:
        strain = tensor_to_voigt(strain)
    m, nq = geom.dV.shape
    if strain.shape != (m, nq, 6):
        raise ValueError(f"strain must have shape ({m}, {nq}, 6) or ({m}, {nq}, 3, 3), got {strain.shape}")
    return strain


def _weighted_stress(geom: ElementGeometry, C, strain):
    """C strain dV (m, 9, 6) with the shear scaling on the transverse-shear rows.

    Only for a C whose shear rows 4, 5 are diagonal (:func:`_splits_by_rows`).
    """
    stress = np.einsum("rs,eqs->eqr", C, strain)
    stress[..., 4:] *= geom.shear_factor[:, None, None]
    stress *= geom.dV[:, :, None]
    return stress


def _pull_back(T00, T10, T11, T20, T21, T22, s):
    """Covariant-basis components S = T^T sigma T of symmetric tensors.

    T entries as from :func:`_rotation_terms` (any shapes that broadcast);
    ``s`` is the tuple (s00, s11, s22, s01, s12, s02) of lamina-frame
    components.  Returns (S00, S11, S22, S01, S12, S02).  With T lower
    triangular, T^T sigma T costs 27 products instead of 54.
    """
    s00, s11, s22, s01, s12, s02 = s
    # v_j = sigma u_j with u_j the columns of T: u_0 = (T00, T10, T20), u_1 = (0, T11, T21), u_2 = (0, 0, T22)
    v20, v21, v22 = T22 * s02, T22 * s12, T22 * s22
    v10, v11, v12 = T11 * s01 + T21 * s02, T11 * s11 + T21 * s12, T11 * s12 + T21 * s22
    v00 = T00 * s00 + T10 * s01 + T20 * s02
    v01 = T00 * s01 + T10 * s11 + T20 * s12
    v02 = T00 * s02 + T10 * s12 + T20 * s22
    return (T00 * v00 + T10 * v01 + T20 * v02,
            T11 * v11 + T21 * v12,
            T22 * v22,
            T00 * v10 + T10 * v11 + T20 * v12,
            T11 * v21 + T21 * v22,
            T00 * v20 + T10 * v21 + T20 * v22)


def _batch_forces(cov, stress, out):
    """f = B^T stress (mb, 18) of one batch, contracted in covariant components.

    ``stress`` (mb, 9, 6) engineering-Voigt stress times the volume weight.
    The strain power sigma : d eps equals S^ij d e_ij with S = T^T sigma T, so
    the forces are the covariant rows of :func:`_batch_covariant` weighted by
    S (summed over the points where a row is constant) -- B is never formed.
    """
    T00, T10, T11, T20, T21, T22, e00, e11, e01, e22, e02, e12 = cov
    mb = stress.shape[0]
    st = stress.reshape(mb, 3, 3, 6)
    S00, S11, S22, S01, S12, S02 = _pull_back(T00[..., 0], T10[..., 0], T11[..., 0], T20[..., 0],
                                              T21[..., 0], T22[..., 0],
                                              tuple(st[..., r] for r in range(6)))
    # rows constant over the in-plane points (e00, e11, e01) or the levels (e22)
    np.einsum("el,elx->ex", S00.sum(axis=2), e00[:, :, 0], out=out)
    out += np.einsum("el,elx->ex", S11.sum(axis=2), e11[:, :, 0])
    out += np.einsum("el,elx->ex", 2.0 * S01.sum(axis=2), e01[:, :, 0])
    out += np.einsum("ej,ejx->ex", S22.sum(axis=1), e22[:, 0])
    out += np.einsum("elj,eljx->ex", 2.0 * S02, e02)
    out += np.einsum("elj,eljx->ex", 2.0 * S12, e12)


def element_stiffness_and_forces(geom: ElementGeometry, material: LinearElastic, strain,
                                 formulation="ans"):
    """:func:`element_stiffness` and :func:`element_forces` in one pass over the batches.

    Returns ``(K (m, 18, 18) [N/m], f (m, 18) [N])``; ``strain`` as for
    :func:`element_forces`.  A growth step needs both for the same geometry:
    with the plane-stress lamina law each batch's covariant rows are built
    once and serve the 36 weighted rows of K (``K = X^T X``, see
    :func:`_batch_level_rows` and :func:`_batch_weighted_rows`) and the
    forces, contracted in covariant components (:func:`_batch_forces`), so B
    is never formed; otherwise the two functions run one after the other.
    Equal to them to round-off.
    """
    f = get_formulation(formulation)
    C = material.voigt_shell() if f.constitutive == "shell" else material.voigt_3d()
    strain = _voigt_strain(geom, strain)
    m, nq = geom.dV.shape
    if geom._M is None or not _splits_by_rows(C):
        return element_stiffness(geom, material, f), element_forces(geom, material, strain, f)
    fg = geom._formulation
    zl, xi = _rule_structure(fg.rule)
    stress = _weighted_stress(geom, C, strain)
    K = np.empty((m, 18, 18))
    fe = np.empty((m, 18))
    X = np.empty((min(BATCH, m), 36, 18))
    level = _level_rows_apply(fg, C)
    for s0, s1 in block_ranges(m, BATCH):
        Xb = X[:s1 - s0]
        if level:
            _batch_level_rows(geom._M[s0:s1], geom._D[s0:s1], fg, zl, xi, geom.dV[s0:s1],
                              geom.shear_factor[s0:s1], C, Xb, stress[s0:s1], fe[s0:s1])
        else:
            cov = _batch_covariant(geom._M[s0:s1], geom._D[s0:s1], fg, zl, xi)
            _weighted_rows(cov, geom.dV[s0:s1], geom.shear_factor[s0:s1], C, Xb)
            _batch_forces(cov, stress[s0:s1], fe[s0:s1])
        np.matmul(Xb.transpose(0, 2, 1), Xb, out=K[s0:s1])
    return K, fe


def element_forces(geom: ElementGeometry, material: LinearElastic, strain, formulation="ans"):
    """Nodal forces of a prescribed strain field, (m, 18) in mid/director unknowns [N].

    ``f_A = sum_q B_q^T C strain_q dV_q`` -- the plastic forces of thesis 3.6
    when ``strain`` is the plastic strain.  ``strain`` is (m, 9, 6) local-frame
    engineering Voigt, or (m, 9, 3, 3) tensors in the local frames.
    """
    strain = _voigt_strain(geom, strain)
    m, nq = geom.dV.shape
    Ce = _material_matrices(geom, material, formulation)
    stress = np.matmul(Ce[:, None], strain[..., None])[..., 0] * geom.dV[:, :, None]   # (m, 9, 6)
    out = np.empty((m, 18))
    for s0, s1, Bb in geom.batches():
        mb = s1 - s0
        np.matmul(stress[s0:s1].reshape(mb, 1, nq * 6), Bb.reshape(mb, nq * 6, 18),
                  out=out[s0:s1, None, :])
    return out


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
