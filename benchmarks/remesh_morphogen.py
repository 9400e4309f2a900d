"""What remeshing does to the morphogen of the remeshed cases; writes
docs/verification_remesh_morphogen.md (and .json).

Each case runs at its default settings to ``--end-time`` (1.5 s: the first
six or seven remeshes, where the sources' fronts are sharpest), once with
flips and collapses free to change the morphogen's integral
(``RemeshConfig(keep_integral=())``, the remesher before 2026-12-24) and once
with the default ``keep_integral=("morphogen",)``, and reports
``summary["remesh"]["morphogen"]`` (:func:`skfgrow.runner.remesh_morphogen`):
the largest relative change of a species' amount on the sheet in one remesh,
when, the product of all of them, and the largest change of the remeshes
after that one.  Over the first two changing remeshes (to 0.3 s) the same
without flips (``flip=False``) separates their share: splits keep the amount
exactly (tests/test_remesh.py).

Run: ``python benchmarks/remesh_morphogen.py [--end-time 1.5]`` (about 15
minutes on 2 cores); ``--page-only`` rewrites the page from its JSON.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import time
from dataclasses import replace

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))

from machine import describe  # noqa: E402
from skfgrow.runner import REMESH_AMOUNT_TOLERANCE, remesh_morphogen  # noqa: E402

DOCS = os.path.join(HERE, "..", "docs")

#: (label, case file, build overrides, held set)
CASES = [
    ("crater", "crater", {}, "disk, re-evaluated on every mesh (`source_region`)"),
    ("crater, `source_region=False`", "crater", {"source_region": False}, "disk, as a vertex flag"),
    ("grooves", "grooves", {}, "band, re-evaluated"),
    ("ripples", "ripples", {}, "the boundary's vertices (a line)"),
    ("ripple cascade", "ripple_cascade", {}, "a line of edge vertices"),
    ("delicate wrinkle", "delicate_wrinkle", {}, "disk, as a flag (11 vertices)"),
]


def build(case, overrides):
    spec = importlib.util.spec_from_file_location(case, os.path.join(HERE, "..", "cases", f"{case}.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.build(**overrides)


def changes(scene):
    """Relative change of the first species in each measured remesh, with its time."""
    rows = np.asarray(scene.remesh_amounts).reshape(-1, 1 + 2 * len(scene.species))
    k = len(scene.species)
    present = np.abs(rows[:, 1]) > 1e-300
    return rows[present, 0], (rows[present, 1 + k] - rows[present, 1]) / rows[present, 1]


def measure(case, overrides, end_time, **remesh):
    """Run ``case`` to ``end_time`` [s] with ``remesh`` replacing fields of its RemeshConfig."""
    scene = build(case, overrides)
    if remesh:
        scene.config = replace(scene.config, remesh=replace(scene.config.remesh, **remesh))
    t0 = time.perf_counter()
    for _ in range(int(round(end_time / scene.config.dt))):
        scene.step()
    wall = time.perf_counter() - t0
    totals = remesh_morphogen(scene)
    name = scene.species[0].name
    times, rel = changes(scene)
    worst = int(np.argmax(np.abs(rel))) if len(rel) else None
    ops = [r for r in scene.remesh_reports if r.changed]
    return {
        "measured": totals["measured"],
        "largest_change": totals["largest_change"][name],
        "largest_change_time": totals["largest_change_time"][name],
        "net_factor": totals["net_factor"][name],
        "later_largest": float(np.abs(rel[worst + 1:]).max()) if worst is not None and worst + 1 < len(rel)
        else None,
        "changes": [[float(t), float(r)] for t, r in zip(times, rel)],
        "operations": [[r.splits, r.flips, r.collapses] for r in ops],
        "elements": int(scene.state.n_elements),
        "wall_s": wall,
    }


def pct(x):
    return "" if x is None else f"{100 * x:+.2f} %"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end-time", type=float, default=1.5)
    ap.add_argument("--flip-off-time", type=float, default=0.3)
    ap.add_argument("--page-only", action="store_true",
                    help="rewrite the page from docs/verification_remesh_morphogen.json")
    args = ap.parse_args()
    json_path = os.path.join(DOCS, "verification_remesh_morphogen.json")
    if args.page_only:
        with open(json_path) as fh:
            data = json.load(fh)
        write_page(data["rows"], data["end_time"], data["flip_off_time"])
        return
    rows = []
    for label, case, overrides, held in CASES:
        free = dict(keep_integral=())
        run_free = measure(case, overrides, args.end_time, **free)
        first_free = measure(case, overrides, args.flip_off_time, **free)
        no_flips = measure(case, overrides, args.flip_off_time, flip=False, **free)
        kept = dict(keep_integral=("morphogen",))       # the remesher's default; one case opts out
        first_kept = measure(case, overrides, args.flip_off_time, **kept)
        run_kept = measure(case, overrides, args.end_time, **kept)
        rows.append({"label": label, "case": case, "overrides": overrides, "held": held,
                     "run_free": run_free, "first_free": first_free, "first_no_flips": no_flips,
                     "first_kept": first_kept, "run_kept": run_kept})
        print(label, *(pct(m["largest_change"]) for m in (run_free, first_free, no_flips, first_kept, run_kept)),
              flush=True)
    with open(json_path, "w") as fh:
        json.dump({"end_time": args.end_time, "flip_off_time": args.flip_off_time, "rows": rows}, fh, indent=1)
    write_page(rows, args.end_time, args.flip_off_time)


def write_page(rows, end_time, flip_off_time):
    """docs/verification_remesh_morphogen.md from the measured rows."""
    lines = [
        f"Computed by `python benchmarks/remesh_morphogen.py` ({describe()}); the figures' own checks are",
        "asserted in tests/test_scene_remesh.py and tests/test_remesh.py.  Each case at its default",
        "settings (the ripple cascade's elements down to 0.007 since 2026-12-25) to "
        f"{end_time:g} s.  The amount of morphogen on the sheet (`Scene.morphogen_amount`:",
        "lumped masses on the rest front surface) is measured just before and after every remesh that",
        "changed the mesh (`summary.json[\"remesh\"][\"morphogen\"]`); a run warns above "
        f"{100 * REMESH_AMOUNT_TOLERANCE:.0f} % in one remesh.",
        "\"Free\": flips and collapses free to change the morphogen's integral",
        "(`RemeshConfig(keep_integral=())`, the remesher before 2026-12-24); \"kept\": the default",
        "`keep_integral=(\"morphogen\",)`, which refuses a flip or collapse that changes it by more than 1 %",
        "of the faces' area times the field's largest value, and (since 2026-12-25,",
        "`keep_integral_budget`) those that would take the net change of one remesh call beyond 1 % of",
        "the integral of |u|.  \"Later\": the largest change of the",
        f"remeshes after the largest one.  Over the first {flip_off_time:g} s: free, without flips",
        "(`flip=False`; splits alone keep the amount exactly) and kept.",
        "",
        "| case | held set | remeshes | free: largest change (when) | net factor | later | kept: largest change "
        f"| net factor | to {flip_off_time:g} s: free | no flips | kept |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        w, k, a, b, c = (r[x] for x in ("run_free", "run_kept", "first_free", "first_no_flips", "first_kept"))
        when = "" if w["largest_change_time"] is None else f" ({w['largest_change_time']:.2f} s)"
        later = "" if w["later_largest"] is None else f"{100 * w['later_largest']:.2f} %"
        lines.append(f"| {r['label']} | {r['held']} | {w['measured']} | {pct(w['largest_change'])}{when} | "
                     f"{w['net_factor']:.4f} | {later} | {pct(k['largest_change'])} | {k['net_factor']:.4f} | "
                     f"{pct(a['largest_change'])} | {pct(b['largest_change'])} | {pct(c['largest_change'])} |")
    lines += ["", f"The remesh with the largest change over the first {flip_off_time:g} s, as splits / flips / "
              "collapses (free, no flips, kept), and the elements and wall time at "
              f"{end_time:g} s (free, kept):", ""]
    for r in rows:
        a, b, c = r["first_free"], r["first_no_flips"], r["first_kept"]

        def ops(m):
            if not m["changes"]:
                return "none"
            i = int(np.argmax(np.abs([c[1] for c in m["changes"]])))
            # the first changed remesh has no morphogen yet: operations align with all changed remeshes
            j = len(m["operations"]) - len(m["changes"]) + i
            return "/".join(str(v) for v in m["operations"][j])

        lines.append(f"- {r['label']}: {ops(a)}, {ops(b)}, {ops(c)}; {r['run_free']['elements']} and "
                     f"{r['run_kept']['elements']} elements, {r['run_free']['wall_s']:.0f} and "
                     f"{r['run_kept']['wall_s']:.0f} s")
    lines.append("")
    with open(os.path.join(DOCS, "verification_remesh_morphogen.md"), "w") as fh:
        fh.write("\n".join(lines))
    print("wrote docs/verification_remesh_morphogen.md")


if __name__ == "__main__":
    main()
