"""Contact of the sheet with itself and with fixed obstacles (thesis 3.9), IPC-style.

The thesis detects proximity and continuous collisions on the front surface
and resolves them with impulses and impact zones (Bridson et al. 2002,
Harmon et al. 2008).  skfgrow uses the incremental-potential-contact
approach instead (Li et al. 2020, through the IPC Toolkit ``ipctk``), which
cannot leave the sheet intersecting:

1. **Barrier forces in the step.**  Every pair of mid-surface elements
   (vertex-triangle, edge-edge; obstacles included) closer than
   ``min_distance + activation`` gets the IPC log-barrier; its gradient
   enters the implicit step as a force and its (PSD-projected) Hessian as a
   stiffness, linearised at the start of the step like the elastic forces.
2. **A collision-free step.**  Continuous collision detection along the
   straight path from the old to the new mid-surface (Tight-Inclusion CCD)
   gives the largest fraction of the step that keeps every pair at least
   ``min_distance`` apart; the step is shortened to it.  A state that starts
   intersection-free therefore stays so, however fast the sheet moves --
   the failure of the thesis's discrete proximity test, where a vertex that
   crosses a triangle within one step goes unseen (tests show both).

The contact surface is the **mid-surface**, and ``min_distance`` defaults to
the sheet's thickness: two layers then touch but never overlap, which a
front-surface test (the thesis) cannot guarantee for the back surfaces.
Contact acts on the configuration that moves: the rest configuration of the
embedding solve when the world mirrors it (every scene without external
forces).  A scene without a :class:`CollisionConfig` runs no contact code.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .mesh import edges as mesh_edges

__all__ = ["CollisionConfig", "Contact", "ContactReport", "ContactError"]


class ContactError(RuntimeError):
    """The contact pass cannot go on (a pair is already closer than ``min_distance``)."""


def _ipctk():
    try:
        import ipctk
    except ImportError as exc:     # pragma: no cover - exercised only without the package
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

    min_distance : closest allowed distance of two mid-surface elements, or of
        the mid-surface and an obstacle [m]; None = the scene's
        ``contact_distance``: the mean initial thickness, but at most 0.2 of
        the smallest triangle altitude and 0.1 of the remesher's size_min
        (non-adjacent elements of one sheet are about an altitude apart; a
        barrier reaching them makes neighbours in the material repel).
    activation : width of the barrier's active zone beyond ``min_distance``
        [m]; None = half of ``min_distance``.  Pairs farther apart feel nothing.
    stiffness : barrier stiffness [J/m^4] (ipctk's barrier acts on squared
        distances); None = IPC's gradient-balancing estimate
        (``ipctk.initial_barrier_stiffness``), recomputed every step from the
        state (no memory between steps, so a resumed run is bit-identical).
    obstacles : tuple of ``(points (k, 3), triangles (l, 3))`` fixed surfaces.
    ccd : ``"additive"`` (default; Li et al. 2021, conservative and fast, built
        for a minimum distance) or ``"tight"`` (Tight-Inclusion, Wang et al.
        2021; measured on the confined-disk test: 0.17 s per step against
        ms for additive).
    ccd_tolerance : Tight-Inclusion CCD tolerance (relative to the scene) [1].
    ccd_max_iterations : cap of the CCD root finder (its default 1e7 can
        practically hang on aligned grids).
    """

    min_distance: float | None = None
    activation: float | None = None
    stiffness: float | None = None
    obstacles: tuple = ()
    ccd: str = "additive"
    ccd_tolerance: float = 1e-6
    ccd_max_iterations: int = 10_000

    def __post_init__(self):
        for name in ("min_distance", "activation", "stiffness"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"CollisionConfig.{name} = {value!r} must be None or finite and > 0")
        if self.ccd not in ("additive", "tight"):
            raise ValueError(f"CollisionConfig.ccd must be 'additive' or 'tight', got {self.ccd!r}")
        if not (self.ccd_tolerance > 0 and int(self.ccd_max_iterations) >= 1):
            raise ValueError("CollisionConfig: ccd_tolerance must be > 0 and ccd_max_iterations >= 1")
        for k, ob in enumerate(self.obstacles):
            if not (isinstance(ob, (tuple, list)) and len(ob) == 2):
                raise ValueError(f"CollisionConfig.obstacles[{k}] must be a (points, triangles) pair")
            p, t = np.asarray(ob[0], float), np.asarray(ob[1])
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
    step_fraction : fraction of the step kept by the CCD filter (1 = whole step).
    min_distance : smallest distance between mid-surface elements (and obstacles)
        after the step [m], among pairs within ``min_distance + activation``;
        inf when none is (not evaluated when the step was out of reach of any
        pair, see :meth:`Contact.out_of_reach`).
    """

    pairs: int
    stiffness: float
    step_fraction: float
    min_distance: float


class Contact:
    """The contact model of one topology: collision mesh, barrier, CCD.

    triangles : (m, 3) sheet topology; n_nodes : its vertex count.
    config : :class:`CollisionConfig`; thickness : default ``min_distance`` [m]
        (the scene passes its ``contact_distance``).
    reference : optional (n, 3) reference positions of the sheet's vertices
        (IPC's edge-edge mollifier scales with reference edge lengths); the
        scene passes its template coordinates, which checkpoints keep, so a
        resumed run builds the same collision mesh.  None = the positions of
        the first call.
    Rebuild after a topology change (remesh, incision).
    """

    def __init__(self, triangles, n_nodes, config: CollisionConfig, thickness: float,
                 reference=None):
        ipc = _ipctk()
        self.config = config
        self.n_nodes = int(n_nodes)
        self.dmin = float(config.min_distance if config.min_distance is not None else thickness)
        self.dhat = float(config.activation if config.activation is not None else 0.5 * self.dmin)
        tri = [np.asarray(triangles, np.int64)]
        obstacle_points = []
        offset = self.n_nodes
        for points, faces in config.obstacles:
            obstacle_points.append(np.asarray(points, float))
            tri.append(np.asarray(faces, np.int64) + offset)
            offset += len(points)
        self.obstacle_points = (np.concatenate(obstacle_points) if obstacle_points
                                else np.zeros((0, 3)))
        faces = np.concatenate(tri)
        e, _ = mesh_edges(faces)
        self._faces = np.asarray(faces, np.int32)
        self._edges = np.asarray(e, np.int32)
        self._mesh = None
        self._reference = None if reference is None else np.asarray(reference, float)
        if config.ccd == "tight":
            self._ccd = ipc.TightInclusionCCD(config.ccd_tolerance, int(config.ccd_max_iterations))
        else:
            self._ccd = ipc.AdditiveCCD(float(config.ccd_max_iterations))

    # ------------------------------------------------------------------ geometry
    def vertices(self, mid) -> np.ndarray:
        """(n + obstacle vertices, 3) collision-mesh vertices for a mid-surface ``mid (n, 3)``."""
        return np.asfortranarray(np.vstack([np.asarray(mid, float), self.obstacle_points]))

    def mesh(self, V):
        if self._mesh is None:
            ref = V if self._reference is None else self.vertices(self._reference)
            self._mesh = _ipctk().CollisionMesh(ref, self._edges, self._faces)
        return self._mesh

    def _bbox_diagonal(self, V) -> float:
        return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0))) or 1.0

    def has_intersections(self, mid) -> bool:
        """Whether the mid-surface (with the obstacles) intersects itself (exact predicates)."""
        ipc = _ipctk()
        V = self.vertices(mid)
        return bool(ipc.has_intersections(self.mesh(V), V, ipc.LBVH()))

    def minimum_distance(self, mid) -> float:
        """Smallest distance of non-adjacent elements within ``dmin + dhat`` [m] (inf if none)."""
        V, mesh, col = self._pairs(mid)
        return self._closest(V, mesh, col)

    def _pairs(self, mid):
        """(vertices, collision mesh, pairs within ``dmin + dhat``) at ``mid (n, 3)``."""
        ipc = _ipctk()
        V = self.vertices(mid)
        mesh = self.mesh(V)
        col = ipc.NormalCollisions()
        col.build(mesh, V, self.dhat, dmin=self.dmin, broad_phase=ipc.LBVH())
        return V, mesh, col

    @staticmethod
    def _closest(V, mesh, col) -> float:
        if len(col) == 0:
            return np.inf
        return float(np.sqrt(max(col.compute_minimum_distance(mesh, V), 0.0)))

    # ------------------------------------------------------------------ forces
    def linearise(self, mid, elastic_force=None, average_mass=1.0):
        """Barrier force and stiffness on the sheet's vertices at ``mid (n, 3)``.

        Returns ``(force (3n,), stiffness (3n, 3n) CSR or None, pairs, kappa)``:
        force = -kappa grad B, stiffness = kappa (PSD-projected) Hess B, in the
        vertex-major x, y, z order of the mid-surface unknowns.
        ``elastic_force (3n,)`` sets the IPC stiffness estimate when
        ``config.stiffness`` is None.
        """
        ipc = _ipctk()
        n3 = 3 * self.n_nodes
        V, mesh, col = self._pairs(mid)
        if len(col) == 0:
            return np.zeros(n3), None, 0, 0.0
        closest = self._closest(V, mesh, col)
        if not closest > self.dmin:
            # the barrier is only defined above d_min; a state already closer was
            # not produced by this pass (contact switched on late, or an overlap
            # in the initial shape)
            raise ContactError(f"two mid-surface elements are {closest:.4g} apart, not farther than "
                               f"min_distance = {self.dmin:.4g}: the state already overlaps by the "
                               f"contact's measure (switch contact on from the start, or lower "
                               f"min_distance)")
        unit = ipc.BarrierPotential(self.dhat, 1.0)
        grad = np.asarray(unit.gradient(col, mesh, V)).reshape(-1)[:n3]
        kappa = self.config.stiffness
        if kappa is None:
            barrier = ipc.ClampedLogBarrier()
            ge = np.zeros(len(V) * 3)
            if elastic_force is not None:
                ge[:n3] = -np.asarray(elastic_force, float)
            gb = np.zeros(len(V) * 3)
            gb[:n3] = grad
            kappa, _ = ipc.initial_barrier_stiffness(self._bbox_diagonal(V), barrier, self.dhat,
                                                     float(average_mass), ge, gb, dmin=self.dmin)
        try:
            H = unit.hessian(col, mesh, V, project_hessian_to_psd=ipc.PSDProjectionMethod.CLAMP)
        except RuntimeError:
            # the eigen-projection can fail on a (near-)degenerate pair (parallel
            # edges); the absolute-value projection is also PSD
            H = unit.hessian(col, mesh, V, project_hessian_to_psd=ipc.PSDProjectionMethod.ABS)
        H = sp.csr_matrix(H)[:n3, :n3]
        return -kappa * grad, kappa * H, len(col), float(kappa)

    # ------------------------------------------------------------------ CCD
    def out_of_reach(self, mid0, mid1, pairs) -> bool:
        """Whether no pair can come within ``min_distance`` on the step ``mid0 -> mid1``.

        True when no pair was within ``min_distance + activation`` at ``mid0``
        (``pairs == 0``) and no vertex moves ``activation / 2`` or more: two
        elements close at most twice that (obstacles do not move).
        """
        if pairs != 0:
            return False
        step = np.asarray(mid1, float) - np.asarray(mid0, float)
        return bool(np.sqrt(np.max(np.sum(step ** 2, axis=1))) < 0.5 * self.dhat)

    def safe_fraction(self, mid0, mid1, *, pairs=None) -> float:
        """Largest fraction of the straight step ``mid0 -> mid1`` that keeps ``min_distance``.

        ``pairs``: the number of pairs within ``min_distance + activation`` at
        ``mid0`` (from :meth:`linearise`).  With none, every pair starts at
        least ``activation`` farther than ``min_distance``, and no vertex moving
        less than ``activation / 2`` can close that gap (obstacles do not
        move): the whole step is safe without running the CCD.
        """
        ipc = _ipctk()
        if self.out_of_reach(mid0, mid1, pairs):
            return 1.0
        V0, V1 = self.vertices(mid0), self.vertices(mid1)
        return float(ipc.compute_collision_free_stepsize(self.mesh(V0), V0, V1, min_distance=self.dmin,
                                                         broad_phase=ipc.LBVH(),
                                                         narrow_phase_ccd=self._ccd))
