"""The adaptive-remeshing demo cases: delicate wrinkle (thesis 4.3), fruit (4.4)
and the thin basic shapes crater, ripples, grooves (4.1), on reduced settings.

Oracles: Gauss's theorema egregium for the crater (centre growth of a flat
sheet gives positive integrated Gaussian curvature there), similarity for
the fruit (isotropic growth of a closed sphere is a pure scaling, so any
flattening comes from the anisotropy), counting for the mesh density
(elements per unit template area of a uniform grid is known exactly) and the
thesis's own descriptions (figs. 4.1, 4.3, 4.4: refined centre and coarse
boundary, a flattened sphere with polar navels, ripples along the edge,
grooves across the grown band).  The reduced settings (shorter runs, larger
time step for the fruit) are stated per test; the default runs' figures are
in the case docstrings.
"""
import json

import numpy as np
import pytest

from skfgrow import mesh as meshes
from skfgrow.cli import load_case
from skfgrow.measures import (boundary_region, centre_region, element_density,
                              element_density_ratio, navel_depth)
from skfgrow.runner import run


def _run(case, tmp_path, **overrides):
    module = load_case(f"cases/{case}.py")
    scene = module.build(**overrides)
    out = tmp_path / case
    run(scene, out, progress=False, checkpoint_interval=0)
    return scene, json.loads((out / "summary.json").read_text())


# ------------------------------------------------------------------ measures (fast)

def test_element_density_of_a_uniform_grid_is_exact():
    # rectangle(n, n) of the unit square has 2 n^2 triangles of equal area 1 / (2 n^2):
    # every region's density is 2 n^2 (to rounding) and the centre/boundary ratio 1
    for n in (10, 20):
        p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
        centre = centre_region(p, 0.5)
        band = boundary_region(p, t, 0.2)
        assert element_density(t, p, centre) == pytest.approx(2 * n * n, rel=1e-12)
        assert element_density(t, p, band) == pytest.approx(2 * n * n, rel=1e-12)
        assert element_density_ratio(t, p) == pytest.approx(1.0, rel=1e-12)
    # refining the centre 4:1 (midpoint subdivision of the faces inside it) quadruples its density
    p, t = meshes.rectangle(8, 8, 1.0, 1.0, pattern="alternate")
    inside = np.all(np.linalg.norm(p[t][:, :, :2], axis=2) < 0.3, axis=1)
    e, te = meshes.edges(t[inside])
    mids = 0.5 * (p[e[:, 0]] + p[e[:, 1]])
    q = np.r_[p, mids]
    m = len(p) + te
    a, b, c = t[inside].T
    fine = np.r_[np.c_[a, m[:, 0], m[:, 2]], np.c_[m[:, 0], b, m[:, 1]], np.c_[m[:, 2], m[:, 1], c],
                 np.c_[m[:, 0], m[:, 1], m[:, 2]]]
    t2 = np.r_[t[~inside], fine]
    mask = np.linalg.norm(q[:, :2], axis=1) < 0.3
    assert element_density(t2, q, mask) == pytest.approx(4 * 2 * 64, rel=1e-12)


def test_navel_depth_of_sphere_and_dimpled_sphere():
    # a sphere's poles are its extreme points: depth 0 exactly; pushing both pole
    # vertices in by delta leaves the next ring highest: depth = ring height - (R - delta)
    R, delta = 0.5, 0.05
    p, t = meshes.icosphere(R, 3)
    assert navel_depth(p) == 0.0
    q = p.copy()
    poles = np.flatnonzero(np.isclose(np.abs(p[:, 1]), R))
    assert len(poles) == 2
    q[poles, 1] -= np.sign(q[poles, 1]) * delta
    ring = np.sort(p[:, 1])[-2]
    assert navel_depth(q) == pytest.approx(ring - (R - delta), rel=1e-12)


# ------------------------------------------------------------------ cases (slow)

@pytest.mark.slow
def test_delicate_wrinkle_refines_the_centre_and_keeps_the_boundary_coarse(tmp_path):
    # Reduced: 1 s of the default 3 s (the thesis's fig. 4.3 B: "after 1 second the
    # sheet remains flat but the remesher anticipates buckling by increasing the
    # mesh resolution in the center").  Start: 10 x 10 squares = 200 elements.
    scene, s = _run("delicate_wrinkle", tmp_path, end_time=1.0)
    assert s["status"] == "finished"
    assert s["history"][0]["elements"] == 200
    last = s["history"][-1]
    assert last["element_density_ratio"] >= 5.0
    # the boundary band stays coarse: far below the density of a uniform mesh of
    # edge size_min = 0.01, 4 / (sqrt(3) 0.01^2) = 23094 per unit area (measured
    # 730 at 1 s; the centre 18802, 4758 elements in all; with source_region=True,
    # the disk re-evaluated on every mesh: 813, 58436, 12758)
    assert last["element_density_boundary"] <= 0.1 * 4 / (np.sqrt(3) * 0.01 ** 2)


@pytest.mark.slow
def test_fruit_isotropic_growth_is_a_similarity(tmp_path):
    # Negative control of the fruit's anisotropy: isotropic in-plane growth of a
    # closed sphere is compatible with a larger sphere, so its shape must not
    # change (oracle: similarity); 2 subdivisions, 0.5 s, no remeshing.
    scene, s = _run("fruit", tmp_path, subdivisions=2, growth="ISO", remesh=False, end_time=0.5)
    m = s["measures"]
    # the summary measures the mid-surface, half the thickness (0.1) inside the
    # template sphere of radius 0.5
    area0 = 4 * np.pi * (0.5 - 0.05) ** 2
    # it did grow (measured: +2.6 % of the mid-surface's area at 0.5 s; +2.2 % of the
    # front face's against 4 pi 0.5^2)
    assert m["area"] >= 1.015 * area0
    assert m["principal_axes_ratio"] <= 1e-3


@pytest.mark.slow
def test_fruit_flattens_along_the_polar_axis(tmp_path):
    # Reduced: dt 0.02 s, 2.5 s of 20 s.  PER growth about the y axis widens the
    # equator: the axes ratio passes 10 % (measured on the mid-surface, as the
    # summary: 0.105 at 1.5 s in the default run) with y the
    # short axis; the navels form later (2 % of the radius at 17 s).
    scene, s = _run("fruit", tmp_path, dt=0.02, end_time=2.5)
    assert s["status"] == "finished"
    assert s["measures"]["principal_axes_ratio"] >= 0.10
    p = scene.state.world[0]
    extent = np.ptp(p, axis=0)
    assert extent[1] <= 0.9 * min(extent[0], extent[2])


@pytest.mark.slow
def test_crater_refines_and_keeps_positive_centre_curvature(tmp_path):
    # Reduced: 1 s of 5 s.  Centre growth of a flat sheet: positive integrated
    # Gaussian curvature in the centre (theorema egregium); the 200-element start
    # refines where the disk is compressed.
    scene, s = _run("crater", tmp_path, end_time=1.0)
    assert s["status"] == "finished"
    assert s["measures"]["gaussian_curvature_centre"] > 0
    assert s["history"][0]["elements"] == 200 and s["elements"] >= 10 * 200
    assert s["equilibrium"]["corrections"] >= 50 and s["equilibrium"]["dropped"] == 0
    # with its two equilibrium corrections per step it keeps up with its growth:
    # 0.1218 high at 1 s (with the held set carried as a flag, source_region=False:
    # 0.1095, and up to four or eight corrections 0.1051, 0.1056); the next test's
    # thesis dynamics stay below CRATER_LAG_HEIGHT, 1/1.5 of this bound
    assert s["measures"]["height_ratio"] >= CRATER_HEIGHT


#: height / size bounds of the crater at 1 s: with its corrections at least the
#: first, with the thesis's single damped step at most the second (1.5 times less)
CRATER_HEIGHT, CRATER_LAG_HEIGHT = 0.1, 0.1 / 1.5


@pytest.mark.slow
def test_crater_with_the_thesis_dynamics_lags_behind_its_growth(tmp_path):
    # Known lag, shown (docs/method.md, "Thin sheets lag behind their growth"): with the
    # thesis's single damped step (no equilibrium corrections) the same sheet is 0.0546
    # high at 1 s against 0.1218 with the case's two corrections per step, and its rest
    # directors lag behind the turning mid-surface: median tilt 16.8 deg (with the
    # corrections 13.4).  (With the held set as a flag: 0.0609 / 0.1095, 15.3 / 12.3.)
    _, lag = _run("crater", tmp_path, end_time=1.0, equilibrium_iterations=0)
    assert lag["measures"]["height_ratio"] <= CRATER_LAG_HEIGHT
    assert lag["measures"]["gaussian_curvature_centre"] > 0
    assert lag["resolution"]["director_tilt_median_deg"] > 10.0


@pytest.mark.slow
def test_the_unstabilised_crater_keeps_its_directors_on_the_normal(tmp_path):
    # The tilt of the thesis-dynamics crater (previous test) is mostly the element's
    # shear stabilisation (t^2 / (t^2 + 0.2 h^2), about 1e-4 of the shear stiffness
    # here): the unstabilised MITC3 keeps it within 3.7 deg on the same scene (at the
    # price of bending locking at L/t >= 1000).
    _, u = _run("crater", tmp_path, end_time=1.0, formulation="ans-unstabilised",
                equilibrium_iterations=0)
    assert u["resolution"]["director_tilt_median_deg"] < 6.0
    assert u["measures"]["gaussian_curvature_centre"] > 0


@pytest.mark.slow
def test_ripples_ripple_the_edge(tmp_path):
    # Reduced: 1 s of 5 s.  Many waves along the grown edge y = -0.5 (measured 11
    # turning points at 0.5-4.5 s, 10 at 5 s) and negative curvature at the rim.
    scene, s = _run("ripples", tmp_path, end_time=1.0)
    assert s["status"] == "finished"
    # the waves are real, not the 1e-8 imperfection's noise (which the count sees at t = 0)
    assert s["history"][-1]["edge_extrema"] >= 6
    assert s["history"][-1]["edge_height"] >= 1e3 * s["history"][0]["edge_height"]
    assert s["measures"]["gaussian_curvature_boundary"] < 0


@pytest.mark.slow
def test_grooves_form_a_row_across_the_band(tmp_path):
    # Reduced: 1 s of 5 s.  The band |y| < 0.1, compressed along x, buckles into a
    # row of grooves: many turning points of the height along its centre line
    # (measured 7 at 0.5 and 1 s, from 0.1 s on 7-9) while the ends of the strip
    # stay flat.
    scene, s = _run("grooves", tmp_path, end_time=1.0)
    assert s["status"] == "finished"
    assert s["history"][-1]["band_extrema"] >= 6
    assert s["history"][-1]["band_height"] >= 1e3 * s["history"][0]["band_height"]
    st = scene.state
    far = np.abs(scene.origin[:, 1]) > 1.0
    near = np.abs(scene.origin[:, 1]) < 0.2
    z = st.world[0][:, 2]
    assert np.ptp(z[far]) <= 0.1 * np.ptp(z[near])
