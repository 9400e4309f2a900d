"""Mesh analysis (thesis 3.8.1): sizing tensors per face, per vertex, per edge.

The rest front surface is the material space. Every face gets an orthonormal
tangent basis ``U = [t1, t2]`` (``(3, 2)``) of its rest front triangle, with
``t1`` along its first edge; 2D coordinates ``u = U^T x``. A sizing tensor
``M`` (length**-2) measures an edge ``du`` as ``s = sqrt(du^T M du)``; an edge
of size 1 has the target length.

Face sizing (3.8.1.5)::

    M_e = M_crv / dn**2 + M_vel / dv**2 + M_plastic / s**2 + M_elastic / s_el**2

with ``M_crv = G_n^T G_n`` (``G_n`` the ``(3, 2)`` gradient of the front
vertex normals with respect to the 2D rest coordinates), ``M_vel = G_v^T G_v``
likewise for ``velocity_front``, ``M_plastic = U^T P^T P U`` with
``P = abs(mean_q sym(eps_q))`` and ``M_elastic = |E|^T |E|`` with ``E`` the
Green-Lagrange strain of the face (world front vs rest front) in its frame.
The eigenvalues are clamped to ``[size_max**-2, size_min**-2]`` and the
smaller is raised to ``aspect_min**2`` times the larger (3.8.1.6).

To average tensors of differently oriented faces they are embedded in 3D as
tangent tensors ``S = U M U^T`` (``(3, 3)``). Vertex sizing (3.8.1.7) is the
rest-area-weighted mean of the incident faces' ``S``, projected onto the
vertex tangent plane (normal = area-weighted rest front vertex normal):
``T_i = P_i S_i P_i`` with ``P_i = I - n_i n_i^T``, so that the edge size
(3.8.1.8) ``s_ij**2 = 1/2 (du^T T_i du + du^T T_j du)`` uses ``du`` projected
into each vertex's tangent plane. The thesis weights by world area; rest
(material) area is used here, as in ARCSim, so that sizing is a property of
the material.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh import tangent_frames as _mesh_tangent_frames

from .. import mesh as _mesh
from .config import MeshFields, RemeshConfig

__all__ = ["Sizing", "analyse", "face_tensors", "face_frames", "surface_gradient", "face_metric",
           "clamp_metric", "vertex_tensors", "edge_sizes", "tangent_frames"]


@dataclass
class Sizing:
    """Result of :func:`analyse`.

    face : (m, 2, 2)        clamped face sizing in the face frame (length**-2)
    face_frames : (m, 3, 2) face tangent bases ``U``
    face_tensor : (m, 3, 3) ``U M U^T``
    vertex : (n, 2, 2)      vertex sizing in the vertex frame
    vertex_frames : (n, 3, 2) vertex tangent bases (from rest front vertex normals)
    vertex_tensor : (n, 3, 3) projected 3D vertex tensors ``T_i``
    """

    face: np.ndarray
    face_frames: np.ndarray
    face_tensor: np.ndarray
    vertex: np.ndarray
    vertex_frames: np.ndarray
    vertex_tensor: np.ndarray

    def edge_sizes(self, points, edges):
        """Sizes ``(k,)`` of ``edges (k, 2)`` with rest positions ``points (n, 3)``."""
        return edge_sizes(points, edges, self.vertex_tensor)


def tangent_frames(normals):
    """Orthonormal tangent bases ``(n, 3, 2)`` for unit normals ``(n, 3)``
    (the two tangents of :func:`skfgrow.mesh.tangent_frames` as columns)."""
    return np.stack(_mesh_tangent_frames(normals), axis=2)


def face_frames(points, triangles):
    """Face tangent bases and inverse 2D edge matrices of the triangles.

    Returns
    -------
    U : (m, 3, 2)    orthonormal ``[t1, t2]``, ``t1`` along ``p1 - p0``
    Dinv : (m, 2, 2) inverse of ``[u1 - u0, u2 - u0]`` (2D coordinates in U)
    areas : (m,)
    normals : (m, 3) unit normals
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    e1 = p[t[:, 1]] - p[t[:, 0]]
    e2 = p[t[:, 2]] - p[t[:, 0]]
    c = np.cross(e1, e2)
    dbl = np.linalg.norm(c, axis=1)
    if np.any(dbl <= 0):
        bad = int(np.flatnonzero(dbl <= 0)[0])
        raise ValueError(f"rest front triangle {bad} is degenerate (zero area)")
    n = c / dbl[:, None]
    l1 = np.linalg.norm(e1, axis=1)
    t1 = e1 / l1[:, None]
    t2 = np.cross(n, t1)
    a, b = np.sum(e2 * t1, axis=1), np.sum(e2 * t2, axis=1)
    # D = [[l1, a], [0, b]] (columns u1 - u0, u2 - u0); b > 0 by construction.
    Dinv = np.zeros((len(t), 2, 2))
    Dinv[:, 0, 0] = 1.0 / l1
    Dinv[:, 0, 1] = -a / (l1 * b)
    Dinv[:, 1, 1] = 1.0 / b
    return np.stack([t1, t2], axis=2), Dinv, 0.5 * dbl, n


def surface_gradient(values, triangles, Dinv):
    """Gradient ``(m, d, 2)`` of a P1 vertex field ``values (n, d)`` w.r.t. 2D face coordinates."""
    v = np.asarray(values, dtype=float)
    t = np.asarray(triangles)
    dv = np.stack([v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]]], axis=2)  # (m, d, 2)
    return dv @ Dinv


def _square(E, mode):
    """``P^T P`` with ``P = abs(E)`` for symmetric ``E (..., k, k)``."""
    if mode == "spectral":
        return E @ E          # |E|_spectral^T |E|_spectral = E^2
    P = np.abs(E)
    return np.swapaxes(P, -1, -2) @ P


def face_metric(fields: MeshFields, config: RemeshConfig, U=None, Dinv=None, faces=None):
    """Unclamped weighted face sizing ``(m, 2, 2)`` (length**-2), thesis 3.8.1.5.

    ``faces (r,)``: only these faces (then ``(r, 2, 2)``, and ``U, Dinv`` are
    theirs); each row equals that of the full computation bit for bit (the
    vertex normals are summed over the incident faces in the same order).
    """
    t_all = np.asarray(fields.triangles)
    t = t_all if faces is None else t_all[faces]
    rest = fields.vertex["rest_front"]
    if U is None:
        U, Dinv, _, _ = face_frames(rest, t)
    m = len(t)
    M = np.zeros((m, 2, 2))
    if config.refine_angle is not None:
        src = fields.vertex["world_front" if config.curvature_from == "world" else "rest_front"]
        if faces is None:
            nrm = _mesh.vertex_normals(src, t)
        else:
            near = np.zeros(len(src), dtype=bool)
            near[t] = True
            nrm = _mesh.vertex_normals(src, t_all[near[t_all].any(axis=1)])
        G = surface_gradient(nrm, t, Dinv)
        M += np.swapaxes(G, 1, 2) @ G / config.refine_angle ** 2
    if config.refine_velocity is not None and "velocity_front" in fields.vertex:
        G = surface_gradient(fields.vertex["velocity_front"], t, Dinv)
        M += np.swapaxes(G, 1, 2) @ G / config.refine_velocity ** 2
    if config.refine_plastic is not None and "plastic" in fields.face_points:
        eps = fields.face_points["plastic"]
        eps = (eps if faces is None else eps[faces]).mean(axis=1)
        eps = 0.5 * (eps + np.swapaxes(eps, 1, 2))
        M += np.swapaxes(U, 1, 2) @ _square(eps, config.strain_abs) @ U / config.refine_plastic ** 2
    if config.refine_elastic is not None:
        F = surface_gradient(fields.vertex["world_front"], t, Dinv)      # (m, 3, 2)
        E = 0.5 * (np.swapaxes(F, 1, 2) @ F - np.eye(2))
        M += _square(E, config.strain_abs) / config.refine_elastic ** 2
    return M


def clamp_metric(M, config: RemeshConfig):
    """Clamp eigenvalues of ``M (m, 2, 2)`` to the size bounds and the aspect limit."""
    M = 0.5 * (M + np.swapaxes(M, 1, 2))
    lam, Q = np.linalg.eigh(M)
    lam = np.clip(lam, config.size_max ** -2, config.size_min ** -2)
    lam[:, 0] = np.maximum(lam[:, 0], config.aspect_min ** 2 * lam[:, 1])
    return (Q * lam[:, None, :]) @ np.swapaxes(Q, 1, 2)


def _scatter_rows(index, values, n):
    """``out[index[r]] += values[r]`` for ``values (r, d)`` -> ``(n, d)``."""
    out = np.empty((n, values.shape[1]))
    for c in range(values.shape[1]):
        out[:, c] = np.bincount(index, weights=values[:, c], minlength=n)
    return out


def vertex_tensors(points, triangles, face_tensor, areas=None, normals=None, rows=None):
    """Projected vertex sizing tensors ``(n, 3, 3)`` from face tensors ``(m, 3, 3)``.

    Rest-area-weighted mean of the incident faces, projected with
    ``I - n n^T`` (``n`` the rest vertex normal, computed if not given).
    Unreferenced vertices get zero.

    ``rows (r,)``: return only these vertices' tensors ``(r, 3, 3)``; then
    ``triangles`` may be any subset of the faces, in ascending order, that
    contains all faces incident to ``rows`` (the sums run in the same order,
    so the result equals the rows of the full computation bit for bit), and
    ``normals`` are those of all ``n`` vertices.
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    n = len(p)
    if areas is None:
        areas = _mesh.triangle_areas(p, t)
    if normals is None:
        normals = _mesh.vertex_normals(p, t)
    idx = t.ravel()
    w = np.repeat(areas, 3)
    S = np.repeat(face_tensor.reshape(-1, 9) * areas[:, None], 3, axis=0)
    tot = _scatter_rows(idx, S, n)
    wsum = np.bincount(idx, weights=w, minlength=n)
    if rows is not None:
        tot, wsum, normals, n = tot[rows], wsum[rows], normals[rows], len(rows)
    tot /= np.where(wsum > 0, wsum, 1.0)[:, None]
    tot = tot.reshape(n, 3, 3)
    P = np.eye(3) - normals[:, :, None] * normals[:, None, :]
    return P @ tot @ P


def edge_sizes(points, edges, vertex_tensor):
    """Metric edge sizes ``(k,)``: ``sqrt(1/2 du^T (T_i + T_j) du)`` in rest space."""
    p = np.asarray(points, dtype=float)
    e = np.asarray(edges)
    du = p[e[:, 1]] - p[e[:, 0]]
    T = vertex_tensor[e[:, 0]] + vertex_tensor[e[:, 1]]
    q = np.sum((T @ du[:, :, None])[:, :, 0] * du, axis=1)
    return np.sqrt(np.maximum(0.5 * q, 0.0))


def face_tensors(fields: MeshFields, config: RemeshConfig, faces=None):
    """Clamped face sizing as 3D tangent tensors ``U M U^T``, ``(m, 3, 3)``; also ``(U, M)``.

    ``faces (r,)``: only these faces' rows (bit for bit those of the full computation).
    """
    t = np.asarray(fields.triangles)
    if faces is not None:
        t = t[faces]
    U, Dinv, _, _ = face_frames(fields.vertex["rest_front"], t)
    M = clamp_metric(face_metric(fields, config, U, Dinv, faces), config)
    return U @ M @ np.swapaxes(U, 1, 2), U, M


def analyse(fields: MeshFields, config: RemeshConfig) -> Sizing:
    """Mesh analysis of thesis 3.8.1 on the rest front surface.

    Returns a :class:`Sizing` with face sizing ``(m, 2, 2)`` in the face
    frames and vertex sizing ``(n, 2, 2)`` in the vertex frames (and their 3D
    tangent-tensor forms used for edge sizes).
    """
    fields.validate()
    t = np.asarray(fields.triangles)
    rest = fields.vertex["rest_front"]
    S, U, M = face_tensors(fields, config)
    vn = _mesh.vertex_normals(rest, t)
    T = vertex_tensors(rest, t, S, _mesh.triangle_areas(rest, t), vn)
    V = tangent_frames(vn)
    return Sizing(face=M, face_frames=U, face_tensor=S,
                  vertex=np.swapaxes(V, 1, 2) @ T @ V, vertex_frames=V, vertex_tensor=T)
