"""Input of surface meshes; output of simulation runs: frame series, checkpoints and summary files.

:func:`read_surface` reads a user's triangle mesh from a file (any format
meshio reads) into the ``(points, triangles)`` pair of :mod:`skfgrow.mesh`.
Three independent output concepts live here, all written atomically (temporary file
in the target directory, ``fsync``, ``os.replace``) so that a crash or a
killed job never leaves a half-written file behind:

- :class:`SeriesWriter`: one binary, zlib-compressed ``.vtu`` file per frame
  (triangle cells, written with meshio) plus a ``.pvd`` collection index with
  the time of every frame, readable by ParaView and ``pyvista.PVDReader``.
  A run restarted from a checkpoint continues an existing series with
  ``resume=True``.
- :func:`save_checkpoint` / :func:`load_checkpoint`: a single ``.npz`` archive
  holding (optionally nested) dicts of arrays bit-exactly, plus JSON metadata.
- :func:`write_summary` / :func:`read_summary`: JSON files with numpy
  scalars and arrays converted to plain Python values.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import numpy as np

__all__ = [
    "read_surface",
    "read_mesh",
    "SeriesWriter",
    "read_pvd",
    "save_checkpoint",
    "load_checkpoint",
    "write_summary",
    "read_summary",
]


# ---------------------------------------------------------------------------
# atomic writes
# ---------------------------------------------------------------------------


def _fsync_dir(directory: Path) -> None:
    # Makes the rename itself durable on POSIX; not possible on every OS.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def _atomic_target(path: Path, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` on success.

    The temporary file lives in the same directory so that ``os.replace`` is
    an atomic rename on the same file system.  On any error the temporary file
    is removed and ``path`` (old content, if any) is left untouched.
    """
    path = Path(path)
    directory = path.parent if str(path.parent) else Path(".")
    directory.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=directory, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    tmp = Path(tmp_name)
    # mkstemp makes the file owner-only (0600), and the rename would give the
    # output that mode: the mode an ordinary open() gives instead (0666 less the
    # umask), so that ParaView run by a colleague can read the frames
    umask = os.umask(0)
    os.umask(umask)
    with contextlib.suppress(OSError):
        os.chmod(tmp, 0o666 & ~umask)
    try:
        yield tmp
        # Writers that only take a file name (meshio) cannot fsync for us.
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_dir(directory)


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    with _atomic_target(path) as tmp:
        with open(tmp, "wb") as f:
            f.write(data)


# ---------------------------------------------------------------------------
# surface validation (shared with skfgrow.render)
# ---------------------------------------------------------------------------


def _check_surface(points, triangles) -> tuple[np.ndarray, np.ndarray]:
    """Validate a triangle surface; return ``(points (n, 3) float, triangles (m, 3) int)``."""
    points = np.asarray(points)
    triangles = np.asarray(triangles)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {points.shape}")
    if not np.issubdtype(points.dtype, np.number) or np.iscomplexobj(points):
        raise ValueError(f"points must be real numbers, got dtype {points.dtype}")
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        raise ValueError(f"points has non-finite coordinates at point {int(np.flatnonzero(bad)[0])}")
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        raise ValueError(f"triangles must have shape (m, 3), got {triangles.shape}")
    if triangles.size and not np.issubdtype(triangles.dtype, np.integer):
        raise ValueError(f"triangles must be integers, got dtype {triangles.dtype}")
    triangles = triangles.astype(np.int64, copy=False)
    out = (triangles < 0) | (triangles >= len(points))
    if out.any():
        k = int(np.flatnonzero(out.any(axis=1))[0])
        raise ValueError(
            f"triangles[{k}] = {triangles[k].tolist()} refers to a point outside 0..{len(points) - 1}"
        )
    return points.astype(np.float64, copy=False), triangles


def _check_field(name: str, kind: str, value, count: int) -> np.ndarray:
    """Validate one data array with ``count`` rows: shape (count,) or (count, 3)."""
    a = np.asarray(value)
    if a.dtype == np.bool_:
        # VTK XML has no boolean type; uint8 reads back as 0/1.
        a = a.astype(np.uint8)
    if not np.issubdtype(a.dtype, np.number) or np.iscomplexobj(a):
        raise ValueError(f"{kind}[{name!r}] must be real numbers, got dtype {a.dtype}")
    if a.shape not in ((count,), (count, 3)):
        raise ValueError(
            f"{kind}[{name!r}] must have shape ({count},) or ({count}, 3), got {a.shape}"
        )
    return a


# ---------------------------------------------------------------------------
# surface meshes from files
# ---------------------------------------------------------------------------

#: cell types a surface file may carry besides its triangles: gmsh writes its
#: geometry's points and curves as "vertex" and "line" cells next to the surface
IGNORED_CELLS = frozenset({"vertex", "line", "line3"})


#: extensions of VTK's PolyData files, which meshio does not read (its .vtk
#: reader takes unstructured grids only, and it has no .vtp reader) and
#: pyvista does: the usual format of a surface exported from ParaView or VTK
POLYDATA_SUFFIXES = (".vtk", ".vtp")


def _heard(read, path, printed_errors=False):
    """``read(path)`` with what it prints captured: ``(result, None)`` or, when it
    raises, exits or (with ``printed_errors``: VTK, which reports through
    pyvista's logging and returns what it read) prints an error, ``(None, reason)``."""
    import io as _io

    heard = _io.StringIO()
    try:
        with contextlib.redirect_stdout(heard), contextlib.redirect_stderr(heard):
            result = read(path)
    except (Exception, SystemExit) as exc:    # ReadError, KeyError, ValueError, ... or an exit
        said = " ".join(heard.getvalue().split())
        return None, said if isinstance(exc, SystemExit) else " ".join(filter(None, (said, f"{exc}")))
    said = " ".join(heard.getvalue().split())
    return (None, said) if printed_errors and "ERROR" in said.upper() else (result, None)


def _read_polydata(path):
    import pyvista

    with pyvista.vtk_verbosity("off"):
        data = pyvista.read(path)
    if data.n_points == 0:
        raise ValueError("it holds no points (a truncated file?)")
    if isinstance(data, pyvista.PolyData) and data.n_strips:
        # triangle strips (a VTK cell type meshio has no name for) as their
        # triangles: the same surface
        data = data.triangulate()
    return pyvista.to_meshio(data)


def _read_obj(path):
    """A Wavefront .obj as a :class:`meshio.Mesh`: its ``v`` lines and the vertex
    index of each corner of its ``f`` lines (``v``, ``v/vt``, ``v//vn``,
    ``v/vt/vn``; negative indices count back from the last vertex so far, as the
    format says); everything else (texture coordinates, normals, groups,
    materials, lines) is left out.  meshio's reader refuses a file with fewer
    normals than vertices (Blender writes one per distinct normal) and takes
    negative indices as absolute."""
    import meshio

    points, cells = [], {}
    with open(path, encoding="utf-8", errors="replace") as fh:
        for number, line in enumerate(fh, 1):
            words = line.split()
            if not words:
                continue
            if words[0] == "v":
                try:
                    points.append([float(words[1]), float(words[2]), float(words[3])])
                except (ValueError, IndexError):
                    raise ValueError(f"line {number}: a vertex needs three numbers: {line.strip()!r}") from None
            elif words[0] == "f":
                try:
                    corners = [int(w.split("/")[0]) for w in words[1:]]
                except ValueError:
                    raise ValueError(f"line {number}: a face's corners must be vertex numbers: "
                                     f"{line.strip()!r}") from None
                corners = [c - 1 if c > 0 else len(points) + c for c in corners]
                if len(corners) < 3 or min(corners) < 0 or max(corners) >= len(points):
                    raise ValueError(f"line {number}: a face must name 3 or more of the vertices "
                                     f"given before it: {line.strip()!r}")
                cells.setdefault(len(corners), []).append(corners)
    names = {3: "triangle", 4: "quad"}
    blocks = [(names.get(k, "polygon"), np.array(v, dtype=np.int64)) for k, v in cells.items() if v]
    return meshio.Mesh(np.array(points, dtype=float).reshape(-1, 3), blocks)


def read_mesh(path):
    """The :class:`meshio.Mesh` in a file, read by meshio or, for a VTK PolyData
    file (.vtk, .vtp), by pyvista, or for a Wavefront .obj by :func:`_read_obj`.

    Raises ValueError with the readers' reasons when neither reads it.  meshio
    reports some failures by printing and calling ``sys.exit`` (a file it
    cannot parse as its format, e.g. a truncated .vtu): that is caught here
    too, and what it printed goes into the message instead of onto the
    terminal, so a script or the command line gets an error, not an exit.
    """
    import meshio

    path = Path(path)
    if path.suffix.lower() == ".obj" and path.is_file():
        return _read_obj(path)
    data, reason = _heard(meshio.read, path)
    if data is not None:
        return data
    if path.suffix.lower() in POLYDATA_SUFFIXES:
        data, why = _heard(_read_polydata, path, printed_errors=True)
        if data is not None:
            return data
        reason += f"; pyvista cannot read it either: {why}"
    raise ValueError(f"meshio cannot read it: {reason}")


def read_surface(path, *, scale: float = 1.0, orient: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Triangle surface from a mesh file, ready for :meth:`skfgrow.Shell.from_surface`.

    Parameters
    ----------
    path : a file meshio reads, chosen by its extension (.ply, .stl, .off,
        .vtk, .vtu, .msh, ...), a VTK PolyData file (.vtk, .vtp; read by
        pyvista, triangle strips as triangles) or a Wavefront .obj (read by
        skfgrow; :func:`read_mesh`).
    scale : factor from the file's length unit to metres (e.g. 1e-3 for a
        mesh drawn in millimetres), > 0.
    orient : turn triangles round where they disagree with their neighbours
        (:func:`skfgrow.mesh.orient_consistently`; each connected piece keeps
        the orientation of its first triangle in the file, whose right-hand
        normal is then the front: reverse every triangle,
        ``triangles[:, ::-1]``, for the other side).  Default False: such a
        file is refused, the message naming two triangles that disagree.

    Returns
    -------
    points : (n, 3) float64 [m], only the vertices a triangle uses, in the
        file's order (2D files get z = 0); triangles : (m, 3) int64, the
        triangle cells of every block in the file's order and orientation
        (second-order "triangle6" cells give their corners).

    Raises
    ------
    ValueError (naming the file) when there is no triangle, when the file
    holds cells of another kind ("quad", "polygon", "tetra", ...: triangulate
    the surface first; "vertex" and "line" cells, which gmsh writes for the
    geometry, are ignored), when the surface fails
    :func:`skfgrow.mesh.validate_surface` (non-finite coordinates, degenerate
    or duplicate triangles, non-manifold edges, inconsistent orientation), or
    when it is pinched at a vertex (:func:`skfgrow.mesh.pinched_vertices`).  Vertices no
    triangle uses (a gmsh file's geometry points, an .obj's stray ones) are
    dropped: the shell would have no stiffness there.
    """
    from .checks import is_real
    from .mesh import orient_consistently, pinched_vertices, validate_surface

    path = Path(path)
    if not (is_real(scale) and np.isfinite(scale) and scale > 0):
        raise ValueError(f"read_surface({str(path)!r}): scale must be a finite number > 0, got {scale!r}")
    if not path.is_file():
        raise ValueError(f"read_surface: no file {str(path)!r}")
    try:
        data = read_mesh(path)
    except ValueError as exc:
        raise ValueError(f"read_surface({str(path)!r}): {exc}") from None
    blocks, other = [], {}
    for block in data.cells:
        if block.type == "triangle":
            blocks.append(np.asarray(block.data))
        elif block.type == "triangle6":
            blocks.append(np.asarray(block.data)[:, :3])
        elif block.type not in IGNORED_CELLS:
            other[block.type] = other.get(block.type, 0) + len(block.data)
    if other:
        found = ", ".join(f"{n} {kind}" for kind, n in other.items())
        raise ValueError(f"read_surface({str(path)!r}): the file holds {found} cells; skfgrow needs a "
                         f"surface of triangles only (triangulate it first)")
    if not blocks or sum(len(b) for b in blocks) == 0:
        raise ValueError(f"read_surface({str(path)!r}): the file holds no triangle cells")
    points = np.asarray(data.points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise ValueError(f"read_surface({str(path)!r}): points must be 2D or 3D, got shape {points.shape}")
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    triangles = np.concatenate(blocks).astype(np.int64)
    if triangles.min() < 0 or triangles.max() >= len(points):
        raise ValueError(f"read_surface({str(path)!r}): a triangle refers to a point outside "
                         f"0..{len(points) - 1}")
    used, triangles = np.unique(triangles, return_inverse=True)
    triangles = triangles.reshape(-1, 3)
    points = points[used] * float(scale)
    if orient:
        try:
            triangles = orient_consistently(triangles)[0]
        except ValueError as exc:
            raise ValueError(f"read_surface({str(path)!r}): {exc}") from None
    try:
        validate_surface(points, triangles, name=str(path))
    except ValueError as exc:
        if orient or "inconsistent orientation" not in str(exc):
            raise
        raise ValueError(f"{exc}; read_surface(..., orient=True) turns such triangles round") from None
    pinched = pinched_vertices(triangles)
    if pinched.size:
        v = int(pinched[0])
        more = f" (and {pinched.size - 1} more)" if pinched.size > 1 else ""
        raise ValueError(f"{path}: the surface is pinched at vertex {v}{more}: "
                         f"its triangles there form separate fans that share no edge, two sheets "
                         f"touching at a point; give each sheet its own copy of the vertex")
    return points, triangles


# ---------------------------------------------------------------------------
# frame series
# ---------------------------------------------------------------------------


def read_pvd(path) -> list[tuple[float, Path]]:
    """Read a ``.pvd`` collection index.

    Returns a list of ``(time, absolute path of the data file)`` in file
    order.  Raises ValueError if the file is missing or malformed.
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except FileNotFoundError as e:
        raise ValueError(f"pvd file {str(path)!r} does not exist") from e
    except (ET.ParseError, OSError) as e:
        raise ValueError(f"pvd file {str(path)!r} is not valid XML: {e}") from e
    collection = root.find("Collection")
    if root.tag != "VTKFile" or root.get("type") != "Collection" or collection is None:
        raise ValueError(f"{str(path)!r} is not a VTK Collection (.pvd) file")
    frames = []
    for k, ds in enumerate(collection.findall("DataSet")):
        try:
            t = float(ds.get("timestep"))
        except (TypeError, ValueError) as e:
            raise ValueError(f"{str(path)!r}: DataSet {k} has no valid timestep") from e
        file = ds.get("file")
        if not file:
            raise ValueError(f"{str(path)!r}: DataSet {k} has no file attribute")
        frames.append((t, (path.parent / file).resolve()))
    return frames


class SeriesWriter:
    """Write a time series of triangle surfaces as ``.vtu`` frames + ``.pvd`` index.

    Parameters
    ----------
    out_dir
        Directory of the series (created if needed).
    name
        Base name: frames are ``{name}_{index:05d}.vtu``, the index is
        ``{name}.pvd``.  Letters, digits, ``_``, ``-`` and ``.`` only.
    resume
        Continue an existing series: keep the frames of ``{name}.pvd`` with
        ``time <= after_time`` (all of them if ``after_time`` is None), delete
        the later frame files and continue the numbering.  Without an
        existing index this starts an empty series.  With ``resume=False`` the
        frames listed by an existing index are deleted and the series starts
        over.  Either way, frame files of this name that the index does not
        keep are deleted (left by a run whose index was lost).
    after_time
        Only with ``resume=True``: the time of the checkpoint the run restarts
        from (same units as the frame times).

    Frame times must be finite and strictly increasing.  The ``.pvd`` index is
    rewritten atomically after every frame, so it always lists complete
    frames only.
    """

    def __init__(self, out_dir, name: str = "frame", *, resume: bool = False, after_time=None):
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
            raise ValueError(f"name must be a non-empty file-name stem of [A-Za-z0-9_.-], got {name!r}")
        if after_time is not None and not resume:
            raise ValueError("after_time is only meaningful with resume=True")
        if after_time is not None and not math.isfinite(float(after_time)):
            raise ValueError(f"after_time must be finite, got {after_time!r}")
        self.out_dir = Path(out_dir)
        self.name = name
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._pattern = re.compile(rf"{re.escape(name)}_(\d{{5,}})\.vtu")
        self._frames: list[tuple[float, str]] = []  # (time, file name relative to out_dir)
        self._next_index = 0

        old = read_pvd(self.pvd_path) if self.pvd_path.exists() else []
        keep = []
        for t, file in old:
            ours = file.parent == self.out_dir.resolve() and self._pattern.fullmatch(file.name)
            if resume and (after_time is None or t <= float(after_time)):
                keep.append((t, file))
            elif ours:
                # Later frames of an interrupted run would otherwise be
                # silently overwritten one by one, or linger beside the index.
                with contextlib.suppress(FileNotFoundError):
                    file.unlink()
        for t, file in keep:
            m = self._pattern.fullmatch(file.name)
            if m:
                self._next_index = max(self._next_index, int(m.group(1)) + 1)
            self._frames.append((t, os.path.relpath(file, self.out_dir.resolve())))
        # frames of this series' name that no index lists (the index was deleted,
        # or a run was killed between a frame and its index): a ParaView glob of
        # the directory would show them with the new run's
        kept = {file.resolve() for _, file in keep}
        for file in self.out_dir.glob(f"{name}_*.vtu"):
            if self._pattern.fullmatch(file.name) and file.resolve() not in kept:
                with contextlib.suppress(FileNotFoundError):
                    file.unlink()
        if old or resume:
            self._write_pvd()

    @property
    def pvd_path(self) -> Path:
        """Path of the ``.pvd`` index."""
        return self.out_dir / f"{self.name}.pvd"

    @property
    def times(self) -> list[float]:
        """Times of the frames currently in the index."""
        return [t for t, _ in self._frames]

    @property
    def files(self) -> list[Path]:
        """Paths of the frame files currently in the index."""
        return [self.out_dir / f for _, f in self._frames]

    def __len__(self) -> int:
        return len(self._frames)

    def write(self, time, points, triangles, point_data=None, cell_data=None) -> Path:
        """Write one frame and update the index; return the ``.vtu`` path.

        Parameters
        ----------
        time
            Frame time, finite and larger than the previous frame's.
        points
            (n, 3) vertex coordinates.
        triangles
            (m, 3) vertex indices.
        point_data
            ``{name: (n,) or (n, 3) array}``; booleans are stored as uint8.
        cell_data
            ``{name: (m,) or (m, 3) array}``; booleans are stored as uint8.
        """
        import meshio  # heavy (pulls in rich); only needed when writing

        try:
            time = float(time)
        except (TypeError, ValueError) as e:
            raise ValueError(f"time must be a real number, got {time!r}") from e
        if not math.isfinite(time):
            raise ValueError(f"time must be finite, got {time!r}")
        if self._frames and time <= self._frames[-1][0]:
            raise ValueError(
                f"time {time!r} must be larger than the previous frame's time {self._frames[-1][0]!r}"
            )
        points, triangles = _check_surface(points, triangles)
        pdata = {k: _check_field(k, "point_data", v, len(points)) for k, v in (point_data or {}).items()}
        cdata = {k: [_check_field(k, "cell_data", v, len(triangles))] for k, v in (cell_data or {}).items()}

        mesh = meshio.Mesh(points, [("triangle", triangles)], point_data=pdata, cell_data=cdata)
        file = f"{self.name}_{self._next_index:05d}.vtu"
        target = self.out_dir / file
        with _atomic_target(target, suffix=".vtu") as tmp:
            meshio.write(tmp, mesh, file_format="vtu", binary=True, compression="zlib")
        self._frames.append((time, file))
        self._next_index += 1
        self._write_pvd()
        return target

    def _write_pvd(self) -> None:
        lines = [
            '<?xml version="1.0"?>',
            '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
            "  <Collection>",
        ]
        for t, file in self._frames:
            # repr() is the shortest string that parses back to the same float.
            lines.append(
                f'    <DataSet timestep="{t!r}" group="" part="0" file="{_xml_attr(file)}"/>'
            )
        lines += ["  </Collection>", "</VTKFile>", ""]
        _atomic_write_bytes(self.pvd_path, "\n".join(lines).encode("utf-8"))


def _xml_attr(s: str) -> str:
    return (
        s.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;").replace(">", "&gt;")
    )


# ---------------------------------------------------------------------------
# JSON conversion (summaries and checkpoint metadata)
# ---------------------------------------------------------------------------


def _to_json(value, where: str):
    """Convert numpy scalars/arrays, tuples and paths to plain JSON values."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            raise ValueError(f"{where}: arrays of dtype {value.dtype} are not JSON-serialisable")
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if isinstance(k, (np.integer, int)) and not isinstance(k, bool):
                k = str(int(k))
            elif not isinstance(k, str):
                raise ValueError(f"{where}: key {k!r} must be a string or an integer")
            out[k] = _to_json(v, f"{where}[{k!r}]")
        return out
    if isinstance(value, (list, tuple)):
        return [_to_json(v, f"{where}[{i}]") for i, v in enumerate(value)]
    raise ValueError(f"{where}: value of type {type(value).__name__} is not JSON-serialisable")


def _dumps(obj: Mapping, where: str) -> str:
    if not isinstance(obj, Mapping):
        raise ValueError(f"{where} must be a dict, got {type(obj).__name__}")
    # NaN/Infinity are kept (Python's json reads them back) because a failed
    # run's error measures are legitimately NaN.
    return json.dumps(_to_json(obj, where), sort_keys=True, indent=2, allow_nan=True)


# ---------------------------------------------------------------------------
# summaries
# ---------------------------------------------------------------------------


def write_summary(path, summary: Mapping[str, Any]) -> Path:
    """Write ``summary`` as JSON (sorted keys, indent 2) atomically; return the path.

    numpy scalars become Python numbers, arrays become (nested) lists, tuples
    become lists, paths become strings and integer keys become strings.
    NaN and infinities are written as ``NaN``/``Infinity`` (Python's json
    dialect).  Any other type raises ValueError naming its key.
    """
    path = Path(path)
    text = _dumps(summary, "summary")
    _atomic_write_bytes(path, (text + "\n").encode("utf-8"))
    return path


def read_summary(path) -> dict:
    """Read a summary written by :func:`write_summary`.

    Raises ValueError if the file is missing or not a JSON object.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as e:
        raise ValueError(f"summary file {str(path)!r} does not exist") from e
    try:
        obj = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"summary file {str(path)!r} is not valid JSON: {e}") from e
    if not isinstance(obj, dict):
        raise ValueError(f"summary file {str(path)!r} does not hold a JSON object")
    return obj


# ---------------------------------------------------------------------------
# checkpoints
# ---------------------------------------------------------------------------

_META_KEY = "__skfgrow_checkpoint__"
_FORMAT = 1


def _flatten(arrays: Mapping, prefix: str, out: dict) -> None:
    for k, v in arrays.items():
        if not isinstance(k, str) or not k:
            raise ValueError(f"checkpoint key {prefix}{k!r} must be a non-empty string")
        parts = k.split("/")
        if any(p == "" for p in parts):
            raise ValueError(f"checkpoint key {prefix + k!r} has an empty '/'-separated part")
        key = prefix + k
        if isinstance(v, Mapping):
            _flatten(v, key + "/", out)
            continue
        a = np.asarray(v)
        if a.dtype.kind not in "biufcSU" or a.dtype.hasobject:
            raise ValueError(
                f"checkpoint array {key!r} has dtype {a.dtype}; only numeric, bool and string arrays are stored"
            )
        if key in out:
            raise ValueError(f"checkpoint key {key!r} occurs twice (nested and '/'-joined)")
        out[key] = a


def _unflatten(flat: Mapping[str, np.ndarray]) -> dict:
    tree: dict = {}
    for key, a in flat.items():
        parts = key.split("/")
        node = tree
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = a
    return tree


def _check_prefix_free(keys: Iterable[str]) -> None:
    # "a" and "a/b" cannot both be leaves of one nested dict.
    keys = set(keys)
    for key in keys:
        parts = key.split("/")
        for i in range(1, len(parts)):
            prefix = "/".join(parts[:i])
            if prefix in keys:
                raise ValueError(f"checkpoint key {prefix!r} is both an array and a group (see {key!r})")


def save_checkpoint(path, arrays: Mapping[str, Any], meta: Mapping[str, Any] | None = None) -> Path:
    """Save arrays and metadata to one ``.npz`` file atomically; return the path.

    Parameters
    ----------
    path
        Target file (any name; no suffix is added).  Its directory is created
        if needed.  An existing file is replaced only once the new one is
        complete and flushed to disk.
    arrays
        ``{key: array}``; values may be nested dicts of arrays, stored under
        ``"/"``-joined keys (``{"node": {"rest_front": a}}`` is stored as
        ``"node/rest_front"``).  Keys already containing ``"/"`` are treated
        the same way.  Arrays are stored bit-exactly (dtype, shape, NaN
        payloads); object arrays are refused.
    meta
        JSON-serialisable dict (numpy scalars/arrays are converted as in
        :func:`write_summary`).
    """
    path = Path(path)
    if not isinstance(arrays, Mapping):
        raise ValueError(f"arrays must be a dict, got {type(arrays).__name__}")
    flat: dict[str, np.ndarray] = {}
    _flatten(arrays, "", flat)
    _check_prefix_free(flat)
    if _META_KEY in flat:
        raise ValueError(f"checkpoint key {_META_KEY!r} is reserved")
    header = json.loads(_dumps({"format": _FORMAT, "meta": dict(meta or {})}, "meta"))
    flat[_META_KEY] = np.array(json.dumps(header, sort_keys=True, allow_nan=True))
    with _atomic_target(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **flat)
    return path


def load_checkpoint(path, require: Iterable[str] = ()) -> tuple[dict, dict]:
    """Load a checkpoint written by :func:`save_checkpoint`.

    Parameters
    ----------
    path
        The ``.npz`` file.
    require
        ``"/"``-joined keys that must be present (e.g. ``"node/rest_front"``);
        a missing one raises ValueError naming it.

    Returns
    -------
    arrays
        Nested dict of arrays (``"/"``-joined keys unflattened).
    meta
        The metadata dict.

    Raises ValueError for a missing, truncated, corrupt or foreign file.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"checkpoint file {str(path)!r} does not exist")
    flat: dict[str, np.ndarray] = {}
    try:
        with np.load(path, allow_pickle=False) as z:
            for key in z.files:
                # Reading every member checks its CRC: corruption surfaces here.
                flat[key] = z[key]
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError) as e:
        raise ValueError(f"checkpoint file {str(path)!r} is corrupt or not an .npz archive: {e}") from e
    if _META_KEY not in flat:
        raise ValueError(f"{str(path)!r} is not a skfgrow checkpoint (no {_META_KEY!r} entry)")
    try:
        header = json.loads(str(flat.pop(_META_KEY)[()]))
        fmt, meta = header["format"], header["meta"]
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        raise ValueError(f"checkpoint file {str(path)!r} has corrupt metadata: {e}") from e
    if fmt != _FORMAT:
        raise ValueError(f"checkpoint file {str(path)!r} has format {fmt!r}, expected {_FORMAT}")
    for key in require:
        if key not in flat:
            raise ValueError(
                f"checkpoint file {str(path)!r} has no array {key!r}; it holds {sorted(flat)}"
            )
    return _unflatten(flat), meta
