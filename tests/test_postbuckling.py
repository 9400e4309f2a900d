"""Post-buckling of the solid-shell under growth, against von Karman's exact strip solution.

A strip clamped at both (immovable) ends grows isotropically (the whole scene
pipeline: morphogen, absorption, plastic embedding with pins).  Past the Euler
strain g_c = pi^2 t^2 / (3 L^2) the exact amplitude is
A = (2 L / pi) sqrt(g - g_c) (skfgrow.verification.clamped_strip_buckling;
Timoshenko & Gere, Theory of Elastic Stability, 2nd ed., 2.7), so this checks
the amplitude of a buckled shape, not only the onset.
"""
import numpy as np
import pytest

from skfgrow.verification import clamped_strip_buckling, free_sheet_buckling


def test_clamped_strip_follows_the_exact_post_buckling_amplitude():
    r = clamped_strip_buckling(40, corrections=2)
    # the growth is uniform and reaches 4 g_c: samples at 0.4, 0.8, ..., 4.0 g_c
    assert r.growth[-1] == pytest.approx(4.0, rel=2e-3)
    below = r.growth < 0.9
    assert np.all(r.amplitude[below] < 1e-3)            # flat (imperfection 1e-4 t)
    past = r.growth >= 2.0
    # measured 0.9982 at 2 g_c, then 0.9998 ... 1.0013 up to 4 g_c (A = 2.0 t, slope 0.06);
    # on 20 elements along: 0.9962 and 1.0028
    np.testing.assert_allclose(r.amplitude[past], r.exact[past], rtol=5e-3)


def test_the_thesis_single_damped_step_lags_far_behind_the_buckled_shape():
    # negative control: without quasi-static corrections (the thesis's one damped
    # implicit step per 0.01 s) the strip is still nearly flat at 4 g_c -- measured
    # 0.026 t against the exact 2.0 t -- so a shape read during such a run is not
    # the equilibrium of its growth (docs/method.md, "Thin sheets lag behind their growth")
    r = clamped_strip_buckling(40, corrections=0)
    assert r.growth[-1] == pytest.approx(4.0, rel=2e-3)
    assert r.amplitude[-1] < 0.05 * r.exact[-1]


@pytest.mark.slow
def test_free_thin_bulge_follows_the_von_karman_plate_past_its_onset():
    # Independent oracle in two dimensions: the same growth field (held on the bulge's disk,
    # r < 0.2, no diffusion, so its profile keeps its shape) on the same 20 x 20 mesh, for the
    # solid-shell scene (2 corrections per step) and for the nonlinear FvK plate (skfgrow.fvk,
    # no shared code).  L/t = 100, nu = 0.33.  Measured shell / FvK height 0.973 at 2 x the
    # onset to 0.985 at 4 x (0.991 -> 0.996 on 40 x 40: the two converge to each other).
    d = free_sheet_buckling("disk", 20)
    past = d.loads >= 1.9
    assert past.sum() >= 5 and np.all(d.fvk.unstable_directions[past] == 0)
    ratios = np.ptp(d.shell[past][:, :, 2], axis=1) / d.fvk.heights[past]
    assert np.all(np.abs(ratios - 1.0) < 0.03), ratios
    assert d.fvk.heights[-1] == pytest.approx(4.14 * 0.01, rel=0.02)     # 4.14 t at 4 x the onset
