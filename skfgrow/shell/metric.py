"""Covariant metrics of the solid-shell and the residual (plastic) strain they define.

Growth is stored as a *target metric* per integration point: the covariant
components ``g_hat_ij`` (3 x 3, natural coordinates xi1, xi2, zeta) that the
rest configuration should have.  The residual plastic strain is the
covariant Green strain of the target relative to the current rest geometry,

    e_ij = (g_hat_ij - g_ij(X)) / 2,

with the same assumed-strain treatment as the element (MITC3 tying of
g_13, g_23 and vertex-line interpolation of g_33), so that its linearisation
in X is exactly the element's strain-displacement operator.

Why a metric and not the thesis's incremental decrement
``eps <- sym(eps) - (sym(R) - I)``: metric components in natural coordinates
are invariant under rigid motion, so the residual follows every rotation of
the element exactly (a sheet that rolls up keeps its residual aligned), and
the decrement is geometrically exact rather than first order, so uniform
growth of a free sheet ends as an exact similarity.  The thesis's update is
the first-order linearisation of this one.
"""
from __future__ import annotations

import numpy as np

from ..blocks import block_ranges
from .kernels import _level_basis, _rule_structure, get_formulation
from .quadrature import SHAPE_DERIVATIVES, shape_functions

__all__ = ["covariant_basis", "assumed_metric", "level_metric", "covariant_to_local", "local_to_covariant",
           "element_frame", "point_rotations"]

_TYING = np.array([[0.5, 0.0], [0.0, 0.5], [0.5, 0.5]])


def covariant_basis(M, D, xi, zeta):
    """Rows G_1, G_2, G_3 (m, k, 3, 3) of wedges (mid nodes M, directors D) at k points."""
    GM = np.einsum("ak,eax->ekx", SHAPE_DERIVATIVES, M)
    GD = np.einsum("ak,eax->ekx", SHAPE_DERIVATIVES, D)
    N = shape_functions(xi)
    G = np.empty((M.shape[0], len(zeta), 3, 3))
    G[:, :, :2] = GM[:, None] + 0.5 * np.asarray(zeta)[None, :, None, None] * GD[:, None]
    G[:, :, 2] = 0.5 * np.einsum("ka,eax->ekx", N, D)
    return G


def assumed_metric(M, D, formulation="ans"):
    """Covariant metric g_ij (m, 9, 3, 3) at the integration points.

    Displacement-based components G_i . G_j, with g_13, g_23 tied (MITC3) and
    g_33 interpolated from the vertex lines when the formulation uses them.
    """
    f = get_formulation(formulation)
    rule = f.rule
    G = covariant_basis(M, D, rule.xi, rule.zeta)
    g = np.matmul(G, np.swapaxes(G, -1, -2))
    if f.thickness == "ans":
        # g_33 on vertex line a is |D_a|^2 / 4, interpolated with N_a
        g33_vertex = 0.25 * np.einsum("eax,eax->ea", D, D)
        g[:, :, 2, 2] = g33_vertex @ rule.N.T
    if f.shear == "mitc3":
        for z in np.unique(rule.zeta):
            sel = np.nonzero(rule.zeta == z)[0]
            Gt = covariant_basis(M, D, _TYING, np.full(3, z))
            g13_A = np.einsum("ex,ex->e", Gt[:, 0, 0], Gt[:, 0, 2])
            g23_B = np.einsum("ex,ex->e", Gt[:, 1, 1], Gt[:, 1, 2])
            g13_C = np.einsum("ex,ex->e", Gt[:, 2, 0], Gt[:, 2, 2])
            g23_C = np.einsum("ex,ex->e", Gt[:, 2, 1], Gt[:, 2, 2])
            c = g13_C - g23_C - g13_A + g23_B
            r, s = rule.xi[sel, 0], rule.xi[sel, 1]
            g13 = g13_A[:, None] + c[:, None] * s[None]
            g23 = g23_B[:, None] - c[:, None] * r[None]
            g[:, sel, 0, 2] = g[:, sel, 2, 0] = g13
            g[:, sel, 1, 2] = g[:, sel, 2, 1] = g23
    return g


def _dot3(a, b):
    """a . b over the last axis (3) by components (broadcasting, faster than einsum here)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def level_metric(M, D, formulation="ans"):
    """(G, g): covariant basis rows and assumed metric (m, 9, 3, 3) at the integration points.

    The same values as :func:`covariant_basis` and :func:`assumed_metric` (to
    round-off), built from what they depend on: G_1, G_2 on the Gauss level
    only, G_3 on the in-plane point only (dN is constant), so each dot
    product is taken once per level or point and the MITC3 tying values once
    per level.  Evaluated in blocks of :data:`METRIC_BLOCK` elements, whose
    arrays stay in cache (the same values as one whole-mesh pass).
    """
    f = get_formulation(formulation)
    M = np.asarray(M, dtype=float)
    D = np.asarray(D, dtype=float)
    m = M.shape[0]
    G = np.empty((m, 9, 3, 3))
    g = np.empty((m, 9, 3, 3))
    for s0, s1 in block_ranges(m, METRIC_BLOCK):
        G[s0:s1], g[s0:s1] = _level_metric_block(M[s0:s1], D[s0:s1], f)
    return G, g


#: Elements per block of :func:`level_metric` (and of
#: :func:`skfgrow.embedding.residual_voigt`): 2048 elements keep the component
#: arrays in cache, 1.2-2x faster than one whole-mesh pass at 34k elements
#: (docs/benchmarks.md, "Blocked component arithmetic").
METRIC_BLOCK = 2048


def _level_metric_block(M, D, f):
    """:func:`level_metric` of one block of elements (``f`` a Formulation)."""
    zl, xi = _rule_structure(f.rule)
    m = M.shape[0]
    G0, G1, G2 = _level_basis(M, D, zl, xi)                  # (m, 3 l, 3), (m, 3 j, 3)
    G = np.empty((m, 3, 3, 3, 3))
    G[:, :, :, 0] = G0[:, :, None]
    G[:, :, :, 1] = G1[:, :, None]
    G[:, :, :, 2] = G2[:, None]
    g = np.empty((m, 3, 3, 3, 3))
    g[:, :, :, 0, 0] = _dot3(G0, G0)[:, :, None]
    g[:, :, :, 1, 1] = _dot3(G1, G1)[:, :, None]
    g[:, :, :, 0, 1] = g[:, :, :, 1, 0] = _dot3(G0, G1)[:, :, None]
    if f.thickness == "ans":
        # g_33 on vertex line a is |D_a|^2 / 4, interpolated with N_a
        d2 = 0.25 * _dot3(D, D)                               # (m, 3 a)
        N = shape_functions(xi)
        g33 = d2[:, None, 0] * N[:, 0] + d2[:, None, 1] * N[:, 1] + d2[:, None, 2] * N[:, 2]
    else:
        g33 = _dot3(G2, G2)
    g[:, :, :, 2, 2] = g33[:, None]
    if f.shear == "mitc3":
        Nt = 0.5 * shape_functions(_TYING)
        # G_3 at the tying points A, B, C: (m, 3 c)
        G2t = [Nt[k, 0] * D[:, 0] + Nt[k, 1] * D[:, 1] + Nt[k, 2] * D[:, 2] for k in range(3)]
        g13_A = _dot3(G0, G2t[0][:, None])                    # (m, 3 l)
        g23_B = _dot3(G1, G2t[1][:, None])
        c = _dot3(G0, G2t[2][:, None]) - _dot3(G1, G2t[2][:, None]) - g13_A + g23_B
        g13 = g13_A[:, :, None] + c[:, :, None] * xi[None, None, :, 1]
        g23 = g23_B[:, :, None] - c[:, :, None] * xi[None, None, :, 0]
    else:
        g13 = _dot3(G0[:, :, None], G2[:, None])
        g23 = _dot3(G1[:, :, None], G2[:, None])
    g[:, :, :, 0, 2] = g[:, :, :, 2, 0] = g13
    g[:, :, :, 1, 2] = g[:, :, :, 2, 1] = g23
    return G.reshape(m, 9, 3, 3), g.reshape(m, 9, 3, 3)


def _contravariant(G):
    return np.swapaxes(np.linalg.inv(G), -1, -2)        # rows G^i


def covariant_to_local(e_cov, G, frame):
    """Covariant tensor components (m, k, 3, 3) -> components in the local frames.

    eps_kl = (t_k . G^i) e_ij (t_l . G^j); ``frame`` rows are (t1, t2, n).
    """
    T = np.matmul(frame, np.swapaxes(_contravariant(G), -1, -2))
    return T @ e_cov @ np.swapaxes(T, -1, -2)


def local_to_covariant(eps, G, frame):
    """Inverse of :func:`covariant_to_local`: e_ij = (G_i . t_k) eps_kl (G_j . t_l)."""
    S = np.matmul(G, np.swapaxes(frame, -1, -2))          # S_ik = G_i . t_k
    return S @ eps @ np.swapaxes(S, -1, -2)


def element_frame(M):
    """(m, 3, 3) rows t1, t2, n of each element's frame from its mid triangle.

    t1 along edge 0 -> 1, n the right-hand normal, t2 = n x t1.  Per-integration-
    point tensors are stored in this frame (docs/conventions.md).
    """
    e1 = M[:, 1] - M[:, 0]
    e2 = M[:, 2] - M[:, 0]
    n = np.cross(e1, e2)
    norm = np.linalg.norm(n, axis=1)
    scale = np.maximum(np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1))
    bad = np.nonzero(~(norm > 1e-14 * scale**2))[0]
    if bad.size:
        raise ValueError(f"M: degenerate (zero-area) element(s) {bad[:10].tolist()}"
                         f"{' ...' if bad.size > 10 else ''}: the element frame is undefined")
    n = n / norm[:, None]
    t1 = e1 / np.linalg.norm(e1, axis=1)[:, None]
    return np.stack([t1, np.cross(n, t1), n], axis=1)


def point_rotations(point_frames, elem_frame):
    """R (m, 9, 3, 3) taking element-frame components to point-frame components.

    A tensor A_e in element-frame components has point-frame components R A_e R^T.
    """
    return np.matmul(point_frames, np.swapaxes(elem_frame, -1, -2)[:, None])
