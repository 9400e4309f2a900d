"""Adaptive remeshing (thesis 3.8.2-3.8.3): validity, flips, strain awareness, conservation.

Oracles: the Delaunay empty-circle criterion (opposite angles sum <= pi), exact
geometric invariants of midpoint bisection (areas, P1 integrals), mirror
symmetry, and the sizing field of the analysis itself.
"""

import copy
from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import cKDTree

from skfgrow import mesh as M
from skfgrow.remesh import MeshFields, RemeshConfig, analyse, remesh
from skfgrow.remesh.operations import metric_quality
from skfgrow.remesh.transfer import INPLANE_POINTS

THICK = 0.01


# ------------------------------------------------------------------ helpers

def make_fields(p, t, world=None, strain=None, seed=None, morphogen=None, flags=None):
    """Fields of a sheet; ``strain(c)`` gives an isotropic in-plane plastic strain at points c."""
    world = p.copy() if world is None else world
    nr = M.vertex_normals(p, t)
    nw = M.vertex_normals(world, t)
    m = len(t)
    pl = np.zeros((m, 9, 3, 3))
    if strain is not None:
        # value at each in-plane integration point (on the mid-surface)
        xi, eta = INPLANE_POINTS[:, 0], INPLANE_POINTS[:, 1]
        N = np.stack([1 - xi - eta, xi, eta], axis=1)
        q = np.einsum("pa,fac->fpc", N, p[t])                   # (m, 3, 3)
        e = strain(q.reshape(-1, 3)).reshape(m, 3)
        e = np.tile(e, (1, 3))                                  # levels share it
        pl[:, :, 0, 0] = e
        pl[:, :, 1, 1] = e
    if seed is not None:
        pl += 0.01 * np.random.default_rng(seed).normal(size=pl.shape)
    vertex = {"rest_front": p, "rest_back": p - THICK * nr,
              "world_front": world, "world_back": world - THICK * nw,
              "velocity_front": np.zeros_like(p)}
    vertex["morphogen"] = (np.c_[1.0 + p[:, 0] ** 2, 0.5 + 0.3 * p[:, 1]]
                           if morphogen is None else morphogen)
    return MeshFields(t, vertex, {} if flags is None else flags, {"plastic": pl})


def sheet(n=10, pattern="crossed", perturb=0.0, seed=0, lx=1.0, ly=1.0):
    p, t = M.rectangle(n, n, lx, ly, pattern=pattern)
    if perturb:
        p = M.perturb(p, t, perturb, seed=seed)
    return p, t


def gauss(amp=50.0, width=0.1, centre=(0.0, 0.0)):
    c = np.asarray(centre)
    return lambda q: amp * np.exp(-np.sum((q[:, :2] - c) ** 2, axis=1) / (2 * width ** 2))


def disk_step(amp=30.0, radius=0.15):
    return lambda q: amp * (np.linalg.norm(q[:, :2], axis=1) < radius)


def all_edges(t):
    return M.edges(t)[0]


def boundary_segments(p, t):
    be = M.boundary_edges(t)
    return p[be[:, 0]], p[be[:, 1]]


def distance_to_segments(x, a, b):
    """Distance (r,) from points x (r, 3) to the nearest segment [a_k, b_k]."""
    ab = b - a
    out = np.full(len(x), np.inf)
    for k in range(0, len(a), 256):
        A, AB = a[k:k + 256], ab[k:k + 256]
        s = np.clip(np.einsum("rkc,kc->rk", x[:, None] - A[None], AB) / np.sum(AB * AB, 1), 0, 1)
        d = np.linalg.norm(x[:, None] - (A[None] + s[..., None] * AB[None]), axis=2)
        out = np.minimum(out, d.min(axis=1))
    return out


def corners(p, t, angle):
    """Boundary vertices turning by more than ``angle`` (independent re-implementation)."""
    be = M.boundary_edges(t)
    nxt = dict(zip(be[:, 0], be[:, 1]))
    prv = dict(zip(be[:, 1], be[:, 0]))
    out = []
    for v in nxt:
        d1 = p[v] - p[prv[v]]
        d2 = p[nxt[v]] - p[v]
        cosang = d1 @ d2 / np.linalg.norm(d1) / np.linalg.norm(d2)
        if np.arccos(np.clip(cosang, -1, 1)) > angle + 1e-9:     # clear corners only
            out.append(v)
    return np.array(out, dtype=int)


def check_valid(old, new, rep, cfg, normal_of=None, refine_only=False):
    """The 'after every remesh' list of the issue, with numbers."""
    X, W, t = new.vertex["rest_front"], new.vertex["world_front"], new.triangles
    M.validate_surface(X, t, name="rest")
    M.validate_surface(W, t, name="world")
    created = rep.face_origin < 0
    # no inverted face, in rest and world space: compare with the surface normal
    # of the old mesh at the nearest old face centroid (rest space lookup)
    Xo, Wo, to = old.vertex["rest_front"], old.vertex["world_front"], old.triangles
    _, near = cKDTree(Xo[to].mean(1)).query(X[t].mean(1))
    for P, Po in ((X, Xo), (W, Wo)):
        nn = M.triangle_normals(P, t)
        no = M.triangle_normals(Po, to)[near]
        assert np.min(np.sum(nn * no, axis=1)) > 0.0
        assert M.triangle_areas(P, t)[created].min() >= cfg.area_min
    # boundary vertices on the old boundary polyline; old corners still present
    if len(M.boundary_edges(to)):
        a, b = boundary_segments(Xo, to)
        bv = np.flatnonzero(M.boundary_vertices(t, len(X)))
        assert distance_to_segments(X[bv], a, b).max() <= 1e-12
        old_corners = corners(Xo, to, cfg.corner_angle)
        assert np.isin(old_corners, rep.vertex_origin).all()
    # unchanged vertices did not move (rest and world), bit for bit
    keep = rep.vertex_origin >= 0
    for name in ("rest_front", "rest_back", "world_front", "world_back"):
        assert np.array_equal(new.vertex[name][keep], old.vertex[name][rep.vertex_origin[keep]])
    # shape of the faces the remesher created, in the metric of the new analysis
    sz = analyse(new, cfg)
    T = sz.vertex_tensor
    q = metric_quality(X[t[:, 0]], X[t[:, 1]], X[t[:, 2]], T[t].mean(axis=1))
    assert q[created].min() >= cfg.aspect_min
    if refine_only:
        assert sz.edge_sizes(X, all_edges(t)).max() <= 1.0 + 1e-9   # split threshold slack
    return sz


def test_midpoint_collapses_keep_a_kinked_boundary():
    # a bottom edge of two straight pieces meeting at a 9 degree kink (below
    # corner_angle, so the kink may go): once a collapse removed it, its neighbours'
    # "straight" flags were stale and a later midpoint merge of the same round cut
    # the chord, a new vertex 6.0e-3 off the input polyline (a review's case)
    n = 20
    p, t = M.rectangle(n, n, pattern="alternate")
    p = M.perturb(p, t, 0.1 / n, seed=1)
    p[:, 1] += 0.08 * np.abs(p[:, 0] - 0.2) * (0.5 - p[:, 1])
    f = make_fields(p, t)
    cfg = RemeshConfig(size_min=0.05, size_max=0.6, collapse="midpoint", refine_angle=None)
    new, rep = remesh(f, cfg)
    assert rep.collapses > 100
    a, b = boundary_segments(p, t)
    bv = np.flatnonzero(M.boundary_vertices(new.triangles, len(new.vertex["rest_front"])))
    assert distance_to_segments(new.vertex["rest_front"][bv], a, b).max() <= 1e-12
    assert (rep.vertex_origin[bv] < 0).any()          # merged boundary vertices among them


def lumped_total(f, key="morphogen"):
    X, t = f.vertex["rest_front"], f.triangles
    A = M.triangle_areas(X, t)
    mass = np.bincount(t.ravel(), weights=np.repeat(A / 3.0, 3), minlength=len(X))
    return mass @ f.vertex[key]


def plastic_total(f):
    A = M.triangle_areas(f.vertex["rest_front"], f.triangles)
    pl = f.face_points["plastic"].reshape(len(A), 3, 3, 3, 3).mean(axis=2)   # level means
    return np.einsum("f,flij->lij", A, pl)


CFG = dict(size_min=0.02, size_max=0.15)


# ----------------------------------------------------------- validity

SCENARIOS = {
    # structured, refinement around a central Gaussian strain
    "crossed_gauss": lambda: (make_fields(*sheet(10, "crossed"), strain=gauss()), CFG, True),
    # structured, step of strain (abrupt sizing jump)
    "alternate_step": lambda: (make_fields(*sheet(10, "alternate"), strain=disk_step()), CFG, True),
    # seeded random mesh, off-centre strain, world bent and stretched
    "random_bent": lambda: (lambda p, t: (make_fields(
        p, t, world=np.c_[1.05 * p[:, 0], p[:, 1], 0.1 * np.sin(2 * p[:, 0])],
        strain=gauss(40.0, 0.12, (0.2, -0.1)), seed=1), CFG, False))(*sheet(12, "right", 0.025, 4)),
    # seeded random fine mesh, no strain: coarsening only
    "random_coarsen": lambda: (make_fields(*sheet(24, "alternate", 0.01, 2)),
                               dict(size_min=0.02, size_max=0.1), False),
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("collapse", ["endpoint", "midpoint"])
def test_remesh_output_is_valid(name, collapse):
    old, kw, refine_only = SCENARIOS[name]()
    cfg = RemeshConfig(collapse=collapse, **kw)
    before = copy.deepcopy(old)
    new, rep = remesh(old, cfg)
    assert rep.changed and (rep.splits + rep.collapses) > 0
    check_valid(old, new, rep, cfg, refine_only=refine_only)
    # the input was not modified
    for k in old.vertex:
        assert np.array_equal(old.vertex[k], before.vertex[k])
    assert np.array_equal(old.triangles, before.triangles)
    assert np.array_equal(old.face_points["plastic"], before.face_points["plastic"])
    # idempotent: a second call with the unchanged state changes nothing
    again, rep2 = remesh(new, cfg)
    assert not rep2.changed and rep2.converged and rep2.passes == 1
    assert rep.converged                     # the first call reached that fixed point
    assert rep2.splits == rep2.flips == rep2.collapses == 0
    assert np.array_equal(again.triangles, new.triangles)
    assert np.array_equal(again.vertex["rest_front"], new.vertex["rest_front"])


@pytest.mark.parametrize("collapse", ["endpoint", "midpoint"])
def test_curved_boundary_of_disk(collapse):
    # Fine disk (2400 faces, 120-gon boundary) coarsened to size_max 0.12 except
    # near a strain blob at the rim: boundary vertices stay on the input polygon,
    # corners (none here: the 120-gon turns by 3 deg < 10 deg) aside.
    p, t = M.disk(0.5, 20)
    f = make_fields(p, t, strain=gauss(40.0, 0.08, (0.35, 0.0)))
    cfg = RemeshConfig(size_min=0.02, size_max=0.12, collapse=collapse)
    new, rep = remesh(f, cfg)
    assert rep.collapses > 500 and rep.splits > 0
    assert M.boundary_vertices(new.triangles).sum() < M.boundary_vertices(t).sum()
    check_valid(f, new, rep, cfg)
    assert len(M.boundary_loops(new.triangles)) == 1


def test_closed_curved_surface():
    # Icosphere radius 0.5 (320 faces, edge ~0.14) with an isotropic plastic
    # strain 10 I (target edge 0.1) on one hemisphere: refines there,
    # coarsens nothing below, stays closed (Euler characteristic 2) and
    # outward oriented; idempotent.
    p, t = M.icosphere(0.5, 2)
    f = make_fields(p, t)
    c = p[t].mean(1)
    f.face_points["plastic"][c[:, 2] > 0] = 10.0 * np.eye(3)
    cfg = RemeshConfig(size_min=0.02, size_max=0.2, refine_angle=None)
    new, rep = remesh(f, cfg)
    assert rep.splits > 100
    check_valid(f, new, rep, cfg)
    X = new.vertex["rest_front"]
    C = X[new.triangles].mean(1)
    assert np.all(np.sum(M.triangle_normals(X, new.triangles) * C, axis=1) > 0)
    assert M.euler_characteristic(new.triangles) == 2
    up = face_density(new, lambda c: c[:, 2] > 0.1)
    down = face_density(new, lambda c: c[:, 2] < -0.1)
    assert up / down > 1.5
    assert not remesh(new, cfg)[1].changed


def test_curvature_refines_sphere_to_target_and_stops():
    # Icosphere radius R = 0.5 (320 faces, edges ~0.14 = 0.28 R): the curvature
    # metric |grad n|^2 / dn^2 = 1 / (R dn)^2 asks for edges dn R = 0.1, so the
    # sphere refines once (LEPP: 320 -> 1280) and then stays put: repeated
    # calls change nothing (no runaway from the faceted chord midpoints; flips
    # of non-planar quads, which would turn ridges into valleys, are refused).
    p, t = M.icosphere(0.5, 2)
    f = make_fields(p, t)
    cfg = RemeshConfig(size_min=0.02, size_max=1.0, refine_plastic=None)
    new, rep = remesh(f, cfg)
    assert 2.5 * f.n_faces <= new.n_faces <= 5 * f.n_faces
    check_valid(f, new, rep, cfg)
    assert M.euler_characteristic(new.triangles) == 2
    g = new
    for _ in range(5):
        g, r = remesh(g, cfg)
        assert not r.changed


def test_curvature_refines_a_bent_sheet_where_it_bends():
    # Flat rest sheet, world bent onto a cylinder of radius 0.25 for x > 0
    # only (flat for x < 0): the world-normal curvature metric (dn = 0.2,
    # target edge dn * R = 0.05) refines the bent half and leaves the flat
    # half alone; idempotent.
    p, t = sheet(12, "alternate")
    R = 0.25
    x = np.maximum(p[:, 0], 0.0)
    world = np.c_[np.where(p[:, 0] > 0, R * np.sin(x / R), p[:, 0]), p[:, 1],
                  np.where(p[:, 0] > 0, R * (np.cos(x / R) - 1.0), 0.0)]
    f = make_fields(p, t, world=world)
    cfg = RemeshConfig(size_min=0.02, size_max=0.15, refine_plastic=None)
    new, rep = remesh(f, cfg)
    assert rep.splits > 50
    check_valid(f, new, rep, cfg)
    bent = face_density(new, lambda c: c[:, 0] > 0.1)
    flat = face_density(new, lambda c: c[:, 0] < -0.1)
    assert bent / flat > 1.8
    assert bent >= 2.0 * face_density(f, lambda c: c[:, 0] > 0.1)
    assert not remesh(new, cfg)[1].changed


def test_no_oscillation_over_100_calls():
    # Static state (random mesh, off-centre strain, IDW transfer): the mesh
    # must reach a fixed point; after it every call reports changed=False.
    f, kw, _ = SCENARIOS["random_bent"]()
    cfg = RemeshConfig(**kw)
    changed = []
    for _ in range(100):
        f, rep = remesh(f, cfg)
        changed.append(rep.changed)
    first_static = changed.index(False)
    assert first_static <= 3
    assert not any(changed[first_static:])


def test_flags_and_corners_are_never_removed_and_midpoints_inherit_flags():
    # Coarsening a fine sheet with pinned vertices (edge y = -0.5 and a
    # scattered interior set) and a 'source' region x < 0.
    p, t = sheet(20, "alternate", 0.005, 3)
    rng = np.random.default_rng(0)
    pinned = (np.abs(p[:, 1] + 0.5) < 1e-12) | (rng.random(len(p)) < 0.05)
    source = p[:, 0] < 0
    f = make_fields(p, t, strain=gauss(40, 0.1), flags={"pinned": pinned, "source": source})
    cfg = RemeshConfig(size_min=0.02, size_max=0.15)
    new, rep = remesh(f, cfg)
    assert rep.collapses > 0 and rep.splits > 0
    check_valid(f, new, rep, cfg)
    assert np.isin(np.flatnonzero(pinned), rep.vertex_origin).all()
    assert np.isin(np.flatnonzero(source), rep.vertex_origin).all()
    kept = rep.vertex_origin >= 0
    assert np.array_equal(new.flags["pinned"][kept], pinned[rep.vertex_origin[kept]])
    # new midpoints: flagged iff both parents were. Edges are <= size_max, so a
    # new vertex farther than size_max from x = 0 has both parents on its side.
    x = new.vertex["rest_front"][:, 0]
    fresh = ~kept
    assert np.all(new.flags["source"][fresh & (x < -0.15)])
    assert not np.any(new.flags["source"][fresh & (x > 0)])
    # a midpoint of the pinned edge y = -0.5 joins two pinned vertices
    on_edge = np.abs(new.vertex["rest_front"][:, 1] + 0.5) < 1e-12
    assert np.all(new.flags["pinned"][fresh & on_edge])


def test_held_faces_come_out_exactly_as_they_went_in():
    # A strain bump that refines the centre and a sheared (non-Delaunay) grid
    # that flips everywhere; the faces of the disk r < 0.2 are held (all their
    # vertices flagged "hold"): each comes out bit for bit, the rest is remeshed.
    p, t = sheet(16, "right")
    p[:, 0] += 0.3 * p[:, 1]
    centre = np.linalg.norm(p[:, :2], axis=1) < 0.2
    held = centre[t].all(axis=1)
    assert held.sum() >= 10
    for hold in (False, True):
        flags = {"hold": centre} if hold else {}
        f = make_fields(p, t, strain=gauss(400, 0.15), flags=flags)
        cfg = RemeshConfig(size_min=0.01, size_max=0.2)
        new, rep = remesh(f, cfg)
        check_valid(f, new, rep, cfg)
        assert rep.splits > 0 and rep.flips > 0, rep
        kept = rep.face_origin[rep.face_origin >= 0]
        if hold:
            assert np.isin(np.flatnonzero(held), kept).all()
            k = np.flatnonzero(np.isin(rep.face_origin, np.flatnonzero(held)))
            for name in ("rest_front", "world_back"):
                assert np.array_equal(new.vertex[name][new.triangles[k]],
                                      f.vertex[name][t[rep.face_origin[k]]])
            assert np.array_equal(new.face_points["plastic"][k], f.face_points["plastic"][rep.face_origin[k]])
        else:
            # negative control: without the hold the bump refines those faces
            assert np.isin(np.flatnonzero(held), kept).sum() < 0.2 * held.sum()


# ------------------------------------------------------------------ flips

def delaunay_excess(p, t):
    """max over interior edges of (alpha + beta - pi), the opposite angles (radians)."""
    e, te = M.edges(t)
    et = M.edge_triangles(t)
    inner = et[:, 1] >= 0
    worst = -np.inf
    for k in np.flatnonzero(inner):
        a, b = e[k]
        tot = 0.0
        for f in et[k]:
            o = [v for v in t[f] if v != a and v != b][0]
            u, v = p[a] - p[o], p[b] - p[o]
            tot += np.arccos(np.clip(u @ v / np.linalg.norm(u) / np.linalg.norm(v), -1, 1))
        worst = max(worst, tot - np.pi)
    return worst


def test_flips_repair_sheared_grid_exactly_once_per_cell():
    # 'right' grid sheared by x += 0.6 y: every cell's diagonal is its long
    # one (|(1.6, 1)| h vs |(-0.4, 1)| h) and the angles opposite it sum to
    # more than pi. A uniform metric must flip exactly the n*n diagonals,
    # after which all triangles are acute, i.e. Delaunay (criterion <= 0).
    n = 8
    p, t = M.rectangle(n, n, pattern="right")
    p[:, 0] += 0.6 * p[:, 1]
    f = make_fields(p, t)
    assert delaunay_excess(p, t) > 0.5
    cfg = RemeshConfig(size_min=1.0, size_max=1.0, split=False, collapse="none",
                       refine_angle=None)
    new, rep = remesh(f, cfg)
    assert rep.flips == n * n
    assert delaunay_excess(new.vertex["rest_front"], new.triangles) <= 0.0
    M.validate_surface(new.vertex["rest_front"], new.triangles)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_flips_keep_the_integral_of_the_fields_named_in_keep_integral(seed):
    # A flip keeps the vertex values and re-triangulates its quad: a field linear
    # across the quad keeps its P1 integral exactly, a step or a narrow bump does
    # not.  With keep_integral a flip may change no component's integral by more
    # than keep_integral_tolerance x its quad's area x the component's largest
    # magnitude, so the total changes by at most that sum over the flips made.
    # Oracle: the lumped total (= the P1 integral) computed from the triangles.
    p, t = sheet(12, "alternate", 0.035, seed)
    linear = 2.0 + p[:, 0] - 3.0 * p[:, 1]
    step = (p[:, 0] > 0.3 * p[:, 1] + 0.05).astype(float)
    bump = np.exp(-np.sum((p[:, :2] - [0.1, 0.05]) ** 2, axis=1) / 0.1 ** 2)
    f = make_fields(p, t, morphogen=np.c_[linear, step, bump])
    cfg = RemeshConfig(size_min=1.0, size_max=1.0, split=False, collapse="none", refine_angle=None)
    assert cfg.keep_integral == ("morphogen",)                 # the default
    kept, rep_kept = remesh(f, cfg)
    free, rep_free = remesh(f, replace(cfg, keep_integral=()))
    before = lumped_total(f)
    change_free = np.abs(lumped_total(free) - before) / before
    change_kept = np.abs(lumped_total(kept) - before) / before
    # negative control (measured: the step and the bump move by 0.07-0.8 % and
    # 0.5-2.1 %; the linear field to rounding)
    assert rep_free.flips > 60 and change_free[0] < 1e-12
    assert change_free[1:].max() > 4e-3, change_free
    # with the guard: fewer flips (57-60), the bound holds, the linear field is exact
    assert 0 < rep_kept.flips < rep_free.flips and change_kept[0] < 1e-12
    quad = 2.0 * M.triangle_areas(p, t).max() * 1.5        # a flipped quad's area, with slack
    bound = 0.01 * quad * rep_kept.flips * np.abs(f.vertex["morphogen"]).max(axis=0)
    assert np.all(np.abs(lumped_total(kept) - before) <= bound)
    assert change_kept[1:].max() < 0.25 * change_free[1:].max(), (change_kept, change_free)
    # and all flips of the call together change each integral by at most
    # keep_integral_budget x the integral of |u| (here u >= 0): a budget that
    # binds refuses flips (measured: 15-27 of 57-60 at 1e-4), one that does
    # not changes nothing (the default 0.01 here)
    assert np.all(change_kept <= cfg.keep_integral_budget)
    unbudgeted, _ = remesh(f, replace(cfg, keep_integral_budget=None))
    assert np.array_equal(unbudgeted.triangles, kept.triangles)
    tight, rep_tight = remesh(f, replace(cfg, keep_integral_budget=1e-4))
    assert np.all(np.abs(lumped_total(tight) - before) <= 1e-4 * before + 1e-14)
    assert rep_tight.rejected["integral_budget"] > 0
    # a name that is not a vertex field changes nothing
    other, rep_other = remesh(f, replace(cfg, keep_integral=("absent",)))
    assert rep_other.flips == rep_free.flips and np.array_equal(other.triangles, free.triangles)
    with pytest.raises(ValueError, match="keep_integral"):
        RemeshConfig(size_min=0.1, size_max=0.2, keep_integral="morphogen")
    for bad in (-0.01, float("nan")):
        with pytest.raises(ValueError, match="keep_integral_budget must be >= 0 or None"):
            RemeshConfig(size_min=0.1, size_max=0.2, keep_integral_budget=bad)


def test_remesh_config_refuses_what_is_not_a_count_or_a_number():
    # before: 3.0 passed (int(v) == v) and remesh failed with a TypeError; inf an
    # OverflowError; text compared with numbers
    for name in ("max_rounds", "max_passes", "max_flip_rounds", "idw_neighbours"):
        for bad in (3.0, float("inf"), float("nan"), True, 0):
            with pytest.raises(ValueError, match=f"RemeshConfig.{name} must be a positive integer"):
                RemeshConfig(size_min=0.1, size_max=0.2, **{name: bad})
    for name in ("size_min", "aspect_min", "hysteresis", "corner_angle", "wedge_min"):
        with pytest.raises(ValueError, match=f"RemeshConfig.{name} must be a number"):
            RemeshConfig(**{"size_min": 0.1, "size_max": 0.2, name: "0.1"})
    assert RemeshConfig(size_min=1, size_max=2, max_passes=np.int64(3)).max_passes == 3


def test_non_finite_face_points_are_refused():
    p, t = sheet(4, "right")
    f = make_fields(p, t)
    plastic = np.zeros((len(t), 9, 3, 3))
    plastic[3, 0, 0, 0] = np.nan
    f = MeshFields(f.triangles, f.vertex, f.flags, {"plastic": plastic})
    with pytest.raises(ValueError, match=r"face_points\['plastic'\] has non-finite values \(face 3\)"):
        remesh(f, RemeshConfig(size_min=0.05, size_max=0.2))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_flips_restore_delaunay_on_random_mesh(seed):
    # Strongly perturbed grids violate Delaunay; after flips every interior
    # edge satisfies alpha + beta <= pi + asin(flip_tolerance) (+ rounding).
    p, t = sheet(12, "alternate", 0.035, seed)
    assert delaunay_excess(p, t) > 0.05
    cfg = RemeshConfig(size_min=1.0, size_max=1.0, split=False, collapse="none",
                       refine_angle=None)
    new, rep = remesh(make_fields(p, t), cfg)
    assert rep.flips > 5
    assert delaunay_excess(new.vertex["rest_front"], new.triangles) <= np.arcsin(0.01) + 1e-9
    assert np.array_equal(new.vertex["rest_front"], p)


def test_anisotropic_metric_aligns_triangles():
    # Uniform plastic strain diag(20, 10): metric diag(400, 100), target edge
    # 0.05 along x and 0.1 along y. After remeshing from a coarse grid the
    # mean metric edge size lies in [0.6, 1] and the mesh is anisotropic the
    # right way round (mean |dx| clearly below mean |dy| over edges).
    p, t = sheet(4, "right")
    m = len(t)
    f = make_fields(p, t)
    f.face_points["plastic"][:] = np.diag([20.0, 10.0, 0.0])
    cfg = RemeshConfig(size_min=0.01, size_max=0.5, aspect_min=0.5, refine_angle=None)
    new, rep = remesh(f, cfg)
    assert m < new.n_faces and rep.flips > 0
    X, tt = new.vertex["rest_front"], new.triangles
    e = all_edges(tt)
    d = X[e[:, 1]] - X[e[:, 0]]
    s = np.sqrt(400 * d[:, 0] ** 2 + 100 * d[:, 1] ** 2)
    assert 0.6 <= s.mean() <= 1.0
    assert s.max() <= 1.0 + 1e-6
    # alignment: edges are short along x, long along y (ratio near 0.5)
    assert np.abs(d[:, 0]).mean() / np.abs(d[:, 1]).mean() < 0.8
    check_valid(f, new, rep, cfg)


# ------------------------------------------------------------ strain awareness

def face_density(f, mask_fn):
    X, t = f.vertex["rest_front"], f.triangles
    c = X[t].mean(axis=1)
    A = M.triangle_areas(X, t)
    sel = mask_fn(c)
    return sel.sum() / A[sel].sum()


def test_strain_refines_centre_and_coarsens_back_when_removed():
    p, t = sheet(10, "crossed")
    f = make_fields(p, t, strain=disk_step(30.0, 0.15))
    n0 = f.n_faces
    cfg = RemeshConfig(size_min=0.01, size_max=0.15)
    fine, rep = remesh(f, cfg)
    centre = face_density(fine, lambda c: np.linalg.norm(c[:, :2], axis=1) < 0.1)
    edge = face_density(fine, lambda c: np.abs(c[:, :2]).max(axis=1) > 0.4)
    assert centre / edge >= 4.0
    check_valid(f, fine, rep, cfg)
    relaxed = copy.deepcopy(fine)
    relaxed.face_points["plastic"][:] = 0.0
    coarse, rep2 = remesh(relaxed, cfg)
    assert rep2.collapses > 0
    assert coarse.n_faces <= 1.5 * n0
    check_valid(relaxed, coarse, rep2, cfg)


# ------------------------------------------------------------ conservation

def test_splits_conserve_lumped_morphogen_and_areas_exactly():
    # Midpoint bisection with averaged vertex values keeps the P1 interpolant,
    # so sum(mass * c) is invariant (1e-10 relative) for ANY vertex field, and
    # the rest area is unchanged.
    p, t = sheet(8, "alternate", 0.02, 5)
    rng = np.random.default_rng(3)
    f = make_fields(p, t, strain=gauss(), morphogen=rng.random((len(p), 3)))
    cfg = RemeshConfig(collapse="none", flip=False, **CFG)
    new, rep = remesh(f, cfg)
    assert rep.splits > 50 and rep.flips == 0 and rep.collapses == 0
    np.testing.assert_allclose(lumped_total(new), lumped_total(f), rtol=1e-10)
    np.testing.assert_allclose(M.triangle_areas(new.vertex["rest_front"], new.triangles).sum(),
                               M.triangle_areas(p, t).sum(), rtol=1e-12)


@pytest.mark.parametrize("name", ["crossed_gauss", "random_bent", "random_coarsen"])
def test_full_remesh_conserves_morphogen_within_one_percent(name):
    old, kw, _ = SCENARIOS[name]()
    new, rep = remesh(old, RemeshConfig(**kw))
    assert rep.flips + rep.collapses > 0
    # the contract: RemeshConfig.keep_integral_tolerance / _budget, 1 % per remesh
    np.testing.assert_allclose(lumped_total(new), lumped_total(old), rtol=1e-2)
    # and what it does (measured 2026-12-25: 3.8e-6, 5.2e-5, 7.9e-5 relative): a
    # transfer leaking 0.5 % per remesh would meet the contract, and over the
    # hundreds of remeshes of a run it compounds
    np.testing.assert_allclose(lumped_total(new), lumped_total(old), rtol=1e-3)


@pytest.mark.parametrize("name", ["crossed_gauss", "random_bent", "random_coarsen"])
def test_plastic_strain_transfer_conservation(name):
    old, kw, _ = SCENARIOS[name]()
    # add a smooth level-dependent shear so every component and level is exercised
    c = old.vertex["rest_front"][old.triangles].mean(1)
    old.face_points["plastic"][:, :, 0, 1] += (0.3 + c[:, 0])[:, None]
    old.face_points["plastic"][:, :3, 2, 2] += 0.2
    ref = plastic_total(old)
    scale = np.abs(ref).max()
    new_idw, rep = remesh(old, RemeshConfig(transfer="idw", **kw))
    assert rep.changed
    # IDW (thesis): 2 % of the largest component
    assert np.abs(plastic_total(new_idw) - ref).max() <= 0.02 * scale
    # conservative: to rounding, per level and component
    new_c, rep_c = remesh(old, RemeshConfig(transfer="conservative", **kw))
    assert np.abs(plastic_total(new_c) - ref).max() <= 1e-10 * scale
    # unchanged faces keep their values bit for bit, in both options
    for new, r in ((new_idw, rep), (new_c, rep_c)):
        same = r.face_origin >= 0
        assert same.sum() > 0
        assert np.array_equal(new.face_points["plastic"][same],
                              old.face_points["plastic"][r.face_origin[same]])


def test_conservative_transfer_of_random_point_values():
    # Arbitrary (random) values at every point: the conservative option still
    # conserves sum_f A_f * level mean to 1e-10, through splits, flips and
    # collapses (random_bent exercises all three).
    old, kw, _ = SCENARIOS["random_bent"]()
    old.face_points["plastic"] += 3.0 * np.random.default_rng(9).normal(size=old.face_points["plastic"].shape)
    old.face_points["extra"] = np.random.default_rng(10).random((old.n_faces, 9, 2))
    new, rep = remesh(old, RemeshConfig(transfer="conservative", **kw))
    assert rep.splits and rep.flips and rep.collapses
    ref = plastic_total(old)
    assert np.abs(plastic_total(new) - ref).max() <= 1e-10 * np.abs(ref).max()
    A0 = M.triangle_areas(old.vertex["rest_front"], old.triangles)
    A1 = M.triangle_areas(new.vertex["rest_front"], new.triangles)
    e0 = np.einsum("f,flc->lc", A0, old.face_points["extra"].reshape(-1, 3, 3, 2).mean(2))
    e1 = np.einsum("f,flc->lc", A1, new.face_points["extra"].reshape(-1, 3, 3, 2).mean(2))
    np.testing.assert_allclose(e1, e0, rtol=1e-10)


def test_conservative_splits_carry_a_linear_field_exactly():
    # the children of a split take the parent's linear interpolant at their own points
    # (before, the parent's three values in its corner order: a child starting at
    # another corner got them at the wrong points, an error of 1.46 here that
    # depended on the corner numbering); the field is x at every integration point
    from skfgrow.remesh.transfer import integration_points
    p = np.array([[0.0, 0, 0], [2, 0, 0], [0, 1, 0]])
    for t in (np.array([[0, 1, 2]]), np.array([[1, 2, 0]]), np.array([[2, 0, 1]])):
        f = make_fields(p, t)
        x = integration_points(f.vertex["rest_front"], f.vertex["rest_back"], t)[:, :, 0]
        f.face_points = {"xfield": np.tile(x, (1, 3))[..., None]}          # (1, 9, 1)
        new, rep = remesh(f, RemeshConfig(size_min=0.3, size_max=0.3, refine_angle=None,
                                          transfer="conservative", collapse="none", flip=False))
        assert rep.splits >= 20
        xn = integration_points(new.vertex["rest_front"], new.vertex["rest_back"], new.triangles)[:, :, 0]
        got = new.face_points["xfield"][:, :, 0].reshape(-1, 3, 3)
        assert np.abs(got - xn[:, None, :]).max() <= 1e-12


# ------------------------------------------------------------ symmetry

def mirror_hausdorff(P, axis):
    Q = P.copy()
    Q[:, axis] *= -1
    d1, _ = cKDTree(P).query(Q)
    return d1.max()


@pytest.mark.parametrize("strain", ["gauss", "step"])
def test_symmetric_sheet_stays_symmetric(strain):
    # Mirror-symmetric sheet (crossed grid) and source; aspect 0.5 and
    # midpoint collapses. Issue tolerance: 1 % of size_min * 10.
    fn = gauss(50.0, 0.1) if strain == "gauss" else disk_step(30.0, 0.2)
    f = make_fields(*sheet(10, "crossed"), strain=fn)
    cfg = RemeshConfig(size_min=0.02, size_max=0.15, aspect_min=0.5, collapse="midpoint")
    new, rep = remesh(f, cfg)
    assert rep.splits > 100
    tol = 0.01 * cfg.size_min * 10
    X = new.vertex["rest_front"]
    C = X[new.triangles].mean(axis=1)
    for axis in (0, 1):
        assert mirror_hausdorff(X, axis) <= tol
        assert mirror_hausdorff(C, axis) <= tol          # the faces too, not only vertices


def test_minimal_fields_noop_returns_copy_and_report():
    # Only the four required vertex arrays; a mesh already at size_max with
    # nothing to refine: nothing changes, the result is a new object with
    # equal arrays, the report says so and maps every entity to itself.
    p, t = sheet(5, "crossed")
    back = p.copy()
    back[:, 2] -= THICK
    f = MeshFields(t, {"rest_front": p, "rest_back": back, "world_front": p.copy(),
                       "world_back": back.copy()})
    cfg = RemeshConfig(size_min=0.05, size_max=0.2, refine_angle=None)
    new, rep = remesh(f, cfg)
    assert not rep.changed and rep.passes == 1
    assert rep.splits == rep.flips == rep.collapses == 0
    assert new is not f and new.triangles is not f.triangles
    assert np.array_equal(new.triangles, t)
    assert np.array_equal(rep.vertex_origin, np.arange(len(p)))
    assert np.array_equal(rep.face_origin, np.arange(len(t)))
    assert rep.analysis_time > 0 and rep.operations_time > 0
    # refining the same mesh works without face_points or flags too
    fine, rep2 = remesh(f, RemeshConfig(size_min=0.02, size_max=0.06, refine_angle=None))
    assert rep2.splits > 0 and fine.face_points == {} and fine.flags == {}
    check_valid(f, fine, rep2, RemeshConfig(size_min=0.02, size_max=0.06, refine_angle=None),
                refine_only=True)


def test_bad_meshes_raise_value_error_naming_culprit():
    p, t = sheet(3, "right")
    cfg = RemeshConfig(size_min=0.05, size_max=0.2)
    flipped = t.copy()
    flipped[4] = flipped[4, ::-1]                 # one face oriented the other way
    with pytest.raises(ValueError, match="orientation"):
        remesh(MeshFields(flipped, make_fields(p, t).vertex), cfg)
    flat = p.copy()
    flat[t[2, 2]] = 0.5 * (flat[t[2, 0]] + flat[t[2, 1]])   # face 2 collinear
    with pytest.raises(ValueError, match="triangle 2"):
        remesh(MeshFields(t, make_fields(flat, t).vertex), cfg)
    with pytest.raises(ValueError, match="non-manifold"):
        t3 = np.r_[t, [[0, 5, 16]]]                # a third face on edge (0, 5)
        p3 = np.r_[p, [[-0.3, -0.3, 0.3]]]
        remesh(MeshFields(t3, make_fields(p3, t3).vertex), cfg)


# ------------------------------------------------------------------ wedge validity

def _tilted(direction_deg):
    """Unit director at ``direction_deg`` from +z, tilted towards +x."""
    a = np.radians(direction_deg)
    return np.array([np.sin(a), 0.0, np.cos(a)])


def test_wedge_cosine_is_the_director_angle_of_a_flat_wedge():
    # Oracle: for a flat triangle whose three directors are equal, every level
    # surface is the triangle translated, so G0 x G1 is the face normal and G2
    # the director: the cosine is exactly cos(tilt) (1 untilted, -1 reversed).
    from skfgrow.remesh.operations import wedge_cosine
    front = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    for tilt in (0.0, 30.0, 80.0, 180.0):
        back = front - 0.01 * _tilted(tilt)
        q = wedge_cosine(front[None], back[None])
        np.testing.assert_allclose(q, np.cos(np.radians(tilt)), atol=1e-12)
    # a zero-area wedge is reported as invalid, never NaN
    flat = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    assert wedge_cosine(flat[None], (flat - [0, 0, 0.01])[None])[0] == -np.inf


def test_remesher_never_creates_wedges_the_kernel_rejects():
    # One corner director tilted by 110 deg: the wedge is valid at its own 9
    # integration points (the kernel accepts it) but not everywhere inside;
    # plain bisection of its edges samples the inverted part (negative control
    # below, by direct construction). The remesher must refuse such splits,
    # and its output must pass the element kernel's check.
    from skfgrow.remesh.operations import wedge_cosine
    from skfgrow.shell.kernels import strain_displacement
    p, t = sheet(2, pattern="right")
    normal = np.array([0.0, 0.0, 1.0])
    directors = np.tile(normal, (len(p), 1)) * THICK
    centre = int(np.argmin(np.linalg.norm(p, axis=1)))          # the interior vertex
    directors[centre] = THICK * _tilted(110.0)
    f, b = p, p - directors
    vertex = {"rest_front": f, "rest_back": b, "world_front": f.copy(), "world_back": b.copy()}
    fields = MeshFields(t, vertex)
    mid, dirs = 0.5 * (f + b), f - b
    strain_displacement(mid[t], dirs[t])                         # valid input
    # negative control: bisecting an edge at the tilted vertex inverts a child
    face = int(np.flatnonzero(np.any(t == centre, axis=1))[0])
    k = int(np.flatnonzero(t[face] == centre)[0])
    i, j, o = t[face, k], t[face, (k + 1) % 3], t[face, (k + 2) % 3]
    fm, bm = 0.5 * (f[i] + f[j]), 0.5 * (b[i] + b[j])
    child_f, child_b = np.array([f[i], fm, f[o]]), np.array([b[i], bm, b[o]])
    assert wedge_cosine(child_f[None], child_b[None])[0] < 0
    cfg = RemeshConfig(size_min=0.05, size_max=0.2, refine_angle=None, refine_plastic=None,
                       refine_velocity=None)
    new, rep = remesh(fields, cfg)
    assert rep.splits > 0 and rep.rejected.get("split_wedge", 0) > 0
    v, tn = new.vertex, new.triangles
    q = wedge_cosine(v["rest_front"][tn], v["rest_back"][tn])
    assert np.all(q > 0)
    strain_displacement(0.5 * (v["rest_front"] + v["rest_back"])[tn],
                        (v["rest_front"] - v["rest_back"])[tn])


# ------------------------------------------------------------------ incremental updates
# The inner loop of the remesher updates its adjacency, geometry and sizing
# incrementally and reuses the previous pass's analysis. Oracle: the same
# quantities computed from scratch; the results must agree bit for bit
# (np.array_equal), since any rounding difference could flip a decision.

_TOPO_FIELDS = ("edges", "keys", "tri_edges", "half", "boundary_edge", "boundary_vertex",
                "degree", "corner", "vf_ptr", "vf_face", "vv_ptr", "vv_nbr")


def _assert_topology_equal(a, b):
    assert a.n == b.n
    for name in _TOPO_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape and np.array_equal(x, y), name


@pytest.mark.parametrize("name, collapse, transfer", [("random_bent", "midpoint", "conservative"),
                                                      ("random_coarsen", "endpoint", "idw")])
def test_incremental_geometry_equals_full_recomputation(monkeypatch, name, collapse, transfer):
    from skfgrow.remesh import operations as O
    full = O.WorkMesh._geometry
    calls = {"split_flip": 0, "collapse": 0}

    def checked(self, *args, **kwargs):
        full(self, *args, **kwargs)
        if not (args or kwargs):
            return
        calls["collapse" if kwargs.get("face_keep") is not None else "split_flip"] += 1
        ref = copy.copy(self)
        ref.area = ref.topo = None
        full(ref)                                   # from scratch
        for arr in O.WorkMesh._FACE_ARRAYS + O.WorkMesh._VERTEX_ARRAYS + ("size",):
            assert np.array_equal(getattr(self, arr), getattr(ref, arr)), arr
        _assert_topology_equal(self.topo, ref.topo)

    monkeypatch.setattr(O.WorkMesh, "_geometry", checked)
    old, kw, _ = SCENARIOS[name]()
    remesh(old, RemeshConfig(collapse=collapse, transfer=transfer, **kw))
    assert calls["split_flip"] >= 5 and calls["collapse"] >= 1


def test_later_passes_reuse_the_analysis_bit_for_bit(monkeypatch):
    # Passes after the first recompute the analysis, adjacency, geometry and
    # integration points only near the faces the previous pass changed.
    from skfgrow.remesh import operations as O
    from skfgrow.remesh import remesher as R
    old, kw, _ = SCENARIOS["random_bent"]()
    cfg = RemeshConfig(collapse="endpoint", **kw)
    original = R.remesh_pass
    passes = {"fast": [], "slow": []}

    def recorded(run, scratch):
        def remesh_pass(fields, config, report, previous=None, source=None, budget=None):
            if previous is not None and scratch:
                previous._points = previous._S0 = None      # no reused points, full analysis
            new, work = original(fields, config, report, previous, source, budget)
            # the analysis each pass starts from, and its final sizing
            passes[run].append((work._S0, work.Tflip, work.T, work.size))
            return new, work
        return remesh_pass

    monkeypatch.setattr(R, "remesh_pass", recorded("fast", False))
    fast, rep = remesh(old, cfg)
    assert rep.passes >= 2
    monkeypatch.setattr(R, "remesh_pass", recorded("slow", True))
    monkeypatch.setattr(O.WorkMesh, "_adopt_geometry", lambda self, other, resized=None: False)
    slow, rep2 = remesh(old, cfg)
    for a, b in zip(passes["fast"], passes["slow"], strict=True):
        assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert (rep.splits, rep.flips, rep.collapses, rep.rounds, rep.passes) == \
        (rep2.splits, rep2.flips, rep2.collapses, rep2.rounds, rep2.passes)
    assert np.array_equal(fast.triangles, slow.triangles)
    for k in slow.vertex:
        assert np.array_equal(fast.vertex[k], slow.vertex[k]), k
    assert np.array_equal(fast.face_points["plastic"], slow.face_points["plastic"])


def test_update_topology_falls_back_to_the_checks_of_a_full_build():
    # A rewrite that makes an edge shared by three faces must raise the same
    # ValueError as build_topology (update_topology defers to it).
    from skfgrow.remesh.topology import build_topology, update_topology
    p, t = sheet(3, "right")
    topo = build_topology(t, len(p))
    # unchanged mesh, one face "rewritten" with itself: identical adjacency
    _assert_topology_equal(update_topology(topo, t, len(p), [4]), topo)
    bad = t.copy()
    e = topo.edges[~topo.boundary_edge][0]
    other = [v for v in range(len(p)) if v not in e and not np.any(np.all(np.isin(t, [*e, v]), axis=1))][0]
    bad[0] = [e[0], e[1], other]
    with pytest.raises(ValueError, match="non-manifold|orientation"):
        build_topology(bad, len(p))
    with pytest.raises(ValueError, match="non-manifold|orientation"):
        update_topology(topo, bad, len(p), [0])


def test_fast_kernels_equal_their_plain_forms():
    # Oracle: the straightforward formulations (stable argsort, the full
    # analysis, np.cross / np.linalg.norm loops over the 9 wedge points).
    from skfgrow.remesh.operations import _XI, _ZETA, wedge_cosine
    from skfgrow.remesh.sizing import face_tensors, vertex_tensors
    from skfgrow.remesh.topology import _stable_argsort
    rng = np.random.default_rng(3)
    for r, bound in ((1000, 40), (50000, 2 ** 40), (7, 1)):
        key = rng.integers(0, bound, r)
        assert np.array_equal(_stable_argsort(key, bound), np.argsort(key, kind="stable"))
    front = rng.normal(size=(300, 3, 3))
    back = front - 0.1 * rng.normal(size=(300, 3, 3))
    back[0] = front[0]                                  # degenerate: -inf
    Mid, D = 0.5 * (front + back), front - back
    plain = np.full(300, np.inf)
    for z in _ZETA:
        c = np.cross(Mid[:, 1] - Mid[:, 0] + 0.5 * z * (D[:, 1] - D[:, 0]),
                     Mid[:, 2] - Mid[:, 0] + 0.5 * z * (D[:, 2] - D[:, 0]))
        for xi, eta in _XI:
            g = 0.5 * ((1 - xi - eta) * D[:, 0] + xi * D[:, 1] + eta * D[:, 2])
            den = np.linalg.norm(c, axis=1) * np.linalg.norm(g, axis=1)
            cos = np.divide(np.sum(c * g, axis=1), den, out=np.full(300, -np.inf), where=den > 0)
            plain = np.minimum(plain, cos)
    assert np.array_equal(wedge_cosine(front, back), plain) and plain[0] == -np.inf
    f, kw, _ = SCENARIOS["random_bent"]()
    cfg = RemeshConfig(**kw)
    S, U, Mf = face_tensors(f, cfg)
    rows = np.sort(rng.choice(f.n_faces, 40, replace=False))
    S2, U2, M2 = face_tensors(f, cfg, rows)
    assert np.array_equal(S2, S[rows]) and np.array_equal(U2, U[rows]) and np.array_equal(M2, Mf[rows])
    X, t = f.vertex["rest_front"], f.triangles
    T = vertex_tensors(X, t, S)
    verts = np.unique(t[rows])
    around = np.flatnonzero(np.isin(t, verts).any(axis=1))
    Tr = vertex_tensors(X, t[around], S[around], M.triangle_areas(X, t)[around],
                        M.vertex_normals(X, t), rows=verts)
    assert np.array_equal(Tr, T[verts])


def test_mirrored_world_skips_world_tests_with_the_same_result(monkeypatch):
    # A scene without a world solve has world == rest; the remesher then tests
    # rest space only. Oracle: the same remesh with the mirror detection
    # switched off (every world-space test run on the equal numbers).
    from skfgrow.remesh import operations as O
    old, kw, _ = SCENARIOS["random_bent"]()
    for side in ("front", "back"):
        old.vertex[f"world_{side}"] = old.vertex[f"rest_{side}"].copy()
    cfg = RemeshConfig(**kw)
    seen = []
    init = O.WorkMesh.__init__

    def record(self, *a, **k):
        init(self, *a, **k)
        seen.append(self.mirror)
    monkeypatch.setattr(O.WorkMesh, "__init__", record)
    fast, rep = remesh(old, cfg)
    assert seen and all(seen) and rep.changed

    def unmirrored(self, *a, **k):
        init(self, *a, **k)
        self.mirror = False
        self._geometry()
    monkeypatch.setattr(O.WorkMesh, "__init__", unmirrored)
    slow, rep2 = remesh(old, cfg)
    assert (rep.splits, rep.flips, rep.collapses) == (rep2.splits, rep2.flips, rep2.collapses)
    assert np.array_equal(fast.triangles, slow.triangles)
    for k in fast.vertex:
        assert np.array_equal(fast.vertex[k], slow.vertex[k]), k
    assert np.array_equal(fast.face_points["plastic"], slow.face_points["plastic"])
