"""Bad input to a Scene and its SceneConfig is refused when the scene is built.

Oracle: each case below changes one argument of a scene that builds and runs
(the first test), to a value the simulation cannot use; the scene must raise
ValueError naming the argument, before any step.  Without these checks each
either ran and did something else than asked (a NaN held value switched its
source off, vertex ids were cast to a mask holding every vertex but id 0, an
all-False mask released nothing) or failed steps later with a message that
named something else (a singular matrix for a NaN initial concentration,
numpy's broadcast or ufunc errors, an AttributeError) -- all reproduced on
the code before 2026-12-25.
"""
from __future__ import annotations

import numpy as np
import pytest

from skfgrow import LinearElastic, Shell, mesh
from skfgrow.growth import Species
from skfgrow.scene import Incision, MorphogenSource, Scene, SceneConfig

P, T = mesh.rectangle(4, 4)
N = len(P)
HELD = np.linalg.norm(P[:, :2], axis=1) < 0.3


def _build(**change):
    parts = dict(shell=Shell.from_surface(P, T, 0.05), material=LinearElastic(1e4, 0.3, density=100),
                 species=[Species("g", diffusion=0.01, growth="ISO", absorption=0.05)],
                 sources=[MorphogenSource(HELD, {"g": 1.0})],
                 config=SceneConfig(dt=0.01, end_time=0.02, output_interval=0.01))
    parts.update(change)
    shell, material, species = parts.pop("shell"), parts.pop("material"), parts.pop("species")
    return Scene(shell, material, species, **parts)


def test_the_scene_the_cases_change_builds_and_grows():
    scene = _build(initial={"g": np.zeros(N)}, pinned=np.zeros(N, bool), imperfection=1e-3,
                   incisions=[Incision(1.0, point=(0, 0, 0), normal=(1, 0, 0))])
    area = mesh.triangle_areas(scene.state.rest[0], scene.state.triangles).sum()
    for _ in range(2):
        scene.step()
    assert scene.state.absorbed.sum() > 0
    assert mesh.triangle_areas(scene.state.rest[0], scene.state.triangles).sum() > area


def _source(**change):
    kw = dict(nodes=HELD, values={"g": 1.0})
    kw.update(change)
    return [MorphogenSource(**kw)]


BAD_SCENES = [
    # (what, change, message)
    ("NaN held value", dict(sources=_source(values={"g": float("nan")})), r"sources\[0\].values\['g'\].*finite"),
    ("no species held", dict(sources=_source(values={})), r"sources\[0\].values must be a non-empty"),
    ("vertex ids", dict(sources=_source(nodes=np.flatnonzero(HELD))), r"sources\[0\].nodes.*bool.*vertex ids"),
    ("ids of length n", dict(sources=_source(nodes=np.arange(N) % 3)), r"sources\[0\].nodes.*bool mask"),
    ("empty hold", dict(sources=_source(nodes=np.zeros(N, bool))), r"sources\[0\] holds no vertex"),
    ("production 'no'", dict(sources=_source(production="no")), r"sources\[0\].production must be True or False"),
    ("window as text", dict(sources=_source(t_start="a")), r"sources\[0\].t_start must be a number"),
    ("window reversed", dict(sources=_source(t_start=2.0, t_end=1.0)), r"t_start \(2.0\) must be before"),
    ("a dict as source", dict(sources=[{"nodes": HELD}]), r"sources\[0\] must be a MorphogenSource"),
    ("NaN initial", dict(initial={"g": float("nan")}), r"initial\['g'\] is not finite at vertex 0"),
    ("inf initial", dict(initial={"g": np.r_[np.zeros(N - 1), np.inf]}), rf"initial\['g'\] is not finite at vertex {N - 1}"),
    ("short initial", dict(initial={"g": np.ones(N - 1)}), rf"initial\['g'\] must be a number or an \({N},\) array, got shape"),
    ("unknown species", dict(initial={"h": 1.0}), r"unknown species 'h'"),
    ("pins as ids", dict(pinned=np.arange(N) % 3), r"pinned must be a .* bool mask"),
    ("pins as floats", dict(pinned=np.full(N, 0.5)), r"pinned must be a .* bool mask, got dtype float64"),
    ("zero polarity", dict(polarity=(0.0, 0.0, 0.0)), r"polarity must be a finite non-zero 3-vector"),
    ("NaN polarity", dict(polarity=(np.nan, 1.0, 0.0)), r"polarity must be a finite non-zero 3-vector"),
    ("2-vector polarity", dict(polarity=(1.0, 0.0)), r"polarity must be a 3-vector"),
    ("NaN imperfection", dict(imperfection=float("nan")), r"imperfection must be a finite amplitude"),
    ("text imperfection", dict(imperfection="a"), r"imperfection must be a finite amplitude"),
    ("no material", dict(material=None), r"material must be a skfgrow.LinearElastic"),
    ("no species", dict(species=[]), r"species: a scene needs at least one"),
    ("a name as species", dict(species=["g"]), r"species\[0\] must be a skfgrow.growth.Species"),
    ("a tuple as shell", dict(shell=(P, T)), r"shell must be a skfgrow.Shell"),
    ("a dict as config", dict(config={"dt": 0.01}), r"config must be a SceneConfig"),
    ("zero cut normal", dict(incisions=[Incision(1.0, normal=(0, 0, 0))]), r"incisions\[0\].normal must not be zero"),
    ("2-D cut point", dict(incisions=[Incision(1.0, point=(1, 2))]), r"incisions\[0\].point must be a finite 3-vector"),
    ("cut box of one corner", dict(incisions=[Incision(1.0, box=((0, 0, 0),))]), r"incisions\[0\].box must be"),
    ("cut box inside out", dict(incisions=[Incision(1.0, box=((1, 1, 1), (0, 0, 0)))]), r"incisions\[0\].box: lower corner"),
    # the mesh has no line of edges in the plane x = 0.13 (its grid lines are 0.25 apart)
    ("cut off the edges", dict(incisions=[Incision(1.0, point=(0.13, 0, 0))]), r"incisions\[0\]: plane_cut_edges: no interior edge"),
]


@pytest.mark.parametrize("what, change, message", BAD_SCENES, ids=[b[0] for b in BAD_SCENES])
def test_bad_scene_input_is_named_when_the_scene_is_built(what, change, message):
    with pytest.raises(ValueError, match=message):
        _build(**change)


BAD_CONFIGS = [
    ("diffusion_substeps", 1.5, "must be an integer >= 1"),
    ("diffusion_substeps", "2", "must be an integer >= 1"),
    ("bend_profile", "bogus", r"must be one of \('antisymmetric', 'back'\)"),
    ("remesh_interval", float("nan"), "must be a finite number > 0"),
    ("remesh_interval", -1.0, "must be a finite number > 0"),
    ("remesh_interval", "x", "must be a finite number > 0"),
    ("remesh", "yes", "must be a RemeshConfig or None"),
    ("checkpoint_interval", float("nan"), "must be an integer number of steps >= 0"),
    ("checkpoint_interval", 2.5, "must be an integer number of steps >= 0"),
    ("checkpoint_interval", -1, "must be an integer number of steps >= 0"),
    ("dt", "abc", "must be a finite number > 0"),
    ("dt", True, "must be a finite number > 0"),
    ("end_time", np.array([1.0, 2.0]), "must be a finite number > 0"),
    ("damping_beta", "x", "must be a finite number >= 0"),
]


@pytest.mark.parametrize("field, value, message", BAD_CONFIGS,
                         ids=[f"{f}={v!r}" for f, v, _ in BAD_CONFIGS])
def test_bad_config_fields_are_named(field, value, message):
    with pytest.raises(ValueError, match=rf"SceneConfig.{field}.*{message}"):
        SceneConfig(**{field: value})


@pytest.mark.parametrize("width", [0.0, float("nan"), "x", True])
def test_boundary_band_width_is_named(width):
    from skfgrow.scene import boundary_band
    with pytest.raises(ValueError, match="boundary_band: width must be a finite number > 0"):
        boundary_band(P, T, width)
