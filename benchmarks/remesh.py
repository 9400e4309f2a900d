"""Seconds per remesh at about 10k and 50k faces; writes docs/benchmarks_remesh.md.

Scene: a 2 x 1 sheet (the ripple-cascade size) whose plastic strain asks for
edges between ``size_min`` and ``size_max`` (a few strain blobs plus a
strained band along the edge y = -0.5). Two situations per size:

- ``frame``: the mesh is already adapted to the state (output of a previous
  remesh) and the strain pattern then drifts by a fraction of the local
  element size, as between two remeshes of a growth run: local splits,
  flips and collapses;
- ``idle``: the same adapted state remeshed again unchanged (the cost of a
  remesh that finds nothing to do);
- ``cold``: the initial 40 x 20 grid (1600 faces) adapted in one call to the
  ~10k / ~50k-face sizing (every operation in bulk; the worst case).

Each timing is the median of 3 runs (analysis and operations separately,
from ``RemeshReport``). The thesis's Java remesher needed about 29 s per
remesh at 51k faces (thesis Table 4.1 context); the target here is <= 3 s.

Run: ``python benchmarks/remesh.py [--quick]``.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
import os
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from machine import describe, loadavg  # noqa: E402
from skfgrow import mesh as M  # noqa: E402
from skfgrow.remesh import MeshFields, RemeshConfig, remesh  # noqa: E402
from skfgrow.remesh.transfer import INPLANE_POINTS  # noqa: E402


def strain_field(q, shift, scale):
    """Isotropic target-edge field: 1 / target length at points q (r, 3)."""
    x, y = q[:, 0], q[:, 1]
    blobs = [(-0.6 + shift, 0.1), (0.2 + shift, -0.15), (0.7, 0.25 - shift)]
    e = np.full(len(q), 1.0 / 0.05)
    for cx, cy in blobs:
        e += (1.0 / 0.008 - 1.0 / 0.05) * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * 0.08 ** 2))
    e += (1.0 / 0.01 - 1.0 / 0.05) * np.exp(-((y + 0.5) ** 2) / (2 * 0.05 ** 2))
    return e * scale


def fields_for(p, t, shift, scale):
    m = len(t)
    xi, eta = INPLANE_POINTS[:, 0], INPLANE_POINTS[:, 1]
    N = np.stack([1 - xi - eta, xi, eta], axis=1)
    q = np.einsum("pa,fac->fpc", N, p[t]).reshape(-1, 3)
    e = np.tile(strain_field(q, shift, scale).reshape(m, 3), (1, 3))
    pl = np.zeros((m, 9, 3, 3))
    pl[:, :, 0, 0] = e
    pl[:, :, 1, 1] = e
    back = p.copy()
    back[:, 2] -= 0.001
    vertex = {"rest_front": p, "rest_back": back, "world_front": p.copy(), "world_back": back.copy(),
              "velocity_front": np.zeros_like(p), "morphogen": np.ones((len(p), 1))}
    return MeshFields(t, vertex, {"pinned": np.abs(p[:, 1] + 0.5) < 1e-12}, {"plastic": pl})


def restrain(f, shift, scale):
    """Same mesh, strain pattern moved by ``shift``."""
    g = fields_for(f.vertex["rest_front"], f.triangles, shift, scale)
    g.vertex = {k: v.copy() for k, v in f.vertex.items()}
    g.flags = {k: v.copy() for k, v in f.flags.items()}
    return g


def adapted_state(scale, cfg):
    p, t = M.rectangle(40, 20, 2.0, 1.0, pattern="alternate")
    f = fields_for(p, t, 0.0, scale)
    for _ in range(3):
        f, _ = remesh(f, cfg)
        f = restrain(f, 0.0, scale)
    return f


def timed(f, cfg, repeats):
    rows = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        new, rep = remesh(f, cfg)
        rows.append((time.perf_counter() - t0, rep.analysis_time, rep.operations_time,
                     rep.transfer_time, rep, new.n_faces))
    med = lambda k: statistics.median(r[k] for r in rows)  # noqa: E731
    return {"total": med(0), "analysis": med(1), "operations": med(2), "transfer": med(3),
            "report": rows[0][4], "faces_out": rows[0][5]}


def cascade_share(path):
    """Lines on remeshing's share of the ripple cascade's run time (from its summary.json)."""
    import json
    if not os.path.isfile(path):
        return ["Ripple cascade share: no run yet (`python benchmarks/cases.py ripple_cascade`).", ""]
    s = json.load(open(path))
    t = s["timings_s"]
    total = sum(t.values())
    share = t["MESH"] / total if total else float("nan")
    print(f"ripple cascade: MESH {t['MESH']:.1f} s of {total:.1f} s staged ({share:.1%})")
    return [f"### Share of the ripple cascade's run time ({s['steps']} steps, {s['elements']} elements at "
            f"the end, `runs/ripple_cascade/summary.json`)", "",
            "| stage | s | share |", "|---|---|---|"] + [
            f"| {k} | {v:.1f} | {v / total:.1%} |" for k, v in t.items() if v > 0] + [
            f"| total (staged) | {total:.1f} | |", "",
            f"Remeshing takes {share:.1%} of the staged time (target <= 15 %; wall time "
            f"{s['wall_time_s']:.0f} s including output).  MESH counts the whole line 2 of "
            "Algorithm 1: the remesh call itself and the rebuild of everything cached on the "
            "topology (sparsity pattern, diffusion operators, rest geometry of the new mesh, which "
            "the next step reuses)."] + _remesh_calls(s) + [""]


def _not_converged(r):
    if "calls_not_converged" in r:
        return f"{r['calls_not_converged']} stopped at max_passes before a pass changed nothing"
    return f"{r['calls_at_max_passes']} ran all max_passes passes"      # summaries before 2026-12-18


def _remesh_calls(s):
    r = s.get("remesh")
    if not r:
        return []
    call = r["analysis_s"] + r["operations_s"] + r["transfer_s"]
    return [f"{r['calls']} remesh calls: {r['passes_mean']:.2f} passes each on average "
            f"({_not_converged(r)}), {r['splits']} splits, {r['flips']} flips, "
            f"{r['collapses']} collapses; inside the calls {call:.1f} s (analysis {r['analysis_s']:.1f}, "
            f"operations {r['operations_s']:.1f}, transfer {r['transfer_s']:.1f}), the rest of MESH "
            f"({s['timings_s']['MESH'] - call:.1f} s) is the conversion of the state and the rebuild."]


def checkpoint_input(path):
    """``(fields, config)`` of the in-loop remesh of a saved ripple-cascade run state
    (``runs/.../checkpoint.npz``), as ``Scene._remesh`` builds them."""
    import skfgrow.remesh as R
    from skfgrow.cli import load_case
    from skfgrow.runner import load_run_checkpoint
    sc = load_case(os.path.join(os.path.dirname(__file__), "..", "cases", "ripple_cascade.py")).build()
    st, origin, _, _ = load_run_checkpoint(path)
    sc.state, sc.origin = st, origin
    sc._rebuild_topology()
    st.step = sc.remesh_every * 100
    captured = {}
    real = R.remesh

    def capture(fields, config):
        captured["input"] = (fields, config)
        raise StopIteration             # only the input is wanted here
    R.remesh = capture
    try:
        sc._remesh()
    except StopIteration:
        pass
    finally:
        R.remesh = real
    return captured["input"]


def keep_integral_cost(f, drift, scale, cfg, repeats=5):
    """Medians [s] of the frame and idle remesh of the adapted state ``f`` with
    ``RemeshConfig.keep_integral`` on (the default, with its budget), on
    without the budget (``keep_integral_budget=None``) and off, calls
    interleaved, on a morphogen front across the sheet (the benchmark's own
    morphogen is constant, which the guard never refuses):
    ``{"on frame": ..., "nobudget frame": ..., "off frame": ..., ...}``."""
    def with_front(g):
        x = g.vertex["rest_front"][:, 0]
        return replace(g, vertex=dict(g.vertex, morphogen=np.c_[1.0 / (1.0 + np.exp((x - 0.2) / 0.02))]))

    # copies: the caller's states keep the benchmark's constant morphogen
    frame, f = with_front(restrain(f, drift, scale)), with_front(f)
    times = {}
    for _ in range(repeats):
        for key, c in (("on", cfg), ("nobudget", replace(cfg, keep_integral_budget=None)),
                       ("off", replace(cfg, keep_integral=()))):
            for state, g in (("frame", frame), ("idle", f)):
                t0 = time.perf_counter()
                remesh(g, c)
                times.setdefault(f"{key} {state}", []).append(time.perf_counter() - t0)
    return {k: statistics.median(v) for k, v in times.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="10k only, 1 repeat")
    ap.add_argument("--checkpoint", action="append", default=[],
                    help="also time the in-loop remesh of this ripple-cascade checkpoint.npz (repeatable)")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "..", "docs",
                                                  "benchmarks_remesh.md"))
    args = ap.parse_args()
    repeats = 1 if args.quick else 3
    # scale of the strain field chosen so the adapted mesh has ~10k / ~50k faces
    sizes = {"10k": 0.73, "50k": 1.7} if not args.quick else {"10k": 0.73}
    results = []
    for label, scale in sizes.items():
        cfg = RemeshConfig(size_min=0.002, size_max=0.2, refine_angle=None)
        f = adapted_state(scale, cfg)
        drift = 2.0 * 0.008 / scale                      # two of the finest elements
        frame = timed(restrain(f, drift, scale), cfg, repeats)
        idle = timed(f, cfg, repeats)
        p, t = M.rectangle(40, 20, 2.0, 1.0, pattern="alternate")
        cold = timed(fields_for(p, t, 0.0, scale), cfg, repeats)
        guard = keep_integral_cost(f, drift, scale, cfg, max(repeats, 3) + 2 * (not args.quick))
        results.append((label, f.n_faces, frame, idle, cold, guard))
        r = frame["report"]
        print(f"{label}: {f.n_faces} faces; frame {frame['total']:.2f} s "
              f"(analysis {frame['analysis']:.2f}, operations {frame['operations']:.2f}, "
              f"transfer {frame['transfer']:.2f}; {r.splits} splits, {r.flips} flips, "
              f"{r.collapses} collapses, {r.passes} passes); idle {idle['total']:.2f} s; "
              f"cold {cold['total']:.2f} s -> {cold['faces_out']} faces")
    in_loop = []
    for path in args.checkpoint:
        f, cfg = checkpoint_input(path)
        d = timed(f, cfg, max(repeats, 3))
        in_loop.append((path, f.n_faces, d))
        r = d["report"]
        print(f"{path}: {f.n_faces} faces; in-loop remesh {d['total']:.2f} s (analysis {d['analysis']:.2f}, "
              f"operations {d['operations']:.2f}, transfer {d['transfer']:.2f}; {r.splits} splits, "
              f"{r.flips} flips, {r.collapses} collapses, {r.rounds} rounds, {r.passes} passes)")
    lines = [
        "## Remeshing (skfgrow.remesh)",
        "",
        "`benchmarks/remesh.py`: 2 x 1 sheet with plastic-strain sizing (blobs and a strained",
        "edge band, target edges 0.008 to 0.05); *frame* = adapted mesh whose strain pattern drifted",
        "by two finest elements (a remesh between growth steps), *idle* = the same adapted state",
        "remeshed unchanged, *cold* = a 1600-face grid adapted in one call. Median of "
        f"{repeats} runs; seconds per remesh call (all passes). "
        f"Machine: {describe()}; load average during the "
        f"run {loadavg()} (other processes share the cores, so timings are upper bounds).",
        "",
        "| faces (adapted) | case | total s | analysis s | operations s | transfer s | splits | flips | collapses | passes |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, n, frame, idle, cold, _ in results:
        for case, d in (("frame", frame), ("idle", idle), ("cold", cold)):
            r = d["report"]
            lines.append(f"| {n} | {case} | {d['total']:.2f} | {d['analysis']:.2f} | "
                         f"{d['operations']:.2f} | {d['transfer']:.2f} | {r.splits} | {r.flips} | "
                         f"{r.collapses} | {r.passes} |")
    lines += ["", "Target: <= 3 s per remesh at 50k faces (the thesis's Java remesher: ~29 s at 51k).", ""]
    lines += ["### Cost of `RemeshConfig.keep_integral` (flips and collapses keep the morphogen's integral)", "",
              "The same adapted states with a morphogen front across the sheet (a logistic step 0.02 wide at "
              "x = 0.2), remeshed with the guard on (the default, with its budget per call), on without "
              "the budget (`keep_integral_budget=None`) and off, calls interleaved; medians of "
              f"{max(repeats, 3) + 2 * (not args.quick)}, seconds per call; ratios to off.  On this shared "
              "machine ratios within about 0.75-1.25 are noise (docs/method.md, \"Morphogen through "
              "remeshing\").", "",
              "| faces | state | on | without budget | off | on / off | without budget / off |",
              "|---|---|---|---|---|---|---|"]
    lines += [f"| {n} | {st} | {g['on ' + st]:.3f} | {g['nobudget ' + st]:.3f} | {g['off ' + st]:.3f} | "
              f"{g['on ' + st] / g['off ' + st]:.2f} | {g['nobudget ' + st] / g['off ' + st]:.2f} |"
              for _, n, *_, g in results for st in ("frame", "idle")]
    lines.append("")
    if in_loop:
        lines += ["### In-loop remesh of ripple-cascade states (`--checkpoint`, median of 3)", "",
                  "| checkpoint | faces | total s | analysis s | operations s | transfer s | rounds | passes |",
                  "|---|---|---|---|---|---|---|---|"]
        lines += [f"| `{path}` | {n} | {d['total']:.2f} | {d['analysis']:.2f} | {d['operations']:.2f} | "
                  f"{d['transfer']:.2f} | {d['report'].rounds} | {d['report'].passes} |"
                  for path, n, d in in_loop]
        lines.append("")
    lines += cascade_share(os.path.join(os.path.dirname(__file__), "..", "runs", "ripple_cascade",
                                        "summary.json"))
    with open(args.out, "w") as fh:
        fh.write("\n".join(lines))
    print("wrote", os.path.abspath(args.out))


if __name__ == "__main__":
    main()
