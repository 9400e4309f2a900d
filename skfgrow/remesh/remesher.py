"""The remesh driver: analysis, operations, transfer (thesis Algorithm 2).

One *pass* is: analyse the current mesh (:func:`~skfgrow.remesh.sizing.analyse`),
refine (split rounds, each followed by flips) then coarsen (collapse rounds,
each followed by flips), then transfer the face fields. Passes repeat on
their own output until one changes nothing (``max_passes`` bounds them), so
that the returned mesh is a fixed point of analysis + operations and a second
call with the same state changes nothing.
"""

from __future__ import annotations

import copy
import time

import numpy as np

from .config import HOLD_FLAG, REQUIRED_VERTEX_FIELDS, MeshFields, RemeshConfig, RemeshReport
from .operations import WorkMesh, coarsen, refine
from .sizing import face_tensors
from .transfer import (idw_transfer, integration_points, pack_face_points, points_tree,
                       unpack_face_points)

__all__ = ["remesh", "remesh_pass"]


def _pack_vertex(fields: MeshFields):
    names = list(REQUIRED_VERTEX_FIELDS) + [k for k in fields.vertex if k not in REQUIRED_VERTEX_FIELDS]
    n = fields.n_vertices
    cols, layout, offset = [], [], 0
    for name in names:
        arr = np.asarray(fields.vertex[name], dtype=float)
        flat = arr.reshape(n, -1)
        layout.append((name, arr.shape[1:], offset, offset + flat.shape[1]))
        offset += flat.shape[1]
        cols.append(flat)
    flag_names = list(fields.flags)
    flags = np.stack([np.asarray(fields.flags[k], bool) for k in flag_names], axis=1) \
        if flag_names else np.zeros((n, 0), bool)
    return np.concatenate(cols, axis=1), layout, flags, flag_names


def _resized_faces(fields: MeshFields, previous):
    """Faces of ``fields`` (the output of the pass whose work mesh is
    ``previous``) whose analysis may differ from that pass's, or None
    (everything) without a previous pass.

    A face's sizing depends on its own vertex data and face points and on the
    vertex normals at its corners. A face the pass kept (``forig >= 0``)
    keeps its vertices, data and face points; a vertex keeps its normal if
    all its faces were kept (they are summed in the same order) and it has as
    many as before. The others are resized.
    """
    if previous is None or getattr(previous, "_S0", None) is None \
            or previous.m != fields.n_faces or previous.n != fields.n_vertices:
        return None
    t = previous.tris
    new_face = previous.forig < 0
    dirty = previous.vorig < 0
    dirty[t[new_face].ravel()] = True
    kept = np.flatnonzero(~dirty)
    dirty[kept] = np.bincount(t.ravel(), minlength=len(dirty))[kept] \
        != previous._valence0[previous.vorig[kept]]
    return np.flatnonzero(new_face | dirty[t].any(axis=1))


def _kept_integrals(V, vlayout, config):
    """``(columns of V, allowed change per unit area)`` of the fields whose
    integral flips and collapses must keep (``config.keep_integral``), or None."""
    cols = [np.arange(a, b) for name, _, a, b in vlayout if name in config.keep_integral]
    if not cols:
        return None
    cols = np.concatenate(cols)
    return cols, config.keep_integral_tolerance * np.abs(V[:, cols]).max(axis=0, initial=0.0)


class IntegralBudget:
    """What the operations of one remesh call may change, together, of the
    integrals they keep (``RemeshConfig.keep_integral_budget``), and what they
    changed so far: ``allowed (C,)``, ``spent (C,)`` (signed), in the units of
    field x area, per column of the kept fields."""

    def __init__(self, allowed):
        self.allowed = np.asarray(allowed, dtype=float)
        self.spent = np.zeros_like(self.allowed)


def _integral_budget(work, config):
    """The call's :class:`IntegralBudget` from its first pass's work mesh
    (``keep_integral_budget`` times the P1 integral of |field| over the rest
    front surface), or None."""
    if work.keep is None or config.keep_integral_budget is None:
        return None
    U = np.abs(work.V[:, work.keep[0]])
    total = (work.area[:, None] * U[work.tris].sum(axis=1)).sum(axis=0) / 3.0
    return IntegralBudget(config.keep_integral_budget * total)


class _TransferSource:
    """The face fields at the start of a remesh call, from which every pass
    resamples the faces it changed (IDW): each face is interpolated once from
    the input state, not again from an earlier pass's interpolation, and the
    k-d tree of the input points is built once per call, not once per pass
    (29 ms at 22k faces)."""

    def __init__(self, fields: MeshFields):
        self.fields = fields
        self._points = self._tree = None

    @property
    def points(self):
        if self._points is None:
            f = self.fields
            self._points = integration_points(f.vertex["rest_front"], f.vertex["rest_back"], f.triangles)
        return self._points

    @property
    def tree(self):
        if self._tree is None:
            self._tree = points_tree(self.points)
        return self._tree


def remesh_pass(fields: MeshFields, config: RemeshConfig, report: RemeshReport, previous=None,
                source=None, budget=None):
    """One analysis + operations + transfer pass; returns ``(new_fields, work)``.

    ``new_fields`` is None when the pass changed nothing. ``previous`` is the
    :class:`WorkMesh` of the pass that produced ``fields``: then flips and
    collapses are only re-evaluated near vertices whose faces that pass
    changed or whose sizing the new analysis changed (elsewhere the verdicts
    of the previous pass stand); the analysis and the adjacency and geometry
    are then only recomputed near the faces that pass changed (bit for bit
    what a full recomputation gives). ``source``: the call's
    :class:`_TransferSource` (IDW resamples the changed faces from the call's
    input); without it, from this pass's input. ``budget``: the call's
    :class:`IntegralBudget` (the first pass makes it; ``work.keep_budget``).
    """
    t0 = time.perf_counter()
    fields.validate()
    resized = _resized_faces(fields, previous)
    if resized is None:
        S, _, _ = face_tensors(fields, config)
    else:
        S = previous._S0[np.maximum(previous.forig, 0)]
        S[resized] = face_tensors(fields, config, resized)[0]
    V, vlayout, flags, flag_names = _pack_vertex(fields)
    D = layout = None
    if config.transfer == "conservative" and fields.face_points:
        D, layout = pack_face_points(fields.face_points, fields.n_faces)
    # the work mesh computes the rest of the analysis: vertex sizing, edge sizes
    work = WorkMesh(fields.triangles, V, flags, S, D, previous, resized)
    work.hold = flag_names.index(HOLD_FLAG) if HOLD_FLAG in flag_names else None
    work.keep = _kept_integrals(V, vlayout, config)
    work.keep_budget = budget if budget is not None else _integral_budget(work, config)
    work._S0 = S
    work._valence0 = np.bincount(work.tris.ravel(), minlength=work.n)
    work.mark_corners(config.corner_angle)
    t1 = time.perf_counter()
    if previous is not None:
        changed = np.zeros(work.n, dtype=bool)
        changed[previous.tris[previous.forig < 0].ravel()] = True
        changed |= previous.vorig < 0
        scale = np.abs(previous.T).max()
        # relative test per vertex, far above rounding so mirror images agree
        norm = np.abs(previous.T).max(axis=(1, 2))
        changed |= np.abs(work.T - previous.T).max(axis=(1, 2)) > 1e-9 * norm + 1e-15 * scale
        work.dirty[:] = changed[:, None]
    refine(work, config)
    coarsen(work, config)
    t2 = time.perf_counter()
    report.analysis_time += t1 - t0
    report.operations_time += t2 - t1
    report.passes += 1
    report.splits += work.splits
    report.flips += work.flips
    report.collapses += work.collapses
    report.rounds += work.rounds
    for key, count in work.rejected.items():
        report.rejected[key] = report.rejected.get(key, 0) + count
    if not work.changed:
        return None, work
    n = work.n
    vertex = {name: np.ascontiguousarray(work.V[:, a:b]).reshape((n,) + tuple(shape))
              for name, shape, a, b in vlayout}
    flag_dict = {name: work.flags[:, k].copy() for k, name in enumerate(flag_names)}
    tris = work.tris.copy()
    if D is not None:
        face_points = unpack_face_points(work.D, layout)
    elif fields.face_points:
        # The previous pass computed this pass's input points; unchanged faces
        # keep their points (same vertices), so only changed ones are computed.
        old = getattr(previous, "_points", None)
        if (old is None or len(old) != fields.n_faces) and source is not None and fields is source.fields:
            old = source.points             # the first pass: its input is the call's
        elif old is None or len(old) != fields.n_faces:
            old = integration_points(fields.vertex["rest_front"], fields.vertex["rest_back"],
                                     fields.triangles)
        todo = np.flatnonzero(work.forig < 0)
        new = old[np.maximum(work.forig, 0)]
        new[todo] = integration_points(vertex["rest_front"], vertex["rest_back"], tris[todo])
        work._points = new
        if source is None:
            face_points = idw_transfer(old, fields.face_points, new, work.forig, config.idw_neighbours)
        else:
            # kept faces copy this pass's input; changed ones come from the call's input
            fresh = idw_transfer(source.points, source.fields.face_points, new[todo],
                                 np.full(len(todo), -1), config.idw_neighbours, tree=source.tree) \
                if len(todo) else None
            face_points = {}
            for name, arr in fields.face_points.items():
                arr = np.asarray(arr)
                out = np.take(arr.reshape(arr.shape[0], -1), np.maximum(work.forig, 0), axis=0)
                out = out.reshape((len(tris),) + arr.shape[1:])
                if fresh is not None:
                    out[todo] = fresh[name]
                face_points[name] = out
    else:
        face_points = {}
    report.transfer_time += time.perf_counter() - t2
    return MeshFields(tris, vertex, flag_dict, face_points), work


def remesh(fields: MeshFields, config: RemeshConfig):
    """Adaptive remeshing of thesis 3.8; returns ``(new_fields, report)``.

    The input is never modified; the output is a new :class:`MeshFields`
    (a deep copy when nothing changed). ``report.vertex_origin`` and
    ``report.face_origin`` map output entities to unchanged input ones.
    """
    fields.validate()
    report = RemeshReport()
    current = fields
    vorig = np.arange(fields.n_vertices)
    forig = np.arange(fields.n_faces)
    work = budget = None
    source = _TransferSource(fields)
    for _ in range(config.max_passes):
        new, work = remesh_pass(current, config, report, work, source, budget)
        budget = work.keep_budget
        if new is None:
            report.converged = True
            break
        report.changed = True
        vorig = np.where(work.vorig >= 0, vorig[np.maximum(work.vorig, 0)], -1)
        forig = np.where(work.forig >= 0, forig[np.maximum(work.forig, 0)], -1)
        current = new
    if current is fields:
        current = copy.deepcopy(fields)
        current.triangles = np.array(current.triangles)
    report.vertex_origin = vorig
    report.face_origin = forig
    return current, report
