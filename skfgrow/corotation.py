"""Corotated linear solid-shell for the world configuration.

Each element's rotation R is the polar rotation of its deformation gradient
at the centroid of the mid-surface (thesis: one polar decomposition per
element at the "warping point").  The element works in linear elasticity in
its rotated frame:

    u_loc = R^T (x - c) - (X - c0),   f = -R (K0 u_loc - f_p),   K = R K0 R^T

with K0 and the eigenstrain forces f_p evaluated on the rest geometry.  Used

* for the world solve of scenes with external forces (rest = current rest
  configuration, no eigenstrain), and
* for the multiplicative-decomposition variant of the thesis's ablation
  (rest = fixed template, f_p from the accumulated plastic strain).
"""
from __future__ import annotations

from time import perf_counter

import numpy as np

from .dynamics import TopologySolver, implicit_velocity, mass_matrix, pinned_mask
from .embedding import lumped_masses, rest_geometry
from .shell.geometry import forces_to_mid_dir, front_back_to_mid_dir
from .shell.kernels import element_forces, element_stiffness, tensor_to_voigt
from .shell.material import LinearElastic
from .shell.metric import point_rotations

__all__ = ["element_rotations", "CorotatedWorld"]


def _centroid_jacobian(front, back, triangles):
    """(m, 3, 3) columns G1, G2, G3 at the centroid of the mid-surface (zeta = 0)."""
    mid = 0.5 * (front + back)[triangles]
    d = (front - back)[triangles]
    G1 = mid[:, 1] - mid[:, 0]
    G2 = mid[:, 2] - mid[:, 0]
    G3 = 0.5 * d.mean(axis=1)
    return np.stack([G1, G2, G3], axis=-1)


def element_rotations(rest, world, triangles) -> np.ndarray:
    """Polar rotations R (m, 3, 3) of F = J_world J_rest^-1 at the element centroids."""
    F = _centroid_jacobian(world[0], world[1], triangles) @ np.linalg.inv(
        _centroid_jacobian(rest[0], rest[1], triangles))
    U, _, Vt = np.linalg.svd(F)
    R = U @ Vt
    flip = np.linalg.det(R) < 0
    if np.any(flip):
        U[flip, :, -1] *= -1
        R[flip] = U[flip] @ Vt[flip]
    return R


class CorotatedWorld(TopologySolver):
    """Backward-Euler world solve with corotated linear solid-shells.

    Parameters
    ----------
    triangles : (m, 3) topology; n_nodes vertices.
    material, formulation : element definition.
    alpha, beta : Rayleigh damping [1/s], [s].
    """

    def __init__(self, triangles, n_nodes, material: LinearElastic, formulation="ans", *,
                 alpha=1.0, beta=0.05, solver="auto"):
        super().__init__(triangles, n_nodes, material, formulation, alpha=alpha, beta=beta,
                         solver=solver)
        self._rest_key = None

    def _prepare(self, rest):
        key = rest.tobytes()
        if key != self._rest_key:
            f = self.formulation
            self.rg = rest_geometry(rest, self.triangles, f)
            self.K0 = element_stiffness(self.rg.geom, self.material, f)
            self.mass = mass_matrix(lumped_masses(rest, self.triangles, self.material.density, f.quadrature))
            self._rest_key = key

    def eigenstrain_forces(self, rest, plastic):
        """(m, 18) element forces of a plastic strain (m, 9, 3, 3) in rest element frames."""
        self._prepare(rest)
        R = point_rotations(self.rg.geom.frame, self.rg.frame)
        eps = R @ plastic @ np.swapaxes(R, -1, -2)
        return element_forces(self.rg.geom, self.material, tensor_to_voigt(eps), self.formulation)

    def step(self, rest, world, velocity, h, *, plastic=None, f_ext=None, pinned=None,
             timings=None):
        """One implicit step of the world configuration; returns (world, velocity).

        rest, world, velocity : (2, n, 3) front/back.
        plastic : optional (m, 9, 3, 3) plastic strain in rest element frames.
        f_ext : optional (2, n, 3) external nodal forces [N].
        """
        t0 = perf_counter()
        n, tri = self.n_nodes, self.triangles
        self._prepare(rest)
        R = element_rotations(rest, world, tri)                    # (m, 3, 3)
        Xm = front_back_to_mid_dir(rest)                           # (2, n, 3) mid, director
        xm = front_back_to_mid_dir(world)
        c0 = Xm[0][tri].mean(axis=1)
        c = xm[0][tri].mean(axis=1)
        RT = np.swapaxes(R, -1, -2)
        loc_mid = np.einsum("eij,eaj->eai", RT, xm[0][tri] - c[:, None]) - (Xm[0][tri] - c0[:, None])
        loc_dir = np.einsum("eij,eaj->eai", RT, xm[1][tri]) - Xm[1][tri]
        u_loc = np.concatenate([loc_mid, loc_dir], axis=1).reshape(len(tri), 18)
        f_loc = np.einsum("ekl,el->ek", self.K0, u_loc)
        if plastic is not None:
            f_loc = f_loc - self.eigenstrain_forces(rest, plastic)
        f_glob = -np.einsum("eij,eaj->eai", R, f_loc.reshape(-1, 6, 3)).reshape(-1, 18)
        # K = R K0 R^T blockwise (6 x 6 blocks of 3 x 3)
        K0b = self.K0.reshape(-1, 6, 3, 6, 3)
        Ke = np.einsum("eij,eajbk,elk->eaibl", R, K0b, R).reshape(-1, 18, 18)
        K = self.pattern.assemble(Ke)
        f = self.pattern.assemble_vector(f_glob)
        if f_ext is not None:
            f = f + forces_to_mid_dir(f_ext).reshape(-1)
        v0 = front_back_to_mid_dir(velocity).reshape(-1)
        t1 = perf_counter()
        v1 = implicit_velocity(self.mass, K, v0, f, h, self.alpha, self.beta, pinned_mask(pinned, n),
                               self.linear)
        if timings is not None:
            timings["MTXF"] = timings.get("MTXF", 0.0) + t1 - t0
            timings["SOLV"] = timings.get("SOLV", 0.0) + perf_counter() - t1
        return world + h * v1, v1
