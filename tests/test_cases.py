"""The thesis's basic shapes and curling sheet, run from their case scripts.

Assertions are on summary.json as the runner writes it (issue 3, "Basic shapes").
Qualitative oracles: Gauss's theorema egregium -- centre growth of a flat sheet
must produce positive Gaussian curvature (a dome), boundary growth negative
(a saddle); a strip grown along its middle band forms a ridge curved across
the strip.  The curling sheet must roll at least half a turn.
"""
import json

import numpy as np
import pytest

from skfgrow.cli import load_case
from skfgrow.runner import run

pytestmark = pytest.mark.slow


def _run(case, tmp_path, **overrides):
    module = load_case(f"cases/{case}.py")
    scene = module.build(**overrides)
    out = tmp_path / case
    run(scene, out, progress=False, checkpoint_interval=0)
    return json.loads((out / "summary.json").read_text())


def test_bulge_grows_a_dome(tmp_path):
    s = _run("bulge", tmp_path)
    m = s["measures"]
    assert s["status"] == "finished"
    assert m["gaussian_curvature_centre"] > 0
    assert m["height_ratio"] >= 0.05


def test_saddle_has_negative_centre_curvature(tmp_path):
    s = _run("saddle", tmp_path)
    assert s["measures"]["gaussian_curvature_centre"] < 0


@pytest.mark.xfail(strict=True, reason="target not met: the band arches along its length about "
                   "as strongly as it curves across (default 20 x 80, mid-surface: across 1.73, along "
                   "1.88 1/m in the centre, ratio 0.917; front face 0.90; 10 x 40: 0.87), as the first buckling mode of "
                   "the layout does (FvK oracle: 0.935; tests/test_buckling.py), and past the "
                   "onset the nonlinear FvK plate's ratio falls to ~0.7 (verification.md section 10)")
def test_arc_ridge_is_curved_across_the_strip(tmp_path):
    # on 10 x 40 squares to keep the suite short; the default 20 x 80 run gives the same
    # picture (across 1.86, along 2.06; docs/cases/arc_ridge.md).  The independent
    # oracle (skfgrow/buckling.py) puts the ratio of this layout's first buckling mode
    # at 0.935, whatever E and the thickness: docs/verification.md section 9.
    s = _run("arc_ridge", tmp_path, n=10)
    m = s["measures"]
    assert abs(m["curvature_across_centre"]) >= 3 * abs(m["curvature_along_centre"])


@pytest.mark.parametrize("bend_gain,sharp", [(0.3, False), (0.6, True)])
def test_a_bend_species_across_the_band_sharpens_the_arc_ridge(tmp_path, bend_gain, sharp):
    # Not the thesis's scene: a second morphogen on the band's source, bend subtype across
    # it (PAR = y; skfgrow.demos.basic_shape's bend_gain).  It curls the band about the x axis
    # and flattens its arch along it.  Measured on 10 x 40 squares, across / along in the
    # centre: gain 0.3 -> 2.15 / 1.35 = 1.59, 0.6 -> 3.51 / 0.72 = 4.88, 1.0 -> 18.5 (20 x 80: 1.64,
    # 4.81, 21.8; 0.45 -> 2.54).  Gain 0.3 is the control: a weaker fold stays below 3x.
    s = _run("arc_ridge", tmp_path, n=10, bend_gain=bend_gain)
    m = s["measures"]
    assert s["status"] == "finished"
    ratio = abs(m["curvature_across_centre"]) / abs(m["curvature_along_centre"])
    assert (ratio >= 3.0) == sharp


def test_the_bend_species_is_added_only_when_asked_and_checked():
    from skfgrow.demos import basic_shape
    assert [sp.name for sp in basic_shape("strip", n=4).species] == ["growth"]  # the thesis's scene
    bend = basic_shape("strip", n=4, bend_gain=0.6).species[1]
    assert (bend.name, bend.growth, bend.subtype, bend.gain) == ("bend", "PAR", "bend", 0.6)
    for bad in (float("nan"), "0.6x", True):
        with pytest.raises(ValueError, match="bend_gain"):
            basic_shape("strip", n=4, bend_gain=bad)


def test_an_under_resolved_run_says_so(tmp_path):
    # Negative control for the resolution check (skfgrow.measures.mesh_resolution): the thin
    # ripples (L/t = 1e4) on a fixed 8 x 8 mesh buckle at the scale of one element -- their
    # surface turns by a median 13.8 deg across an edge at t = 5 s -- and the summary warns;
    # on 16 x 16 the median is 5.6 deg and it does not.  (The remeshed default ends at 1.8.)
    # Measured with the thesis's single damped step (no equilibrium corrections).
    coarse = _run("ripples", tmp_path / "coarse", n=8, remesh=None, equilibrium_iterations=0)
    fine = _run("ripples", tmp_path / "fine", n=16, remesh=None, equilibrium_iterations=0)
    assert coarse["resolution"]["bend_angle_median_deg"] > 10.0
    assert any(w.startswith("under-resolved:") for w in coarse["warnings"])
    assert fine["resolution"]["bend_angle_median_deg"] < 10.0
    assert not any(w.startswith("under-resolved:") for w in fine["warnings"])


def test_curling_sheet_rolls_half_a_turn(tmp_path):
    s = _run("curling_sheet", tmp_path)
    assert s["measures"]["rolled_angle_deg"] >= 180.0


@pytest.mark.parametrize("case,key,tol,n", [("bulge", "height_ratio", 0.02, 16),
                                            ("curling_sheet", "rolled_angle_deg", 0.03, 10)])
def test_halving_the_time_step(tmp_path, case, key, tol, n):
    # coarser meshes keep the suite short (the test is about the time discretisation):
    # the curling sheet on 10 x 10, the bulge on 16 x 16 -- on 10 x 10 the bulge barely
    # buckles (height 1 %) and its height is then onset-sensitive (measured on 20 x 20:
    # 0.19917 at dt = 0.01 s, 0.19998 at 0.005 s)
    a = _run(case, tmp_path / "a", n=n)["measures"][key]
    b = _run(case, tmp_path / "b", n=n, dt=0.005)["measures"][key]
    assert abs(b - a) <= tol * abs(b), (a, b)


def test_incision_releases_residual_stress(tmp_path):
    # thesis 4.7: "the residual stress ... dissipates after each incision".  On the thesis's
    # 16 x 16 mesh with 4 s of growth and 2 s relaxations (dt 0.02) to keep the suite short;
    # the default run (32 x 32, 10 s each) is on docs/cases/incision.md.  Growth stops at the
    # first cut, so any drop is released stress.  The cut mechanics against the analytic
    # opening-angle ring: tests/test_incision.py.
    s = _run("incision", tmp_path, n_around=16, n_along=16, grow_time=4.0, relax_time=2.0, dt=0.02)
    assert s["status"] == "finished"
    rows = {round(r["time"], 6): r for r in s["history"]}
    grown, cut1, cut2 = rows[4.0], rows[6.0], rows[8.0]
    assert s["nodes"] > 16 * 17                    # the cuts added vertices
    for key in ("residual_stress_mean", "residual_stress_median"):
        assert cut1[key] <= 0.9 * grown[key], (key, grown[key], cut1[key])
        assert cut2[key] < cut1[key], (key, cut1[key], cut2[key])


@pytest.mark.parametrize("contact", [True, False])
def test_confined_growth_stays_inside_its_sphere(tmp_path, contact):
    # thesis 4.9 on coarse leaflets (4 segments a side, dt 0.02) to keep the suite short:
    # by 20 s the leaflets have grown to the sphere (radius 2).  With contact every
    # mid-surface vertex stays inside it (the facets' inradius is below 2, so
    # max_radius < 2 is implied); without (the thesis's bottom row) they pass through it.
    s = _run("confined_growth", tmp_path, n=4, dt=0.02, end_time=20.0, contact=contact)
    reach = max(r["max_radius"] for r in s["history"])
    if contact:
        assert s["status"] == "finished"
        assert s["contact"]["steps_with_contact"] > 0
        assert 1.9 < reach < 2.0, reach
        # and it kept moving against its contacts: without the pressing-force floor
        # of the barrier stiffness (skfgrow/collisions.py) the leaflets freeze from
        # 19 s on, steps keeping 1.8e-4 of their motion, a pair stuck at min_distance
        # + 1e-9, and the run "finishes" with nothing moving (measured with: 0.064)
        assert s["contact"]["min_step_fraction"] > 0.01, s["contact"]
    else:
        assert reach > 2.05, reach


def test_ripple_bouquet_layout():
    # thesis 4.8: five nested perforated caps (annuli: Euler characteristic 0, two rims
    # each) on spheres of radius 1 + i/3, morphogen held on every rim
    from skfgrow import mesh
    scene = load_case("cases/ripple_bouquet.py").build(n_rings=4)
    s = scene.state
    assert mesh.euler_characteristic(s.triangles) == 0
    assert len(mesh.boundary_loops(s.triangles)) == 10
    mid = 0.5 * (s.rest[0] + s.rest[1])
    radii = np.unique(np.round(np.linalg.norm(mid, axis=1), 2))
    assert np.allclose(radii, 1 + np.arange(5) / 3, atol=0.01)
    assert np.array_equal(s.sources[0], mesh.boundary_vertices(s.triangles, s.n_nodes))
    assert scene.config.collisions is not None and scene._contact.dmin == pytest.approx(1e-3)
