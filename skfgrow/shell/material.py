"""Linear isotropic material and its constitutive matrices.

Voigt order used throughout skfgrow (engineering shears):
``[e11, e22, e33, g12, g23, g13]`` with ``g = 2 e``; axes 1, 2 tangent to the
shell lamina, 3 along its normal (the element's local frame).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import is_real

__all__ = ["LinearElastic"]


@dataclass(frozen=True)
class LinearElastic:
    """Linear isotropic elastic material.

    Parameters
    ----------
    E : Young's modulus [Pa] (> 0).
    nu : Poisson's ratio [-], in (-1, 0.5).
    density : mass density [kg/m^3] (> 0), used for the lumped mass.
    """

    E: float
    nu: float
    density: float = 1.0

    def __post_init__(self):
        for name in ("E", "nu", "density"):
            value = getattr(self, name)
            if not is_real(value):
                raise ValueError(f"LinearElastic: {name} must be a real number, got {value!r}")
            if not np.isfinite(value):
                raise ValueError(f"LinearElastic: {name} = {value!r} is not finite")
        if self.E <= 0:
            raise ValueError(f"LinearElastic: E = {self.E!r} must be > 0")
        if not -1.0 < self.nu < 0.5:
            raise ValueError(f"LinearElastic: nu = {self.nu!r} must lie in (-1, 0.5)")
        if self.density <= 0:
            raise ValueError(f"LinearElastic: density = {self.density!r} must be > 0")

    @property
    def lame(self) -> tuple[float, float]:
        """Lamé parameters (lambda, mu) [Pa]."""
        E, nu = self.E, self.nu
        return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))

    def voigt_3d(self) -> np.ndarray:
        """(6, 6) isotropic 3D elasticity matrix (thesis 3.2.6)."""
        lam, mu = self.lame
        C = np.zeros((6, 6))
        C[:3, :3] = lam
        C[[0, 1, 2], [0, 1, 2]] = lam + 2 * mu
        C[[3, 4, 5], [3, 4, 5]] = mu
        return C

    def voigt_shell(self) -> np.ndarray:
        """(6, 6) matrix with plane stress in the lamina (sigma_33 decoupled).

        The in-plane block is the plane-stress law E/(1-nu^2); the thickness
        strain gets its own modulus E with no Poisson coupling, so a thickness
        strain that is constant through the thickness cannot stiffen bending
        (Poisson thickness locking, factor (1-2nu)/(1-nu)^2 in the plain element).
        """
        E, nu = self.E, self.nu
        mu = E / (2 * (1 + nu))
        C = np.zeros((6, 6))
        C[:2, :2] = E / (1 - nu**2) * np.array([[1.0, nu], [nu, 1.0]])
        C[2, 2] = E
        C[[3, 4, 5], [3, 4, 5]] = mu
        return C
