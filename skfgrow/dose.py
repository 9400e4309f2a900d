"""Does the mesh resolve the morphogen dose its sources release?

A source holds its vertices at a fixed concentration; what leaves them is the
diffusive flux across the rim of the held set, and the growth a run makes is
driven by the dose of morphogen absorbed (``sum_i A_i absorbed_i`` over the
vertices, concentration x area).  Where the diffusion front that forms
during the hold window, about ``sqrt(D t)`` wide, is narrower than the
elements at the rim, P1 elements cannot represent it and the dose depends on
the mesh -- by much more than the shape measures' other errors.  Measured on
the bulge (thesis 4.1: D = 1e-3, held 1 s, 20 x 20 squares, sqrt(D t) = 0.032
against edges of 0.05): the run's absorbed dose is 0.0178 on 20 squares,
0.0219 on 80 and 0.0231 on 112, and the final height ratio (mid-surface)
0.204 on 20 and 0.260 on 112 (docs/benchmarks.md, "Growth loop"); the
diffusion alone releases 0.0173 on 20, 0.0211 on 80, 0.0223 on 112 and
0.0222 on 160.

:func:`check_source_dose` measures it without running the mechanics: it
repeats the run's diffusion and absorption alone on the fixed initial
surface, once on the run's mesh and once on the mesh with every triangle
split in four (:func:`skfgrow.mesh.refine_uniform`), and reports the relative
change of the dose.  On the refined mesh a source with a ``region``
(:class:`skfgrow.scene.MorphogenSource`) holds that shape sampled on the new
vertices, so the check sees both errors of a coarse mesh: the front it cannot
resolve and the held set that is a coarse sample of the shape (on the bulge's
20 squares ``r < 0.1`` holds 11 vertices); a source without one holds its
vertices as a remesh carries them (a midpoint is held where both ends are),
and the check sees the front's error only (of the opposite sign on the bulge:
-13.9 % against +12.3 % with the region).  A change above
:data:`DOSE_TOLERANCE` means the grown shape depends on the mesh; the runner
records the report in ``summary.json["source_dose"]`` and adds a warning.

The check also reports how much of each dose the held vertices absorb
themselves.  Where that is most of it (above :data:`HELD_SHARE`) the dose is
their lumped area times what they absorb: a source that holds a line or a flag
of vertices (the ripple cascade's edge; the ablation's runs A and B, D = 1e-5:
99.75 % on the held vertices, doses 0.0561, 0.0282, 0.0145, 0.0081 over 0-3
refinements) loses half its held area with every split, so no refinement
converges its dose, the check stops after one split and the warning says to
hold an area of finite width instead.

A production source (``MorphogenSource(production=True)``) releases its rate
times its region's area whatever the mesh, so its dose changes only by the
region's sampling (the bulge's disk producing: -0.008 % on one refinement,
tests/test_production.py); the check runs it like a hold, and the warnings
name it as the remedy that needs no finer mesh.
"""

from __future__ import annotations

import time as _time
from dataclasses import replace

import numpy as np

from .diffusion import Diffusion
from .growth import absorb
from .mesh import carry_flag, edges, uniform_prolongation
from .scene import MAX_DIFFUSION_REFINEMENT, diffusion_sources, region_mask

__all__ = ["DOSE_TOLERANCE", "CHECK_BUDGET", "HELD_SHARE", "source_dose", "check_source_dose", "dose_warnings"]

#: relative change of a species' dose under one uniform refinement above
#: which the run is reported as under-resolved [-].  The bulge's height moves
#: by about 1.3 times its dose (docs/benchmarks.md), so 5 % of dose is ~6 % of shape.
DOSE_TOLERANCE = 0.05


#: work the check may do, in refined elements x steps; above it the check takes
#: steps of k dt (k the smallest integer that fits), each absorbing what k of the
#: run's steps absorb.  Measured here ~5e-8 s per element-step (the thesis's
#: meshes: 0.08-1.3 s, all under the budget), so about 10 s at the budget.  On the
#: bulge the change on one refinement moves from +12.3 % at k = 1 to +12.0 % at
#: k = 10 (tests/test_dose.py): the error is the mesh's, not the step's.
CHECK_BUDGET = 2e8


#: share of a dose absorbed on the held vertices themselves above which a
#: change under refinement is put down to the held set's area, not to the front
HELD_SHARE = 0.5


def source_dose(points, triangles, species, sources, dt, n_steps, *, substeps=1,
                mass="barycentric", solver="auto", held_part=False):
    """Dose each species has absorbed after ``n_steps`` steps of diffusion and absorption.

    The same sequence as :meth:`skfgrow.scene.Scene.step` (diffuse in
    ``substeps`` backward Euler steps of ``dt / substeps``, then absorb), from
    zero concentration at ``t = 0``, on a fixed surface.

    Parameters
    ----------
    points : (n, 3) float, triangles : (m, 3) int -- the surface (length units).
    species : k :class:`skfgrow.growth.Species` whose ``absorption`` is the
        fraction converted **per step of dt** (a scene's ``step_species``).
    sources : :class:`skfgrow.diffusion.Source` list on this mesh.
    dt : step [s]; n_steps : number of steps.

    held_part : also return the part of the dose absorbed on vertices held at
        the time of absorption.

    Returns
    -------
    (k,) float : ``sum_i A_i absorbed_i`` [concentration x area], ``A`` the
        diffusion's lumped mass of kind ``mass``; with ``held_part`` a pair
        ``(dose, dose on held vertices)``.
    """
    p = np.asarray(points, dtype=float)
    h = float(dt) / int(substeps)
    diffusion = Diffusion(p, triangles, [sp.diffusion for sp in species], h, sources,
                          solver=solver, mass=mass)
    u = np.zeros((len(p), len(species)))
    absorbed = np.zeros_like(u)
    on_held = np.zeros_like(u)
    t = 0.0
    for k in range(int(n_steps)):
        for j in range(int(substeps)):
            # times as the scene accumulates them (k dt + j h), so the window
            # tests of Source.active see the same numbers
            u = diffusion.step(u, t + j * h)
        held = diffusion.held(t + (int(substeps) - 1) * h + h)[0] if held_part else None
        t += float(dt)
        u, a = absorb(u, species)
        absorbed += a
        if held_part:
            on_held += np.where(held, a, 0.0)
    if held_part:
        return diffusion.mass @ absorbed, diffusion.mass @ on_held
    return diffusion.mass @ absorbed


def check_source_dose(scene, end_time=None, *, tolerance=DOSE_TOLERANCE, budget=CHECK_BUDGET) -> dict:
    """Dose of every held or produced species on the scene's mesh and on its uniform refinement.

    Parameters
    ----------
    scene : :class:`skfgrow.scene.Scene`, before its first step (its initial
        rest front surface and held sets are used).
    end_time : simulated time [s] the dose is summed to; default the scene's
        ``config.end_time``.
    tolerance : relative change above which ``under_resolved`` is True.
    budget : refined elements x steps the check may take (:data:`CHECK_BUDGET`).

    Returns
    -------
    dict (JSON values): ``checked`` False with a ``reason`` where the check does
    not apply (no source, or a remeshed run: there the remesher's sizing sets
    the resolution); else ``steps`` (the run's), ``step_factor`` k and
    ``check_dt`` (the check's steps: k dt), ``elements`` (the shell's),
    ``diffusion_refinement`` (the scene's) and ``diffusion_elements`` (the
    triangles the run diffuses on), ``elements_refined`` (those split in four),
    ``suggested_refinement`` (the smallest ``SceneConfig.diffusion_refinement``,
    at least the scene's, whose own refinement changes no dose by more than
    ``tolerance``: the check refines on while under-resolved and within the
    budget; None if it found none),
    ``stopped_by_held_share`` (the species whose held vertices absorb more
    than :data:`HELD_SHARE` of their dose on the refined mesh while that dose
    changes by more than ``tolerance``: for them refinement would shrink the
    held set rather than resolve the front, so the check refines no further;
    empty if none),
    ``rim_edge_length`` (mean length of the edges joining held to free
    vertices of a source that holds a value other than 0 [m]; None if there
    are none), ``wall_s``, ``tolerance`` and per held species
    ``{"dose", "dose_refined", "relative_change", "doses_by_refinement",
    "diffusion_length", "under_resolved"}``; ``relative_change = dose_refined /
    dose - 1`` (None where the dose is 0, a species held at 0);
    ``doses_by_refinement`` maps each refinement level checked (as a string)
    to its dose; ``held_share`` (``held_share_refined``) is the part of the dose
    (of the refined mesh's) absorbed on vertices while they are held (None
    where the dose is 0): near 1 the dose is the held vertices' lumped area
    times what they absorb, set by how many vertices the source holds rather
    than by the diffusion;
    ``diffusion_length = sqrt(D * hold time)`` [m], the hold time being the
    longest window inside the run of a source holding (or producing) the
    species at a value other than 0 (a hold at 0, a sink, releases nothing).
    """
    cfg = scene.config
    if int(scene.state.step) != 0:
        raise ValueError(f"check_source_dose needs the scene before its first step, got one at step "
                         f"{int(scene.state.step)} (its rest surface has grown)")
    if cfg.remesh is not None:
        return {"checked": False, "reason": "the mesh is remeshed during the run (its sizing, not "
                "the initial mesh, sets the resolution at the sources)"}
    s = scene.state
    dt = float(cfg.dt)
    t_end = float(cfg.end_time if end_time is None else end_time)
    n_steps = int(round(t_end / dt))
    within = [t0 < t_end for _, t0, _ in scene.source_specs]
    windows = [spec for spec, w in zip(scene.source_specs, within) if w]
    masks = [m for m, w in zip(s.sources, within) if w]
    regions = [r for r, w in zip(scene.source_regions, within) if w]
    producing = [p for p, w in zip(scene.source_production, within) if w]
    held = np.zeros(len(scene.species), bool)      # species a source holds or produces
    for (vals, _, _), mask, prod in zip(windows, masks, producing):
        held |= ~np.isnan(vals) & ((np.nan_to_num(vals) > 0) if prod else bool(mask.any()))
    if not held.any() or n_steps == 0:
        return {"checked": False, "reason": "no source holds or produces a species during the run"}
    started = _time.perf_counter()
    # the mesh the run diffuses on: the shell's, or its refinement (diffusion_refinement)
    p, t, template, masks_d = scene.diffusion_mesh()
    masks_d = [m for m, w in zip(masks_d, within) if w]
    k = max(1, int(np.ceil(4 * len(t) * n_steps / float(budget))))
    species = [replace(sp, absorption=1.0 - (1.0 - sp.absorption) ** k) for sp in scene.step_species]
    steps = max(1, int(round(n_steps / k)))
    common = dict(substeps=cfg.diffusion_substeps, mass=cfg.diffusion_mass, solver=cfg.solver)
    level = int(cfg.diffusion_refinement)

    def refined(p, t, template, masks):
        P, fine_t = uniform_prolongation(t, len(p), 1)
        fine_template = P @ template
        # a source with a region holds that shape on the refined mesh too; one without
        # holds its vertices' flag as a remesh would carry it
        fine_masks = [carry_flag(P, m) if region is None else region_mask(region, fine_template)
                      for m, region in zip(masks, regions)]
        return P @ p, fine_t, fine_template, fine_masks

    def dose_on(p, t, template, masks, held_part=False):
        sources = diffusion_sources(masks, windows, producing, regions, template, t)
        return source_dose(p, t, species, sources, k * dt, steps, held_part=held_part, **common)

    dose, dose_held = dose_on(p, t, template, masks_d, held_part=True)
    finer = refined(p, t, template, masks_d)
    dose_fine, dose_fine_held = dose_on(*finer, held_part=True)
    # where under-resolved: refine on while the budget allows, to name the
    # diffusion_refinement whose next refinement changes the dose by <= tolerance
    doses = [dose, dose_fine]
    changes = [_change(dose, dose_fine)]
    suggested = level if _within(changes[-1], tolerance) else None
    # where the held vertices themselves absorb most of a dose that moves, the
    # dose follows the held set's lumped area, which a finer mesh shrinks for a
    # line or a flag of vertices: refining on would not find a resolving level
    held_bound = [j for j, c in enumerate(changes[0]) if c is not None and abs(c) > tolerance
                  and dose_fine[j] != 0 and dose_fine_held[j] / dose_fine[j] > HELD_SHARE]
    while (suggested is None and not held_bound and level + len(doses) - 1 <= MAX_DIFFUSION_REFINEMENT
           and 4 * len(finer[1]) * steps <= budget):
        finer = refined(*finer)
        doses.append(dose_on(*finer))
        changes.append(_change(doses[-2], doses[-1]))
        if _within(changes[-1], tolerance):
            suggested = level + len(doses) - 2
    # the rim: edges of the run's diffusion mesh across which a source that
    # releases something (a value other than 0) changes from held to free
    e = edges(t)[0]
    releasing = [m for m, (v, _, _), prod in zip(masks_d, windows, producing)
                 if not prod and np.any(np.nan_to_num(v) != 0)]
    mixed = np.zeros(len(e), bool)
    for m in releasing:
        mixed |= m[e[:, 0]] != m[e[:, 1]]
    rim = e[mixed]
    rim_length = float(np.mean(np.linalg.norm(p[rim[:, 0]] - p[rim[:, 1]], axis=1))) if len(rim) else None
    out = {"checked": True, "steps": n_steps, "step_factor": k, "check_dt": k * dt,
           "elements": int(len(s.triangles)), "diffusion_refinement": level,
           "diffusion_elements": int(len(t)), "elements_refined": int(4 * len(t)),
           "rim_edge_length": rim_length, "tolerance": float(tolerance),
           "suggested_refinement": suggested,
           "stopped_by_held_share": [scene.species[j].name for j in held_bound], "species": {}}
    for j in np.flatnonzero(held):
        hold = max((min(t1, t_end) - t0 for vals, t0, t1 in windows
                    if not np.isnan(vals[j]) and vals[j] != 0), default=0.0)
        # a species held at 0 (a sink) has no dose to compare: None, never flagged
        change = changes[0][j]
        out["species"][scene.species[j].name] = {
            "dose": float(dose[j]), "dose_refined": float(dose_fine[j]), "relative_change": change,
            "doses_by_refinement": {str(level + i): float(d[j]) for i, d in enumerate(doses)},
            "held_share": float(dose_held[j] / dose[j]) if dose[j] != 0 else None,
            "held_share_refined": float(dose_fine_held[j] / dose_fine[j]) if dose_fine[j] != 0 else None,
            "diffusion_length": float(np.sqrt(species[j].diffusion * hold)),
            "under_resolved": change is not None and abs(change) > tolerance}
    out["wall_s"] = _time.perf_counter() - started
    return out


def _change(coarse, fine):
    """Relative change ``fine / coarse - 1`` per species (None where ``coarse`` is 0)."""
    return [float(f / c - 1.0) if c != 0 else None for c, f in zip(coarse, fine)]


def _within(changes, tolerance) -> bool:
    return all(c is None or abs(c) <= tolerance for c in changes)


#: the remedy that needs no finer mesh: a region that produces rather than holds
PRODUCTION_REMEDY = ("or model the source as a region that produces morphogen at a rate instead "
                     "of holding a concentration (MorphogenSource(production=True) with a region; "
                     "the basic shapes: --set source_rate=R), a different source whose dose does "
                     "not depend on the mesh")


def _remedy(report, name) -> str:
    level = report.get("suggested_refinement")
    if level is None:
        return f"refine it near the source, {PRODUCTION_REMEDY}"
    doses = report["species"][name]["doses_by_refinement"]
    change = doses[str(level + 1)] / doses[str(level)] - 1.0
    return (f"run the diffusion on a finer mesh, --set diffusion_refinement={level} "
            f"(SceneConfig.diffusion_refinement; one more refinement changes the dose by "
            f"{100 * change:+.1f} % there), refine the mesh near the source, {PRODUCTION_REMEDY}")


def dose_warnings(report: dict) -> list:
    """Plain-language warnings from a :func:`check_source_dose` report (empty when all is well)."""
    if not report.get("checked"):
        return []
    out = []
    for name, r in report["species"].items():
        if not r["under_resolved"]:
            continue
        share = r.get("held_share")
        if share is not None and share > HELD_SHARE:
            # the held vertices absorb the dose themselves: it follows their lumped
            # area, which refinement shrinks where the source holds vertices (a line,
            # a flag) rather than an area; refining near it moves the dose, never settles it
            out.append(f"under-resolved source: the dose of morphogen {name!r} changes by "
                       f"{100 * r['relative_change']:+.1f} % when every triangle is split in four (more "
                       f"than {100 * report['tolerance']:.0f} %), and {100 * share:.1f} % of it is absorbed "
                       f"on the held vertices themselves ({100 * r['held_share_refined']:.1f} % after the "
                       f"split), so it follows the lumped area of the vertices the source holds, not the "
                       f"diffusion: the grown shape depends on the mesh, and refining near the source "
                       f"shrinks that area rather than resolving it; hold an area of finite width "
                       f"(MorphogenSource.region, e.g. a band instead of a line of vertices) for a dose "
                       f"that converges, {PRODUCTION_REMEDY}")
            continue
        rim, front = report["rim_edge_length"], r["diffusion_length"]
        why = (f"; its diffusion front (sqrt(D t) = {front:.3g} m over the hold) is narrower than the "
               f"edges at the rim of the held vertices ({rim:.3g} m)" if rim and front < rim else "")
        out.append(f"under-resolved source: the dose of morphogen {name!r} changes by "
                   f"{100 * r['relative_change']:+.1f} % when every triangle is split in four (more "
                   f"than {100 * report['tolerance']:.0f} %){why}; the grown shape depends on the "
                   f"mesh: {_remedy(report, name)}")
    return out
