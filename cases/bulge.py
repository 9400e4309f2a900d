"""Bulge (thesis 4.1, fig. A1): morphogen in the centre of a thick sheet grows a dome.

Checked against an independent oracle (docs/verification.md section 9): the
first buckling mode of a plate under the growth this run absorbs is a dome
(positive Gaussian curvature in the centre), and the sheet rises (height >
10 % of the thickness) when the grown disk's peak growth is 0.348 with the
thesis's damped step, 0.296 with four equilibrium corrections per step --
between the buckling growth of a Mindlin plate (0.291, with transverse shear)
and of a Kirchhoff plate (0.343, without).

Not mesh-converged at the thesis's 20 x 20 grid, because its source is not:
the vertices held inside r < 0.1 release a growth dose (absorbed morphogen
over the sheet) that depends on the grid -- 0.0178 on 20 squares, 0.0199 on
40, 0.0212 on 56, 0.0219 on 80, 0.0231 on 112 -- and the final height follows
it: 0.199, 0.226, 0.251 (dt 0.01), 0.258 and 0.268 (dt 0.005), 26 % short on
the default grid; on 10 or 14 squares the sheet hardly rises at all (0.011,
0.005).  The time step matters far less (0.197 at dt 0.02).  Table and chart:
docs/benchmarks.md, "Growth loop" (benchmarks/growth_speed_accuracy.py).  The
run says so before it starts: the dose on its mesh against the mesh split in
four changes by +12.3 % (skfgrow.dose; docs/method.md, "Does the mesh resolve
the source?"), and names the cure: ``--set diffusion_refinement=2`` runs the
diffusion on the mesh split in four twice (12 800 triangles) and hands each
step's absorbed morphogen to the 800 shell elements by a dose-keeping
projection: dose 0.0219, height 0.230 at dt 0.02 (14 % short instead of
26 %, the rest is the mechanics mesh's error), for about twice the wall time.
That error is irregular on coarse grids (with the dose resolved: 3.5 % on 28
squares, 7.3 % on 40, 1.3 % on 56), and most of it is the ratio's
denominator: grown from a prescribed smooth field the dome itself converges
steadily (6.5 / 3.1 / 1.1 / 0.5 % below the 80-square one on 20 / 28 / 40 /
56 squares) while the front face's width is 0.967 on 28, 56 and 80 squares
but 1.027 on 20 and 40, where the dome popped up instead of down, so the
front face's height ratio is 9.4 / 1.8 / 6.9 / 0.4 % off (docs/benchmarks.md,
"Refined diffusion", "The mechanics alone").  The summary measures the
mid-surface, which does not depend on the direction (width 0.996 on all).

Run it:  skfgrow run cases/bulge.py --out runs/bulge
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import basic_shape


def build(**overrides):
    return basic_shape("centre", thin=False, **overrides)


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/bulge")["measures"])
