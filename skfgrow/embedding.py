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

The multiplicative-decomposition variant (:func:`multiplicative_world_step`)
keeps the rest configuration fixed and solves the world configuration with
the accumulated plastic strain as an eigenstrain in a corotated linear
element -- the approach the thesis's ablation (4.6) compares against.
"""
from __future__ import annotations

from dataclasses import dataclass
from time import perf_counter

import numpy as np

from .dynamics import TopologySolver, implicit_velocity, mass_matrix, pinned_mask
from .shell.geometry import front_back_to_mid_dir, nodal_volume_shares
from .shell.kernels import (element_forces, element_stiffness, get_formulation, strain_displacement,
                            tensor_to_voigt)
from .shell.material import LinearElastic
from .shell.metric import (assumed_metric, covariant_basis, covariant_to_local, element_frame,
                           point_rotations)

__all__ = ["RestGeometry", "rest_geometry", "initial_target", "residual_strain",
           "add_growth", "plastic_forces", "EmbeddingSolver", "lumped_masses"]


@dataclass
class RestGeometry:
    """Element quantities of the current rest configuration.

    M, D : (m, 3, 3) mid positions and directors of the element vertices.
    geom : :class:`skfgrow.shell.kernels.ElementGeometry` (B, dV, lamina frames).
    G : (m, 9, 3, 3) covariant basis rows at the integration points.
    metric : (m, 9, 3, 3) assumed covariant metric.
    frame : (m, 3, 3) element frames (rows t1, t2, n).
    """

    M: np.ndarray
    D: np.ndarray
    geom: object
    G: np.ndarray
    metric: np.ndarray
    frame: np.ndarray


def rest_geometry(rest, triangles, formulation="ans") -> RestGeometry:
    """Evaluate the rest configuration ``rest`` (2, n, 3) front/back."""
    f = get_formulation(formulation)
    M = 0.5 * (rest[0] + rest[1])[triangles]
    D = (rest[0] - rest[1])[triangles]
    geom = strain_displacement(M, D, f)
    rule = f.rule
    G = covariant_basis(M, D, rule.xi, rule.zeta)
    return RestGeometry(M=M, D=D, geom=geom, G=G, metric=assumed_metric(M, D, f),
                        frame=element_frame(M))


def initial_target(rg: RestGeometry) -> np.ndarray:
    """Stress-free target metric: the current metric itself."""
    return rg.metric.copy()


def residual_strain(rg: RestGeometry, target) -> np.ndarray:
    """Residual plastic strain (m, 9, 3, 3) in the lamina frames of the points."""
    return covariant_to_local(0.5 * (target - rg.metric), rg.G, rg.geom.frame)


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
    R = point_rotations(rg.geom.frame, rg.frame)
    A = R @ increment @ np.swapaxes(R, -1, -2)                   # point-frame components
    S = np.matmul(rg.G, np.swapaxes(rg.geom.frame, -1, -2))      # S_il = G_i . t_l
    T = np.matmul(rg.geom.frame, np.linalg.inv(rg.G))           # T_lk = t_l . G^k
    I_Am = np.eye(3) + S @ A @ T
    return I_Am @ target @ np.swapaxes(I_Am, -1, -2)


def plastic_forces(rg: RestGeometry, target, material: LinearElastic, formulation="ans"):
    """Element plastic forces (m, 18) in mid/director unknowns [N]."""
    eps = tensor_to_voigt(residual_strain(rg, target))
    return element_forces(rg.geom, material, eps, formulation)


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
    rule = f.rule
    eps = tensor_to_voigt(residual_strain(rg, target))
    C = material.voigt_shell() if f.constitutive == "shell" else material.voigt_3d()
    sig_v = -np.einsum("rs,eqs->eqr", C, eps)
    sig = np.empty(sig_v.shape[:-1] + (3, 3))
    sig[..., 0, 0], sig[..., 1, 1], sig[..., 2, 2] = sig_v[..., 0], sig_v[..., 1], sig_v[..., 2]
    sig[..., 0, 1] = sig[..., 1, 0] = sig_v[..., 3]
    sig[..., 1, 2] = sig[..., 2, 1] = sig_v[..., 4]
    sig[..., 0, 2] = sig[..., 2, 0] = sig_v[..., 5]
    if tension_only:
        w, V = np.linalg.eigh(sig)
        sig = (V * np.maximum(w, 0.0)[..., None, :]) @ np.swapaxes(V, -1, -2)
    # shape-function gradients of the 6 mid/director unknowns in the lamina frames
    from .shell.quadrature import SHAPE_DERIVATIVES
    psi = np.zeros((rule.zeta.size, 6, 3))
    psi[:, :3, :2] = SHAPE_DERIVATIVES
    psi[:, 3:, :2] = 0.5 * rule.zeta[:, None, None] * SHAPE_DERIVATIVES
    psi[:, 3:, 2] = 0.5 * rule.N
    T = np.matmul(rg.geom.frame, np.linalg.inv(rg.G))          # T_lk = t_l . G^k
    grad = np.einsum("qak,eqlk->eqal", psi, T)                  # (m, 9, 6, 3) local gradients
    k = np.einsum("eqal,eqlj,eqbj,eq->eab", grad, sig, grad, rg.geom.dV)
    m = k.shape[0]
    K = np.zeros((m, 6, 3, 6, 3))
    for c in range(3):
        K[:, :, c, :, c] = k
    return K.reshape(m, 18, 18)


def lumped_masses(rest, triangles, density: float, rule: str = "gauss") -> np.ndarray:
    """(2, n) front/back lumped masses of the rest configuration [kg]."""
    shares = nodal_volume_shares(rest[0], rest[1], triangles, rule)
    n = rest.shape[1]
    out = np.zeros((2, n))
    for layer in range(2):
        np.add.at(out[layer], triangles.ravel(), shares[:, layer].ravel())
    return density * out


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

    def step(self, rest, velocity, target, h, *, pinned=None, rg: RestGeometry | None = None,
             timings: dict | None = None):
        """One implicit step; returns (new_rest, new_velocity, rg_old).

        rest, velocity : (2, n, 3) front/back rest positions [m] and rest velocities [m/s].
        target : (m, 9, 3, 3) target metric.
        pinned : (n,) bool, vertices whose front and back nodes do not move.
        """
        n = self.n_nodes
        f = self.formulation
        t0 = perf_counter()
        rg = rest_geometry(rest, self.triangles, f) if rg is None else rg
        Ke = element_stiffness(rg.geom, self.material, f)
        if self.geometric:
            Ke = Ke + geometric_stiffness(rg, target, self.material, f)
        K = self.pattern.assemble(Ke)
        fp = self.pattern.assemble_vector(plastic_forces(rg, target, self.material, f))
        Mm = mass_matrix(lumped_masses(rest, self.triangles, self.material.density, f.quadrature))
        v0 = front_back_to_mid_dir(velocity).reshape(-1)
        t1 = perf_counter()
        v1 = implicit_velocity(Mm, K, v0, fp, h, self.alpha, self.beta, pinned_mask(pinned, n),
                               self.linear)
        if timings is not None:
            timings["MTXF"] = timings.get("MTXF", 0.0) + t1 - t0
            timings["SOLV"] = timings.get("SOLV", 0.0) + perf_counter() - t1
        return rest + h * v1, v1, rg
