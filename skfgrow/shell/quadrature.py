"""Integration points of the triangular solid-shell (6-node wedge).

Reference element: (xi1, xi2) in the unit triangle, zeta in [-1, 1] with
zeta = +1 on the front surface and -1 on the back surface (thesis 3.3.1).

The rule is 3 in-plane points x 3 Gauss levels.  The thesis's Java code used
zeta = +-2/3 instead of the Gauss abscissae +-sqrt(3/5); that under-integrates
zeta^2 (40/81 instead of 2/3) and makes bending ~26 % too soft.  It is offered
only as ``"thesis"`` for reproducing the original numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ShellQuadrature", "shell_quadrature", "N_POINTS", "TRIANGLE_POINTS",
           "shape_functions", "SHAPE_DERIVATIVES"]

#: In-plane points of the 3-point rule (exact for quadratics), weight 1/6 each.
TRIANGLE_POINTS = np.array([[1 / 6, 1 / 6], [2 / 3, 1 / 6], [1 / 6, 2 / 3]])
TRIANGLE_WEIGHTS = np.full(3, 1 / 6)

#: dN_a / dxi_alpha of the linear triangle, shape (3 nodes, 2): constant.
SHAPE_DERIVATIVES = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])

N_POINTS = 9


def shape_functions(xi: np.ndarray) -> np.ndarray:
    """Linear triangle shape functions N_a at points ``xi`` (k, 2) -> (k, 3)."""
    xi = np.atleast_2d(xi)
    return np.column_stack([1.0 - xi[:, 0] - xi[:, 1], xi[:, 0], xi[:, 1]])


@dataclass(frozen=True)
class ShellQuadrature:
    """9-point rule ordered ``q = 3 * level + inplane`` (levels back -> front).

    Attributes
    ----------
    xi : (9, 2) in-plane reference coordinates.
    zeta : (9,) through-thickness coordinate in [-1, 1].
    weight : (9,) weights; they sum to 1 (= reference volume 1/2 x 2).
    level : (9,) 0 = back, 1 = mid, 2 = front.
    inplane : (9,) index of the in-plane point.
    """

    xi: np.ndarray
    zeta: np.ndarray
    weight: np.ndarray
    level: np.ndarray
    inplane: np.ndarray

    @property
    def N(self) -> np.ndarray:
        """(9, 3) in-plane shape functions at the points."""
        return shape_functions(self.xi)

    def skfem_rule(self) -> tuple[np.ndarray, np.ndarray]:
        """The same rule on scikit-fem's reference wedge (triangle x z in [0, 1]).

        Returns ``(X (3, 9), W (9,))`` for ``Basis(..., quadrature=(X, W))``.
        scikit-fem's own default wedge rule is wrong in 12.0.2, so always pass
        this one.
        """
        X = np.vstack([self.xi.T, 0.5 * (self.zeta + 1.0)])
        return X, 0.5 * self.weight


def shell_quadrature(rule: str = "gauss") -> ShellQuadrature:
    """Return the 9-point rule: ``"gauss"`` (+-sqrt(3/5)) or ``"thesis"`` (+-2/3)."""
    if rule == "gauss":
        z = np.sqrt(3.0 / 5.0)
    elif rule == "thesis":
        z = 2.0 / 3.0
    else:
        raise ValueError(f"unknown quadrature rule {rule!r}; use 'gauss' or 'thesis'")
    levels = np.array([-z, 0.0, z])
    level_w = np.array([5 / 9, 8 / 9, 5 / 9])
    level = np.repeat(np.arange(3), 3)
    inplane = np.tile(np.arange(3), 3)
    return ShellQuadrature(
        xi=TRIANGLE_POINTS[inplane],
        zeta=levels[level],
        weight=TRIANGLE_WEIGHTS[inplane] * level_w[level],
        level=level,
        inplane=inplane,
    )
