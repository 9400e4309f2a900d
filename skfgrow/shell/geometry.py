"""Rest geometry of a solid-shell sheet: front and back nodes over a triangle mesh."""
from __future__ import annotations

import numpy as np

from ..checks import is_real
from ..mesh import validate_surface, vertex_normals, triangle_areas
from .quadrature import shell_quadrature

__all__ = ["Shell", "element_dofs", "front_back_to_mid_dir", "mid_dir_to_front_back",
           "forces_to_mid_dir"]


def element_dofs(triangles: np.ndarray, n_nodes: int) -> np.ndarray:
    """Global dof numbers (m, 18) of each element.

    Layer-major numbering ``layer * 3n + 3 i + c``.  The same numbers serve the
    front/back unknowns (layer 0 = front, 1 = back) and the mid/director
    unknowns (layer 0 = mid, 1 = director) of :mod:`skfgrow.shell.kernels`.
    """
    t = np.asarray(triangles, dtype=np.int64)
    node_dofs = 3 * t[:, :, None] + np.arange(3)                 # (m, 3, 3)
    return np.concatenate([node_dofs, node_dofs + 3 * n_nodes], axis=1).reshape(len(t), 18)


def front_back_to_mid_dir(u):
    """(2, n, 3) front/back vectors -> (2, n, 3) [mid, director] (m = (f+b)/2, d = f-b)."""
    u = np.asarray(u, dtype=float)
    return np.stack([0.5 * (u[0] + u[1]), u[0] - u[1]])


def mid_dir_to_front_back(u):
    """Inverse of :func:`front_back_to_mid_dir`."""
    u = np.asarray(u, dtype=float)
    return np.stack([u[0] + 0.5 * u[1], u[0] - 0.5 * u[1]])


def forces_to_mid_dir(f):
    """Work-conjugate transform of (2, n, 3) front/back forces to mid/director forces.

    f_f . u_f + f_b . u_b = (f_f + f_b) . m + (f_f - f_b)/2 . d.
    """
    f = np.asarray(f, dtype=float)
    return np.stack([f[0] + f[1], 0.5 * (f[0] - f[1])])


def _check_array(name, a, shape):
    if np.iscomplexobj(a):
        raise ValueError(f"{name} must be real, got complex values")
    try:
        a = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numbers of shape {shape}, got {a!r:.60}") from None
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    bad = np.argwhere(~np.isfinite(a))
    if bad.size:
        idx = ", ".join(str(int(i)) for i in bad[0])
        raise ValueError(f"{name}[{idx}] is not finite ({float(a[tuple(bad[0])])})")
    return a


def check_every_vertex_used(n: int, triangles, what: str) -> None:
    """ValueError naming the first of the ``n`` vertices no triangle uses (``what``
    names the mesh): it has no stiffness, mass or diffusion, so the first solve
    would be singular."""
    lonely = np.setdiff1d(np.arange(n), triangles)
    if lonely.size:
        raise ValueError(f"{what} vertex {int(lonely[0])} is used by no triangle ({lonely.size} such "
                         f"vertices); drop them (skfgrow.io.read_surface does)")


class Shell:
    """A sheet of triangular solid-shell elements in its rest configuration.

    Parameters
    ----------
    front, back : (n, 3) rest positions of the front and back nodes [m].
    triangles : (m, 3) vertex indices, oriented so that the right-hand normal
        points from back to front.

    Use :meth:`from_surface` to build one from a surface and a thickness.
    """

    def __init__(self, front, back, triangles, *, validate: bool = True):
        triangles = np.asarray(triangles)
        front = np.asarray(front, dtype=float)
        n = front.shape[0] if front.ndim == 2 else -1
        self.front = _check_array("front", front, (n, 3))
        self.back = _check_array("back", back, (n, 3))
        self.triangles = np.asarray(triangles, dtype=np.int64)
        if validate:
            validate_surface(self.mid, self.triangles, name="shell mid-surface")
            self._check_directors()

    @classmethod
    def from_surface(cls, points, triangles, thickness, *, directors=None, surface="mid"):
        """Shell over a triangle surface.

        Parameters
        ----------
        points : (n, 3) surface vertices [m].
        triangles : (m, 3) consistently oriented triangles.
        thickness : scalar or (n,) shell thickness [m], > 0.
        directors : optional (n, 3) directors from back to front; their length
            is the thickness (``thickness`` is then ignored).  Default: the
            area-weighted vertex normal times the thickness (thesis 3.3).
        surface : ``"mid"`` -- the points are the mid-surface (front = p + d/2,
            back = p - d/2); ``"front"`` -- the points are the front surface
            (thesis convention, back = front - d).
        """
        shape = np.shape(points)
        if len(shape) != 2 or shape[1] != 3:
            raise ValueError(f"points must have shape (n, 3), got {shape}")
        n = shape[0]
        points = _check_array("points", points, (n, 3))
        triangles = np.asarray(triangles)
        validate_surface(points, triangles, name="surface")
        check_every_vertex_used(n, triangles, "surface")
        if directors is None:
            if np.iscomplexobj(thickness) or isinstance(thickness, (str, bytes, bool)):
                raise ValueError(f"thickness must be a number [m] or an ({n},) array, got {thickness!r}")
            try:
                t = np.asarray(thickness, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"thickness must be a number [m] or an ({n},) array, "
                                 f"got {thickness!r:.60}") from None
            if t.ndim == 0:
                t = np.full(n, float(t))
            t = _check_array("thickness", t.reshape(-1), (n,)) if t.shape == (n,) else None
            if t is None:
                raise ValueError(f"thickness must be a scalar or have shape ({n},)")
            bad = np.nonzero(t <= 0)[0]
            if bad.size:
                raise ValueError(f"thickness must be > 0; node {bad[0]} has {float(t[bad[0]]):g} "
                                 f"({bad.size} of {n} nodes are <= 0)")
            directors = vertex_normals(points, triangles) * t[:, None]
        else:
            directors = _check_array("directors", directors, (n, 3))
        if surface == "mid":
            front, back = points + 0.5 * directors, points - 0.5 * directors
        elif surface == "front":
            front, back = points, points - directors
        else:
            raise ValueError(f"surface must be 'mid' or 'front', got {surface!r}")
        return cls(front, back, triangles)

    # -- derived geometry -------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return self.front.shape[0]

    @property
    def n_elements(self) -> int:
        return self.triangles.shape[0]

    @property
    def mid(self) -> np.ndarray:
        """(n, 3) mid-surface positions."""
        return 0.5 * (self.front + self.back)

    @property
    def directors(self) -> np.ndarray:
        """(n, 3) directors front - back; their length is the thickness."""
        return self.front - self.back

    @property
    def thickness(self) -> np.ndarray:
        return np.linalg.norm(self.directors, axis=1)

    def element_arrays(self):
        """(M, D): element mid positions and directors, each (m, 3, 3)."""
        return self.mid[self.triangles], self.directors[self.triangles]

    def element_dofs(self) -> np.ndarray:
        return element_dofs(self.triangles, self.n_nodes)

    def _check_directors(self):
        d = self.directors
        length = np.linalg.norm(d, axis=1)
        used = np.zeros(self.n_nodes, bool)
        used[self.triangles.ravel()] = True
        bad = np.nonzero(used & (length <= 0))[0]
        if bad.size:
            raise ValueError(f"node {bad[0]}: front and back coincide (thickness <= 0)")
        normals = vertex_normals(self.mid, self.triangles)
        bad = np.nonzero(used & (np.einsum("ij,ij->i", d, normals) <= 0))[0]
        if bad.size:
            raise ValueError(f"node {bad[0]}: director points against the surface normal "
                             "(front must lie on the right-hand-normal side of the triangles)")

    # -- loads and mass -----------------------------------------------------
    def area_load(self, traction) -> np.ndarray:
        """Consistent nodal forces (2, n, 3) of a load per unit mid-surface area.

        traction : (3,) constant or (m, 3) per triangle [N/m^2].  The load acts
        on the mid-surface (zeta = 0), where the front and back shape functions
        are equal, so each receives half of the vertex share A/3.
        """
        m = self.n_elements
        q = np.asarray(traction, dtype=float)
        if q.shape == (3,):
            q = np.broadcast_to(q, (m, 3))
        q = _check_array("traction", q, (m, 3))
        area = triangle_areas(self.mid, self.triangles)
        out = np.zeros((self.n_nodes, 3))
        np.add.at(out, self.triangles.ravel(), np.repeat(q * (area / 3.0)[:, None], 3, axis=0))
        return np.stack([0.5 * out, 0.5 * out])

    def element_volumes(self, rule: str = "gauss") -> np.ndarray:
        """(m,) rest volumes [m^3] integrated with the shell rule."""
        return nodal_volume_shares(self.front, self.back, self.triangles, rule).sum(axis=(1, 2))

    def lumped_mass(self, density: float, rule: str = "gauss") -> np.ndarray:
        """Row-sum lumped masses (2, n) of the front and back nodes [kg];
        ``density`` [kg/m^3] finite and > 0."""
        shares = nodal_volume_shares(self.front, self.back, self.triangles, rule)  # (m, 2, 3)
        return lump_volume_shares(shares, self.triangles, self.n_nodes, density)


def lump_volume_shares(shares, triangles, n: int, density: float) -> np.ndarray:
    """(2, n) front/back lumped masses [kg] from the wedges' nodal volume shares
    ``(m, 2, 3)`` [m^3] (:func:`nodal_volume_shares`) at ``density`` [kg/m^3]."""
    if not (is_real(density) and np.isfinite(density) and density > 0):
        raise ValueError(f"density must be a finite number > 0 [kg/m^3], got {density!r}")
    out = np.zeros((2, n))
    for layer in range(2):
        np.add.at(out[layer], triangles.ravel(), shares[:, layer].ravel())
    return density * out


def nodal_volume_shares(front, back, triangles, rule: str = "gauss") -> np.ndarray:
    """(m, 2, 3) integrals of the front/back shape functions over each wedge [m^3].

    These are the row sums of the consistent mass matrix divided by density;
    positive for any non-inverted linear wedge.
    """
    q = shell_quadrature(rule)
    M = 0.5 * (front + back)[triangles]
    D = (front - back)[triangles]
    from .kernels import _covariant_basis, _cross, _dot  # local: avoid an import cycle
    G = _covariant_basis(M, D, q.xi, q.zeta)
    detJ = _dot(_cross(G[:, :, 0], G[:, :, 1]), G[:, :, 2])
    dV = detJ * q.weight                                          # (m, 9)
    N = q.N                                                       # (9, 3)
    front_w = 0.5 * (1 + q.zeta)[:, None] * N
    back_w = 0.5 * (1 - q.zeta)[:, None] * N
    return np.stack([dV @ front_w, dV @ back_w], axis=1)
