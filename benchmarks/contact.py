"""Cost of the contact pass: the curling sheet rolling two turns, with and without contact.

    python benchmarks/contact.py

Writes docs/benchmarks_contact.md and docs/img/contact_step_cost.png:
per-step wall time over the run for no contact, contact with the additive
CCD (default) and with Tight-Inclusion CCD, all on the same machine in one
process, and the Table 4.1 stage split (DECT = barrier pairs and forces,
RESO = CCD filter).  Medians are over the steps of each phase (before the
layers touch / while they touch); ratios are between runs of this process.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skfgrow.collisions import CollisionConfig   # noqa: E402
from skfgrow.demos import curling_sheet          # noqa: E402

N, GAIN, DT, END = 20, 0.3, 0.02, 15.0
VARIANTS = {"no contact": None, "contact, additive CCD": CollisionConfig(),
            "contact, Tight-Inclusion CCD": CollisionConfig(ccd="tight")}


def one_run(collisions):
    extra = {} if collisions is None else {"collisions": collisions}
    scene = curling_sheet(n=N, gain=GAIN, dt=DT, end_time=END, **extra)
    walls, touching = [], []
    for _ in range(int(round(END / DT))):
        t0 = time.perf_counter()
        scene.step()
        walls.append(time.perf_counter() - t0)
        rep = scene._embedder.last_contact if collisions is not None else None
        touching.append(bool(rep and rep.pairs))
    return scene, np.array(walls), np.array(touching)


def main():
    rows, series = [], {}
    first_touch = None
    for name, cfg in VARIANTS.items():
        scene, walls, touching = one_run(cfg)
        series[name] = walls
        if cfg is not None and first_touch is None and touching.any():
            first_touch = int(np.argmax(touching))
        reports = scene.contact_reports
        shortened = sum(r.step_fraction < 1 for r in reports)
        closest = min((r.min_distance for r in reports), default=np.inf)
        rows.append((name, scene.state.n_elements, walls.sum(), touching.sum(), shortened, closest,
                     scene.timings))
        dmin = scene.contact_distance
    k = first_touch if first_touch is not None else len(series["no contact"])
    base_before = np.median(series["no contact"][:k])
    base_after = np.median(series["no contact"][k:]) if k < len(series["no contact"]) else np.nan
    lines = ["## Contact pass (benchmarks/contact.py)", "",
             f"Curling sheet, {N} x {N} squares ({rows[0][1]} elements), gain {GAIN} (rolls about two "
             f"turns), dt {DT} s, {END:g} s; the layers first touch at step {k}.  Per-step wall time "
             "(median over the steps of each phase) and totals, one process, same machine.", "",
             "| run | total s | median s/step before contact | median s/step in contact "
             "| steps in contact | steps shortened by CCD | closest layers (m) | DECT s | RESO s |",
             "|---|---|---|---|---|---|---|---|---|"]
    for (name, _, total, n_touch, shortened, closest, timings) in rows:
        w = series[name]
        before, after = np.median(w[:k]), (np.median(w[k:]) if k < len(w) else np.nan)
        lines.append(f"| {name} | {total:.1f} | {before * 1e3:.1f} ms ({before / base_before:.2f}x) | "
                     f"{after * 1e3:.1f} ms ({after / base_after:.2f}x) | {n_touch} | {shortened} | "
                     f"{closest:.4g} | {timings['DECT']:.1f} | {timings['RESO']:.1f} |")
    lines += ["", "Ratios are against the run without contact over the same steps (which, having no "
              "contact, lets the sheet pass through itself).  The default contact distance here is "
              f"{dmin:.4g} m: 0.2 of the smallest triangle altitude, below the thickness 0.01 (see "
              "method.md); Tight-Inclusion shortens many more steps than the additive CCD.", "",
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
