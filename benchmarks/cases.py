"""Run every case at its default settings and write its docs page and picture.

    python benchmarks/cases.py [case ...]
    python benchmarks/cases.py --pages-only [case ...]   # pages and pictures from runs/<case>/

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
from skfgrow.runner import load_run_checkpoint, run  # noqa: E402
from skfgrow.scene import STAGES, GrowthError        # noqa: E402

CASES = ["bulge", "saddle", "arc_ridge", "crater", "ripples", "grooves", "curling_sheet",
         "ripple_cascade", "delicate_wrinkle", "fruit", "ablation", "incision", "confined_growth", "ripple_bouquet",
         "petal"]     # the last: not a thesis demo, the tutorial's scene (docs/your_scene.md)

#: Thesis Table 4.1 (i7-7700K, seconds per frame), where the thesis reports the case.
THESIS_TIMINGS = {
    "curling_sheet": "1k elements: 0.18-2.15 s per frame (with collisions)",
    "ripple_cascade": ("18k / 36k / 51k elements: 1.32 / 2.99 / 3.75 s per frame "
                       "(MESH 0.21 / 0.52 / 1.16, MTXF 0.30 / 0.67 / 0.89, SOLV 0.34 / 0.72 / 1.06); "
                       "80 min for 2000 frames"),
    "delicate_wrinkle": ("4k / 14k / 30k elements: 1.11 / 2.32 / 3.60 s per frame "
                         "(MESH 0.92 / 1.65 / 1.55); 8 min for 300 frames"),
    "fruit": ("10k / 23k / 32k elements: 0.83 / 1.52 / 2.92 s per frame "
              "(MESH 0.19 / 0.30 / 0.67); 46 min for 2000 frames"),
    "ripple_bouquet": "6k-11k elements: 3.96-10.04 s per frame, 3.6 h",
    "confined_growth": ("2k-8k elements: 0.46-57.73 s per frame, 3.7 h, dominated by collision "
                        "resolution and the constrained solve"),
}


def run_case(case: str) -> dict:
    module = load_case(str(ROOT / "cases" / f"{case}.py"))
    if case == "ablation":
        return run_ablation(module)
    scene = module.build()
    out = ROOT / "runs" / case
    try:
        summary = run(scene, out, progress=False)
    except GrowthError:
        summary = json.loads((out / "summary.json").read_text())
    picture(case, module, scene, scene.state)
    write_page(case, module, summary, run_variants(case, module))
    return summary


def variant_runs(case, module):
    """(name, overrides, run directory runs/<case>_<name>/) of the case's ``VARIANT_RUNS``
    (name -> (overrides, description))."""
    for name, (overrides, _) in getattr(module, "VARIANT_RUNS", {}).items():
        yield name, overrides, ROOT / "runs" / f"{case}_{name}"


def run_variants(case, module) -> dict:
    """Each variant run into its directory, with its picture docs/img/cases/<case>_<name>.png;
    their summaries."""
    summaries = {}
    for name, overrides, run_dir in variant_runs(case, module):
        scene = module.build(**overrides)
        summaries[name] = run(scene, run_dir, progress=False)
        render_picture(f"{case}_{name}", scene, scene.state)
    return summaries


def variants_section(case, module, summary, variants) -> str:
    """Markdown: each variant's command line and picture, and all measures next to the default's."""
    if not variants:
        return ""
    described = getattr(module, "VARIANT_RUNS")
    o = ["", "## Variants (not the thesis's scene)", ""]
    for name in variants:
        overrides, description = described[name]
        sets = " ".join(f"--set {k}={v!r}" for k, v in overrides.items())
        o += [f"**{name}**: {description}", "",
              f"`skfgrow run cases/{case}.py {sets} --out runs/{case}_{name}`", "",
              f"![{case} {name}](../img/cases/{case}_{name}.png)", ""]
    keys = sorted(set(summary["measures"]).union(*(v["measures"] for v in variants.values())))

    def cell(m, k):
        v = m.get(k)
        return "" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v)
    o += ["| measure | default | " + " | ".join(variants) + " |",
          "|---|---|" + "---|" * len(variants)]
    o += [f"| {k} | {cell(summary['measures'], k)} | "
          + " | ".join(cell(v["measures"], k) for v in variants.values()) + " |" for k in keys]
    return "\n".join(o) + "\n"


def picture(case, module, scene, state):
    """The case's own figure (``render_figure(run_dir, png)`` of its script) or the default one."""
    if hasattr(module, "render_figure"):
        module.render_figure(ROOT / "runs" / case, ROOT / "docs" / "img" / "cases" / f"{case}.png")
    else:
        render_picture(case, scene, state)
    if scene.config.remesh is not None:
        render_mesh_picture(case, state)


#: cases whose morphogen sits on a few vertices: colour the picture by height instead
PICTURE_BY_HEIGHT = {"ripple_cascade", "delicate_wrinkle", "petal"}


def render_picture(case, scene, s):
    """docs/img/cases/<case>.png: final world shape coloured by the first morphogen
    (or by height)."""
    img = ROOT / "docs" / "img" / "cases" / f"{case}.png"
    img.parent.mkdir(parents=True, exist_ok=True)
    if case in PICTURE_BY_HEIGHT:
        scalars, name = s.world[0][:, 2], "height"
    elif scene.measure_options.get("kind") == "closed":
        # a closed surface under uniform morphogen: colour by distance from the centre
        p = s.world[0]
        scalars, name = np.linalg.norm(p - p.mean(axis=0), axis=1), "radius"
    else:
        scalars = s.morphogen[:, 0] if s.morphogen.shape[1] else None
        name = scene.species[0].name
    remeshed = scene.config.remesh is not None
    render_surface(s.world[0], s.triangles, scalars, path=img, title=f"{case}, t = {s.time:g} s",
                   camera="iso", window_size=(900, 650), scalar_name=name,
                   show_edges=remeshed and s.n_elements < 6000)


def render_mesh_picture(case, s):
    """docs/img/cases/<case>_mesh.png (remeshed cases): the final rest mesh seen from above."""
    render_surface(s.rest[0], s.triangles, None,
                   path=ROOT / "docs" / "img" / "cases" / f"{case}_mesh.png",
                   title=f"{case}: rest mesh, {s.n_elements} elements", camera="top",
                   window_size=(900, 650), show_edges=True)


def run_ablation(module) -> dict:
    """The four ablation runs, their 4-panel figure and one page with a row per run."""
    out = ROOT / "runs" / "ablation"
    img = ROOT / "docs" / "img" / "cases" / "ablation.png"
    summaries = module.run_all(out, figure=img)
    write_ablation_page(module, summaries)
    return summaries["D"]


def write_ablation_page(module, summaries):
    doc = (module.__doc__ or "").strip().split("\n\nOne run:")[0]
    rows = "\n".join(
        f"| {module.TITLES[v]} | {s['status']} | {s['elements']} | {s['measures'].get('edge_extrema')} | "
        f"{(s['measures'].get('edge_height') or float('nan')):.4g} | {s['seconds_per_step']:.3f} | "
        f"{s['wall_time_s']:.0f} |" for v, s in summaries.items())
    text = f"""# ablation

{doc}

![ablation](../img/cases/ablation.png)

World shape (red), rest shape (cyan) and rest topology (grey) of each run at the end.

Run it: `python cases/ablation.py runs/ablation` (all four and the figure), or one run with
`skfgrow run cases/ablation.py --set variant="'D'" --out runs/ablation/D`.

| run | status | elements | edge turning points | edge height | s per step | wall s |
|---|---|---|---|---|---|---|
{rows}

Thesis (4.6): A one arc, B several arcs, C bends at an even greater frequency, D bends within
bends (the ripple cascade); timings not reported.
"""
    (ROOT / "docs" / "cases" / "ablation.md").write_text(text)


def resolution_section(case, summary) -> str:
    """The resolution table of the run's final rest state (summary.json, or for a summary
    written before a measure existed, the same state from runs/<case>/checkpoint.npz), the
    resolution check's warnings about it in the program's present words, and the run's other
    warnings as it printed them."""
    from skfgrow.measures import is_resolution_warning, mesh_resolution, resolution_warnings
    res = summary.get("resolution")
    if res is None or "inside_out_elements" not in res:
        state = load_run_checkpoint(ROOT / "runs" / case / "checkpoint.npz")[0]
        full = mesh_resolution(state.rest[0], state.rest[1], state.triangles)
        res = full if res is None else dict(res, inside_out_elements=full["inside_out_elements"])
    # median, p99, max of each measure, whether the summary was just computed or read
    # back from summary.json (whose keys are sorted)
    suffixes = ("_median_deg", "_p99_deg", "_max_deg")

    def rank(key):
        for i, suffix in enumerate(suffixes):
            if key.endswith(suffix):
                return key[:-len(suffix)], i
        return key, 0

    rows = "\n".join(f"| {k} | {v:.3g} |" if isinstance(v, float) else f"| {k} | {v} |"
                     for k, v in sorted(res.items(), key=lambda kv: rank(kv[0])))
    said = "".join(f"\n- {w}" for w in resolution_warnings(res)) or "\n- none"
    others = [w for w in summary.get("warnings") or [] if not is_resolution_warning(w)]
    other = ("".join(f"\n- {w}" for w in others) if others else "\n- none")
    return (f"\n## Resolution of the final rest mesh (summary.json)\n\n"
            f"Bend angle: how far the mid-surface turns across an edge; director tilt: how far a "
            f"wedge's director leans from its element's normal (past 90 deg the wedge is inside out "
            f"at that corner: inside_out_elements; the run stops only where the Jacobian turns at "
            f"an integration point).  "
            f"See docs/method.md, \"Does the mesh resolve the shape?\".\n\n"
            f"| measure | value |\n|---|---|\n{rows}\n\nWarnings:{said}\n\n"
            f"The run's other warnings (summary.json):{other}\n")


def with_source_dose(module, summary) -> dict:
    """``summary``, and for one written before the source-dose check existed, the
    check of the case built as run (it needs no run) with its warnings added."""
    if "source_dose" in summary:
        return summary
    from skfgrow.dose import dose_warnings
    from skfgrow.runner import source_dose_report
    report = source_dose_report(module.build(**(summary.get("set") or {})), summary["end_time"])
    return dict(summary, source_dose=report, warnings=dose_warnings(report) + (summary.get("warnings") or []))


def dose_section(summary) -> str:
    """Whether the mesh resolves the dose the sources release (summary.json's ``source_dose``)."""
    report = summary["source_dose"]
    head = ("\n## Source dose (summary.json)\n\nThe morphogen the sources release, absorbed into growth "
            "over the run, on this mesh and with every triangle split in four (the diffusion alone, "
            "skfgrow/dose.py); a change above 5 % means the grown shape depends on the mesh.  See "
            "docs/method.md, \"Does the mesh resolve the source?\".\n\n")
    if not report.get("checked"):
        return head + f"Not checked: {report.get('reason')}.\n"
    rows = "\n".join(f"| {name} | {r['dose']:.4g} | {r['dose_refined']:.4g} | "
                      f"{100 * r['relative_change']:+.1f} % | {r['diffusion_length']:.3g} | "
                      f"{'**yes**' if r['under_resolved'] else 'no'} |"
                      for name, r in report["species"].items()
                      if r["relative_change"] is not None)
    rim = report["rim_edge_length"]
    return (head + "| species | dose | refined | change | sqrt(D t) (m) | under-resolved |\n"
            "|---|---|---|---|---|---|\n" + rows + "\n\n"
            + (f"Edges at the rim of the held vertices: {rim:.3g} m.  " if rim else "")
            + _dose_mesh(report) + f", {report['wall_s']:.2f} s."
            + _dose_remedy(report) + "\n")


def remesh_section(summary) -> str:
    """What the run's remeshes did (summary.json's ``remesh``), if it remeshed."""
    r = summary.get("remesh")
    if not r:
        return ""
    text = (f"\n## Remeshing (summary.json)\n\n{r['calls']} calls, {r['changed']} changed the mesh: "
            f"{r['splits']} splits, {r['flips']} flips, {r['collapses']} collapses "
            f"({r['calls_not_converged']} calls stopped at max_passes).")
    m = r.get("morphogen")
    if not m:
        return text + "  The morphogen through them was not measured: the run predates the record.\n"
    when = {name: "" if t is None else f"{t:g}" for name, t in m["largest_change_time"].items()}
    rows = "\n".join(f"| {name} | {100 * change:+.3f} % | {when[name]} | {m['net_factor'][name]:.5f} |"
                      for name, change in m["largest_change"].items())
    return (text + f"  The amount of each morphogen on the sheet just before and after each of the "
            f"{m['measured']} remeshes that changed the mesh (docs/method.md, \"Morphogen through "
            "remeshing\"; a change above 1 % in one remesh is a warning):\n\n"
            "| species | largest change in one remesh | at t (s) | product of all |\n|---|---|---|---|\n"
            + rows + "\n")


def _solver(summary) -> str:
    name = summary.get("solver")
    return f"linear solver {name}" if name else "linear solver not recorded: the run predates the record"


def _dose_mesh(report) -> str:
    level = report.get("diffusion_refinement", 0)
    diffusion = report.get("diffusion_elements", report["elements"])
    return (f"{diffusion} -> {report['elements_refined']} elements"
            + (f" (the diffusion's: the {report['elements']} shell elements split in four "
               f"{level} times, `diffusion_refinement={level}`)" if level else ""))


def _dose_remedy(report) -> str:
    level = report.get("suggested_refinement")
    if level is None or not any(r["under_resolved"] for r in report["species"].values()):
        return ""
    return (f"  Refined on, the dose settles from `--set diffusion_refinement={level}` on "
            f"(doses by refinement: " + "; ".join(
                f"{name} " + ", ".join(f"{k}: {v:.4g}" for k, v in r["doses_by_refinement"].items())
                for name, r in report["species"].items() if r["relative_change"] is not None) + ").")


def write_page(case, module, summary, variants=None):
    summary = with_source_dose(module, summary)
    doc = (module.__doc__ or "").strip().split("\n\nRun it:")[0]
    m = summary["measures"]
    rows = "\n".join(f"| {k} | {v:.4g} |" if isinstance(v, float) else f"| {k} | {v} |"
                     for k, v in sorted(m.items()))     # the same order from a run or its summary.json
    per_step = summary["timings_per_step_s"]
    trow = " | ".join(f"{per_step.get(k, 0.0) * 1e3:.1f}" for k in STAGES)
    mesh_png = ROOT / "docs" / "img" / "cases" / f"{case}_mesh.png"
    mesh_picture = f"\n![{case} mesh](../img/cases/{case}_mesh.png)\n" if mesh_png.exists() else ""
    history = summary.get("history") or []
    series = ""
    if history:
        names = [k for k in history[0] if k not in ("time", "step", "errors")]
        step = max(1, len(history) // 12)
        picked = history[::step] + ([history[-1]] if (len(history) - 1) % step else [])
        lines = "\n".join("| " + " | ".join([f"{r['time']:g}"] + [
            "" if r.get(k) is None else f"{r[k]:.4g}" for k in names]) + " |" for r in picked)
        series = (f"\n## Probes over time (summary.json history)\n\n| t (s) | {' | '.join(names)} |\n"
                  f"|{'---|' * (len(names) + 1)}\n{lines}\n")
    contact = summary.get("contact")
    if contact:
        series += ("\n## Contact (summary.json)\n\n| " + " | ".join(contact) + " |\n|"
                   + "---|" * len(contact) + "\n| "
                   + " | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in contact.values())
                   + " |\n")
    text = f"""# {case}

{doc}

![{case}](../img/cases/{case}.png)
{mesh_picture}
Run it: `skfgrow run cases/{case}.py --out runs/{case}` (then `skfgrow render runs/{case}`).

Status: **{summary['status']}** {summary.get('message') or ''}

{summary['steps']} steps to t = {summary['time']:g} s, {summary['elements']} elements,
{summary['seconds_per_step']:.3f} s per step ({platform.processor() or platform.machine()}, 2 cores,
machine shared while measured; {_solver(summary)}).

## Shape measures (summary.json)

| measure | value |
|---|---|
{rows}
{resolution_section(case, summary)}{dose_section(summary)}{remesh_section(summary)}
## Time per step by stage (ms, thesis Table 4.1 columns)

| {' | '.join(STAGES)} |
|{'---|' * len(STAGES)}
| {trow} |
{series}{variants_section(case, module, summary, variants)}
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
            if case == "ablation":
                write_ablation_page(module, {v: json.loads(
                    (ROOT / "runs" / "ablation" / v / "summary.json").read_text()) for v in module.VARIANTS})
                continue
            # the picture from the run's last checkpoint (runs/<case>/ of any earlier run)
            state = load_run_checkpoint(ROOT / "runs" / case / "checkpoint.npz")[0]
            picture(case, module, module.build(), state)
            shown = {}
            for name, overrides, run_dir in variant_runs(case, module):
                render_picture(f"{case}_{name}", module.build(**overrides),
                               load_run_checkpoint(run_dir / "checkpoint.npz")[0])
                shown[name] = json.loads((run_dir / "summary.json").read_text())
            write_page(case, module, json.loads((ROOT / "runs" / case / "summary.json").read_text()),
                       shown)
        sys.exit(0)
    for case in sys.argv[1:] or CASES:
        s = run_case(case)
        print(case, json.dumps({k: s[k] for k in ("steps", "elements", "seconds_per_step")}),
              flush=True)
