"""The fields a frame writes (``Scene.point_data``, ``Scene.cell_data``) against
independent formulas.

Oracle for the residual stress: a sheet whose boundary is pinned cannot grow in
its plane, so uniform isotropic in-plane growth g stays whole as residual strain
(eps_11 = eps_22 = g, no transverse components), and a thin sheet carries it in
plane stress: sigma_ab = E / (1 - nu^2) ((1 - nu) eps_ab + nu eps_cc delta_ab),
sigma_i3 = 0 (Timoshenko & Woinowsky-Krieger, *Theory of plates and shells*,
ch. 1).
"""
from __future__ import annotations

import numpy as np
import pytest

from skfgrow import mesh as meshes
from skfgrow.growth import Species
from skfgrow.scene import Scene, SceneConfig
from skfgrow.shell.geometry import Shell
from skfgrow.shell.material import LinearElastic

E, NU = 2e5, 0.3


def _held_sheet():
    p, t = meshes.rectangle(6, 6, 1.0, 1.0)
    p = meshes.perturb(p, t, 0.02, seed=2)
    scene = Scene(Shell.from_surface(p, t, 0.02), LinearElastic(E, NU, density=100.0),
                  [Species("g", 0.0, growth="ISO", absorption=0.5, gain=0.02)],
                  initial={"g": np.ones(len(p))}, pinned=meshes.boundary_vertices(t, len(p)),
                  config=SceneConfig(dt=0.01, end_time=1.0))
    scene.step()
    return scene


def test_residual_stress_is_the_plane_stress_of_the_residual_strain():
    scene = _held_sheet()
    eps = scene.residual_strain()
    # the growth stayed whole as in-plane strain: 0.5 * 0.02 * (1 + 0.01 / 2), the
    # Green strain of a stretch 1.01
    assert np.abs(eps[..., 0, 0] - 0.01005).max() <= 1e-10
    assert np.abs(eps[..., 1, 1] - 0.01005).max() <= 1e-10
    assert np.abs(eps[..., :, 2]).max() <= 1e-12
    tr = eps[..., 0, 0] + eps[..., 1, 1]
    plane = E / (1 - NU ** 2) * ((1 - NU) * eps[..., :2, :2] + NU * tr[..., None, None] * np.eye(2))
    expected = np.sqrt(np.einsum("eqij,eqij->eq", plane, plane)).mean(axis=1)
    cells = scene.cell_data()
    np.testing.assert_allclose(cells["residual_stress"], expected, rtol=1e-10)
    assert cells["residual_stress"] == pytest.approx(np.sqrt(2) * E * 0.01005 / (1 - NU), rel=1e-9)
    # negative control: the 3-D law (the frames' before 2026-12-25) is 47 % higher here
    lam, mu = LinearElastic(E, NU).lame
    solid = 2 * mu * eps + lam * (tr + eps[..., 2, 2])[..., None, None] * np.eye(3)
    assert np.sqrt(np.einsum("eqij,eqij->eq", solid, solid)).mean() > 1.4 * expected.mean()
    # and the plastic strain is the residual strain's magnitude
    np.testing.assert_allclose(cells["plastic_strain"], np.sqrt(2) * 0.01005, rtol=1e-9)


def test_point_data_are_what_their_names_say():
    scene = _held_sheet()
    s = scene.state
    s.world = s.world + np.array([0.1, -0.2, 0.3])             # a rigid shift of the world
    points = scene.point_data()
    assert np.array_equal(points["displacement"], s.world[0] - scene.origin)
    normal = points["normal"]
    assert np.abs(np.linalg.norm(normal, axis=1) - 1).max() <= 1e-12
    # from the back to the front
    assert np.min(np.sum(normal * (s.world[0] - s.world[1]), axis=1)) > 0
    assert np.array_equal(points["g"], s.morphogen[:, 0])
    assert np.array_equal(points["g_absorbed"], s.absorbed[:, 0])
    assert np.array_equal(points["pinned"].astype(bool), s.pinned)


def test_a_species_name_that_a_frame_field_has_is_refused():
    # before, the frame silently wrote the displacement (or the absorbed part) over it
    p, t = meshes.rectangle(2, 2)
    build = lambda *names: Scene(Shell.from_surface(p, t, 0.02), LinearElastic(1e4, 0.3),
                                 [Species(n, 0.0) for n in names])
    with pytest.raises(ValueError, match=r"species\[0\]: the name 'normal' is the frames' normal"):
        build("normal")
    with pytest.raises(ValueError, match=r"species\[1\]: the name 'a_absorbed' is the absorbed part of "
                                         r"species 'a'"):
        build("a", "a_absorbed")
    with pytest.raises(ValueError, match=r"species\[1\]: the name 'a' is already species\[0\]'s"):
        build("a", "a")
    assert build("a", "b").point_data().keys() >= {"a", "b", "a_absorbed", "b_absorbed"}
