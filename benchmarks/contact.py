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
ratios are between runs of this process, within interleaved rounds.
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
ROUNDS = 3
ONCE = ("faces, Tight-Inclusion CCD",)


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
    # Rounds interleave the variants (A B C A B C ...) so that a slow spell of
    # the shared machine hits all of them; each ratio is taken within a round
    # and the median over rounds is quoted.  Tight-Inclusion (about 3 minutes
    # a run) runs in the first round only.
    runs = {name: [] for name in VARIANTS}
    for r in range(ROUNDS):
        for name, cfg in VARIANTS.items():
            if r and name in ONCE:
                continue
            scene, walls, touching, layers = one_run(cfg)
            runs[name].append((r, scene, walls, touching, layers))
    first = next(v for name, v in runs.items() if VARIANTS[name] is not None)[0]
    k = int(np.argmax(first[3])) if first[3].any() else len(first[2])
    base = {r: walls for r, _, walls, _, _ in runs["no contact"]}

    def phases(w):
        return np.median(w[:k]), (np.median(w[k:]) if k < len(w) else np.nan)

    rows = []
    for name, rr in runs.items():
        cfg = VARIANTS[name]
        before = [phases(w)[0] for _, _, w, _, _ in rr]
        after = [phases(w)[1] for _, _, w, _, _ in rr]
        ratio_before = [phases(w)[0] / phases(base[r])[0] for r, _, w, _, _ in rr]
        ratio_after = [phases(w)[1] / phases(base[r])[1] for r, _, w, _, _ in rr]
        _, scene, _, touching, layers = rr[0]
        reports = scene.contact_reports
        rows.append(dict(name=name, elements=scene.state.n_elements, rounds=len(rr),
                         total=np.median([w.sum() for _, _, w, _, _ in rr]),
                         before=np.median(before), after=np.median(after),
                         ratio_before=np.median(ratio_before), ratio_after=np.median(ratio_after),
                         touching=int(touching.sum()),
                         shortened=sum(r.step_fraction < 1 for r in reports), layers=layers,
                         dect=np.median([sc.timings["DECT"] for _, sc, _, _, _ in rr]),
                         reso=np.median([sc.timings["RESO"] for _, sc, _, _, _ in rr]),
                         surface=scene.contact_surface if cfg is not None else "-",
                         dmin=scene.contact_distance if cfg is not None else np.nan))
        thickness = scene.thickness
    series = {name: rr[-1][2] for name, rr in runs.items()}
    lines = ["## Contact pass (benchmarks/contact.py)", "",
             f"Curling sheet, {N} x {N} squares ({rows[0]['elements']} elements), gain {GAIN} (rolls "
             f"about two turns), dt {DT} s, {END:g} s; the layers first touch at step {k}.  Per-step "
             "wall time (median over the steps of each phase, then over the rounds) and totals, one "
             f"process, same machine; {ROUNDS} interleaved rounds ({', '.join(ONCE)}: one), each "
             "ratio taken against the run without contact of its own round.", "",
             "| run | surface, distance (m) | rounds | total s | median s/step before contact "
             "| median s/step in contact | steps in contact | steps shortened by CCD "
             "| closest layers' mid-surfaces (m) | solids overlap by | DECT s | RESO s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        closest = row["layers"]
        overlap = ("passes through itself" if closest == 0.0 else
                   f"{max(0.0, 1.0 - closest / thickness) * 100:.0f} % of the thickness")
        lines.append(f"| {row['name']} | {row['surface']}, {row['dmin']:.4g} | {row['rounds']} | "
                     f"{row['total']:.1f} | {row['before'] * 1e3:.1f} ms ({row['ratio_before']:.2f}x) | "
                     f"{row['after'] * 1e3:.1f} ms ({row['ratio_after']:.2f}x) | {row['touching']} | "
                     f"{row['shortened']} | {'-' if closest in (0.0, np.inf) else f'{closest:.4g}'} | "
                     f"{overlap} | {row['dect']:.1f} | {row['reso']:.1f} |")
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
