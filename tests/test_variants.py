"""Plastic embedding against the multiplicative decomposition, and the world solve.

Oracle for the strip: uniaxial bend growth g (+g back, -g front) wants a
stress-free cylinder of curvature kappa = bend_curvature(g, t) (the element's
own quadrature; see skfgrow.growth).  Oracle for the world solve: a cantilever
strip under a small gravity load settles on the linear static solution.
"""
import numpy as np
import pytest

from skfgrow import mesh as meshes
from skfgrow.dynamics import solve_static
from skfgrow.embedding import lumped_masses
from skfgrow.growth import Species
from skfgrow.scene import Scene, SceneConfig
from skfgrow.shell.geometry import Shell
from skfgrow.shell.material import LinearElastic
from skfgrow.verification import bend_roll


def _roll(method, turns, **kwargs):
    return bend_roll(turns, method=method, **kwargs)


def test_embedding_rolls_a_full_turn_to_the_predicted_curvature():
    # one full turn of the strip, 20 elements along it: the fitted curvature over the
    # analytic one of its growth profile (skfgrow.growth.bend_curvature, in
    # skfgrow.verification.bend_roll); measured 0.99687 on 2026-12-25, within 0.5 %
    assert abs(_roll("embed", 1.0) - 1) <= 0.005


@pytest.mark.slow
def test_thin_strip_reaches_the_cylinder_but_slowly():
    # L/t = 1000, a fifth of a turn (3.6 deg per element).  The fixed point is the predicted
    # cylinder (within 0.1 % after 3000 steps of relaxation, both elements), but a thin sheet
    # approaches it slowly: after the 300 steps that suffice at L/t = 100 (there: 0.99998)
    # the strip has 15 % of the curvature with the shear-stabilised "ans" (measured 0.148)
    # and 73 % with MITC3 tying alone (0.727).  The brake is the stiffness-proportional
    # damping beta K (thesis: beta = 0.05 s): without it the same 300 steps give 1.069
    # (still ringing), with beta = 0.005 s 0.880.  docs/method.md, "Thin sheets lag behind
    # their growth".
    assert _roll("embed", 0.2, thickness=0.001) < 0.3
    assert _roll("embed", 0.2, thickness=0.001, formulation="ans-unstabilised") > 0.6
    assert abs(_roll("embed", 0.2, thickness=0.001, beta=0.0) - 1) < 0.1
    for f in ("ans", "ans-unstabilised"):
        assert abs(_roll("embed", 0.2, thickness=0.001, n_relax=3000, formulation=f) - 1) <= 1e-3


def test_equilibrium_iterations_let_a_thin_strip_keep_up_with_its_growth():
    # the same thin strip (L/t = 1000) 50 steps after its growth ended: 0.041 of its cylinder
    # with the thesis's single damped step, within 0.1 % with two quasi-static corrections
    # per step (measured 1.0002); at L/t = 100: 1.0012 without, 0.99998 with
    assert _roll("embed", 0.2, thickness=0.001, n_relax=50) < 0.1
    assert abs(_roll("embed", 0.2, thickness=0.001, n_relax=50, iterations=2) - 1) <= 1e-3
    assert abs(_roll("embed", 0.2, n_relax=50, iterations=2) - 1) <= 1e-3


def test_equilibrium_corrections_to_a_tolerance_hold_a_thin_strip_on_its_cylinder():
    # iterated until a correction lowers the residual energy by less than 1e-3 of it (at most
    # ten per step), the thin strip (L/t = 1000) is on its predicted cylinder at every step:
    # at the end of its growth 0.9999 (two corrections: 0.720; none: 0.027)
    assert abs(_roll("embed", 0.2, thickness=0.001, n_relax=0, iterations=10, tolerance=1e-3) - 1) <= 1e-3
    assert _roll("embed", 0.2, thickness=0.001, n_relax=0, iterations=2) < 0.8


def test_equilibrium_iterations_are_refused_where_they_would_be_wrong():
    from skfgrow.collisions import CollisionConfig
    with pytest.raises(ValueError, match="equilibrium_iterations must be an integer"):
        SceneConfig(equilibrium_iterations=-1)
    with pytest.raises(ValueError, match="equilibrium_iterations must be an integer"):
        SceneConfig(equilibrium_iterations=1.5)
    with pytest.raises(ValueError, match="multiplicative variant does not have"):
        SceneConfig(equilibrium_iterations=2, embedding="multiplicative")
    # with contact the corrections pass the CCD (tests/test_collisions.py)
    assert SceneConfig(equilibrium_iterations=2, collisions=CollisionConfig()).equilibrium_iterations == 2
    assert SceneConfig(equilibrium_iterations=2).equilibrium_iterations == 2
    for bad in (-1e-3, 1.0, float("nan"), "0.1", True):
        with pytest.raises(ValueError, match="equilibrium_tolerance must be a number in"):
            SceneConfig(equilibrium_iterations=2, equilibrium_tolerance=bad)


def test_multiplicative_decomposition_drifts_on_large_growth():
    # the same scene with a fixed rest configuration and a corotated linear world:
    # fine for a small roll, but one turn (18 degrees per element) is off by > 10 %
    assert abs(_roll("multiplicative", 0.25) - 1) <= 0.02
    assert abs(_roll("multiplicative", 1.0) - 1) > 0.10


def test_both_variants_diffuse_on_the_grown_sheet():
    # the morphogen lives on the tissue as it is now (the thesis's code diffused on the
    # template: a bug): with embedding the rest configuration grows, with the
    # multiplicative variant (rest fixed, F = Fe Fp) only the world does
    p, t = meshes.rectangle(6, 6, 1.0, 1.0, pattern="alternate")
    species = [Species("g", 1e-3, growth="ISO", gain=5.0)]
    for embedding, grown in (("embed", "rest"), ("multiplicative", "world")):
        scene = Scene(Shell.from_surface(p, t, 0.05), LinearElastic(1e5, 0.3, density=100.0), species,
                      initial={"g": np.ones(len(p))},
                      config=SceneConfig(dt=0.01, end_time=0.2, embedding=embedding))
        for _ in range(20):
            scene.step()
        s = scene.state
        front = getattr(s, grown)[0]
        area = meshes.triangle_areas(front, t).sum()
        assert area > 1.15                    # grown by ~16 % (template: 1)
        points, *_ = scene.diffusion_mesh()
        assert np.array_equal(points, front)
        # and the amount the scene reports is on that surface (the diffusion conserves it)
        assert scene.morphogen_amount()[0] == pytest.approx(
            meshes.triangle_areas(front, t).sum() * s.morphogen[:, 0].mean(), rel=0.05)


def test_world_solve_under_gravity_settles_on_the_static_solution():
    length, width, th = 1.0, 0.05, 0.01
    p, t = meshes.rectangle(20, 2, length, width, pattern="alternate", center=False)
    shell = Shell.from_surface(p, t, th)
    mat = LinearElastic(1e6, 0.0, density=1.0)
    pinned = np.isclose(p[:, 0], 0.0)
    g = (0.0, 0.0, -1e-4)                       # small load: linear regime
    scene = Scene(shell, mat, [Species("none", 0.0, absorption=0.0)], pinned=pinned,
                  config=SceneConfig(dt=0.05, end_time=10.0, gravity=g, damping_alpha=2.0))
    for _ in range(200):
        scene.step()
    lumped = lumped_masses(scene.state.rest, t, 1.0)
    fixed = np.zeros((2, len(p), 3), bool)
    fixed[:, pinned] = True
    ref = solve_static(shell, mat, fixed=fixed, forces=lumped[..., None] * np.asarray(g))
    tip = np.isclose(p[:, 0], length)
    w = (scene.state.world - scene.state.rest)[:, tip, 2].mean()
    w_ref = ref.displacement[:, tip, 2].mean()
    assert w == pytest.approx(w_ref, rel=1e-3)
    # the rest configuration is untouched (no growth), the world carries the load
    assert np.array_equal(scene.state.rest, np.stack([shell.front, shell.back]))
