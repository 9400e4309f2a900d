"""The ``skfgrow`` command line, called in-process through ``main(argv)``.

A case file written by the test builds the 32-element sheet of test_runner;
the outputs are checked against the runner's contract (summary.json, frame
count, bit-identical resume) and the exit codes 0 / 1 / 2 / 130.
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from skfgrow.cli import load_case, main, parse_overrides
from skfgrow.io import read_pvd
from skfgrow.runner import load_run_checkpoint

CASE = textwrap.dedent('''
    import numpy as np
    from skfgrow import LinearElastic, Shell, mesh
    from skfgrow.growth import Species
    from skfgrow.scene import GrowthError, MorphogenSource, Scene, SceneConfig

    MEASURES = {"kind": "sheet", "centre_fraction": 0.4}

    def build(absorption=0.05, label="tiny", fail_at=None, interrupt_at=None, kill_at=None):
        p, t = mesh.rectangle(4, 4)
        shell = Shell.from_surface(p, t, 0.05)
        source = np.linalg.norm(p[:, :2], axis=1) < 0.3
        scene = Scene(shell, LinearElastic(1e4, 0.3, density=100),
                      [Species("g", diffusion=0.01, growth="ISO", absorption=absorption)],
                      sources=[MorphogenSource(source, {"g": 1.0})], imperfection=1e-3,
                      config=SceneConfig(dt=0.01, end_time=0.2, output_interval=0.05,
                                         checkpoint_interval=5), name=label)
        check, embed = scene._check, scene._embed

        def checked():
            if fail_at is not None and scene.state.step == fail_at:
                raise GrowthError(f"step {fail_at + 1} (t = {scene.state.time:.6g} s): "
                                  "inverted element(s) [7]")
            check()

        def embedded():
            if interrupt_at is not None and scene.state.step == interrupt_at:
                raise KeyboardInterrupt
            if kill_at is not None and scene.state.step == kill_at:
                import os, signal
                os.kill(os.getpid(), signal.SIGKILL)     # a hard kill: no clean-up runs
            embed()

        scene._check, scene._embed = checked, embedded
        return scene
''')


@pytest.fixture()
def case(tmp_path):
    path = tmp_path / "tiny_case.py"
    path.write_text(CASE)
    return path


def _summary(d):
    return json.loads((d / "summary.json").read_text())


def _one_error_line(err):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("skfgrow: error:"), err
    assert "Traceback" not in err


def test_parse_overrides():
    assert parse_overrides(["a=1", "b=(0, 1, 0)", "c=splu", "d=True", "e=2e-3", "f='x=y'"]) == \
        {"a": 1, "b": (0, 1, 0), "c": "splu", "d": True, "e": 2e-3, "f": "x=y"}
    # nan and inf are numbers, to be refused as not finite where they are checked
    got = parse_overrides(["a=nan", "b=inf", "c=-inf", "d=NaN", "e=nanx"])
    assert np.isnan(got["a"]) and np.isnan(got["d"]) and got["b"] == np.inf and got["c"] == -np.inf
    assert got["e"] == "nanx"
    with pytest.raises(ValueError, match="'nokey'"):
        parse_overrides(["nokey"])
    with pytest.raises(ValueError, match="identifier"):
        parse_overrides(["1a=2"])


def test_run_resume_and_default_out(case, tmp_path, capsys, monkeypatch):
    out = tmp_path / "out"
    rc = main(["run", str(case), "--out", str(out), "--end-time", "0.1", "--output-interval",
               "0.05", "--checkpoint-every", "0", "--no-progress", "--set", "label='custom'",
               "--set", "absorption=0.04"])
    printed = capsys.readouterr().out
    assert rc == 0
    s = _summary(out)
    assert (s["case"], s["status"], s["steps"], s["frames"]) == ("custom", "finished", 10, 3)
    assert s["measures"]["centre_fraction"] == 0.4            # the case's MEASURES were used
    # and it says what ran: the case file, its --set options and every SceneConfig field
    assert s["case_file"] == str(case) and s["set"] == {"label": "custom", "absorption": 0.04}
    assert s["case_options"] == {}                             # a build() without CaseOptions
    assert (s["config"]["dt"], s["config"]["output_interval"], s["config"]["remesh"]) == (0.01, 0.05, None)
    assert str(out / "summary.json") in printed and "finished 10 steps" in printed
    assert len(printed.strip().splitlines()) == 1              # one paragraph

    # --resume continues to 0.2 and matches an uninterrupted CLI run bit for bit
    assert main(["run", str(case), "--out", str(out), "--end-time", "0.2", "--resume",
                 "--no-progress", "--set", "label='custom'", "--set", "absorption=0.04"]) == 0
    assert "resumed from step 10" in capsys.readouterr().out
    whole = tmp_path / "whole"
    assert main(["run", str(case), "--out", str(whole), "--no-progress", "--set", "label='custom'",
                 "--set", "absorption=0.04"]) == 0
    a = load_run_checkpoint(out / "checkpoint.npz")[0].to_arrays()[0]
    b = load_run_checkpoint(whole / "checkpoint.npz")[0].to_arrays()[0]
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert _summary(out)["steps"] == 20
    assert len(read_pvd(whole / "frame.pvd")) == 5             # t = 0, 0.05, ..., 0.2 (case default)

    # default output directory: runs/<case stem> under the working directory
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(case), "--end-time", "0.02", "--no-progress"]) == 0
    assert _summary(tmp_path / "runs" / "tiny_case")["steps"] == 2


def test_run_warns_of_an_under_resolved_source_once_before_it_starts(case, tmp_path, capsys):
    # the tiny case's source (r < 0.3 on 4 x 4 squares of 0.25, D = 0.01 for 0.1 s:
    # sqrt(D t) = 0.03) is far from resolved: skfgrow.dose flags it
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out), "--end-time", "0.1", "--no-progress"]) == 0
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if "under-resolved source" in ln]
    assert len(lines) == 1 and lines[0].startswith("tiny: warning: under-resolved source"), err
    s = _summary(out)
    assert s["source_dose"]["checked"] and s["source_dose"]["steps"] == 10
    change = s["source_dose"]["species"]["g"]["relative_change"]
    assert abs(change) > 0.05 and f"{100 * change:+.1f} %" in lines[0]
    assert lines[0].split("warning: ", 1)[1] in s["warnings"]
    # resumed, it is not checked again: the report comes from the checkpoint
    assert main(["run", str(case), "--out", str(out), "--end-time", "0.2", "--resume", "--no-progress"]) == 0
    assert _summary(out)["source_dose"] == s["source_dose"]


def test_run_failure_exit_1(case, tmp_path, capsys):
    out = tmp_path / "fail"
    rc = main(["run", str(case), "--out", str(out), "--no-progress", "--set", "fail_at=6"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "inverted element(s) [7]" in err and "Traceback" not in err
    # the step that failed, then the last good one (the checkpoint's)
    assert "failed: step 7 (t = 0.06 s): inverted" in err and "last good state (step 6)" in err
    # one line for the failure (after the tiny mesh's source-dose warning)
    lines = [ln for ln in err.strip().splitlines() if "under-resolved source" not in ln]
    assert len(lines) == 1 and len(err.strip().splitlines()) == 2
    s = _summary(out)
    assert (s["status"], s["steps"]) == ("failed", 6)
    assert load_run_checkpoint(out / "checkpoint.npz")[0].step == 6


def test_run_interrupt_exit_130(case, tmp_path, capsys):
    out = tmp_path / "int"
    rc = main(["run", str(case), "--out", str(out), "--no-progress", "--set", "interrupt_at=4"])
    assert rc == 130
    assert "--resume" in capsys.readouterr().err
    assert _summary(out)["status"] == "interrupted"
    assert load_run_checkpoint(out / "checkpoint.npz")[0].step == 4


def test_other_failures_of_a_run_are_one_line_too(case, tmp_path, capsys, monkeypatch):
    # A non-finite result (FloatingPointError) and an output that cannot be
    # written (OSError) are failures of the run, not defects of the program: one
    # line and exit 1, not a traceback; the runner has written what it could.
    # A defect (here a TypeError) keeps its traceback.
    from skfgrow.scene import Scene
    step = Scene.step

    def failing(kind):
        def broken(self):
            if self.state.step == 3:
                raise kind("made to fail")
            step(self)
        return broken

    for kind in (FloatingPointError, OSError):
        monkeypatch.setattr(Scene, "step", failing(kind))
        out = tmp_path / kind.__name__
        assert main(["run", str(case), "--out", str(out), "--no-progress"]) == 1
        err = capsys.readouterr().err
        # where, as a GrowthError's message says itself: the step being made
        assert f"failed at step 4 (t = 0.03 s): {kind.__name__}: made to fail" in err
        assert "Traceback" not in err
        assert _summary(out)["status"] == "failed"
        assert load_run_checkpoint(out / "checkpoint.npz")[0].step == 3
    monkeypatch.setattr(Scene, "step", failing(TypeError))
    with pytest.raises(TypeError):
        main(["run", str(case), "--out", str(tmp_path / "bug"), "--no-progress"])


def test_ctrl_c_before_the_first_step_says_nothing_was_saved(case, tmp_path, capsys, monkeypatch):
    # Ctrl-C during the source-dose check (seconds on the incision) gave a
    # KeyboardInterrupt traceback
    import skfgrow.runner

    def slow(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(skfgrow.runner, "source_dose_report", slow)
    assert main(["run", str(case), "--out", str(tmp_path / "x"), "--no-progress"]) == 130
    err = capsys.readouterr().err
    assert "interrupted before the first step; nothing was written" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs POSIX signals")
def test_killed_process_resumes_bit_identically(case, tmp_path):
    """python -m skfgrow killed with SIGKILL mid-step 8; resume from the step-5 checkpoint."""
    import skfgrow

    env = dict(os.environ, PYTHONPATH=str(Path(skfgrow.__file__).parents[1]))
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "skfgrow", "run", str(case), "--out", str(out), "--no-progress",
           "--end-time", "0.1", "--output-interval", "0.01", "--checkpoint-every", "5"]
    proc = subprocess.run(cmd + ["--set", "kill_at=7"], env=env, capture_output=True, timeout=120)
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "summary.json").exists()
    assert load_run_checkpoint(out / "checkpoint.npz")[0].step == 5
    assert len(read_pvd(out / "frame.pvd")) == 8                 # frames of steps 0..7
    proc = subprocess.run(cmd + ["--resume"], env=env, capture_output=True, timeout=120)
    assert proc.returncode == 0, proc.stderr.decode()
    whole = tmp_path / "whole"
    assert main(["run", str(case), "--out", str(whole), "--no-progress", "--end-time", "0.1"]) == 0
    a = load_run_checkpoint(out / "checkpoint.npz")[0].to_arrays()[0]
    b = load_run_checkpoint(whole / "checkpoint.npz")[0].to_arrays()[0]
    assert all(np.array_equal(a[k], b[k]) for k in a)
    # frames 6 and 7 of the killed run were replaced, not duplicated
    frames = read_pvd(out / "frame.pvd")
    assert [round(t / 0.01) for t, _ in frames] == list(range(11))
    assert len(set(f for _, f in frames)) == 11 == len(list(out.glob("frame_*.vtu")))


@pytest.mark.parametrize("argv, needle", [
    ([], "required"),
    (["run"], "required"),
    (["run", "missing_case.py"], "does not exist"),
    (["run", "{case}", "--set", "nokey"], "key=value"),
    (["run", "{case}", "--set", "colour=1"], "colour"),
    (["run", "{case}", "--end-time", "-1"], "--end-time"),
    (["run", "{case}", "--checkpoint-every", "x"], "integer"),
    (["run", "{case}", "--out", "{tmp}/empty", "--resume"], "no checkpoint"),
    (["run", "{tmp}/nobuild.py"], "build"),
    (["run", "{tmp}/typo.py"], "typo.py', line 2: "),
    # the real cases reject options they do not know instead of running another scene
    # and name the nearest option, the case's own and SceneConfig's
    (["run", "cases/bulge.py", "--set", "nn=3"], "bulge: unknown option 'nn' (did you mean 'n'?)"),
    (["run", "cases/arc_ridge.py", "--set", "bend_gian=0.6"],
     "arc_ridge: unknown option 'bend_gian' (did you mean 'bend_gain'?); "
     "this case takes bend_gain, diffusion, E, imperfection, n,"),
    (["run", "cases/ripple_cascade.py", "--set", "dtt=0.1"], "unknown option 'dtt' (did you mean 'dt'?)"),
    # a case's numeric option refuses a string and a count a fraction, naming the option
    (["run", "cases/bulge.py", "--set", "E=1e8x"],
     "bulge: option E takes a number (default 100000000.0), got '1e8x'"),
    (["run", "cases/fruit.py", "--set", "subdivisions=2.5"],
     "fruit: option subdivisions takes a whole number (default 3), got 2.5"),
    # and a switch anything but True or False (bool('no') would be True)
    (["run", "cases/curling_sheet.py", "--set", "contact='no'"],
     "curling_sheet: option contact takes True or False (default False), got 'no'"),
    (["run", "cases/crater.py", "--set", "source_region=1"],
     "crater: option source_region takes True or False (default True), got 1"),
    (["run", "cases/bulge.py", "--set", "E=nan"], "LinearElastic: E = nan is not finite"),
    (["run", "cases/arc_ridge.py", "--set", "bend_gain=inf"], "bend_gain must be a finite number"),
    (["run", "cases/fruit.py", "--set", "radiuss=1", "--set", "zz=1"],
     "fruit: unknown options 'radiuss' (did you mean 'radius'?), 'zz'; this case takes"),
    (["render", "{tmp}/nowhere"], "does not exist"),
    (["render", "{tmp}"], ".pvd"),
    (["render", "{tmp}", "--every", "0"], "--every"),
    (["bogus"], "invalid choice"),
])
def test_bad_arguments_exit_2(argv, needle, case, tmp_path, capsys):
    (tmp_path / "nobuild.py").write_text("X = 1\n")
    (tmp_path / "typo.py").write_text("def build(**kw):\n    return (\n")
    argv = [a.format(case=case, tmp=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    _one_error_line(err)
    assert needle in err


def test_options_lists_what_a_case_takes_and_the_values_it_would_use(capsys):
    # the values a real case would run with: its own options (defaults or --set) and
    # SceneConfig; the same record lands in summary.json["case_options"]
    assert main(["options", "cases/arc_ridge.py", "--set", "n=6", "--set", "dt=0.02"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("arc_ridge (cases/arc_ridge.py)")
    for line in ("  n = 6", "  thickness = 0.1", "  bend_gain = 0.0", "  imperfection = 0.0001",
                 "  dt = 0.02", "  end_time = 5.0", "  equilibrium_iterations = 0"):
        assert line + "\n" in out, line
    from skfgrow.runner import run
    scene = load_case("cases/arc_ridge.py").build(n=4)
    summary = run(scene, None, end_time=0.02, progress=False, measures=False)
    assert summary["case_options"]["n"] == 4 and summary["case_options"]["E"] == 1e5


def test_render(case, tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", str(case), "--out", str(out), "--end-time", "0.1", "--output-interval",
                 "0.02", "--no-progress"]) == 0                 # 6 frames
    capsys.readouterr()
    assert main(["render", str(out), "--scalars", "g", "--every", "4"]) == 0
    assert "rendered 2 frames" in capsys.readouterr().out          # frames 0 and 4
    pngs = sorted((out / "render").glob("frame_*.png"))
    assert len(pngs) == 2 and (out / "render" / "series.gif").is_file()
    assert pngs[0].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["render", str(out), "--scalars", "nonexistent", "--no-gif"]) == 2
    assert "nonexistent" in capsys.readouterr().err


def test_verify_quick(capsys):
    assert main(["verify", "--quick"]) == 0
    text = capsys.readouterr().out
    assert "simply supported" in text and "clamped" in text
    rows = {}
    for block, support in zip(text.split("\n\n"), ("simply_supported", "clamped")):
        for line in block.splitlines():
            m = re.match(r"(ans|plain)\s+(\d+)\s+(\S+)\s+(\S+)$", line)
            if m:
                rows[(support, m[1], int(m[2]))] = (float(m[3]), float(m[4]))
    assert len(rows) == 12                        # 2 supports x 2 elements x 3 slenderness
    # Kirchhoff oracle (Timoshenko & Woinowsky-Krieger table 35): the ANS element on the
    # clamped 8x8 mesh is within 1 % at every L/t; the plain (thesis) element locks
    # (ratio < 2 % of Kirchhoff) -- the table must show both.
    for s in (100, 1000, 10000):
        assert rows[("clamped", "ans", s)][1] == pytest.approx(1.0, abs=0.01)
        assert rows[("clamped", "plain", s)][1] < 0.02
    # the printed numbers are the verification function's, to the printed digits
    from skfgrow.verification import square_plate
    r = square_plate(8, 1000, "simply_supported", formulation="ans").ratio
    assert rows[("simply_supported", "ans", 1000)][1] == pytest.approx(r, rel=1e-3)


def test_mesh_describes_a_file_and_names_what_is_wrong_with_one(tmp_path, capsys):
    # oracle: the shipped petal mesh, a disk (skfgrow.mesh.disk, 12 rings) mapped onto
    # the petal: 469 = 1 + 3 * 12 * 13 vertices, 864 = 6 * 12**2 triangles, one piece,
    # one boundary loop of 6 * 12 edges, Euler characteristic 1; its area the mesh's own
    from pathlib import Path
    from skfgrow.io import read_surface
    from skfgrow.mesh import surface_report, triangle_areas
    petal = Path(__file__).resolve().parents[1] / "cases" / "data" / "petal.obj"
    assert main(["mesh", str(petal)]) == 0
    out = capsys.readouterr().out
    assert "469 vertices, 864 triangles, 1 piece, 1 boundary loop (72 edges), Euler characteristic 1" in out
    assert "0 below 0.2" in out and "thickness at L/t = 100: 0.01 m" in out
    p, t = read_surface(petal)
    r = surface_report(p, t)
    assert r["area"] == pytest.approx(triangle_areas(p, t).sum(), rel=1e-15)
    assert r["extent"][0] == pytest.approx(1.0, rel=1e-12) and r["unused_vertices"] == 0
    # an annulus: Euler characteristic 0, two loops; a sliver counted
    from skfgrow.mesh import open_cylinder
    q, s = open_cylinder(1.0, 1.0, 12, 3)
    annulus = surface_report(q, s)
    assert (annulus["euler_characteristic"], annulus["boundary_loops"], annulus["pieces"]) == (0, 2, 1)
    sliver = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.02, 0]], float)
    assert surface_report(sliver, np.array([[0, 1, 2]]))["slivers"] == 1
    # two triangles that disagree: refused, named, and accepted with --orient
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 3 4\n")
    assert main(["mesh", str(bad)]) == 2
    assert "triangles 0 and 1 both traverse edge (1, 2) in the same direction" in capsys.readouterr().err
    assert main(["mesh", str(bad), "--orient"]) == 0
    assert "2 triangles" in capsys.readouterr().out
