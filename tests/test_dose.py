"""The source-dose resolution check (skfgrow.dose) and uniform refinement.

Oracles: an exact closed form for a hold that covers the whole surface
(no flux: every vertex is held, so the dose is pure bookkeeping of the
window and the absorption order), and the Danckwerts solution for a
half-plane held at a fixed concentration with first-order absorption
(P. V. Danckwerts, Trans. Faraday Soc. 47 (1951) 1014; J. Crank, The
Mathematics of Diffusion, 2nd ed., 1975, section 14.2), evaluated by
quadrature in :func:`skfgrow.verification.held_half_plane_dose`.
"""

import json

import numpy as np
import pytest

from skfgrow.demos import basic_shape
from skfgrow.diffusion import Source
from skfgrow.dose import DOSE_TOLERANCE, check_source_dose, dose_warnings, source_dose
from skfgrow.growth import Species
from skfgrow.mesh import (edges, icosphere, refine_uniform, triangle_areas, triangle_normals,
                          validate_surface)
from skfgrow.runner import run
from skfgrow.verification import HALF_PLANE, held_half_plane_dose, held_half_plane_scene


# ---------------------------------------------------------------- refinement

def test_refine_uniform_keeps_the_surface_and_its_orientation():
    p, t = icosphere(1.0, 2)
    P, T, e = refine_uniform(p, t)
    validate_surface(P, T)
    assert P.shape == (len(p) + len(edges(t)[0]), 3) and T.shape == (4 * len(t), 3)
    np.testing.assert_array_equal(P[:len(p)], p)          # old vertices keep their indices
    m = len(t)
    # children lie in their parent's plane and keep its orientation; areas add up
    # (the midpoints are on the chords: the same piecewise flat surface)
    normals = triangle_normals(p, t)
    for k in range(4):
        np.testing.assert_allclose(triangle_normals(P, T[k * m:(k + 1) * m]), normals, atol=1e-13)
    areas = triangle_areas(P, T).reshape(4, m)
    np.testing.assert_allclose(areas.sum(axis=0), triangle_areas(p, t), rtol=1e-13)
    np.testing.assert_allclose(areas[3], areas[0], rtol=1e-13)        # midpoint split: four equal
    # a linear field refines exactly by averaging its edge ends (the flag rule's sibling)
    f = p @ np.array([0.3, -1.2, 2.0])
    np.testing.assert_allclose(np.r_[f, 0.5 * (f[e[:, 0]] + f[e[:, 1]])], P @ np.array([0.3, -1.2, 2.0]),
                               atol=1e-14)


# ---------------------------------------------------------------- dose oracles

def test_a_hold_over_the_whole_surface_gives_the_closed_form_dose():
    # every vertex held at c during [0, 1 s): the field stays uniform, so the
    # dose is A c [a N_w + (1 - a)(1 - (1 - a)^(N - N_w))] with N_w the steps
    # whose end time lies in the window (Source: held at t + dt), exactly
    p, t = icosphere(0.5, 2)
    a, c, dt, n = 0.02, 0.7, 0.01, 150
    species = [Species("g", 1e-3, growth="ISO", subtype="stretch", absorption=a)]
    hold = [Source(np.ones(len(p), bool), [c], 0.0, 1.0)]
    held_steps = 99                                   # end times 0.01 .. 0.99 < 1
    area = triangle_areas(p, t).sum()
    exact = area * c * (a * held_steps + (1 - a) * (1 - (1 - a) ** (n - held_steps)))
    dose = source_dose(p, t, species, hold, dt, n)
    assert dose[0] == pytest.approx(exact, rel=1e-12)
    P, T, _ = refine_uniform(p, t)                    # no rim: refinement changes nothing
    fine = source_dose(P, T, species, [Source(np.ones(len(P), bool), [c], 0.0, 1.0)], dt, n)
    assert fine[0] == pytest.approx(exact, rel=1e-12)


C, DT, T_END = HALF_PLANE["concentration"], HALF_PLANE["dt"], HALF_PLANE["end_time"]
_strip_scene = held_half_plane_scene


def test_the_dose_converges_to_the_danckwerts_solution_and_the_check_sees_the_error():
    oracle = held_half_plane_dose(**HALF_PLANE)
    errors = []
    for nx in (8, 16, 32, 64):                        # edges 0.05 .. 0.00625; sqrt(D t) = 0.032
        s = _strip_scene(nx)
        errors.append(source_dose(s.state.rest[0], s.state.triangles, s.step_species,
                                  [Source(s.state.sources[0], [C])], DT, round(T_END / DT))[0] / oracle - 1)
    errors = np.array(errors)
    # measured: +9.8 %, +2.8 %, +0.73 %, +0.19 %: second order in the edge length, to
    # the oracle within 0.2 % on the finest (the rest is the time step's O(dt))
    assert errors[0] > 0.05 and abs(errors[-1]) < 3e-3
    assert np.all(errors[:-1] / errors[1:] > 3.0)
    # the check's change on one refinement is what the mesh's error is, less
    # the refined mesh's own (for second order: 3/4 of it): a lower bound
    # of the right size, and the flag is raised where the error exceeds 5 %
    for nx, err in zip((8, 16, 32), errors):
        r = check_source_dose(_strip_scene(nx))["species"]["g"]
        change = r["relative_change"]
        assert -err <= change <= -0.6 * err, (nx, change, err)
        assert r["under_resolved"] == (abs(change) > DOSE_TOLERANCE)
    assert check_source_dose(_strip_scene(8))["species"]["g"]["under_resolved"]
    assert not check_source_dose(_strip_scene(16))["species"]["g"]["under_resolved"]


def test_a_line_of_held_vertices_is_reported_as_setting_the_dose_by_its_area():
    # exact oracle: with D = 0 nothing leaves the held vertices, each absorbs a c per
    # step, so the dose is N a c A_held with A_held the lumped area of the held line
    # x = 0 of the strip: w dx / 2 (a third of each incident triangle, whatever the
    # diagonals), halved by every refinement -- a change of exactly -50 %, all of
    # it absorbed on the held vertices.  The thesis's ripple cascade holds its edge
    # the same way (ablation A, D = 1e-5: 99.75 % on the held vertices, the dose
    # 0.0561, 0.0282, 0.0145, 0.0081 over 0-3 refinements).
    nx, w, a, c, n = 8, HALF_PLANE["width"], HALF_PLANE["absorption"], C, round(T_END / DT)
    report = check_source_dose(_strip_scene(nx, diffusion=0.0, held_length=0.0))
    r = report["species"]["g"]
    assert r["dose"] == pytest.approx(n * a * c * w * (HALF_PLANE["free_length"] / nx) / 2, rel=1e-12)
    assert r["relative_change"] == pytest.approx(-0.5, abs=1e-12)
    assert r["held_share"] == pytest.approx(1.0, abs=1e-12) and r["held_share_refined"] == pytest.approx(1.0)
    # refining on would only halve it again: the check stops after one split
    assert report["suggested_refinement"] is None and report["stopped_by_held_share"] == ["g"]
    assert list(r["doses_by_refinement"]) == ["0", "1"]
    (warning,) = dose_warnings(report)
    assert "-50.0 %" in warning and "100.0 % of it is absorbed on the held vertices" in warning
    assert "MorphogenSource.region" in warning and "diffusion front" not in warning


# ---------------------------------------------------------------- the bulge

def test_the_bulge_on_the_thesis_grid_is_reported_under_resolved():
    # thesis 4.1 bulge: D = 1e-3, held r < 0.1 for 1 s, 20 x 20 squares (edges
    # 0.05 against sqrt(D t) = 0.032).  The source carries its disk (region), so
    # the refined mesh holds the disk sampled on its own vertices.  Measured:
    # dose change on one refinement +12.3 % on 20 squares, +8.8 % on 56, +4.8 %
    # on 80, +1.4 % on 112.
    coarse = check_source_dose(basic_shape("centre", n=20))
    r = coarse["species"]["growth"]
    assert r["under_resolved"] and 0.08 < r["relative_change"] < 0.18
    assert r["diffusion_length"] == pytest.approx(np.sqrt(1e-3 * 1.0))
    assert coarse["rim_edge_length"] == pytest.approx(0.0589, abs=1e-4)
    (warning,) = dose_warnings(coarse)
    assert "'growth'" in warning and "+12.3 %" in warning and "narrower" in warning and "refine" in warning
    # the front's error, not the held set's: measured 17 % of the dose absorbed on the
    # held vertices (15 % after one split), below HELD_SHARE
    assert 0.1 < r["held_share"] < 0.25 and "held vertices themselves" not in warning
    assert coarse["stopped_by_held_share"] == [] and len(r["doses_by_refinement"]) > 2
    fine = check_source_dose(basic_shape("centre", n=112))
    f = fine["species"]["growth"]
    assert not f["under_resolved"] and dose_warnings(fine) == [] and abs(f["relative_change"]) < 0.03
    # not a false alarm: the 20-square dose is 23 % below that of the refined
    # 112-square mesh (224 squares' worth; an independent 160-square grid gives
    # 0.02215 against its 0.0226), and the check's +12.3 % is a lower bound of it
    assert r["dose"] / f["dose_refined"] - 1 < -0.2
    assert r["relative_change"] < f["dose_refined"] / r["dose"] - 1
    # without the region (the held vertices as a flag) the check sees the front's
    # resolution only, with the opposite sign: -13.9 %, still flagged
    flag = check_source_dose(basic_shape("centre", n=20, source_region=False))["species"]["growth"]
    assert flag["under_resolved"] and -0.20 < flag["relative_change"] < -0.10
    assert flag["dose"] == r["dose"]


def test_a_long_run_is_checked_in_longer_steps():
    # above CHECK_BUDGET (refined elements x steps) the check steps k dt, absorbing
    # per step what k of the run's steps absorb; the bulge: 3200 x 500 = 1.6e6
    one = check_source_dose(basic_shape("centre", n=20))
    ten = check_source_dose(basic_shape("centre", n=20), budget=1.6e5)
    assert (one["step_factor"], ten["step_factor"]) == (1, 10) and ten["check_dt"] == pytest.approx(0.1)
    assert ten["steps"] == one["steps"] == 500
    # measured +12.3 % and +12.0 %: the mesh's error, not the step's
    a, b = one["species"]["growth"], ten["species"]["growth"]
    assert abs(b["relative_change"] - a["relative_change"]) < 0.01
    assert b["dose"] == pytest.approx(a["dose"], rel=0.05) and b["under_resolved"]


def test_the_check_says_when_it_does_not_apply():
    thin = check_source_dose(basic_shape("centre", thin=True))  # remeshed: its sizing sets the resolution
    assert not thin["checked"] and "remeshed" in thin["reason"] and dose_warnings(thin) == []
    assert "no source" in check_source_dose(_strip_scene(8), end_time=0.0)["reason"]
    late = check_source_dose(_strip_scene(8, window=(2.0, 3.0)))   # its window opens after the run
    assert not late["checked"] and "no source" in late["reason"]
    s = _strip_scene(8)
    s.step()
    with pytest.raises(ValueError, match="before its first step"):
        check_source_dose(s)


# ---------------------------------------------------------------- the runner

def test_the_run_records_the_check_and_a_resume_keeps_it(tmp_path):
    scene = _strip_scene(8)
    summary = run(scene, tmp_path / "a", end_time=0.2, progress=False, measures=False)
    report = summary["source_dose"]
    assert report["checked"] and report["steps"] == 20
    assert report["species"] == check_source_dose(_strip_scene(8), end_time=0.2)["species"]
    assert dose_warnings(report) and summary["warnings"][0] == dose_warnings(report)[0]
    stored = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert stored["source_dose"]["species"]["g"]["dose"] == report["species"]["g"]["dose"]
    # resumed: the report of the run's start comes back from the checkpoint
    run(_strip_scene(8), tmp_path / "b", end_time=0.1, progress=False, measures=False)
    resumed = run(_strip_scene(8), tmp_path / "b", end_time=0.2, resume=True, progress=False,
                  measures=False)
    assert resumed["source_dose"]["species"] == check_source_dose(_strip_scene(8), end_time=0.1)["species"]
    off = run(_strip_scene(8), None, end_time=0.02, progress=False, measures=False, source_check=False)
    assert not off["source_dose"]["checked"] and not any("source" in w for w in off["warnings"])
