"""Contact (thesis 3.9): barrier forces plus a CCD-shortened step keep the sheet apart.

Oracles, independent of the IPC Toolkit the method uses:
- plane geometry: inside a convex obstacle the distance of a point to its
  boundary is min over faces of (offset - n . x), so a disk growing inside a
  faceted sphere must keep every mid-surface vertex at least ``min_distance``
  inside every face plane;
- the exact-predicate self-intersection test and the smallest pair distance
  for a curling sheet that rolls past a full turn;
- negative controls: without contact the same scenes leave the sphere /
  pass through themselves, and the thesis's kind of discrete end-of-step
  proximity test misses a vertex that crosses a triangle within one step
  (tunnelling), which the continuous test catches.
"""
from __future__ import annotations

import importlib.util
import sys

import numpy as np
import pytest

from skfgrow import LinearElastic, Shell, mesh                      # noqa: E402
from skfgrow.collisions import CollisionConfig, Contact, ContactError  # noqa: E402
from skfgrow.demos import curling_sheet                              # noqa: E402
from skfgrow.growth import Species                                   # noqa: E402
from skfgrow.remesh import RemeshConfig                              # noqa: E402
from skfgrow.runner import run                                       # noqa: E402
from skfgrow.scene import Incision, MorphogenSource, Scene, SceneConfig  # noqa: E402

# the configuration checks below run without the IPC Toolkit; the rest needs it
needs_ipctk = pytest.mark.skipif(importlib.util.find_spec("ipctk") is None,
                                 reason="ipctk (the IPC Toolkit) is not installed")


def _triangle_and_point(z):
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.25, 0.25, z]], float)
    return p


@needs_ipctk
def test_ccd_catches_a_vertex_tunnelling_through_a_triangle_in_one_step():
    # a moving triangle and a fixed speck (an obstacle triangle 1 mm across at z = 0.05):
    # the triangle travels from z = 0 straight through it
    tri = np.array([[0, 1, 2]])
    speck = np.array([[0.25, 0.25, 0.05], [0.251, 0.25, 0.05], [0.25, 0.251, 0.05]])
    contact = Contact(tri, 3, CollisionConfig(min_distance=0.01, obstacles=((speck, tri),)),
                      thickness=0.01)
    mid0 = _triangle_and_point(0.0)[:3]
    for travel in (0.1, 10.0, 100.0):                  # 2x to 2000x the distance to contact
        mid1 = mid0 + [0, 0, travel]
        # discrete tests of the end state see nothing: the vertex is behind the triangle,
        # no intersection and no pair closer than min_distance
        assert not contact.has_intersections(mid1)
        assert contact.minimum_distance(mid1) > 0.01
        # the continuous test stops the triangle before it comes within 0.01 of the vertex
        frac = contact.safe_fraction(mid0, mid1)
        assert 0.5 * 0.04 <= frac * travel <= 0.04 + 1e-9, (travel, frac)
    # no motion, no shortening
    assert contact.safe_fraction(mid0, mid0) == 1.0


@needs_ipctk
def test_a_step_ending_inside_min_distance_is_halved_until_clear():
    # the triangle moves 0.045 towards a speck 0.05 above it: the end state is
    # 0.005 from it, inside min_distance 0.01 (as a CCD tolerance could leave
    # it); halving once leaves 0.0275, clear
    tri = np.array([[0, 1, 2]])
    speck = np.array([[0.25, 0.25, 0.05], [0.251, 0.25, 0.05], [0.25, 0.251, 0.05]])
    contact = Contact(tri, 3, CollisionConfig(min_distance=0.01, activation=0.03,
                                              obstacles=((speck, tri),)), thickness=0.01)
    mid0 = _triangle_and_point(0.0)[:3]
    fraction, closest = contact.clear_fraction(mid0, mid0 + [0, 0, 0.045], 1.0)
    assert fraction == 0.5 and closest == pytest.approx(0.0275, rel=1e-9)
    assert contact.clear_fraction(mid0, mid0 + [0, 0, 0.03], 1.0) == (1.0, pytest.approx(0.02))


@needs_ipctk
def test_a_step_is_out_of_reach_only_where_no_pair_can_close_to_min_distance():
    # a triangle below a speck (gap g above it) moves up by `travel`; a pair closes
    # by at most twice the largest vertex motion, so the step is out of reach
    # iff g > min_distance + 2 travel (the distance query), and whenever it is,
    # the CCD keeps the whole step and every intermediate state stays clear
    tri = np.array([[0, 1, 2]])
    speck = np.array([[0.25, 0.25, 0.0], [0.251, 0.25, 0.0], [0.25, 0.251, 0.0]])
    dmin, dhat = 0.01, 0.005
    mid0 = _triangle_and_point(0.0)[:3]
    for g, travel, expected in ((0.05, 0.015, True),      # 3 activations of motion, far enough
                                (0.05, 0.021, False),     # 2 travel + dmin = 0.052 > g
                                (0.014, 0.002, True),     # motion below activation / 2: no query
                                (0.05, 0.5, False)):      # past REACH_QUERY_LIMIT: the CCD decides
        obstacle = speck + [0, 0, g]
        contact = Contact(tri, 3, CollisionConfig(min_distance=dmin, activation=dhat,
                                                  obstacles=((obstacle, tri),)), thickness=dmin)
        mid1 = mid0 + [0, 0, travel]
        assert contact.out_of_reach(mid0, mid1, 0) is expected, (g, travel)
        assert not contact.out_of_reach(mid0, mid1, 1)            # a pair in the zone: never
        if expected:
            assert contact.safe_fraction(mid0, mid1) == 1.0
            for f in np.linspace(0, 1, 11):
                assert contact.minimum_distance(mid0 + f * (mid1 - mid0)) > dmin
    # the vertex under the speck really comes within min_distance when not out of reach
    contact = Contact(tri, 3, CollisionConfig(min_distance=dmin, activation=dhat,
                                              obstacles=((speck + [0, 0, 0.05], tri),)), thickness=dmin)
    assert contact.safe_fraction(mid0, mid0 + [0, 0, 0.045]) < 1.0


@needs_ipctk
def test_barrier_force_pushes_apart_and_vanishes_outside_its_zone():
    tri = np.array([[0, 1, 2]])
    speck = np.array([[0.25, 0.25, 0.0], [0.251, 0.25, 0.0], [0.25, 0.251, 0.0]])
    cfg = CollisionConfig(min_distance=0.01, activation=0.005, stiffness=1.0,
                          obstacles=((speck, tri),))
    contact = Contact(tri, 3, cfg, thickness=0.01)
    # triangle 0.012 below the obstacle vertex: inside dmin + dhat = 0.015
    mid = _triangle_and_point(0.0)[:3] - [0, 0, 0.012]
    f, K, pairs, kappa = contact.linearise(mid)
    assert pairs >= 1 and kappa == 1.0
    # mid/director unknowns: the mid-surface barrier acts on the mid block only
    assert f.shape == (18,) and not f[9:].any() and K.shape == (18, 18) and K[9:].nnz == 0
    fz = f[:9].reshape(-1, 3)[:, 2]
    assert np.all(fz < 0) and np.abs(f[:9].reshape(-1, 3)[:, :2]).max() < 1e-12 * np.abs(fz).max()
    assert np.linalg.eigvalsh(K.toarray()).min() >= -1e-9 * abs(K).max()
    # 0.016 below: outside the zone, no force
    f, K, pairs, _ = contact.linearise(mid - [0, 0, 0.004])
    assert pairs == 0 and K is None and not f.any()


SPHERE_R = 0.6


def _confined(collisions=True, thickness=0.02, surface=None, **config):
    """A disk (radius 0.5) grows by 50 % inside a fixed faceted sphere of radius 0.6.

    surface None: contact on the mid-surface at min_distance 0.02; else the
    scene's default distance on that surface ("auto", "mid" or "faces").
    """
    p, t = mesh.disk(0.5, 6)
    shell = Shell.from_surface(p, t, thickness)
    ps, ts = mesh.icosphere(SPHERE_R, 3)
    cfg = dict(dt=0.01, end_time=5.0, output_interval=0.5, checkpoint_interval=100)
    cfg.update(config)
    if collisions:
        cfg["collisions"] = (CollisionConfig(min_distance=0.02, obstacles=((ps, ts),)) if surface is None
                             else CollisionConfig(surface=surface, obstacles=((ps, ts),)))
    return Scene(shell, LinearElastic(1e4, 0.3, density=100.0),
                 [Species("g", 0.0, growth="ISO", absorption=0.001)],
                 sources=[MorphogenSource(np.ones(len(p), bool), {"g": 1.0})], imperfection=2e-3,
                 config=SceneConfig(**cfg), name="confined"), (ps, ts)


def _inset(points, sphere):
    """Distance of each point inside the convex faceted sphere to its boundary (< 0: outside)."""
    ps, ts = sphere
    a, b, c = ps[ts[:, 0]], ps[ts[:, 1]], ps[ts[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1)[:, None]
    n *= np.sign(np.sum(n * a, axis=1))[:, None]          # outward
    offset = np.sum(n * a, axis=1)
    return np.min(offset[None, :] - points @ n.T, axis=1)


@needs_ipctk
def test_growth_inside_a_sphere_stays_inside():
    scene, sphere = _confined()
    dmin = scene._contact.dmin
    assert dmin == 0.02                             # the configured min_distance reaches the contact
    worst = np.inf
    for k in range(500):
        scene.step()
        s = scene.state
        mid = 0.5 * (s.rest[0] + s.rest[1])
        worst = min(worst, _inset(mid, sphere).min())
    # the disk grew from radius 0.5 to about 0.75 > 0.6, so it had to bend to fit ...
    assert np.linalg.norm(mid[:, :2], axis=1).max() < SPHERE_R
    touching = [r for r in scene.contact_reports if r.pairs]
    assert len(touching) > 50
    # ... and at every step every vertex stayed at least min_distance inside the facets
    assert worst >= dmin * (1 - 1e-3), worst


@needs_ipctk
def test_growth_inside_a_sphere_without_contact_leaves_it():
    # negative control: no contact pass, the disk grows flat through the wall
    scene, sphere = _confined(collisions=False)
    for _ in range(500):
        scene.step()
    mid = 0.5 * (scene.state.rest[0] + scene.state.rest[1])
    assert _inset(mid, sphere).min() < -0.05


@needs_ipctk
def test_equilibrium_corrections_keep_the_growing_disk_inside_the_sphere():
    # the same disk with two equilibrium corrections per step: each correction is cut by
    # the CCD and its line search counts the barrier, so the plane-geometry oracle holds
    # at every step while the disk presses on the wall (measured over 2 s: 400
    # corrections, 73 steps in contact, closest 0.0213 to a facet).  Before it touches
    # (1 s) it is on its stress-free scaling, which the damped step trails (residual
    # energy 3.6e-7 J against 6.9e-3 J without corrections)
    from skfgrow.embedding import residual_energy
    energies = []
    for k in (0, 2):
        scene, sphere = _confined(equilibrium_iterations=k)
        for _ in range(100):
            scene.step()
        energies.append(residual_energy(scene._rest_geometry(), scene.state.target, scene.material))
    assert energies[1] <= 1e-3 * energies[0], energies
    dmin, worst = scene._contact.dmin, np.inf
    for _ in range(100):
        scene.step()
        mid = 0.5 * (scene.state.rest[0] + scene.state.rest[1])
        worst = min(worst, _inset(mid, sphere).min())
    assert sum(1 for r in scene.contact_reports if r.pairs) > 50
    assert scene.equilibrium_counts["corrections"] >= 300
    assert worst >= dmin * (1 - 1e-3), worst


@needs_ipctk
@pytest.mark.parametrize("surface", ["auto", "mid"])
def test_a_thick_sheet_stays_inside_as_a_solid(surface):
    # thickness 0.06, three times what a mid-surface barrier may use on this mesh
    # (0.2 x the smallest altitude 0.0516 = 0.0103): "auto" takes the front and
    # back faces.  Oracle: a linear wedge is the convex hull of its six nodes
    # (shape functions >= 0), so the solid is inside the convex sphere iff every
    # front and back node is (plane geometry, _inset)
    scene, sphere = _confined(thickness=0.06, surface=surface, dt=0.02)
    assert scene.contact_surface == ("faces" if surface == "auto" else "mid")
    dmin = scene._contact.dmin
    assert dmin == pytest.approx(0.2 * 0.0516, rel=1e-3)
    worst, worst_mid = np.inf, np.inf
    for k in range(250):
        scene.step()
        rest = scene.state.rest
        worst = min(worst, _inset(rest.reshape(-1, 3), sphere).min())
        worst_mid = min(worst_mid, _inset(0.5 * (rest[0] + rest[1]), sphere).min())
        if surface == "mid" and worst < -0.01:
            break
    if surface == "auto":
        assert sum(1 for r in scene.contact_reports if r.pairs) > 100       # it pressed on the wall
        assert worst >= dmin * (1 - 1e-3), worst                            # every node inside
    else:
        # negative control: the mid-surface keeps its distance, but half the
        # thickness (0.03) is more than that, and the faces go through the wall
        assert worst_mid >= dmin * (1 - 1e-3)
        assert worst < -0.01, worst


@needs_ipctk
@pytest.mark.parametrize("collisions", [True, False])
def test_curling_sheet_rolling_past_a_full_turn(collisions):
    # gain 0.3 rolls the free half about 2 turns in 15 s (10 x 10 squares, dt 0.02)
    extra = {"collisions": CollisionConfig()} if collisions else {}
    scene = curling_sheet(n=10, gain=0.3, dt=0.02, end_time=15.0, **extra)
    probe = Contact(scene.state.triangles, scene.state.n_nodes, CollisionConfig(), scene.thickness)
    pinned = scene.state.pinned
    start = scene.state.rest[:, pinned].copy()
    crossed, closest = False, np.inf
    for k in range(750):
        scene.step()
        if k % 10 == 9:
            s = scene.state
            mid = 0.5 * (s.rest[0] + s.rest[1])
            crossed |= probe.has_intersections(mid)
            closest = min(closest, probe.minimum_distance(mid))
    if collisions:
        # never through itself, layers never closer than one thickness (0.01)
        assert not crossed
        assert closest >= 0.01 * (1 - 1e-3), closest
        assert closest < 0.015                      # and they did touch (within the barrier zone)
        assert np.array_equal(scene.state.rest[:, pinned], start)
    else:
        assert crossed                              # negative control: it passes through itself


def _thick_roll(surface, stop_when_crossed=False):
    """A 16 x 16 curling sheet twice the case's thickness (0.02) rolling two turns
    with contact on ``surface``: (scene, closest distance of the mid-surfaces,
    whether the solids' boundaries ever intersected, mid-surface probe), probed
    every 10 steps.  The smallest altitude 0.044 caps a mid-surface distance at
    0.0088 < thickness, so "auto" takes the front and back faces (gain 0.6: the
    case's curvature at twice its thickness)."""
    scene = curling_sheet(n=16, gain=0.6, thickness=0.02, dt=0.02, end_time=15.0,
                          collisions=CollisionConfig(surface=surface))
    # independent probes: mid-surfaces of two layers closer than the thickness
    # mean overlapping solids; the faces surface tests the solids' boundaries
    n, tri = scene.state.n_nodes, scene.state.triangles
    mid_probe = Contact(tri, n, CollisionConfig(), scene.thickness)
    face_probe = Contact(tri, n, CollisionConfig(surface="faces"), 1e-4)
    closest, solids_cross = np.inf, False
    for k in range(750):
        scene.step()
        if k % 10 == 9:
            rest = scene.state.rest
            closest = min(closest, mid_probe.minimum_distance(rest))
            solids_cross |= face_probe.has_intersections(rest)
            if stop_when_crossed and solids_cross:
                break
    return scene, closest, solids_cross, mid_probe


@needs_ipctk
@pytest.mark.parametrize("surface", ["auto", "mid"])
def test_thick_layers_of_a_rolling_sheet_do_not_overlap_as_solids(surface):
    scene, closest, solids_cross, mid_probe = _thick_roll(surface, stop_when_crossed=surface == "mid")
    assert scene.contact_surface == ("faces" if surface == "auto" else "mid")
    assert not mid_probe.has_intersections(scene.state.rest)
    if surface == "auto":
        assert sum(1 for r in scene.contact_reports if r.pairs) > 200     # rolled onto itself
        assert not solids_cross
        # layers apart by at least a thickness (measured 0.0242)
        assert scene.thickness <= closest < 1.5 * scene.thickness, closest
    else:
        # negative control: the capped mid-surface distance 0.0088 lets the solids
        # overlap (measured: mid-surfaces 0.0108 apart)
        assert solids_cross
        assert closest < scene.thickness


@needs_ipctk
@pytest.mark.parametrize("floor", [True, False])
def test_the_pressing_force_floor_keeps_contact_steps_whole(floor, monkeypatch):
    # 20 x 20 curling sheet, contact on its faces.  Without the floor (IPC's
    # gradient balance at the current distances alone) a pair that comes close
    # gets a steep barrier, hence a small stiffness, and stays stuck at
    # min_distance while the CCD cuts step after step short
    if not floor:
        monkeypatch.setattr(Contact, "_reference_gradient", lambda self: np.inf)
    scene = curling_sheet(n=20, gain=0.3, dt=0.02, end_time=15.0, collisions=CollisionConfig())
    assert scene.contact_surface == "faces"
    for _ in range(750):
        scene.step()
    reports = scene.contact_reports
    shortened = sum(r.step_fraction < 1 for r in reports)
    assert sum(1 for r in reports if r.pairs) > 200
    if floor:
        assert shortened <= 2, shortened                     # measured: 0
    else:
        assert shortened >= 30, shortened                    # negative control


@needs_ipctk
def test_contact_run_resumes_bit_identically(tmp_path):
    full, _ = _confined(end_time=3.0)
    whole = run(full, tmp_path / "full", progress=False)
    assert any(r.pairs for r in full.contact_reports)
    part, _ = _confined(end_time=3.0)
    run(part, tmp_path / "part", end_time=2.5, progress=False)      # checkpoint at step 200
    resumed, _ = _confined(end_time=3.0)
    summary = run(resumed, tmp_path / "part", resume=True, progress=False)
    for key, value in full.state.to_arrays()[0].items():
        assert np.array_equal(getattr(resumed.state, key), value), key
    assert summary["contact"]["steps_with_contact"] > 0
    # the checkpoint carries the contact reports: the totals are the whole run's
    assert summary["contact"] == whole["contact"]


def test_collision_config_is_checked():
    with pytest.raises(ValueError, match="min_distance"):
        CollisionConfig(min_distance=-1.0)
    with pytest.raises(ValueError, match="obstacles\\[0\\]"):
        CollisionConfig(obstacles=((np.zeros((3, 2)), np.array([[0, 1, 2]])),))
    with pytest.raises(ValueError, match="world has its own solve"):
        SceneConfig(collisions=CollisionConfig(), gravity=(0, 0, -9.81))
    # text, bool, inf and fractional counts (before: a numpy TypeError, an OverflowError,
    # or accepted), and float obstacle triangles (before: cut to [0, 1, 1])
    for bad, name in (({"min_distance": "0.01"}, "min_distance"), ({"stiffness": True}, "stiffness"),
                      ({"ccd_tolerance": np.inf}, "ccd_tolerance"),
                      ({"ccd_max_iterations": np.inf}, "ccd_max_iterations"),
                      ({"ccd_max_iterations": 0.5}, "ccd_max_iterations"),
                      ({"iterations": True}, "iterations"),
                      ({"obstacles": ((np.eye(3), np.array([[0, 1, 1.7]])),)}, "obstacles\\[0\\].*integer")):
        with pytest.raises(ValueError, match=name):
            CollisionConfig(**bad)


@needs_ipctk
def test_a_state_already_too_close_is_reported():
    # a sheet 0.01 below a fixed plate, with min_distance 0.02: the barrier is undefined
    # there, so the scene is refused when it is built, naming the obstacle
    p, t = mesh.rectangle(2, 2)
    plate = (p + [0, 0, 0.01], t)
    shell = Shell.from_surface(p, t, 0.02)
    config = SceneConfig(collisions=CollisionConfig(obstacles=(plate,)))
    with pytest.raises(ValueError, match=r"at the start the sheet's mid-surface and obstacle 0 are 0.01 "
                                         r"apart, not farther than min_distance = 0.02.*move the obstacle"):
        Scene(shell, LinearElastic(1e4, 0.3), [Species("g", 0.0)], config=config)
    # the contact pass itself says the same (a state brought there in a run)
    contact = Contact(t, len(p), config.collisions, 0.02)
    with pytest.raises(ContactError, match=r"obstacle 0 are 0.01 apart"):
        contact.linearise(p)
    # and two elements of the sheet: a sheet folded onto itself 0.01 apart
    fold = np.vstack([p, p + [0, 0, 0.01]])
    two = Contact(np.vstack([t, t[:, ::-1] + len(p)]), len(fold), CollisionConfig(min_distance=0.02), 0.02)
    assert two.closest_pair(fold) == (pytest.approx(0.01), None)
    with pytest.raises(ContactError, match=r"two elements of the sheet's mid-surface are 0.01 apart"):
        two.linearise(fold)


@needs_ipctk
def test_obstacles_never_collide_with_each_other():
    # only pairs with a sheet vertex count: a plate given as a triangle soup (no shared
    # vertices: its triangles touch each other), a floor and a wall meeting at an edge,
    # and a thin two-layer obstacle, all far from the sheet, are no contact at all
    p, t = mesh.rectangle(2, 2)
    plate, pt = mesh.rectangle(2, 2)
    far = plate + [0, 0, 5.0]
    soup = (far[pt].reshape(-1, 3), np.arange(3 * len(pt)).reshape(-1, 3))
    thin = (np.vstack([far, far + [0, 0, 0.025]]), np.vstack([pt, pt[:, ::-1] + len(far)]))
    floor = (plate * 4 + [0, 0, -1.0], pt)
    q = plate * 4
    wall = (np.c_[np.full(len(q), 2.0), q[:, 1], q[:, 0] + 1.0], pt)     # x = 2, meets the floor
    for obstacles in ((soup,), (thin,), (floor, wall)):
        scene = Scene(Shell.from_surface(p, t, 0.02), LinearElastic(1e4, 0.3), [Species("g", 0.0)],
                      config=SceneConfig(collisions=CollisionConfig(obstacles=obstacles)))
        scene.step()
        assert scene.contact_reports[-1].pairs == 0
        assert scene.contact_reports[-1].min_distance == np.inf


@needs_ipctk
def test_a_faces_barrier_reaching_across_the_sheet_is_refused():
    # with min_distance + activation above the thickness the front and back of one
    # element are a barrier pair: they would repel each other for ever
    p, t = mesh.rectangle(4, 4)
    shell = Shell.from_surface(p, t, 0.02)
    build = lambda d: Scene(shell, LinearElastic(1e4, 0.3), [Species("g", 0.0)],
                            config=SceneConfig(collisions=CollisionConfig(min_distance=d, surface="faces")))
    with pytest.raises(ValueError, match=r"min_distance \+ activation \(0.015 \+ 0.0075 m\) must stay "
                                         r"below the sheet's thickness \(0.02 m"):
        build(0.015)
    scene = build(0.005)                       # 0.0075 < 0.02
    scene.step()
    assert scene.contact_reports[-1].pairs == 0


def test_incisions_and_collisions_are_refused_together():
    p, t = mesh.rectangle(2, 2)
    with pytest.raises(ValueError, match="incisions cannot have collisions"):
        Scene(Shell.from_surface(p, t, 0.02), LinearElastic(1e4, 0.3), [Species("g", 0.0)],
              config=SceneConfig(collisions=CollisionConfig()), incisions=[Incision(1.0)])


@needs_ipctk
def test_a_remesh_that_would_bring_layers_too_close_is_undone():
    from skfgrow.remesh import MeshFields
    scene = curling_sheet(n=4, contact=True)
    dmin = scene._contact.dmin
    p, t = mesh.rectangle(2, 2)
    # two parallel layers (as a remesh might leave touching layers), apart by gap
    def layers(gap):
        pts = np.vstack([p, p + [0, 0, gap]])
        tri = np.vstack([t, t + len(p)])
        v = {"rest_front": pts + [0, 0, 1e-4], "rest_back": pts - [0, 0, 1e-4], "origin": pts}
        return MeshFields(tri, v, {}, {})
    assert scene._remesh_keeps_contact(layers(3 * dmin))
    assert not scene._remesh_keeps_contact(layers(0.5 * dmin))


def _sheet_under_a_plate():
    # a flat 8 x 8 sheet, its half x < 0 under a fixed plate 0.012 above it
    # (within reach of min_distance 0.01 + activation 0.005); size_max 0.08
    # below the edges (0.125) asks for splits everywhere
    p, t = mesh.rectangle(8, 8, pattern="alternate")
    plate, pt = mesh.rectangle(4, 8, 0.5, 1.0)
    cfg = SceneConfig(dt=0.01, end_time=1.0,
                      collisions=CollisionConfig(min_distance=0.01,
                                                 obstacles=((plate + [-0.25, 0, 0.012], pt),)),
                      remesh=RemeshConfig(size_min=0.05, size_max=0.08))
    return Scene(Shell.from_surface(p, t, 0.002), LinearElastic(1e4, 0.3, density=100.0),
                 [Species("g", 0.0)], config=cfg)


@needs_ipctk
def test_a_remesh_too_close_to_contact_is_redone_with_the_contact_zone_held(monkeypatch):
    from skfgrow.scene import Scene as SceneClass
    # Stand-in for a remesh that brings layers too close: one that puts a new
    # vertex under the plate (x < -0.15) fails the check.  The scene then holds
    # the faces around the pairs within reach; away from the plate the sheet refines.
    def keeps(self, new):
        old = {tuple(r) for r in self.state.rest[0]}
        pts = new.vertex["rest_front"]
        return all(tuple(r) in old for r in pts[pts[:, 0] < -0.15])
    monkeypatch.setattr(SceneClass, "_remesh_keeps_contact", keeps)
    scene = _sheet_under_a_plate()
    before = scene.state.copy()
    zone = scene._contact_zone(scene.state)
    x = before.rest[0][:, 0]
    assert zone[x < -0.01].all() and not zone[x > 0.3].any()
    held = zone[before.triangles].all(axis=1)
    scene.step()
    assert scene.remesh_held == 1 and scene.remesh_rejected == 0
    s = scene.state
    assert s.n_elements > 2 * before.n_elements                 # the free half refined
    # every held face is still there, same vertices (positions moved by the step only)
    faces = {tuple(f) for f in np.sort(s.triangles, axis=1)}
    assert all(tuple(f) in faces for f in np.sort(before.triangles[held], axis=1))
    assert not np.any(s.rest[0][before.n_nodes:, 0] < -0.15)    # no new vertex under the plate
    # negative control: with an empty zone the retry changes the same faces and is undone
    monkeypatch.setattr(SceneClass, "_contact_zone", lambda self, state: np.zeros(state.n_nodes, bool))
    scene = _sheet_under_a_plate()
    scene.step()
    assert scene.remesh_rejected == 1 and scene.remesh_held == 0
    assert scene.state.n_elements == before.n_elements


@needs_ipctk
def test_default_distance_keeps_material_neighbours_out_of_the_barrier():
    # a smooth closed sphere has no contact; a barrier zone reaching past the
    # element altitude would make neighbouring (non-adjacent) elements repel
    p, t = mesh.icosphere(0.5, 3)
    shell = Shell.from_surface(p, t, 0.1)
    scene = Scene(shell, LinearElastic(1e5, 0.33), [Species("g", 0.0)],
                  config=SceneConfig(collisions=CollisionConfig()))
    mid = 0.5 * (scene.state.rest[0] + scene.state.rest[1])
    # thickness 0.1 > 0.2 altitude: the contact acts on the front and back faces,
    # at a distance capped by the element size; neither material neighbours nor
    # the front and back of one element (0.1 apart) are in the barrier zone
    assert scene.contact_surface == "faces"
    assert scene.contact_distance == pytest.approx(0.2 * 0.0559, rel=1e-2)
    assert scene._contact.linearise(scene.state.rest)[2] == 0
    with pytest.raises(ValueError, match=r"faces surface\): positions must be \(2, n, 3\)"):
        scene._contact.linearise(mid)
    # negative controls: non-adjacent elements of this mesh are one altitude (0.056)
    # apart; a contact distance of 0.04 puts hundreds of neighbour pairs of the smooth
    # sphere in the barrier (measured: 960), and one above the altitude cannot start
    assert Contact(t, len(p), CollisionConfig(min_distance=0.04), 0.04).linearise(mid)[2] > 100
    with pytest.raises(Exception, match="not farther than min_distance"):
        Contact(t, len(p), CollisionConfig(min_distance=0.06), 0.06).linearise(mid)


def test_a_contact_scene_without_the_ipc_toolkit_says_what_to_install(monkeypatch):
    # None in sys.modules makes "import ipctk" raise ImportError, as on a machine without it
    monkeypatch.setitem(sys.modules, "ipctk", None)
    p, t = mesh.rectangle(2, 2)
    plate = (p + [0, 0, 0.5], t)
    with pytest.raises(ImportError, match=r"collision handling needs the IPC Toolkit: pip install ipctk"):
        scene = Scene(Shell.from_surface(p, t, 0.02), LinearElastic(1e4, 0.3), [Species("g", 0.0)],
                      config=SceneConfig(collisions=CollisionConfig(obstacles=(plate,))))
        scene.step()
