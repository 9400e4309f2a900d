"""The nonlinear Foppl-von Karman oracle (skfgrow.fvk) against an exact post-buckling solution."""
import numpy as np
import pytest

from skfgrow import mesh as meshes
from skfgrow.fvk import fvk_growth_path

L, WIDTH, T, E = 1.0, 0.2, 0.01, 1e5
K = np.pi / L
G_C = T**2 * K**2 / 12.0            # Euler strain of the strip, nu = 0
A0 = 0.05 * T                       # imperfection amplitude


def exact_amplitude(s):
    """Amplitude A of w = A sin(pi x / L) for the growth s, imperfection A0 sin(pi x / L).

    Strip pinned at x = 0, L with immovable ends, free sides, nu = 0 (so the
    plate is a beam, D = E t^3 / 12): the membrane force is uniform,
    N = E t (k^2 (A^2 - A0^2) / 4 - s), and D k^4 (A - A0) + N k^2 A = 0, i.e.
    g_c (A - A0) = (s - k^2 (A^2 - A0^2) / 4) A (von Karman's strip: Timoshenko &
    Gere, Theory of Elastic Stability, 2nd ed., sections 1.12 and 2.7).  The root
    of the imperfection's sign on the stable branch.
    """
    r = np.roots([K**2 / 4, 0.0, G_C - s - K**2 * A0**2 / 4, -G_C * A0])
    r = r[np.abs(r.imag) < 1e-12].real
    return float(r[r > 0].max())


def strip(nx, loads, **kw):
    p, t = meshes.rectangle(nx, max(2, nx // 5), L, WIDTH, pattern="alternate")
    ends = np.abs(np.abs(p[:, 0] - p[:, 0].mean()) - L / 2) < 1e-9
    held = np.zeros((len(p), 2), bool)
    held[ends, 0] = True
    held[np.argmin(np.linalg.norm(p[:, :2] - p[:, :2].mean(axis=0), axis=1)), 1] = True
    return fvk_growth_path(p, t, np.ones(len(p)), loads, thickness=T, E=E, nu=0.0,
                           imperfection=A0, supported=ends, held=held, **kw)


def test_strip_follows_the_exact_post_buckling_amplitude():
    loads = G_C * np.array([0.5, 1.0, 1.5, 2.0, 3.0, 4.0])
    exact = np.array([exact_amplitude(s) for s in loads])
    errors = {}
    for nx in (10, 20):
        path = strip(nx, loads)
        errors[nx] = np.abs(path.heights / exact - 1.0).max()
        # the linear oracle's onset on the same mesh (Morley): 0.99616 / 0.99906 of g_c
        assert path.onset == pytest.approx(G_C, rel=5e-3)
        # heights pass from 0.0965 t below the onset to 1.009 t at 4 g_c
        assert np.all(np.diff(path.heights) > 0)
    # measured: 1.02 % on 10 x 2, 0.25 % on 20 x 4 (0.06 % on 40 x 8): O(h^2)
    assert errors[20] < 4e-3
    assert errors[10] / errors[20] > 3.0
    assert exact[-1] == pytest.approx(1.0095 * T, rel=1e-3)    # the analytic root itself


def test_strip_amplitude_is_the_sqrt_law_far_past_the_onset():
    # without imperfection A = (2 L / pi) sqrt(s - g_c); at 4 g_c the imperfection
    # changes it by 0.9 %: the path has reached the post-buckling branch, not the flat state
    path = strip(20, G_C * np.linspace(0.25, 4.0, 6))
    perfect = 2 * L / np.pi * np.sqrt(3.0 * G_C)
    assert path.heights[-1] == pytest.approx(perfect, rel=0.015)


def test_newton_failure_and_bad_input_are_reported():
    with pytest.raises(RuntimeError, match="did not converge at load factor"):
        strip(10, G_C * np.array([2.0]), max_iterations=1)
    p, t = meshes.rectangle(4, 2, 1.0, 0.5)
    g = np.ones(len(p))
    common = dict(thickness=T, E=E, nu=0.3, imperfection=1e-4)
    with pytest.raises(ValueError, match="loads must be finite, positive and increasing"):
        fvk_growth_path(p, t, g, [0.2, 0.1], **common)
    with pytest.raises(ValueError, match="growth must be finite"):
        fvk_growth_path(p, t, g[:-1], [0.1], **common)
    with pytest.raises(ValueError, match="imperfection must be a positive length"):
        fvk_growth_path(p, t, g, [0.1], **{**common, "imperfection": 0.0})
    with pytest.raises(ValueError, match="held must be an"):
        fvk_growth_path(p, t, g, [0.1], held=np.zeros(len(p), bool), **common)
    with pytest.raises(ValueError, match="nu = 0.5"):
        fvk_growth_path(p, t, g, [0.1], **{**common, "nu": 0.5})


def _disk_sheet(n=20):
    p, t = meshes.rectangle(n, n, 1.0, 1.0, pattern="alternate")
    return p, t, (np.linalg.norm(p[:, :2], axis=1) < 0.2 + 1e-9).astype(float)


def test_a_step_past_the_onset_lands_on_the_buckled_branch_and_the_flat_one_is_reported():
    # A free sheet grown on the bulge's disk (L/t = 100).  Stepping from 0.8 to 1.6 times the
    # onset, Newton alone converges to the flat equilibrium, which is unstable past the onset:
    # the tangent's LDL^T inertia reports its negative eigenvalue.  Halving the step (the
    # default) follows the stable buckled branch: measured height 1.99 t at 1.6 x the onset.
    p, t, g = _disk_sheet()
    args = dict(thickness=T, E=E, nu=0.33, imperfection=0.01 * T)
    onset = fvk_growth_path(p, t, g, [1e-6], **args).onset
    loads = onset * np.array([0.8, 1.6])
    flat = fvk_growth_path(p, t, g, loads, max_bisections=0, **args)
    assert flat.unstable_directions[-1] >= 1
    assert flat.heights[-1] < 0.1 * T
    buckled = fvk_growth_path(p, t, g, loads, **args)
    np.testing.assert_array_equal(buckled.unstable_directions, [0, 0])
    assert buckled.heights[-1] == pytest.approx(1.99 * T, rel=0.02)


def test_second_mode_branch_is_exact_reported_unstable_and_not_halved_at_every_step(monkeypatch):
    # The strip with an antisymmetric imperfection A0 sin(2 pi x / L) stays on the second
    # mode's branch: the same cubic as exact_amplitude with k = 2 pi / L (the mode is
    # uncoupled from the first for nu = 0 and immovable pinned ends; Timoshenko & Gere 2.7);
    # the peak-to-peak height is 2 A.  Measured on 20 elements: 1.0016-1.0112 of it
    # (40: 1.0004-1.0028).  Past g_c the branch is unstable in the first mode's direction,
    # which the oracle reports.  An instability the path already has is no reason to halve
    # a step: measured 49 linear solves for the whole path; halving every unstable step
    # (the rule before) took 693.
    import skfgrow.fvk as fvk
    k2 = 2 * np.pi / L
    g2 = T**2 * k2**2 / 12

    def exact2(s):
        r = np.roots([k2**2 / 4, 0.0, g2 - s - k2**2 * A0**2 / 4, -g2 * A0])
        r = r[np.abs(r.imag) < 1e-12].real
        return float(r[r > 0].max())

    solves = []
    real_solve = fvk._solve
    monkeypatch.setattr(fvk, "_solve", lambda A, b: solves.append(1) or real_solve(A, b))
    loads = G_C * np.array([0.5, 2.0, 3.0, 5.0, 6.0, 8.0])
    path = strip(20, loads, imperfection_shape=lambda x: np.sin(2 * np.pi * (x[0] + 0.5) / L))
    np.testing.assert_array_equal(path.unstable_directions, [0, 1, 1, 1, 1, 1])
    for h, s in zip(path.heights, loads):
        assert h / (2 * exact2(s)) == pytest.approx(1.0, abs=0.015)
    assert len(solves) < 100


def test_the_second_mode_branch_reports_the_first_mode_as_its_unstable_direction():
    # On the second mode's path (imperfection sin(2 pi x / L), immovable pinned ends,
    # nu = 0) the first mode sin(pi x / L) is an eigenfunction of the tangent: orthogonal
    # to the second mode, it leaves the axial force unchanged, and its stiffness
    # k^2 (D k^2 - |N|) is negative once |N| > D k^2: the nearly flat strip at 3 g_c
    # (|N| = 3 D k^2) and the second mode's branch at 6 g_c (|N| = 4 D k^2, Timoshenko &
    # Gere 2.7).  The reported direction must be that mode: correlation >= 1 - 1e-6 on 20
    # elements (measured 1 - 8e-9).  Negative control: the stable first-mode branch
    # reports none (NaN rows).
    loads = G_C * np.array([0.5, 3.0, 6.0])
    path = strip(20, loads, imperfection_shape=lambda x: np.sin(2 * np.pi * (x[0] + 0.5) / L),
                 unstable_modes=True)
    np.testing.assert_array_equal(path.unstable_directions, [0, 1, 1])
    assert np.isnan(path.unstable_modes[0]).all()
    x = path.surfaces[0][:, 0]
    first = np.sin(np.pi * (x + 0.5) / L)
    for w in path.unstable_modes[1:]:
        assert w[np.argmax(np.abs(w))] == pytest.approx(1.0)     # its sign fixed
        assert abs(w @ first) / (np.linalg.norm(w) * np.linalg.norm(first)) >= 1 - 1e-6
    stable = strip(20, loads, unstable_modes=True)
    np.testing.assert_array_equal(stable.unstable_directions, [0, 0, 0])
    assert np.isnan(stable.unstable_modes).all()
    # asked at one load only: that row is the same direction, with the same sign, the
    # other unstable row is not computed; a load off the path is refused by name
    only = strip(20, loads, imperfection_shape=lambda x: np.sin(2 * np.pi * (x[0] + 0.5) / L),
                 unstable_modes=loads[2:])
    assert np.isnan(only.unstable_modes[:2]).all()
    w, w_all = only.unstable_modes[2], path.unstable_modes[2]
    assert w @ w_all / (np.linalg.norm(w) * np.linalg.norm(w_all)) >= 1 - 1e-9
    with pytest.raises(ValueError, match="unstable_modes"):
        strip(20, loads, unstable_modes=[G_C * 4.0])
    # a path cut down to some loads keeps each field's rows together
    cut = path.select([0, 2])
    np.testing.assert_array_equal(cut.loads, loads[[0, 2]])
    np.testing.assert_array_equal(cut.surfaces, path.surfaces[[0, 2]])
    np.testing.assert_array_equal(cut.unstable_modes[1], path.unstable_modes[2])
