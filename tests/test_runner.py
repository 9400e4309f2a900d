"""The run driver: frame schedule, checkpoints, summary, bit-identical resume, failures.

The oracle for resume and failure handling is an uninterrupted run of the same
scene: every state array must be *bit-identical* (np.array_equal), the
requirement of issue 3 ("--resume continues bit-identically").  Frame counts
are checked against the integer schedule round(T / dt), which the thesis
code's float-modulo test violated (0.3 % 0.1 != 0 in floating point).
"""
from __future__ import annotations

import dataclasses
import json
import math

import meshio
import numpy as np
import pytest

from skfgrow import LinearElastic, Shell, mesh, runner
from skfgrow.growth import Species
from skfgrow.io import read_pvd
from skfgrow.runner import SUMMARY_KEYS, load_run_checkpoint, run
from skfgrow.scene import STAGES, GrowthError, MorphogenSource, Scene, SceneConfig
from skfgrow.solvers import available_methods


def _parts(material=None, absorption=0.05):
    """Shell, material and species of :func:`_scene`."""
    p, t = mesh.rectangle(4, 4)
    return (Shell.from_surface(p, t, 0.05), material or LinearElastic(1e4, 0.3, density=100),
            [Species("g", diffusion=0.01, growth="ISO", absorption=absorption)])


def _scene(name="tiny", dt=0.01, absorption=0.05, options=None, material=None, **config):
    """A 4x4 sheet growing isotropically from a held source in its centre (32 elements)."""
    shell, material, species = _parts(material, absorption)
    p, _ = mesh.rectangle(4, 4)
    source = np.linalg.norm(p[:, :2], axis=1) < 0.3
    cfg = dict(dt=dt, end_time=0.2, output_interval=0.05, checkpoint_interval=5)
    cfg.update(config)
    return Scene(shell, material, species,
                 sources=[MorphogenSource(source, {"g": 1.0})], imperfection=1e-3,
                 config=SceneConfig(**cfg), name=name, options=options)


def _arrays(scene):
    return scene.state.to_arrays()[0]


def _assert_same_state(a, b):
    xa, xb = _arrays(a), _arrays(b)
    assert xa.keys() == xb.keys()
    for key in xa:
        assert xa[key].dtype == xb[key].dtype, key
        assert np.array_equal(xa[key], xb[key]), f"state array {key!r} differs"
    assert (a.state.step, a.state.time) == (b.state.step, b.state.time)


@pytest.fixture(scope="module")
def reference():
    """Uninterrupted 20-step run, no files; plus the state after 12 steps."""
    full = _scene()
    run(full, end_time=0.2, progress=False)
    part = _scene()
    run(part, end_time=0.12, progress=False)
    return full, part


def test_schedule_frames_checkpoints_and_summary(tmp_path, monkeypatch):
    saved = []
    original = runner._save
    monkeypatch.setattr(runner, "_save", lambda scene, path, extra: (saved.append(scene.state.step),
                                                                      original(scene, path, extra)))
    scene = _scene(end_time=0.6, absorption=0.01)     # slower growth: 0.05 inverts by t = 0.36
    summary = run(scene, tmp_path, output_interval=0.1, checkpoint_interval=25, progress=False)

    # Frames at t = 0, 0.1, ..., 0.6: 7 of them (the float test (k dt) % 0.1 == 0 fails
    # for t = 0.3, 0.5, 0.6).
    frames = read_pvd(tmp_path / "frame.pvd")
    assert [t for t, _ in frames] == pytest.approx([0.1 * k for k in range(7)], abs=1e-12)
    assert sorted(tmp_path.glob("frame_*.vtu")) == [f for _, f in frames]
    # Checkpoints every 25 steps and at the end (60 steps).
    assert saved == [25, 50, 60]
    state, origin, timings, meta = load_run_checkpoint(tmp_path / "checkpoint.npz")
    assert (state.step, meta["case"], meta["config"]["dt"]) == (60, "tiny", 0.01)
    assert np.array_equal(state.rest, scene.state.rest) and np.array_equal(origin, scene.origin)
    assert timings == scene.timings

    # The last frame is the final front world surface, exactly (binary float64 .vtu).
    last = meshio.read(frames[-1][1])
    assert np.array_equal(last.points, scene.state.world[0])
    assert {"g", "displacement", "normal"} <= set(last.point_data)
    assert {"plastic_strain", "residual_stress", "quality", "director_tilt", "bend_angle"} <= set(last.cell_data)

    on_disk = json.loads((tmp_path / "summary.json").read_text())
    for s in (summary, on_disk):
        assert set(SUMMARY_KEYS) <= set(s)
        assert set(s["timings_s"]) == set(STAGES) == set(s["timings_per_step_s"])
        assert (s["status"], s["steps"], s["elements"], s["nodes"]) == ("finished", 60, 32, 25)
        assert s["time"] == pytest.approx(0.6, abs=1e-12)
        for k in STAGES:
            assert s["timings_per_step_s"][k] * 60 == pytest.approx(s["timings_s"][k], rel=1e-12)
        # stage times are parts of the stepping time, which is part of the wall time
        assert sum(s["timings_s"].values()) <= s["seconds_per_step"] * 60 <= s["wall_time_s"]
        assert s["timings_s"]["DIFF"] > 0 and s["timings_s"]["SOLV"] > 0
        assert s["measures"]["kind"] == "sheet" and s["measures"]["n_triangles"] == 32
        assert s["frames"] == 7
    # measures of the final mid-surface against a direct call (independent of the runner)
    from skfgrow.measures import shape_summary
    w = scene.state.world
    direct = shape_summary(0.5 * (w[0] + w[1]), scene.state.triangles, scene.origin)
    assert on_disk["measures"]["height_ratio"] == pytest.approx(direct["height_ratio"], rel=1e-12)
    # the resolution of the final rest configuration and its warnings, against direct calls
    from skfgrow.measures import mesh_resolution, resolution_warnings
    res = mesh_resolution(scene.state.rest[0], scene.state.rest[1], scene.state.triangles)
    assert on_disk["resolution"] == pytest.approx(res, rel=1e-12)
    # ... after the source-dose check's (the 32-element sheet resolves neither)
    from skfgrow.dose import check_source_dose, dose_warnings
    assert on_disk["warnings"] == dose_warnings(on_disk["source_dose"]) + resolution_warnings(res)
    dose_direct = check_source_dose(_scene(absorption=0.01), end_time=0.6)
    assert on_disk["source_dose"]["species"] == dose_direct["species"]


def test_incommensurate_interval_and_no_output(tmp_path):
    # 0.03 s = 3 steps: frames at steps 0, 3, ..., 18 and the end (20) -> 8 frames.
    scene = _scene()
    summary = run(scene, tmp_path, output_interval=0.03, progress=False)
    steps = [round(t / 0.01) for t, _ in read_pvd(tmp_path / "frame.pvd")]
    assert steps == [0, 3, 6, 9, 12, 15, 18, 20]
    assert summary["frames"] == 8
    # without out_dir: the same run, nothing written
    other = _scene()
    s2 = run(other, None, progress=False)
    assert s2["steps"] == 20 and s2["out_dir"] is None and s2["frames"] == 0
    _assert_same_state(scene, other)


def test_resume_is_bit_identical(tmp_path, reference):
    full, _ = reference
    first = _scene()
    run(first, tmp_path, end_time=0.07, progress=False)          # "killed" after 7 steps
    t7 = load_run_checkpoint(tmp_path / "checkpoint.npz")[2]
    # resuming to the checkpoint's own time takes no step and restores the stage timings
    same = run(_scene(), tmp_path, end_time=0.07, resume=True, progress=False)
    assert same["steps"] == 7 and same["timings_s"] == t7 and t7["DIFF"] > 0
    resumed = _scene()
    summary = run(resumed, tmp_path, resume=True, progress=False)
    _assert_same_state(full, resumed)
    assert np.array_equal(resumed.origin, full.origin)
    assert (summary["resumed_from_step"], summary["steps"], summary["status"]) == (7, 20, "finished")
    times = [t for t, _ in read_pvd(tmp_path / "frame.pvd")]
    assert times == pytest.approx([0.0, 0.05, 0.07, 0.1, 0.15, 0.2], abs=1e-12)


def test_resume_refuses_a_scene_built_differently_or_an_earlier_end(tmp_path):
    # The checkpoint's state would run on under the new scene's parameters: a
    # changed --set E=..., a species' absorption, or a case option such as the mesh
    # size n (its state replaced the new mesh, and the summary recorded the new n
    # beside the old element count).  All resumed silently before 2026-12-25, as
    # did an end time before the checkpoint's (it "finished" at the later time).
    run(_scene(), tmp_path, end_time=0.05, progress=False)
    changed = {
        "material": _scene(material=LinearElastic(2e4, 0.3, density=100)),
        "species": _scene(absorption=0.1),
    }
    for what, scene in changed.items():
        with pytest.raises(runner.RunSetupError, match=rf"built differently \({what}: checkpoint"):
            run(scene, tmp_path, end_time=0.1, resume=True, progress=False)
    optioned = run(_scene(options={"n": 4}), tmp_path / "o", end_time=0.05, progress=False)
    assert optioned["case_options"] == {"n": 4}
    with pytest.raises(runner.RunSetupError, match=r"option n: checkpoint 4 vs scene 5"):
        run(_scene(options={"n": 5}), tmp_path / "o", end_time=0.1, resume=True, progress=False)
    with pytest.raises(runner.RunSetupError, match=r"end_time = 0.03 s: the checkpoint is at t = 0.05 s"):
        run(_scene(), tmp_path, end_time=0.03, resume=True, progress=False)
    # the same scene resumes (to its own time: no step)
    assert run(_scene(), tmp_path, end_time=0.05, resume=True, progress=False)["steps"] == 5


def test_a_fresh_run_leaves_no_checkpoint_of_an_earlier_run(tmp_path):
    # A fresh run into a directory of a longer run deleted its frames but kept its
    # checkpoint (step 20): killed before its own first checkpoint, a --resume
    # went on from the old run's state behind the new run's frames.  Killed here
    # as by SIGKILL: an exception no handler of the runner catches.
    run(_scene(), tmp_path, end_time=0.2, progress=False)
    assert load_run_checkpoint(tmp_path / "checkpoint.npz")[0].step == 20

    def kill(scene):
        if scene.state.step == 3:
            raise SystemExit("killed")

    with pytest.raises(SystemExit):
        run(_scene(), tmp_path, end_time=0.1, checkpoint_interval=0, callback=kill, progress=False)
    assert not (tmp_path / "checkpoint.npz").exists() and not (tmp_path / "summary.json").exists()
    with pytest.raises(runner.RunSetupError, match="no checkpoint"):
        run(_scene(), tmp_path, end_time=0.1, resume=True, progress=False)


def test_a_second_ctrl_c_does_not_cut_the_last_save_short(tmp_path, monkeypatch):
    # The first Ctrl-C makes the runner save the last complete step; a second one
    # while it saves (an impatient user) stopped the saving: the checkpoint stayed
    # the previous one and no summary was written, while the command line said
    # "checkpoint ...".  Here the second SIGINT arrives inside the checkpoint write.
    import os
    import signal
    save = runner._save
    sent = []

    def impatient(scene, path, extra):
        if not sent:
            sent.append(True)
            os.kill(os.getpid(), signal.SIGINT)
        save(scene, path, extra)

    def stop(scene):
        if scene.state.step == 7:
            monkeypatch.setattr(runner, "_save", impatient)
            raise KeyboardInterrupt

    before = signal.getsignal(signal.SIGINT)      # SIG_IGN under nohup, as the suite may run
    with pytest.raises(KeyboardInterrupt):
        run(_scene(), tmp_path, end_time=0.2, checkpoint_interval=5, callback=stop, progress=False)
    assert sent
    assert load_run_checkpoint(tmp_path / "checkpoint.npz")[0].step == 7
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert (summary["status"], summary["steps"]) == ("interrupted", 7)
    assert signal.getsignal(signal.SIGINT) == before       # the handler is given back


def test_summary_records_the_threads_and_a_resume_under_others_warns(tmp_path, monkeypatch):
    # The chaotic cases depend on the BLAS thread count in their round-off (the
    # delicate wrinkle: 46 705 against 46 644 elements at 3 s for 1 and 2 threads,
    # skfgrow.runner.thread_environment), so every run says what it ran with, and a
    # resume under another setting says it need not be bit-identical.
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "1")
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    first = run(_scene(), tmp_path, end_time=0.05, progress=False)
    assert first["threads"]["OPENBLAS_NUM_THREADS"] == "1"
    assert first["threads"]["MKL_NUM_THREADS"] is None and first["threads"]["cpus"] >= 1
    assert load_run_checkpoint(tmp_path / "checkpoint.npz")[3]["threads"] == first["threads"]
    same = run(_scene(), tmp_path, end_time=0.1, resume=True, progress=False)
    assert not [w for w in same["warnings"] if "other threads" in w]
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    other = run(_scene(), tmp_path, end_time=0.15, resume=True, progress=False)
    note = [w for w in other["warnings"] if "other threads" in w]
    assert len(note) == 1 and "OPENBLAS_NUM_THREADS '1' -> '2'" in note[0], other["warnings"]
    assert "cholmod-simplicial" in note[0]           # the way out it names
    assert other["threads"]["OPENBLAS_NUM_THREADS"] == "2"


@pytest.mark.skipif("cholmod-simplicial" not in available_methods(), reason="needs scikit-sparse")
def test_a_thread_independent_backend_resumes_under_other_threads_without_the_warning(tmp_path, monkeypatch):
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    monkeypatch.delenv("MKL_NUM_THREADS", raising=False)
    run(_scene(solver="cholmod-simplicial"), tmp_path, end_time=0.05, progress=False)
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "1")
    same_bits = run(_scene(solver="cholmod-simplicial"), tmp_path, end_time=0.1, resume=True,
                    progress=False)
    assert same_bits["solver"] == "cholmod-simplicial"
    assert not [w for w in same_bits["warnings"] if "other threads" in w]
    # the supernodal one under the same change warns (negative control)
    run(_scene(solver="cholmod"), tmp_path / "c", end_time=0.05, progress=False)
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    warned = run(_scene(solver="cholmod"), tmp_path / "c", end_time=0.1, resume=True, progress=False)
    assert [w for w in warned["warnings"] if "other threads" in w]


def test_a_resumed_run_counts_the_whole_run(tmp_path):
    # The summary's remesh and equilibrium totals of a run resumed from a checkpoint
    # equal an uninterrupted run's (the checkpoint carries the reports), not only
    # what the resumed process did.  Timings are wall clock and excluded.  Remeshes at
    # steps 0, 3, ..., 18 of 20: 7 calls, 4 before the checkpoint at step 10.
    from skfgrow.remesh import RemeshConfig
    kw = dict(remesh=RemeshConfig(size_min=0.1, size_max=0.4), remesh_interval=0.03,
              equilibrium_iterations=2)
    whole = run(_scene(**kw), tmp_path / "whole", progress=False)
    run(_scene(**kw), tmp_path / "part", end_time=0.1, progress=False)
    resumed = run(_scene(**kw), tmp_path / "part", resume=True, progress=False)
    assert whole["remesh"]["calls"] == 7 and whole["remesh"]["changed"] > 0
    assert whole["equilibrium"]["corrections"] > 0
    counts = [k for k in whole["remesh"] if not k.endswith("_s")]
    assert {k: resumed["remesh"][k] for k in counts} == {k: whole["remesh"][k] for k in counts}
    assert resumed["equilibrium"] == whole["equilibrium"]
    part = load_run_checkpoint(tmp_path / "part" / "checkpoint.npz")[3]
    assert len(part["counters"]["remesh"]) == whole["remesh"]["calls"]


def test_resume_from_a_checkpoint_older_than_a_config_field(tmp_path, reference, monkeypatch):
    # a checkpoint written before SceneConfig.equilibrium_iterations existed resumes as if it
    # had the default (0); one that differs from the scene is still refused
    full, _ = reference
    original = runner._config_dict

    def without_new_field(scene):
        d = original(scene)
        d.pop("equilibrium_iterations")
        d.pop("equilibrium_tolerance")
        return d

    monkeypatch.setattr(runner, "_config_dict", without_new_field)
    run(_scene(), tmp_path, end_time=0.07, progress=False)
    monkeypatch.setattr(runner, "_config_dict", original)
    resumed = _scene()
    run(resumed, tmp_path, resume=True, progress=False)
    _assert_same_state(full, resumed)
    other = _scene()
    other.config = dataclasses.replace(other.config, equilibrium_iterations=1)
    with pytest.raises(runner.RunSetupError, match="equilibrium_iterations: checkpoint 0 vs scene 1"):
        run(other, tmp_path, resume=True, progress=False)


def _old_remesh_checkpoint(monkeypatch, out, remesh, missing, **kw):
    """Run a remeshed scene for 5 steps into ``out``, its checkpoint written
    without the RemeshConfig fields ``missing`` (as before they existed)."""
    original = runner._config_dict

    def before(scene):
        d = original(scene)
        for key in missing:
            d["remesh"].pop(key)
        return d

    monkeypatch.setattr(runner, "_config_dict", before)
    run(_scene(remesh=remesh, **kw), out, end_time=0.05, progress=False)
    monkeypatch.setattr(runner, "_config_dict", original)


def test_resume_from_a_checkpoint_older_than_a_remesh_field(tmp_path, monkeypatch):
    # A checkpoint written before RemeshConfig.keep_integral existed (2026-12-24) had no
    # guard: it resumes into a scene with keep_integral=() (the cases that opt out), and is
    # refused, naming the field, by one with the default ("morphogen",).  Without a kept
    # integral its tolerance and budget (2026-12-25) cannot act and are not compared.
    from skfgrow.remesh import RemeshConfig
    kw = dict(remesh_interval=0.03, end_time=0.1)
    off = RemeshConfig(size_min=0.1, size_max=0.4, keep_integral=())
    _old_remesh_checkpoint(monkeypatch, tmp_path, off,
                           ("keep_integral", "keep_integral_tolerance", "keep_integral_budget"), **kw)
    whole = _scene(remesh=off, **kw)
    run(whole, tmp_path / "whole", progress=False)
    resumed = _scene(remesh=off, **kw)
    assert run(resumed, tmp_path, resume=True, progress=False)["resumed_from_step"] == 5
    _assert_same_state(whole, resumed)
    kept = _scene(remesh=RemeshConfig(size_min=0.1, size_max=0.4), **kw)
    with pytest.raises(runner.RunSetupError,
                       match=r"remesh: checkpoint .*'keep_integral': \[\].* vs scene .*'keep_integral': \['morphogen'\]"):
        run(kept, tmp_path, resume=True, progress=False)


def test_resume_from_a_checkpoint_older_than_the_integral_budget(tmp_path, monkeypatch):
    # A checkpoint written with the guard on, before keep_integral_budget existed
    # (2026-12-25), had no budget: it is refused by a scene with the default budget,
    # naming the field, and resumes into one without (keep_integral_budget=None)
    from skfgrow.remesh import RemeshConfig
    kw = dict(remesh_interval=0.03, end_time=0.1)
    kept = RemeshConfig(size_min=0.1, size_max=0.4)
    _old_remesh_checkpoint(monkeypatch, tmp_path, kept, ("keep_integral_budget",), **kw)
    with pytest.raises(runner.RunSetupError,
                       match=r"remesh: checkpoint .*'keep_integral_budget': None.* vs scene "
                             r".*'keep_integral_budget': 0.01"):
        run(_scene(remesh=kept, **kw), tmp_path, resume=True, progress=False)
    resumed = _scene(remesh=dataclasses.replace(kept, keep_integral_budget=None), **kw)
    assert run(resumed, tmp_path, resume=True, progress=False)["resumed_from_step"] == 5


def test_summary_counts_the_equilibrium_corrections(tmp_path):
    # 20 steps, at most 8 corrections each, stopped by the tolerance: the summary gives the
    # scene's counts, and the corrections stop early (measured: 68 corrections, 19 of the
    # 20 steps met 1e-3 before the eighth)
    scene = _scene(equilibrium_iterations=8, equilibrium_tolerance=1e-3)
    summary = run(scene, tmp_path, end_time=0.2, progress=False)
    eq = summary["equilibrium"]
    assert eq == {"iterations_per_step": 8, "tolerance": 1e-3, **scene.equilibrium_counts}
    assert eq["converged_steps"] >= 18 and 20 <= eq["corrections"] < 4 * 20
    assert eq["dropped"] == 0
    assert "equilibrium" not in run(_scene(), tmp_path / "plain", end_time=0.05, progress=False)
    # with corrections, too, a resumed run is bit-identical to the uninterrupted one
    part = tmp_path / "part"
    run(_scene(equilibrium_iterations=8, equilibrium_tolerance=1e-3), part, end_time=0.07, progress=False)
    resumed = _scene(equilibrium_iterations=8, equilibrium_tolerance=1e-3)
    run(resumed, part, end_time=0.2, resume=True, progress=False)
    _assert_same_state(scene, resumed)


def test_ctrl_c_mid_step_checkpoints_last_complete_step(tmp_path, reference):
    full, _ = reference
    scene = _scene()
    original = scene._embed

    def interrupt_at_step_9():
        # diffusion and growth of step 10 have already changed the state here
        if scene.state.step == 9:
            raise KeyboardInterrupt
        original()

    scene._embed = interrupt_at_step_9
    with pytest.raises(KeyboardInterrupt):
        run(scene, tmp_path, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert (summary["status"], summary["steps"]) == ("interrupted", 9)
    assert "resume" in summary["message"]
    state, *_ = load_run_checkpoint(tmp_path / "checkpoint.npz")
    assert state.step == 9
    resumed = _scene()
    run(resumed, tmp_path, resume=True, progress=False)
    _assert_same_state(full, resumed)


def test_ctrl_c_from_callback(tmp_path, reference):
    full, _ = reference

    def stop(scene):
        if scene.state.step == 13:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run(_scene(), tmp_path, callback=stop, progress=False)
    assert load_run_checkpoint(tmp_path / "checkpoint.npz")[0].step == 13
    resumed = _scene()
    run(resumed, tmp_path, resume=True, progress=False)
    _assert_same_state(full, resumed)


def test_growth_error_writes_last_good_state(tmp_path, reference):
    _, part = reference
    scene = _scene()
    original = scene._check

    def fail_at_step_12():
        if scene.state.step == 12:
            raise GrowthError("step 13 (t = 0.12 s): inverted element(s) [3]")
        original()

    scene._check = fail_at_step_12
    with pytest.raises(GrowthError, match="inverted"):
        run(scene, tmp_path, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "failed" and "inverted element(s) [3]" in summary["message"]
    assert summary["steps"] == 12
    state, *_ = load_run_checkpoint(tmp_path / "checkpoint.npz")
    _assert_same_state(part, scene)                     # the scene restored the state after 12 steps
    assert np.array_equal(state.rest, part.state.rest) and state.step == 12
    frames = read_pvd(tmp_path / "frame.pvd")
    assert frames[-1][0] == pytest.approx(0.12, abs=1e-12)
    assert np.array_equal(meshio.read(frames[-1][1]).points, part.state.world[0])


def test_other_error_mid_step_restores_state(tmp_path, reference):
    _, part = reference
    scene = _scene()
    original = scene._embed

    def solver_breaks():
        if scene.state.step == 12:
            raise RuntimeError("factorisation failed")
        original()

    scene._embed = solver_breaks
    with pytest.raises(RuntimeError, match="factorisation"):
        run(scene, tmp_path, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert summary["message"].startswith("step 13: RuntimeError: factorisation failed")
    assert load_run_checkpoint(tmp_path / "checkpoint.npz")[0].step == 12
    _assert_same_state(part, scene)          # morphogen/target of the broken step were undone


def test_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="no checkpoint"):
        run(_scene(), tmp_path / "empty", resume=True, progress=False)
    with pytest.raises(ValueError, match="needs out_dir"):
        run(_scene(), None, resume=True)
    with pytest.raises(ValueError, match="end_time"):
        run(_scene(), None, end_time=-1.0)
    with pytest.raises(ValueError, match="output_interval"):
        run(_scene(), None, output_interval=0.001)       # shorter than dt = 0.01
    with pytest.raises(ValueError, match="checkpoint_interval"):
        run(_scene(), None, checkpoint_interval=2.5)
    # a record for the summary may add keys, not replace the summary's, and must be JSON
    with pytest.raises(runner.RunSetupError, match=r"record: keys \['config', 'steps'\] are the summary's own"):
        run(_scene(), None, record={"steps": 3, "config": {}, "note": "x"})
    with pytest.raises(runner.RunSetupError, match="record\\['options'\\]\\['z'\\]"):
        run(_scene(), None, record={"options": {"z": 1j}})
    run(_scene(), tmp_path, end_time=0.02, progress=False)
    with pytest.raises(ValueError, match="belongs to case 'tiny'"):
        run(_scene(name="other"), tmp_path, resume=True, progress=False)
    with pytest.raises(ValueError, match="dt: checkpoint 0.01 vs scene 0.02"):
        run(_scene(dt=0.02), tmp_path, resume=True, progress=False)
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "checkpoint.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="corrupt"):
        run(_scene(), tmp_path / "broken", resume=True, progress=False)


def test_end_time_is_rounded_to_whole_steps():
    # 0.7 / 0.1 = 6.999999999999999 in floating point: truncation would take 6 steps.
    assert math.floor(0.7 / 0.1) == 6
    assert runner._steps_for(0.7, 0.1, "end_time", 0) == 7
    # 0.104 / 0.01 -> 10 steps; the summary reports the end time actually reached
    summary = run(_scene(), None, end_time=0.104, progress=False)
    assert summary["steps"] == 10 and summary["end_time"] == pytest.approx(0.1, abs=1e-15)


def _probed(**config):
    scene = _scene(**config)
    # a probe of the state (height of the sheet) and one that fails: the run must go on
    scene.probes = {"height": lambda s: float(np.ptp(s.state.world[0][:, 2])),
                    "broken": lambda s: 1.0 / 0.0}
    return scene


def test_probe_history_at_frames_and_across_resume(tmp_path):
    # oracle: an uninterrupted run; frames every 5 steps of 20 -> rows at steps 0, 5, 10, 15, 20
    full = run(_probed(), tmp_path / "full", progress=False)
    rows = full["history"]
    assert [r["step"] for r in rows] == [0, 5, 10, 15, 20]
    assert all(r["broken"] is None and "ZeroDivisionError" in r["errors"]["broken"] for r in rows)
    assert rows[0]["height"] < rows[-1]["height"]
    assert json.loads((tmp_path / "full" / "summary.json").read_text())["history"] == rows
    # stop after 12 steps (checkpoint at 10), resume to the end: the same series
    part = tmp_path / "part"
    run(_probed(), part, end_time=0.12, progress=False)
    resumed = run(_probed(), part, end_time=0.2, resume=True, progress=False)
    # like the frame series, the history keeps the interrupted run's last frame (step 12)
    assert [r["step"] for r in resumed["history"]] == [0, 5, 10, 12, 15, 20]
    same = [r["height"] for r in resumed["history"] if r["step"] != 12]
    assert same == [r["height"] for r in rows]


def test_the_state_records_the_morphogen_absorbed_into_growth(tmp_path):
    # Oracle: without diffusion and sources each step converts the fraction a of what
    # is left, so after k steps a node holds u0 (1 - a)^k and has absorbed
    # u0 (1 - (1 - a)^k); the two add up to u0 (absorb is conservative to round-off).
    p, t = mesh.rectangle(3, 3)
    u0 = np.linspace(0.5, 1.5, len(p))
    a, k = 0.05, 12
    scene = Scene(Shell.from_surface(p, t, 0.05), LinearElastic(1e4, 0.3, density=100),
                  [Species("g", diffusion=0.0, growth="ISO", absorption=a)], initial={"g": u0},
                  config=SceneConfig(dt=0.01, end_time=k * 0.01), name="record")
    assert np.array_equal(scene.state.absorbed, np.zeros((len(p), 1)))
    run(scene, tmp_path, progress=False)
    s = scene.state
    np.testing.assert_allclose(s.absorbed[:, 0], u0 * (1 - (1 - a) ** k), rtol=1e-13)
    np.testing.assert_allclose(s.absorbed[:, 0] + s.morphogen[:, 0], u0, rtol=1e-14)
    # written with the frames (ParaView: "g_absorbed") and saved in the checkpoint
    last = read_pvd(tmp_path / "frame.pvd")[-1][1]
    assert np.array_equal(meshio.read(last).point_data["g_absorbed"], s.absorbed[:, 0])
    saved = load_run_checkpoint(tmp_path / "checkpoint.npz")[0]
    assert np.array_equal(saved.absorbed, s.absorbed)
    # a checkpoint written before the record existed loads with it restarted from zero
    arrays, meta = s.to_arrays()
    arrays.pop("absorbed")
    old = type(s).from_arrays(arrays, meta)
    assert np.array_equal(old.absorbed, np.zeros_like(s.morphogen))
    assert np.array_equal(old.morphogen, s.morphogen)


def test_a_scene_that_needs_a_solver_warns_when_the_run_uses_another(tmp_path):
    # Scene.solver_advice (the delicate wrinkle asks for CHOLMOD): a run on another
    # backend says so in its summary; on the advised one it does not
    scene = _scene(solver="splu")
    scene.solver_advice = ("cholmod", "its last fold tips over with SuperLU")
    summary = run(scene, None, end_time=0.02, progress=False)
    (warning,) = [w for w in summary["warnings"] if "solver" in w]
    assert "needs the cholmod solver" in warning and "this run uses splu" in warning
    assert "its last fold tips over with SuperLU" in warning and summary["solver"] == "splu"
    same = _scene(solver="splu")
    same.solver_advice = ("splu", "for the test")
    assert runner.solver_warnings(same) == []
    same.solver_advice = ("umfpack", "not a backend")
    with pytest.raises(ValueError, match="Scene.solver_advice names 'umfpack'"):
        runner.solver_warnings(same)


def test_shape_measures_do_not_depend_on_which_way_a_thick_sheet_buckled():
    # A thick sheet (t = 0.1, side 1) with a dome in its centre and its outer part
    # bent the other way, z = +-(0.2 exp(-r^2 / 0.04) - 0.5 r^2), the front face on
    # the +z side in both, as the bulge's sheet pops up or down from its
    # imperfection.  The summary measures the mid-surface, so both give the same
    # numbers (mirror images: to round-off); the front faces' height ratios differ
    # by 4.7 % (negative control; on the thick bulge the front face's width is 0.967
    # or 1.027 as its dome went down or up, the mid-surface's 0.996).
    from skfgrow.measures import shape_summary
    p, t = mesh.rectangle(16, 16, pattern="alternate")
    r2 = (p[:, :2] ** 2).sum(axis=1)
    out = []
    for sign in (1.0, -1.0):
        q = p.copy()
        q[:, 2] = sign * (0.2 * np.exp(-r2 / 0.04) - 0.5 * r2)
        shell = Shell.from_surface(q, t, 0.1)
        scene = Scene(shell, LinearElastic(1e4, 0.3), [Species("g", 0.0, absorption=0.0)],
                      config=SceneConfig(dt=0.01, end_time=0.01), name="cap")
        assert np.all((shell.front - q)[:, 2] > 0)          # the front on the +z side
        summary = run(scene, None, progress=False)
        front = shape_summary(scene.state.world[0], scene.state.triangles, scene.origin)
        out.append((summary["measures"], front))
    (up, up_front), (down, down_front) = out
    assert down["height_ratio"] == pytest.approx(up["height_ratio"], rel=1e-9)
    assert down["size"] == pytest.approx(up["size"], rel=1e-9)
    assert abs(down_front["height_ratio"] / up_front["height_ratio"] - 1) > 0.02


_STATE_BITS = """
import hashlib, sys
from skfgrow.cli import load_case
scene = load_case("cases/bulge.py").build(solver=sys.argv[1])
for _ in range(40):
    scene.step()
arrays = scene.state.to_arrays()[0]
print(hashlib.sha1(b"".join(arrays[k].tobytes() for k in sorted(arrays))).hexdigest())
"""


@pytest.mark.skipif("cholmod-simplicial" not in available_methods(), reason="needs scikit-sparse (CHOLMOD)")
def test_cholmod_simplicial_gives_the_same_bits_under_any_thread_count(monkeypatch):
    # CHOLMOD's supernodal factorisation sums through multithreaded BLAS in an
    # order set by the thread count; its simplicial one does not call BLAS
    # (skfgrow.solvers.THREAD_INDEPENDENT).  40 steps of the bulge (800
    # elements) in fresh processes under one and two OpenBLAS threads: the
    # simplicial backend's state arrays are the same bits.  Negative control,
    # where the process may use two CPUs: the supernodal backend's differ
    # (measured 2026-12-25 on 2 CPUs: the bulge, crater and fruit alike).
    import os
    import subprocess
    import sys
    from pathlib import Path

    def bits(solver, threads):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": str(threads), "OMP_NUM_THREADS": str(threads)}
        done = subprocess.run([sys.executable, "-c", _STATE_BITS, solver], env=env, check=True,
                              capture_output=True, text=True, cwd=Path(__file__).resolve().parents[1])
        return done.stdout.split()[-1]

    assert bits("cholmod-simplicial", 1) == bits("cholmod-simplicial", 2)
    if runner.thread_environment()["cpus"] >= 2:
        assert bits("cholmod", 1) != bits("cholmod", 2)
