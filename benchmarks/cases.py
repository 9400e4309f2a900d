"""Run every case at its default settings and write its docs page and picture.

    python benchmarks/cases.py [case ...]

For each case: runs/<case>/ (frames, checkpoint, summary.json),
docs/img/cases/<case>.png (final world shape coloured by the first
morphogen), docs/cases/<case>.md (what it shows, shape measures, per-stage
timings next to the thesis's Table 4.1).
"""
from __future__ import annotations

import json
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow.cli import load_case                   # noqa: E402
from skfgrow.render import render_surface            # noqa: E402
from skfgrow.runner import run                       # noqa: E402
from skfgrow.scene import STAGES, GrowthError        # noqa: E402

CASES = ["bulge", "saddle", "arc_ridge", "crater", "ripples", "grooves", "curling_sheet"]

#: Thesis Table 4.1 (i7-7700K, seconds per frame), where the thesis reports the case.
THESIS_TIMINGS = {
    "curling_sheet": "1k elements: 0.18-2.15 s per frame",
}


def run_case(case: str) -> dict:
    module = load_case(str(ROOT / "cases" / f"{case}.py"))
    scene = module.build()
    out = ROOT / "runs" / case
    try:
        summary = run(scene, out, progress=False)
    except GrowthError:
        summary = json.loads((out / "summary.json").read_text())
    s = scene.state
    img = ROOT / "docs" / "img" / "cases" / f"{case}.png"
    img.parent.mkdir(parents=True, exist_ok=True)
    scalars = s.morphogen[:, 0] if s.morphogen.shape[1] else None
    render_surface(s.world[0], s.triangles, scalars, path=img, title=f"{case}, t = {s.time:g} s",
                   camera="iso", window_size=(900, 650), scalar_name=scene.species[0].name)
    write_page(case, module, summary)
    return summary


def write_page(case, module, summary):
    doc = (module.__doc__ or "").strip().split("\n\nRun it:")[0]
    m = summary["measures"]
    rows = "\n".join(f"| {k} | {v:.4g} |" if isinstance(v, float) else f"| {k} | {v} |"
                     for k, v in m.items())
    per_step = summary["timings_per_step_s"]
    trow = " | ".join(f"{per_step.get(k, 0.0) * 1e3:.1f}" for k in STAGES)
    text = f"""# {case}

{doc}

![{case}](../img/cases/{case}.png)

Run it: `skfgrow run cases/{case}.py --out runs/{case}` (then `skfgrow render runs/{case}`).

Status: **{summary['status']}** {summary.get('message') or ''}

{summary['steps']} steps to t = {summary['time']:g} s, {summary['elements']} elements,
{summary['seconds_per_step']:.3f} s per step ({platform.processor() or platform.machine()}, 2 cores,
machine shared while measured).

## Shape measures (summary.json)

| measure | value |
|---|---|
{rows}

## Time per step by stage (ms, thesis Table 4.1 columns)

| {' | '.join(STAGES)} |
|{'---|' * len(STAGES)}
| {trow} |

Thesis (Java, i7-7700K): {THESIS_TIMINGS.get(case, 'not reported for this demo')}.
"""
    page = ROOT / "docs" / "cases" / f"{case}.md"
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(text)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--pages-only"]:
        # rewrite the pages from the last runs' summaries, without running
        for case in sys.argv[2:] or CASES:
            module = load_case(str(ROOT / "cases" / f"{case}.py"))
            write_page(case, module, json.loads((ROOT / "runs" / case / "summary.json").read_text()))
        sys.exit(0)
    for case in sys.argv[1:] or CASES:
        s = run_case(case)
        print(case, json.dumps({k: s[k] for k in ("steps", "elements", "seconds_per_step")}),
              flush=True)
