"""Ripples (thesis 4.1, fig. B2): boundary growth on a thin sheet ripples the edge.

Thin sheet (thickness 1e-4, E = 1e5), growth morphogen held at 1 on the
boundary nodes while t < 1 s, 5 s.  It starts on a coarse 10 x 10 grid and
refines adaptively along the grown rim (edge lengths in [0.01, 0.1], every
0.25 s; skfgrow/demos.py basic_shape, thin path).  The history records
``edge_extrema``: turning points of the height along the rest edge y = -0.5
(:func:`skfgrow.measures.edge_ripples`, 5 % hysteresis) -- many waves --
and ``edge_height``, their height range.

Two equilibrium corrections per step (``equilibrium_iterations=2``; docs/
method.md, "Thin sheets lag behind their growth") keep the sheet near its
grown shape.  At 5 s: 7 turning points along the edge, height / size 0.152,
9360 elements, median director tilt 7.1 deg (3 elements past 60 deg, up to
63); remeshing changed its morphogen by at most +0.42 % in one remesh.
Before flips and collapses kept the morphogen's integral
(``RemeshConfig.keep_integral``, 2026-12-24; docs/method.md, "Morphogen
through remeshing"), the first refinement along the held boundary added
3.8 % to it, and the run had 8 turning points, 0.154, 9302 elements and
none past 60 deg.  Under the thesis's single damped step (``--set
equilibrium_iterations=0``, measured before that change) the lagging sheet
has 11, 0.096, 16391 elements and 13.6 deg.

Run it:  skfgrow run cases/ripples.py --out runs/ripples
Parameters: skfgrow/demos.py (thesis values from original-code-notes.md);
override any of them with ``--set key=value``.
"""
from skfgrow.demos import basic_shape
from skfgrow.measures import edge_ripples


def _edge(scene):
    s = scene.state
    return edge_ripples(s.world[0], s.triangles, scene.origin, line_axis=1, line_value=-0.5,
                        path_axis=0)


def build(**overrides):
    scene = basic_shape("boundary", thin=True, **overrides)
    # edge_height: height range along that edge (the 1e-8 imperfection at t = 0,
    # whose noise the extrema count too)
    scene.probes.update({"edge_extrema": lambda sc: _edge(sc)[0], "edge_height": lambda sc: _edge(sc)[1],
                         "elements": lambda sc: sc.state.n_elements})
    return scene


if __name__ == "__main__":
    from skfgrow.runner import run

    print(run(build(), "runs/ripples")["measures"])
