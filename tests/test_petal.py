"""The tutorial's scene of one's own (cases/petal.py, docs/your_scene.md), from its mesh file.

Oracles:
- uniform PAR growth of a free flat sheet is compatible, so the stress-free
  shape is the affine stretch diag(lambda, 1, 1) of the template, lambda the
  product of the per-step stretches 1 + gain * (absorbed increment), the
  increments a (1 - a)**k u0 of a bath u0 that only the absorption depletes
  (the Laplacian of a uniform field is zero); with equilibrium corrections
  the run must reach it (negative control: the thesis's single damped step
  lags behind it);
- a production source releases rate x area x dt per step whatever the mesh
  and the diffusion, so with the growth switched off (gain 0) the dose follows
  the recurrence of :func:`skfgrow.verification.produced_dose` exactly, the
  area being the region's coverage of the template (tests/test_production.py);
- pinned vertices do not move;
- dimensional analysis: with every length scaled with the mesh, the
  equilibrium shape is the same at any size (the corrections reach it; the
  thesis's damped step, whose density and damping have units, does not);
- Gauss: a margin that grows more than the blade inside it leaves the blade
  with negative Gaussian curvature (the thesis's saddle, on a curved outline).
"""
from pathlib import Path

import numpy as np
import pytest

from skfgrow.cli import load_case
from skfgrow.mesh import triangle_areas
from skfgrow.runner import run
from skfgrow.scene import region_coverage
from skfgrow.verification import produced_dose

CASE = Path(__file__).resolve().parents[1] / "cases" / "petal.py"


def build(**overrides):
    return load_case(CASE).build(**overrides)


def stretch_of(template, world):
    """Affine fit world ~ template @ L + c over the (k, 3) points: the symmetric
    stretch sqrt(L^T L) of its in-plane part (2, 2) and the fit's largest residual."""
    A = np.column_stack([template, np.ones(len(template))])
    M, *_ = np.linalg.lstsq(A, world, rcond=None)
    L = M[:2, :2]
    w, V = np.linalg.eigh(L.T @ L)
    return V @ np.diag(np.sqrt(w)) @ V.T, float(np.abs(A @ M - world).max())


@pytest.mark.parametrize("corrections", [3, 0])
def test_a_bath_of_elongation_morphogen_stretches_the_petal_along_its_axis_exactly(corrections):
    u0, steps, a = 5.0, 20, 0.001
    scene = build(bath=u0, equilibrium_iterations=corrections, equilibrium_tolerance=0.0, imperfection=0.0)
    for _ in range(steps):
        scene.step()
    lam = np.prod(1.0 + a * (1.0 - a) ** np.arange(steps) * u0)      # 1.10386
    S, residual = stretch_of(scene.origin, scene.state.world[0])
    if corrections:
        # measured: |S00 - lam| 1.8e-12, S11 - 1 < 1e-12, S01 -2.9e-8 (the free
        # body's round-off rotation, 5e-7 rad, turns the global polarity against
        # the material by that much), residual 6e-16
        assert S[0, 0] == pytest.approx(lam, rel=1e-9)
        assert S[1, 1] == pytest.approx(1.0, abs=1e-9)
        assert abs(S[0, 1]) <= 1e-6 and residual <= 1e-10
        thickness = np.linalg.norm(scene.state.world[0] - scene.state.world[1], axis=1)
        np.testing.assert_allclose(thickness, 0.01, rtol=1e-9)
    else:
        # the thesis's damped step: a quarter of the growth not yet reached (measured 24.6 %)
        assert (lam - S[0, 0]) / (lam - 1.0) > 0.1


def test_the_produced_dose_on_the_read_mesh_follows_the_recurrence_and_pins_hold():
    steps, dt, a = 30, 0.01, 0.001
    # no imperfection: production is per unit of current area, and a rough sheet has more of it
    scene = build(gain=0.0, end_time=steps * dt, imperfection=0.0)
    X, t = scene.origin, scene.state.triangles
    areas = triangle_areas(X, t)[:, None]
    expected = [produced_dose(rate, float((areas * region_coverage(region, X, t)).sum()), a, dt, steps, steps)
                for rate, region in ((0.05, lambda P: P[:, 0] < 0.25), (0.3, scene.source_regions[1]))]
    for _ in range(steps):
        scene.step()
    from skfgrow.diffusion import lumped_mass
    dose = lumped_mass(scene.state.rest[0], t) @ scene.state.absorbed
    np.testing.assert_allclose(dose, expected, rtol=1e-10)          # measured 4e-16, 9e-16

    grown = build(end_time=steps * dt)
    pinned = grown.state.pinned
    assert 3 <= pinned.sum() < 20
    start = grown.state.world.copy()
    for _ in range(steps):
        grown.step()
    assert np.abs(grown.state.world - start).max() > 1e-4          # it grows ...
    np.testing.assert_array_equal(grown.state.world[:, pinned], start[:, pinned])   # ... but not at the pins


@pytest.mark.slow
def test_the_ruffled_margin_leaves_the_blade_a_saddle(tmp_path):
    summary = run(build(), tmp_path / "petal", progress=False, checkpoint_interval=0)
    m = summary["measures"]
    # measured on 864 elements at 5 s: centre Gaussian curvature -0.267 rad, height / size 0.744
    assert summary["status"] == "finished" and summary["warnings"] == []
    assert m["gaussian_curvature_centre"] < -0.05
    assert m["height_ratio"] > 0.2


@pytest.mark.slow
def test_with_corrections_the_shape_does_not_depend_on_the_unit_of_the_mesh():
    # oracle: dimensional analysis.  Every length of the scene scales with the mesh
    # (thickness, bands, pins, imperfection; D with its square) and the rates are per
    # unit area, so the equilibrium of a given growth is the same shape at any size.
    # The corrections reach it (measured after 150 steps: the 3-cm petal's shape, scaled
    # back, within 1.1e-3 L of the 1-m one's, height 0.176 L); the thesis's damped step
    # does not, and its lag depends on the size through the density and the damping,
    # which have units (negative control, measured: 0.082 L apart, heights 0.067 L and
    # 0.095 L)
    shapes = {}
    for corrections in (2, 0):
        for scale in (1.0, 0.03):
            scene = build(scale=scale, equilibrium_iterations=corrections)
            for _ in range(150):
                scene.step()
            shapes[corrections, scale] = scene.state.world_mid / scale
    apart = {k: np.abs(shapes[k, 0.03] - shapes[k, 1.0]).max() for k in (2, 0)}
    height = np.ptp(shapes[2, 1.0][:, 2])
    assert height > 0.1
    assert apart[2] <= 3e-3 and apart[2] <= 0.02 * height
    assert apart[0] >= 3e-2


def test_size_min_switches_remeshing_on_with_lengths_from_the_mesh():
    # the option builds the remesher's sizes (the run: docs/your_scene.md, 1876 elements)
    assert build().config.remesh is None
    remesh = build(size_min=0.01, scale=2.0).config.remesh
    assert (remesh.size_min, remesh.size_max) == (0.01, pytest.approx(0.07, rel=1e-12))
