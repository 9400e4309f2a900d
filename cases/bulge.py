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
40, 0.0212 on 56, 0.0219 on 80, 0.0231 on 112 -- and the final height ratio
(world mid-surface) follows it: 0.204, 0.232, 0.244 (dt 0.01) and 0.260 on
112 squares (dt 0.005), 22 % short on the default grid; on 10 or 14 squares
the sheet hardly rises at all (0.011, 0.005).  The time step matters far
less (0.202 at dt 0.02).  Table and chart: docs/benchmarks.md, "Growth loop"
(benchmarks/growth_speed_accuracy.py).  The run says so before it starts:
the dose on its mesh against the mesh split in four changes by +12.3 %
(skfgrow.dose; docs/method.md, "Does the mesh resolve the source?"), and
names the cure: ``--set diffusion_refinement=2`` runs the diffusion on the
mesh split in four twice (12 800 triangles) and hands each step's absorbed
morphogen to the 800 shell elements by a dose-keeping projection: dose
0.0219, height 0.235 at dt 0.02 (9.7 % short instead of 22.5 %), for 1.6
times the wall time.  The rest is the mechanics mesh's error, and it falls
steadily with the mesh (with the dose resolved: 6.4 % on 20 squares with
r = 3, 3.4 % on 28, 2.1 % on 40, 1.2 % on 56; docs/benchmarks.md, "Refined
diffusion").  The summary measures the mid-surface: the front face of the
bent thick sheet is 3 % wider or narrower than it, depending on whether the
dome popped up or down (which the mesh's seeded imperfection decides), and
its height ratio jumped by several per cent from mesh to mesh.

A source of another kind, not the thesis's: ``--set source_rate=2`` lets the
disk produce 2 units of morphogen per unit area and second for the first
second instead of holding it at 1 (skfgrow.scene.MorphogenSource
``production``).  Its dose is the same on every mesh (0.022574-0.022576 on 20
to 80 squares), close to the hold's converged one, and the height ratio is
0.282 on 20 squares, 0.290 on 28, 0.297 on 40 and 56 and 0.298 on 80: what is
left is the mechanics mesh's error, 5.6 % on the default grid
(docs/method.md, "Does the mesh resolve the source?", production sources).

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
