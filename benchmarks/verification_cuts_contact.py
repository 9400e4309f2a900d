"""Verification of incisions and contact: docs/verification_cuts_contact.md.

    python benchmarks/verification_cuts_contact.py    (then python benchmarks/verification.py)

1. The opening-angle ring (Fung 1990): a closed ring (R = 1, R/t = 50) whose
   circumferential bend growth asks for curvature 0.7 is cut along one
   generator; the cut ring's curvature against the analytic 0.7 and the
   residual strain it keeps, over three ring resolutions.
2. Contact: the scenes of tests/test_collisions.py with their oracles
   (plane geometry of the faceted sphere, exact intersection test).
3. Equilibrium corrections in contact: the grown square of
   tests/test_embedding.py next to a wall, against its stress-free scaling.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from skfgrow import LinearElastic, Shell, mesh                  # noqa: E402
from skfgrow.embedding import add_growth, rest_geometry          # noqa: E402
from skfgrow.growth import Species, bend_curvature, growth_frames, plastic_increment  # noqa: E402
from skfgrow.scene import Incision, Scene, SceneConfig           # noqa: E402

R, T, KAPPA = 1.0, 0.02, -0.3


def ring(n_around, cut):
    p, t = mesh.open_cylinder(R, 0.2, n_around, 2)
    species = [Species("b", 0.0, growth="PER", subtype="bend")]
    cuts = [Incision(2.0, (0, 0, 0), (0, 1, 0), box=((0, -2, -1), (2, 2, 1)))] if cut else []
    scene = Scene(Shell.from_surface(p, t, T), LinearElastic(1e5, 0.33, density=1.0), species,
                  polarity=(0, 0, 1), config=SceneConfig(dt=0.1, end_time=30.0), incisions=cuts)
    s = scene.state
    rg = rest_geometry(s.rest, s.triangles)
    g = KAPPA / bend_curvature(1.0, T)[1]
    s.target = add_growth(rg, s.target, plastic_increment(np.full((len(p), 1), g), t, species,
                                                          growth_frames(rg.M, (0, 0, 1))))
    for _ in range(20):
        scene.step()
    before = np.abs(scene.residual_strain()).max()
    for _ in range(280):
        scene.step()
    mid = 0.5 * (scene.state.rest[0] + scene.state.rest[1])
    c = mid - mid.mean(0)
    xy = c @ np.linalg.svd(c, full_matrices=False)[2][:2].T
    a, b, k = np.linalg.lstsq(np.c_[xy, np.ones(len(xy))], -(xy ** 2).sum(1), rcond=None)[0]
    curvature = 1.0 / np.sqrt(a * a / 4 + b * b / 4 - k)
    return curvature, before, np.abs(scene.residual_strain()).max(), g


def main():
    lines = ["Computed by `python benchmarks/verification_cuts_contact.py`; the same checks are "
             "asserted in tests/test_incision.py and tests/test_collisions.py.", "",
             "### Opening-angle ring (incision)", "",
             f"Closed ring R = {R:g}, R/t = {R / T:g}, circumferential bend growth asking for "
             f"curvature 1/R + κ_g = {1 / R + KAPPA:g} (κ_g from the growth profile and the "
             "element's quadrature); cut along one generator at t = 2 s, 28 s of relaxation. "
             "Test: curvature within 1 % at 48 segments, residual strain ≤ 5 % of the closed ring's; "
             "uncut (negative control) the curvature stays 1/R within 1e-3.", "",
             "| segments | curvature after the cut | error vs 0.7 | max residual strain closed "
             "| after the cut | ratio |", "|---|---|---|---|---|---|"]
    for n in (24, 48, 96):
        kappa, before, after, g = ring(n, True)
        lines.append(f"| {n} | {kappa:.5f} | {abs(kappa / (1 / R + KAPPA) - 1):.1e} | {before:.3e} "
                     f"| {after:.2e} | {after / before:.3f} |")
    uncut, before, after, g = ring(48, False)
    lines += ["", f"Uncut, 48 segments: curvature {uncut:.5f}, residual strain {after:.3e} "
              f"(growth amplitude g = {g:.3e}).  What the cut ring keeps is transverse shear of the "
              "faceted ring: it halves with the element size.", ""]
    import test_collisions as tc
    scene, sphere = tc._confined()
    worst = np.inf
    for _ in range(500):
        scene.step()
        mid = 0.5 * (scene.state.rest[0] + scene.state.rest[1])
        worst = min(worst, tc._inset(mid, sphere).min())
    free, _ = tc._confined(collisions=False)
    for _ in range(500):
        free.step()
    mid_free = 0.5 * (free.state.rest[0] + free.state.rest[1])
    lines += ["### Contact", "",
              "| scene | oracle | with contact | without contact (negative control) |",
              "|---|---|---|---|",
              f"| disk (r 0.5, t 0.02) grown 50 % inside a faceted sphere r 0.6 | distance to the facet "
              f"planes ≥ min_distance = {scene._contact.dmin:g} at every step | smallest "
              f"{worst:.5f} | {tc._inset(mid_free, sphere).min():.3f} (outside) |"]
    from skfgrow.collisions import CollisionConfig, Contact
    from skfgrow.demos import curling_sheet
    for collisions in (True, False):
        extra = {"collisions": CollisionConfig()} if collisions else {}
        sc = curling_sheet(n=10, gain=0.3, dt=0.02, end_time=15.0, **extra)
        probe = Contact(sc.state.triangles, sc.state.n_nodes, CollisionConfig(), sc.thickness)
        crossed, closest = False, np.inf
        for k in range(750):
            sc.step()
            if k % 10 == 9:
                m = 0.5 * (sc.state.rest[0] + sc.state.rest[1])
                crossed |= probe.has_intersections(m)
                closest = min(closest, probe.minimum_distance(m))
        if collisions:
            with_text = f"no intersection, closest layers {closest:.5f}"
        else:
            without_text = "intersects itself" if crossed else "no intersection"
    tri = np.array([[0, 1, 2]])
    speck = np.array([[0.25, 0.25, 0.05], [0.251, 0.25, 0.05], [0.25, 0.251, 0.05]])
    c = Contact(tri, 3, CollisionConfig(min_distance=0.01, obstacles=((speck, tri),)), 0.01)
    mid0 = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    stops = [c.safe_fraction(mid0, mid0 + [0, 0, d]) * d for d in (0.1, 10.0, 100.0)]
    missed = all(not c.has_intersections(mid0 + [0, 0, d]) for d in (0.1, 10.0, 100.0))
    lines[-1:] = lines[-1:] + [
        f"| curling sheet (10 x 10, t 0.01) rolling two turns | exact intersection test every 10 "
        f"steps; layers ≥ 0.01 | {with_text} | {without_text} |",
        "| triangle passing through a 1 mm speck 0.05 above it, in one step of 0.1 / 10 / 100 | "
        "continuous test stops it ≥ 0.01 short (at ≤ 0.04) | stopped at "
        + " / ".join(f"{v:.4f}" for v in stops)
        + f" | end-state intersection test: {'misses it' if missed else 'sees it'} |", ""]
    lines += thick_sheets(tc)
    lines += corrections_at_a_wall()
    (ROOT / "docs" / "verification_cuts_contact.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


def thick_sheets(tc):
    """Contact on the front/back faces against the mid-surface at the capped distance."""
    rows = {}
    for surface in ("auto", "mid"):
        scene, sphere = tc._confined(thickness=0.06, surface=surface, dt=0.02)
        worst = np.inf
        for _ in range(250):
            scene.step()
            worst = min(worst, tc._inset(scene.state.rest.reshape(-1, 3), sphere).min())
        sc, closest, cross, _ = tc._thick_roll(surface)
        rows[surface] = (scene.contact_surface, scene.contact_distance, worst,
                         sc.contact_surface, sc.contact_distance, closest, cross)
    out = ["### Thick sheets: contact on the faces", "",
           "Where the thickness exceeds what a mid-surface barrier may use (0.2 of the smallest "
           "triangle altitude), the default contact acts on the front and back faces; the row "
           "below it is the mid-surface at the capped distance (negative control).  Oracles: a "
           "linear wedge is the convex hull of its six nodes, so the solid is inside the convex "
           "sphere iff every node is; two rolled layers whose mid-surfaces are closer than the "
           "thickness overlap as solids, and the exact intersection test of the faces sees it.", "",
           "| contact | disk t 0.06 in the sphere (216 elements): surface, distance | smallest node "
           "distance to the facets | curling sheet 16 x 16, t 0.02: surface, distance | closest "
           "layers' mid-surfaces | solids intersect |", "|---|---|---|---|---|---|"]
    for label, key in (("default (auto)", "auto"), ("mid-surface at the cap", "mid")):
        s1, d1, w, s2, d2, c, x = rows[key]
        out.append(f"| {label} | {s1}, {d1:.4g} | {w:.4f} | {s2}, {d2:.4g} | {c:.4f} | "
                   f"{'yes' if x else 'no'} |")
    return out + [""]


def corrections_at_a_wall():
    """Equilibrium corrections in contact against the scaling of a free grown square."""
    import test_embedding as te
    from skfgrow.collisions import CollisionConfig, Contact
    from skfgrow.embedding import EmbeddingSolver, residual_energy
    wall, dmin = 0.52, 0.005
    t, rest, target = te._grown_square()
    mat = LinearElastic(1e5, 0.3, density=100.0)
    n = rest.shape[1]
    rows = []
    for contact in (False, True):
        for k in (1, 3, 10, 30):
            c = (Contact(t, n, CollisionConfig(min_distance=dmin, obstacles=(te._wall_at(wall),)), 0.05,
                         reference=rest) if contact else None)
            es = EmbeddingSolver(t, n, mat)
            new, _, _ = es.step(rest, np.zeros_like(rest), target, 0.01, iterations=k, contact=c)
            err, scale = te._similarity_residual(rest.mean(axis=0), new.mean(axis=0))
            gap = wall - new.mean(axis=0)[:, 0].max()
            energy = residual_energy(rest_geometry(new, t), target, mat)
            rows.append(f"| {'yes' if contact else 'no'} | {k} | {scale:.10f} | {err:.1e} | {energy:.1e} "
                        f"| {gap:+.6f} | {es.cut_corrections} |")
    return ["### Equilibrium corrections in contact", "",
            "An irregular free square (6 x 6, t 0.05, E 1e5) with a target of 5 % isotropic in-plane "
            f"growth, its edge 0.02 from a wall (x = {wall:g}); mid-surface contact, min_distance "
            f"{dmin:g}, activation {dmin / 2:g}; one step of 0.01 s with k corrections.  Oracle: "
            "the only stress-free shape of a free sheet is the scaling by 1.05 up to a rigid motion, "
            "and a barrier force on a free body has nothing to balance it, so the equilibrium is "
            f"the scaling moved off the wall to the edge of the barrier's zone, gap {1.5 * dmin:g}.  "
            "Scale and residual: best similarity of the mid-surfaces (residual relative to the "
            "size).  Test (tests/test_embedding.py): with contact and 30 corrections scale and "
            "residual to 1e-10, gap within 1e-4 of 0.0075, residual energy <= 1e-20 J; without, "
            "through the wall.", "",
            "| contact | corrections | scale | similarity residual | residual energy (J) | gap to the "
            "wall (m) | corrections cut by the CCD |", "|---|---|---|---|---|---|---|", *rows, ""]


if __name__ == "__main__":
    main()
