"""Bulge shape error against wall time: the thesis's held source against a producing one.

    python benchmarks/source_speed_accuracy.py

The bulge (thesis 4.1, dt 0.01 s) on 20 to 56 squares per side, once with the
thesis's hold (the disk r < 0.1 held at 1 for 1 s) and once with the disk
producing 2 per unit area and second for 1 s instead
(``MorphogenSource(production=True)``, ``--set source_rate=2``).  Each is
compared with its own reference: the hold with the growth loop's (112
squares, dt 0.005 s: height ratio :data:`HOLD_REFERENCE`,
benchmarks/growth_speed_accuracy.py, which needs 21 minutes), the production
with an 80-square run made here (its dose is the same on every mesh, so a
finer one only reduces the mechanics' error, within 0.5 % from 40 squares on).
Wall times are medians of ``REPEATS`` runs, every run once per round
(``growth_speed_accuracy.sweep``); writes docs/img/source_speed_accuracy.png and
docs/source_speed_accuracy.md (merged into docs/benchmarks.md).  About 30
minutes on 2 cores.
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from growth_speed_accuracy import bulge, same_height, save_chart, sweep   # noqa: E402

MESHES = (20, 28, 40, 56)
DT = 0.01
RATE = 2.0
REPEATS = 3
#: the growth loop's reference height ratio for the hold (112 squares, dt 0.005 s;
#: docs/growth_speed_accuracy.md)
HOLD_REFERENCE = 0.2605
PRODUCTION_REFERENCE_N = 80


def main():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = (("hold", {}), ("production", {"source_rate": RATE}))
    plan = [(n, kind, extra) for n in MESHES for kind, extra in kinds]
    rows = sweep([dict(n=n, dt=DT, **extra) for n, _, extra in plan], REPEATS)
    for (n, kind, _), r in zip(plan, rows):
        r["kind"] = kind
        print(kind, n, f"{r['wall']:.1f} s", f"height {r['height']:.4f}", f"dose {r['dose']:.5f}",
              flush=True)
    ref = bulge(PRODUCTION_REFERENCE_N, DT, repeats=1, source_rate=RATE)
    print("production reference", PRODUCTION_REFERENCE_N, f"{ref['wall']:.1f} s",
          f"height {ref['height']:.4f}", flush=True)
    reference = {"hold": HOLD_REFERENCE, "production": ref["height"]}
    for r in rows:
        r["error"] = abs(r["height"] / reference[r["kind"]] - 1.0)

    fig, ax = plt.subplots(figsize=(6, 4))
    for kind, marker in (("hold", "o"), ("production", "s")):
        pts = [r for r in rows if r["kind"] == kind]
        ax.loglog([r["wall"] for r in pts], [r["error"] for r in pts], marker=marker, label=kind)
        for r in pts:
            ax.annotate(str(r["n"]), (r["wall"], r["error"]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
    save_chart(fig, ax, "bulge: held source against producing source (labels: squares per side)",
               "source_speed_accuracy.png", REPEATS)

    lines = ["## Sources: bulge shape error against wall time, hold against production", "",
             "![source speed vs accuracy](img/source_speed_accuracy.png)", "",
             f"The bulge (thesis 4.1, dt = {DT} s) with the thesis's hold (the disk r < 0.1 held at 1 "
             f"for 1 s) and with the disk producing {RATE:g} per unit area and second for 1 s "
             "(`MorphogenSource(production=True)`, `--set source_rate=2`; docs/method.md, "
             "\"Production sources\").  Each against its own reference: the hold against the growth "
             f"loop's 112-square, dt 0.005 run (height ratio {HOLD_REFERENCE}, table above), the "
             f"production against {PRODUCTION_REFERENCE_N} squares ({ref['height']:.4f}, "
             f"{ref['wall']:.0f} s, made in this run).  Walls are medians of {REPEATS} runs in one process "
             "on a shared 2-core machine, every run once per round (" + same_height(rows) + ").  The hold's error is "
             "mostly its dose, which depends on the mesh; the production's dose does not, so what is "
             "left is the mechanics mesh's error.  The 80-square reference is itself a few tenths "
             "of a per cent from converged, so production errors below about 0.5 % are not "
             "resolved.  Growth dose: the morphogen absorbed over the run on template areas (the "
             "growth loop's measure); a production's grows with the sheet's current area, so it "
             "moves by about 1 % with the buckled shape.", "",
             "| source | squares/side | elements | growth dose | wall [s] | height ratio | height error |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['kind']} | {r['n']} | {r['elements']} | {r['dose']:.5f} | {r['wall']:.1f} "
                     f"| {r['height']:.4f} | {r['error']:.3g} |")
    lines.append(f"| production (reference) | {PRODUCTION_REFERENCE_N} | {ref['elements']} | "
                 f"{ref['dose']:.5f} | {ref['wall']:.1f} | {ref['height']:.4f} | 0 |")
    (ROOT / "docs" / "source_speed_accuracy.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
