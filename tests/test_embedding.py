"""Plastic embedding against exact growth solutions.

Oracles (shared/reference/solid-shell-accuracy.md, "Growth anchors"):
uniform isotropic growth of a free sheet is a similarity transform, stress
free; uniaxial growth linear through the thickness, eps(z) = kappa z, turns a
free strip into a stress-free cylinder of curvature kappa (mid-plane strain
(1/h) int eps dz, curvature (12/h^3) int eps z dz, both with the element's
own 3-level quadrature: skfgrow.growth.bend_curvature).
"""
import numpy as np
import pytest

from skfgrow import mesh as meshes
from skfgrow.embedding import (EmbeddingSolver, add_growth, initial_target, residual_in_element_frame,
                               rest_geometry)
from skfgrow.growth import Species, bend_curvature, plastic_increment
from skfgrow.scene import GrowthError, Scene, SceneConfig
from skfgrow.shell.geometry import Shell
from skfgrow.shell.material import LinearElastic
from skfgrow.verification import end_rows_fold, folded_band


def _relax(rest, triangles, target, mat, steps, h=0.01, pinned=None):
    es = EmbeddingSolver(triangles, rest.shape[1], mat)
    v = np.zeros_like(rest)
    for _ in range(steps):
        rest, v, _ = es.step(rest, v, target, h, pinned=pinned)
    return rest, v


def _similarity_residual(A, B):
    """max |B - (s R A + c)| / max |B| for the best similarity (Procrustes); returns (residual, s)."""
    a, b = A - A.mean(0), B - B.mean(0)
    U, S, Vt = np.linalg.svd(a.T @ b)
    d = np.sign(np.linalg.det(U @ Vt))
    S = S * [1, 1, d]
    R = (U @ np.diag([1, 1, d]) @ Vt).T
    s = S.sum() / (a**2).sum()
    return np.abs(b - s * a @ R.T).max() / np.abs(b).max(), s


def _uniform(m, tensor):
    return np.broadcast_to(np.asarray(tensor, float), (m, 9, 3, 3)).copy()


def test_isotropic_growth_of_flat_sheet_is_a_similarity():
    p, t = meshes.rectangle(8, 6, 1.0, 0.75, pattern="alternate")
    p = meshes.perturb(p, t, 0.03, seed=4)                 # irregular mesh
    shell = Shell.from_surface(p, t, 0.04)
    mat = LinearElastic(1e5, 0.3, density=100.0)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    g = 0.05
    target = add_growth(rg, initial_target(rg), _uniform(len(t), np.diag([g, g, 0.0])))
    new, _ = _relax(rest, t, target, mat, 150)
    mid0, mid = shell.mid, 0.5 * (new[0] + new[1])
    res, s = _similarity_residual(mid0, mid)
    assert res < 1e-8, res
    assert s == pytest.approx(1 + g, rel=1e-10)
    # in-plane growth only: the thickness is unchanged
    assert np.allclose(np.linalg.norm(new[0] - new[1], axis=1), 0.04, rtol=1e-9)
    # stress free
    eps = residual_in_element_frame(rest_geometry(new, t), target)
    assert np.abs(eps).max() < 1e-10


def test_isotropic_growth_of_curved_sheet_is_a_similarity():
    # a curved sheet scales as a whole only if its thickness grows too (PAR = PER = NOR);
    # in-plane growth alone is incompatible with a constant thickness on a curved shell
    p, t = meshes.spherical_cap(1.0, 0.7, 4)
    p = meshes.perturb(p, t, 0.02, seed=2)
    shell = Shell.from_surface(p, t, 0.05)
    # light sheet: the same end state, reached in fewer relaxation steps
    mat = LinearElastic(1e5, 0.3, density=1.0)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    g = 0.04
    target = add_growth(rg, initial_target(rg), _uniform(len(t), g * np.eye(3)))
    new, _ = _relax(rest, t, target, mat, 200)
    both0 = np.vstack([shell.front, shell.back])
    both = np.vstack([new[0], new[1]])
    res, s = _similarity_residual(both0, both)
    assert res < 1e-8, res
    assert s == pytest.approx(1 + g, rel=1e-9)
    eps = residual_in_element_frame(rest_geometry(new, t), target)
    assert np.abs(eps).max() < 1e-10


@pytest.mark.parametrize("nu", [0.0, 0.33])
def test_bend_growth_rolls_a_free_strip_into_the_predicted_cylinder(nu):
    length, width, th = 1.0, 0.1, 0.01
    p, t = meshes.rectangle(40, 3, length, width, pattern="alternate")
    shell = Shell.from_surface(p, t, th)
    # a light sheet relaxes to its stress-free shape in fewer steps (same end state)
    mat = LinearElastic(1e5, nu, density=1.0)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    g = 0.003
    # uniaxial (along x = t1 of every element) bend growth: +g back, -g front
    absorbed = np.full((len(p), 1), g)
    species = [Species("b", 0.0, growth="PAR", subtype="bend")]
    from skfgrow.growth import growth_frames
    frames = growth_frames(rg.M, polarity=(1.0, 0.0, 0.0))
    inc = plastic_increment(absorbed, t, species, frames)
    target = add_growth(rg, initial_target(rg), inc)
    new, _ = _relax(rest, t, target, mat, 400)
    mid = 0.5 * (new[0] + new[1])
    # circle through the centre line (least squares in the x-z plane)
    x, z = mid[:, 0], mid[:, 2]
    A = np.column_stack([x, z, np.ones_like(x)])
    cx, cz, c = np.linalg.lstsq(A, -(x**2 + z**2), rcond=None)[0]
    R = np.sqrt(cx**2 / 4 + cz**2 / 4 - c)
    _, kappa = bend_curvature(g, th)
    # the linear profile through +-g at the Gauss levels: |kappa| = 2 sqrt(5/3) g / h
    # (bend_curvature's docstring; 0.775 here, a total rotation of 0.775 rad <= 1 as asked)
    assert abs(kappa) == pytest.approx(2.0 * np.sqrt(5.0 / 3.0) * g / th, rel=1e-12)
    # issue 3 asks 2 %; measured 1 + 3e-10 (nu = 0) and 1 + 4e-11 (nu = 0.33)
    assert abs(1 / R / abs(kappa) - 1) <= 1e-6, (1 / R, kappa)
    # bends towards the front (normal side) for +g on the back: the centre lies on +z
    assert -cz / 2 > 0
    eps = residual_in_element_frame(rest_geometry(new, t), target)
    E_strain = np.abs(inc).max()
    assert np.abs(eps).max() < 0.02 * E_strain     # (nearly) stress free


def _bent_free_strip(p, t, g, polarity, steps, thickness=0.1, stages=1):
    """Rest configuration (2, n, 3) at the force equilibrium of a flat free strip (nu = 0)
    given the nodal bend growth ``g`` (n,) along ``polarity`` in ``steps`` equal
    increments: all on its flat rest geometry (``stages=1``), or in ``stages`` equal
    parts, each added on the geometry the previous part bent to equilibrium, in its
    elements' frames (as a run adds it)."""
    from skfgrow.growth import growth_frames
    shell = Shell.from_surface(p, t, thickness)
    rest = np.stack([shell.front, shell.back])
    solver = EmbeddingSolver(t, len(p), LinearElastic(1e5, 0.0, density=1.0))
    species = [Species("b", 0.0, growth="PAR", subtype="bend")]
    rg = rest_geometry(rest, t)
    target = initial_target(rg)
    for _ in range(stages):
        step = plastic_increment((np.asarray(g, float) / steps)[:, None], t, species,
                                 growth_frames(rg.M, polarity=polarity))
        for _ in range(steps // stages):
            target = add_growth(rg, target, step)
        rest, _ = solver.force_equilibrium(rest, target)
        rg = rest_geometry(rest, t)
    return rest


def test_bend_growth_accumulated_step_by_step_rolls_the_strip_of_its_finite_stretches():
    # oracle: growth given in n equal steps on this fixed rest geometry stretches the
    # target at each level by (1 + g p / n)^n (add_growth), about exp(g p), not 1 + g p;
    # a wedge cannot meet three such stretches, and the free strip settles where the
    # element's through-thickness column balances them (skfgrow.growth.
    # finite_bend_curvature with steps=n, the multiplicative counterpart of
    # bend_curvature).  nu = 0, so the strip is uniaxial as the column assumes.  Measured,
    # g = 0.2 in 200 steps, t = 0.1, a turn of 1 rad, on 20, 40 and 80 squares alike: the
    # curvature 2e-9 from the column's, the faceted mid-surface's length 5e-11 from its
    # stretch (with nu = 0.33: -1.0e-3, the Poisson coupling the uniaxial column leaves
    # out).  Against the limit of many steps (steps=None, exp) the stretch is 5.65e-5
    # short and the curvature 3.2e-7 larger, the compounding of 200 steps; negative
    # control, the linear bend_curvature: the turn 0.21 % off, the curvature 1.3 %.
    from skfgrow.growth import finite_bend_curvature
    g, th, n = 0.2, 0.1, 200
    linear = abs(bend_curvature(g, th)[1])
    length = 1.0 / linear
    p, t = meshes.rectangle(40, 3, length, 0.1 * length, pattern="alternate")
    new = _bent_free_strip(p, t, np.full(len(p), g), (1.0, 0.0, 0.0), n, th)
    mid = 0.5 * (new[0] + new[1])
    x, z = mid[:, 0], mid[:, 2]
    cx, cz, c = np.linalg.lstsq(np.column_stack([x, z, np.ones_like(x)]), -(x**2 + z**2), rcond=None)[0]
    radius = np.sqrt(cx**2 / 4 + cz**2 / 4 - c)
    edge = np.flatnonzero(np.isclose(p[:, 1], p[:, 1].min()))   # a long edge, along x
    edge = edge[np.argsort(p[edge, 0])]
    # the faceted mid-surface's length along x (its chords: each element is flat), over
    # the rest length
    stretch = np.linalg.norm(np.diff(mid[edge], axis=0), axis=1).sum() / length
    s0, turn = finite_bend_curvature(g, th, steps=n)
    assert 1 / radius == pytest.approx(abs(turn) / s0, rel=1e-7)
    assert stretch == pytest.approx(s0, rel=1e-8)
    # the turn of the normal per unit rest length, what the folded band's oracle adds up
    assert stretch / radius == pytest.approx(abs(turn), rel=1e-7)
    # the limit of many steps is 5.65e-5 away: the compounding, not a tolerance
    s_limit, turn_limit = finite_bend_curvature(g, th)
    assert 5e-5 < 1 - stretch / s_limit < 6e-5
    assert 1 / radius == pytest.approx(abs(turn_limit) / s_limit, rel=1e-6)
    assert abs(stretch / radius / linear - 1) > 1e-3 and abs(1 / radius / linear - 1) > 1e-2


def test_the_facets_of_a_bent_strip_turn_as_the_chords_of_its_curvature():
    # oracle: the vertices of a uniformly bent strip lie on the column's circle at any
    # facet angle (the test above; 1e-10 at 0.5 rad per element, by hand), so its flat
    # elements are the chords of that circle and their normals turn by
    # 2 arcsin(kappa h / 2) per element of rest length h, not kappa h: (kappa h)^2 / 24
    # more.  Where kappa varies, the turn over the strip should exceed the area oracle
    # (1 / W) sum_i A_i kappa_i by the same factor averaged with the weights A_i |kappa_i|
    # (the chord estimate).  Measured, a Gaussian bend profile on a flat 0.5 x 2 strip
    # given at once (fixed rest geometry): +1.53e-3 / +4.16e-4 on 20 / 40 squares along
    # against the estimate's +1.61e-3 / +4.01e-4; at a hundredth of the growth 3e-7.  The
    # folded band's run adds the growth while the band bends, in the current elements'
    # frames, and goes about a third of the way (+0.38 % / +0.068 % on 10 / 20 across
    # against +1.20 % / +0.27 %; the same profile given to its flat strip at once: +1.00
    # / +0.29 %; by hand, docs/method.md).  So does the Gaussian strip given its growth
    # in 10 stages, each on the shape the last bent to: +5.7e-4 / +9.2e-5 on 20 / 40,
    # 0.37 / 0.22 of the one-shot excess and falling faster than h^2 (50 stages, by hand:
    # +4.9e-4 / +6.3e-5 / +1.1e-5 on 20 / 40 / 80).
    from skfgrow.diffusion import lumped_mass
    from skfgrow.growth import finite_bend_curvature
    th, steps = 0.1, 100
    # uniform: 8 elements of 0.25 along a 0.5 x 2 strip, 0.13 rad each (measured 4e-9)
    p, t = meshes.rectangle(2, 8, 0.5, 2.0, pattern="alternate")
    new = _bent_free_strip(p, t, np.full(len(p), 0.02), (0.0, 1.0, 0.0), steps, th)
    _, kappa = finite_bend_curvature(0.02, th, steps=steps)
    facet = 2 * np.arcsin(abs(kappa) * 0.25 / 2)
    turn = np.radians(end_rows_fold(new[0], t, p))         # between the end rows' centres
    assert turn == pytest.approx(7 * facet, rel=1e-6)
    assert turn / (7 * abs(kappa) * 0.25) - 1 > 6e-4       # negative control: kappa h
    excess = {}
    for ny in (20, 40):
        p, t = meshes.rectangle(ny // 4, ny, 0.5, 2.0, pattern="alternate")
        g = 0.1 * np.exp(-(p[:, 1] / 0.2) ** 2)
        new = _bent_free_strip(p, t, g, (0.0, 1.0, 0.0), steps, th)
        _, kappa = np.abs(finite_bend_curvature(g, th, steps=steps))
        A = lumped_mass(p, t)
        kh = kappa * 2.0 / ny
        estimate = (A * kappa * 2 * np.arcsin(kh / 2) / kh).sum() / (A * kappa).sum() - 1
        excess[ny] = np.radians(end_rows_fold(new[0], t, p)) / ((A @ kappa) / 0.5) - 1
        assert 0.9 < excess[ny] / estimate < 1.1, ny
        staged = _bent_free_strip(p, t, g, (0.0, 1.0, 0.0), steps, th, stages=10)
        excess[ny, "staged"] = np.radians(end_rows_fold(staged[0], t, p)) / ((A @ kappa) / 0.5) - 1
        assert 0 < excess[ny, "staged"] < 0.45 * excess[ny], ny
    assert 3.3 < excess[20] / excess[40] < 4.4                  # O(h^2)
    assert excess[20, "staged"] / excess[40, "staged"] > 5.0     # faster


@pytest.mark.slow
def test_a_diffused_bend_band_folds_by_the_integral_of_its_bend_curvature():
    # Oracle: the antisymmetric bend profile has no mid-plane strain, so a band whose bend
    # growth varies only along y is (to first order) a stress-free generalised cylinder:
    # at each y its curvature is bend_curvature(gain * absorbed(y)) (the element's own
    # quadrature) and its mid-surface keeps the rest length, so the normal turns in all by
    # integral kappa dy, kappa averaged over the width as the elements integrate it (lumped
    # vertex areas: on these alternate diagonals the diffusion leaves a vertex checkerboard,
    # and the centreline's vertices alone would say 81.75 deg; tests/test_diffusion.py).
    # Unlike the cylinder above, the growth profile is made by the run (diffusion,
    # absorption; read back from State.absorbed), the fold is large (82 deg, 1.43 rad) and
    # tight (|kappa| h up to 0.6).  Measured, up to 4 equilibrium corrections per step:
    # 81.85 vs 81.61 deg (+0.30 %).  That is not lag: the force equilibrium reached from the
    # state at 5 s is 81.88 deg (+0.33 %).  On a 1 x 2 strip without the seeded
    # imperfection it is +0.29 / -0.11 / -0.20 % on 10 / 20 / 40 squares across: a part
    # that falls with the mesh (+0.5 % on 10) and one of -0.2 % that goes with the square
    # of the growth (the target stretches are exp(+-g), the oracle's 1 +- g; -0.014 % at a
    # quarter of the gain); at a hundredth of the gain 0.000 % (docs/verification_fold.md,
    # benchmarks/fold_study.py; docs/method.md, "Thin sheets lag behind their growth").
    fold = folded_band(4)
    assert 75.0 < fold.predicted < 90.0
    assert fold.measured == pytest.approx(fold.predicted, rel=0.01)
    # and where the dynamics come to rest, the force equilibrium reached from the state at
    # 5 s (Newton iterations on the plastic forces): 81.88 deg (+0.33 %); against the
    # oracle of the growth as it accumulates (finite_bend_curvature, 0.2 % less) +0.5 %,
    # the faceting of this coarse mesh (+0.08 / -0.004 % on 20 / 40 across)
    balanced = fold.at_force_equilibrium()
    assert balanced == pytest.approx(fold.predicted, rel=0.01)
    assert balanced == pytest.approx(fold.finite, rel=0.01)
    assert 0.001 < 1 - fold.finite / fold.predicted < 0.004
    # Negative control, the thesis's dynamics (one damped implicit step per time step,
    # no corrections): the halves of the strip lag behind their growth, so at 5 s the
    # band has folded by 66.6 deg, 18 % short of its growth's 81.6 (docs/method.md).
    lagging = folded_band(0)
    assert lagging.ratio < 0.9, (lagging.measured, lagging.predicted)


def test_a_growth_run_does_not_depend_on_the_vertex_numbering(monkeypatch):
    # oracle: isotropy of the whole step (diffusion, growth frames, embedding, the
    # line-searched corrections): the folded band with every triangle's vertex list turned
    # round, (a, b, c) -> (b, c, a), must grow into the same positions.  Measured 7.5e-12
    # of the displacement after 30 steps with 4 corrections each (4.9e-14 without them).
    # The element alone: tests/test_shell.py::test_the_element_does_not_depend_on_the_vertex_numbering.
    rectangle = meshes.rectangle

    def turned(*args, **kwargs):
        p, t = rectangle(*args, **kwargs)
        return p, np.roll(t, 1, axis=1)

    bands = [folded_band(4, n=10, length=2.0, end_time=0.3, imperfection=0.0)]
    monkeypatch.setattr(meshes, "rectangle", turned)
    bands.append(folded_band(4, n=10, length=2.0, end_time=0.3, imperfection=0.0))
    a, b = (band.scene.state.world for band in bands)
    moved = np.abs(a[0] - bands[0].scene.origin).max()
    assert moved > 1e-2                         # it did fold: 0.025 m, 5.4 deg
    assert np.abs(b - a).max() <= 1e-9 * moved
    assert not np.array_equal(bands[0].scene.state.triangles, bands[1].scene.state.triangles)


def test_a_band_folds_by_its_growth_as_the_elements_integrate_it():
    # oracle: in the linear regime a free band with bend growth g(x, y) folds by the
    # integral of its curvature over the area, over the width: (1 / W) sum_i A_i kappa_i
    # with the lumped vertex areas, which is how the shape functions integrate the growth
    # (the folded band's oracle, skfgrow.verification's docstring).  The growth is a band
    # diffused on the mesh, so on alternate diagonals it carries the diffusion's vertex
    # checkerboard (tests/test_diffusion.py).  Measured at a fold of 6.5e-4 rad: the
    # element's fold meets the area oracle to 4.8e-7 (alternate) and 1.4e-6 (all one way);
    # negative control, the integral along the centreline alone overstates it by 0.83 % on
    # alternate diagonals (the 0.12 % the folded band's old oracle carried) and is exact on
    # diagonals all one way.
    from skfgrow.diffusion import Diffusion, lumped_mass
    from skfgrow.growth import growth_frames
    from skfgrow.measures import centreline
    mat = LinearElastic(1e5, 0.33, density=100.0)
    bend = [Species("bend", 0.0, growth="PAR", subtype="bend", gain=1.0)]
    for pattern in ("alternate", "right"):
        p, t = meshes.rectangle(20, 40, 1.0, 2.0, pattern=pattern)
        d = Diffusion(p, t, [1e-3], dt=0.01)
        u, _ = d.run((np.abs(p[:, 1]) < 0.1 + 1e-9).astype(float)[:, None], 0.0, 200)
        growth, thickness = 1e-4 * u, 0.1
        shell = Shell.from_surface(p, t, thickness)
        rest = np.stack([shell.front, shell.back])
        rg = rest_geometry(rest, t)
        target = add_growth(rg, initial_target(rg), plastic_increment(growth, t, bend, growth_frames(rg.M)))
        balanced, _ = EmbeddingSolver(t, len(p), mat).force_equilibrium(rest, target)
        fold = np.radians(end_rows_fold(balanced[0], t, p))
        _, kappa = bend_curvature(growth[:, 0], thickness)
        area = abs(lumped_mass(p, t) @ kappa) / 1.0                       # width 1
        path = centreline(p, triangles=t)
        along = abs(np.trapezoid(kappa[path], p[path, 1]))
        assert 1e-4 < fold < 1e-3
        assert fold == pytest.approx(area, rel=1e-5), pattern
        if pattern == "alternate":
            assert along / area - 1 > 3e-3
        else:
            assert along == pytest.approx(area, rel=1e-10)


def test_a_free_sheet_at_its_force_equilibrium_carries_a_stress_that_averages_to_zero():
    # oracle: a body without loads in equilibrium has int sigma dV = 0 (the mean of a
    # self-equilibrated stress vanishes: divergence theorem; skfgrow.verification's
    # docstring).  A linear virtual field is exact on a flat sheet, so at f_p = 0 the
    # discrete sum_q sigma_q dV_q vanishes to round-off.  A bump of 3 % growth on a free
    # irregular sheet is incompatible: measured 0.707 before the sheet moves, 1.6e-13 at the
    # force equilibrium (6 iterations).  The line-searched corrections of a step stop short
    # of it, at 1.0e-4 (2.4e-7 for a bump of 0.3 %): their merit, the residual energy, has
    # the plastic forces as its gradient only to first order in the residual strain, and its
    # minimum lies below the force equilibrium (docs/method.md, "Thin sheets lag behind
    # their growth").  On a curved sheet a homogeneous strain is not exact in the tied
    # transverse shear (off by 1.1e-2 of it on 8 squares, z = 0.3 (x^2 - y^2 / 2)): 1.2e-4
    # at the force equilibrium (1.3e-4 on 4 squares).
    from skfgrow.verification import self_equilibrated_bump
    bump = self_equilibrated_bump(0.03)
    assert bump.before > 0.5
    assert bump.balanced <= 1e-11 and bump.iterations <= 12
    assert bump.corrections < 20                       # stopped: no fraction lowers the energy
    assert 1e-6 < bump.corrected < 1e-3
    assert bump.energy_corrected < bump.energy_balanced
    small = self_equilibrated_bump(0.003)
    assert small.balanced <= 1e-11 and small.corrected <= 1e-2 * bump.corrected   # 2nd order
    curved = self_equilibrated_bump(0.03, curvature=0.3)
    assert 1e-6 < curved.balanced < 1e-3


def test_force_equilibrium_that_does_not_converge_is_reported():
    p, t = meshes.rectangle(4, 4, 1.0, 1.0, pattern="alternate")
    shell = Shell.from_surface(p, t, 0.05)
    mat = LinearElastic(1e5, 0.3, density=100.0)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    increment = np.zeros(rg.G.shape)
    increment[..., 0, 0] = 0.05 * (p[t].mean(axis=1)[:, 0] > 0)[:, None]     # incompatible
    target = add_growth(rg, initial_target(rg), increment)
    with pytest.raises(RuntimeError, match="force_equilibrium: the plastic forces fell only to"):
        EmbeddingSolver(t, len(p), mat).force_equilibrium(rest, target, max_iterations=1)


def test_residual_strain_follows_a_rigid_rotation():
    p, t = meshes.rectangle(6, 6, 1.0, 1.0, pattern="alternate")
    p = meshes.perturb(p, t, 0.04, seed=1)
    shell = Shell.from_surface(p, t, 0.03)
    mat = LinearElastic(1e5, 0.3, density=100.0)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    rng = np.random.default_rng(0)
    inc = np.zeros((len(t), 9, 3, 3))
    inc[..., 0, 0] = rng.uniform(0, 0.05, (len(t), 1))
    inc[..., 1, 1] = 0.02
    target = add_growth(rg, initial_target(rg), inc)
    grown, v = _relax(rest, t, target, mat, 5)            # part-way: residual left
    # rotate the grown sheet by 90 degrees about an oblique axis
    axis = np.array([1.0, 2.0, 2.0]) / 3.0
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    Q = np.eye(3) + K + K @ K                             # Rodrigues, angle 90 degrees
    rotated, v_rot = grown @ Q.T + [0.3, -0.2, 0.5], v @ Q.T
    # the same further step on both (target metric is rotation invariant)
    a, _ = _step_more(grown, v, t, target, mat)
    b, _ = _step_more(rotated, v_rot, t, target, mat)
    expected = a @ Q.T + [0.3, -0.2, 0.5]
    assert np.abs(b - expected).max() <= 1e-8 * np.abs(a - grown).max() + 1e-12
    # the increment itself is not trivially zero
    assert np.abs(a - grown).max() > 1e-4


def _step_more(rest, v, t, target, mat):
    es = EmbeddingSolver(t, rest.shape[1], mat)
    for _ in range(5):
        rest, v, _ = es.step(rest, v, target, 0.01)
    return rest, v


def test_too_fast_growth_stops_with_inversion_error():
    p, t = meshes.rectangle(6, 6, 1.0, 1.0)
    shell = Shell.from_surface(p, t, 0.05)
    mat = LinearElastic(1e5, 0.3, density=100.0)
    centre = np.linalg.norm(p[:, :2], axis=1) < 0.3
    # absorb everything at once with an absurd gain: strains of order 100 in one step
    sp = [Species("g", 0.0, growth="PAR", subtype="bend", absorption=1.0, gain=-400.0)]
    scene = Scene(shell, mat, sp, initial={"g": centre.astype(float)},
                  config=SceneConfig(dt=0.01, end_time=1.0))
    before = scene.state.copy()
    with pytest.raises(GrowthError, match=r"step 1 \(t = 0 s\).*inverted.*elements \[") as err:
        scene.step()
    # the last good state is kept
    assert np.array_equal(scene.state.rest, before.rest)
    assert scene.state.step == 0
    assert "t = 0" in str(err.value)
    # and it says why: the bend growth of 400 in one step turned directors through the sheet
    assert "it points through the mid-surface" in str(err.value)
    # later in a run it names the step being made, as the runner names other failures
    # (its checkpoint holds the last good state, 3 complete steps)
    scene.state.step, scene.state.time = 3, 0.03
    with pytest.raises(GrowthError, match=r"^step 4 \(t = 0.03 s\): .*inverted"):
        scene.step()
    assert scene.state.step == 3
    scene.state.step, scene.state.time = 0, 0.0
    # with equilibrium iterations: the step itself inverted, so no correction is tried and
    # the same report comes, the state kept
    scene.config = SceneConfig(dt=0.01, end_time=1.0, equilibrium_iterations=2)
    with pytest.raises(GrowthError, match=r"step 1 \(t = 0 s\).*inverted.*elements \[") as err:
        scene.step()
    assert np.array_equal(scene.state.rest, before.rest) and scene.state.step == 0
    assert "it points through the mid-surface" in str(err.value)
    assert scene.equilibrium_counts == {"corrections": 0, "halved": 0, "dropped": 0,
                                        "converged_steps": 0, "cut_by_ccd": 0}


def _grown_square(thickness=0.05, strain=0.05, n=6, jitter=0.03):
    """An irregular free square, its rest shape (2, n, 3) and a target of isotropic
    in-plane growth ``strain`` at every point (wants the pure scaling by 1 + strain)."""
    rng = np.random.default_rng(1)
    p, t = meshes.rectangle(n, n, 1.0, 1.0)
    p[:, :2] += jitter * rng.uniform(-1, 1, (len(p), 2)) * (np.abs(p[:, :2]) < 0.49)
    shell = Shell.from_surface(p, t, thickness)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    inc = np.zeros(rg.G.shape)
    inc[..., 0, 0] = inc[..., 1, 1] = strain
    return t, rest, add_growth(rg, initial_target(rg), inc)


def test_plastic_forces_are_minus_the_gradient_of_the_residual_energy():
    # oracle: central finite differences of residual_energy in the mid/director unknowns.
    # The forces freeze the lamina frames and volume weights, so they are its gradient to
    # first order in the residual strain: the mismatch falls tenfold with the strain
    # (measured 7.05e-3, 6.85e-4, 6.82e-5 at strains of 2e-3, 2e-4, 2e-5; ans, t = 0.05)
    from skfgrow.embedding import plastic_forces, residual_energy
    from skfgrow.shell.geometry import element_dofs, front_back_to_mid_dir, mid_dir_to_front_back
    from skfgrow.solvers import SparsePattern
    rng = np.random.default_rng(0)
    p, t = meshes.rectangle(3, 3, 1.0, 1.0)
    p = p + 0.02 * rng.standard_normal(p.shape)
    shell = Shell.from_surface(p, t, 0.05)
    mat = LinearElastic(1e5, 0.3, density=100.0)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    pattern = SparsePattern(element_dofs(t, len(p)), 6 * len(p))
    md = front_back_to_mid_dir(rest).reshape(-1)
    growth = rng.standard_normal(rg.G.shape)
    d = 1e-7 * rng.standard_normal(md.shape)

    def energy(x, target):
        return residual_energy(rest_geometry(mid_dir_to_front_back(x.reshape(2, -1, 3)), t), target, mat)

    mismatch = []
    for scale in (2e-3, 2e-4, 2e-5):
        target = add_growth(rg, initial_target(rg), scale * (growth + np.swapaxes(growth, -1, -2)))
        f = pattern.assemble_vector(plastic_forces(rg, target, mat))
        dE = 0.5 * (energy(md + d, target) - energy(md - d, target))
        mismatch.append(abs(dE + f @ d) / abs(dE))
    assert mismatch[0] <= 1e-2 and mismatch[2] <= 1e-4
    assert mismatch[1] <= 0.12 * mismatch[0] and mismatch[2] <= 0.12 * mismatch[1]


def test_equilibrium_corrections_converge_to_the_pure_scaling_of_isotropic_growth():
    # oracle: isotropic in-plane growth of 5 % on a free irregular sheet is stress-free only
    # as the scaling by 1.05.  The thesis's single damped step reaches a scale of 1.0076;
    # each correction is a Newton step, so the residual energy falls quadratically
    # (measured 13.3 J -> 1.6e-8 J after two -> 9e-28 J after five, t = 0.05) and the
    # positions are the scaling to 1e-7 of the sheet's size.  With a tolerance the
    # corrections stop by themselves once they no longer lower the energy.
    from skfgrow.embedding import residual_energy
    t, rest, target = _grown_square()
    mat = LinearElastic(1e5, 0.3, density=100.0)

    def scaling_fit(new):
        mid0, mid1 = rest.mean(axis=0), new.mean(axis=0)
        a, b = (mid0 - mid0.mean(axis=0)).reshape(-1), (mid1 - mid1.mean(axis=0)).reshape(-1)
        s = (a @ b) / (a @ a)
        return s, np.abs(b - s * a).max()

    energies = []
    for iterations in (0, 2, 5):
        es = EmbeddingSolver(t, rest.shape[1], mat)
        new, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=iterations)
        energies.append(residual_energy(rest_geometry(new, t), target, mat))
        assert es.corrections == iterations and es.dropped_corrections == 0
    s, err = scaling_fit(new)
    assert abs(s - 1.05) <= 1e-12 and err <= 1e-7
    assert 1e-3 < 1.05 - scaling_fit(EmbeddingSolver(t, rest.shape[1], mat).step(
        rest, np.zeros_like(rest), target, 0.01)[0])[0]                # the lag without corrections
    assert energies[1] <= 1e-8 * energies[0] and energies[2] <= 1e-20 * energies[0]
    es = EmbeddingSolver(t, rest.shape[1], mat)
    tol_new, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=50, tolerance=1e-8)
    assert es.converged_steps == 1 and es.corrections < 50
    assert np.allclose(scaling_fit(tol_new), (1.05, 0.0), rtol=0, atol=1e-7)


def _wall_at(x):
    """A large square obstacle (two triangles) in the plane x = ``x`` [m]."""
    return (np.array([[x, -2, -2], [x, 2, -2], [x, 2, 2], [x, -2, 2]], float),
            np.array([[0, 1, 2], [0, 2, 3]]))


def test_equilibrium_corrections_in_contact_reach_the_scaling_pushed_off_a_wall():
    # the free square of 5 % isotropic growth next to a wall 0.02 beyond its edge (x = 0.52;
    # mid-surface contact, min_distance 0.005, activation 0.0025).  Oracle: a free sheet has
    # no stress-free shape but the scaling by 1.05 up to a rigid motion, and nothing can
    # balance a barrier force on a free body, so the equilibrium is the scaling moved off
    # the wall to the edge of the barrier's zone (gap 0.0075).  Without contact the
    # corrections take the sheet 0.005 through the wall; with it the first correction is cut
    # by the CCD and thirty reach the scaling (similarity residual 2.4e-14 of the size,
    # rotated 0.33 deg), residual energy 9e-25 J, gap 0.0074999 (measured; table in
    # docs/verification.md, section 8)
    pytest.importorskip("ipctk")
    from skfgrow.collisions import CollisionConfig, Contact
    from skfgrow.embedding import residual_energy
    t, rest, target = _grown_square()
    mat = LinearElastic(1e5, 0.3, density=100.0)
    n = rest.shape[1]
    contact = Contact(t, n, CollisionConfig(min_distance=0.005, obstacles=(_wall_at(0.52),)), 0.05,
                      reference=rest)
    free, _, _ = EmbeddingSolver(t, n, mat).step(rest, np.zeros_like(rest), target, 0.01, iterations=10)
    assert 0.52 - free[..., 0].max() < -0.004                        # through the wall
    es = EmbeddingSolver(t, n, mat)
    new, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=30, contact=contact)
    assert es.corrections == 30 and es.cut_corrections >= 1 and es.dropped_corrections == 0
    gap = 0.52 - new.mean(axis=0)[:, 0].max()                      # of the mid-surface
    assert abs(gap - 0.0075) <= 1e-4, gap
    assert es.last_contact.min_distance == pytest.approx(gap, rel=1e-6)
    err, s = _similarity_residual(rest.mean(axis=0), new.mean(axis=0))
    assert abs(s - 1.05) <= 1e-10 and err <= 1e-10
    assert residual_energy(rest_geometry(new, t), target, mat) <= 1e-20
    # out of reach (wall at x = 2) the contact path changes nothing, bit for bit
    far = Contact(t, n, CollisionConfig(min_distance=0.005, obstacles=(_wall_at(2.0),)), 0.05,
                  reference=rest)
    out = [EmbeddingSolver(t, n, mat).step(rest, np.zeros_like(rest), target, 0.01, iterations=5,
                                           contact=c)[0] for c in (None, far)]
    assert np.array_equal(out[0], out[1])


def _corrupted(es, monkeypatch, corrupt):
    """Make the first equilibrium correction of ``es`` go where ``corrupt(start, newton)`` says."""
    calls = []                                     # (start, end) of every implicit solve
    original = es._step

    def spy(r, v, tg, h, *args):
        out = original(r, v, tg, h, *args)
        calls.append((r, out[0]))
        if len(calls) == 2:                        # the step, then correction 1
            return (corrupt(r, out[0]),) + out[1:]
        return out

    monkeypatch.setattr(es, "_step", spy)
    return calls


def test_the_line_search_halves_an_overshooting_correction(monkeypatch):
    # a correction three times the Newton step raises the residual energy (for a quadratic
    # energy E(s) = E0 - g.d (s - s^2/2): +1.5 g.d at s = 3); the line search takes
    # half of it, which lowers the energy (-0.375 g.d), and then goes on correcting
    t, rest, target = _grown_square()
    es = EmbeddingSolver(t, rest.shape[1], LinearElastic(1e5, 0.3, density=100.0))
    calls = _corrupted(es, monkeypatch, lambda start, newton: start + 3.0 * (newton - start))
    new, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=3)
    assert es.halved_corrections == 1 and es.corrections == 3 and es.dropped_corrections == 0
    assert len(calls) == 4
    (_, after_step), (_, newton) = calls[0], calls[1]
    assert np.allclose(calls[2][0], after_step + 1.5 * (newton - after_step), rtol=0, atol=1e-14)


def test_a_correction_that_inverts_at_every_fraction_is_dropped(monkeypatch):
    # the first correction is made to turn every director a hundred times through the
    # sheet: every fraction down to 1/16 still inverts the wedges, so it is dropped and the
    # step returns the state before it
    t, rest, target = _grown_square()
    es = EmbeddingSolver(t, rest.shape[1], LinearElastic(1e5, 0.3, density=100.0))

    def flip(start, newton):
        mid, d = 0.5 * (start[0] + start[1]), start[0] - start[1]
        return np.stack([mid - 49.5 * d, mid + 49.5 * d])      # director d -> -99 d

    calls = _corrupted(es, monkeypatch, flip)
    new, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=3)
    assert len(calls) == 2 and es.dropped_corrections == 1 and es.corrections == 0
    assert np.array_equal(new, calls[0][1])       # the dynamic step's state


def test_a_correction_that_only_raises_the_energy_ends_the_corrections(monkeypatch):
    # a "correction" that thickens every wedge by 10 % keeps the wedges upright but raises
    # the residual energy at every fraction: the state is taken as converged, not moved
    t, rest, target = _grown_square()
    es = EmbeddingSolver(t, rest.shape[1], LinearElastic(1e5, 0.3, density=100.0))

    def thicken(start, newton):
        mid, d = 0.5 * (start[0] + start[1]), start[0] - start[1]
        return np.stack([mid + 0.55 * d, mid - 0.55 * d])

    calls = _corrupted(es, monkeypatch, thicken)
    new, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=3)
    assert es.converged_steps == 1 and es.corrections == 0 and es.dropped_corrections == 0
    assert np.array_equal(new, calls[0][1])


def test_a_correction_whose_matrix_cannot_be_factored_is_dropped(monkeypatch):
    # the long step's matrix of a correction can be too ill-conditioned to factor (the
    # ripple bouquet with two corrections per step, at 10.28 s: cholmod pivot ratio
    # 2.8e-17 with a stiff barrier on a 1e-3 thick sheet); the correction is dropped and
    # the step keeps the state before it instead of ending the run
    from skfgrow.solvers import SolverError
    t, rest, target = _grown_square()
    es = EmbeddingSolver(t, rest.shape[1], LinearElastic(1e5, 0.3, density=100.0))
    original, calls = es._step, []

    def singular_second(*args):
        calls.append(args[0])
        if len(calls) == 3:                        # the step, correction 1, then correction 2
            raise SolverError("cholmod", "matrix is numerically singular")
        return original(*args)

    monkeypatch.setattr(es, "_step", singular_second)
    new, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=3)
    assert es.corrections == 1 and es.dropped_corrections == 1 and len(calls) == 3
    assert np.array_equal(new, calls[2])           # the state correction 1 reached


# ---------------------------------------------------------------- fast paths against direct formulas
def _grown_geometry():
    p, t = meshes.rectangle(5, 4, 1.0, 0.8, pattern="alternate")
    p = meshes.perturb(p, t, 0.03, seed=8)
    p[:, 2] = 0.1 * np.sin(2 * p[:, 0])
    shell = Shell.from_surface(p, t, 0.05)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    rng = np.random.default_rng(9)
    A = rng.normal(scale=0.02, size=(len(t), 9, 3, 3))
    target = add_growth(rg, initial_target(rg), 0.5 * (A + np.swapaxes(A, -1, -2)))
    return rest, t, rg, target


def _direct_residual(rg, target):
    # eps = T e T^T with T = F G^-1 from a LAPACK inverse (the formula before the fast path)
    T = np.matmul(rg.geom.frame, np.linalg.inv(rg.G))
    return T @ (0.5 * (target - rg.metric)) @ np.swapaxes(T, -1, -2)


def test_residual_strain_equals_full_rotation():
    from skfgrow.embedding import residual_strain, residual_voigt
    from skfgrow.shell import metric
    _, _, rg, target = _grown_geometry()
    ref = _direct_residual(rg, target)
    assert np.abs(ref).max() > 1e-3
    assert np.abs(residual_strain(rg, target) - ref).max() <= 1e-12 * np.abs(ref).max()
    # blocks of any size give the same values as one pass (a call on other values first,
    # so that a row no block wrote would not hold these values by chance)
    from skfgrow.embedding import _push_forward
    whole = _push_forward(rg.rotation, 0.5 * (target - rg.metric))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(metric, "METRIC_BLOCK", 7)
        residual_voigt(rg, target + 1.0)
        assert len(rg.M) > 7 and np.array_equal(residual_voigt(rg, target), whole)


def test_add_growth_equals_direct_formula():
    # oracle: I + S A T with S = G F^T, A = R inc R^T, T = F G^-1 (LAPACK inverse)
    from skfgrow.shell.metric import point_rotations
    _, _, rg, target = _grown_geometry()
    inc = np.random.default_rng(4).normal(scale=0.01, size=target.shape)
    R = point_rotations(rg.geom.frame, rg.frame)
    S = np.matmul(rg.G, np.swapaxes(rg.geom.frame, -1, -2))
    T = np.matmul(rg.geom.frame, np.linalg.inv(rg.G))
    I_Am = np.eye(3) + S @ (R @ inc @ np.swapaxes(R, -1, -2)) @ T
    ref = I_Am @ target @ np.swapaxes(I_Am, -1, -2)
    new = add_growth(rg, target, inc)
    assert np.abs((new - target) - (ref - target)).max() <= 1e-12 * np.abs(ref - target).max()
    rg._levels = False                            # the general path (no per-level structure)
    new = add_growth(rg, target, inc)
    assert np.abs((new - target) - (ref - target)).max() <= 1e-12 * np.abs(ref - target).max()


def test_tension_part_equals_lapack():
    # oracle: LAPACK eigh, P = V max(w, 0) V^T; includes near-repeated spectra across 0
    from skfgrow.embedding import _tension_part, _tension_part_eigh
    rng = np.random.default_rng(2)
    Q, _ = np.linalg.qr(rng.standard_normal((400, 3, 3)))
    cases = [rng.standard_normal((2000, 6)), np.zeros((3, 6))]
    for w in ([1, 1e-9, -1], [1, -1e-12, -2e-12], [1, 1 - 1e-7, -1], [1e-3, -1e-3 + 1e-12, -1e-3],
              [1, 0, 0], [0, 0, -1], [2, 2, 2], [1e-200, -1e-200, 0]):
        S = (Q * np.array(w, float)) @ np.swapaxes(Q, -1, -2)
        cases.append(np.stack([S[:, 0, 0], S[:, 1, 1], S[:, 2, 2], S[:, 0, 1], S[:, 1, 2], S[:, 0, 2]], -1))
    for sig in cases:
        scale = np.maximum(np.abs(sig).max(axis=-1, keepdims=True), 1e-300)
        err = np.abs(_tension_part(sig) - _tension_part_eigh(sig)) / scale
        assert err.max() <= 1e-13, err.max()
    # blocks of any size give the same values as one pass
    from skfgrow import embedding
    whole = _tension_part(cases[0])
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(embedding, "_TENSION_BLOCK", 301)
        assert np.array_equal(_tension_part(cases[0]), whole)


def test_geometric_stiffness_equals_direct_formula():
    # oracle: K_AB = sum_q dV grad_A . sigma+ grad_B I_3 with grad = psi T^T, T = F G^-1,
    # sigma+ from LAPACK eigh (the formula before the covariant pull-back)
    from skfgrow.embedding import _tension_part_eigh, geometric_stiffness
    from skfgrow.shell.kernels import _psi, tensor_to_voigt, voigt_to_tensor
    _, t, rg, target = _grown_geometry()
    mat = LinearElastic(1e5, 0.3, density=100.0)
    rule = rg.geom._formulation.rule
    eps = tensor_to_voigt(_direct_residual(rg, target))
    sig = voigt_to_tensor(_tension_part_eigh(-eps @ mat.voigt_shell().T) * [1, 1, 1, 2, 2, 2])
    T = np.matmul(rg.geom.frame, np.linalg.inv(rg.G))
    grad = np.einsum("qak,eqlk->eqal", _psi(rule.N, rule.zeta), T)
    k = np.einsum("eqal,eqlj,eqbj,eq->eab", grad, sig, grad, rg.geom.dV)
    ref = np.einsum("eab,cd->eacbd", k, np.eye(3)).reshape(len(t), 18, 18)
    K = geometric_stiffness(rg, target, mat)
    assert np.abs(ref).max() > 0
    assert np.abs(K - ref).max() <= 1e-11 * np.abs(ref).max()


def test_the_corrections_matrix_is_the_out_of_plane_derivative_of_the_plastic_forces():
    # oracle: central finite differences of the assembled plastic forces f_p(X).  On a flat
    # sheet in plane stress, an out-of-plane move of the mid-surface changes the volume
    # weights only to second order, so -df_p/dX along it is the material stiffness plus
    # the geometric stiffness of the whole residual stress, up to what the matrix leaves
    # out: the residual stress's terms through the transverse shear (the mid-surface tilts,
    # the director does not).  Measured by hand, they are 1.4e-1, 1.1e-2, 9.4e-4 of the
    # geometric term at t = 0.05, 0.005, 5e-4 (the same at residual strains of 1e-2 to
    # 1e-4), and fall with the shear stiffness: 10x less with 10x the shear stabilisation,
    # 2.8, 20, 171x the geometric term without it ("ans-unstabilised"; the plain wedge 3.6,
    # 23, 215x).  So for thin "ans" sheets, where the tension decides the stiffness against
    # bending, the matrix is the Jacobian to about 1 %.  (Along the directors those terms
    # are 3x the geometric term, but there the shear stiffness dominates: 7e-4 of J.)
    from skfgrow.embedding import geometric_stiffness, plastic_forces
    from skfgrow.shell.geometry import element_dofs, front_back_to_mid_dir, mid_dir_to_front_back
    from skfgrow.shell.kernels import element_stiffness
    from skfgrow.solvers import SparsePattern
    rng = np.random.default_rng(0)
    p, t = meshes.rectangle(3, 3, 1.0, 1.0)
    p[:, :2] += 0.03 * rng.uniform(-1, 1, (len(p), 2))
    n, thickness = len(p), 0.005
    shell = Shell.from_surface(p, t, thickness)
    mat = LinearElastic(1e5, 0.3, density=100.0)
    rest = np.stack([shell.front, shell.back])
    rg = rest_geometry(rest, t)
    pattern = SparsePattern(element_dofs(t, n), 6 * n)
    md = front_back_to_mid_dir(rest).reshape(-1)
    move = np.zeros(6 * n)
    move.reshape(2, n, 3)[0, :, 2] = rng.standard_normal(n)       # mid-surface z only
    g = np.abs(rng.standard_normal(rg.G.shape))
    g[..., 2, :] = g[..., :, 2] = 0.0                              # in-plane growth
    Km = pattern.assemble(element_stiffness(rg.geom, mat)).toarray()
    errors = {}
    for sign, name in ((-1.0, "tension"), (1.0, "compression")):  # shrinking / growing sheet
        target = add_growth(rg, initial_target(rg), sign * 1e-2 * (g + np.swapaxes(g, -1, -2)))

        def forces(x):
            moved = rest_geometry(mid_dir_to_front_back(x.reshape(2, n, 3)), t)
            return pattern.assemble_vector(plastic_forces(moved, target, mat))

        step = 1e-7 * thickness
        J = -(forces(md + step * move) - forces(md - step * move)) / (2 * step)
        for tension_only in (False, True):
            Kg = pattern.assemble(geometric_stiffness(rg, target, mat, tension_only=tension_only))
            errors[name, tension_only] = np.linalg.norm(J - (Km + Kg) @ move) / np.linalg.norm(J)
        errors[name, None] = np.linalg.norm(J - Km @ move) / np.linalg.norm(J)
    # with the whole stress: measured 6.4e-3 of J, shrinking and growing alike
    assert errors["tension", False] <= 2e-2 and errors["compression", False] <= 2e-2, errors
    # negative controls: the material stiffness alone misses the stress (0.96 / 0.99 of J),
    # and the steps' tension-only part misses the compression (1.04 of J; 0.08 where the
    # sheet shrinks: the random shrinkage leaves some points compressed one way)
    assert errors["tension", None] >= 0.5 and errors["compression", None] >= 0.5, errors
    assert errors["compression", True] >= 0.5 and errors["tension", True] <= 0.2, errors


def test_solver_step_equals_general_implicit_velocity():
    # oracle: dynamics.implicit_velocity (sparse sum M + K, fancy-indexed Dirichlet rows)
    from skfgrow.dynamics import implicit_velocity, mass_matrix, pinned_mask
    from skfgrow.embedding import lumped_masses
    from skfgrow.shell.kernels import element_stiffness
    from skfgrow.solvers import LinearSolver
    rest, t, rg, target = _grown_geometry()
    n = rest.shape[1]
    mat = LinearElastic(1e5, 0.3, density=100.0)
    es = EmbeddingSolver(t, n, mat)
    K = es.pattern.assemble(element_stiffness(rg.geom, mat))
    lumped = lumped_masses(rest, t, mat.density)
    rng = np.random.default_rng(6)
    v0, f = rng.standard_normal(6 * n), rng.standard_normal(6 * n)
    for pinned in (None, np.arange(n) < 4):
        ref = implicit_velocity(mass_matrix(lumped), K, v0, f, 0.01, es.alpha, es.beta,
                                pinned_mask(pinned, n), LinearSolver("splu"))
        got = es.implicit_velocity(lumped, K, v0, f, 0.01, pinned)
        assert np.abs(got - ref).max() <= 1e-10 * np.abs(ref).max()
        if pinned is not None:
            assert not np.any(got[:, pinned])
