"""The buckling oracle (skfgrow/buckling.py) and the arc ridge checked against it.

The oracle is a Foppl-von Karman (Kirchhoff) plate linearised about the flat
state, on scikit-fem's Morley element: it shares no code with the solid-shell.
It is checked first against the classical buckling loads of a simply supported
square plate (Timoshenko & Gere, Theory of Elastic Stability, 2nd ed., 9.2):
uniaxial N_cr = (m + 1/m)^2 pi^2 D / a^2 (m half-waves: 4 for m = 1, 6.25 for
m = 2), equal biaxial N_cr = 2 pi^2 D / a^2.
"""
import numpy as np
import pytest

from skfgrow import mesh as meshes
from skfgrow.buckling import (AbsorbedGrowth, growth_buckling, growth_membrane_force,
                              mode_surface, onset_bracket, plate_buckling)
from skfgrow.cli import load_case
from skfgrow.measures import shape_summary
from skfgrow.runner import run

E, NU, T = 1.0e6, 0.3, 0.01
D = E * T**3 / (12 * (1 - NU**2))


def _square(n=32):
    p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
    return p, t, meshes.boundary_vertices(t, len(p))


def test_simply_supported_square_buckles_at_the_classical_loads():
    p, t, edge = _square()
    uni = plate_buckling(p, t, [[-1.0, 0.0], [0.0, 0.0]], thickness=T, E=E, nu=NU, supported=edge,
                         n_modes=2)
    # measured on 32 x 32: 0.9977 and 1.5589 / 1.5625 of the analytic loads
    assert uni.factors[0] == pytest.approx(4 * np.pi**2 * D, rel=0.01)
    assert uni.factors[1] == pytest.approx(6.25 * np.pi**2 * D, rel=0.01)
    bi = plate_buckling(p, t, -np.eye(2), thickness=T, E=E, nu=NU, supported=edge, n_modes=1)
    assert bi.factors[0] == pytest.approx(2 * np.pi**2 * D, rel=0.005)      # measured 0.99950
    # the first uniaxial mode is sin(pi x) sin(pi y): its curvatures at the centre
    # are -pi^2 both ways (scaled to max |w| = 1).  Over the disk r < 0.1 the exact
    # mode's mean is 0.975 of it; measured 0.977 (along x) and 0.970 (along y)
    centre = np.linalg.norm(p[t].mean(axis=1)[:, :2], axis=1) < 0.1
    assert uni.mean_curvature_along(0, [1, 0], centre) == pytest.approx(-np.pi**2, rel=0.03)
    assert uni.mean_curvature_along(0, [0, 1], centre) == pytest.approx(-np.pi**2, rel=0.03)


@pytest.mark.parametrize("force", ["biaxial", "uniaxial"])
def test_thick_mindlin_plate_buckles_at_the_shear_reduced_load(force):
    # Hard simply supported square, L/t = 10: the Navier mode sin(pi x) sin(pi y) gives
    # N_M = N_K / (1 + D k^2 / (kappa G t)) with k^2 = 2 pi^2: the Navier solution of the hard
    # simply supported Mindlin plate (shear lowers the bending stiffness of a mode of wave
    # number k by that factor; for an isotropic load it is Wang's Mindlin-Kirchhoff buckling
    # relationship, Wang, Reddy & Lee, Shear Deformable Beams and Plates, 2000);
    # N_K = 2 pi^2 D / a^2 (biaxial), 4 pi^2 D / a^2 (uniaxial).  Measured on 16 x 16: 1.00023 / 1.00023 of N_M; the Kirchhoff plate
    # on the same mesh stays about 5 % above it (shear lowers the load).
    t_thick, kappa = 0.1, 5.0 / 6.0
    Dt = E * t_thick**3 / (12 * (1 - NU**2))
    G = E / (2 * (1 + NU))
    N, NK = {"biaxial": (-np.eye(2), 2 * np.pi**2 * Dt),
             "uniaxial": ([[-1.0, 0.0], [0.0, 0.0]], 4 * np.pi**2 * Dt)}[force]
    NM = NK / (1 + Dt * 2 * np.pi**2 / (kappa * G * t_thick))
    p, t, edge = _square(16)
    mindlin = plate_buckling(p, t, N, thickness=t_thick, E=E, nu=NU, supported=edge, n_modes=1,
                             theory="mindlin", shear_factor=kappa)
    assert mindlin.factors[0] == pytest.approx(NM, rel=1e-3)
    kirchhoff = plate_buckling(p, t, N, thickness=t_thick, E=E, nu=NU, supported=edge, n_modes=1)
    assert kirchhoff.factors[0] > 1.03 * NM          # 5.2 % (biaxial), 4.7 % (uniaxial) above


def test_membrane_state_of_a_grown_band_in_a_long_strip():
    # Saint-Venant, far from the free ends of a long strip (8 x 1) whose band |y| < 0.1
    # grows by g: no bending by symmetry, so eps_xx is uniform and equal to the mean
    # growth g_bar over the section, sigma_yy = 0, and N_xx = E t (g_bar - g(y)) -- in
    # the ungrown part a tension E t g_bar.  Measured within 0.2 % (20 squares across).
    # A uniform growth of a free sheet is stress-free (measured 2e-12 of E t g).
    Eb, nub, tb, g0 = 1e5, 0.33, 0.1, 0.01
    p, t = meshes.rectangle(160, 20, 8.0, 1.0, pattern="alternate")
    g = np.where(np.abs(p[:, 1]) < 0.1 + 1e-9, g0, 0.0)
    N = growth_membrane_force(p, t, g, thickness=tb, E=Eb, nu=nub)
    c = p[t].mean(axis=1)
    area = meshes.triangle_areas(p, t)
    mid = np.abs(c[:, 0]) < 1.0
    g_bar = np.sum(g[t].mean(axis=1)[mid] * area[mid]) / area[mid].sum()
    out = mid & (np.abs(c[:, 1]) > 0.3)
    assert np.allclose(N[out, 0, 0], Eb * tb * g_bar, rtol=0.01)
    assert np.abs(N[out][:, [1, 0], [1, 1]]).max() < 0.01 * Eb * tb * g_bar
    assert abs(np.sum(N[mid, 0, 0] * area[mid])) < 1e-10 * Eb * tb * g0 * area[mid].sum()
    uniform = growth_membrane_force(p, t, np.full(len(p), g0), thickness=tb, E=Eb, nu=nub)
    assert np.abs(uniform).max() < 1e-10 * Eb * tb * g0


def test_growth_mode_does_not_depend_on_thickness_and_its_load_scales_as_t_squared():
    # K_b ~ t^3, K_g ~ t: same mode, load factor ~ t^2 (and independent of E)
    p, t = meshes.rectangle(16, 16, 1.0, 1.0, pattern="alternate")
    g = np.where(np.linalg.norm(p[:, :2], axis=1) < 0.2, 1.0, 0.0)
    a = growth_buckling(p, t, g, thickness=0.01, E=1e5, nu=0.33, n_modes=1)
    b = growth_buckling(p, t, g, thickness=0.02, E=3e7, nu=0.33, n_modes=1)
    assert b.factors[0] / a.factors[0] == pytest.approx(4.0, rel=1e-8)
    assert np.allclose(a.modes[0], b.modes[0], atol=1e-7)


def test_growth_that_compresses_nothing_is_refused_and_bad_input_is_named():
    p, t, edge = _square(4)
    for theory in ("kirchhoff", "mindlin"):
        with pytest.raises(ValueError, match="compresses nothing"):
            plate_buckling(p, t, np.eye(2), thickness=T, E=E, nu=NU, supported=edge, theory=theory)
    with pytest.raises(ValueError, match="theory must be one of"):
        plate_buckling(p, t, -np.eye(2), thickness=T, E=E, nu=NU, theory="timoshenko")
    with pytest.raises(ValueError, match="nu = 0.5 must lie"):
        plate_buckling(p, t, -np.eye(2), thickness=T, E=E, nu=0.5, supported=edge)
    with pytest.raises(ValueError, match="thickness must be positive"):
        growth_buckling(p, t, np.ones(len(p)), thickness=-1.0, E=E, nu=NU)
    with pytest.raises(ValueError, match="growth must be finite"):
        growth_buckling(p, t, np.ones(len(p) - 1), thickness=T, E=E, nu=NU)
    bent = p.copy()
    bent[0, 2] = 0.1
    with pytest.raises(ValueError, match="flat"):
        growth_buckling(bent, t, np.ones(len(p)), thickness=T, E=E, nu=NU)
    with pytest.raises(ValueError, match="counter-clockwise"):
        plate_buckling(p, t[:, ::-1], -np.eye(2), thickness=T, E=E, nu=NU, supported=edge)
    # the growth record needs one isotropic stretch species on a fixed mesh
    with pytest.raises(ValueError, match="must not remesh"):
        AbsorbedGrowth(load_case("cases/crater.py").build())
    with pytest.raises(ValueError, match="one species of growth 'ISO'"):
        AbsorbedGrowth(load_case("cases/curling_sheet.py").build())


@pytest.mark.parametrize("layout,expected", [("centre", 8.97), ("boundary", -13.9)])
def test_first_buckling_modes_of_the_bulge_and_saddle_layouts_are_a_dome_and_a_saddle(layout, expected):
    # The oracle's side of tests/test_cases.py's bulge and saddle: growth on the thesis's
    # source disk (|x| < 0.1) or a boundary band 0.025 wide on the 1 x 1 sheet
    # buckles first into a dome (positive integrated Gaussian curvature in the centre)
    # or a saddle (negative).  Gaussian curvature is quadratic in the deflection, so
    # divided by amplitude^2; measured 8.97 and -13.9 on 40 x 40 (8.99, -13.8 on 80 x 80).
    p, t = meshes.rectangle(40, 40, 1.0, 1.0, pattern="alternate")
    if layout == "centre":
        g = (np.linalg.norm(p[:, :2], axis=1) < 0.1 + 1e-9).astype(float)
    else:
        g = (np.abs(p[:, :2]).max(axis=1) > 0.5 - 0.025 - 1e-9).astype(float)
    mode = growth_buckling(p, t, g, thickness=0.1, E=1e8, nu=0.33, n_modes=1)
    amplitude = 1e-3
    m = shape_summary(mode_surface(p, mode.modes[0], amplitude), t,
                      rest_points=np.c_[p[:, :2], np.zeros(len(p))], kind="sheet")
    # a dome (> 0) or a saddle (< 0), of the measured size: 40 -> 80 changes it by 0.2 / 0.7 %
    assert m["gaussian_curvature_centre"] / amplitude**2 == pytest.approx(expected, rel=0.02)


@pytest.mark.slow
def test_arc_ridge_has_the_shape_of_its_first_buckling_mode(tmp_path):
    # The independent oracle of the arc ridge (thesis 4.1, C1): the solid-shell run's
    # ratio of mean curvature across the band to along it, in the centre disk, against
    # the FvK plate's first buckling mode under the growth the run absorbed, both read
    # by the same shape_summary.  Measured (world mid-surface): run on 10 x 40 0.879,
    # oracle on 40 x 160 0.924 (the default 20 x 80 run: 0.917, its oracle on 80 x 320:
    # 0.935; on the front face the runs gave 0.866 and 0.902).  Tolerance 10 %: the run is after a
    # finite post-buckling growth and on a coarse mesh, the oracle at the onset.
    # This is why the issue-3 target (>= 3, tests/test_cases.py) is not met: the
    # layout's first buckling mode itself has a ratio near 1.
    module = load_case("cases/arc_ridge.py")
    scene = module.build(n=10)
    rec = AbsorbedGrowth(scene)
    s = run(scene, None, progress=False, callback=rec, measures=scene.measure_options)
    m = s["measures"]
    ratio_run = m["curvature_across_centre"] / m["curvature_along_centre"]

    from scipy.interpolate import LinearNDInterpolator
    p, t = meshes.rectangle(40, 160, 1.0, 4.0, pattern="alternate")
    g = LinearNDInterpolator(scene.origin[:, :2], rec.growth[-1])(p[:, :2])
    thickness = 0.1
    mode = growth_buckling(p, t, g, thickness=thickness, E=scene.material.E, nu=scene.material.nu,
                           n_modes=1)
    flat = np.c_[p[:, :2], np.zeros(len(p))]
    mo = shape_summary(mode_surface(p, mode.modes[0]), t, rest_points=flat, **scene.measure_options)
    ratio_mode = mo["curvature_across_centre"] / mo["curvature_along_centre"]
    # the measure on the lifted mode agrees with the mode's own (Morley) curvature
    disk = np.linalg.norm(p[t].mean(axis=1)[:, :2], axis=1) < 0.25
    exact = mode.mean_curvature_along(0, [0, 1], disk) / mode.mean_curvature_along(0, [1, 0], disk)
    assert ratio_mode == pytest.approx(exact, rel=0.05)
    assert ratio_run == pytest.approx(ratio_mode, rel=0.10), (ratio_run, ratio_mode)
    # both arch the same way (a dome-like centre: same sign across and along)
    assert ratio_run > 0 and ratio_mode > 0
    # the growth at which the plate buckles (peak ~0.27) is reached during the run
    assert mode.factors[0] < 1.0


def _onset(scene, end_time, height=0.01):
    """(growth per vertex, time) when the ridge first rises above ``height`` (10 % of t)."""
    rec = AbsorbedGrowth(scene)
    run(scene, None, end_time=end_time, progress=False, callback=rec, measures=False)
    k = int(np.argmax(np.array(rec.heights) > height))
    assert rec.heights[k] > height, "no buckling before end_time"
    return rec.growth[k], rec.times[k]


def _oracle_load(scene, growth, **theory):
    from scipy.interpolate import LinearNDInterpolator
    p, t = meshes.rectangle(40, 160, 1.0, 4.0, pattern="alternate")
    g = LinearNDInterpolator(scene.origin[:, :2], growth)(p[:, :2])
    res = growth_buckling(p, t, g, thickness=0.1, E=scene.material.E, nu=scene.material.nu,
                          n_modes=1, **theory)
    return res.factors[0] * g.max()


@pytest.mark.slow
def test_arc_ridge_buckles_between_the_plate_loads_when_quasi_static_and_late_with_thesis_damping():
    # Onset of the arc ridge (10 x 40 squares) against the FvK plate's buckling growth
    # for the growth profile the run has absorbed by then (peak of the band).
    # Quasi-static (up to 4 equilibrium corrections per step): measured peak growth at
    # the onset 0.258 against the Kirchhoff plate's 0.272 (-5 %; 20 x 80: 0.253 / 0.263)
    # and the Mindlin plate's (shear factor 1, the solid-shell's constant transverse
    # shear) 0.241: the shell lies between the plate without shear and the plate with it.
    # Negative control: the thesis's single damped step lags behind the growth and rises
    # only at 0.356, 30 % past the Kirchhoff plate's 0.273.
    case = load_case("cases/arc_ridge.py")
    scene = case.build(n=10, equilibrium_iterations=4)
    g, _ = _onset(scene, 2.7)
    kirchhoff = _oracle_load(scene, g)
    mindlin = _oracle_load(scene, g, theory="mindlin", shear_factor=1.0)
    assert g.max() == pytest.approx(kirchhoff, rel=0.10), (g.max(), kirchhoff)
    assert mindlin < g.max() < kirchhoff, (mindlin, g.max(), kirchhoff)
    scene = case.build(n=10)
    g, _ = _onset(scene, 3.7)
    assert g.max() > 1.2 * _oracle_load(scene, g)


def test_morley_and_mindlin_bracket_the_classical_load_from_both_sides():
    # Morley (nonconforming) converges from below, the conforming P2 Mindlin plate from
    # above; at L/t = 100 shear lowers the exact load by 3e-4 only, so the bracket holds
    # the Kirchhoff load 4 pi^2 D / a^2 (Timoshenko & Gere 9.2).  Measured: 0.9650 / 1.0428
    # on 8 x 8, 0.9910 / 1.0069 on 16 x 16, a gap of 8.1 % then 1.6 %: O(h^2)
    exact = 4 * np.pi**2 * D
    gaps = []
    for n in (8, 16):
        p, t, edge = _square(n)
        b = onset_bracket(p, t, [[-1.0, 0.0], [0.0, 0.0]], thickness=T, E=E, nu=NU, supported=edge)
        assert b.lower < exact < b.upper
        gaps.append(b.gap)
    assert gaps[0] == pytest.approx(0.0806, rel=0.02)
    assert gaps[1] == pytest.approx(0.0160, rel=0.02)


def test_a_coarse_free_band_gives_a_spurious_soft_morley_mode_and_the_oracle_says_so():
    # Negative control.  The arc ridge's band (1 x 4, growth on |y| < 0.1, L/t = 100): on
    # 10 squares per unit Morley's first mode is a twist of the band (the unpinned corner
    # rises to the full amplitude) at 0.43 of the Mindlin plate's first load, whose mode is
    # the ridge (largest in the middle).  On 20 per unit the gap closes to 31 %; on 40 per
    # unit both find the ridge, 0.00248 / 0.00250 (docs/verification.md, section 9).
    from skfgrow.fvk import fvk_growth_path
    gaps = []
    for n in (10, 20):
        p, t = meshes.rectangle(n, 4 * n, 1.0, 4.0, pattern="alternate")
        g = (np.abs(p[:, 1]) < 0.1 + 1e-9).astype(float)
        N = growth_membrane_force(p, t, g, thickness=0.01, E=1e5, nu=0.33)
        gaps.append(onset_bracket(p, t, N, thickness=0.01, E=1e5, nu=0.33).gap)
        if n == 10:
            corner = np.argmin(np.linalg.norm(p[:, :2] - [-0.5, 2.0], axis=1))
            morley = growth_buckling(p, t, g, thickness=0.01, E=1e5, nu=0.33, n_modes=1)
            mindlin = growth_buckling(p, t, g, thickness=0.01, E=1e5, nu=0.33, n_modes=1,
                                      theory="mindlin")
            assert abs(morley.modes[0][corner]) == pytest.approx(1.0, abs=1e-6)
            assert abs(mindlin.modes[0][corner]) < 0.01
            assert np.abs(mindlin.modes[0]).argmax() == np.argmin(np.linalg.norm(p[:, :2], axis=1))
            # the nonlinear oracle, which starts from Morley's first mode, warns
            with pytest.warns(RuntimeWarning, match=r"53% below a Mindlin plate's .* spurious soft mode"):
                fvk_growth_path(p, t, g, [0.5 * morley.factors[0]], thickness=0.01, E=1e5, nu=0.33,
                                imperfection=1e-4)
    assert gaps[0] == pytest.approx(1.323, rel=0.01)
    assert gaps[1] == pytest.approx(0.311, rel=0.01)
