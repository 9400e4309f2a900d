"""Strain-aware adaptive remeshing of solid-shell surfaces (thesis 3.8).

``remesh(fields, config) -> (new_fields, report)`` refines where the sizing
field (curvature, velocity gradient, plastic and optionally elastic strain)
asks for it, coarsens elsewhere with hysteresis, improves the triangulation
with anisotropic Delaunay flips, keeps boundaries, corners and flagged
vertices, and resamples per-integration-point fields.

Modules: :mod:`.config` (dataclasses), :mod:`.sizing` (mesh analysis),
:mod:`.topology` (adjacency, independent sets), :mod:`.operations`
(split/flip/collapse), :mod:`.transfer` (IDW and conservative remap),
:mod:`.remesher` (the driver).
"""

from .config import HOLD_FLAG, MeshFields, RemeshConfig, RemeshReport
from .remesher import remesh
from .sizing import Sizing, analyse

__all__ = ["HOLD_FLAG", "MeshFields", "RemeshConfig", "RemeshReport", "Sizing", "analyse", "remesh"]
