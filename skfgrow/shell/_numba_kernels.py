"""Optional compiled (numba) version of the solid-shell stiffness kernel.

Measured against the default numpy kernel in benchmarks/assembly.py; it is
NOT used by default anywhere: call it explicitly.  It computes, per element
and per integration point, exactly the operators of
:func:`skfgrow.shell.kernels.strain_displacement` (same covariant strains,
same assumed strains, same lower-triangular frame rotation, see
:func:`skfgrow.shell.kernels._batch_B`) and contracts them into the element
stiffness while they are in registers, so the (m, 9, 6, 18) B array is never
written.

``AVAILABLE`` is False when numba is not importable; the functions then raise
ImportError.
"""
from __future__ import annotations

import numpy as np

from .kernels import (_IN_PLANE, _TYING, _rule_structure, _shear_factor, _splits_by_rows,
                      get_formulation)
from .material import LinearElastic
from .quadrature import SHAPE_DERIVATIVES, shape_functions

try:
    import numba
    AVAILABLE = True
except ImportError:  # optional dependency
    numba = None
    AVAILABLE = False

__all__ = ["AVAILABLE", "element_stiffness", "strain_displacement_B"]


def _kernel(M, D, zl, xi, weight, Nj, Nt, dN, Lt, Lt3, cdiag, split, sf, mitc3, ans33, K, B, write_B):
    """K (m, 18, 18) and, if write_B, B (m, 9, 6, 18); see the module docstring.

    split: C couples neither the in-plane rows (0, 1, 3) with the others nor
    rows 2, 4, 5 among themselves (plane-stress lamina law); the in-plane rows
    are then the same at the 3 points of a level and enter once per level
    (weights Lt3 = chol(C_013)^T, summed dV), the others with sqrt(C_rr dV):
    36 rows instead of 54 (as kernels._batch_weighted_rows).
    """
    m = M.shape[0]
    e00 = np.empty(18)
    e11 = np.empty(18)
    e01 = np.empty(18)
    e13A = np.empty(18)
    e23B = np.empty(18)
    cv = np.empty(18)
    e02 = np.empty(18)
    e12 = np.empty(18)
    e22 = np.empty(18)
    Bq = np.empty((6, 18))
    Bh = np.empty((54, 18))
    X = np.empty((36, 18))
    Lrow = np.empty((3, 18))
    Ke = np.empty((18, 18))
    G2 = np.empty((3, 3))
    G2t = np.empty((3, 3))
    k0 = np.empty(6)
    k1 = np.empty(6)
    G0 = np.empty(3)
    G1 = np.empty(3)
    for e in range(m):
        for j in range(3):
            for c in range(3):
                acc = 0.0
                acc2 = 0.0
                for a in range(3):
                    acc += Nj[j, a] * D[e, a, c]
                    acc2 += Nt[j, a] * D[e, a, c]
                G2[j, c] = 0.5 * acc
                G2t[j, c] = 0.5 * acc2
        ssf = np.sqrt(sf[e])
        for lv in range(3):
            hz = 0.5 * zl[lv]
            for c in range(3):
                G0[c] = (M[e, 1, c] - M[e, 0, c]) + hz * (D[e, 1, c] - D[e, 0, c])
                G1[c] = (M[e, 2, c] - M[e, 0, c]) + hz * (D[e, 2, c] - D[e, 0, c])
            c0 = G0[1] * G1[2] - G0[2] * G1[1]
            c1 = G0[2] * G1[0] - G0[0] * G1[2]
            c2 = G0[0] * G1[1] - G0[1] * G1[0]
            a12 = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            l0 = np.sqrt(G0[0] * G0[0] + G0[1] * G0[1] + G0[2] * G0[2])
            n0, n1, n2 = c0 / a12, c1 / a12, c2 / a12
            T00 = 1.0 / l0
            T10 = -(G0[0] * G1[0] + G0[1] * G1[1] + G0[2] * G1[2]) / (l0 * a12)
            T11 = l0 / a12
            # n x G1 and G0 x n
            p0 = n1 * G1[2] - n2 * G1[1]
            p1 = n2 * G1[0] - n0 * G1[2]
            p2 = n0 * G1[1] - n1 * G1[0]
            q0 = G0[1] * n2 - G0[2] * n1
            q1 = G0[2] * n0 - G0[0] * n2
            q2 = G0[0] * n1 - G0[1] * n0
            for A in range(6):
                a = A % 3
                s = 1.0 if A < 3 else hz
                k0[A] = s * dN[a, 0]
                k1[A] = s * dN[a, 1]
            for A in range(6):
                for c in range(3):
                    i = 3 * A + c
                    e00[i] = k0[A] * G0[c]
                    e11[i] = k1[A] * G1[c]
                    e01[i] = 0.5 * (k1[A] * G0[c] + k0[A] * G1[c])
            if mitc3:
                for A in range(6):
                    a = A % 3
                    for c in range(3):
                        i = 3 * A + c
                        wA = 0.5 * Nt[0, a] if A >= 3 else 0.0
                        wB = 0.5 * Nt[1, a] if A >= 3 else 0.0
                        wC = 0.5 * Nt[2, a] if A >= 3 else 0.0
                        eA = 0.5 * (wA * G0[c] + k0[A] * G2t[0, c])
                        eB = 0.5 * (wB * G1[c] + k1[A] * G2t[1, c])
                        e13C = 0.5 * (wC * G0[c] + k0[A] * G2t[2, c])
                        e23C = 0.5 * (wC * G1[c] + k1[A] * G2t[2, c])
                        e13A[i] = eA
                        e23B[i] = eB
                        cv[i] = e13C - e23C - eA + eB
            sdv = 0.0
            for j in range(3):
                q = 3 * lv + j
                detJ = c0 * G2[j, 0] + c1 * G2[j, 1] + c2 * G2[j, 2]
                inv = 1.0 / detJ
                ta = (p0 * G2[j, 0] + p1 * G2[j, 1] + p2 * G2[j, 2]) * inv
                tb = (q0 * G2[j, 0] + q1 * G2[j, 1] + q2 * G2[j, 2]) * inv
                tc = a12 * inv
                dV = detJ * weight[q]
                r, sj = xi[j, 0], xi[j, 1]
                for A in range(6):
                    a = A % 3
                    w2 = 0.5 * Nj[j, a] if A >= 3 else 0.0
                    for c in range(3):
                        i = 3 * A + c
                        if A < 3:
                            e22[i] = 0.0
                        elif ans33:
                            e22[i] = 0.5 * w2 * D[e, a, c]
                        else:
                            e22[i] = w2 * G2[j, c]
                        if mitc3:
                            e02[i] = e13A[i] + cv[i] * sj
                            e12[i] = e23B[i] - cv[i] * r
                        else:
                            e02[i] = 0.5 * (w2 * G0[c] + k0[A] * G2[j, c])
                            e12[i] = 0.5 * (w2 * G1[c] + k1[A] * G2[j, c])
                for i in range(18):
                    y = ta * e00[i] + tb * e01[i] + tc * e02[i]
                    z = ta * e01[i] + tb * e11[i] + tc * e12[i]
                    w = ta * e02[i] + tb * e12[i] + tc * e22[i]
                    Bq[0, i] = T00 * T00 * e00[i]
                    Bq[1, i] = T10 * T10 * e00[i] + T11 * T11 * e11[i] + 2.0 * T10 * T11 * e01[i]
                    Bq[2, i] = ta * y + tb * z + tc * w
                    Bq[3, i] = 2.0 * T00 * (T10 * e00[i] + T11 * e01[i])
                    Bq[4, i] = 2.0 * T10 * y + 2.0 * T11 * z
                    Bq[5, i] = 2.0 * T00 * y
                if write_B:
                    for rr in range(6):
                        for i in range(18):
                            B[e, q, rr, i] = Bq[rr, i]
                if split:
                    sdv += dV
                    if j == 0:
                        for i in range(18):
                            Lrow[0, i] = Bq[0, i]
                            Lrow[1, i] = Bq[1, i]
                            Lrow[2, i] = Bq[3, i]
                    for kk in range(3):
                        rr = 2 if kk == 0 else kk + 3
                        cw = cdiag[rr] * dV
                        if rr >= 4:
                            cw *= sf[e]
                        cw = np.sqrt(cw)
                        row = 9 + 3 * q + kk
                        for i in range(18):
                            X[row, i] = cw * Bq[rr, i]
                    continue
                # weighted square root: K_e = sum_q Bq^T C Bq dV = Bh^T Bh, Bh = sqrt(dV) L^T Bq
                sq = np.sqrt(dV)
                for rr in range(6):
                    row = 6 * q + rr
                    for i in range(18):
                        Bh[row, i] = 0.0
                    for s2 in range(rr, 6):
                        cw = Lt[rr, s2]
                        if cw != 0.0:
                            cw *= sq
                            if rr == s2 and rr >= 4:
                                cw *= ssf
                            for i in range(18):
                                Bh[row, i] += cw * Bq[s2, i]
            if split:
                sw = np.sqrt(sdv)
                for kk in range(3):
                    row = 3 * lv + kk
                    for i in range(18):
                        acc = 0.0
                        for r3 in range(kk, 3):
                            acc += Lt3[kk, r3] * Lrow[r3, i]
                        X[row, i] = sw * acc
        if split:
            np.dot(X.T, X, Ke)
        else:
            np.dot(Bh.T, Bh, Ke)
        for i in range(18):
            for jj in range(18):
                K[e, i, jj] = Ke[i, jj]


_compiled = numba.njit(cache=True)(_kernel) if AVAILABLE else None


def _run(M, D, formulation, C, write_B, kernel=None):
    """K and B by ``kernel`` (default the compiled one; the tests pass the plain
    Python :func:`_kernel`, which numba compiles, to check it without numba)."""
    if kernel is None:
        if not AVAILABLE:
            raise ImportError("numba is not installed: use skfgrow.shell.kernels instead")
        kernel = _compiled
    f = get_formulation(formulation)
    rule = f.rule
    zl, xi = _rule_structure(rule)
    M = np.ascontiguousarray(M, dtype=np.float64)
    D = np.ascontiguousarray(D, dtype=np.float64)
    m = M.shape[0]
    K = np.empty((m, 18, 18))
    B = np.empty((m, 9, 6, 18)) if write_B else np.empty((1, 9, 6, 18))
    sf = np.ascontiguousarray(_shear_factor(M, D, f.shear_stabilization), dtype=np.float64)
    # C = L L^T (C is SPD and its shear rows are diagonal, so sqrt(sf) scales L_44, L_55)
    Lt = np.ascontiguousarray(np.linalg.cholesky(C).T)
    split = (not write_B) and _splits_by_rows(C)
    Lt3 = np.ascontiguousarray(np.linalg.cholesky(C[np.ix_(_IN_PLANE, _IN_PLANE)]).T)
    kernel(M, D, zl, xi, np.ascontiguousarray(rule.weight), shape_functions(xi),
              shape_functions(_TYING), SHAPE_DERIVATIVES, Lt, Lt3, np.ascontiguousarray(np.diag(C)), split, sf,
              f.shear == "mitc3", f.thickness == "ans", K, B, write_B)
    return K, (B if write_B else None)


def element_stiffness(M, D, material: LinearElastic, formulation="ans") -> np.ndarray:
    """Element stiffness (m, 18, 18) in mid/director unknowns, fused and compiled.

    Same result (to round-off) as ``kernels.element_stiffness(kernels.strain_displacement(M, D, f), material, f)``;
    no check of inverted wedges (call :func:`kernels.strain_displacement` for that).
    """
    f = get_formulation(formulation)
    C = material.voigt_shell() if f.constitutive == "shell" else material.voigt_3d()
    return _run(M, D, f, C, False)[0]


def strain_displacement_B(M, D, formulation="ans") -> np.ndarray:
    """The (m, 9, 6, 18) B of :func:`kernels.strain_displacement`, compiled (for checks)."""
    return _run(M, D, formulation, np.eye(6), True)[1]
