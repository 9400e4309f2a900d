"""Contact of the sheet with itself and with fixed obstacles (thesis 3.9), IPC-style.

The thesis detects proximity and continuous collisions on the front surface
and resolves them with impulses and impact zones (Bridson et al. 2002,
Harmon et al. 2008).  skfgrow uses the incremental-potential-contact
approach instead (Li et al. 2020, through the IPC Toolkit ``ipctk``), which
cannot leave the sheet intersecting:

1. **Barrier forces in the step.**  Every pair of contact-surface elements
   (vertex-triangle, edge-edge; obstacles included) closer than
   ``min_distance + activation`` gets the IPC log-barrier; its gradient
   enters the implicit step as a force and its (PSD-projected) Hessian as a
   stiffness, linearised at the start of the step like the elastic forces.
2. **A collision-free step.**  Continuous collision detection along the
   straight path from the old to the new surface (additive or Tight-Inclusion CCD)
   gives the largest fraction of the step that keeps every pair at least
   ``min_distance`` apart; the step is shortened to it.  A state that starts
   intersection-free therefore stays so, however fast the sheet moves --
   the failure of the thesis's discrete proximity test, where a vertex that
   crosses a triangle within one step goes unseen (tests show both).
   Equilibrium corrections (``SceneConfig.equilibrium_iterations``) are such
   steps too, and their line search counts the barrier energy
   (:meth:`Contact.barrier_energy`).

Which surface touches (``CollisionConfig.surface``):

- ``"mid"``: the **mid-surface**, with ``min_distance`` = the thickness: two
  layers then touch but never overlap as solids.  Right for thin sheets.
- ``"faces"``: the **front and back surfaces** (the solid-shell's own nodes)
  joined by side strips along the boundary, with a small ``min_distance``
  (at most a third of the thickness).  Needed where the thickness exceeds
  what a mid-surface barrier can use: its zone (1.5 x ``min_distance``) must
  stay clear of the sheet's own non-adjacent elements, about one triangle
  altitude apart, so on a sheet thicker than ~0.2 altitude the mid-surface
  distance has to be capped below the thickness and layers could overlap
  as solids by the difference (measured: up to 30 % of the thickness on the
  curling sheet, 95 % on the fruit).  The front and back surfaces of one
  element are a thickness apart, well outside their own barrier zone.
- ``"auto"`` (default): the scene picks ``"mid"`` when the thickness fits
  under that cap (or ``min_distance`` is given), else ``"faces"``; a thin
  sheet pays nothing for the doubled collision mesh.

Contact acts on the configuration that moves: the rest configuration of the
embedding solve when the world mirrors it (every scene without external
forces).  A scene without a :class:`CollisionConfig` runs no contact code.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .checks import is_count, is_real
from .mesh import boundary_edges as mesh_boundary_edges
from .mesh import edges as mesh_edges

__all__ = ["CollisionConfig", "Contact", "ContactReport", "ContactError"]


#: gap (as a fraction of ``activation`` beyond ``min_distance``) at which the
#: barrier balances the largest pressing elastic force (Contact._stiffness).
#: Measured on the confined disk and the 20 x 20 curling sheet: 0.5 holds the
#: layers visibly apart and on the disk the stiffer barrier inverted a rim
#: wedge at 3.22 s; 0.1 and 0.2 shorten no step on either; 0.1 keeps the
#: closest pairs nearest min_distance.
REFERENCE_GAP = 0.1

#: longest step (largest surface-vertex motion, as a multiple of ``activation``)
#: for which :meth:`Contact.out_of_reach` tries a distance query before
#: falling back on the CCD; past it the query would gather many pairs.
REACH_QUERY_LIMIT = 4.0


class ContactError(RuntimeError):
    """The contact pass cannot go on (a pair is already closer than ``min_distance``)."""


def _ipctk():
    try:
        import ipctk
    except ImportError as exc:
        raise ImportError("collision handling needs the IPC Toolkit: pip install ipctk "
                          "(or pip install 'skfgrow[contact]')") from exc
    # one thread: ipctk's parallel reductions add the pairs' gradients in a
    # varying order, which changes the last bits from run to run (measured:
    # two identical runs parted by 1.7e-21 at the first contact step) and
    # would break the bit-identical resume
    if ipctk.get_num_threads() != 1:
        ipctk.set_num_threads(1)
    return ipctk


@dataclass(frozen=True)
class CollisionConfig:
    """Options of the contact pass.

    min_distance : closest allowed distance of two elements of the contact
        surface, or of the surface and an obstacle [m]; None = the scene's
        ``contact_distance``: at most 0.2 of the smallest triangle altitude
        and 0.1 of the remesher's size_min (non-adjacent elements of one
        sheet are about an altitude apart; a barrier reaching them makes
        neighbours in the material repel), and for ``surface="mid"`` the
        mean initial thickness, for ``"faces"`` a third of it.
    surface : ``"auto"`` (default), ``"mid"`` or ``"faces"`` (module docstring).
    activation : width of the barrier's active zone beyond ``min_distance``
        [m]; None = half of ``min_distance``.  Pairs farther apart feel nothing.
    stiffness : barrier stiffness [J/m^4] (ipctk's barrier acts on squared
        distances); None = recomputed every step from the state (no memory
        between steps, so a resumed run is bit-identical): the larger of
        IPC's gradient-balancing estimate (``ipctk.initial_barrier_stiffness``)
        and a floor from the largest elastic force pressing a vertex into its
        contacts (:meth:`Contact._stiffness`).
    obstacles : tuple of ``(points (k, 3), triangles (l, 3))`` fixed surfaces.
    ccd : ``"additive"`` (default; Li et al. 2021, conservative and fast, built
        for a minimum distance) or ``"tight"`` (Tight-Inclusion, Wang et al.
        2021; measured on the confined-disk test: 0.17 s per step against
        ms for additive).
    ccd_tolerance : Tight-Inclusion CCD tolerance (relative to the scene) [1].
    ccd_max_iterations : cap of the CCD root finder (its default 1e7 can
        practically hang on aligned grids).
    iterations : solves per step at most: a step the CCD cuts short is solved
        again with the barrier linearised where the cut stopped (1 = one
        linearised solve, cut to its collision-free fraction).
    """

    min_distance: float | None = None
    surface: str = "auto"
    activation: float | None = None
    stiffness: float | None = None
    obstacles: tuple = ()
    ccd: str = "additive"
    ccd_tolerance: float = 1e-6
    ccd_max_iterations: int = 10_000
    iterations: int = 3

    def __post_init__(self):
        for name in ("min_distance", "activation", "stiffness"):
            value = getattr(self, name)
            if value is not None and not (is_real(value) and np.isfinite(value) and value > 0):
                raise ValueError(f"CollisionConfig.{name} = {value!r} must be None or a finite "
                                 f"number > 0")
        if self.surface not in ("auto", "mid", "faces"):
            raise ValueError(f"CollisionConfig.surface must be 'auto', 'mid' or 'faces', "
                             f"got {self.surface!r}")
        if self.ccd not in ("additive", "tight"):
            raise ValueError(f"CollisionConfig.ccd must be 'additive' or 'tight', got {self.ccd!r}")
        if not (is_count(self.iterations) and self.iterations >= 1):
            raise ValueError(f"CollisionConfig.iterations must be an int >= 1, got {self.iterations!r}")
        if not (is_real(self.ccd_tolerance) and np.isfinite(self.ccd_tolerance) and self.ccd_tolerance > 0):
            raise ValueError(f"CollisionConfig.ccd_tolerance must be a finite number > 0, got "
                             f"{self.ccd_tolerance!r}")
        if not (is_count(self.ccd_max_iterations) and self.ccd_max_iterations >= 1):
            raise ValueError(f"CollisionConfig.ccd_max_iterations must be an int >= 1, got "
                             f"{self.ccd_max_iterations!r}")
        for k, ob in enumerate(self.obstacles):
            if not (isinstance(ob, (tuple, list)) and len(ob) == 2):
                raise ValueError(f"CollisionConfig.obstacles[{k}] must be a (points, triangles) pair")
            p, t = np.asarray(ob[0]), np.asarray(ob[1])
            if p.dtype.kind not in "iuf" or t.dtype.kind not in "iu":
                raise ValueError(f"CollisionConfig.obstacles[{k}]: points must be real numbers and "
                                 f"triangles integer vertex ids, got dtypes {p.dtype} and {t.dtype}")
            if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
                raise ValueError(f"CollisionConfig.obstacles[{k}]: points must be a finite (k, 3) array, "
                                 f"got shape {p.shape}")
            if t.ndim != 2 or t.shape[1] != 3 or (t.size and (t.min() < 0 or t.max() >= len(p))):
                raise ValueError(f"CollisionConfig.obstacles[{k}]: triangles must be (l, 3) indices "
                                 f"into its {len(p)} points")


@dataclass
class ContactReport:
    """What the contact pass did in one step.

    pairs : number of active barrier pairs at the start of the step.
    stiffness : barrier stiffness used [J/m^4] (0 without pairs).
    step_fraction : fraction of the step kept by the CCD filter (1 = whole step;
        with equilibrium corrections, the dynamic step's).
    min_distance : smallest distance between contact-surface elements (and obstacles)
        after the step and its equilibrium corrections [m], among pairs within
        ``min_distance + activation``; inf when none is (not evaluated when the
        step was out of reach of any pair, see :meth:`Contact.out_of_reach`).
    iterations : solves the step took (``CollisionConfig.iterations`` at most,
        plus those of its equilibrium corrections).
    """

    pairs: int
    stiffness: float
    step_fraction: float
    min_distance: float
    iterations: int = 1


class Contact:
    """The contact model of one topology: collision mesh, barrier, CCD.

    triangles : (m, 3) sheet topology; n_nodes : its vertex count.
    config : :class:`CollisionConfig`; thickness : default ``min_distance`` [m]
        (the scene passes its ``contact_distance``).
    reference : optional reference configuration, front/back (2, n, 3) or for
        ``surface="mid"`` (n, 3) (IPC's edge-edge mollifier scales with
        reference edge lengths); the scene passes one made from its template
        coordinates, which checkpoints keep, so a resumed run builds the same
        collision mesh.  None = the positions of the first call.
    surface : ``"mid"`` or ``"faces"``; None = ``config.surface``, where
        ``"auto"`` means ``"mid"`` (the scene resolves ``"auto"`` itself).

    Positions passed to the methods are the front/back configuration
    ``(2, n, 3)`` [m]; with ``surface="mid"`` an ``(n, 3)`` mid-surface is
    accepted too.  Rebuild after a topology change (remesh, incision).
    """

    def __init__(self, triangles, n_nodes, config: CollisionConfig, thickness: float,
                 reference=None, surface: str | None = None):
        ipc = _ipctk()
        self.config = config
        self.n_nodes = n = int(n_nodes)
        surface = config.surface if surface is None else surface
        self.surface = "mid" if surface == "auto" else surface
        if self.surface not in ("mid", "faces"):
            raise ValueError(f"Contact: surface must be 'mid' or 'faces', got {surface!r}")
        self.dmin = float(config.min_distance if config.min_distance is not None else thickness)
        self.dhat = float(config.activation if config.activation is not None else 0.5 * self.dmin)
        sheet = np.asarray(triangles, np.int64)
        if self.surface == "faces":
            # front (0..n-1) and back (n..2n-1) layers, closed by two triangles
            # per boundary edge so that nothing slips in between the layers
            a, b = mesh_boundary_edges(sheet).T
            side = np.concatenate([np.c_[a, b, b + n], np.c_[a, b + n, a + n]])
            tri = [sheet, sheet[:, ::-1] + n, side]
        else:
            tri = [sheet]
        self.n_surface = (2 if self.surface == "faces" else 1) * n
        obstacle_points = []
        offset = self.n_surface
        for points, faces in config.obstacles:
            obstacle_points.append(np.asarray(points, float))
            tri.append(np.asarray(faces, np.int64) + offset)
            offset += len(points)
        self.obstacle_points = (np.concatenate(obstacle_points) if obstacle_points
                                else np.zeros((0, 3)))
        #: first collision-mesh vertex of each obstacle, and the end
        self._obstacle_starts = np.cumsum([self.n_surface] + [len(q) for q in obstacle_points])
        faces = np.concatenate(tri)
        e, _ = mesh_edges(faces)
        self._faces = np.asarray(faces, np.int32)
        self._edges = np.asarray(e, np.int32)
        self._mesh = None
        self._g_ref = None
        self._T = None
        self._reference = None
        if reference is not None:
            self._reference = self.surface_points(reference)
        if config.ccd == "tight":
            self._ccd = ipc.TightInclusionCCD(config.ccd_tolerance, int(config.ccd_max_iterations))
        else:
            self._ccd = ipc.AdditiveCCD(float(config.ccd_max_iterations))

    # ------------------------------------------------------------------ geometry
    def surface_points(self, x) -> np.ndarray:
        """Contact-surface vertices ``(n_surface, 3)`` of a configuration ``x``.

        ``x`` : front/back ``(2, n, 3)``, or (``surface="mid"`` only) the
        mid-surface ``(n, 3)``.  "mid": (front + back) / 2; "faces": front
        then back.
        """
        x = np.asarray(x, float)
        n = self.n_nodes
        if x.shape == (2, n, 3):
            return 0.5 * (x[0] + x[1]) if self.surface == "mid" else np.concatenate([x[0], x[1]])
        if x.shape == (n, 3) and self.surface == "mid":
            return x
        want = "(2, n, 3) front/back" + (" or (n, 3) mid-surface" if self.surface == "mid" else "")
        raise ValueError(f"Contact ({self.surface} surface): positions must be {want} with "
                         f"n = {n}, got shape {x.shape}")

    def vertices(self, x) -> np.ndarray:
        """Collision-mesh vertices (contact surface, then obstacles) of a configuration ``x``."""
        return np.asfortranarray(np.vstack([self.surface_points(x), self.obstacle_points]))

    def mesh(self, V):
        if self._mesh is None:
            ipc = _ipctk()
            ref = V if self._reference is None else np.vstack([self._reference, self.obstacle_points])
            self._mesh = ipc.CollisionMesh(np.asfortranarray(ref), self._edges, self._faces)
            if len(self.obstacle_points):
                # obstacles are fixed: their own parts never collide, so only pairs
                # with a sheet vertex count (a triangle soup, two obstacles meeting
                # at an edge or a thin one would otherwise be "in contact" for ever)
                self._mesh.can_collide = ipc.make_static_obstacle_filter(self.n_surface)
        return self._mesh

    def _bbox_diagonal(self, V) -> float:
        return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0))) or 1.0

    def has_intersections(self, x) -> bool:
        """Whether the contact surface (with the obstacles) intersects itself (exact predicates)."""
        ipc = _ipctk()
        V = self.vertices(x)
        return bool(ipc.has_intersections(self.mesh(V), V, ipc.LBVH()))

    def minimum_distance(self, x) -> float:
        """Smallest distance of non-adjacent elements within ``dmin + dhat`` [m] (inf if none)."""
        V, mesh, col = self._pairs(x)
        return self._closest(V, mesh, col)

    def _pairs(self, x, reach=None):
        """(vertices, collision mesh, pairs within ``dmin + reach``) of a configuration
        ``x``; ``reach`` [m] defaults to the activation ``dhat``."""
        ipc = _ipctk()
        V = self.vertices(x)
        mesh = self.mesh(V)
        col = ipc.NormalCollisions()
        col.build(mesh, V, self.dhat if reach is None else float(reach), dmin=self.dmin,
                  broad_phase=ipc.LBVH())
        return V, mesh, col

    def vertices_in_reach(self, x, reach) -> np.ndarray:
        """(n,) bool: sheet vertices of the pairs within ``min_distance + reach`` at ``x``.

        For the faces surface a sheet vertex counts when its front or its
        back node does; obstacle vertices are left out.
        """
        V, mesh, col = self._pairs(x, reach)
        ids = np.array([col[k].vertex_ids(mesh.edges, mesh.faces) for k in range(len(col))],
                       dtype=np.int64).reshape(-1)
        ids = ids[(ids >= 0) & (ids < self.n_surface)] % self.n_nodes
        near = np.zeros(self.n_nodes, dtype=bool)
        near[ids] = True
        return near

    def barrier_energy(self, x) -> tuple:
        """``(B(x), closest distance [m])`` of a configuration ``x``.

        B is the unit IPC barrier (stiffness 1: times the barrier stiffness
        [J/m^4] it is an energy [J]) summed over the pairs within
        ``min_distance + activation`` (0 and inf without any); a pair at or
        inside ``min_distance``, where the barrier is undefined, gives
        B = inf.  Part of the merit of an equilibrium correction in contact
        (:meth:`skfgrow.embedding.EmbeddingSolver.step`).
        """
        V, mesh, col = self._pairs(x)
        closest = self._closest(V, mesh, col)
        if len(col) == 0:
            return 0.0, closest
        if not closest > self.dmin:
            return np.inf, closest
        return float(_ipctk().BarrierPotential(self.dhat, 1.0)(col, mesh, V)), closest

    def closest_pair(self, x) -> tuple:
        """``(distance [m], obstacle)`` of the closest pair within ``min_distance +
        activation`` at ``x``: ``obstacle`` the index of the obstacle in it (into
        ``config.obstacles``), or None for two elements of the sheet; ``(inf,
        None)`` with no pair."""
        V, mesh, col = self._pairs(x)
        best, obstacle = np.inf, None
        for k in range(len(col)):
            c = col[k]
            d = float(np.sqrt(max(c.compute_distance(c.dof(V, mesh.edges, mesh.faces)), 0.0)))
            if d < best:
                ids = np.asarray(c.vertex_ids(mesh.edges, mesh.faces))
                far = ids[ids >= self.n_surface]
                best = d
                obstacle = (int(np.searchsorted(self._obstacle_starts, far[0], side="right")) - 1
                            if far.size else None)
        return best, obstacle

    def overlap_message(self, x) -> str:
        """What is too close at ``x`` (a state whose closest pair is within
        ``min_distance``), and what to change."""
        closest, obstacle = self.closest_pair(x)
        surface = "mid-surface" if self.surface == "mid" else "faces"
        what = (f"two elements of the sheet's {surface} are" if obstacle is None else
                f"the sheet's {surface} and obstacle {obstacle} are")
        cure = ("lower min_distance or give a shape that keeps it" if obstacle is None else
                "move the obstacle away or lower min_distance")
        return (f"{what} {closest:.4g} apart, not farther than min_distance = {self.dmin:.4g}: "
                f"the state already overlaps by the contact's measure ({cure})")

    @staticmethod
    def _closest(V, mesh, col) -> float:
        if len(col) == 0:
            return np.inf
        return float(np.sqrt(max(col.compute_minimum_distance(mesh, V), 0.0)))

    # ------------------------------------------------------------------ forces
    def _to_mid_dir(self, g):
        """Contact-surface vector (3 n_surface,) -> mid/director unknowns (6n,), work-conjugate."""
        n3 = 3 * self.n_nodes
        if self.surface == "mid":
            return np.concatenate([g, np.zeros(n3)])
        # x_front = m + d/2, x_back = m - d/2
        return np.concatenate([g[:n3] + g[n3:], 0.5 * (g[:n3] - g[n3:])])

    def _transform(self):
        """(3 n_surface, 6n) sparse map from mid/director unknowns to the surface's (cached)."""
        if self._T is None:
            n3 = 3 * self.n_nodes
            eye = sp.identity(n3, format="csr")
            self._T = (sp.hstack([eye, sp.csr_matrix((n3, n3))], format="csr") if self.surface == "mid"
                       else sp.bmat([[eye, 0.5 * eye], [eye, -0.5 * eye]], format="csr"))
        return self._T

    def linearise(self, x, elastic_force=None, average_mass=1.0):
        """Barrier force and stiffness at a configuration ``x`` (see class docstring).

        Returns ``(force (6n,), stiffness (6n, 6n) CSR or None, pairs, kappa)``
        in the mid/director unknowns of the embedding solve (vertex-major x,
        y, z; the mid block first): force = -kappa grad B, stiffness = kappa
        (PSD-projected) Hess B, pulled back from the contact surface.
        ``elastic_force (6n,)`` in the same unknowns sets the IPC stiffness
        estimate when ``config.stiffness`` is None.
        """
        ipc = _ipctk()
        ns3 = 3 * self.n_surface
        V, mesh, col = self._pairs(x)
        if len(col) == 0:
            return np.zeros(6 * self.n_nodes), None, 0, 0.0
        closest = self._closest(V, mesh, col)
        if not closest > self.dmin:
            # the barrier is only defined above d_min; a state already closer was
            # not produced by this pass (contact switched on late, or an overlap
            # in the initial shape)
            raise ContactError(self.overlap_message(x))
        unit = ipc.BarrierPotential(self.dhat, 1.0)
        grad = np.asarray(unit.gradient(col, mesh, V)).reshape(-1)[:ns3]
        kappa = self.config.stiffness
        if kappa is None:
            kappa = self._stiffness(V, grad, elastic_force, average_mass)
        try:
            H = unit.hessian(col, mesh, V, project_hessian_to_psd=ipc.PSDProjectionMethod.CLAMP)
        except RuntimeError:
            # the eigen-projection can fail on a (near-)degenerate pair (parallel
            # edges); the absolute-value projection is also PSD
            H = unit.hessian(col, mesh, V, project_hessian_to_psd=ipc.PSDProjectionMethod.ABS)
        T = self._transform()
        H = (T.T @ sp.csr_matrix(H)[:ns3, :ns3] @ T).tocsr()
        return -kappa * self._to_mid_dir(grad), kappa * H, len(col), float(kappa)

    def _stiffness(self, V, grad, elastic_force, average_mass) -> float:
        """Barrier stiffness of this step [J/m^4], from the state alone (no memory).

        The larger of IPC's gradient-balancing estimate at the current
        distances (``ipctk.initial_barrier_stiffness``, with its mass- and
        size-based floor) and the stiffness at which one pair at the
        reference gap ``min_distance + REFERENCE_GAP * activation`` pushes back as hard as
        the largest elastic force that pushes a vertex into its contacts (its
        component along the barrier gradient).  The first alone
        feeds back: a pair that comes close has a steep barrier gradient, so
        the balance gives a small stiffness, which lets it come closer; the
        linearised step then keeps overshooting and the CCD cuts every step
        short (measured on a 20 x 20 curling sheet with faces contact: 70
        steps in a row kept 9.5 % of their motion, the pair stuck at
        min_distance + 1e-8).  With the second, the most pressed pair's
        equilibrium gap is about the reference gap, inside the barrier's zone;
        with it the same run shortens no step.
        """
        ipc = _ipctk()
        ns3 = 3 * self.n_surface
        ge = np.zeros(len(V) * 3)
        if elastic_force is not None:
            ge[:ns3] = -self._from_mid_dir_force(np.asarray(elastic_force, float))
        gb = np.zeros(len(V) * 3)
        gb[:ns3] = grad
        kappa, _ = ipc.initial_barrier_stiffness(self._bbox_diagonal(V), ipc.ClampedLogBarrier(),
                                                 self.dhat, float(average_mass), ge, gb, dmin=self.dmin)
        if elastic_force is None:
            return float(kappa)
        # the elastic force's component that pushes each vertex into its
        # contacts (along the barrier gradient); tangential forces press on nothing
        g = grad.reshape(-1, 3)
        norm = np.linalg.norm(g, axis=1)
        touching = norm > 0
        if not touching.any():
            return float(kappa)
        force = -ge[:ns3].reshape(-1, 3)[touching]
        pressing = float(max(np.max(np.sum(force * g[touching], axis=1) / norm[touching]), 0.0))
        return float(max(kappa, pressing / self._reference_gradient()))

    def _reference_gradient(self) -> float:
        """|grad| of the unit barrier on a vertex at the reference gap above a triangle."""
        if self._g_ref is None:
            ipc = _ipctk()
            d = self.dmin + REFERENCE_GAP * self.dhat
            V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.25, 0.25, d]], float)
            F = np.array([[0, 1, 2]], np.int32)
            E = np.array([[0, 1], [1, 2], [0, 2]], np.int32)
            mesh = ipc.CollisionMesh(V, E, F)
            col = ipc.NormalCollisions()
            col.build(mesh, V, self.dhat, dmin=self.dmin)
            g = np.asarray(ipc.BarrierPotential(self.dhat, 1.0).gradient(col, mesh, V)).reshape(-1, 3)
            self._g_ref = float(np.linalg.norm(g[3]))
        return self._g_ref

    def _from_mid_dir_force(self, f):
        """Mid/director force (6n,) -> the contact surface's vertex forces (3 n_surface,)."""
        n3 = 3 * self.n_nodes
        fm, fd = f[:n3], f[n3:]
        if self.surface == "mid":
            return fm
        return np.concatenate([0.5 * fm + fd, 0.5 * fm - fd])

    # ------------------------------------------------------------------ CCD
    def out_of_reach(self, x0, x1, pairs) -> bool:
        """Whether no pair can come within ``min_distance`` on the step ``x0 -> x1``.

        Only with no pair within ``min_distance + activation`` at ``x0``
        (``pairs == 0``).  Along a straight step every point of an element
        moves at most as far as its farthest vertex, ``delta``, so two elements
        close by at most ``2 delta`` (obstacles do not move).  True when
        ``2 delta`` is below ``activation`` (nothing to compute), or when a
        distance query at ``x0`` finds no pair within ``min_distance + 2
        delta`` (tried for ``delta`` up to :data:`REACH_QUERY_LIMIT`
        activations; on the 20 x 20 curling sheet's faces before contact it
        takes 3.7 ms and clears 294 of 390 steps, each sparing the CCD, 5.7
        ms, and its end-state check, 3.9 ms).
        """
        if pairs != 0:
            return False
        step = self.surface_points(x1) - self.surface_points(x0)
        delta = float(np.sqrt(np.max(np.sum(step ** 2, axis=1)))) if step.size else 0.0
        if delta < 0.5 * self.dhat:
            return True
        if delta > REACH_QUERY_LIMIT * self.dhat:
            return False
        # a hair wider than 2 delta: a pair exactly at the bound is still clear
        return len(self._pairs(x0, 2.0 * delta * (1 + 1e-9))[2]) == 0

    def clear_fraction(self, x0, x1, fraction, halvings: int = 20):
        """``(fraction', closest)``: ``fraction`` of the step ``x0 -> x1``, halved
        until the end state's closest pair is farther than ``min_distance``.

        The CCD's tolerance can leave a pair a hair inside ``min_distance``
        (measured with Tight-Inclusion: 0.003318 for 0.003333), where the
        next step's barrier is undefined.  ``x0`` must be clear itself; after
        ``halvings`` halvings the step is dropped (fraction 0).  ``closest``
        is :meth:`minimum_distance` of the end state [m].
        """
        x0, x1 = np.asarray(x0, float), np.asarray(x1, float)
        for _ in range(halvings):
            closest = self.minimum_distance(x0 + fraction * (x1 - x0))
            if closest > self.dmin:
                return fraction, closest
            fraction *= 0.5
        return 0.0, self.minimum_distance(x0)

    def safe_fraction(self, x0, x1, *, pairs=None) -> float:
        """Largest fraction of the straight step ``x0 -> x1`` that keeps ``min_distance``.

        ``pairs``: the number of pairs within ``min_distance + activation`` at
        ``x0`` (from :meth:`linearise`).  With none, a step that
        :meth:`out_of_reach` clears is safe without running the CCD.  The surface
        is linear in the front/back positions, so the fraction applies to
        the whole configuration.
        """
        ipc = _ipctk()
        if self.out_of_reach(x0, x1, pairs):
            return 1.0
        V0, V1 = self.vertices(x0), self.vertices(x1)
        return float(ipc.compute_collision_free_stepsize(self.mesh(V0), V0, V1, min_distance=self.dmin,
                                                         broad_phase=ipc.LBVH(),
                                                         narrow_phase_ccd=self._ccd))
