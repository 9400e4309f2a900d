"""The run driver: step a :class:`~skfgrow.scene.Scene` to an end time with output.

:func:`run` owns everything around the time loop that a user expects of a
long simulation and that the scene itself should not know about:

- a frame series (``frame.pvd`` + one ``.vtu`` per frame, see
  :class:`skfgrow.io.SeriesWriter`) at ``t = 0``, every ``output_interval``
  and at the end;
- ``checkpoint.npz`` every ``checkpoint_interval`` steps and at the end,
  written atomically, from which ``resume=True`` continues **bit-identically**
  to an uninterrupted run;
- ``summary.json`` at the end -- also when the run fails or is interrupted --
  with the thesis's Table 4.1 stage times and the shape measures of the final
  state's world mid-surface (:func:`skfgrow.measures.shape_summary`), and under ``history`` the
  values of the scene's probes (``Scene.probes``) at every frame time;
- a tqdm progress bar.

Schedules are integer step counts: the run takes ``round(end_time / dt)``
steps and writes a frame whenever the step index is a multiple of
``round(output_interval / dt)``.  Comparing float times by modulo (as the
thesis code did) skips frames when ``t / interval`` rounds just below an
integer.

Files in ``out_dir``::

    frame.pvd, frame_00000.vtu, ...   frame series (front world surface)
    checkpoint.npz                    last checkpoint
    summary.json                      run summary
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import signal
import threading
import time as _time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .checks import is_count
from .io import SeriesWriter, load_checkpoint, save_checkpoint, write_summary
from .scene import STAGES, GrowthError
from .state import State
from .solvers import THREAD_INDEPENDENT, LinearSolver

__all__ = ["run", "source_dose_report", "solver_warnings", "thread_environment", "RunSetupError", "CHECKPOINT_NAME", "SUMMARY_NAME", "FRAME_NAME",
           "SUMMARY_KEYS", "load_run_checkpoint"]

CHECKPOINT_NAME = "checkpoint.npz"
SUMMARY_NAME = "summary.json"
FRAME_NAME = "frame"

#: Keys every summary.json has.
SUMMARY_KEYS = ("case", "status", "message", "steps", "time", "elements", "nodes", "wall_time_s",
                "seconds_per_step", "timings_s", "timings_per_step_s", "measures", "resolution",
                "warnings", "source_dose", "config", "case_options", "solver", "threads")

#: Environment variables that set the BLAS / OpenMP thread counts (the libraries
#: read them when they load).
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def thread_environment() -> dict:
    """The CPUs this process may use and the thread variables of its environment
    (None where unset: the library's default, one thread per CPU).

    Recorded in every summary.json and checkpoint because the chaotic cases
    depend on it in their round-off: a direct solver's supernodal
    factorisation (CHOLMOD) sums through multithreaded BLAS in an order that
    depends on the thread count.  Measured 2026-12-25, the delicate wrinkle at
    its defaults, the same code: 46 705 elements at 3 s with
    OPENBLAS_NUM_THREADS=1, 46 644 with the default two threads on 2 CPUs.
    Runs with the same setting are bit-identical, resumed ones included; with
    the ``"cholmod-simplicial"`` solver they are under any setting.
    """
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):        # not on every platform
        cpus = os.cpu_count()
    return {"cpus": cpus, **{v: os.environ.get(v) for v in THREAD_VARIABLES}}


def resume_thread_warnings(written: dict | None, now: dict, solver: str) -> list:
    """A warning when a run resumes under other threads than its checkpoint was
    written with (``written``: the checkpoint's :func:`thread_environment`, None
    for checkpoints older than the record); empty otherwise, and empty where the
    backend in use (``solver``, a name of :data:`skfgrow.solvers.METHODS`) gives
    the same bits under any thread count (:data:`skfgrow.solvers.THREAD_INDEPENDENT`)."""
    if written is None or written == now or solver in THREAD_INDEPENDENT:
        return []
    differ = ", ".join(f"{k} {written.get(k)!r} -> {now.get(k)!r}" for k in now if written.get(k) != now.get(k))
    return [f"resumed under other threads than the checkpoint was written with ({differ}): the "
            f"continuation need not be bit-identical to an uninterrupted run (a multithreaded "
            f"factorisation sums in another order); set them as they were for that, or run with "
            f"--set solver='cholmod-simplicial', whose bits do not depend on them"]


class RunSetupError(ValueError):
    """A run could not start: bad schedule, or nothing valid to resume from."""


#: SceneConfig fields that only schedule the run; all others change the result,
#: so a resumed scene must agree with the checkpoint on them.
_SCHEDULE_FIELDS = ("end_time", "output_interval", "checkpoint_interval", "solver")


# ---------------------------------------------------------------------------
# schedule
# ---------------------------------------------------------------------------

def _steps_for(value, dt, name, minimum):
    """Number of steps of length ``dt`` in the time ``value`` (rounded, >= minimum)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise RunSetupError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(value) or value < 0:
        raise RunSetupError(f"{name} = {value!r} must be finite and >= 0")
    n = int(round(value / dt))
    if n < minimum:
        raise RunSetupError(f"{name} = {value!r} is shorter than {minimum} time step(s) of {dt!r} s")
    return n


def _check_interval(value, name):
    if not is_count(value) or value < 0:
        raise RunSetupError(f"{name} must be an integer number of steps >= 0, got {value!r}")
    return int(value)


# ---------------------------------------------------------------------------
# checkpoints
# ---------------------------------------------------------------------------

def _config_json(config) -> dict:
    # in the form the checkpoint's JSON gives back (tuples and arrays as lists),
    # so that a resumed scene compares equal to the one that wrote it
    return _config_json_value(dataclasses.asdict(config))


def _config_dict(scene) -> dict:
    return _config_json(scene.config)


#: What a nested configuration field was, in effect, in checkpoints written
#: before it existed, where that is not its default.  RemeshConfig.keep_integral
#: came on 2026-12-24 with the default ("morphogen",); before it no flip or
#: collapse was refused for the morphogen, which is keep_integral=().  Its
#: keep_integral_budget came on 2026-12-25 with the default 0.01; before it
#: there was none.
_BEFORE_FIELD = {"remesh": {"keep_integral": [], "keep_integral_budget": None}}


def _without_inert_fields(config: dict) -> dict:
    """A configuration (JSON form) without the fields that cannot act in it:
    without a kept integral (``remesh.keep_integral`` empty) its tolerance and
    budget, so that a run which keeps none resumes whatever they were."""
    remesh = config.get("remesh")
    if isinstance(remesh, dict) and not remesh.get("keep_integral"):
        inert = ("keep_integral_tolerance", "keep_integral_budget")
        config = {**config, "remesh": {k: v for k, v in remesh.items() if k not in inert}}
    return config


def _config_with_missing_fields(theirs: dict, config) -> dict:
    """A checkpoint's configuration with the fields added after it was written
    filled in: a top-level field as its default (each was added with a default
    that reproduces the runs before it), a field of a nested configuration
    (``remesh``, ``collisions``) as :data:`_BEFORE_FIELD` says or as its default."""
    from .scene import SceneConfig
    out = {**_config_json(SceneConfig()), **theirs}
    for name in (f.name for f in dataclasses.fields(config)):
        nested, saved = getattr(config, name), out.get(name)
        if not (dataclasses.is_dataclass(nested) and isinstance(saved, dict)):
            continue
        defaults = {f.name: f.default for f in dataclasses.fields(nested)
                    if f.name not in saved and f.default is not dataclasses.MISSING}
        filled = {**_config_json_value(defaults),
                  **{k: v for k, v in _BEFORE_FIELD.get(name, {}).items() if k not in saved}}
        out[name] = {**saved, **filled}
    return out


def _config_json_value(value):
    from .io import _to_json
    return json.loads(json.dumps(_to_json(value, "config"), allow_nan=True))


#: the scalar fields of the per-call reports a checkpoint keeps (the summary's
#: remesh and contact totals are computed from them), and their types
_REPORT_FIELDS = {
    "remesh": {"splits": int, "flips": int, "collapses": int, "rounds": int, "passes": int,
               "analysis_time": float, "operations_time": float, "transfer_time": float,
               "changed": bool, "converged": bool},
    "contact": {"pairs": int, "stiffness": float, "step_fraction": float, "min_distance": float,
                "iterations": int},
}


def _counters(scene) -> dict:
    """What a scene has counted so far, as arrays: its remesh and contact reports
    (one row per call, :data:`_REPORT_FIELDS`), equilibrium counts and remesh
    rejections, so that a resumed run's summary counts the whole run."""
    out = {}
    for kind, reports in (("remesh", scene.remesh_reports), ("contact", scene.contact_reports)):
        fields = _REPORT_FIELDS[kind]
        out[kind] = np.array([[float(getattr(r, f)) for f in fields] for r in reports],
                             dtype=float).reshape(len(reports), len(fields))
    out["equilibrium"] = {k: np.int64(v) for k, v in scene.equilibrium_counts.items()}
    out["remesh_rejected"] = np.int64(scene.remesh_rejected)
    out["remesh_held"] = np.int64(scene.remesh_held)
    out["remesh_amounts"] = np.array(scene.remesh_amounts, dtype=float).reshape(
        len(scene.remesh_amounts), 1 + 2 * len(scene.species))
    return out


def _restore_counters(scene, counters: dict) -> None:
    """Inverse of :func:`_counters` (reports rebuilt with their scalar fields only)."""
    from .collisions import ContactReport
    from .remesh import RemeshReport
    for kind, cls, attr in (("remesh", RemeshReport, "remesh_reports"),
                            ("contact", ContactReport, "contact_reports")):
        fields = _REPORT_FIELDS[kind]
        rows = np.asarray(counters[kind], dtype=float).reshape(-1, len(fields))
        setattr(scene, attr, [cls(**{f: typ(v) for (f, typ), v in zip(fields.items(), row)})
                              for row in rows])
    for k in scene.equilibrium_counts:
        scene.equilibrium_counts[k] = int(counters["equilibrium"].get(k, 0))
    scene.remesh_rejected = int(counters["remesh_rejected"])
    scene.remesh_held = int(counters["remesh_held"])
    # a checkpoint written before they were recorded has none: the summary says
    # how many of the changed calls it measured
    scene.remesh_amounts = list(np.asarray(counters.get("remesh_amounts",
                                                        np.zeros((0, 1 + 2 * len(scene.species)))), dtype=float))


def _scene_record(scene) -> dict:
    """What a checkpoint records of the scene beyond its config, for a resume to
    compare: the case's own options (:attr:`Scene.options`, e.g. the mesh size
    ``n`` or ``E``), the material and the species, as JSON values."""
    return {"case_options": recordable(scene.options),
            "material": recordable(dataclasses.asdict(scene.material)),
            "species": [recordable(dataclasses.asdict(sp)) for sp in scene.species]}


def _scene_differences(theirs: dict, mine: dict) -> list:
    """The entries of two :func:`_scene_record` dicts that differ, as text; an
    entry the checkpoint lacks (written before it was recorded) is not compared,
    nor an option recorded as the repr of an object (a function's names its
    address, which differs between processes)."""
    def text(value):
        return json.dumps(value, sort_keys=True)

    def opaque(value):
        return isinstance(value, str) and value.startswith("<") and " at 0x" in value

    out = []
    if "case_options" in theirs:
        a, b = theirs["case_options"], mine["case_options"]
        for key in sorted(set(a) | set(b)):
            if not (opaque(a.get(key)) or opaque(b.get(key))) and text(a.get(key)) != text(b.get(key)):
                out.append(f"option {key}: checkpoint {a.get(key)!r} vs scene {b.get(key)!r}")
    for key in ("material", "species"):
        if key in theirs and text(theirs[key]) != text(mine[key]):
            out.append(f"{key}: checkpoint {theirs[key]!r} vs scene {mine[key]!r}")
    return out


def _save(scene, path: Path, extra: dict) -> None:
    arrays, meta = scene.state.to_arrays()
    arrays = {"state": arrays,
              "origin": np.asarray(scene.origin),
              "timings": {s: np.float64(scene.timings.get(s, 0.0)) for s in STAGES},
              "counters": _counters(scene)}
    meta = dict(meta, case=scene.name, config=_config_dict(scene), scene=_scene_record(scene), **extra)
    save_checkpoint(path, arrays, meta)


def load_run_checkpoint(path) -> tuple[State, np.ndarray, dict, dict]:
    """Read a checkpoint written by :func:`run`.

    Returns ``(state, origin (n0, 3), timings {stage: s}, meta)``; ``meta``
    holds, under ``"counters"``, the scene's counts (remesh and contact
    reports, equilibrium corrections) as arrays.  Raises ValueError if the
    file is missing, corrupt or not a run checkpoint.
    """
    arrays, meta = load_checkpoint(path, require=("origin",))
    if "state" not in arrays or "timings" not in arrays:
        raise ValueError(f"checkpoint file {str(path)!r} is not a run checkpoint (no state/timings)")
    for key in ("step", "time", "case", "config"):
        if key not in meta:
            raise ValueError(f"checkpoint file {str(path)!r} has no metadata {key!r}")
    state = State.from_arrays(arrays["state"], meta)
    timings = {s: float(arrays["timings"].get(s, 0.0)) for s in STAGES}
    # the counts travel in the metadata returned (checkpoints older than them have none)
    if "counters" in arrays:
        meta = dict(meta, counters=arrays["counters"])
    return state, np.asarray(arrays["origin"]), timings, meta


def _restore(scene, path: Path) -> dict:
    """Load ``path`` into ``scene`` (state, origin, timings, counts, caches); return its metadata."""
    if not path.is_file():
        raise RunSetupError(f"cannot resume: no checkpoint {str(path)!r} (run without resume first)")
    try:
        state, origin, timings, meta = load_run_checkpoint(path)
    except ValueError as exc:
        raise RunSetupError(f"cannot resume: {exc}") from None
    if meta["case"] != scene.name:
        raise RunSetupError(f"cannot resume: checkpoint {str(path)!r} belongs to case {meta['case']!r}, "
                         f"not {scene.name!r}")
    mine = _without_inert_fields(_config_dict(scene))
    theirs = _without_inert_fields(_config_with_missing_fields(meta["config"], scene.config))
    differ = sorted(k for k in mine if k not in _SCHEDULE_FIELDS and theirs.get(k) != mine[k])
    if differ:
        pairs = ", ".join(f"{k}: checkpoint {theirs.get(k)!r} vs scene {mine[k]!r}" for k in differ)
        raise RunSetupError(f"cannot resume from {str(path)!r}: the scene's configuration differs ({pairs})")
    differ = _scene_differences(meta.get("scene", {}), _scene_record(scene))
    if differ:
        # the checkpoint's state would run on under another scene's parameters
        raise RunSetupError(f"cannot resume from {str(path)!r}: the scene is built differently "
                            f"({'; '.join(differ)}); build it as for the checkpoint (the same --set)")
    scene.state = state
    scene.origin = origin
    scene.timings = timings
    if "counters" in meta:
        _restore_counters(scene, meta["counters"])
    # Topology caches (sparsity pattern, factorisations, diffusion operators)
    # are never saved; rebuild them from the restored state exactly as the
    # constructor builds them, so the next step starts from the same caches
    # as the uninterrupted run after a topology change.
    scene._rebuild_topology()
    return meta


# ---------------------------------------------------------------------------
# summary
# ---------------------------------------------------------------------------

def _measures(scene, measures) -> dict:
    """Shape measures of the current world mid-surface (:attr:`State.world_mid`),
    or ``{}`` if unavailable.  Not the front face: on the thick bulge (t = 0.1)
    the front face's width is 0.967 or 1.027 as the dome buckled down or up,
    and its height ratio 3 % higher or lower; the mid-surface's is 0.996."""
    if measures is False:
        return {}
    from .measures import shape_summary
    if measures is None:
        measures = getattr(scene, "measure_options", None)
    kwargs = {"kind": measures} if isinstance(measures, str) else dict(measures or {})
    s = scene.state
    try:
        return shape_summary(s.world_mid, s.triangles, scene.origin, **kwargs)
    except Exception as exc:
        # After a remesh the template coordinates may no longer match the
        # vertices, or a failed state may be degenerate: report it in the
        # summary rather than lose the summary.
        return {"error": f"{type(exc).__name__}: {exc}"}


def _resolution(scene) -> tuple[dict, list]:
    """Resolution of the rest configuration (the one whose wedges can invert)
    and its warnings; ``({"error": ...}, [])`` if the state cannot be measured."""
    from .measures import mesh_resolution, resolution_warnings
    s = scene.state
    try:
        res = mesh_resolution(s.rest[0], s.rest[1], s.triangles)
    except Exception as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}, []
    return res, resolution_warnings(res)


def solver_warnings(scene) -> list:
    """A warning when the scene asks for a solver backend (``Scene.solver_advice``)
    that this run does not use; empty otherwise."""
    from .solvers import PREFERENCE
    advice = getattr(scene, "solver_advice", None)
    if advice is None:
        return []
    method, why = advice
    if method not in PREFERENCE:
        raise ValueError(f"Scene.solver_advice names {method!r}, not one of {PREFERENCE}")
    used = LinearSolver(scene.config.solver).method
    if used == method:
        return []
    return [f"this case needs the {method} solver to finish as documented ({why}); this run uses "
            f"{used}: install {method} (README, 'Optional faster direct solvers') or expect that"]


def source_dose_report(scene, end_time=None) -> dict:
    """:func:`skfgrow.dose.check_source_dose` of ``scene`` up to ``end_time`` [s]
    that never raises: a check that fails is reported, it does not stop a run."""
    from .dose import check_source_dose
    try:
        return check_source_dose(scene, end_time)
    except Exception as exc:
        return {"checked": False, "reason": f"the check failed: {type(exc).__name__}: {exc}"}


def _summary(scene, status, message, wall, step_wall, measures, extra, source_dose) -> dict:
    s = scene.state
    steps = int(s.step)
    timings = {k: float(scene.timings.get(k, 0.0)) for k in STAGES}
    per = 1.0 / steps if steps else 0.0
    out = {
        "case": scene.name,
        "status": status,
        "message": message,
        "steps": steps,
        "time": float(s.time),
        "elements": int(s.n_elements),
        "nodes": int(s.n_nodes),
        "wall_time_s": float(wall),
        "seconds_per_step": float(step_wall) * per,
        "timings_s": timings,
        "timings_per_step_s": {k: v * per for k, v in timings.items()},
        "measures": _measures(scene, measures),
        # the backend "auto" resolved to (CHOLMOD or SuperLU: wall times differ 2-7x)
        "solver": LinearSolver(scene.config.solver).method,
        "threads": thread_environment(),             # round-off of the chaotic cases depends on it
        "config": _config_dict(scene),                 # what ran, every field
        "case_options": recordable(scene.options),    # and the case's own options
    }
    out["resolution"], out["warnings"] = _resolution(scene)
    from .dose import dose_warnings
    out["source_dose"] = source_dose
    out["warnings"] = solver_warnings(scene) + dose_warnings(source_dose) + out["warnings"]
    if scene.config.equilibrium_iterations:
        # counts of the whole run, like the remesh and contact totals (a checkpoint carries them)
        out["equilibrium"] = {"iterations_per_step": int(scene.config.equilibrium_iterations),
                              "tolerance": float(scene.config.equilibrium_tolerance),
                              **{k: int(v) for k, v in scene.equilibrium_counts.items()}}
    if scene.remesh_reports:
        out["remesh"] = _remesh_totals(scene)
        remesh = scene.config.remesh
        out["warnings"] += remesh_warnings(out["remesh"],
                                           kept=remesh is None or "morphogen" in remesh.keep_integral)
    if getattr(scene, "contact_reports", None):
        out["contact"] = _contact_totals(scene)
    out.update(extra)
    return out


def _contact_totals(scene) -> dict:
    """Totals over the contact passes of the run (a checkpoint carries the reports)."""
    reports = scene.contact_reports
    pairs = np.array([r.pairs for r in reports])
    fraction = np.array([r.step_fraction for r in reports])
    distance = np.array([r.min_distance for r in reports])
    return {
        "surface": scene.contact_surface,
        "distance": float(scene.contact_distance) if scene.config.collisions.min_distance is None
        else float(scene.config.collisions.min_distance),
        "steps": len(reports),
        "steps_with_contact": int(np.count_nonzero(pairs)),
        "max_pairs": int(pairs.max()),
        "steps_shortened": int(np.count_nonzero(fraction < 1.0)),
        "min_step_fraction": float(fraction.min()),
        # how much of its motion a step in contact kept on average: near 0 the
        # scene is frozen against its contacts (a stalled barrier), not at rest
        "mean_step_fraction_in_contact": float(fraction[pairs > 0].mean()) if (pairs > 0).any() else 1.0,
        "solves": int(sum(r.iterations for r in reports)),
        "min_distance": float(distance.min()),
        "remeshes_rejected": int(scene.remesh_rejected),
        # remeshes that kept the faces around contact pairs as they were
        "remeshes_held": int(scene.remesh_held),
    }


def _remesh_totals(scene) -> dict:
    """Totals over the remesh calls of the run (a checkpoint carries the reports)."""
    reports = scene.remesh_reports
    passes = np.array([r.passes for r in reports])
    return {
        "calls": len(reports),
        "changed": int(sum(r.changed for r in reports)),
        "splits": int(sum(r.splits for r in reports)),
        "flips": int(sum(r.flips for r in reports)),
        "collapses": int(sum(r.collapses for r in reports)),
        "passes_mean": float(passes.mean()),
        # calls that ran out of passes before a pass changed nothing
        "calls_not_converged": int(sum(not r.converged for r in reports)),
        "analysis_s": float(sum(r.analysis_time for r in reports)),
        "operations_s": float(sum(r.operations_time for r in reports)),
        "transfer_s": float(sum(r.transfer_time for r in reports)),
        "morphogen": remesh_morphogen(scene),
    }


#: relative change of a species' amount on the sheet in one remesh above which
#: the run warns [-] (the remesher's own test holds a full remesh of a smooth
#: field to 1 %: tests/test_remesh.py)
REMESH_AMOUNT_TOLERANCE = 0.01


def remesh_morphogen(scene) -> dict:
    """What the remeshes did to each species' amount on the sheet
    (:meth:`skfgrow.scene.Scene.morphogen_amount`, measured just before and
    just after every remesh that changed the mesh): ``{"measured": the number
    of remeshes measured, "largest_change": {species: the largest relative
    change in one remesh, signed}, "largest_change_time": {species: when [s]},
    "net_factor": {species: the product of the remeshes' after / before
    ratios, what they alone would make of a conserved amount}}``.

    A run resumed from a checkpoint written before the amounts were recorded
    measures fewer remeshes than it made.  Only remeshes of a species present
    (amount above 1e-300) count.  Splits keep the amount exactly (a midpoint
    takes the linear interpolant: tests/test_remesh.py); flips and collapses
    change it where the field is sharper than the elements, as it is next to
    a source that holds a flag or a line of vertices (a step from the held
    value to nothing across one element), by at most a bound per operation
    with ``RemeshConfig.keep_integral`` (the default).  With
    ``SceneConfig.diffusion_refinement`` the measured field is the refined
    one, which each remesh interpolates onto the new refined mesh (not
    bounded).  Where a source holds its vertices
    the next diffusion step resets them, so the figure is what the transfer
    made of the field, which the run then grows from, not a loss it keeps
    (measured figures: docs/method.md, "Morphogen through remeshing").
    """
    k = len(scene.species)
    rows = np.asarray(scene.remesh_amounts, dtype=float).reshape(-1, 1 + 2 * k)
    out = {"measured": len(rows), "largest_change": {}, "largest_change_time": {}, "net_factor": {}}
    for i, species in enumerate(scene.species):
        time, before, after = rows[:, 0], rows[:, 1 + i], rows[:, 1 + k + i]
        present = np.abs(before) > 1e-300
        rel = (after[present] - before[present]) / before[present]
        worst = int(np.argmax(np.abs(rel))) if len(rel) else None
        out["largest_change"][species.name] = 0.0 if worst is None else float(rel[worst])
        out["largest_change_time"][species.name] = None if worst is None else float(time[present][worst])
        out["net_factor"][species.name] = float(np.prod(1.0 + rel))
    return out


def remesh_warnings(totals, kept=True) -> list:
    """A warning per species whose amount one remesh changed by more than
    :data:`REMESH_AMOUNT_TOLERANCE` (``totals``: the summary's ``"remesh"``;
    ``kept``: whether the run's ``RemeshConfig.keep_integral`` names the morphogen)."""
    morphogen = totals.get("morphogen", {})
    remedy = ("RemeshConfig.keep_integral=('morphogen',) (the default) bounds each of them and, with "
              "keep_integral_budget (unless None), all of one remesh together; a smaller "
              "keep_integral_tolerance bounds them more" if kept else
              "this run has RemeshConfig.keep_integral off, which would bound each of them and all of "
              "one remesh together")
    out = []
    for name, change in morphogen.get("largest_change", {}).items():
        if abs(change) > REMESH_AMOUNT_TOLERANCE:
            out.append(f"remeshing changed the amount of morphogen {name!r} on the sheet by "
                       f"{100 * change:+.2f} % in one remesh (t = {morphogen['largest_change_time'][name]:.4g} s; "
                       f"net factor over the run {morphogen['net_factor'][name]:.4f}; tolerance "
                       f"{100 * REMESH_AMOUNT_TOLERANCE:.0f} %): the field is sharper than the elements where "
                       f"the mesh changed, as next to a source that holds a line or a flag of vertices, and "
                       f"flips and collapses moved it; {remedy} (docs/method.md, \"Morphogen through "
                       f"remeshing\")")
    return out


# ---------------------------------------------------------------------------
# the driver
# ---------------------------------------------------------------------------

@contextlib.contextmanager
def _interrupts_held():
    """Hold Ctrl-C (SIGINT) back while the last state is written: a second
    Ctrl-C while the first one's checkpoint and summary are written would stop
    the writing half-way (the checkpoint's own write is atomic, so it would
    leave the previous one, and no summary).  Re-raised once the block is
    done.  Only in the main thread, where Python handles signals."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held = []
    previous = signal.signal(signal.SIGINT, lambda *_: held.append(True))
    try:
        yield
    finally:
        # None: a handler not set from Python (an embedding program's); the default then
        signal.signal(signal.SIGINT, signal.SIG_DFL if previous is None else previous)
    if held:
        raise KeyboardInterrupt


def _try(write) -> str:
    """Run an output function while reporting a failure; return a note for the summary."""
    try:
        write()
    except Exception as exc:      # the summary must still be written
        return f" (writing {write.__name__} failed: {type(exc).__name__}: {exc})"
    return ""


#: the start of the note :func:`run` adds to the exception it re-raises when the
#: last state could not be written (``skfgrow run`` then says so instead of
#: pointing at the checkpoint)
UNSAVED_NOTE = "skfgrow: the last state was not saved"


#: the start of the note saying where a failure other than a GrowthError (which
#: names its step itself) happened: "step k" (the step being made) or "after step k"
WHERE_NOTE = "skfgrow: failed at"


def _note_unsaved(exc, notes):
    if notes:
        exc.add_note(f"{UNSAVED_NOTE}:{notes}")


def _bar(progress, total, initial, name):
    from tqdm.auto import tqdm

    # disable=None: quiet when stderr is not a terminal (batch jobs, tests).
    return tqdm(total=total, initial=initial, desc=name, unit="step", dynamic_ncols=True,
                disable=True if progress is False else None)


def recordable(options) -> dict:
    """``options`` (a mapping) for summary.json: JSON values as they are, anything else as its repr."""
    from .io import _to_json
    out = {}
    for key, value in dict(options).items():
        try:
            out[str(key)] = _to_json(value, str(key))
        except ValueError:
            out[str(key)] = repr(value)
    return out


#: keys a summary has besides SUMMARY_KEYS and the optional totals
_RUN_KEYS = ("dt", "end_time", "frames", "resumed_from_step", "out_dir", "history", "equilibrium",
             "remesh", "contact")


def _check_record(record) -> dict:
    """``record`` as a dict of JSON values under keys the summary does not use (RunSetupError)."""
    from .io import _to_json
    if record is None:
        return {}
    if not isinstance(record, Mapping):
        raise RunSetupError(f"record must be a mapping, got {type(record).__name__}")
    taken = sorted(set(record) & set(SUMMARY_KEYS + _RUN_KEYS))
    if taken:
        raise RunSetupError(f"record: keys {taken} are the summary's own")
    try:
        return {str(k): _to_json(v, f"record[{k!r}]") for k, v in record.items()}
    except ValueError as exc:
        raise RunSetupError(str(exc)) from None


def run(scene, out_dir=None, *, end_time=None, output_interval=None, checkpoint_interval=None,
        resume=False, progress=None, measures=None, callback=None, record=None,
        source_check=True) -> dict:
    """Step ``scene`` until ``end_time``, writing frames, checkpoints and a summary.

    Parameters
    ----------
    scene : :class:`skfgrow.scene.Scene`
    out_dir : directory of the outputs (created); None = no files at all.
    end_time : simulated end time [s]; default ``scene.config.end_time``.
        The run takes ``round(end_time / dt)`` steps in total (counted from
        ``t = 0``, also when resuming).
    output_interval : simulated time between frames [s]; default
        ``scene.config.output_interval``; rounded to a whole number (>= 1) of steps.
    checkpoint_interval : steps between checkpoints, 0 = only at the end;
        default ``scene.config.checkpoint_interval``.
    resume : continue from ``out_dir/checkpoint.npz`` (state, origin and stage
        timings restored, topology caches rebuilt, frames after the
        checkpoint's time dropped).  The scene must be built as for the
        original run; its name, every non-schedule config field, its case
        options (:attr:`Scene.options`), material and species must match the
        checkpoint, and ``end_time`` must not be before the checkpoint's time
        (:class:`RunSetupError`, a ValueError, otherwise).  A run without
        ``resume`` removes an earlier run's checkpoint and summary from
        ``out_dir`` (and its frames) before its first step.
    progress : None/True = tqdm bar on a terminal, False = no bar.
    measures : arguments of :func:`skfgrow.measures.shape_summary` for the
        summary: a ``kind`` string, a dict of keyword arguments, None
        (``kind="sheet"``) or False (no measures).
    callback : optional ``callback(scene)`` called after every completed step
        (for monitoring; an exception it raises ends the run like a failure,
        a KeyboardInterrupt like Ctrl-C).
    record : optional mapping of further top-level entries for the summary,
        JSON values under new keys (``skfgrow run`` records ``case_file`` and
        ``set``, the options given with ``--set``, so that a summary says how
        to run it again).
    source_check : True (default): before the first step, check whether the
        mesh resolves the dose the sources release
        (:func:`skfgrow.dose.check_source_dose`: the diffusion alone on the
        mesh and on its uniform refinement, 0.1-1 s on the thesis's meshes;
        where that flags the mesh it refines on, within its budget, to name
        the level that resolves the source: measured with CHOLMOD 1.9 s on the
        bulge and 7.1 s on the incision, with SciPy's SuperLU 2.0 and 6.8 s;
        where the held vertices absorb most of the dose themselves, as on the
        ablation's fixed-mesh runs, no level can, and it stops after one
        split: 0.03 s against 1.0 s for run A itself);
        the report goes to ``summary["source_dose"]`` and a change above 5 %
        to ``summary["warnings"]``.  False: skip it; a dict: a report
        computed already (``skfgrow run`` prints its warnings before the run).
        A resumed run takes the report from its checkpoint.

    Returns
    -------
    dict : the summary (also written to ``out_dir/summary.json``), with keys
        :data:`SUMMARY_KEYS` (``config``: every SceneConfig field as run;
        ``case_options``: :attr:`Scene.options`, the case's own; ``threads``:
        :func:`thread_environment`, which a bit-identical rerun needs) plus
        ``dt``, ``end_time``, ``frames``, ``resumed_from_step``, ``out_dir``
        and those of ``record``.

    Raises
    ------
    KeyboardInterrupt : after writing a checkpoint of the last completed step
        and a summary with status ``"interrupted"``.
    GrowthError : after writing the last good state (the scene restores it)
        as checkpoint and final frame and a summary with status ``"failed"``.
    Any other exception from a step is handled like a GrowthError (the state
        from before the step is restored first).
    """
    cfg = scene.config
    dt = float(cfg.dt)
    n_end = _steps_for(cfg.end_time if end_time is None else end_time, dt, "end_time", 0)
    every = _steps_for(cfg.output_interval if output_interval is None else output_interval, dt,
                       "output_interval", 1)
    ck_every = _check_interval(cfg.checkpoint_interval if checkpoint_interval is None
                               else checkpoint_interval, "checkpoint_interval")
    out = None if out_dir is None else Path(out_dir)
    entries = _check_record(record)
    if resume and out is None:
        raise RunSetupError("resume=True needs out_dir (the directory holding checkpoint.npz)")

    t_start = _time.perf_counter()
    prior_wall = prior_step_wall = 0.0
    resumed_from = None
    thread_note = []
    if resume:
        meta = _restore(scene, out / CHECKPOINT_NAME)
        prior_wall = float(meta.get("wall_time_s", 0.0))
        prior_step_wall = float(meta.get("step_wall_s", 0.0))
        resumed_from = int(scene.state.step)
        thread_note = resume_thread_warnings(meta.get("threads"), thread_environment(),
                                             LinearSolver(scene.config.solver).method)
        if n_end < resumed_from:
            raise RunSetupError(f"cannot resume to end_time = {n_end * dt:.6g} s: the checkpoint is at "
                                f"t = {scene.state.time:.6g} s (step {resumed_from}), and a resumed run "
                                f"only goes on; run from the start for an earlier end")
    if resume:        # the report of the run's start travels in its checkpoints
        dose_report = meta.get("source_dose", {"checked": False, "reason": "resumed from a checkpoint "
                                               "written before the source-dose check existed"})
    elif isinstance(source_check, dict):
        dose_report = source_check
    elif source_check:
        dose_report = source_dose_report(scene, n_end * dt)
    else:
        dose_report = {"checked": False, "reason": "switched off (source_check=False)"}

    writer = None
    if out is not None:
        try:
            out.mkdir(parents=True, exist_ok=True)
            writer = (SeriesWriter(out, FRAME_NAME, resume=True, after_time=float(scene.state.time))
                      if resume else SeriesWriter(out, FRAME_NAME))
            if not resume:
                # an earlier run's: a resume would continue it past this run's frames
                for name in (CHECKPOINT_NAME, SUMMARY_NAME):
                    (out / name).unlink(missing_ok=True)
        except (OSError, ValueError) as exc:
            raise RunSetupError(f"cannot write the run's output in {str(out)!r}: {exc}") from None
    last_frame_time = writer.times[-1] if writer is not None and len(writer) else None
    step_wall = 0.0
    # probe series (Scene.probes) at every frame time; a resumed run keeps the
    # rows up to its checkpoint, so the series match an uninterrupted run
    history = [row for row in (meta.get("history", []) if resume else [])
               if row["time"] <= float(scene.state.time)]

    def record():
        probes = getattr(scene, "probes", None) or {}
        t = float(scene.state.time)
        if not probes or (history and t <= history[-1]["time"]):
            return
        row = {"time": t, "step": int(scene.state.step)}
        for name, probe in probes.items():
            try:
                value = float(probe(scene))
                row[name] = value if np.isfinite(value) else None
            except Exception as exc:     # a probe must never end a run
                row[name] = None
                row.setdefault("errors", {})[name] = f"{type(exc).__name__}: {exc}"
        history.append(row)

    def wall():
        return prior_wall + _time.perf_counter() - t_start

    def frame():
        nonlocal last_frame_time
        record()
        s = scene.state
        if writer is None or (last_frame_time is not None and s.time <= last_frame_time):
            return
        writer.write(s.time, s.world[0], s.triangles, scene.point_data(), scene.cell_data())
        last_frame_time = float(s.time)

    def checkpoint():
        if out is not None:
            _save(scene, out / CHECKPOINT_NAME,
                  {"wall_time_s": wall(), "step_wall_s": prior_step_wall + step_wall,
                   "history": history, "source_dose": dose_report, "threads": thread_environment()})

    def finish(status, message):
        extra = {"dt": dt, "end_time": n_end * dt, "frames": 0 if writer is None else len(writer),
                 "resumed_from_step": resumed_from, "out_dir": None if out is None else str(out),
                 "history": history, **entries}
        summary = _summary(scene, status, message, wall(), prior_step_wall + step_wall, measures, extra,
                           dose_report)
        summary["warnings"] = summary["warnings"] + thread_note
        if out is not None:
            write_summary(out / SUMMARY_NAME, summary)
        return summary

    bar = _bar(progress, n_end, min(scene.state.step, n_end), scene.name)

    def close(exc, status, message, writes):
        """After ``exc``: the last state (``writes``) and the summary, with Ctrl-C
        held back until they are written; a note on ``exc`` of what was not."""
        bar.close()
        with _interrupts_held():
            notes = "".join(_try(write) for write in writes)
            finish(status, message + notes)
        _note_unsaved(exc, notes)

    in_step = False
    try:
        if scene.state.step % every == 0:
            frame()
        while scene.state.step < n_end:
            # Scene.step restores the last complete step itself when anything
            # raises mid-step, so no copy is kept here.
            in_step = True
            t0 = _time.perf_counter()
            scene.step()
            step_wall += _time.perf_counter() - t0
            in_step = False
            k = scene.state.step
            if callback is not None:
                callback(scene)
            if k % every == 0:
                frame()
            if ck_every and k % ck_every == 0 and k < n_end:
                checkpoint()
            done = k - (resumed_from or 0)
            bar.set_postfix({"step": k, "t": f"{scene.state.time:.4g} s",
                             "elements": scene.state.n_elements,
                             "s/step": f"{step_wall / done:.3g}"}, refresh=False)
            bar.update(1)
        frame()
        checkpoint()
        return finish("finished", "")
    except KeyboardInterrupt as exc:
        close(exc, "interrupted", f"interrupted by the user at step {scene.state.step} "
                                  f"(t = {scene.state.time:.6g} s); continue with resume", (checkpoint,))
        raise
    except GrowthError as exc:
        # Scene.step has already restored the last good state.
        close(exc, "failed", str(exc), (frame, checkpoint))
        raise
    except Exception as exc:
        where = f"step {scene.state.step + 1}" if in_step else f"after step {scene.state.step}"
        close(exc, "failed", f"{where}: {type(exc).__name__}: {exc}", (frame, checkpoint))
        exc.add_note(f"{WHERE_NOTE} {where} (t = {scene.state.time:.6g} s)")
        raise
    finally:
        bar.close()
