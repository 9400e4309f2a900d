"""What bit-for-bit runs under any thread count cost: CHOLMOD supernodal against simplicial.

    python benchmarks/reproducible_solver.py            # about 12 minutes on 2 cores

CHOLMOD's supernodal factorisation ("cholmod", what "auto" picks) sums
through multithreaded BLAS, so a chaotic case's path depends on the thread
count (docs/method.md, "Reproducing a run bit for bit"); its simplicial one
("cholmod-simplicial") calls no BLAS.  For each scene below, every
configuration runs in a fresh process (the thread variables are read when
the libraries load) through the public API, ``skfgrow.runner.run`` (a fresh
run, or a resume from a case page's checkpoint in runs/<case>/, which the
scene then lacks if it is not there):

- time: seconds per step of the steps this process made (for a resume, the
  summary's whole-run figures less the checkpoint's: before 2026-12-25 the
  table gave the ripple cascade's whole-run averages, 1.00x), its SOLV stage
  apart, with the default threads, median of ``--repeat`` runs per solver
  (default 5), the two solvers alternating so that both see the same load;
- bits: a hash of every state array after the steps, under
  ``OPENBLAS_NUM_THREADS=1`` and ``=2``.

Writes docs/benchmarks_reproducible.md (merged into docs/benchmarks.md).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from machine import describe  # noqa: E402

#: (label, case script, checkpoint to resume from or None, steps)
SCENES = (("bulge", "cases/bulge.py", None, 40),
          ("crater (remeshed at step 0)", "cases/crater.py", None, 20),
          ("fruit (contact on)", "cases/fruit.py", None, 30),
          # the delicate wrinkle's last state (3 s) is on the edge of inverting: its next step fails
          ("ripple cascade at 20 s", "cases/ripple_cascade.py", "runs/ripple_cascade/checkpoint.npz", 6))
SOLVERS = ("cholmod", "cholmod-simplicial")
THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")


def child(case, checkpoint, steps, solver):
    """Run ``steps`` steps in this process; print the figures as one JSON line."""
    import numpy as np

    from skfgrow.cli import load_case
    from skfgrow.runner import load_run_checkpoint, run
    scene = load_case(ROOT / case).build(solver=solver)
    with tempfile.TemporaryDirectory() as tmp:
        kw = dict(progress=False, source_check=False)
        # a resumed run's summary counts the whole run, the checkpoint's part
        # included: subtract that part, or the figures are the whole run's averages
        prior_wall, prior_solv = 0.0, 0.0
        if checkpoint:
            shutil.copy(ROOT / checkpoint, Path(tmp) / "checkpoint.npz")
            state, _, timings, meta = load_run_checkpoint(Path(tmp) / "checkpoint.npz")
            if "step_wall_s" not in meta:
                raise RuntimeError(f"{checkpoint} predates step_wall_s: its whole-run figures "
                                   f"cannot be told from this process's")
            prior_wall, prior_solv = float(meta["step_wall_s"]), timings["SOLV"]
            summary = run(scene, tmp, end_time=state.time + steps * scene.config.dt, resume=True, **kw)
        else:
            summary = run(scene, tmp, end_time=steps * scene.config.dt, **kw)
        arrays = load_run_checkpoint(Path(tmp) / "checkpoint.npz")[0].to_arrays()[0]
    digest = hashlib.sha1(b"".join(np.ascontiguousarray(arrays[k]).tobytes() for k in sorted(arrays)))
    done = summary["steps"] - (summary["resumed_from_step"] or 0)
    wall = summary["seconds_per_step"] * summary["steps"] - prior_wall
    print(json.dumps({"status": summary["status"], "elements": summary["elements"], "steps": done,
                      "s_per_step": wall / done,
                      "solv_per_step": (summary["timings_s"]["SOLV"] - prior_solv) / done,
                      "hash": digest.hexdigest()[:16]}))


def spawn(case, checkpoint, steps, solver, threads=None):
    env = dict(os.environ)
    for var in THREADS:
        env.pop(var, None)
        if threads is not None:
            env[var] = str(threads)
    cmd = [sys.executable, __file__, "--child", case, checkpoint or "", str(steps), solver]
    done = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True, cwd=ROOT)
    return json.loads(done.stdout.strip().splitlines()[-1])


def measure(repeat):
    rows = []
    for label, case, checkpoint, steps in SCENES:
        if checkpoint and not (ROOT / checkpoint).is_file():
            print(f"{label}: no {checkpoint} (run `python benchmarks/cases.py` first); skipped")
            continue
        times = {s: [] for s in SOLVERS}
        for _ in range(repeat):
            for solver in SOLVERS:
                times[solver].append(spawn(case, checkpoint, steps, solver))
        bits = {(s, t): spawn(case, checkpoint, steps, s, t)["hash"] for s in SOLVERS for t in (1, 2)}
        failed = [r["status"] for s in SOLVERS for r in times[s] if r["status"] != "finished"]
        if failed:       # a per-step time of a run that stopped early would mislead
            raise RuntimeError(f"{label}: a run did not finish ({failed})")
        row = {"label": label, "steps": steps, "elements": times[SOLVERS[0]][0]["elements"]}
        for s in SOLVERS:
            row[s] = {"s_per_step": statistics.median(r["s_per_step"] for r in times[s]),
                      "solv_per_step": statistics.median(r["solv_per_step"] for r in times[s]),
                      "same_bits": bits[(s, 1)] == bits[(s, 2)]}
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def render(rows, repeat, machine):
    a, b = SOLVERS
    out = ["## Bit-for-bit runs under any thread count: what the simplicial CHOLMOD costs", "",
           machine, "",
           f"Produced by `benchmarks/reproducible_solver.py`: each scene stepped through "
           f"`skfgrow.runner.run` in fresh processes; time = seconds per step with the default "
           f"threads (SOLV = the shell's linear solves; the diffusion's, on the same backend, are in the step's DIFF stage), median of "
           f"{repeat} runs per solver, alternating; \"same bits, 1 vs 2 threads\" compares a hash "
           f"of every state array after the same steps under OPENBLAS_NUM_THREADS=1 and =2.", "",
           f"| scene | elements | steps | {a} s/step (SOLV) | {b} s/step (SOLV) | ratio | "
           f"same bits, 1 vs 2 threads: {a} / {b} |",
           "|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio = r[b]["s_per_step"] / r[a]["s_per_step"]
        out.append(f"| {r['label']} | {r['elements']} | {r['steps']} | {r[a]['s_per_step']:.3f} "
                   f"({r[a]['solv_per_step']:.3f}) | {r[b]['s_per_step']:.3f} ({r[b]['solv_per_step']:.3f}) "
                   f"| {ratio:.2f} | {'yes' if r[a]['same_bits'] else 'no'} / "
                   f"{'yes' if r[b]['same_bits'] else 'no'} |")
    out.append("")
    worst = max(rows, key=lambda r: r[b]["s_per_step"] / r[a]["s_per_step"])
    out.append(f"The simplicial factorisation gives the same bits under one and two threads in "
               f"{sum(r[b]['same_bits'] for r in rows)} of {len(rows)} scenes, the supernodal in "
               f"{sum(r[a]['same_bits'] for r in rows)}; it costs up to "
               f"{worst[b]['s_per_step'] / worst[a]['s_per_step']:.2f} times the time per step "
               f"({worst['label']}).  So \"auto\" keeps the supernodal one and "
               f"`--set solver='cholmod-simplicial'` is there for runs that must repeat on "
               f"another core count.")
    out.append("")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--child", nargs=4, metavar=("CASE", "CHECKPOINT", "STEPS", "SOLVER"))
    ap.add_argument("--out", default=str(ROOT / "docs" / "benchmarks_reproducible.md"))
    args = ap.parse_args()
    if args.child:
        case, checkpoint, steps, solver = args.child
        return child(case, checkpoint or None, int(steps), solver)
    load = os.getloadavg()[0]
    rows = measure(args.repeat)
    machine = describe("scipy", "scikit-sparse") + f"; 1-minute load average at start / end: {load:.1f} / {os.getloadavg()[0]:.1f}."
    text = render(rows, args.repeat, machine)
    Path(args.out).write_text(text)
    print(text)


if __name__ == "__main__":
    main()
