"""Off-screen pictures of shell surfaces: single PNGs, frame series + GIF, panels.

pyvista (VTK) is imported lazily inside the functions so that ``import
skfgrow`` stays fast; before the import the EGL render window is selected and
off-screen rendering is switched on, which renders on Mesa without an X
server.

Cameras are placed from a bounding box rather than by VTK's per-render
``reset_camera``, so that every frame of a series (and every panel of a
figure, with ``common_scale=True``) is seen from the same place at the same
distance.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from .io import _check_surface, read_pvd

__all__ = ["render_surface", "render_series", "render_panels", "render_world_rest_panels",
           "render_frame_panels", "RenderedSeries"]

_CAMERAS = ("iso", "top", "side")
_SURFACE_COLOR = "lightsteelblue"
_BACKGROUND = "white"
_TEXT_COLOR = "black"


def _pyvista():
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    import pyvista

    return pyvista


def _check_window_size(window_size) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in window_size)
    except (TypeError, ValueError) as e:
        raise ValueError(f"window_size must be (width, height) in pixels, got {window_size!r}") from e
    if w < 16 or h < 16:
        raise ValueError(f"window_size must be at least (16, 16) pixels, got {window_size!r}")
    return w, h


def _check_camera(camera: str) -> str:
    if camera not in _CAMERAS:
        raise ValueError(f"camera must be one of {_CAMERAS}, got {camera!r}")
    return camera


def _scalar_values(scalars, n_points: int, n_cells: int, where: str):
    """Return ``(values, preference)`` with values (k,) and preference 'point'/'cell'.

    (k, 3) vectors are reduced to their Euclidean norm.  An array whose
    length matches both counts is taken as point data, unless it comes as
    ``("cell", values)`` (or ``("point", values)``), which says where it lives.
    """
    where_given = None
    if isinstance(scalars, tuple) and len(scalars) == 2 and scalars[0] in ("point", "cell"):
        where_given, scalars = scalars
    s = np.asarray(scalars, dtype=np.float64)
    if s.ndim == 2 and s.shape[1] == 3:
        s = np.linalg.norm(s, axis=1)
    if s.ndim != 1 or len(s) not in (n_points, n_cells):
        raise ValueError(
            f"{where} must have shape (n,), (n, 3), (m,) or (m, 3) with n = {n_points} points "
            f"and m = {n_cells} triangles, got {np.shape(scalars)}"
        )
    if where_given is not None and len(s) != (n_points if where_given == "point" else n_cells):
        raise ValueError(f"{where} are {where_given} data but have {len(s)} values for "
                         f"{n_points} points and {n_cells} triangles")
    return s, where_given or ("point" if len(s) == n_points else "cell")


def _finite_range(values: Sequence[np.ndarray]) -> tuple[float, float] | None:
    vals = [v[np.isfinite(v)] for v in values if v is not None]
    vals = [v for v in vals if v.size]
    if not vals:
        return None
    lo = min(float(v.min()) for v in vals)
    hi = max(float(v.max()) for v in vals)
    if hi <= lo:
        # A constant field still needs a non-empty colour range.
        pad = abs(lo) * 1e-6 or 1e-12
        lo, hi = lo - pad, hi + pad
    return lo, hi


def _union_bounds(point_sets: Sequence[np.ndarray]) -> np.ndarray:
    """(2, 3) array: min and max corner of all points."""
    lo = np.min([p.min(axis=0) for p in point_sets if len(p)], axis=0)
    hi = np.max([p.max(axis=0) for p in point_sets if len(p)], axis=0)
    return np.stack([lo, hi])


def _place_camera(renderer, bounds: np.ndarray, camera: str) -> None:
    """Aim the camera of ``renderer`` at the bounding box ``bounds`` (2, 3).

    The distance makes the box's circumscribed sphere fit the vertical view
    angle, so the picture depends only on the box, never on the mesh drawn.
    """
    centre = bounds.mean(axis=0)
    radius = 0.5 * float(np.linalg.norm(bounds[1] - bounds[0]))
    if radius == 0.0:
        radius = max(1.0, float(np.abs(centre).max()))
    if camera == "iso":
        direction, up = np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0), (0.0, 0.0, 1.0)
    elif camera == "top":
        direction, up = np.array([0.0, 0.0, 1.0]), (0.0, 1.0, 0.0)
    else:  # side: looking along +y
        direction, up = np.array([0.0, -1.0, 0.0]), (0.0, 0.0, 1.0)
    cam = renderer.camera
    angle = math.radians(cam.view_angle)
    distance = 1.05 * radius / math.sin(0.5 * angle)
    cam.focal_point = tuple(centre)
    cam.position = tuple(centre + distance * direction)
    cam.up = up
    renderer.reset_camera_clipping_range()


def _add_surface(plotter, pv, points, triangles, scalars, *, cmap, clim, show_edges, label,
                 bar="right", bar_key=""):
    """Add one surface; ``bar`` is "right", "bottom" or None (no colour bar).

    pyvista keys colour bars by their title, so panels that need a bar each
    pass a distinct invisible ``bar_key`` (trailing spaces).
    """
    mesh = pv.PolyData.from_regular_faces(points, triangles)
    kwargs = dict(show_edges=show_edges, smooth_shading=False, lighting=True)
    if scalars is None:
        plotter.add_mesh(mesh, color=_SURFACE_COLOR, **kwargs)
        return
    values, pref = scalars
    name = label or "value"
    if pref == "point":
        mesh.point_data[name] = values
    else:
        mesh.cell_data[name] = values
    if bar == "bottom":
        geometry = dict(vertical=False, position_x=0.15, position_y=0.02, width=0.7, height=0.1,
                        n_labels=3, label_font_size=12, title_font_size=12)
    else:
        geometry = dict(vertical=True, position_x=0.8, position_y=0.1, width=0.06, height=0.8,
                        n_labels=5)
    plotter.add_mesh(
        mesh,
        scalars=name,
        preference=pref,
        cmap=cmap,
        clim=clim,
        nan_color="magenta",
        show_scalar_bar=bar is not None,
        scalar_bar_args=dict(title=name + bar_key, color=_TEXT_COLOR, fmt="%.3g",
                             **geometry),
        **kwargs,
    )


def render_surface(
    points,
    triangles,
    scalars=None,
    *,
    path,
    title: str | None = None,
    window_size=(800, 600),
    camera: str = "iso",
    cmap: str = "viridis",
    show_edges: bool = False,
    clim=None,
    scalar_name: str | None = None,
) -> Path:
    """Render a shaded triangle surface to a PNG; return the path.

    Parameters
    ----------
    points, triangles
        (n, 3) coordinates and (m, 3) vertex indices.
    scalars
        Optional colour field: (n,) per point or (m,) per triangle; (n, 3)
        or (m, 3) vectors are shown by their norm; ``("point", values)`` or
        ``("cell", values)`` says which where n = m.  Without it the surface
        has one uniform colour.
    path
        PNG file to write (directory created if needed).
    title
        Text drawn in the upper-left corner.
    window_size
        (width, height) of the image in pixels.
    camera
        "iso" (from +x+y+z, z up), "top" (from +z, y up) or "side"
        (from -y, z up); the camera frames the mesh's bounding box.
    cmap, clim
        Colour map name and (min, max) colour range (default: data range).
    show_edges
        Draw triangle edges.
    scalar_name
        Title of the colour bar.
    """
    points, triangles = _check_surface(points, triangles)
    w, h = _check_window_size(window_size)
    camera = _check_camera(camera)
    s = None if scalars is None else _scalar_values(scalars, len(points), len(triangles), "scalars")
    if s is not None and clim is None:
        clim = _finite_range([s[0]])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    pv = _pyvista()
    plotter = pv.Plotter(off_screen=True, window_size=(w, h))
    try:
        plotter.set_background(_BACKGROUND)
        _add_surface(plotter, pv, points, triangles, s, cmap=cmap, clim=clim, show_edges=show_edges,
                     label=scalar_name)
        if title:
            plotter.add_text(title, position="upper_left", font_size=10, color=_TEXT_COLOR)
        _place_camera(plotter.renderer, _union_bounds([points]), camera)
        plotter.screenshot(str(path))
    finally:
        plotter.close()
    return path


@dataclasses.dataclass(frozen=True)
class RenderedSeries:
    """Files written by :func:`render_series`.

    Attributes
    ----------
    frames
        PNG paths in time order.
    times
        The frame times (units of the series).
    gif
        Path of the animated GIF, or None if not requested.
    """

    frames: list[Path]
    times: list[float]
    gif: Path | None


def _find_pvd(run_dir: Path, pvd) -> Path:
    if pvd is not None:
        return run_dir / pvd  # an absolute pvd replaces run_dir
    found = sorted(run_dir.glob("*.pvd"))
    if not found:
        raise ValueError(f"run_dir {str(run_dir)!r} holds no .pvd file")
    if len(found) > 1:
        raise ValueError(
            f"run_dir {str(run_dir)!r} holds several .pvd files {[f.name for f in found]}; pass pvd="
        )
    return found[0]


def _read_frame(file: Path, scalars: str | None, k: int):
    """Return ``(points, triangles, (values, 'point'|'cell') or None)`` of frame ``k``."""
    from .io import read_mesh

    try:
        mesh = read_mesh(file)
    except ValueError as e:
        raise ValueError(f"frame {k} ({str(file)!r}) cannot be read: {e}") from None
    is_tri = [c.type == "triangle" for c in mesh.cells]
    if not any(is_tri):
        raise ValueError(f"frame {k} ({str(file)!r}) has no triangle cells")
    points, triangles = _check_surface(
        mesh.points, np.concatenate([c.data for c, t in zip(mesh.cells, is_tri) if t])
    )
    if scalars is None:
        return points, triangles, None
    if scalars in mesh.point_data:
        values, where = mesh.point_data[scalars], "point"
    elif scalars in mesh.cell_data:
        values = np.concatenate([d for d, t in zip(mesh.cell_data[scalars], is_tri) if t])
        where = "cell"
    else:
        raise ValueError(
            f"frame {k} ({str(file)!r}) has no point or cell data {scalars!r}; it has "
            f"{sorted(mesh.point_data) + sorted(mesh.cell_data)}"
        )
    v = np.asarray(values, dtype=np.float64)
    if v.ndim == 2 and v.shape[1] == 3:
        v = np.linalg.norm(v, axis=1)
    expected = len(points) if where == "point" else len(triangles)
    if v.shape != (expected,):
        raise ValueError(f"frame {k}: {where} data {scalars!r} has shape {np.shape(values)}")
    # the location is known here, so it is kept even when n == m
    return points, triangles, (v, where)


def render_series(
    run_dir,
    out_dir=None,
    scalars: str | None = None,
    gif: bool = True,
    every: int = 1,
    *,
    pvd=None,
    window_size=(800, 600),
    camera: str = "iso",
    cmap: str = "viridis",
    clim=None,
    show_edges: bool = False,
    fps: float = 10.0,
) -> RenderedSeries:
    """Render every ``every``-th frame of a ``.pvd`` series to PNGs and a GIF.

    Parameters
    ----------
    run_dir
        Directory holding exactly one ``.pvd`` index (or pass ``pvd``).
    out_dir
        Where ``frame_00000.png``, ... and ``series.gif`` go; default
        ``run_dir / "render"``.
    scalars
        Name of a point- or cell-data array to colour by (vectors by their
        norm); None for a uniform colour.
    gif
        Also write the animated ``series.gif`` (looping, ``fps`` frames/s).
    every
        Render frames 0, every, 2*every, ... of the index.
    pvd
        The index file, when ``run_dir`` holds several.
    window_size, camera, cmap, show_edges
        As in :func:`render_surface`.
    clim
        Colour range; default: the range over all rendered frames, so that
        colours mean the same in every frame.

    The camera frames the union of the bounding boxes of the rendered
    frames, so the animation does not jump.  PNG numbering counts rendered
    frames, not index entries.
    """
    run_dir = Path(run_dir)
    if not isinstance(every, (int, np.integer)) or every < 1:
        raise ValueError(f"every must be a positive integer, got {every!r}")
    if not fps > 0:
        raise ValueError(f"fps must be positive, got {fps!r}")
    w, h = _check_window_size(window_size)
    camera = _check_camera(camera)
    entries = read_pvd(_find_pvd(run_dir, pvd))[::every]
    if not entries:
        raise ValueError(f"the .pvd index in {str(run_dir)!r} lists no frames")
    out_dir = Path(out_dir) if out_dir is not None else run_dir / "render"
    out_dir.mkdir(parents=True, exist_ok=True)

    # First pass: the fixed camera and colour range need all frames.  Frames
    # are read again when rendered so memory stays at one frame.
    boxes, ranges = [], []
    for k, (_, f) in enumerate(entries):
        points, _, s = _read_frame(f, scalars, k)
        boxes.append(_union_bounds([points]))
        if s is not None:
            ranges.append(_finite_range([s[0]]))
    bounds = _union_bounds(boxes)
    if scalars is not None and clim is None:
        clim = _finite_range([np.array(r) for r in ranges if r is not None])

    pv = _pyvista()
    plotter = pv.Plotter(off_screen=True, window_size=(w, h))
    pngs: list[Path] = []
    try:
        plotter.set_background(_BACKGROUND)
        for k, (t, f) in enumerate(entries):
            points, triangles, s = _read_frame(f, scalars, k)
            # clear() also forgets the colour bar, which clear_actors() would
            # leave registered (and then never redrawn).
            plotter.clear()
            _add_surface(plotter, pv, points, triangles, s, cmap=cmap, clim=clim,
                         show_edges=show_edges, label=scalars)
            plotter.add_text(f"t = {t:.6g}", position="upper_left", font_size=10, color=_TEXT_COLOR)
            _place_camera(plotter.renderer, bounds, camera)
            png = out_dir / f"frame_{k:05d}.png"
            plotter.screenshot(str(png))
            pngs.append(png)
    finally:
        plotter.close()

    gif_path = None
    if gif:
        gif_path = out_dir / "series.gif"
        _write_gif(pngs, gif_path, fps)
    return RenderedSeries(frames=pngs, times=[t for t, _ in entries], gif=gif_path)


def _write_gif(pngs: Sequence[Path], path: Path, fps: float) -> None:
    # Pillow (a pyvista dependency) instead of imageio, which is not installed.
    from PIL import Image

    images = []
    for p in pngs:
        with Image.open(p) as im:
            images.append(im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT))
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=max(20, int(round(1000.0 / fps))),
        loop=0,
        optimize=False,
        disposal=1,
    )


def render_panels(
    meshes: Sequence[tuple],
    path,
    shape=(1, 4),
    *,
    panel_size=(400, 400),
    camera: str = "iso",
    cmap: str = "viridis",
    clim=None,
    common_scale: bool = True,
    show_edges: bool = False,
    scalar_name: str | None = None,
) -> Path:
    """Render several surfaces side by side into one PNG; return the path.

    Parameters
    ----------
    meshes
        Sequence of ``(points (n, 3), triangles (m, 3), scalars or None,
        title)``; scalars as in :func:`render_surface`.  Filled row by row.
    path
        PNG file to write.
    shape
        (rows, columns) of the panel grid; must hold all meshes.
    panel_size
        (width, height) of one panel in pixels; the image is
        ``(columns * width, rows * height)``.
    common_scale
        Frame every panel with the union bounding box of all meshes and use
        one colour range for all of them, so panels compare at a glance.
        Otherwise each panel is framed and coloured on its own.
    camera, cmap, clim, show_edges, scalar_name
        As in :func:`render_surface`.
    """
    try:
        rows, cols = (int(v) for v in shape)
    except (TypeError, ValueError) as e:
        raise ValueError(f"shape must be (rows, columns), got {shape!r}") from e
    if rows < 1 or cols < 1:
        raise ValueError(f"shape must be positive, got {shape!r}")
    if not meshes:
        raise ValueError("meshes is empty")
    if len(meshes) > rows * cols:
        raise ValueError(f"{len(meshes)} meshes do not fit a {rows} x {cols} panel grid")
    pw, ph = _check_window_size(panel_size)
    camera = _check_camera(camera)

    panels = []
    for k, item in enumerate(meshes):
        if len(item) != 4:
            raise ValueError(f"meshes[{k}] must be (points, triangles, scalars or None, title)")
        pts, tri, sc, title = item
        try:
            pts, tri = _check_surface(pts, tri)
            s = None if sc is None else _scalar_values(sc, len(pts), len(tri), "scalars")
        except ValueError as e:
            raise ValueError(f"meshes[{k}]: {e}") from e
        panels.append((pts, tri, s, title))

    shared_bounds = _union_bounds([p for p, _, _, _ in panels])
    shared_clim = clim
    if clim is None and common_scale:
        shared_clim = _finite_range([s[0] for _, _, s, _ in panels if s is not None])
    coloured = [k for k, (_, _, s, _) in enumerate(panels) if s is not None]
    last_coloured = coloured[-1] if coloured else -1
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    pv = _pyvista()
    plotter = pv.Plotter(off_screen=True, shape=(rows, cols), window_size=(cols * pw, rows * ph),
                         border=False)
    try:
        plotter.set_background(_BACKGROUND)
        for k, (pts, tri, s, title) in enumerate(panels):
            plotter.subplot(k // cols, k % cols)
            c = shared_clim if (common_scale or clim is not None) else (
                None if s is None else _finite_range([s[0]]))
            # One shared colour range needs one bar (on the last coloured panel).
            own_bar = s is not None and (not common_scale or k == last_coloured)
            _add_surface(plotter, pv, pts, tri, s, cmap=cmap, clim=c, show_edges=show_edges,
                         label=scalar_name, bar="bottom" if own_bar else None, bar_key=" " * k)
            if title:
                plotter.add_text(str(title), position="upper_left", font_size=10, color=_TEXT_COLOR)
            _place_camera(plotter.renderer, shared_bounds if common_scale else _union_bounds([pts]),
                          camera)
        plotter.screenshot(str(path))
    finally:
        plotter.close()
    return path


def render_world_rest_panels(runs: Sequence[tuple], path, *, panel_size=(500, 600)) -> Path:
    """The thesis's ablation figure (4.6): world shape, rest shape and rest topology per run.

    Parameters
    ----------
    runs
        Sequence of ``(world (n, 3), rest (n, 3), triangles (m, 3), title)``:
        the world and rest front surfaces of one run's final state.  Each
        becomes one panel, left to right: the world shape (red) on top, the
        rest shape (cyan) below it and the rest topology (grey wire frame,
        flattened onto the rest sheet's plane) at the bottom, stacked along
        -y with a gap of 30 % of the sheet's width, seen from above and
        in front.  All panels share one camera so their scales compare.
    path
        PNG file to write.
    """
    if not runs:
        raise ValueError("runs is empty")
    checked = []
    for k, item in enumerate(runs):
        if len(item) != 4:
            raise ValueError(f"runs[{k}] must be (world points, rest points, triangles, title)")
        world, rest, tri, title = item
        try:
            world, tri = _check_surface(world, tri)
            rest, _ = _check_surface(rest, tri)
        except ValueError as e:
            raise ValueError(f"runs[{k}]: {e}") from e
        checked.append((world, rest, tri, title))
    pw, ph = _check_window_size(panel_size)
    width = max(float(np.ptp(np.concatenate([w[:, 1], r[:, 1]]))) for w, r, _, _ in checked) or 1.0
    gap = 1.3 * width

    def stacked(points, level):
        p = points - points.mean(axis=0)
        p[:, 1] -= level * gap
        return p

    pv = _pyvista()
    layers = []
    for world, rest, tri, title in checked:
        flat = rest.copy()
        flat[:, 2] = rest[:, 2].mean()
        layers.append((stacked(world, 0), stacked(rest, 1), stacked(flat, 2), tri, title))
    bounds = _union_bounds([p for layer in layers for p in layer[:3]])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    plotter = pv.Plotter(off_screen=True, shape=(1, len(layers)),
                         window_size=(len(layers) * pw, ph), border=False)
    try:
        plotter.set_background(_BACKGROUND)
        for k, (world, rest, flat, tri, title) in enumerate(layers):
            plotter.subplot(0, k)
            plotter.add_mesh(pv.PolyData.from_regular_faces(world, tri), color="#d1495b",
                             smooth_shading=False, lighting=True)
            plotter.add_mesh(pv.PolyData.from_regular_faces(rest, tri), color="#66c7d9",
                             smooth_shading=False, lighting=True)
            plotter.add_mesh(pv.PolyData.from_regular_faces(flat, tri), style="wireframe",
                             color="#808080", line_width=1)
            if title:
                plotter.add_text(str(title), position="upper_left", font_size=10, color=_TEXT_COLOR)
            _place_camera(plotter.renderer, bounds, "top")
            # tilt the top view towards -y, so the stack reads top to bottom and
            # the out-of-plane shape shows
            cam = plotter.renderer.camera
            centre = np.asarray(cam.focal_point)
            distance = float(np.linalg.norm(np.asarray(cam.position) - centre))
            direction = np.array([0.2, -0.55, 1.0]) / np.linalg.norm([0.2, -0.55, 1.0])
            cam.position = tuple(centre + distance * direction)
            cam.up = (0.0, 1.0, 0.0)
            plotter.renderer.reset_camera_clipping_range()
        plotter.screenshot(str(path))
    finally:
        plotter.close()
    return path


def render_frame_panels(run_dir, path, titles, *, times=None, scalars=None, keep=None,
                        shape=None, panel_size=(420, 420), camera="iso", scalar_name=None) -> Path:
    """A row of panels, one per chosen frame of a run's ``frame.pvd`` (a case's figure).

    titles : one label per panel ("A", "B", ... or longer), shown with the frame time.
    times : wanted times [s] (the nearest frame is shown); default evenly from
        0 to the last frame.
    scalars : point or cell data name to colour by (``"height"``: the z coordinate).
    keep : optional ``keep(k, template (n, 3), triangles (m, 3)) -> (m,) bool``:
        the faces panel ``k`` shows (template = the frame's points minus its
        ``displacement``), e.g. a half of the sheet.
    Other arguments as in :func:`render_panels` (one colour range for all panels).
    """
    from .io import read_mesh

    run_dir = Path(run_dir)
    frames = _read_pvd_frames(run_dir)
    last = frames[-1][0]
    if times is None:
        times = [last * k / max(len(titles) - 1, 1) for k in range(len(titles))]
    panels = []
    for k, (title, want) in enumerate(zip(titles, times)):
        t, f = min(frames, key=lambda tf: abs(tf[0] - want))
        try:
            m = read_mesh(f)
        except ValueError as e:
            raise ValueError(f"frame {str(f)!r} cannot be read: {e}") from None
        p, tri = m.points, m.cells_dict["triangle"]
        values, where = None, "point"
        if scalars == "height":
            values = p[:, 2]
        elif scalars is not None:
            if scalars in m.point_data:
                values = m.point_data[scalars]
            else:
                values, where = np.asarray(m.cell_data_dict[scalars]["triangle"]), "cell"
        if keep is not None:
            template = p - m.point_data["displacement"]
            mask = np.asarray(keep(k, template, tri), bool)
            if values is not None and where == "cell":
                values = values[mask]
            tri = tri[mask]
        # where the field lives, said: a mesh may have as many points as triangles
        panels.append((p, tri, None if values is None else (where, values), f"{title} (t = {t:g} s)"))
    return render_panels(panels, path, shape=shape or (1, len(panels)), panel_size=panel_size,
                         camera=camera, scalar_name=scalar_name or scalars)


def _read_pvd_frames(run_dir: Path):
    from .io import read_pvd
    frames = read_pvd(_find_pvd(run_dir, None))
    if not frames:
        raise ValueError(f"{str(run_dir)!r}: the frame series is empty")
    return frames
