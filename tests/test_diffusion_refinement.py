"""Diffusion on a refined copy of the shell's mesh (SceneConfig.diffusion_refinement).

Oracles: the refinement operator against refine_uniform applied level by level
and against the exact partition of unity of the barycentric lumped mass (a
coarse hat function is the P-combination of the fine ones); the dose a held
half-plane releases against Danckwerts's solution (quadrature in
skfgrow.verification.held_half_plane_dose), which a coarse mesh with refined
diffusion must reach as the plain finer mesh does; the bulge against the
growth benchmark's 112-square reference (docs/benchmarks.md, "Growth loop").
"""
from __future__ import annotations

import numpy as np
import pytest

from skfgrow import LinearElastic, Shell, mesh
from skfgrow.demos import basic_shape
from skfgrow.diffusion import Source, lumped_mass
from skfgrow.dose import check_source_dose, dose_warnings, source_dose
from skfgrow.mesh import carry_flag, refine_uniform, uniform_prolongation
from skfgrow.remesh import RemeshConfig
from skfgrow.runner import run
from skfgrow.growth import Species
from skfgrow.measures import shape_summary
from skfgrow.scene import MorphogenSource, Scene, SceneConfig
from skfgrow.verification import (HALF_PLANE, held_half_plane_dose, held_half_plane_scene,
                                  refined_field_through_remesh)


def _curved_mesh():
    p, t = mesh.rectangle(5, 4, pattern="alternate")
    p = mesh.perturb(p, t, 0.05, seed=3)
    p[:, 2] = 0.3 * np.sin(2 * p[:, 0]) * np.cos(p[:, 1])      # a curved, irregular sheet
    return p, t


@pytest.mark.parametrize("levels", [0, 1, 2])
def test_the_prolongation_is_refine_uniform_and_keeps_the_lumped_mass(levels):
    p, t = _curved_mesh()
    P, fine = uniform_prolongation(t, len(p), levels)
    q, T = p, t
    flag = np.linalg.norm(p[:, :2], axis=1) < 0.3
    f = flag
    for _ in range(levels):
        q, T, e = refine_uniform(q, T)
        f = np.r_[f, f[e[:, 0]] & f[e[:, 1]]]
    assert np.array_equal(fine, T)
    assert np.allclose(P @ p, q, rtol=0, atol=1e-14)
    assert np.allclose(np.asarray(P.sum(axis=1)).ravel(), 1.0, rtol=0, atol=1e-14)
    assert np.array_equal(carry_flag(P, flag), f)
    # the barycentric areas of the refined surface, carried back by P^T, are the
    # coarse ones exactly (round-off only)
    back = P.T @ lumped_mass(P @ p, fine)
    assert np.allclose(back, lumped_mass(p, t), rtol=1e-12, atol=0)


def test_the_projection_keeps_the_dose_and_the_shell_sees_the_refined_vertices():
    # no source, a random initial field: after one step the shell's absorbed
    # amount (its lumped masses) equals what the refined mesh absorbed (its masses)
    rng = np.random.default_rng(0)
    sc = held_half_plane_scene(16, window=(5.0, 6.0), refinement=2, gain=1e-6)
    u0 = rng.uniform(0.0, 1.0, sc.state.n_nodes)
    sc.state.morphogen_fine = sc._refined[0] @ u0[:, None]
    front = sc.state.rest[0].copy()
    sc.step()
    a = sc.step_species[0].absorption
    s = sc.state
    absorbed_fine = a * s.morphogen_fine[:, 0] / (1 - a)        # the absorbed part of the diffused field
    P, fine = sc._refined
    dose_fine = lumped_mass(P @ front, fine) @ absorbed_fine
    dose_shell = lumped_mass(front, s.triangles) @ s.absorbed[:, 0]
    assert dose_shell == pytest.approx(dose_fine, rel=1e-12)
    assert np.array_equal(s.morphogen[:, 0], s.morphogen_fine[:s.n_nodes, 0])
    assert s.morphogen_fine.shape == (len(P @ front), 1)


def test_the_refined_diffusion_reaches_the_danckwerts_dose():
    # Danckwerts: a half-plane held at c from t = 0, absorbed at a per step.  The
    # plain meshes' errors (tests/test_dose.py) are +9.8 % (8 squares), +2.8 % (16),
    # +0.73 % (32); refining the diffusion of the 8-square strip r times must give
    # the error of 8 * 2^r squares.  The mechanics runs too, with a gain of 1e-6 so
    # that the surface stays the flat strip of the oracle.
    oracle = held_half_plane_dose(**HALF_PLANE)
    steps = round(HALF_PLANE["end_time"] / HALF_PLANE["dt"])
    errors = {}
    for r in (0, 1, 2):
        sc = held_half_plane_scene(8, refinement=r, gain=1e-6)
        for _ in range(steps):
            sc.step()
        s = sc.state
        errors[r] = lumped_mass(s.rest[0], s.triangles) @ s.absorbed[:, 0] / oracle - 1
        # an independent path: the dose of the plain diffusion on the mesh refined r times
        q, T, masks = sc.state.rest[0], sc.state.triangles, sc.state.sources[0]
        for _ in range(r):
            q, T, e = refine_uniform(q, T)
            masks = np.r_[masks, masks[e[:, 0]] & masks[e[:, 1]]]
        plain = source_dose(q, T, sc.step_species, [Source(masks, [HALF_PLANE["concentration"]])],
                            HALF_PLANE["dt"], steps)[0]
        assert errors[r] + 1 == pytest.approx(plain / oracle, rel=1e-6), r
    # measured: +9.76 %, +2.80 %, +0.73 %
    assert errors[0] > 0.08 and 0.02 < errors[1] < 0.035 and 0 < errors[2] < 0.01


def test_the_bulge_with_refined_diffusion_approaches_the_fine_reference():
    # docs/benchmarks.md "Growth loop": reference 112 squares, dt 0.005: dose
    # 0.02310, height ratio 0.2605 (world mid-surface).  The default 20 squares
    # (dt 0.02 here): dose 0.01775 (-23 %), height 0.2018 (-22.5 %).  With the
    # diffusion refined twice, measured: dose 0.02186 (-5.4 %), height 0.2352
    # (-9.7 %): the dose error is gone but for the refinement's own, the rest
    # is the mechanics mesh's.
    ref_dose, ref_height = 0.02310, 0.2605
    out = {}
    for r in (0, 2):
        sc = basic_shape("centre", n=20, dt=0.02, diffusion_refinement=r)
        for _ in range(round(sc.config.end_time / sc.config.dt)):
            sc.step()
        s = sc.state
        out[r] = (lumped_mass(sc.origin, s.triangles) @ s.absorbed[:, 0],
                  shape_summary(s.world_mid, s.triangles, sc.origin, kind="sheet")["height_ratio"])
    assert out[0][0] / ref_dose - 1 < -0.2 and out[0][1] / ref_height - 1 < -0.2
    assert abs(out[2][0] / ref_dose - 1) < 0.07
    assert -0.13 < out[2][1] / ref_height - 1 < -0.07


def test_the_dose_check_names_the_refinement_that_resolves_the_source():
    # the bulge (tests/test_dose.py): +12.3 % on one refinement of the 20 squares;
    # the check refines on: 0.01729, 0.01942, 0.02116, 0.02215 -> changes +12.3,
    # +9.0, +4.7 %: level 2 is the first whose refinement changes it <= 5 %
    report = check_source_dose(basic_shape("centre", n=20))
    assert report["suggested_refinement"] == 2
    doses = report["species"]["growth"]["doses_by_refinement"]
    assert list(doses) == ["0", "1", "2", "3"]
    assert doses["3"] / doses["2"] - 1 == pytest.approx(0.047, abs=0.003)
    (warning,) = dose_warnings(report)
    assert "--set diffusion_refinement=2" in warning and "+4.7 %" in warning
    # the scene refined twice is checked on its own diffusion mesh and not flagged
    again = check_source_dose(basic_shape("centre", n=20, diffusion_refinement=2))
    g = again["species"]["growth"]
    assert again["diffusion_elements"] == 16 * 800 and again["suggested_refinement"] == 2
    assert g["dose"] == pytest.approx(doses["2"], rel=1e-12) and not g["under_resolved"]
    assert dose_warnings(again) == []


def test_resume_with_refined_diffusion_is_bit_identical(tmp_path):
    # the refined field is state (State.morphogen_fine): a checkpoint carries it
    whole = held_half_plane_scene(8, refinement=1)
    run(whole, None, end_time=0.1, progress=False)
    run(held_half_plane_scene(8, refinement=1), tmp_path, end_time=0.05, progress=False)
    resumed = held_half_plane_scene(8, refinement=1)
    run(resumed, tmp_path, end_time=0.1, resume=True, progress=False)
    a, b = whole.state.to_arrays()[0], resumed.state.to_arrays()[0]
    assert a["morphogen_fine"].shape[0] > whole.state.n_nodes
    for key in a:
        assert np.array_equal(a[key], b[key]), key


def test_bad_refinements_are_refused():
    with pytest.raises(ValueError, match=r"diffusion_refinement must be an integer in \[0, 4\], got -1"):
        SceneConfig(diffusion_refinement=-1)
    with pytest.raises(ValueError, match="diffusion_refinement must be an integer"):
        SceneConfig(diffusion_refinement=1.5)


@pytest.mark.parametrize("levels", [1, 2])
def test_a_cut_carries_the_refined_field(levels):
    # an incision duplicates the vertices on the cut; the refined diffusion mesh of
    # the cut mesh has the same vertices, the lips' copies included, so the field
    # is the same function: each refined vertex keeps its value, and the amount
    # (lumped masses of the unchanged surface) is the same to round-off
    from skfgrow.incision import plane_cut_edges
    p, t = mesh.rectangle(6, 6, pattern="alternate")
    sc = Scene(Shell.from_surface(p, t, 0.01), LinearElastic(1e4, 0.3), [Species("g", 1e-2)],
               sources=[MorphogenSource(p[:, 0] < -0.2, {"g": 1.0})],
               config=SceneConfig(diffusion_refinement=levels))
    for _ in range(3):
        sc.step()
    P, fine = sc._refined
    before = lumped_mass(P @ sc.state.rest[0], fine) @ sc.state.morphogen_fine[:, 0]
    positions = P @ sc.state.rest[0]
    value = dict(zip(map(tuple, positions.round(12)), sc.state.morphogen_fine[:, 0]))
    added = sc.incise(plane_cut_edges(sc.origin, sc.state.triangles, (0, 0, 0), (1, 0, 0)))
    P2, fine2 = sc._refined
    u = sc.state.morphogen_fine[:, 0]
    assert added == 7 and len(u) == P2.shape[0] > P.shape[0]
    after = lumped_mass(P2 @ sc.state.rest[0], fine2) @ u
    assert after == pytest.approx(before, rel=1e-13)
    assert all(value[tuple(x)] == v for x, v in zip((P2 @ sc.state.rest[0]).round(12), u))
    assert np.array_equal(sc.state.morphogen[:, 0], u[:sc.state.n_nodes])
    sc.step()                                      # the diffusion runs on the cut mesh
    assert np.all(np.isfinite(sc.state.morphogen_fine))


def test_p1_transfer_reproduces_linear_fields_and_copies_coincident_vertices():
    # oracle: linear (P1) interpolation reproduces every field linear in the
    # coordinates, at any point of a flat mesh, however irregular
    from skfgrow.remesh.transfer import p1_transfer
    rng = np.random.default_rng(3)
    p, t = mesh.rectangle(7, 5, pattern="alternate")
    p = p.copy()
    inner = np.abs(p[:, :2]).max(axis=1) < 0.49
    p[inner, :2] += rng.uniform(-0.03, 0.03, (inner.sum(), 2))
    linear = lambda x: np.c_[1.0 + 2.0 * x[:, 0] - 3.0 * x[:, 1], x[:, 0]]   # noqa: E731
    q = np.c_[rng.uniform(-0.5, 0.5, (3000, 2)), np.zeros(3000)]
    assert np.abs(p1_transfer(p, t, linear(p), q) - linear(q)).max() < 1e-12
    # a point on an old vertex copies its value bit for bit (a remesh's unchanged part)
    u = rng.normal(size=(len(p), 2))
    assert np.array_equal(p1_transfer(p, t, u, p[::-1]), u[::-1])
    # a point beside the surface takes the closest point's value: above the middle of
    # a triangle, the mean of its corners
    c = p[t[5]].mean(axis=0) + [0.0, 0.0, 0.05]
    assert np.allclose(p1_transfer(p, t, u, c[None]), u[t[5]].mean(axis=0), rtol=0, atol=1e-12)


def test_a_remesh_carries_the_refined_field():
    # A remesh builds the refined mesh of the new shell, and each of its vertices
    # takes the old refined field's linear interpolant at its template position
    # (Scene._remesh_fine; the 8-square bulge refined once, remeshed to sizes
    # 0.04-0.1 after 6 steps).  Oracles: a field linear in the template
    # coordinates is carried exactly; every new value is a convex combination of
    # old ones (no new extrema); the amount (integral of u dA over the refined
    # rest surface) is kept to 0.2 % (measured +0.05 %: the new refined mesh is
    # not a refinement of the old one, so the interpolant changes between its
    # vertices; issue 4's target for the shell's own field is 1 %,
    # tests/test_scene_remesh.py); the shell's morphogen is the refined field at
    # its vertices, as after every diffusion step; the loop goes on.
    res = refined_field_through_remesh()
    scene, s = res["scene"], res["scene"].state
    assert scene.remesh_reports[-1].changed and s.n_elements != 2 * 8 * 8
    P2, fine2 = scene._refined
    assert P2.shape == (len(s.morphogen_fine), s.n_nodes) and len(fine2) == 4 * s.n_elements
    assert res["before"] > 0 and res["high"] > res["low"]
    assert res["after"] == pytest.approx(res["before"], rel=2e-3)
    assert res["low"] - 1e-15 <= s.morphogen_fine.min() and s.morphogen_fine.max() <= res["high"] + 1e-15
    assert np.array_equal(s.morphogen, s.morphogen_fine[:s.n_nodes])
    f = lambda x: (0.3 + 0.7 * x[:, 0] - 0.2 * x[:, 1])[:, None]   # noqa: E731
    linear = refined_field_through_remesh(f)["scene"]
    assert np.abs(linear.state.morphogen_fine - f(linear._refined[0] @ linear.origin)).max() < 1e-12
    for _ in range(3):
        scene.step()
    assert np.all(np.isfinite(scene.state.morphogen_fine)) and scene.state.morphogen_fine.max() > 0


def test_resume_through_a_remesh_with_refined_diffusion_is_bit_identical(tmp_path):
    # the first remesh (step 0) changes the mesh, so the checkpoint holds the refined
    # field of a remeshed mesh; a resume rebuilds that refined mesh from the saved
    # triangles (Scene._refresh_refinement), not the constructor's
    def scene():
        return basic_shape("centre", n=8, diffusion_refinement=1, remesh_interval=0.03,
                           remesh=RemeshConfig(size_min=0.04, size_max=0.1))
    whole = scene()
    run(whole, None, end_time=0.12, progress=False)
    assert whole.remesh_reports[0].changed and whole.state.n_elements != 2 * 8 * 8
    run(scene(), tmp_path, end_time=0.06, checkpoint_interval=3, progress=False)
    resumed = scene()
    run(resumed, tmp_path, end_time=0.12, resume=True, progress=False)
    a, b = whole.state.to_arrays()[0], resumed.state.to_arrays()[0]
    assert a["morphogen_fine"].shape[0] > whole.state.n_nodes
    for key in a:
        assert np.array_equal(a[key], b[key]), key
