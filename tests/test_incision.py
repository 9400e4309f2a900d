"""Incisions (thesis 4.7): the cut's topology, and the release of residual stress.

Oracles: counting (vertices split, Euler characteristic, pieces) for the
topology; for the mechanics the classical opening-angle experiment of
residually stressed rings (Fung, *Biomechanics: Motion, Flow, Stress and
Growth*, 1990, ch. 11): a closed ring whose material wants a curvature
1/R + kappa_g cannot change its radius (its length is fixed), so it carries a
bending residual stress; cut open it is free and takes the curvature
1/R + kappa_g, stress free, with kappa_g from the growth profile and the
element's quadrature (:func:`skfgrow.growth.bend_curvature`).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from skfgrow import LinearElastic, Shell, mesh
from skfgrow.embedding import add_growth, rest_geometry
from skfgrow.growth import Species, bend_curvature, growth_frames, plastic_increment
from skfgrow.incision import incise, plane_cut_edges
from skfgrow.runner import run
from skfgrow.scene import GrowthError, Incision, MorphogenSource, Scene, SceneConfig


def _pieces(triangles, n):
    e, _ = mesh.edges(triangles)
    used = np.unique(triangles)
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    return len(np.unique(label[used]))


def test_cutting_a_cylinder_in_half():
    p, t = mesh.open_cylinder(1.0, 5.0, 16, 16)
    cut = plane_cut_edges(p, t, (0, 0, 0), (1, 0, 0))
    assert len(cut) == 2 * 16                    # two generators of 16 edges
    t2, parent = incise(t, len(p), cut)
    # every vertex of both generators (2 x 17) gets one copy
    assert len(parent) - len(p) == 2 * 17
    assert np.array_equal(parent[:len(p)], np.arange(len(p)))
    assert mesh.euler_characteristic(t) == 0 and mesh.euler_characteristic(t2) == 2
    assert _pieces(t2, len(parent)) == 2
    # faces keep their order and their corners' original vertices
    assert np.array_equal(parent[t2], t)
    mesh.validate_surface(p[parent], t2)


def test_a_slit_opens_between_its_tips():
    p, t = mesh.rectangle(8, 8, 1.0, 1.0)
    cut = plane_cut_edges(p, t, (0, 0, 0), (0, 1, 0), box=((-0.3, -1, -1), (0.3, 1, 1)))
    assert len(cut) == 4                         # x = -0.25 ... 0.25 on y = 0
    t2, parent = incise(t, len(p), cut)
    # the 3 inner vertices split, the two tips stay whole: a buttonhole
    assert len(parent) - len(p) == 3
    assert np.allclose(p[parent[len(p):], 0], [-0.125, 0.0, 0.125])
    assert len(mesh.boundary_loops(t2)) == 2 and _pieces(t2, len(parent)) == 1
    # a single interior edge between two interior vertices cannot open
    one = cut[1:2]
    t3, parent3 = incise(t, len(p), one)
    assert np.array_equal(t3, t) and len(parent3) == len(p)


def test_incise_rejects_what_it_cannot_cut():
    p, t = mesh.rectangle(2, 2)
    with pytest.raises(ValueError, match=r"\(0, 8\) is not an edge"):
        incise(t, len(p), [[0, 8]])
    b = mesh.boundary_edges(t)[0]
    with pytest.raises(ValueError, match="boundary edge"):
        incise(t, len(p), [b])
    # the plane x = 0.3 has no line of edges on a 2 x 2 grid
    with pytest.raises(ValueError, match="no interior edge of the mesh lies in the plane"):
        plane_cut_edges(p, t, (0.3, 0, 0), (1, 0, 0))
    with pytest.raises(ValueError, match="normal"):
        plane_cut_edges(p, t, (0, 0, 0), (0, 0, 0))
    # a vertex id out of range: its key a * n + b would alias a real edge, (5, 32) the
    # 5 x 5 grid's (6, 7), and that edge would be cut instead
    p5, t5 = mesh.rectangle(4, 4)
    with pytest.raises(ValueError, match=r"cut edge \(5, 32\) names a vertex outside 0..24"):
        incise(t5, len(p5), [[5, 32]])
    with pytest.raises(ValueError, match=r"\(k, 2\) array of vertex ids"):
        incise(t5, len(p5), [6, 7, 8])
    with pytest.raises(ValueError, match=r"\(k, 2\) array of vertex ids"):
        incise(t5, len(p5), [[6.0, 7.0]])


def test_a_cut_copies_every_vertex_field_from_its_parent():
    # every per-vertex array of the state (and the template) of a split vertex is its
    # parent's: fields that differ from vertex to vertex, so a zero-filled or shuffled
    # copy would show
    p, t = mesh.rectangle(4, 4)
    n = len(p)
    scene = Scene(Shell.from_surface(p, t, 0.05), LinearElastic(1e4, 0.3), [Species("g", 0.01)],
                  sources=[MorphogenSource(np.abs(p[:, 0]) < 0.01, {"g": 1.0})], pinned=p[:, 1] > 0.3,
                  initial={"g": np.arange(n, dtype=float)})
    scene.step()
    rng = np.random.default_rng(3)
    before = scene.state.copy()
    before.absorbed[:] = rng.uniform(size=before.absorbed.shape)
    before.velocity[:] = rng.uniform(size=before.velocity.shape)
    scene.state = before.copy()
    origin = scene.origin.copy()
    edges = plane_cut_edges(origin, before.triangles, (0, 0, 0), (1, 0, 0))
    _, parent = incise(before.triangles, n, edges)
    assert scene.incise(edges) == len(parent) - n == 5     # the line x = 0, across the sheet
    s = scene.state
    assert s.sources[0, n:].all() and s.pinned[n:].sum() == 1
    for name in ("morphogen", "absorbed", "pinned"):
        assert np.array_equal(getattr(s, name), getattr(before, name)[parent]), name
    for name in ("rest", "world", "velocity", "world_velocity", "sources"):
        assert np.array_equal(getattr(s, name), getattr(before, name)[:, parent]), name
    assert np.array_equal(scene.origin, origin[parent])


RING_R, RING_T = 1.0, 0.02
RING_KAPPA = -0.3      # grown change of curvature (front convex > 0): the ring opens


def _ring(cut_time=None, dt=0.1):
    """A short closed ring (R = 1, R/t = 50) with circumferential bend growth in its target."""
    p, t = mesh.open_cylinder(RING_R, 0.2, 48, 2)
    shell = Shell.from_surface(p, t, RING_T)
    species = [Species("b", 0.0, growth="PER", subtype="bend")]
    cuts = [] if cut_time is None else [
        Incision(cut_time, (0, 0, 0), (0, 1, 0), box=((0, -2, -1), (2, 2, 1)))]   # one generator, x > 0
    # light material: the same equilibrium in fewer steps
    scene = Scene(shell, LinearElastic(1e5, 0.33, density=1.0), species, polarity=(0, 0, 1),
                  config=SceneConfig(dt=dt, end_time=30.0), incisions=cuts)
    s = scene.state
    rg = rest_geometry(s.rest, s.triangles)
    # PER of the axial polarity is circumferential; bend_curvature inverts the profile
    g = RING_KAPPA / bend_curvature(1.0, RING_T)[1]
    frames = growth_frames(rg.M, (0, 0, 1))
    s.target = add_growth(rg, s.target, plastic_increment(np.full((len(p), 1), g), t, species, frames))
    return scene, g


def _circle_curvature(scene):
    """1 / radius of the least-squares circle through the mid-surface nodes (in their best plane)."""
    from skfgrow.verification import circle_curvature
    mid = 0.5 * (scene.state.rest[0] + scene.state.rest[1])
    c = mid - mid.mean(0)
    xy = c @ np.linalg.svd(c, full_matrices=False)[2][:2].T
    return circle_curvature(xy[:, 0], xy[:, 1])


def test_cut_ring_opens_to_its_grown_curvature():
    scene, g = _ring(cut_time=2.0)
    assert scene.state.rest[0][:, :2].std() > scene.state.rest[1][:, :2].std()   # front outside
    for _ in range(20):
        scene.step()
    # closed: the radius cannot change, the growth stays as residual strain (|eps| ~ g)
    before = np.abs(scene.residual_strain()).max()
    assert _circle_curvature(scene) == pytest.approx(1 / RING_R, rel=1e-3)
    assert g <= before <= 1.2 * g
    n_closed = scene.state.n_nodes
    for _ in range(280):
        scene.step()
    assert scene.state.n_nodes == n_closed + 3   # the generator's 3 vertices split
    # the split vertices get their parents' record of absorbed morphogen (none here:
    # this ring's growth is set directly in its target metric)
    s = scene.state
    assert s.absorbed.shape == s.morphogen.shape and not s.absorbed.any()
    # open: the analytic curvature 1/R + kappa_g = 0.7, and (nearly) stress free -- what is
    # left is transverse shear of the faceted ring, first order in the element size
    # (measured 1.9e-4 / 9.6e-5 / 4.8e-5 at 24 / 48 / 96 segments); the curvature:
    # measured 1 + 1.1e-6 of the analytic
    assert _circle_curvature(scene) == pytest.approx(1 / RING_R + RING_KAPPA, rel=1e-4)
    assert np.abs(scene.residual_strain()).max() <= 0.05 * before


def test_uncut_ring_keeps_its_residual_stress():
    # negative control of the test above: the same ring, no incision
    scene, g = _ring()
    for _ in range(300):
        scene.step()
    assert _circle_curvature(scene) == pytest.approx(1 / RING_R, rel=1e-3)
    assert np.abs(scene.residual_strain()).max() >= g


def _sheet(name="slit", **config):
    p, t = mesh.rectangle(4, 4)
    shell = Shell.from_surface(p, t, 0.05)
    source = np.linalg.norm(p[:, :2], axis=1) < 0.3
    cfg = dict(dt=0.01, end_time=0.2, output_interval=0.05, checkpoint_interval=5)
    cfg.update(config)
    cut = Incision(0.1, (0, 0, 0), (1, 0, 0), box=((-1, -0.3, -1), (1, 1, 1)))   # x = 0, y > -0.3
    return Scene(shell, LinearElastic(1e4, 0.3, density=100),
                 [Species("g", diffusion=0.01, growth="ISO", absorption=0.05)],
                 sources=[MorphogenSource(source, {"g": 1.0})], imperfection=1e-3,
                 config=SceneConfig(**cfg), incisions=[cut], name=name)


def test_scheduled_cut_copies_fields_and_resumes_bit_identically(tmp_path):
    full = _sheet()
    run(full, end_time=0.2, progress=False)
    # x = 0 from y = -0.25 to the edge y = 0.5: 3 vertices split (the tip at y = -0.25 does not)
    assert full.state.n_nodes == 25 + 3
    n = 25
    s = full.state
    assert np.array_equal(full.origin[n:], full.origin[[12, 17, 22]])
    # resume from a checkpoint before the cut (step 5) and after it (step 15)
    for stop in (0.07, 0.17):
        part = tmp_path / f"stop{stop}"
        run(_sheet(), part, end_time=stop, progress=False)
        resumed = _sheet()
        run(resumed, part, end_time=0.2, resume=True, progress=False)
        for key, value in s.to_arrays()[0].items():
            assert np.array_equal(getattr(resumed.state, key), value), (stop, key)
        assert np.array_equal(resumed.origin, full.origin)


def test_a_cut_where_the_mesh_has_no_edges_is_reported():
    scene = _sheet()
    scene.incisions = (Incision(0.0, (0.1, 0, 0), (1, 0, 0)),)
    before = scene.state.copy()
    with pytest.raises(GrowthError, match=r"step 1 \(t = 0 s\).*no interior edge"):
        scene.step()
    assert np.array_equal(scene.state.rest, before.rest) and scene.state.step == 0


def test_two_cuts_due_at_the_same_step_both_apply():
    # a cross: x = 0 and y = 0 through the whole 4 x 4 sheet at the same step -> 4 pieces.
    # Oracle: counting; the centre vertex ends in 4 copies, each line's other 4 in 2.
    scene = _sheet()
    scene.incisions = (Incision(0.0, (0, 0, 0), (1, 0, 0)), Incision(0.0, (0, 0, 0), (0, 1, 0)))
    scene.step()
    s = scene.state
    assert _pieces(s.triangles, s.n_nodes) == 4
    assert s.n_nodes == 25 + 3 + 4 * 2
    mesh.validate_surface(s.rest[0], s.triangles)
