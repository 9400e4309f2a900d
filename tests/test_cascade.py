"""Ripple cascade and the ablation of embedding and remeshing (thesis 4.2, 4.6; issue 4).

Oracles: the ripple count of the grown edge (turning points of its height
profile with a hysteresis of 10 sheet thicknesses, skfgrow.measures.edge_ripples)
and the element count.  A generation of ripples shows as a multiplication of
the turning points after the first buckling (issue 4: >= 2x by the end).

The default-settings runs (20 s, ~34k elements, ~9 minutes) are marked
``full`` and run with SKFGROW_FULL=1; the default suite runs the first
seconds of the same case, where refinement and the first ripples appear.
"""
import json

import pytest

from skfgrow.cli import load_case
from skfgrow.measures import ripple_generations
from skfgrow.runner import run

THICKNESS = 1e-3          # the cascade's sheet (skfgrow.demos.ripple_cascade)


def _run(tmp_path, case="ripple_cascade", **overrides):
    scene = load_case(f"cases/{case}.py").build(**overrides)
    out = tmp_path / scene.name
    run(scene, out, progress=False, checkpoint_interval=0)
    return json.loads((out / "summary.json").read_text())


@pytest.mark.slow
def test_cascade_refines_the_edge_and_ripples(tmp_path):
    s = _run(tmp_path, end_time=2.4)
    m = s["measures"]
    assert s["status"] == "finished"
    # 256 elements at the start; the rippling edge refines (measured 4062 at 0.96 s, 6042 at 2.4 s)
    assert s["elements"] >= 2000
    # the edge has buckled (>= 10 thicknesses tall) into at least 4 waves (8 turning points)
    assert m["edge_height"] >= 10 * THICKNESS
    assert m["edge_extrema"] >= 8
    assert s["timings_s"]["MESH"] > 0
    assert [r["time"] for r in s["history"]][:3] == pytest.approx([0.0, 0.48, 0.96])


@pytest.mark.full
def test_cascade_default_run_grows_generations_of_ripples(tmp_path):
    s = _run(tmp_path)
    assert s["status"] == "finished"
    assert s["elements"] >= 10_000                     # issue 4: 256 -> >= 10k
    g = ripple_generations(s["history"], buckle_height=10 * THICKNESS)
    assert g["ratio"] >= 2.0, g                         # measured 8 -> 40 (5x)


@pytest.mark.slow
def test_ablation_embedding_and_remeshing_give_the_most_ripples(tmp_path):
    # the four runs of thesis 4.6 at their default settings (about 1 minute in all);
    # measured: A 7, B 12, C 5, D 17 turning points with CHOLMOD (2026-12-25; C 8 with the
    # cascade's earlier remesher; A gave 6 with the diffusion's earlier SuperLU ordering:
    # round-off decides how it crumples); D also refines (9820 elements)
    module = load_case("cases/ablation.py")
    figure = tmp_path / "ablation.png"
    runs = module.run_all(tmp_path, figure=figure)
    count = {v: s["measures"]["edge_extrema"] for v, s in runs.items()}
    assert all(s["status"] == "finished" for s in runs.values())
    assert count["D"] > max(count["A"], count["B"], count["C"]), count
    assert runs["A"]["elements"] == runs["B"]["elements"] == 256
    assert runs["D"]["elements"] > 10 * 256
    assert figure.stat().st_size > 10_000
