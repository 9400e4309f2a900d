"""Production sources: a region that releases morphogen at a rate per unit area.

Oracles: the producing area is the region's exact area (a disk, pi r^2) up to
the sub-triangle rule's sampling of its rim; the released amount is that area
times rate times time, because the Laplacian's columns sum to zero
(conservation), whatever the mesh and the diffusion coefficient; with the
absorption of :func:`skfgrow.growth.absorb` after every step the dose then
follows a scalar recurrence exactly (the whole-surface hold's closed form in
tests/test_dose.py is its sibling).  Negative control: the thesis's hold of the
same disk changes its dose by +12.3 % on one refinement (tests/test_dose.py).
"""

import numpy as np
import pytest

from skfgrow.demos import basic_shape
from skfgrow.diffusion import Diffusion, Source
from skfgrow.dose import check_source_dose, dose_warnings
from skfgrow.growth import Species
from skfgrow.mesh import rectangle, triangle_areas, vertex_areas
from skfgrow.scene import MorphogenSource, Scene, region_coverage
from skfgrow.shell.geometry import Shell
from skfgrow.shell.material import LinearElastic
from skfgrow.verification import produced_dose


def disk(radius):
    return lambda X: np.linalg.norm(X[:, :2], axis=1) < radius


def irregular_sheet(n, seed=3):
    """A unit square, n x n squares, interior vertices jittered by 0.25 h, slightly curved."""
    p, t = rectangle(n, n, 1.0, 1.0, pattern="alternate")
    rng = np.random.default_rng(seed)
    inner = np.all(np.abs(p[:, :2]) < 0.5 - 1e-9, axis=1)
    p[inner, :2] += rng.uniform(-0.25, 0.25, (inner.sum(), 2)) / n
    p[:, 2] = 0.3 * (p[:, 0] ** 2 - 0.5 * p[:, 1] ** 2)
    return p, t


def produced_area(points, template, triangles, region):
    return float((triangle_areas(points, triangles)[:, None]
                  * region_coverage(region, template, triangles)).sum())


def test_the_coverage_integrates_the_region_and_is_a_partition_of_the_hat_functions():
    # a region covering everything: each corner gets a third of its triangle
    # (the sub-triangle centroids' barycentric mean), so the production load is
    # the barycentric lumped mass
    p, t = irregular_sheet(12)
    everything = region_coverage(lambda X: np.ones(len(X), bool), p, t)
    np.testing.assert_allclose(everything, 1.0 / 3.0, rtol=1e-14)
    load = np.bincount(t.ravel(), (triangle_areas(p, t)[:, None] * everything).ravel(), len(p))
    np.testing.assert_allclose(load, vertex_areas(p, t), rtol=1e-13)
    # a disk r = 0.1 on grids of 20, 40, 80 squares: within 0.05 % of pi r^2
    # (measured +8.1e-5, +2.2e-5, +2.7e-5 relative; 64 points per triangle alone
    # gave -0.03, +0.22, -0.06 %); the vertex sample a hold uses is off by -4.5,
    # +3.5, +1.5 % (the lumped area of the vertices inside)
    for n in (20, 40, 80):
        p, t = rectangle(n, n, 1.0, 1.0, pattern="alternate")
        assert produced_area(p, p, t, disk(0.1)) == pytest.approx(np.pi * 0.01, rel=5e-4)
    # a straight rim parallel to the grid lines, between them: the band within
    # 0.05 of a 28-square sheet's edge (area 0.19), where the cut triangles'
    # sampling errors add up: measured -0.106 % (-1.7 % with 64 points alone)
    p, t = rectangle(28, 28, 1.0, 1.0, pattern="alternate")
    band = produced_area(p, p, t, lambda X: np.max(np.abs(X[:, :2]), axis=1) > 0.45)
    assert band == pytest.approx(0.19, rel=3e-3)
    # a triangle wholly inside or outside is exact: the unit square's right half
    p, t = rectangle(20, 20, 1.0, 1.0, pattern="alternate")
    assert produced_area(p, p, t, lambda X: X[:, 0] > 0.0) == pytest.approx(0.5, rel=1e-14)


@pytest.mark.parametrize("D", [0.0, 1e-3, 1.0])
def test_a_production_source_releases_rate_times_area_times_time_on_any_mesh(D):
    # conservation oracle: (A - h D L) u1 = A u0 + h f and 1^T L = 0, so the
    # total grows by h q sum(f) = h q |R| per step exactly, on a curved
    # irregular mesh, whatever D; the field itself is not uniform
    p, t = irregular_sheet(16)
    q, h, steps = 0.7, 0.01, 30
    template = p.copy()
    template[:, 2] = 0.0                       # the region lives in template coordinates
    area = produced_area(p, template, t, disk(0.2))
    src = Source(np.zeros(len(p), bool), [q], 0.0, 1.0,
                 coverage=region_coverage(disk(0.2), template, t))
    diffusion = Diffusion(p, t, [D], h, [src])
    u, _ = diffusion.run(np.zeros((len(p), 1)), 0.0, steps)
    assert diffusion.total(u)[0] == pytest.approx(steps * h * q * area, rel=1e-12)
    if D <= 1e-3:                              # a produced spot, not a uniform field
        assert u.max() > 1.5 * u[u > 0].mean()
    # after the window nothing more is released
    u2, _ = diffusion.run(u, 1.0, 5)
    assert diffusion.total(u2)[0] == pytest.approx(diffusion.total(u)[0], rel=1e-12)


def test_the_bulge_produced_dose_is_the_recurrence_and_does_not_depend_on_the_mesh():
    # the bulge (thesis 4.1) with its disk r < 0.1 producing 2 per second for 1 s
    # instead of held at 1: dose = a sum_k M_k^-, M_k^- = M_{k-1} + dt q |R| in
    # the window's steps (end times 0.01 .. 0.99: 99 of them), M_k = (1 - a) M_k^-
    scene = basic_shape("centre", n=20, source_rate=2.0)
    report = check_source_dose(scene)
    r = report["species"]["growth"]
    a = scene.step_species[0].absorption
    # the rest front surface (seeded imperfection: its areas differ from the template's by 2.5e-6)
    points, triangles, template, _ = scene.diffusion_mesh()
    area = produced_area(points, template, triangles, disk(0.1))
    dose = produced_dose(2.0, area, a, scene.config.dt, report["steps"], 99)
    assert r["dose"] == pytest.approx(dose, rel=1e-10)
    # one refinement moves it by the coverage's sampling only: measured -0.008 %,
    # where the hold moves by +12.3 % (tests/test_dose.py), so no warning
    assert abs(r["relative_change"]) < 1e-3 and not r["under_resolved"]
    assert report["suggested_refinement"] == 0 and dose_warnings(report) == []
    assert r["held_share"] == 0.0 and report["rim_edge_length"] is None
    hold = check_source_dose(basic_shape("centre", n=20))["species"]["growth"]
    assert hold["relative_change"] > 0.08                     # negative control
    # with the diffusion on the mesh split in four (diffusion_refinement) the
    # coverage is taken on the refined triangles: the same recurrence there
    refined = basic_shape("centre", n=8, source_rate=2.0, diffusion_refinement=1)
    points, triangles, template, _ = refined.diffusion_mesh()
    assert len(triangles) == 4 * len(refined.state.triangles)
    dose = produced_dose(2.0, produced_area(points, template, triangles, disk(0.1)), a,
                         refined.config.dt, report["steps"], 99)
    assert check_source_dose(refined)["species"]["growth"]["dose"] == pytest.approx(dose, rel=1e-10)


def test_the_saddle_produces_in_a_band_along_its_edge():
    # the thesis's saddle holds the boundary's vertices (a line); with a rate it
    # produces in the band within source_band of the edge instead: area
    # 1 - (1 - 2 w)^2, on grid lines on 20 squares, between them on 28
    def band(X):
        return np.max(np.abs(X[:, :2]), axis=1) > 0.45

    for n, tol in ((20, 1e-13), (28, 3e-3)):
        scene = basic_shape("boundary", n=n, source_rate=1.0)
        points, triangles, template, _ = scene.diffusion_mesh()
        assert produced_area(template, template, triangles, band) == pytest.approx(1 - 0.9 ** 2, rel=tol)
        report = check_source_dose(scene)
        exact = produced_dose(1.0, produced_area(points, template, triangles, band),
                              scene.step_species[0].absorption, scene.config.dt, report["steps"], 99)
        r = report["species"]["growth"]
        assert r["dose"] == pytest.approx(exact, rel=1e-10) and abs(r["relative_change"]) < 1e-3
    with pytest.raises(ValueError, match="source_band must be a number in"):
        basic_shape("boundary", source_band=0.6, source_rate=1.0)
    with pytest.raises(ValueError, match="unknown option|source_band"):
        basic_shape("centre", source_band=0.1)        # only the boundary placement has a band


def test_a_scene_step_releases_dt_rate_area():
    # Scene.step wires the production into its diffusion: after one step the
    # morphogen left plus that absorbed is dt q |R| on the surface it diffused on
    scene = basic_shape("centre", n=12, source_rate=3.0)
    points, triangles, template, _ = scene.diffusion_mesh()
    area = produced_area(points, template, triangles, disk(0.1))
    scene.step()
    s = scene.state
    amount = vertex_areas(points, triangles) @ (s.morphogen[:, 0] + s.absorbed[:, 0])
    assert amount == pytest.approx(scene.config.dt * 3.0 * area, rel=1e-12)
    assert disk(0.1)(template[[np.argmax(s.morphogen[:, 0])]])[0]     # the peak is in the disk


def test_a_remesh_rebuilds_the_coverage_on_the_new_triangles():
    # the thin crater remeshes every 0.25 s (its rim refines): the producing area
    # on the template after the first remesh is still the disk r < 0.2
    scene = basic_shape("centre", thin=True, source_rate=1.0, end_time=0.3)
    before = len(scene.state.triangles)
    while not scene.remesh_reports:
        scene.step()
    (src,) = scene._diffusion.sources
    assert len(scene.state.triangles) != before and src.coverage.shape == (len(scene.state.triangles), 3)
    area = float((triangle_areas(scene.origin, scene.state.triangles)[:, None] * src.coverage).sum())
    assert area == pytest.approx(np.pi * 0.04, rel=3e-3)


def test_a_remesh_after_the_window_skips_the_sampling_and_releases_nothing():
    # the thin crater producing until 0.1 s: the remesh at 0.25 s finds the window
    # closed, so the source gets zero coverage (nothing to sample) and its
    # production is zero at the next step's time; producing to 1 s, it keeps it
    scene = basic_shape("centre", thin=True, source_rate=1.0, source_until=0.1, end_time=0.4)
    while len(scene.remesh_reports) < 2:
        scene.step()
    (src,) = scene._diffusion.sources
    assert scene.state.time > 0.1 and src.produces and not src.coverage.any()
    assert not scene._diffusion.production(scene.state.time + scene.config.dt).any()
    scene_open = basic_shape("centre", thin=True, source_rate=1.0, end_time=0.4)
    while len(scene_open.remesh_reports) < 2:
        scene_open.step()
    assert scene_open._diffusion.sources[0].coverage.any()      # the control: still open


def test_bad_production_sources_are_refused():
    p, t = rectangle(4, 4, 1.0, 1.0)
    with pytest.raises(ValueError, match="source_rate needs the source's region"):
        basic_shape("centre", source_rate=1.0, source_region=False)
    shell = Shell.from_surface(p, t, 0.1)
    material = LinearElastic(1e5, 0.3)
    species = [Species("g", 1e-3, growth="ISO", subtype="stretch", absorption=1e-3)]
    inside = disk(0.3)(p)
    with pytest.raises(ValueError, match=r"sources\[0\]: a production source needs a region"):
        Scene(shell, material, species, sources=[MorphogenSource(inside, {"g": 1.0}, production=True)])
    with pytest.raises(ValueError, match=r"sources\[0\]: production rates must be finite and >= 0"):
        Scene(shell, material, species, sources=[MorphogenSource(inside, {"g": -2.0}, region=disk(0.3),
                                                                 production=True)])
    with pytest.raises(ValueError, match="source_rate must be a finite number >= 0"):
        basic_shape("centre", n=4, source_rate=-1.0)
    with pytest.raises(ValueError, match=r"coverage must have shape \(m, 3\)"):
        Source(np.zeros(len(p), bool), [1.0], coverage=np.zeros(len(t)))
    with pytest.raises(ValueError, match="rates >= 0"):
        Source(np.zeros(len(p), bool), [-1.0], coverage=np.zeros((len(t), 3)))
    with pytest.raises(ValueError, match="row sums <= 1"):
        Source(np.zeros(len(p), bool), [1.0], coverage=np.full((len(t), 3), 0.5))
    with pytest.raises(ValueError, match=r"sources\[0\].coverage has shape"):
        Diffusion(p, t, [1e-3], 0.01, [Source(np.zeros(len(p), bool), [1.0],
                                             coverage=np.zeros((len(t) + 1, 3)))])
    assert MorphogenSource(np.zeros(len(p), bool), {"g": 1.0}).production is False


# ---------------------------------------------------------------- a band along any outline

def test_boundary_band_is_exact_against_all_edges_and_integrates_the_offset_polygon():
    # oracle 1: the distance to every boundary edge, brute force, at random points
    # (a narrow band, decided by the 16 nearest edges, and a wide one, by all of them);
    # oracle 2: within w of a regular N-gon's boundary lies the N-gon less the N-gon of
    # apothem (a - w), area N (a^2 - (a - w)^2) tan(pi / N); the coverage's rim
    # sampling keeps it to ~1e-4 (measured 5.9e-5 and 7.8e-5 for w = 0.1, 0.3)
    from skfgrow.mesh import boundary_edges, disk as disk_mesh
    from skfgrow.scene import boundary_band
    p, t = disk_mesh(1.0, 30)
    e = boundary_edges(t)
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.uniform(-1.1, 1.1, (20000, 2)), np.zeros(20000)])
    a, ab = p[e[:, 0]], p[e[:, 1]] - p[e[:, 0]]
    ax = X[:, None, :] - a[None]
    s = np.clip(np.einsum("kjd,jd->kj", ax, ab) / np.einsum("jd,jd->j", ab, ab), 0.0, 1.0)
    d = np.linalg.norm(ax - s[..., None] * ab[None], axis=2).min(axis=1)       # to every edge
    N, apothem = 180, np.cos(np.pi / 180)
    for w in (0.01, 0.1, 0.3, 1.5):
        band = boundary_band(p, t, w)
        np.testing.assert_array_equal(band(X), d <= w)
        if w in (0.1, 0.3):
            exact = N * (apothem ** 2 - (apothem - w) ** 2) * np.tan(np.pi / N)
            assert produced_area(p, p, t, band) == pytest.approx(exact, rel=2e-4)
    with pytest.raises(ValueError, match="width must be"):
        boundary_band(p, t, 0.0)
    from skfgrow.mesh import icosphere
    with pytest.raises(ValueError, match="closed"):
        boundary_band(*icosphere(1.0, 1), 0.1)


def test_a_scene_refuses_a_vertex_no_triangle_uses():
    # it would have no stiffness, mass or diffusion: the first solve would be singular
    p, t = rectangle(3, 3)
    p = np.vstack([p, [[5.0, 5.0, 0.0]]])
    with pytest.raises(ValueError, match=r"surface vertex 16 is used by no triangle.*read_surface"):
        Shell.from_surface(p, t, 0.01)
    # a Shell built from its layers allows one (Shell.__init__ validates the used part only)
    shell = Shell(p + [0, 0, 0.005], p - [0, 0, 0.005], t)
    with pytest.raises(ValueError, match=r"shell vertex 16 is used by no triangle.*read_surface"):
        Scene(shell, LinearElastic(1e5, 0.3), [Species("g", 1e-3)])


def test_a_band_thinner_than_the_samples_is_found_by_its_corners_and_a_point_is_refused():
    # oracle: the offset 180-gon's area, as above.  A band 0.0005 wide along the outline
    # of vertices passes between the 64 samples of its triangles (spacing ~h/8): without
    # the corners' vote it got no area at all (measured -100 % for w <= 0.001); with it
    # the triangles go to the 4096-sample pass, whose rows quantise the band: measured
    # +3.9 % (the same at w = 0.001 and 0.003, where the 64 already saw it; +30 % at 0.0002)
    from skfgrow.mesh import disk as disk_mesh
    from skfgrow.scene import boundary_band
    p, t = disk_mesh(1.0, 30)
    N, apothem, w = 180, np.cos(np.pi / 180), 0.0005
    exact = N * (apothem ** 2 - (apothem - w) ** 2) * np.tan(np.pi / N)
    assert produced_area(p, p, t, boundary_band(p, t, w)) == pytest.approx(exact, rel=0.05)
    # a production source on a point (the centre vertex) would release nothing: refused
    shell = Shell.from_surface(p, t, 0.01)
    centre = lambda X: np.linalg.norm(X[:, :2], axis=1) < 1e-9      # noqa: E731
    with pytest.raises(ValueError, match=r"sources\[0\]: its region has no area.*a line or a point"):
        Scene(shell, LinearElastic(1e5, 0.3), [Species("g", 1e-3)],
              sources=[MorphogenSource(centre(shell.front), {"g": 1.0}, region=centre, production=True)])
