"""The simulation state: every array a growth run carries, in one place.

Grouped by where it lives, so that the remesher can remap every field and a
checkpoint can save all of it:

per vertex (n = number of surface vertices; index 0/1 of a leading 2 = front/back)
    rest        (2, n, 3)  rest positions of front and back nodes [m]
    world       (2, n, 3)  world positions [m] (mirrors ``rest`` when the scene
                           has no external forces)
    velocity    (2, n, 3)  rest-configuration velocity of the embedding solve [m/s]
    world_velocity (2, n, 3) world velocity [m/s] (zero when mirrored)
    morphogen   (n, k)     concentration of each species [1]
    absorbed    (n, k)     morphogen of each species converted into growth so far
                           [1]; times the species' gain it is the growth strain
                           amplitude the node has received [-] (a record: the
                           mechanics reads the target metric, never this)
    morphogen_fine (n_f, k) concentration on the diffusion's own mesh when it is
                           the shell's mesh refined (``SceneConfig.diffusion_refinement``
                           > 0; its first n vertices are the shell's, where
                           ``morphogen`` copies it); shape (0, k) otherwise
    pinned      (n,)       bool, vertices whose nodes never move
    sources     (s, n)     bool, membership of each morphogen source
per element (m = number of triangles)
    triangles   (m, 3)     int topology
per integration point
    target      (m, 9, 3, 3) target covariant metric (natural coordinates) that
                           defines the residual plastic strain, see
                           :mod:`skfgrow.shell.metric`
    plastic     (m, 9, 3, 3) accumulated plastic strain in rest element frames
                           (multiplicative-decomposition variant only; else zero)
scalars
    time [s], step [1]

Caches that depend only on the topology (sparsity pattern, factorisations,
diffusion operators) live in the scene, are rebuilt after a topology change
and are never saved.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

__all__ = ["State"]

_ARRAYS = ("rest", "world", "velocity", "world_velocity", "morphogen", "absorbed", "pinned",
           "sources", "triangles", "target", "plastic", "morphogen_fine")


@dataclass
class State:
    rest: np.ndarray
    world: np.ndarray
    velocity: np.ndarray
    world_velocity: np.ndarray
    morphogen: np.ndarray
    absorbed: np.ndarray
    pinned: np.ndarray
    sources: np.ndarray
    triangles: np.ndarray
    target: np.ndarray
    plastic: np.ndarray
    time: float = 0.0
    step: int = 0
    morphogen_fine: np.ndarray | None = None

    def __post_init__(self):
        if self.morphogen_fine is None:
            self.morphogen_fine = np.zeros((0, np.shape(self.morphogen)[1]))

    @property
    def n_nodes(self) -> int:
        return self.rest.shape[1]

    @property
    def n_elements(self) -> int:
        return self.triangles.shape[0]

    @property
    def world_mid(self) -> np.ndarray:
        """(n, 3) mid-surface of the world configuration [m]: the shell's own
        geometry, where shape measures are taken (the front face of a bent
        sheet is offset from it by half the thickness, so its width and height
        depend on which way the sheet buckled)."""
        return 0.5 * (self.world[0] + self.world[1])

    def copy(self) -> "State":
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        for name in _ARRAYS:
            kw[name] = kw[name].copy()
        return State(**kw)

    def to_arrays(self) -> tuple[dict, dict]:
        """(arrays, meta) for :func:`skfgrow.io.save_checkpoint`."""
        return ({name: getattr(self, name) for name in _ARRAYS},
                {"time": float(self.time), "step": int(self.step)})

    @classmethod
    def from_arrays(cls, arrays: dict, meta: dict) -> "State":
        arrays = dict(arrays)
        if "absorbed" not in arrays and "morphogen" in arrays:
            # checkpoints written before the record existed: it restarts from
            # zero (it does not enter the mechanics, so the run is unchanged)
            arrays["absorbed"] = np.zeros_like(np.asarray(arrays["morphogen"]))
        if "morphogen_fine" not in arrays and "morphogen" in arrays:
            # checkpoints written before the refined diffusion existed had none
            arrays["morphogen_fine"] = np.zeros((0, np.shape(arrays["morphogen"])[1]))
        missing = [name for name in _ARRAYS if name not in arrays]
        if missing:
            raise ValueError(f"checkpoint lacks state arrays {missing}")
        return cls(**{name: np.asarray(arrays[name]) for name in _ARRAYS},
                   time=float(meta["time"]), step=int(meta["step"]))

    def check_finite(self) -> None:
        """Raise FloatingPointError naming the first non-finite field and index."""
        if not np.isfinite(self.time):
            raise FloatingPointError(f"non-finite time {self.time!r}")
        for name in ("rest", "world", "velocity", "world_velocity", "morphogen", "absorbed", "target",
                     "plastic", "morphogen_fine"):
            a = getattr(self, name)
            if np.isfinite(a).all():          # the common case; argwhere only to name the culprit
                continue
            bad = np.argwhere(~np.isfinite(a))
            if bad.size:
                raise FloatingPointError(f"non-finite {name} at index {tuple(int(i) for i in bad[0])}")
