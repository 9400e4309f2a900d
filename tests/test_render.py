"""Tests of skfgrow.render (off-screen pyvista on Mesa EGL), kept few and small.

Oracle for the camera placement: for a flat square seen from the top, the
camera of skfgrow.render sits at distance d = 1.05 r / sin(a/2) from the
centre of the bounding box (r = half its diagonal, a = 30 deg vertical view
angle), so the square of side L covers a fraction
    L / (2 d tan(a/2)) = sqrt(2) cos(15 deg) / 2.1 = 0.6505
of the image height (pinhole camera geometry).
"""

import math

import numpy as np
import pytest

pytest.importorskip("pyvista")
from PIL import Image  # noqa: E402  (pillow comes with pyvista)

from skfgrow.io import SeriesWriter  # noqa: E402
from skfgrow.render import render_panels, render_series, render_surface  # noqa: E402

SQUARE_FRACTION = math.sqrt(2.0) * math.cos(math.radians(15.0)) / 2.1


def _square(n=6, side=1.0):
    """Flat n x n grid on [0, side]^2 at z = 0, 2 (n-1)^2 triangles."""
    x, y = np.meshgrid(np.linspace(0.0, side, n), np.linspace(0.0, side, n))
    points = np.c_[x.ravel(), y.ravel(), np.zeros(n * n)]
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1))
    a = (j * n + i).ravel()
    triangles = np.r_[np.c_[a, a + 1, a + n + 1], np.c_[a, a + n + 1, a + n]]
    return points, triangles


def _dome(n=8):
    points, triangles = _square(n)
    points[:, 2] = 0.4 * np.sin(np.pi * points[:, 0]) * np.sin(np.pi * points[:, 1])
    return points, triangles


def _rgb(path):
    with Image.open(path) as im:
        return im.size, np.asarray(im.convert("RGB"), dtype=np.float64)


def _surface_mask(img):
    # the uncoloured surface is light steel blue: blue clearly above red
    # (white background and black text have equal channels)
    return img[..., 2] - img[..., 0] > 15


def _bbox(mask):
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    return rows[0], rows[-1], cols[0], cols[-1]


def test_render_surface_size_content_and_camera(tmp_path):
    points, triangles = _square()
    size, plain = _rgb(render_surface(points, triangles, path=tmp_path / "plain.png",
                                      window_size=(240, 200), camera="top"))
    assert size == (240, 200)
    assert plain.std() > 20  # not blank
    mask = _surface_mask(plain)
    r0, r1, c0, c1 = _bbox(mask)
    height, width = r1 - r0 + 1, c1 - c0 + 1
    # pinhole oracle (module docstring): 0.6505 * 200 = 130 px, square stays square,
    # centred; +-3 px for rasterisation of the edges
    assert abs(height - SQUARE_FRACTION * 200) <= 3
    assert abs(width - height) <= 2
    assert abs((r0 + r1) / 2 - 99.5) <= 2 and abs((c0 + c1) / 2 - 119.5) <= 2

    # coloured by a point field: a different, more varied picture
    dome, dtri = _dome()
    _, coloured = _rgb(render_surface(dome, dtri, dome[:, 0], path=tmp_path / "x.png",
                                      window_size=(240, 200), title="x", scalar_name="x"))
    _, uniform = _rgb(render_surface(dome, dtri, path=tmp_path / "u.png", window_size=(240, 200)))
    assert np.abs(coloured - uniform).mean() > 10
    # viridis spans dark purple to yellow: the coloured image has far more
    # distinct hues than the single-colour one
    hue = lambda im: len(np.unique((im[im.std(axis=2) > 10] // 32).astype(int), axis=0))  # noqa: E731
    assert hue(coloured) > hue(uniform) + 5


def test_render_surface_rejects_bad_input(tmp_path):
    points, triangles = _square(3)
    with pytest.raises(ValueError, match="camera"):
        render_surface(points, triangles, path=tmp_path / "a.png", camera="front")
    with pytest.raises(ValueError, match="scalars"):
        render_surface(points, triangles, np.zeros(5), path=tmp_path / "a.png")
    with pytest.raises(ValueError, match="window_size"):
        render_surface(points, triangles, path=tmp_path / "a.png", window_size=(0, 10))
    assert not (tmp_path / "a.png").exists()


def test_render_series_fixed_camera_and_gif(tmp_path):
    # the square slides along +x by 0.5 per frame; from the top, +x is image right
    points, triangles = _square(4)
    w = SeriesWriter(tmp_path / "run")
    for k in range(4):
        w.write(0.1 * k, points + [0.5 * k, 0.0, 0.0], triangles, {"s": points[:, 0] + k})
    result = render_series(tmp_path / "run", window_size=(200, 120), camera="top")
    assert [p.name for p in result.frames] == [f"frame_{k:05d}.png" for k in range(4)]
    assert result.times == [0.1 * k for k in range(4)]  # exact: repr() in the .pvd
    with Image.open(result.gif) as gif:
        assert gif.n_frames == 4 and gif.size == (200, 120)

    boxes = []
    for png in result.frames:
        size, img = _rgb(png)
        assert size == (200, 120)
        boxes.append(_bbox(_surface_mask(img)))
    boxes = np.array(boxes, dtype=float)
    widths = boxes[:, 3] - boxes[:, 2]
    centres = 0.5 * (boxes[:, 2] + boxes[:, 3])
    # fixed camera: same size in every frame, equal steps to the right; a
    # camera refitted per frame would give identical frames (zero steps)
    assert np.ptp(widths) <= 2
    steps = np.diff(centres)
    assert np.all(steps > 5) and np.ptp(steps) <= 2
    # equal-scale check: the shift of 0.5 is half the side of the square
    assert np.allclose(steps, 0.5 * (widths.mean() + 1), atol=3)
    # the union box (2.5 x 1) fits the image: nothing touches the border
    assert boxes[:, 2].min() > 0 and boxes[:, 3].max() < 199

    sub = render_series(tmp_path / "run", out_dir=tmp_path / "every2", scalars="s", every=2,
                        window_size=(120, 90), camera="top", gif=True)
    assert sub.times == [0.0, 0.1 * 2] and len(sub.frames) == 2
    with Image.open(sub.gif) as gif:
        assert gif.n_frames == 2
    with pytest.raises(ValueError, match="no point or cell data 'nope'"):
        render_series(tmp_path / "run", out_dir=tmp_path / "x", scalars="nope", gif=False)


def test_render_series_names_a_truncated_frame(tmp_path):
    # a frame cut short (a full disk, a copy interrupted) made meshio exit the
    # process; the renderer must raise ValueError naming the frame
    points, triangles = _square(4)
    w = SeriesWriter(tmp_path / "run")
    for k in range(2):
        w.write(0.1 * k, points, triangles)
    last = sorted((tmp_path / "run").glob("*.vtu"))[-1]
    last.write_bytes(last.read_bytes()[:200])
    with pytest.raises(ValueError, match=rf"frame 1 .*{last.name}.*cannot be read"):
        render_series(tmp_path / "run", window_size=(64, 48), gif=False)


def test_render_panels(tmp_path):
    dome, tri = _dome(6)
    meshes = [
        (dome, tri, None, "plain"),
        (dome, tri, dome[:, 2], "point field"),
        (dome * [1, 1, 2], tri, np.arange(len(tri), dtype=float), "cell field"),
        (dome, tri, np.c_[dome[:, 0], dome[:, 1], dome[:, 2]], "vector norm"),
    ]
    size, img = _rgb(render_panels(meshes, tmp_path / "panels.png", shape=(1, 4), panel_size=(120, 110)))
    assert size == (480, 110)
    panels = [img[:, 120 * k:120 * (k + 1)] for k in range(4)]
    for k, p in enumerate(panels):
        assert p.std() > 15, k
    # only the first panel is uniformly coloured
    assert _surface_mask(panels[0]).sum() > 500
    for p in panels[1:]:
        assert np.abs(p - panels[0]).mean() > 5
    with pytest.raises(ValueError, match="do not fit"):
        render_panels(meshes + meshes[:1], tmp_path / "p.png", shape=(2, 2))
    with pytest.raises(ValueError, match=r"meshes\[1\]"):
        render_panels([meshes[0], (dome, tri, np.zeros(3), "bad")], tmp_path / "p.png")


def test_render_world_rest_panels(tmp_path):
    from skfgrow.render import render_world_rest_panels
    rest, triangles = _square()
    world, _ = _dome()
    size, img = _rgb(render_world_rest_panels([(world, rest, triangles, "A"), (world, rest, triangles, "B")],
                                              tmp_path / "abl.png", panel_size=(300, 400)))
    assert size == (600, 400)
    # each panel shows the red world shape (red clearly above blue) and the cyan rest shape
    # (blue and green above red), with the world shape above the rest shape
    red = (img[..., 0] - img[..., 2] > 60)
    cyan = (img[..., 2] - img[..., 0] > 60) & (img[..., 1] - img[..., 0] > 60)
    for k in range(2):
        r, c = red[:, 300 * k:300 * (k + 1)], cyan[:, 300 * k:300 * (k + 1)]
        assert r.sum() > 500 and c.sum() > 500
        assert np.flatnonzero(r.any(axis=1)).mean() < np.flatnonzero(c.any(axis=1)).mean()
    with pytest.raises(ValueError, match="runs\\[0\\]"):
        render_world_rest_panels([(world, rest[:-1], triangles, "A")], tmp_path / "bad.png")
    with pytest.raises(ValueError, match="empty"):
        render_world_rest_panels([], tmp_path / "bad.png")


def test_render_frame_panels_picks_frames_and_faces(tmp_path):
    # 5 frames at t = 0 ... 0.4; ask for 3 panels at 0, 0.2, 0.4, the last showing only the
    # left half of the square (template x < 0.5): its surface must be about half as wide
    from skfgrow.render import render_frame_panels
    points, triangles = _square(5)
    # frame k is the square moved by 0.25 k along x (its displacement), so each panel
    # shows where its frame put the square (the panels share one frame of view)
    w = SeriesWriter(tmp_path / "run")
    for k in range(5):
        shift = np.zeros_like(points)
        shift[:, 0] = 0.25 * k
        w.write(0.1 * k, points + shift, triangles, {"displacement": shift})
    png = render_frame_panels(tmp_path / "run", tmp_path / "p.png", ["A", "B", "C"], camera="top",
                              keep=lambda k, tmpl, tri: tmpl[tri].mean(axis=1)[:, 0] < 0.5
                              if k == 2 else np.ones(len(tri), bool), panel_size=(160, 160))
    size, img = _rgb(png)
    assert size == (480, 160)
    widths, lefts = [], []
    for k in range(3):
        _, _, c0, c1 = _bbox(_surface_mask(img[:, 160 * k:160 * (k + 1)]))
        widths.append(c1 - c0)
        lefts.append(c0)
    assert abs(widths[0] - widths[1]) <= 2
    assert widths[2] == pytest.approx(0.5 * widths[0], abs=4)
    # frames 0, 2 and 4: moved by 0, 0.5 and 1 (the square's width), so panel B's left
    # edge is half way to C's (a panel showing frame 0 again would not move)
    assert lefts[1] - lefts[0] >= 0.4 * widths[0]
    assert lefts[2] - lefts[0] == pytest.approx(2 * (lefts[1] - lefts[0]), abs=3)


def test_render_frame_panels_keeps_point_data_on_points(tmp_path, monkeypatch):
    # an open band of 8 x 1 squares has 16 points and 16 triangles: a point field cut
    # down with the kept faces was then drawn as cell colours (before 2026-12-25)
    import skfgrow.render as render
    ang = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    ring = np.c_[np.cos(ang), np.sin(ang), np.zeros(8)]
    points = np.vstack([ring, ring + [0, 0, 1]])
    a, b = np.arange(8), (np.arange(8) + 1) % 8
    triangles = np.vstack([np.c_[a, b, b + 8], np.c_[a, b + 8, a + 8]])
    assert len(points) == len(triangles) == 16
    w = SeriesWriter(tmp_path / "run")
    w.write(0.0, points, triangles, {"displacement": np.zeros_like(points), "zp": points[:, 2]},
            {"zc": points[triangles].mean(axis=1)[:, 2]})
    seen = []
    monkeypatch.setattr(render, "render_panels", lambda panels, path, **kw: seen.append(panels) or path)
    half = lambda k, tmpl, tri: tmpl[tri].mean(axis=1)[:, 0] > 0
    for name, where, count in (("zp", "point", 16), ("zc", "cell", 8)):
        render.render_frame_panels(tmp_path / "run", tmp_path / "p.png", ["A"], scalars=name, keep=half)
        _, tri, (location, values), _ = seen[-1][0]
        assert (location, len(values), len(tri)) == (where, count, 8)
    with pytest.raises(ValueError, match="are cell data but have 16 values"):
        render._scalar_values(("cell", np.zeros(16)), 16, 8, "scalars")
