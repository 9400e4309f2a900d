"""Cost and accuracy of the contact pass: the curling sheet rolling two turns.

    python benchmarks/contact.py

Writes docs/benchmarks_contact.md and docs/img/contact_step_cost.png:
per-step wall time over the run for no contact, contact on the front and
back faces (the default for this sheet) with the additive CCD and with
Tight-Inclusion CCD, and contact on the mid-surface at the capped distance,
all on the same machine in one process, with the Table 4.1 stage split
(DECT = barrier pairs and forces, RESO = CCD filter).  Accuracy: the
closest distance of the rolled layers' mid-surfaces (an independent probe
every 10 steps); below the thickness the solids overlap.  Medians are over
the steps of each phase (before the layers touch / while they touch);
ratios are between runs of this process.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow.collisions import CollisionConfig, Contact   # noqa: E402
from skfgrow.demos import curling_sheet          # noqa: E402

N, GAIN, DT, END = 20, 0.3, 0.02, 15.0
VARIANTS = {"no contact": None, "faces (default), additive CCD": CollisionConfig(),
            "faces, Tight-Inclusion CCD": CollisionConfig(ccd="tight"),
            "mid-surface at the cap, additive CCD": CollisionConfig(surface="mid")}


def one_run(collisions):
    extra = {} if collisions is None else {"collisions": collisions}
    scene = curling_sheet(n=N, gain=GAIN, dt=DT, end_time=END, **extra)
    s = scene.state
    probe = Contact(s.triangles, s.n_nodes, CollisionConfig(), scene.thickness)
    walls, touching, closest, crossed = [], [], np.inf, False
    for k in range(int(round(END / DT))):
        t0 = time.perf_counter()
        scene.step()
        walls.append(time.perf_counter() - t0)
        rep = scene._embedder.last_contact if collisions is not None else None
        touching.append(bool(rep and rep.pairs))
        if k % 10 == 9:
            crossed |= probe.has_intersections(scene.state.rest)
            closest = min(closest, probe.minimum_distance(scene.state.rest))
    return scene, np.array(walls), np.array(touching), (0.0 if crossed else closest)


def main():
    rows, series = [], {}
    first_touch = None
    for name, cfg in VARIANTS.items():
        scene, walls, touching, layers = one_run(cfg)
        series[name] = walls
        if cfg is not None and first_touch is None and touching.any():
            first_touch = int(np.argmax(touching))
        reports = scene.contact_reports
        shortened = sum(r.step_fraction < 1 for r in reports)
        rows.append((name, scene.state.n_elements, walls.sum(), touching.sum(), shortened, layers,
                     scene.timings, scene.contact_surface if cfg is not None else "-",
                     scene.contact_distance if cfg is not None else np.nan))
        thickness = scene.thickness
    k = first_touch if first_touch is not None else len(series["no contact"])
    base_before = np.median(series["no contact"][:k])
    base_after = np.median(series["no contact"][k:]) if k < len(series["no contact"]) else np.nan
    lines = ["## Contact pass (benchmarks/contact.py)", "",
             f"Curling sheet, {N} x {N} squares ({rows[0][1]} elements), gain {GAIN} (rolls about two "
             f"turns), dt {DT} s, {END:g} s; the layers first touch at step {k}.  Per-step wall time "
             "(median over the steps of each phase) and totals, one process, same machine.", "",
             "| run | surface, distance (m) | total s | median s/step before contact "
             "| median s/step in contact | steps in contact | steps shortened by CCD "
             "| closest layers' mid-surfaces (m) | solids overlap by | DECT s | RESO s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (name, _, total, n_touch, shortened, closest, timings, surface, dmin) in rows:
        w = series[name]
        before, after = np.median(w[:k]), (np.median(w[k:]) if k < len(w) else np.nan)
        overlap = ("passes through itself" if closest == 0.0 else
                   f"{max(0.0, 1.0 - closest / thickness) * 100:.0f} % of the thickness")
        lines.append(f"| {name} | {surface}, {dmin:.4g} | {total:.1f} | {before * 1e3:.1f} ms "
                     f"({before / base_before:.2f}x) | {after * 1e3:.1f} ms ({after / base_after:.2f}x) | "
                     f"{n_touch} | {shortened} | {'-' if closest in (0.0, np.inf) else f'{closest:.4g}'} | "
                     f"{overlap} | {timings['DECT']:.1f} | {timings['RESO']:.1f} |")
    lines += ["", "Ratios are against the run without contact over the same steps (which, having no "
              "contact, lets the sheet pass through itself).  On this mesh a mid-surface barrier may "
              "reach at most 0.2 of the smallest triangle altitude (0.00707 m), below the thickness "
              f"{thickness:g} m (see method.md), so the default contact acts on the front and back "
              "faces; the mid-surface at the cap is the cheaper, inexact alternative.  "
              "Tight-Inclusion shortens many more steps than the additive CCD.", "",
              "![contact step cost](img/contact_step_cost.png)", ""]
    (ROOT / "docs" / "benchmarks_contact.md").write_text("\n".join(lines))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for name, w in series.items():
        ax.plot(np.arange(len(w)) * DT, w * 1e3, lw=0.8, label=name)
    ax.axvline(k * DT, color="grey", ls=":", lw=1)
    ax.set_xlabel("simulated time (s)")
    ax.set_ylabel("wall time per step (ms)")
    ax.set_yscale("log")
    ax.set_title("curling sheet rolling two turns: cost of contact")
    ax.legend(fontsize=8)
    fig.tight_layout()
    img = ROOT / "docs" / "img" / "contact_step_cost.png"
    img.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(img, dpi=120)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
