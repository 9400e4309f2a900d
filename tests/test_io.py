"""Tests of skfgrow.io: frame series, checkpoints, summaries.

Oracles: the files are read back with independent readers (meshio's VTU
reader, VTK's vtkPVDReader through pyvista, numpy's own npz reader, the json
module) and compared bit for bit with what was written.
"""

import json
import os
import struct
import subprocess
import sys

import meshio
import numpy as np
import pytest

import skfgrow.io as sio
from skfgrow.io import (
    SeriesWriter,
    load_checkpoint,
    read_pvd,
    read_summary,
    save_checkpoint,
    write_summary,
)


def _surface(seed=0):
    """A small irregular surface: 6 points, 4 triangles."""
    rng = np.random.default_rng(seed)
    points = rng.standard_normal((6, 3))
    triangles = np.array([[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]])
    return points, triangles


def _frame_data(k, n=6, m=4):
    rng = np.random.default_rng(100 + k)
    point_data = {
        "u": rng.standard_normal((n, 3)),           # float64 vector
        "thickness": rng.random(n),                 # float64 scalar
        "label": np.arange(n, dtype=np.int32) + k,  # integer scalar
    }
    cell_data = {
        "growth": rng.standard_normal((m, 3)),
        "stress": rng.random(m),
        "contact": np.array([True, False, True, k % 2 == 0]),
    }
    return point_data, cell_data


def _write_series(out_dir, times, name="frame"):
    w = SeriesWriter(out_dir, name)
    written = []
    for k, t in enumerate(times):
        points, triangles = _surface(k)
        pdata, cdata = _frame_data(k)
        w.write(t, points, triangles, pdata, cdata)
        written.append((points, triangles, pdata, cdata))
    return w, written


# ---------------------------------------------------------------------------
# series
# ---------------------------------------------------------------------------


def test_series_roundtrip_meshio(tmp_path):
    # Oracle: meshio's VTU reader; binary float64 must come back bit-exact.
    times = [0.0, 0.1, 1.0 / 3.0]
    w, written = _write_series(tmp_path, times)
    assert [f.name for f in w.files] == ["frame_00000.vtu", "frame_00001.vtu", "frame_00002.vtu"]
    for (t, file), (points, triangles, pdata, cdata) in zip(read_pvd(w.pvd_path), written):
        text = file.read_bytes()[:2000]
        assert b'format="binary"' in text or b"appended" in text
        assert b"vtkZLibDataCompressor" in text
        mesh = meshio.read(file)
        assert mesh.points.dtype == np.float64
        assert np.array_equal(mesh.points, points)
        assert len(mesh.cells) == 1 and mesh.cells[0].type == "triangle"
        assert np.array_equal(mesh.cells[0].data, triangles)
        for k, v in pdata.items():
            assert mesh.point_data[k].dtype == v.dtype
            assert np.array_equal(mesh.point_data[k], v)
        for k, v in cdata.items():
            # booleans are stored as uint8 0/1 (VTK has no boolean type)
            assert np.array_equal(mesh.cell_data[k][0], v.astype(np.uint8) if v.dtype == bool else v)


def test_series_roundtrip_pyvista(tmp_path):
    # Oracle: VTK's own vtkPVDReader (what ParaView uses) via pyvista.
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    pv = pytest.importorskip("pyvista")
    times = [0.0, 0.1, 1.0 / 3.0, 2.5e-7 + 1]
    _, written = _write_series(tmp_path, times)
    reader = pv.PVDReader(str(tmp_path / "frame.pvd"))
    assert reader.time_values == times  # exact: timesteps are written with repr()
    for t, (points, triangles, pdata, cdata) in zip(times, written):
        reader.set_active_time_value(t)
        block = reader.read()[0]
        assert np.array_equal(block.points, points)
        assert np.array_equal(block.cells_dict[5], triangles)  # 5 = VTK_TRIANGLE
        assert np.array_equal(block.point_data["u"], pdata["u"])
        assert np.array_equal(block.point_data["label"], pdata["label"])
        assert np.array_equal(block.cell_data["stress"], cdata["stress"])


def test_pvd_times_are_exact(tmp_path):
    times = [0.0, 1e-300, 0.1, 0.1 + 2**-50, 1.0 / 3.0, 12345.678901234567]
    points, triangles = _surface()
    w = SeriesWriter(tmp_path, "run")
    for t in times:
        w.write(t, points, triangles)
    got = read_pvd(tmp_path / "run.pvd")
    assert [t for t, _ in got] == times
    assert [f.name for _, f in got] == [f"run_{k:05d}.vtu" for k in range(len(times))]
    assert w.times == times


def test_resume_truncates_and_continues(tmp_path):
    times = [0.0, 0.1, 0.2, 0.3, 0.4]
    _write_series(tmp_path, times)
    w = SeriesWriter(tmp_path, resume=True, after_time=0.2)
    # the index is rewritten at once, so a crash before the next frame leaves
    # a consistent series
    assert [t for t, _ in read_pvd(w.pvd_path)] == [0.0, 0.1, 0.2]
    assert not (tmp_path / "frame_00003.vtu").exists()
    assert not (tmp_path / "frame_00004.vtu").exists()
    assert (tmp_path / "frame_00002.vtu").exists()
    points = np.full((3, 3), 7.0) + np.eye(3)
    path = w.write(0.25, points, [[0, 1, 2]], {"s": np.array([1.0, 2.0, 3.0])})
    assert path.name == "frame_00003.vtu"
    got = read_pvd(w.pvd_path)
    assert [t for t, _ in got] == [0.0, 0.1, 0.2, 0.25]
    assert np.array_equal(meshio.read(got[-1][1]).points, points)
    # the kept frames are the originals
    assert np.array_equal(meshio.read(got[1][1]).points, _surface(1)[0])
    with pytest.raises(ValueError, match="previous frame"):
        w.write(0.25, points, [[0, 1, 2]])


def test_resume_keeps_everything_without_after_time(tmp_path):
    _write_series(tmp_path, [0.0, 1.0])
    w = SeriesWriter(tmp_path, resume=True)
    assert w.times == [0.0, 1.0]
    points, triangles = _surface()
    assert w.write(2.0, points, triangles).name == "frame_00002.vtu"
    # resuming a series that does not exist starts an empty one
    w2 = SeriesWriter(tmp_path / "new", "x", resume=True, after_time=5.0)
    assert len(w2) == 0 and read_pvd(w2.pvd_path) == []


def test_fresh_writer_replaces_old_series(tmp_path):
    _write_series(tmp_path, [0.0, 1.0, 2.0])
    w = SeriesWriter(tmp_path)
    assert not any(tmp_path.glob("frame_*.vtu"))
    assert read_pvd(w.pvd_path) == []
    # a second series with another name is left alone
    _write_series(tmp_path, [0.0], name="other")
    SeriesWriter(tmp_path)
    assert (tmp_path / "other_00000.vtu").exists()


def test_frames_no_index_lists_are_removed(tmp_path):
    # the index of a longer run deleted (or lost when the run was killed between a
    # frame and its index): its frames stayed beside the new run's
    _write_series(tmp_path, [0.0, 1.0, 2.0])
    (tmp_path / "frame.pvd").unlink()
    w = SeriesWriter(tmp_path)
    assert not any(tmp_path.glob("frame_*.vtu")) and len(w) == 0
    # a resume keeps what its index lists up to the checkpoint and nothing else
    _write_series(tmp_path, [0.0, 1.0])
    (tmp_path / "frame_00007.vtu").write_bytes(b"stray")
    w = SeriesWriter(tmp_path, resume=True, after_time=1.0)
    assert sorted(f.name for f in tmp_path.glob("frame_*.vtu")) == ["frame_00000.vtu", "frame_00001.vtu"]
    assert w.times == [0.0, 1.0]


def test_outputs_get_the_mode_of_an_ordinary_file(tmp_path):
    # the atomic writes went through mkstemp, whose 0600 the rename kept: a
    # colleague's ParaView could not read a run's frames
    import os
    import stat
    old = os.umask(0o022)
    try:
        _write_series(tmp_path, [0.0])
        write_summary(tmp_path / "summary.json", {"a": 1})
        save_checkpoint(tmp_path / "c.npz", {"x": np.zeros(2)}, {})
    finally:
        os.umask(old)
    for name in ("frame_00000.vtu", "frame.pvd", "summary.json", "c.npz"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, name


def test_series_rejects_bad_input(tmp_path):
    points, triangles = _surface()
    w = SeriesWriter(tmp_path)
    with pytest.raises(ValueError, match=r"point_data\['u'\]"):
        w.write(0.0, points, triangles, {"u": np.zeros((5, 3))})
    with pytest.raises(ValueError, match=r"cell_data\['c'\]"):
        w.write(0.0, points, triangles, cell_data={"c": np.zeros((4, 2))})
    with pytest.raises(ValueError, match=r"triangles\[1\]"):
        w.write(0.0, points, [[0, 1, 2], [0, 1, 6]])
    with pytest.raises(ValueError, match="finite"):
        w.write(float("nan"), points, triangles)
    with pytest.raises(ValueError, match=r"point 2"):
        bad = points.copy()
        bad[2, 1] = np.inf
        w.write(0.0, bad, triangles)
    assert len(w) == 0 and not any(tmp_path.glob("*.vtu"))
    w.write(1.0, points, triangles)
    with pytest.raises(ValueError, match="previous frame"):
        w.write(0.5, points, triangles)
    with pytest.raises(ValueError, match="name"):
        SeriesWriter(tmp_path, "a/b")
    with pytest.raises(ValueError, match="resume"):
        SeriesWriter(tmp_path, after_time=1.0)
    (tmp_path / "frame.pvd").write_text("<VTKFile><Coll")
    with pytest.raises(ValueError, match="not valid XML"):
        SeriesWriter(tmp_path, resume=True)


def test_failed_frame_leaves_series_intact(tmp_path, monkeypatch):
    points, triangles = _surface()
    w = SeriesWriter(tmp_path)
    w.write(0.0, points, triangles)
    before = w.pvd_path.read_bytes()

    def boom(src, dst):
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(sio.os, "replace", boom)
    with pytest.raises(OSError, match="simulated"):
        w.write(1.0, points, triangles)
    monkeypatch.undo()
    assert w.pvd_path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frame.pvd", "frame_00000.vtu"]
    assert w.times == [0.0]


# ---------------------------------------------------------------------------
# checkpoints
# ---------------------------------------------------------------------------


def _tricky_arrays():
    nan_payload = struct.unpack("<d", struct.pack("<Q", 0x7FF8DEADBEEF0001))[0]
    f = np.array([0.0, -0.0, np.nan, -np.nan, np.inf, -np.inf, 5e-324, 1.0 / 3.0, nan_payload])
    return {
        "x": np.arange(2 * 5 * 3, dtype=np.float64).reshape(2, 5, 3) / 7.0,
        "specials": f,
        "node": {
            "rest_front": np.random.default_rng(1).standard_normal((5, 3)),
            "rest_back": np.asfortranarray(np.random.default_rng(2).standard_normal((5, 3))),
            "fixed": np.array([[True, False, True]] * 5),
        },
        "plastic/strain": np.random.default_rng(3).standard_normal((4, 9, 3, 3)).astype(np.float32),
        "ids": np.array([-(2**62), 0, 2**62], dtype=np.int64),
        "small": np.array([1, 2, 255], dtype=np.uint8),
        "i32": np.array([-1, 7], dtype=np.int32),
        "scalar": np.float64(2.5),
        "empty": np.zeros((0, 3)),
    }


def _assert_same(a, b, key):
    assert a.dtype == b.dtype, key
    assert a.shape == b.shape, key
    # byte equality also covers -0.0 and NaN payloads
    assert np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes(), key
    assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), key


def test_checkpoint_bit_exact_roundtrip(tmp_path):
    arrays = _tricky_arrays()
    meta = {"step": np.int64(17), "time": np.float64(0.125), "name": "flat", "params": {"E": 1e5, "nu": 0.3},
            "done": np.bool_(False), "list": (1, 2)}
    path = save_checkpoint(tmp_path / "ck.npz", arrays, meta)
    got, got_meta = load_checkpoint(path, require=["node/rest_front", "x"])
    assert got_meta == {"step": 17, "time": 0.125, "name": "flat", "params": {"E": 1e5, "nu": 0.3},
                        "done": False, "list": [1, 2]}
    assert type(got_meta["step"]) is int
    assert sorted(got) == sorted(["x", "specials", "node", "plastic", "ids", "small", "i32", "scalar", "empty"])
    assert sorted(got["node"]) == ["fixed", "rest_back", "rest_front"]
    for key in ["x", "specials", "ids", "small", "i32", "scalar", "empty"]:
        _assert_same(np.asarray(arrays[key]), got[key], key)
    for key in ["rest_front", "rest_back", "fixed"]:
        _assert_same(arrays["node"][key], got["node"][key], key)
    _assert_same(arrays["plastic/strain"], got["plastic"]["strain"], "plastic/strain")
    # independent oracle: numpy's own reader sees the flattened keys
    with np.load(path, allow_pickle=False) as z:
        assert "node/rest_front" in z.files
        _assert_same(arrays["node"]["rest_front"], z["node/rest_front"], "np.load")


def test_checkpoint_atomic_on_failure(tmp_path, monkeypatch):
    path = tmp_path / "state.npz"
    old = {"a": np.arange(5.0)}
    save_checkpoint(path, old, {"step": 1})
    old_bytes = path.read_bytes()

    calls = []

    def boom(src, dst):
        calls.append((src, dst))
        raise OSError("power cut (simulated)")

    monkeypatch.setattr(sio.os, "replace", boom)
    with pytest.raises(OSError, match="simulated"):
        save_checkpoint(path, {"a": np.arange(10.0)}, {"step": 2})
    with pytest.raises(OSError, match="simulated"):
        save_checkpoint(tmp_path / "new.npz", {"a": np.arange(10.0)}, {"step": 2})
    monkeypatch.undo()
    # the temporary file was complete and in the same directory when the rename failed
    assert len(calls) == 2 and all(os.path.dirname(s) == str(tmp_path) for s, _ in calls)
    assert path.read_bytes() == old_bytes
    arrays, meta = load_checkpoint(path)
    assert meta == {"step": 1} and np.array_equal(arrays["a"], old["a"])
    # no partial target and no stray temporary file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["state.npz"]


def test_checkpoint_corrupt_or_missing(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_checkpoint(tmp_path / "nope.npz")
    path = save_checkpoint(tmp_path / "ck.npz", {"a": np.full(1000, 1.2345)}, {"k": 1})
    data = path.read_bytes()

    (tmp_path / "half.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="corrupt"):
        load_checkpoint(tmp_path / "half.npz")

    (tmp_path / "junk.npz").write_bytes(b"this is not a zip archive" * 10)
    with pytest.raises(ValueError, match="corrupt"):
        load_checkpoint(tmp_path / "junk.npz")

    # one flipped bit inside the array data: the zip CRC catches it
    pos = data.index(struct.pack("<d", 1.2345) * 4) + 100
    flipped = bytearray(data)
    flipped[pos] ^= 0x01
    (tmp_path / "flip.npz").write_bytes(bytes(flipped))
    with pytest.raises(ValueError, match="corrupt"):
        load_checkpoint(tmp_path / "flip.npz")

    np.savez(tmp_path / "foreign.npz", a=np.zeros(3))
    with pytest.raises(ValueError, match="not a skfgrow checkpoint"):
        load_checkpoint(tmp_path / "foreign.npz")

    with pytest.raises(ValueError, match="'node/rest_back'"):
        load_checkpoint(path, require=["a", "node/rest_back"])


def test_checkpoint_rejects_bad_keys(tmp_path):
    p = tmp_path / "ck.npz"
    with pytest.raises(ValueError, match="'a' is both an array and a group"):
        save_checkpoint(p, {"a": np.zeros(2), "a/b": np.zeros(2)}, {})
    with pytest.raises(ValueError, match="occurs twice"):
        save_checkpoint(p, {"a/b": np.zeros(2), "a": {"b": np.ones(2)}}, {})
    with pytest.raises(ValueError, match="'obj'"):
        save_checkpoint(p, {"obj": np.array([None, 1], dtype=object)}, {})
    with pytest.raises(ValueError, match="empty"):
        save_checkpoint(p, {"a//b": np.zeros(2)}, {})
    with pytest.raises(ValueError, match="not JSON-serialisable"):
        save_checkpoint(p, {"a": np.zeros(2)}, {"when": object()})
    assert not p.exists()


# ---------------------------------------------------------------------------
# summaries
# ---------------------------------------------------------------------------


def test_summary_roundtrip_with_numpy_types(tmp_path):
    summary = {
        "zeta": np.float64(0.1),
        "alpha": np.int32(3),
        "ok": np.bool_(True),
        "nested": {"matrix": np.array([[1.5, 2.0], [3.0, 4.0]]), "ints": np.arange(3, dtype=np.int16),
                   5: "integer key", "pair": (np.float32(0.5), "x")},
        "error": float("nan"),
        "path": tmp_path / "run",
    }
    path = write_summary(tmp_path / "summary.json", summary)
    expected = {
        "zeta": 0.1,
        "alpha": 3,
        "ok": True,
        "nested": {"matrix": [[1.5, 2.0], [3.0, 4.0]], "ints": [0, 1, 2], "5": "integer key",
                   "pair": [0.5, "x"]},
        "error": float("nan"),
        "path": str(tmp_path / "run"),
    }
    got = read_summary(path)
    assert np.isnan(got.pop("error")) and np.isnan(expected.pop("error"))
    assert got == expected
    assert type(got["alpha"]) is int and type(got["ok"]) is bool
    # format: sorted keys, indent 2 (oracle: the json module itself)
    text = path.read_text()
    assert text.startswith('{\n  "alpha": 3,\n  "error": NaN,\n  "nested": {\n    "5": "integer key",')
    assert json.loads(text)["zeta"] == 0.1


def test_summary_errors(tmp_path):
    with pytest.raises(ValueError, match=r"\['b'\]\[1\]"):
        write_summary(tmp_path / "s.json", {"b": [1, 1j]})
    with pytest.raises(ValueError, match="dict"):
        write_summary(tmp_path / "s.json", [1, 2])
    assert not (tmp_path / "s.json").exists()
    with pytest.raises(ValueError, match="does not exist"):
        read_summary(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text('{"a": ')
    with pytest.raises(ValueError, match="not valid JSON"):
        read_summary(tmp_path / "bad.json")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(ValueError, match="JSON object"):
        read_summary(tmp_path / "list.json")


def test_import_is_light():
    # io must not pull in meshio/pyvista at import time (they cost ~0.5 s)
    code = "import sys, skfgrow.io, skfgrow.render; print('meshio' in sys.modules, 'pyvista' in sys.modules)"
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


# ---------------------------------------------------------------- surfaces from files
# Oracle: the mesh written is known (skfgrow.mesh.disk on a curved cap), so
# what read_surface returns is compared with it exactly; the error cases are
# files built to hold one defect each.

def _cap():
    from skfgrow.mesh import disk
    p, t = disk(1.0, 3)
    p[:, 2] = 0.2 * (p[:, 0] ** 2 + p[:, 1] ** 2)
    return p, t


# meshio's STL reader overflows a scalar while it tells binary from ASCII (harmless)
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.parametrize("ext", ["obj", "ply", "stl", "off", "vtk", "vtu", "msh"])
def test_read_surface_gives_back_the_mesh_written(tmp_path, ext):
    from skfgrow.io import read_surface
    p, t = _cap()
    f = tmp_path / f"cap.{ext}"
    meshio.write(f, meshio.Mesh(p, [("triangle", t)]))
    q, s = read_surface(f)
    assert q.dtype == np.float64 and s.dtype == np.int64 and q.dtype.isnative and s.dtype.isnative
    # single-precision formats (binary STL) round to float32
    tol = 1e-7 if ext == "stl" else 0.0
    np.testing.assert_allclose(q[s], p[t], rtol=0, atol=tol)
    assert len(q) == len(p) and len(s) == len(t)


def test_read_surface_drops_unused_points_pads_2d_and_scales(tmp_path):
    from skfgrow.io import read_surface
    p, t = _cap()
    flat = p[:, :2]
    # a gmsh-like file: a stray geometry point, point and line cells beside the triangles
    points = np.vstack([[[9.0, 9.0]], flat])
    cells = [("vertex", np.array([[0]])), ("line", np.array([[1, 2]])), ("triangle", t + 1)]
    f = tmp_path / "flat.vtu"
    meshio.write(f, meshio.Mesh(points, cells))
    q, s = read_surface(f, scale=1e-3)
    assert q.shape == (len(p), 3) and np.all(q[:, 2] == 0.0)
    np.testing.assert_allclose(q[s][..., :2], 1e-3 * flat[t], rtol=1e-15, atol=0)


def test_read_surface_takes_the_corners_of_second_order_triangles(tmp_path):
    from skfgrow.io import read_surface
    from skfgrow.mesh import edges
    p, t = _cap()
    e, tri_edges = edges(t)
    mids = 0.5 * (p[e[:, 0]] + p[e[:, 1]])
    t6 = np.column_stack([t, len(p) + tri_edges])
    f = tmp_path / "cap6.vtu"
    meshio.write(f, meshio.Mesh(np.vstack([p, mids]), [("triangle6", t6)]))
    q, s = read_surface(f)
    assert len(q) == len(p)
    np.testing.assert_array_equal(q[s], p[t])


def test_read_surface_names_what_is_wrong(tmp_path):
    from skfgrow.io import read_surface
    p, t = _cap()
    quad = tmp_path / "quad.vtu"
    meshio.write(quad, meshio.Mesh(p, [("triangle", t), ("quad", np.array([[0, 1, 2, 3]]))]))
    with pytest.raises(ValueError, match=r"quad.vtu.*1 quad cells.*triangulate"):
        read_surface(quad)
    lines = tmp_path / "lines.vtu"
    meshio.write(lines, meshio.Mesh(p, [("line", np.array([[0, 1]]))]))
    with pytest.raises(ValueError, match="no triangle cells"):
        read_surface(lines)
    flipped = t.copy()
    flipped[0] = flipped[0, ::-1]
    bad = tmp_path / "flipped.obj"
    meshio.write(bad, meshio.Mesh(p, [("triangle", flipped)]))
    with pytest.raises(ValueError, match=r"flipped.obj: inconsistent orientation: triangles 0 and"):
        read_surface(bad)
    with pytest.raises(ValueError, match="no file"):
        read_surface(tmp_path / "missing.obj")
    for scale in (-1.0, "abc", True):       # text failed inside numpy; True was 1
        with pytest.raises(ValueError, match="scale must be a finite number"):
            read_surface(bad, scale=scale)
    junk = tmp_path / "junk.obj"
    junk.write_text("this is not a mesh\n")
    with pytest.raises(ValueError, match="junk.obj"):
        read_surface(junk)


@pytest.mark.parametrize("name", ["cap.vtk", "cap.vtp"])
def test_read_surface_reads_vtk_polydata_through_pyvista(tmp_path, name):
    # the format ParaView and VTK export surfaces in; meshio reads neither (its
    # .vtk reader takes unstructured grids only), so skfgrow.io.read_mesh falls
    # back on pyvista.  Oracle: the cap written, exactly (VTK stores float64 here)
    import pyvista
    from skfgrow.io import read_surface
    p, t = _cap()
    f = tmp_path / name
    pyvista.PolyData(p, np.column_stack([np.full(len(t), 3), t]).ravel()).save(f)
    q, s = read_surface(f)
    np.testing.assert_array_equal(q[s], p[t])
    assert len(q) == len(p) and len(s) == len(t)


def test_read_surface_reads_the_obj_files_meshio_refuses(tmp_path):
    # Blender writes one normal per distinct normal (meshio wants one per vertex), and
    # the format allows negative corner numbers (meshio took them as absolute)
    from skfgrow.io import read_surface
    p, t = _cap()
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in p.tolist()] + ["vt 0 0", "vn 0 0 1", "s off", "usemtl skin"]
    lines += [f"f {a + 1}/1/1 {b + 1}/1/1 {c + 1}/1/1" for a, b, c in t]
    (tmp_path / "blender.obj").write_text("\n".join(lines) + "\n")
    q, s = read_surface(tmp_path / "blender.obj")
    np.testing.assert_array_equal(q[s], p[t])
    n = len(p)
    relative = [f"v {x!r} {y!r} {z!r}" for x, y, z in p.tolist()] + [f"f {a - n} {b - n} {c - n}" for a, b, c in t]
    (tmp_path / "relative.obj").write_text("\n".join(relative) + "\n")
    q, s = read_surface(tmp_path / "relative.obj")
    np.testing.assert_array_equal(q[s], p[t])
    (tmp_path / "ahead.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n")
    with pytest.raises(ValueError, match=r"ahead.obj.*line 3: a face must name 3 or more of the vertices "
                                         r"given before it"):
        read_surface(tmp_path / "ahead.obj")


def test_read_surface_reads_triangle_strips(tmp_path):
    # a PolyData of triangle strips (VTK cell type 6, which meshio has no name for)
    import pyvista
    from skfgrow.io import read_surface
    p, t = _cap()
    strips = pyvista.PolyData(p, np.column_stack([np.full(len(t), 3), t]).ravel()).strip()
    assert strips.n_strips > 0
    strips.save(tmp_path / "strips.vtp")
    q, s = read_surface(tmp_path / "strips.vtp")
    assert len(s) == len(t)
    from skfgrow.mesh import triangle_areas
    assert triangle_areas(q, s).sum() == pytest.approx(triangle_areas(p, t).sum(), rel=1e-12)


def test_a_truncated_file_is_an_error_not_an_exit(tmp_path, capfd):
    # meshio answers a file it cannot parse by printing and calling sys.exit(1),
    # which no `except Exception` catches: a script would stop without a word of
    # which file.  read_surface (and the renderer, which reads frames the same
    # way) must raise ValueError naming the file, and keep meshio's and VTK's
    # messages off the terminal
    import pyvista
    from skfgrow.io import read_surface
    p, t = _cap()
    vtu = tmp_path / "cut.vtu"
    meshio.write(vtu, meshio.Mesh(p, [("triangle", t)]))
    vtu.write_bytes(vtu.read_bytes()[:300])
    poly = tmp_path / "cut.vtk"
    pyvista.PolyData(p, np.column_stack([np.full(len(t), 3), t]).ravel()).save(poly, binary=False)
    poly.write_text(poly.read_text()[:200])
    capfd.readouterr()
    with pytest.raises(ValueError, match=r"cut.vtu.*meshio cannot read it"):
        read_surface(vtu)
    # VTK reads the points before the cut and no cell
    with pytest.raises(ValueError, match=r"cut.vtk.*(cannot read it|no triangle cells)"):
        read_surface(poly)
    assert capfd.readouterr().out == ""


def test_read_surface_orients_a_file_whose_triangles_disagree(tmp_path):
    # oracle: the cap's own orientation (normals up); a third of its triangles turned
    # round in the file, orient=True must turn exactly those back
    from skfgrow.io import read_surface
    from skfgrow.mesh import triangle_normals
    p, t = _cap()
    turned = np.zeros(len(t), bool)
    turned[1::3] = True
    mixed = t.copy()
    mixed[turned] = mixed[turned][:, ::-1]
    f = tmp_path / "mixed.obj"
    meshio.write(f, meshio.Mesh(p, [("triangle", mixed)]))
    with pytest.raises(ValueError, match=r"inconsistent orientation.*orient=True"):
        read_surface(f)
    q, s = read_surface(f, orient=True)
    assert np.all(triangle_normals(q, s)[:, 2] > 0)
    np.testing.assert_array_equal(np.sort(s, axis=1), np.sort(t, axis=1))


def test_a_moebius_strip_cannot_be_oriented():
    from skfgrow.mesh import orient_consistently
    n = 12
    top, bottom = np.arange(n), n + np.arange(n)
    # column n is column 0 upside down: the half twist
    nxt_top, nxt_bottom = np.r_[top[1:], bottom[0]], np.r_[bottom[1:], top[0]]
    t = np.concatenate([np.column_stack([top, bottom, nxt_bottom]),
                        np.column_stack([top, nxt_bottom, nxt_top])])
    with pytest.raises(ValueError, match="cannot be oriented"):
        orient_consistently(t)
    # the same strip without the twist (a cylinder) can
    nxt_top, nxt_bottom = np.r_[top[1:], top[0]], np.r_[bottom[1:], bottom[0]]
    band = np.concatenate([np.column_stack([top, bottom, nxt_bottom]),
                           np.column_stack([top, nxt_bottom, nxt_top])])
    band[::2] = band[::2][:, ::-1]
    fixed, flipped = orient_consistently(band)
    assert flipped.sum() in (len(band) // 2, len(band) - len(band) // 2)
    from skfgrow.mesh import _shared_edge_directions
    assert not _shared_edge_directions(fixed)[1].any()


def test_read_surface_with_orient_still_names_a_non_manifold_edge(tmp_path):
    from skfgrow.io import read_surface
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    t = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])          # edge (0, 1) in three triangles
    f = tmp_path / "fin.vtu"
    meshio.write(f, meshio.Mesh(p, [("triangle", t)]))
    with pytest.raises(ValueError, match=r"fin.vtu: non-manifold edge between vertices 0 and 1"):
        read_surface(f)
    with pytest.raises(ValueError, match=r"fin.vtu.*non-manifold edge \(0, 1\) shared by 3 triangles"):
        read_surface(f, orient=True)


def test_read_surface_refuses_a_surface_pinched_at_a_vertex(tmp_path):
    # two caps touching at one vertex: every edge has one or two triangles and the
    # orientations agree, but the boundary and the normal there are ambiguous
    # (skfgrow mesh raised from deep inside its boundary-loop report before)
    from skfgrow.io import read_surface
    p, t = _cap()
    centre = int(np.argmin(np.linalg.norm(p[:, :2], axis=1)))
    q = np.r_[p, p + [3.0, 0.0, 0.0]]
    other = t + len(p)
    other[other == centre + len(p)] = centre
    q[centre + len(p)] = np.nan                       # the second cap's own centre, unused
    keep = np.setdiff1d(np.arange(len(q)), [centre + len(p)])
    remap = np.full(len(q), -1)
    remap[keep] = np.arange(len(keep))
    f = tmp_path / "pinched.obj"
    meshio.write(f, meshio.Mesh(q[keep], [("triangle", remap[np.r_[t, other]])]))
    with pytest.raises(ValueError, match=rf"pinched.obj: the surface is pinched at vertex {centre}:"):
        read_surface(f)
