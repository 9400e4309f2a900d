"""Plastic forces and plastic embedding (thesis 3.6-3.7).

The residual plastic strain of every integration point is kept as a target
metric (see :mod:`skfgrow.shell.metric`).  One embedding step:

1. residual strain  e = (g_hat - g(X)) / 2 in covariant components, rotated
   to the lamina frames (local Cartesian, Voigt);
2. plastic forces   f_p = sum_q B_q^T C e_q dV_q  (thesis eq. 3.13 with the
   plastic stress);
3. implicit step on the REST configuration (thesis eq. 3.10 with f = f_p):
   (M + h C_damp + h^2 K) v = M v_prev + h f_p,  X <- X + h v.
   Pinned vertices keep v = 0;
4. the residual follows automatically: it is recomputed from the unchanged
   target and the new rest geometry (the thesis's decrement
   eps <- sym(eps) - (sym(R) - I) is the first-order form of this).

The multiplicative-decomposition variant (``SceneConfig(embedding="multiplicative")``,
its world solved by :class:`skfgrow.corotation.CorotatedWorld`)
keeps the rest configuration fixed and solves the world configuration with
the accumulated plastic strain as an eigenstrain in a corotated linear
element -- the approach the thesis's ablation (4.6) compares against.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from time import perf_counter
from typing import NamedTuple

import numpy as np

from .blocks import block_ranges
from .dynamics import TopologySolver
from .shell.geometry import front_back_to_mid_dir, lump_volume_shares, nodal_volume_shares
from .shell.inversion import InvertedWedgeError
from .shell.kernels import (_cross, _dot, _level_basis, _norm, _psi, _pull_back, _rotation_terms,
                            _material_matrices, _rule_structure, element_forces,
                            element_stiffness_and_forces, get_formulation, strain_displacement,
                            voigt_to_tensor)
from .shell.material import LinearElastic
from .shell import metric as _shell_metric
from .shell.metric import element_frame, level_metric, point_rotations
from .shell.quadrature import shell_quadrature
from .solvers import SolverError

__all__ = ["RestGeometry", "rest_geometry", "initial_target", "residual_strain", "residual_voigt",
           "add_growth", "plastic_forces", "residual_energy", "residual_stress", "EmbeddingSolver",
           "lumped_masses"]


@dataclass
class RestGeometry:
    """Element quantities of the current rest configuration.

    M, D : (m, 3, 3) mid positions and directors of the element vertices.
    geom : :class:`skfgrow.shell.kernels.ElementGeometry` (B, dV, lamina frames).
    G : (m, 9, 3, 3) covariant basis rows at the integration points.
    metric : (m, 9, 3, 3) assumed covariant metric.
    frame : (m, 3, 3) element frames (rows t1, t2, n).

    :attr:`rotation` (the lamina-frame rotation T_ki = t_k . G^i) is derived
    on first use and kept: the residual strain, the growth update and the
    geometric stiffness of one step all need it.
    """

    M: np.ndarray
    D: np.ndarray
    geom: object
    G: np.ndarray
    metric: np.ndarray
    frame: np.ndarray
    _rotation: tuple | None = field(default=None, init=False, repr=False, compare=False)
    #: set by :func:`rest_geometry`: G_1, G_2 and the lamina frames per level, G_3 per point
    _levels: bool = field(default=False, init=False, repr=False, compare=False)

    @property
    def rotation(self) -> tuple:
        """Non-zero entries (T00, T10, T11, T20, T21, T22), each (m, 9), of T_ki = t_k . G^i.

        T is lower triangular because the lamina frame has t1 || G_1 and
        n || G_1 x G_2 (the formulas of :func:`skfgrow.shell.kernels._rotation_terms`).
        """
        if self._rotation is None and getattr(self.geom, "_M", None) is not None:
            # per level / in-plane point, with the element kernels' own formulas
            zl, xi = _rule_structure(self.geom._formulation.rule)
            T00, T10, T11, T20, T21, T22 = _rotation_terms(*_level_basis(self.M, self.D, zl, xi))
            m = self.M.shape[0]
            self._rotation = tuple(np.repeat(t, 3, axis=1) for t in (T00, T10, T11)) + tuple(
                t.reshape(m, 9) for t in (T20, T21, T22))
        if self._rotation is None:
            G0, G1, G2 = (np.ascontiguousarray(self.G[:, :, i]) for i in range(3))
            c12 = _cross(G0, G1)
            a12, l0 = _norm(c12), _norm(G0)
            n = c12 / a12[..., None]
            inv = 1.0 / _dot(c12, G2)                                 # 1 / det J
            self._rotation = (1.0 / l0, -_dot(G0, G1) / (l0 * a12), l0 / a12,
                              _dot(_cross(n, G1), G2) * inv,           # n . (G2 x G3) / det J
                              _dot(_cross(G0, n), G2) * inv,           # n . (G3 x G1) / det J
                              a12 * inv)
        return self._rotation

    def rotation_matrix(self) -> np.ndarray:
        """T (m, 9, 3, 3) with T[e, q, k, i] = t_k . G^i (see :attr:`rotation`)."""
        T00, T10, T11, T20, T21, T22 = self.rotation
        T = np.zeros(self.G.shape)
        T[..., 0, 0], T[..., 1, 0], T[..., 1, 1] = T00, T10, T11
        T[..., 2, 0], T[..., 2, 1], T[..., 2, 2] = T20, T21, T22
        return T


def rest_geometry(rest, triangles, formulation="ans") -> RestGeometry:
    """Evaluate the rest configuration ``rest`` (2, n, 3) front/back."""
    f = get_formulation(formulation)
    M = 0.5 * (rest[0] + rest[1])[triangles]
    D = (rest[0] - rest[1])[triangles]
    geom = strain_displacement(M, D, f)
    # one covariant basis (per level / per in-plane point) for G and the metric
    G, metric = level_metric(M, D, f)
    rg = RestGeometry(M=M, D=D, geom=geom, G=G, metric=metric, frame=element_frame(M))
    rg._levels = True
    return rg


def initial_target(rg: RestGeometry) -> np.ndarray:
    """Stress-free target metric: the current metric itself."""
    return rg.metric.copy()


def _push_forward(rotation, e):
    """Lamina-frame engineering Voigt (m, 9, 6) of covariant tensors e (m, 9, 3, 3).

    eps_kl = T_ki T_lj e_ij with T lower triangular (``rotation`` =
    :attr:`RestGeometry.rotation`); only the symmetric part of e counts, as in
    the full product T e T^T followed by :func:`tensor_to_voigt`.
    """
    T00, T10, T11, T20, T21, T22 = rotation
    e00, e11, e22 = e[..., 0, 0], e[..., 1, 1], e[..., 2, 2]
    e01 = 0.5 * (e[..., 0, 1] + e[..., 1, 0])
    e12 = 0.5 * (e[..., 1, 2] + e[..., 2, 1])
    e02 = 0.5 * (e[..., 0, 2] + e[..., 2, 0])
    # rows w_k = (T e)_k
    w00, w01, w02 = T00 * e00, T00 * e01, T00 * e02
    w10, w11, w12 = T10 * e00 + T11 * e01, T10 * e01 + T11 * e11, T10 * e02 + T11 * e12
    w20 = T20 * e00 + T21 * e01 + T22 * e02
    w21 = T20 * e01 + T21 * e11 + T22 * e12
    w22 = T20 * e02 + T21 * e12 + T22 * e22
    out = np.empty(e.shape[:-2] + (6,))
    out[..., 0] = w00 * T00
    out[..., 1] = w10 * T10 + w11 * T11
    out[..., 2] = w20 * T20 + w21 * T21 + w22 * T22
    out[..., 3] = 2.0 * (w00 * T10 + w01 * T11)
    out[..., 4] = 2.0 * (w10 * T20 + w11 * T21 + w12 * T22)
    out[..., 5] = 2.0 * (w00 * T20 + w01 * T21 + w02 * T22)
    return out


def residual_voigt(rg: RestGeometry, target) -> np.ndarray:
    """Residual plastic strain (m, 9, 6), engineering Voigt in the lamina frames of the points."""
    rotation, metric = rg.rotation, rg.metric
    target = np.asarray(target, dtype=float)
    m = metric.shape[0]
    out = np.empty(metric.shape[:2] + (6,))
    # in blocks of elements whose arrays stay in cache (the same values as one pass)
    for s0, s1 in block_ranges(m, _shell_metric.METRIC_BLOCK):
        out[s0:s1] = _push_forward([t[s0:s1] for t in rotation], 0.5 * (target[s0:s1] - metric[s0:s1]))
    return out


def residual_strain(rg: RestGeometry, target) -> np.ndarray:
    """Residual plastic strain (m, 9, 3, 3) in the lamina frames of the points."""
    return voigt_to_tensor(residual_voigt(rg, target))


def residual_in_element_frame(rg: RestGeometry, target) -> np.ndarray:
    """Residual plastic strain (m, 9, 3, 3) in element-frame components."""
    R = point_rotations(rg.geom.frame, rg.frame)
    eps = residual_strain(rg, target)
    return np.swapaxes(R, -1, -2) @ eps @ R


def add_growth(rg: RestGeometry, target, increment) -> np.ndarray:
    """Target metric after a growth increment A (m, 9, 3, 3) given in element frames.

    Growth by the small strain A stretches the target's base vectors by
    (I + A).  In covariant form g_hat <- (I + A_m) g_hat (I + A_m)^T with the
    mixed components (A_m)_i^k = G_i . A G^k.  Written this way the update
    acts on the *assumed* metric itself, so isotropic growth A = a I scales
    every component (tied ones included) by (1 + a)^2 and a stress-free
    sheet grows into an exact similarity.
    """
    # A_m = (G F^T) (R A R^T) (F G^-1) with the point-frame components R A R^T,
    # R = F E^T; F^T F = I leaves (G E^T) A (E G^-1), and E G^-1 = (E F^T) T
    # with the lower-triangular T = F G^-1 of the rest geometry.
    G, F = rg.G, rg.geom.frame
    m = G.shape[0]
    E = rg.frame[:, None]                                         # (m, 1, 3, 3)
    Et = np.ascontiguousarray(np.swapaxes(rg.frame, -1, -2))
    if rg._levels:
        # G_1, G_2 and the lamina frames depend on the level only, G_3 on the
        # in-plane point only: 9 distinct rows of G . E^T, E F^T once per level
        rows = np.concatenate([G[:, 0::3, 0], G[:, 0::3, 1], G[:, :3, 2]], axis=1)   # (m, 9, 3)
        U = np.matmul(rows, Et).reshape(m, 3, 3, 3)                # (m, row kind, l or j, 3)
        GE = np.empty((m, 3, 3, 3, 3))
        GE[:, :, :, 0] = U[:, 0, :, None]
        GE[:, :, :, 1] = U[:, 1, :, None]
        GE[:, :, :, 2] = U[:, 2, None, :]
        GE = GE.reshape(m, 9, 3, 3)
        EF = np.matmul(E, np.swapaxes(F[:, 0::3], -1, -2))[:, :, None]   # (m, 3 l, 1, 3, 3)
        ET = np.matmul(EF, rg.rotation_matrix().reshape(m, 3, 3, 3, 3)).reshape(m, 9, 3, 3)
    else:
        GE = np.matmul(G, Et[:, None])                             # G_i . e_l
        ET = np.matmul(point_rotations(F, rg.frame).swapaxes(-1, -2), rg.rotation_matrix())
    I_Am = GE @ increment @ ET
    I_Am[..., 0, 0] += 1.0
    I_Am[..., 1, 1] += 1.0
    I_Am[..., 2, 2] += 1.0
    # a contiguous transpose: numpy's stacked matmul is ~2x slower on a strided operand
    return I_Am @ target @ np.ascontiguousarray(np.swapaxes(I_Am, -1, -2))


def plastic_forces(rg: RestGeometry, target, material: LinearElastic, formulation="ans"):
    """Element plastic forces (m, 18) in mid/director unknowns [N]."""
    return element_forces(rg.geom, material, residual_voigt(rg, target), formulation)


def residual_energy(rg: RestGeometry, target, material: LinearElastic, formulation="ans") -> float:
    """Elastic energy of the residual plastic strain [J]: 1/2 sum_q e_q . C e_q dV_q.

    With the transverse shear scaled as in the forces, so that the plastic
    forces are minus its gradient in the rest positions (checked by finite
    differences in the tests): the quantity the equilibrium corrections of
    :meth:`EmbeddingSolver.step` decrease.
    """
    return _strain_energy(rg, residual_voigt(rg, target), material, formulation)


def _strain_energy(rg: RestGeometry, eps, material: LinearElastic, formulation) -> float:
    """1/2 sum_q e_q . C e_q dV_q of the lamina-frame Voigt strains ``eps`` (m, 9, 6) [J]."""
    Ce = _material_matrices(rg.geom, material, formulation)
    stress = np.matmul(Ce[:, None], eps[..., None])[..., 0]
    return 0.5 * float(np.einsum("eqr,eqr,eq->", eps, stress, rg.geom.dV))


def residual_stress(rg: RestGeometry, target, material: LinearElastic, formulation="ans") -> np.ndarray:
    """Stress (m, 9, 3, 3) [Pa] of the residual plastic strain, global Cartesian components.

    The stress the plastic forces integrate: sigma = -C e of the residual
    strain e (the elastic strain is -e), with the element's constitutive
    law and its transverse-shear scaling, so f_p = -sum_q B_q^T sigma_q dV_q
    (Voigt).  Where f_p = 0 on a free sheet (no pins, loads or contact) the
    stress is self-equilibrated and its volume integral sum_q sigma_q dV_q
    vanishes (:meth:`EmbeddingSolver.force_equilibrium`; tests/test_embedding.py).
    """
    Ce = _material_matrices(rg.geom, material, formulation)
    sig = -np.einsum("ers,eqs->eqr", Ce, residual_voigt(rg, target))
    lamina = voigt_to_tensor(sig * [1.0, 1.0, 1.0, 2.0, 2.0, 2.0])   # tensor, not engineering, shears
    frame = rg.geom.frame                                             # rows t1, t2, n per point
    return np.swapaxes(frame, -1, -2) @ lamina @ frame


#: Relative eigenvalue gap below which :func:`_tension_part` hands a tensor to LAPACK.
_TENSION_GAP = 1e-3


def _tension_part(sig):
    """Positive part (..., 6) of symmetric 3 x 3 tensors given in Voigt order (..., 6).

    Tensor (not engineering) shears.  numpy's batched ``eigh`` costs ~1-2 us
    per 3 x 3, and nearly every point of a grown sheet is indefinite (in-plane
    tension beside compression), so the spectrum is computed in closed form:
    eigenvalues by the trigonometric formula, then the one eigenvector whose
    eigenvalue has the odd sign (cofactor column of S - w I, Rayleigh-quotient
    eigenvalue), and P = w v v^T (one positive) or S - w v v^T (two).  Both
    are accurate to round-off times |S| / gap, where gap separates the odd
    eigenvalue from the others; tensors with a gap below ``_TENSION_GAP`` |S|
    go to ``eigh``.  Evaluated in blocks of :data:`_TENSION_BLOCK` tensors, whose
    component arrays stay in cache (the same values as one whole-array pass).
    """
    shape = sig.shape
    s = np.asarray(sig, dtype=float).reshape(-1, 6)
    out = np.empty_like(s)
    for s0, s1 in block_ranges(len(s), _TENSION_BLOCK):
        out[s0:s1] = _tension_part_block(s[s0:s1])
    return out.reshape(shape)


#: Tensors per block of :func:`_tension_part` (8192 keep its component arrays in
#: cache: 1.9-3x faster than one pass over the 300k points of a 34k-element mesh;
#: docs/benchmarks.md, "Blocked component arithmetic").
_TENSION_BLOCK = 8192


def _tension_part_block(s):
    """:func:`_tension_part` of ``s`` (k, 6)."""
    scale = np.abs(s).max(axis=1)
    scale[scale == 0] = 1.0                         # zero tensors: all eigenvalues 0, P = 0
    a00, a11, a22, a01, a12, a02 = (s / scale[:, None]).T.copy()     # contiguous components
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    off = a01 * a01 + a12 * a12 + a02 * a02
    p = np.sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0)
    det = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
           + a02 * (a01 * a12 - b11 * a02))
    p3 = 2.0 * p ** 3
    r = np.divide(det, p3, out=np.zeros_like(det), where=p3 > 0)
    phi = np.arccos(np.clip(r, -1.0, 1.0)) / 3.0
    w1 = q + 2.0 * p * np.cos(phi)                                  # largest
    w3 = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)              # smallest
    w2 = 3.0 * q - w1 - w3
    # w3 > w2 can happen by round-off when the two are nearly equal: test w3 first
    allpos = w3 > 0                                 # P = S
    one = (w1 > 0) & (w2 <= 0) & ~allpos            # one positive eigenvalue: P = w1 v1 v1^T
    two = (w2 > 0) & ~allpos                        # two: P = S - w3 v3 v3^T
    gap = np.where(one, w1 - w2, w2 - w3)
    lapack = (one | two) & ~(gap > _TENSION_GAP * np.maximum(p, np.abs(q)))
    w = np.where(one, w1, w3)
    # eigenvector of w: the largest cofactor column of S - w I (S - w I is singular)
    c00, c11, c22 = a00 - w, a11 - w, a22 - w
    x0, y0, z0 = a01 * a12 - a02 * c11, a02 * a01 - c00 * a12, c00 * c11 - a01 * a01
    x1, y1, z1 = a01 * c22 - a02 * a12, a02 * a02 - c00 * c22, c00 * a12 - a01 * a02
    x2, y2, z2 = c11 * c22 - a12 * a12, a12 * a02 - a01 * c22, a01 * a12 - c11 * a02
    n0, n1, n2 = x0 * x0 + y0 * y0 + z0 * z0, x1 * x1 + y1 * y1 + z1 * z1, x2 * x2 + y2 * y2 + z2 * z2
    pick0 = (n0 >= n1) & (n0 >= n2)
    pick1 = ~pick0 & (n1 >= n2)
    nmax = np.maximum(np.maximum(n0, n1), n2)
    inv = 1.0 / np.sqrt(np.maximum(nmax, np.finfo(float).tiny))
    v0 = np.where(pick0, x0, np.where(pick1, x1, x2)) * inv
    v1 = np.where(pick0, y0, np.where(pick1, y1, y2)) * inv
    v2 = np.where(pick0, z0, np.where(pick1, z1, z2)) * inv
    wr = (a00 * v0 * v0 + a11 * v1 * v1 + a22 * v2 * v2
          + 2.0 * (a01 * v0 * v1 + a12 * v1 * v2 + a02 * v0 * v2)) * scale   # Rayleigh quotient
    # P = keep S + sign w v v^T: keep S where two or three eigenvalues are positive
    keep = (two | allpos).astype(float)
    wr *= np.where(one, 1.0, np.where(two, -1.0, 0.0))
    out = np.empty_like(s)
    for k, vv in enumerate((v0 * v0, v1 * v1, v2 * v2, v0 * v1, v1 * v2, v0 * v2)):
        out[:, k] = keep * s[:, k] + wr * vv
    if lapack.any():
        S = voigt_to_tensor(s[lapack] * [1, 1, 1, 2, 2, 2])
        ev, V = np.linalg.eigh(S)
        P = (V * np.maximum(ev, 0.0)[..., None, :]) @ np.swapaxes(V, -1, -2)
        out[lapack] = np.stack([P[:, 0, 0], P[:, 1, 1], P[:, 2, 2], P[:, 0, 1], P[:, 1, 2], P[:, 0, 2]],
                               axis=-1)
    return out


def _tension_part_eigh(sig):
    """Reference of :func:`_tension_part` by LAPACK (tests and benchmarks)."""
    S = voigt_to_tensor(np.asarray(sig, dtype=float) * [1, 1, 1, 2, 2, 2])
    ev, V = np.linalg.eigh(S)
    P = (V * np.maximum(ev, 0.0)[..., None, :]) @ np.swapaxes(V, -1, -2)
    return np.stack([P[..., 0, 0], P[..., 1, 1], P[..., 2, 2], P[..., 0, 1], P[..., 1, 2], P[..., 0, 2]],
                    axis=-1)


def _gradient_products(rule) -> np.ndarray:
    """P (9 q, 6 r, 6 a, 6 b) with sum_r S_qr P_qrab = psi_qa . S_q psi_qb.

    psi (9, 6, 3) are the natural-coordinate derivatives of the 6 mid/director
    shape functions; S_q a symmetric tensor in covariant-basis components
    given in Voigt order (tensor, not engineering, shears).
    """
    psi = _psi(rule.N, rule.zeta)
    P = np.empty((psi.shape[0], 6, 6, 6))
    for r, (i, j) in enumerate(((0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2))):
        P[:, r] = psi[:, :, None, i] * psi[:, None, :, j]
        if i != j:
            P[:, r] += psi[:, :, None, j] * psi[:, None, :, i]
    return P


def _geometric_blocks(rg: RestGeometry, eps, material: LinearElastic, f, tension_only=True):
    """k (m, 6, 6): the node-pair factors of the geometric stiffness (K = k x I_3).

    ``eps`` (m, 9, 6) residual strain (engineering Voigt, lamina frames).
    grad_A . sigma grad_B = psi_A . (T^T sigma T) psi_B with the lamina-frame
    gradients grad_A = T psi_A, so the stress is pulled back to covariant
    components once per point and k is one product with a constant matrix.
    """
    rule = f.rule
    C = material.voigt_shell() if f.constitutive == "shell" else material.voigt_3d()
    sig = -np.einsum("rs,eqs->eqr", C, eps)
    if tension_only:
        sig = _tension_part(sig)
    S = _pull_back(*rg.rotation, tuple(sig[..., r] for r in range(6)))
    dV = rg.geom.dV
    Sv = np.stack([c * dV for c in S], axis=-1)                  # (m, 9, 6) times dV
    m = Sv.shape[0]
    # einsum, not a BLAS product: multithreaded BLAS calls between the kernels
    # slowed the following sparse factorisation several-fold on a busy machine
    return np.einsum("ek,kab->eab", Sv.reshape(m, -1), _gradient_products(rule).reshape(-1, 6, 6))


def _add_node_blocks(K, k):
    """K (m, 18, 18) += k (m, 6, 6) x I_3 in place."""
    m = K.shape[0]
    K5 = K.reshape(m, 6, 3, 6, 3)
    for c in range(3):
        K5[:, :, c, :, c] += k
    return K


def geometric_stiffness(rg: RestGeometry, target, material: LinearElastic, formulation="ans",
                        *, tension_only: bool = True) -> np.ndarray:
    """Initial-stress (geometric) stiffness (m, 18, 18) of the residual stress field.

    K_AB = sum_q (grad phi_A . sigma_q grad phi_B) dV_q I_3 with the elastic stress
    sigma = -C e of the residual strain e.  For thin sheets the tension that
    growth leaves in a sheet makes its bending and tilting modes far stiffer
    than the material stiffness alone says; an implicit step that leaves this
    out treats that stiffness explicitly and blows up (director tilt, then
    inverted wedges) once h^2 K_geo / M is large.  Only the tensile part of
    the stress is kept (``tension_only``) so the system stays positive
    definite; compression is what drives buckling and stays explicit.  The
    geometric stiffness changes the iteration, not the fixed point.
    """
    f = get_formulation(formulation)
    k = _geometric_blocks(rg, residual_voigt(rg, target), material, f, tension_only)
    return _add_node_blocks(np.zeros((k.shape[0], 18, 18)), k)


def lumped_masses(rest, triangles, density: float, rule: str = "gauss") -> np.ndarray:
    """(2, n) front/back lumped masses of the rest configuration [kg]."""
    shares = nodal_volume_shares(rest[0], rest[1], triangles, rule)
    return lump_volume_shares(shares, triangles, rest.shape[1], density)


def _volume_shares(dV, rule: str = "gauss") -> np.ndarray:
    """(m, 2, 3) front/back shape-function integrals from the volume weights dV (m, 9)
    (as :func:`skfgrow.shell.geometry.nodal_volume_shares`, without a second
    evaluation of the covariant basis)."""
    q = shell_quadrature(rule)
    front_w = 0.5 * (1 + q.zeta)[:, None] * q.N
    back_w = 0.5 * (1 - q.zeta)[:, None] * q.N
    return np.stack([np.einsum("eq,qa->ea", dV, front_w), np.einsum("eq,qa->ea", dV, back_w)], axis=1)


#: Step [s] of the quasi-static corrections of :meth:`EmbeddingSolver.step`: long
#: enough that mass and damping only regularise the Newton step (a thin strip
#: rolls the same with 10 s and 1000 s: 0.7169 vs 0.7207 of its cylinder at the
#: end of its growth).
QUASI_STATIC_STEP = 100.0

#: Halvings the line search of an equilibrium correction tries before it drops it.
LINE_SEARCH_HALVINGS = 4


def _timed(function, clock):
    """``function`` that adds its run time [s] to ``clock[0]``."""
    def timed(*args, **kwargs):
        t0 = perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            clock[0] += perf_counter() - t0
    return timed


class _Accepted(NamedTuple):
    """What the line search of an equilibrium correction accepted."""

    rest: np.ndarray          # (2, n, 3) state [m]
    geometry: object          # its RestGeometry (None: not moved, at the minimum)
    residual: np.ndarray      # (m, 9, 6) residual strain
    energy: float             # its residual elastic energy [J]
    merit: float              # merit before the correction [J] (energy + barrier)
    decrease: float           # how much the correction lowered the merit [J]
    closest: float | None     # closest contact pair after it [m] (None without contact)
    barrier: float            # unit barrier energy B of ``rest`` (0 without contact)


class EmbeddingSolver(TopologySolver):
    """Advances the rest configuration under plastic forces; caches the topology.

    Parameters
    ----------
    triangles : (m, 3) mesh topology (rebuild the solver after a remesh).
    n_nodes : number of vertices.
    material, formulation : element definition.
    alpha, beta : Rayleigh damping C = alpha M + beta K (thesis code: 1.0, 0.05).
    solver : backend for :class:`skfgrow.solvers.LinearSolver`.
    geometric : add the tensile geometric stiffness of the residual stress to
        the step matrix (:func:`geometric_stiffness`; needed for thin sheets).
    """

    def __init__(self, triangles, n_nodes, material: LinearElastic, formulation="ans", *,
                 alpha=1.0, beta=0.05, solver="auto", geometric: bool = True):
        super().__init__(triangles, n_nodes, material, formulation, alpha=alpha, beta=beta,
                         solver=solver)
        self.geometric = bool(geometric)
        #: :class:`skfgrow.collisions.ContactReport` of the last step with contact
        self.last_contact = None
        #: equilibrium corrections made, cut short by the line search, dropped (no
        #: acceptable fraction), and steps whose corrections met the tolerance
        self.corrections = 0
        self.halved_corrections = 0
        self.dropped_corrections = 0
        self.converged_steps = 0
        #: corrections the CCD cut short (only with contact)
        self.cut_corrections = 0
        #: RestGeometry of the state the last step returned, when its corrections
        #: built it (None after a step without corrections)
        self.last_geometry = None

    def step(self, rest, velocity, target, h, *, pinned=None, rg: RestGeometry | None = None,
             timings: dict | None = None, contact=None, iterations: int = 0,
             tolerance: float = 0.0):
        """One implicit step; returns (new_rest, new_velocity, rg_old).

        rest, velocity : (2, n, 3) front/back rest positions [m] and rest velocities [m/s].
        target : (m, 9, 3, 3) target metric.
        pinned : (n,) bool, vertices whose front and back nodes do not move.
        contact : optional :class:`skfgrow.collisions.Contact`: barrier forces
            of its contact surface enter the step, and the step is shortened to
            its collision-free fraction (CCD); the pass's
            :class:`~skfgrow.collisions.ContactReport` is left in
            :attr:`last_contact`.  Its time counts as DECT (detection and
            barrier) and RESO (CCD filter).
        iterations : quasi-static corrections after the step.  Each is the same
            implicit step from rest with the long step :data:`QUASI_STATIC_STEP`
            H: (M + H C + H^2 K) v = H f_p, X <- X + H v, i.e. the Newton step
            (K + beta/H K + alpha/H M + M/H^2) dX = f_p on the plastic forces,
            with the mass as a small regulariser of the rigid motions.  Each
            correction is cut by a line search (:meth:`_line_search`: halved
            until no wedge turns inside out and the residual energy
            :func:`residual_energy` does not rise); one that no fraction makes
            acceptable, or whose matrix is too ill-conditioned to factor
            (:class:`skfgrow.solvers.SolverError`), ends the corrections (the
            state before it is returned; counted in :attr:`dropped_corrections`).
            The returned velocity is the dynamic step's.  With ``contact``
            each correction is the contact step itself (barrier linearised,
            cut to its collision-free fraction by the CCD), and its line
            search lowers the residual energy plus the barrier energy at the
            correction's stiffness
            (:meth:`skfgrow.collisions.Contact.barrier_energy`), which is
            infinite at or inside ``min_distance``; :attr:`last_contact`
            reports the whole step (the dynamic step's pairs, stiffness and
            fraction, the solves of all, the distance at the end).
        tolerance : stop the corrections once one lowers the residual energy
            (with contact: plus the barrier energy) by no more than this
            fraction of it (0: always make ``iterations``).
        """
        self.last_geometry = None
        new, v1, rg = self._step(rest, velocity, target, h, pinned, rg, timings, contact)
        if not iterations:
            return new, v1, rg
        try:
            rg_k = rest_geometry(new, self.triangles, self.formulation)
        except InvertedWedgeError:
            return new, v1, rg             # the step itself inverted: the caller reports it
        eps = residual_voigt(rg_k, target)
        energy = _strain_energy(rg_k, eps, self.material, self.formulation)
        report = self.last_contact if contact is not None else None
        solves, closest, unit_barrier = 0, None, None
        for _ in range(int(iterations)):
            try:
                trial, _, _ = self._step(new, np.zeros_like(velocity), target, QUASI_STATIC_STEP,
                                         pinned, rg_k, timings, contact, eps)
            except SolverError:
                # the long step's matrix (M + H C + H^2 (K + barrier)) can be too ill-conditioned
                # to factor where a stiff barrier meets a thin sheet; the dynamic step was not
                self.dropped_corrections += 1
                break
            barrier, stiffness, detection = None, 0.0, [0.0]
            if contact is not None:
                cut = self.last_contact
                solves += cut.iterations
                self.cut_corrections += cut.step_fraction < 1.0
                barrier, stiffness = _timed(contact.barrier_energy, detection), cut.stiffness
            t0 = perf_counter()
            found = self._line_search(new, trial - new, target, energy, barrier, stiffness, unit_barrier)
            if timings is not None:
                timings["MTXF"] = timings.get("MTXF", 0.0) + perf_counter() - t0 - detection[0]
                timings["DECT"] = timings.get("DECT", 0.0) + detection[0]
            if found is None:                  # every fraction turned a wedge inside out
                self.dropped_corrections += 1
                break
            if found.geometry is None:         # none lowered the merit: at its minimum
                self.converged_steps += 1
                break
            new, rg_k, eps, closest = found.rest, found.geometry, found.residual, found.closest
            unit_barrier = found.barrier
            self.corrections += 1
            converged = found.decrease <= tolerance * found.merit
            energy = found.energy
            if converged:
                self.converged_steps += 1
                break
        if report is not None:
            from .collisions import ContactReport
            if closest is None:                # no correction moved the state
                closest = report.min_distance
            self.last_contact = ContactReport(report.pairs, report.stiffness, report.step_fraction,
                                              closest, report.iterations + solves)
        self.last_geometry = rg_k
        return new, v1, rg

    def force_equilibrium(self, rest, target, *, pinned=None, tolerance: float = 1e-8,
                          max_iterations: int = 100):
        """The rest configuration (2, n, 3) [m] where the plastic forces vanish, from ``rest``.

        Newton-like iterations on the plastic forces alone, with the matrix of
        the corrections of :meth:`step` and no line search, until the largest
        free plastic-force component has fallen to ``tolerance`` times the
        force scale: over the node components, the largest sum of the
        magnitudes of the element forces that meet there, in ``rest`` (they
        cancel at equilibrium; round-off sits near 1e-16 of them, even where
        ``rest`` is nearly balanced already).  Pinned vertices keep their
        positions; no contact.  Returns
        (rest, residuals): residuals (k,) that largest component [N] before
        each iteration and at the end.

        This is the fixed point of the dynamics (one damped step per time step
        comes to rest only where f_p = 0).  It is not the minimum of
        :func:`residual_energy`, the merit of the corrections' line search:
        the forces freeze the lamina frames and volume weights, so they are
        its gradient only to first order in the residual strain, and where
        that strain is large and a direction soft the two states differ (a
        thick folded band: docs/method.md, "Thin sheets lag behind their
        growth").  For studies and checks, not for a run's steps: without a
        line search nothing keeps it from a buckled shape's unstable flat
        twin.  Raises RuntimeError if it has not converged in
        ``max_iterations``, :class:`~skfgrow.solvers.SolverError` if a matrix
        cannot be factored and :class:`~skfgrow.shell.inversion.InvertedWedgeError`
        if a wedge turns inside out.
        """
        n = self.n_nodes
        free = np.ones(n, bool) if pinned is None else ~np.asarray(pinned, bool)
        rest = np.asarray(rest, float)
        residuals, scale = [], None
        for _ in range(int(max_iterations) + 1):
            rg = rest_geometry(rest, self.triangles, self.formulation)
            eps = residual_voigt(rg, target)
            fe = element_forces(rg.geom, self.material, eps, self.formulation)
            if scale is None:
                scale = float(self.pattern.assemble_vector(np.abs(fe)).max())
            f = self.pattern.assemble_vector(fe)
            residuals.append(float(np.abs(f.reshape(2, n, 3)[:, free]).max()))
            if residuals[-1] <= tolerance * scale:
                return rest, np.array(residuals)
            rest, _, _ = self._step(rest, np.zeros_like(rest), target, QUASI_STATIC_STEP, pinned, rg,
                                    None, None, eps)
        raise RuntimeError(f"force_equilibrium: the plastic forces fell only to {residuals[-1]:.3e} N "
                           f"from {residuals[0]:.3e} N in {max_iterations} iterations (tolerance "
                           f"{tolerance:g} of the force scale {scale:.3e} N)")

    def _line_search(self, rest, direction, target, energy, barrier=None, stiffness=0.0,
                     barrier_at_rest=None):
        """The largest of 1, 1/2, ..., 2^-LINE_SEARCH_HALVINGS of ``direction`` that
        keeps every wedge the right way out and does not raise the merit: the
        residual energy ``energy`` [J] of ``rest``, plus, where contact acts,
        ``stiffness`` [J/m^4] times the unit barrier energy from ``barrier(x)`` =
        (B, closest distance [m]) (:meth:`skfgrow.collisions.Contact.barrier_energy`;
        ``barrier_at_rest``: B of ``rest`` if known).

        Returns a :class:`_Accepted`; one with ``geometry`` None when some
        fraction keeps the wedges but none lowers the merit (the state is at
        its minimum to round-off); None when every fraction inverts a wedge.
        Counts the halved corrections in :attr:`halved_corrections`.
        """
        def contact_energy(unit):
            return np.inf if unit == np.inf else stiffness * unit   # inf even at stiffness 0

        if barrier is not None and barrier_at_rest is None:
            barrier_at_rest = barrier(rest)[0]
        merit = energy + (contact_energy(barrier_at_rest) if barrier else 0.0)
        scale, upright = 1.0, False
        for halving in range(LINE_SEARCH_HALVINGS + 1):
            trial = rest + scale * direction
            try:
                rg = rest_geometry(trial, self.triangles, self.formulation)
            except InvertedWedgeError:
                rg = None
            if rg is not None:
                upright = True
                eps = residual_voigt(rg, target)
                strain = _strain_energy(rg, eps, self.material, self.formulation)
                unit, closest = barrier(trial) if barrier else (0.0, None)
                decrease = merit - (strain + contact_energy(unit))
                if decrease >= 0.0:
                    self.halved_corrections += halving > 0
                    return _Accepted(trial, rg, eps, strain, merit, decrease, closest, unit)
            scale *= 0.5
        if not upright:
            return None
        return _Accepted(rest, None, None, energy, merit, 0.0, None, barrier_at_rest or 0.0)

    def _step(self, rest, velocity, target, h, pinned, rg, timings, contact, eps=None):
        n = self.n_nodes
        f = self.formulation
        t0 = perf_counter()
        rg = rest_geometry(rest, self.triangles, f) if rg is None else rg
        eps = residual_voigt(rg, target) if eps is None else eps
        Ke, fe = element_stiffness_and_forces(rg.geom, self.material, eps, f)
        if self.geometric:
            _add_node_blocks(Ke, _geometric_blocks(rg, eps, self.material, f))
        K = self.pattern.assemble(Ke)
        fp = self.pattern.assemble_vector(fe)
        lumped = lump_volume_shares(_volume_shares(rg.geom.dV, f.quadrature), self.triangles, n,
                                    self.material.density)
        v0 = front_back_to_mid_dir(velocity).reshape(-1)
        t1 = perf_counter()
        if timings is not None:
            timings["MTXF"] = timings.get("MTXF", 0.0) + t1 - t0
        if contact is not None:
            v1 = self._contact_step(rest, lumped, K, v0, fp, h, pinned, contact, timings)
            return rest + h * v1, v1, rg
        v1 = self.implicit_velocity(lumped, K, v0, fp, h, pinned)
        if timings is not None:
            timings["SOLV"] = timings.get("SOLV", 0.0) + perf_counter() - t1
        return rest + h * v1, v1, rg

    def _contact_step(self, rest, lumped, K, v0, fp, h, pinned, contact, timings):
        """The implicit step with barrier forces, cut to its collision-free fraction.

        A step the CCD cuts short is solved again with the barrier linearised
        at the state the cut reached (``contact.config.iterations`` solves at
        most, a Newton iteration on the barrier; the elastic part stays
        linearised at the start): a pair that stopped the step now pushes
        back, and the rest of the sheet keeps its motion.  The barrier force
        about ``x_lin`` at the end state is ``f(x_lin) - K (x - x_lin)``, so
        ``f(x_lin) - K (x0 - x_lin)`` enters with ``x = x0 + h v`` in the step.
        Returns the (2, n, 3) velocity; :attr:`last_contact` gets the report.
        """
        from .collisions import ContactReport
        # mass per contact-surface vertex: a mid-surface vertex carries both nodes
        mass = float((lumped.sum(axis=0) if contact.surface == "mid" else lumped).mean())
        y0 = front_back_to_mid_dir(rest).reshape(-1)
        lin, pairs0 = rest, None
        clock = {"DECT": 0.0, "SOLV": 0.0, "RESO": 0.0}
        for iteration in range(1, contact.config.iterations + 1):
            t0 = perf_counter()
            fc, Kc, pairs, kappa = contact.linearise(lin, elastic_force=fp, average_mass=mass)
            if pairs0 is None:
                pairs0 = pairs
            if Kc is not None and lin is not rest:
                fc = fc - Kc @ (y0 - front_back_to_mid_dir(lin).reshape(-1))
            t1 = perf_counter()
            full = self.implicit_velocity(lumped, K, v0, fp, h, pinned, contact=(fc, Kc))
            t2 = perf_counter()
            rest1 = rest + h * full
            fraction, closest = 1.0, np.inf
            if not contact.out_of_reach(rest, rest1, pairs0):
                fraction = contact.safe_fraction(rest, rest1)
                fraction, closest = contact.clear_fraction(rest, rest1, fraction)
            clock["DECT"] += t1 - t0
            clock["SOLV"] += t2 - t1
            clock["RESO"] += perf_counter() - t2
            if fraction >= 1.0:
                break
            lin = rest + fraction * (rest1 - rest)
        if timings is not None:
            for key, value in clock.items():
                timings[key] = timings.get(key, 0.0) + value
        self.last_contact = ContactReport(pairs0, kappa, fraction, closest, iteration)
        return fraction * full if fraction < 1.0 else full
