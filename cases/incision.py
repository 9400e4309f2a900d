"""Tissue incision and residual stress (thesis 4.7, fig. 4.7): a grown cylinder is cut, and relaxes.

An open cylinder (radius 1, height 5, thickness 0.1, E = 1e5) grows on two
vertical stripes (|x| < 0.31) for 10 s; the stripes, longer and wider than
the wall that holds them, bend the cylinder and store residual stress.  At 10 s it is cut
vertically in half through both stripes (plane x = 0) and relaxes for 10 s;
at 20 s the left half is cut horizontally at mid-height and relaxes for
another 10 s.  Growth stops at the first cut (all morphogen held at zero),
so what changes afterwards is the release of residual stress.
``summary.json["history"]`` records the area-weighted mean residual stress
at every frame (``residual_stress_mean``, Pa).

Measured on the default run (32 x 32 squares, 2048 elements; history on this
page, 2026-12-25): area-weighted mean residual stress 8.6 kPa when grown
(t = 10 s), 6.6 kPa after the first cut and 10 s of relaxation (-23 %),
6.2 kPa after the second (-6 %); the median drops from 6.2 to 4.2 (-31 %)
and 3.6 kPa (-14 %).  What stays is the stress of the stripes themselves,
still held by the wall on one side.  On 48 x 48 squares the grown median is
6.4 kPa (+3 %), and 2 s after the first cut it has dropped by 31 % (32 x 32:
26 %).  The stress is the element's own (plane stress, the stress the plastic
forces integrate); the frames before 2026-12-25 wrote a 3-D law's, about 1.5
times as high here (12.8 kPa grown), with relative drops within 5 points of
these.
Element by element the stress alternates by about 23 % (median) between the
two triangles of a square (the picture's checkerboard): the usual
oscillation of constant-strain triangles under incompatible growth; the
averages above do not depend on it.

Its stripes' source is under-resolved on 32 x 32 squares (the dose check:
-15.2 % on one refinement, -7.3 % on the next; the check's budget stops it
there without naming a level): with the diffusion refined twice
(``--set diffusion_refinement=2``, the shell's 2048 elements kept; a cut
carries the refined field) the grown mean residual stress at 10 s is 7.0
kPa instead of 8.6 (-18 %; 204 s instead of 126 for the growth phase), so
the absolute stresses here are about a fifth too high; the relative drops
after the cuts are what the case shows.

The cut itself (:mod:`skfgrow.incision`) is verified on the opening-angle
experiment (tests/test_incision.py): a ring grown to want curvature 0.7
instead of 1 keeps its radius and its stress while closed; cut open, it
takes curvature 0.7 within 1 % and sheds >= 95 % of its residual strain.

Run it:  skfgrow run cases/incision.py --out runs/incision
Figure (4 panels, coloured by residual stress):  python cases/incision.py runs/incision
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override with ``--set key=value``, e.g. ``--set grow_time=5 --set relax_time=5``.
"""
import sys
from pathlib import Path

import numpy as np

from skfgrow.demos import incision

TITLES = ("A: start", "B: grown", "C: cut in half, relaxed", "D: left half cut, relaxed")


def build(**overrides):
    return incision(**overrides)


def render_figure(run_dir, path, times=None):
    """Four panels from the frame series: start, grown, after each cut and relaxation.

    Coloured by the residual stress magnitude (Pa, one colour range for all);
    panel D shows the left half (template x < 0), as in the thesis.
    """
    from skfgrow.render import render_frame_panels
    return render_frame_panels(run_dir, path, TITLES, times=times, scalars="residual_stress",
                               keep=lambda k, template, tri: (template[tri].mean(axis=1)[:, 0] < 0)
                               if k == 3 else np.ones(len(tri), bool),
                               panel_size=(420, 560), scalar_name="residual stress (Pa)")


if __name__ == "__main__":
    from skfgrow.runner import run
    out = sys.argv[1] if len(sys.argv) > 1 else "runs/incision"
    summary = run(build(), out)
    root = Path(__file__).resolve().parents[1]
    render_figure(out, root / "docs" / "img" / "cases" / "incision.png")
    for row in summary["history"]:
        print(f"t = {row['time']:5.1f} s  mean residual stress {row['residual_stress_mean']:.4g} Pa")
