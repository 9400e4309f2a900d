"""Remeshing inside the time loop (thesis Algorithm 1, line 2).

Checks: the remesh interval is an integer number of steps (the thesis code's
float modulo skipped a quarter of its remeshes); every state array follows the
new topology; total morphogen (lumped-mass weighted, thesis 3.4) is carried
across a remesh within 1 % (issue 4's conservation target); the residual
plastic strain, carried as global tensors, keeps its integral within 2 % (IDW).
"""
from dataclasses import replace

import numpy as np
import pytest

from skfgrow.demos import basic_shape
from skfgrow.diffusion import lumped_mass
from skfgrow.embedding import residual_strain
from skfgrow.remesh import RemeshConfig


def _scene(interval=0.03):
    return basic_shape("centre", n=8, end_time=0.3, remesh_interval=interval,
                       remesh=RemeshConfig(size_min=0.04, size_max=0.1))


def test_remesh_interval_counts_steps():
    # 0.03 s with dt = 0.01 s is exactly every 3 steps, never skipped by round-off
    assert _scene(0.03).remesh_every == 3
    assert _scene(0.07).remesh_every == 7


def _grown_scene():
    """Grown for 6 steps on the initial mesh, then remeshing every 3 steps."""
    scene = basic_shape("centre", n=8, end_time=0.3)
    for _ in range(6):
        scene.step()
    scene.config = replace(scene.config, remesh=RemeshConfig(size_min=0.04, size_max=0.1),
                           remesh_interval=0.03)
    return scene


def test_remesh_in_the_loop_carries_every_field():
    # grow on the initial mesh first, so the remesh has morphogen and residual to carry
    scene = _grown_scene()
    s = scene.state
    before_total = (lumped_mass(s.rest[0], s.triangles)[:, None] * s.morphogen).sum(axis=0)
    before_absorbed = (lumped_mass(s.rest[0], s.triangles)[:, None] * s.absorbed).sum(axis=0)
    assert before_absorbed.min() > 0
    rg = scene._rest_geometry()
    eps = residual_strain(rg, s.target)
    vol = rg.geom.dV
    before_plastic = np.einsum("eq,eqij->ij", vol, np.swapaxes(rg.geom.frame, -1, -2) @ eps @ rg.geom.frame)
    m0 = s.n_elements
    scene._remesh()                               # step 6 is a remesh step
    s = scene.state
    assert scene.remesh_reports and scene.remesh_reports[-1].changed
    assert s.n_elements != m0
    n, m = s.n_nodes, s.n_elements
    assert s.rest.shape == s.world.shape == s.velocity.shape == (2, n, 3)
    assert s.morphogen.shape[0] == n and s.pinned.shape == (n,) and s.sources.shape[1] == n
    assert s.absorbed.shape == s.morphogen.shape
    assert s.target.shape == s.plastic.shape == (m, 9, 3, 3)
    assert scene.origin.shape == (n, 3)
    after_total = (lumped_mass(s.rest[0], s.triangles)[:, None] * s.morphogen).sum(axis=0)
    # kept to round-off here (measured -3e-16 and 0 on 2026-12-25), not merely to the
    # 1 % the remesher allows itself; atol=0, or the default 1e-8 would be 0.01 % of
    # the absorbed total (1.3e-4)
    np.testing.assert_allclose(after_total, before_total, rtol=1e-9, atol=0)
    # the record of absorbed morphogen is carried like the morphogen
    after_absorbed = (lumped_mass(s.rest[0], s.triangles)[:, None] * s.absorbed).sum(axis=0)
    np.testing.assert_allclose(after_absorbed, before_absorbed, rtol=1e-9, atol=0)
    rg = scene._rest_geometry()
    eps = residual_strain(rg, s.target)
    after_plastic = np.einsum("eq,eqij->ij", rg.geom.dV,
                              np.swapaxes(rg.geom.frame, -1, -2) @ eps @ rg.geom.frame)
    assert np.abs(after_plastic - before_plastic).max() <= 0.02 * np.abs(before_plastic).max()
    # and the loop goes on with the new topology; the MESH column is filled in
    for _ in range(3):
        scene.step()
    assert scene.timings["MESH"] > 0


def test_remesh_keeps_untouched_faces_exactly_and_converts_the_rest(monkeypatch):
    # oracle: a face the remesher did not touch (report.face_origin >= 0) has the
    # same vertices, so its target metric must be the old one bit for bit; on a
    # changed face the residual strain of the new rest geometry must equal the
    # transferred (global-tensor) residual to round-off (the conversion's inverse)
    import skfgrow.remesh
    remesh, transferred = skfgrow.remesh.remesh, []

    def recording_remesh(fields, config):
        new, report = remesh(fields, config)
        transferred.append(new.face_points["plastic"])
        return new, report

    monkeypatch.setattr(skfgrow.remesh, "remesh", recording_remesh)
    scene = _grown_scene()
    scene._remesh()                               # sizes met everywhere
    # a local bump near a corner: only the faces around it need refining
    s = scene.state
    x, y = s.rest[0, :, 0], s.rest[0, :, 1]
    s.rest[:, :, 2] += 0.05 * np.exp(-((x - 0.3) ** 2 + (y - 0.3) ** 2) / 0.15 ** 2)
    s.world = s.rest.copy()
    scene._rg = None
    old_target = scene.state.target.copy()
    rg = scene._rest_geometry()
    F = rg.geom.frame
    old_global = np.swapaxes(F, -1, -2) @ residual_strain(rg, old_target) @ F
    scene._remesh()
    report = scene.remesh_reports[-1]
    origin = report.face_origin
    kept = origin >= 0
    assert report.changed and 0 < kept.sum() < len(origin)
    np.testing.assert_array_equal(scene.state.target[kept], old_target[origin[kept]])
    rg = scene._rest_geometry()
    F = rg.geom.frame
    new_global = np.swapaxes(F, -1, -2) @ residual_strain(rg, scene.state.target) @ F
    # kept faces: the round trip old -> new gives the same global residual (1e-12 of its size)
    scale = np.abs(old_global).max()
    assert np.abs(new_global[kept] - old_global[origin[kept]]).max() <= 1e-12 * scale
    # changed faces: the new rest geometry carries exactly the residual the remesher
    # transferred to them (the frame -> covariant conversion and back)
    changed = np.abs(new_global[~kept] - transferred[-1][~kept]).max()
    assert changed <= 1e-12 * scale, changed / scale
    assert np.abs(transferred[-1][~kept]).max() > 0.1 * scale     # a residual was carried


def test_summary_counts_the_remesh_calls(tmp_path):
    # 0.09 s at dt 0.01 with a remesh every 3 steps: steps 0, 3 and 6 remesh
    # (3 calls); the totals are the sums of the scene's own reports.
    from skfgrow.runner import run
    scene = _scene(0.03)
    summary = run(scene, tmp_path / "run", end_time=0.09, progress=False)
    r = summary["remesh"]
    reps = scene.remesh_reports
    assert r["calls"] == len(reps) == 3
    assert r["splits"] == sum(x.splits for x in reps) > 0
    assert r["passes_mean"] == pytest.approx(np.mean([x.passes for x in reps]))
    assert r["calls_not_converged"] == sum(not x.converged for x in reps)
    assert r["analysis_s"] > 0
    # every call that changed the mesh measured the morphogen
    assert r["morphogen"]["measured"] == sum(x.changed for x in reps) == len(scene.remesh_amounts) > 0


def _p1_integral(points, triangles, u):
    """Integral of the P1 field u (n, k) over the triangles: area x corner mean
    (exact for a linear function on each triangle), the oracle of the lumped sum."""
    a, b, c = (points[triangles[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    return area @ u[triangles].mean(axis=1)


def test_summary_reports_what_each_remesh_did_to_the_morphogen():
    # the scene measures the amount sum A u just before and after a remesh that
    # changes the mesh; oracle: the P1 integral of the field on the rest front
    # surface, computed here from the triangles' areas
    from skfgrow.runner import remesh_morphogen, remesh_warnings
    scene = _grown_scene()
    s = scene.state
    before = _p1_integral(s.rest[0], s.triangles, s.morphogen)
    assert before[0] > 0
    scene._remesh()
    s = scene.state
    after = _p1_integral(s.rest[0], s.triangles, s.morphogen)
    assert scene.remesh_reports[-1].changed and len(scene.remesh_amounts) == 1
    np.testing.assert_allclose(scene.remesh_amounts[0], np.concatenate([[0.06], before, after]), rtol=1e-12)
    totals = remesh_morphogen(scene)
    change = (after[0] - before[0]) / before[0]
    assert totals["measured"] == 1
    assert totals["largest_change"]["growth"] == pytest.approx(change, rel=1e-9)
    assert totals["net_factor"]["growth"] == pytest.approx(1 + change, rel=1e-12)
    assert totals["largest_change_time"]["growth"] == pytest.approx(0.06)
    # the smooth grown field is carried within the 1 % tolerance: no warning
    assert 0 < abs(change) < 0.01 and remesh_warnings({"morphogen": totals}) == []


@pytest.mark.parametrize("collapse, sign", [("endpoint", -1), ("midpoint", +1)])
def test_a_peak_the_remesh_coarsens_away_is_reported(collapse, sign):
    # morphogen on one vertex of a 16-square grid, away from the held disk, and
    # a remesh to edges of 0.2-0.4 (512 -> ~60 faces).  Negative control, with
    # RemeshConfig(keep_integral=()): an endpoint collapse removes the vertex
    # (measured: -100 %), a midpoint collapse spreads it over elements 4-8 times
    # longer (+92 %), both far past the 1 % tolerance, and the run's warning
    # names the species.  With the default keep_integral=("morphogen",) the
    # collapses that would change its integral are refused, each and together:
    from skfgrow.runner import REMESH_AMOUNT_TOLERANCE, remesh_morphogen, remesh_warnings

    def coarsened(**keep):
        scene = basic_shape("centre", n=16, end_time=0.3)
        scene.config = replace(scene.config, remesh=RemeshConfig(size_min=0.2, size_max=0.4, collapse=collapse,
                                                                 **keep), remesh_interval=0.01)
        s = scene.state
        peak = np.argmin(np.linalg.norm(s.rest[0][:, :2] - [0.3, 0.2], axis=1))
        s.morphogen = np.zeros_like(s.morphogen)
        s.morphogen[peak] = 1.0
        scene._remesh()
        return scene

    free = coarsened(keep_integral=())
    assert free.state.n_elements < 100
    free_change = change = remesh_morphogen(free)["largest_change"]["growth"]
    assert sign * change > 0.5, change
    (warning,) = remesh_warnings({"morphogen": remesh_morphogen(free)}, kept=False)
    assert "'growth'" in warning and f"{100 * change:+.2f} %" in warning and "keep_integral off" in warning
    # the run with the guard on is told to tighten it instead
    assert "keep_integral_tolerance" in remesh_warnings({"morphogen": remesh_morphogen(free)}, kept=True)[0]
    # Per operation the bound is 1 % of the faces' area times the field's
    # largest value: with endpoint collapses the peak is kept (measured -3e-7).
    # The ~250 midpoint collapses around it each move it by less, but without
    # the call's budget (keep_integral_budget=None, as before 2026-12-25)
    # together by +14 % (the run warns; a tighter tolerance keeps it, measured
    # 0 at 0.003).  With the default budget (1 % of the integral of |u| per
    # call) the collapses that would spend more are refused (measured: 0.0,
    # 19 refused, 97 faces against 66 without it).
    kept = coarsened()
    change = remesh_morphogen(kept)["largest_change"]["growth"]
    assert abs(change) <= REMESH_AMOUNT_TOLERANCE, change
    assert remesh_warnings({"morphogen": remesh_morphogen(kept)}) == []
    if collapse == "midpoint":
        assert kept.remesh_reports[-1].rejected["integral_budget"] > 0
        unbudgeted = coarsened(keep_integral_budget=None)
        change = remesh_morphogen(unbudgeted)["largest_change"]["growth"]
        assert 0.05 < change < 0.5 * free_change, change
        assert len(remesh_warnings({"morphogen": remesh_morphogen(unbudgeted)})) == 1
        tighter = coarsened(keep_integral_tolerance=0.003, keep_integral_budget=None)
        assert abs(remesh_morphogen(tighter)["largest_change"]["growth"]) <= REMESH_AMOUNT_TOLERANCE
    assert kept.state.n_elements < 100                          # and the sheet still coarsens


@pytest.mark.parametrize("by_region", [True, False])
def test_a_held_region_stays_its_shape_when_the_mesh_refines(by_region):
    # the thin crater's source, r < 0.2 on the template, starts on 10 squares
    # (11 vertices, lumped area 0.120; the disk's: pi 0.2^2 = 0.1257); refined
    # to edges <= 0.03, the region re-evaluated on the new vertices' template
    # coordinates is the disk sampled on the fine mesh (lumped area within 2 % of
    # the disk's; measured 0.1246), while the flag carried by midpoint splits
    # (negative control) keeps the coarse sample, which shrinks towards the
    # polygon of its fully held triangles (0.060; measured 0.0688)
    scene = basic_shape("centre", thin=True, source_region=by_region)
    scene.config = replace(scene.config, remesh=RemeshConfig(size_min=0.01, size_max=0.03))
    scene._remesh()
    s = scene.state
    assert s.n_elements >= 16 * 200
    disk = np.linalg.norm(scene.origin[:, :2], axis=1) < 0.2
    area = lumped_mass(scene.origin, s.triangles) @ s.sources[0]
    if by_region:
        np.testing.assert_array_equal(s.sources[0], disk)
        assert area == pytest.approx(np.pi * 0.2 ** 2, rel=0.02)
    else:
        assert s.sources[0].sum() < disk.sum() and area < 0.6 * np.pi * 0.2 ** 2


def test_a_region_must_match_the_nodes_and_return_a_mask():
    from skfgrow import LinearElastic, Shell, mesh
    from skfgrow.growth import Species
    from skfgrow.scene import MorphogenSource, Scene
    p, t = mesh.rectangle(4, 4)
    shell = Shell.from_surface(p, t, 0.05)
    species = [Species("g", 0.01, growth="ISO")]
    inside = np.linalg.norm(p[:, :2], axis=1) < 0.3
    with pytest.raises(ValueError, match=r"sources\[0\]: nodes differ from region"):
        Scene(shell, LinearElastic(1e4, 0.3), species,
              sources=[MorphogenSource(~inside, {"g": 1.0}, region=lambda X: np.linalg.norm(X[:, :2], axis=1) < 0.3)])
    with pytest.raises(ValueError, match=r"sources\[0\]\.region must return a \(25,\) bool mask"):
        Scene(shell, LinearElastic(1e4, 0.3), species,
              sources=[MorphogenSource(inside, {"g": 1.0}, region=lambda X: X[:, 0])])
    with pytest.raises(ValueError, match="source_region takes True or False"):
        basic_shape("centre", thin=True, source_region=1)


def test_a_failed_step_does_not_count_its_remesh(monkeypatch):
    # a step interrupted after its remesh restores the last complete state, and
    # with it the counts: the resumed run repeats the remesh, which must not be
    # counted twice in its summary
    scene = _scene(0.03)
    scene.step()                                  # step 0 remeshes
    counted = (len(scene.remesh_reports), len(scene.remesh_amounts))
    for _ in range(2):
        scene.step()
    assert scene.state.step == 3                  # the next step remeshes

    def interrupt():
        raise KeyboardInterrupt

    monkeypatch.setattr(scene, "_diffuse", interrupt)
    with pytest.raises(KeyboardInterrupt):
        scene.step()
    assert (len(scene.remesh_reports), len(scene.remesh_amounts)) == counted
    assert scene.state.step == 3
    monkeypatch.undo()
    scene.step()
    assert len(scene.remesh_reports) == counted[0] + 1
