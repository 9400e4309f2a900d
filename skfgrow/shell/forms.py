"""scikit-fem forms of the plain solid-shell: the reference implementation.

The thesis's element is a 6-node linear wedge with the isotropic 3D law and
9 integration points.  Written as a scikit-fem ``BilinearForm`` on
``MeshWedge1`` it is the independent oracle that the fast kernels of
:mod:`skfgrow.shell.kernels` must reproduce (to round-off) with their
remedies switched off.  It is slow (scikit-fem's generic assembly), so it is
used by tests and benchmarks, not by the time loop.
"""
from __future__ import annotations

import numpy as np
from skfem import Basis, BilinearForm, ElementVector, ElementWedge1, MeshWedge1, asm
from skfem.helpers import ddot, sym_grad, trace, eye

from .material import LinearElastic
from .quadrature import shell_quadrature

__all__ = ["wedge_mesh", "wedge_basis", "plain_elasticity", "assemble_plain"]


def wedge_mesh(front, back, triangles) -> MeshWedge1:
    """MeshWedge1 whose points are ``[front; back]`` (so front node i -> i, back -> n + i).

    scikit-fem's reference wedge has local nodes 0-2 at z = 0 (our back surface)
    and 3-5 at z = 1 (front), hence the element rows [back tri, front tri].
    """
    n = front.shape[0]
    tri = np.asarray(triangles).T
    return MeshWedge1(np.vstack([front, back]).T.copy(), np.vstack([tri + n, tri]))


def wedge_basis(mesh: MeshWedge1, rule: str = "gauss") -> Basis:
    """Vector wedge basis with the shell's explicit 9-point rule.

    scikit-fem 12.0.2's default wedge quadrature is wrong (weights sum to 0.25),
    so the rule is always passed explicitly.
    """
    return Basis(mesh, ElementVector(ElementWedge1()),
                 quadrature=shell_quadrature(rule).skfem_rule())


def plain_elasticity(material: LinearElastic) -> BilinearForm:
    """Isotropic linear elasticity, sigma = 2 mu eps + lambda tr(eps) I (thesis 3.2.6)."""
    lam, mu = material.lame

    @BilinearForm
    def form(u, v, w):
        eps_u = sym_grad(u)
        sigma = 2.0 * mu * eps_u + lam * eye(trace(eps_u), 3)
        return ddot(sigma, sym_grad(v))

    return form


def assemble_plain(front, back, triangles, material: LinearElastic, rule: str = "gauss"):
    """Global stiffness (6n, 6n) of the plain wedge in front/back dof order.

    Dof order: ``layer * 3n + 3 i + component`` (layer 0 = front), which is
    scikit-fem's own node-major numbering of ``ElementVector`` on
    :func:`wedge_mesh`.
    """
    basis = wedge_basis(wedge_mesh(front, back, triangles), rule)
    K = asm(plain_elasticity(material), basis)
    return K, basis
