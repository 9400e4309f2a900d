"""Inverted wedges: the error that names them and a reading of why they inverted.

A linear wedge is inverted where the Jacobian of its map from natural
coordinates changes sign.  For a growth run the element numbers alone say
little; :func:`describe_wedges` measures the few things that make a
solid-shell wedge invert and says which one it is, so that the user can tell
a crease sharper than the mesh (refine, or accept the limit of the model)
from a step too large for the growth (smaller ``dt`` or gain).
"""
from __future__ import annotations

import numpy as np

__all__ = ["InvertedWedgeError", "describe_wedges", "director_tilt", "TILT_LIMIT_DEG"]

#: A director leaning further than this from its element's normal [degrees] is
#: named as the cause: at 60 deg the transverse shear strain is tan(60) = 1.7.
TILT_LIMIT_DEG = 60.0


class InvertedWedgeError(ValueError):
    """Raised for wedges with a non-positive Jacobian; ``elements`` (k,) are their numbers."""

    def __init__(self, message: str, elements):
        super().__init__(message)
        self.elements = np.asarray(elements, dtype=np.int64)


def _signed_area(X, n):
    """(k,) area of triangles X (k, 3, 3) along the unit normals n (k, 3) [m^2]."""
    return 0.5 * np.einsum("ki,ki->k", np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]), n)


def director_tilt(M, D) -> np.ndarray:
    """Angle between each vertex director and its element's normal, ``(k, 3)`` [degrees].

    ``M, D`` (k, 3, 3): mid-surface positions and directors (front - back) of
    the wedges' vertices.  0 for a director along the right-hand normal of
    ``(M0, M1, M2)``; past 90 it points through the mid-surface.  A degenerate
    triangle or a zero director gives 90 (no direction to compare).
    """
    M = np.asarray(M, dtype=float)
    D = np.asarray(D, dtype=float)
    cross = np.cross(M[:, 1] - M[:, 0], M[:, 2] - M[:, 0])
    twice_area = np.linalg.norm(cross, axis=1)
    n = cross / np.where(twice_area > 0, twice_area, 1.0)[:, None]
    thickness = np.linalg.norm(D, axis=2)
    along = np.einsum("kvi,ki->kv", D, n)
    return np.degrees(np.arccos(np.clip(along / np.where(thickness > 0, thickness, 1.0), -1, 1)))


def describe_wedges(M, D, vertices=None, elements=None, limit: int = 3) -> str:
    """One sentence per wedge (at most ``limit``) on why it is inverted or degenerate.

    Parameters
    ----------
    M, D : (k, 3, 3) mid-surface positions and directors (front - back) of the
        wedges' three vertices [m].
    vertices : (k, 3) int, optional, global vertex numbers (named in the text).
    elements : (k,) int, optional, element numbers (named in the text).

    The causes, tested in this order: the mid-surface triangle is degenerate
    (area below 1e-12 of its longest edge squared); a director leans more
    than :data:`TILT_LIMIT_DEG` from the element's normal, past 90 deg
    pointing through the mid-surface (a kink in the mid-surface sharper
    than the mesh resolves -- the vertex directors follow the neighbours --
    or an extreme transverse shear); the front or the back face is turned
    over (signed area <= 0 along the mid-surface normal: bending to a radius
    below half the thickness, or a face squeezed past zero in the plane).
    Each sentence also gives the thickness range
    and the ratio of the largest thickness to the shortest edge: a wedge much
    taller than wide inverts at a small tilt.
    """
    M = np.asarray(M, dtype=float)
    D = np.asarray(D, dtype=float)
    k = M.shape[0]
    vertices = np.arange(3)[None].repeat(k, 0) if vertices is None else np.asarray(vertices)
    elements = np.arange(k) if elements is None else np.asarray(elements)
    cross = np.cross(M[:, 1] - M[:, 0], M[:, 2] - M[:, 0])
    twice_area = np.linalg.norm(cross, axis=1)
    edges = np.linalg.norm(M[:, [1, 2, 0]] - M, axis=2)               # (k, 3)
    n = cross / np.where(twice_area > 0, twice_area, 1.0)[:, None]
    thickness = np.linalg.norm(D, axis=2)                             # (k, 3)
    tilt = director_tilt(M, D)
    front, back = _signed_area(M + 0.5 * D, n), _signed_area(M - 0.5 * D, n)
    out = []
    for j in range(min(k, limit)):
        e = int(elements[j])
        aspect = thickness[j].max() / max(edges[j].min(), 1e-300)
        facts = (f"thickness {thickness[j].min():.3g} to {thickness[j].max():.3g} m, "
                 f"thickness / shortest edge {aspect:.3g}")
        if 0.5 * twice_area[j] <= 1e-12 * edges[j].max() ** 2:
            why = f"its mid-surface triangle is degenerate (area {0.5 * twice_area[j]:.3g} m^2)"
        elif tilt[j].max() > TILT_LIMIT_DEG:
            v = int(np.argmax(tilt[j]))
            beyond = (" (past 90 deg: it points through the mid-surface)" if tilt[j, v] > 90 else "")
            why = (f"its director at vertex {int(vertices[j, v])} leans {tilt[j, v]:.0f} deg from the "
                   f"element's normal{beyond}: a kink sharper than the mesh resolves, an extreme "
                   f"transverse shear, or a step too large for the growth")
        elif min(front[j], back[j]) <= 0:
            face, a = ("front", front[j]) if front[j] <= back[j] else ("back", back[j])
            why = (f"its {face} face is turned over (area {a:.3g} m^2 against {0.5 * twice_area[j]:.3g} "
                   f"m^2 of the mid-surface): bent to a radius below half the thickness, or that "
                   f"face squeezed past zero")
        else:
            why = (f"its Jacobian changes sign inside (largest director lean {tilt[j].max():.0f} deg, "
                   f"face areas front {front[j]:.3g} / back {back[j]:.3g} m^2)")
        out.append(f"element {e}: {why}; {facts}")
    if k > limit:
        out.append(f"and {k - limit} more")
    return "; ".join(out)
