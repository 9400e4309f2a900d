"""Command line: ``skfgrow run | render | verify``.

::

    skfgrow run CASE.py [--out DIR] [--end-time T] [--output-interval T]
                        [--checkpoint-every N] [--resume] [--no-progress]
                        [--set key=value ...]
    skfgrow render RUN_DIR [--scalars NAME] [--every K] [--no-gif]
    skfgrow verify [--quick]

A case file is a Python script defining ``build(**overrides) -> Scene``; it is
loaded by path, so cases need not be importable.  ``--set key=value`` passes
``key=value`` to ``build``, the value parsed as a Python literal (``1e-3``,
``(0, 1, 0)``, ``True``) and otherwise kept as a string.  A case may define
``MEASURES``: the keyword arguments of
:func:`skfgrow.measures.shape_summary` for its summary (e.g.
``{"kind": "curl"}``).

Exit codes: 0 success, 1 the simulation failed (:class:`GrowthError`, a
solver failure, a non-finite result, or its output could not be written; the
message goes to stderr), 2 bad arguments or input files, 130 interrupted (a
checkpoint was written, unless the message says otherwise; continue with
``--resume``).
Expected errors print one line, never a traceback.
"""
from __future__ import annotations

import argparse
import ast
import importlib.util
import sys
from pathlib import Path

__all__ = ["main", "load_case", "parse_overrides", "plate_tables"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


class _UsageError(Exception):
    """Bad command-line arguments or input files (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    # argparse's own error() exits the interpreter; main(argv) must return 2.
    def error(self, message):
        raise _UsageError(f"{message} (see '{self.prog} --help')")


# ---------------------------------------------------------------------------
# helpers shared by the commands (public for scripts and tests)
# ---------------------------------------------------------------------------

def parse_overrides(items) -> dict:
    """``["a=1", "name=x"]`` -> ``{"a": 1, "name": "x"}`` (values as Python literals).

    ``nan``, ``inf`` and ``-inf`` are floats (so a bad number is refused as
    not finite where it is checked, not as a string); anything else that is
    not a literal stays a string (a solver name, say).
    """
    out = {}
    for item in items or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise ValueError(f"--set {item!r}: expected key=value with a Python identifier as key")
        text = text.strip()
        try:
            out[key] = ast.literal_eval(text)
        except Exception:        # not a literal: a plain string such as a solver name
            out[key] = float(text) if text.lower().lstrip("+-") in ("nan", "inf", "infinity") else text
    return out


def load_case(path):
    """Import the case script at ``path``; return the module (must define ``build``)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"case file {str(path)!r} does not exist")
    name = f"skfgrow_case_{path.stem.replace('-', '_')}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ValueError(f"case file {str(path)!r} cannot be loaded as a Python module")
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:        # the script's own text: name the line, no traceback
        raise ValueError(f"case file {str(path)!r}, line {exc.lineno}: {exc.msg}") from None
    if not callable(getattr(module, "build", None)):
        raise ValueError(f"case file {str(path)!r} defines no build(**overrides) function")
    return module


#: Plate table settings: full and --quick.
_PLATE_SLENDERNESS = (100, 1000, 10000)
_PLATE_MESHES = {False: (4, 8, 16, 32), True: (4, 8)}
_PLATE_FORMULATIONS = ("ans", "plain")


def plate_tables(quick: bool = False) -> dict:
    """Centre-deflection ratios FE / Kirchhoff of the square plate benchmark.

    Returns ``{support: {(formulation, L/t, n): ratio}}`` for both supports,
    see :func:`skfgrow.verification.square_plate`.
    """
    from .verification import square_plate

    tables = {}
    for support in ("simply_supported", "clamped"):
        tables[support] = {(f, s, n): square_plate(n, s, support, formulation=f).ratio
                           for f in _PLATE_FORMULATIONS for s in _PLATE_SLENDERNESS
                           for n in _PLATE_MESHES[bool(quick)]}
    return tables


def _format_plate_table(support: str, table: dict) -> str:
    meshes = sorted({n for _, _, n in table})
    title = {"simply_supported": "simply supported", "clamped": "clamped"}[support]
    lines = [f"Square plate, {title}, uniform load: centre deflection / Kirchhoff "
             "(Timoshenko & Woinowsky-Krieger; 1 = exact, << 1 = locking)",
             f"{'element':<8}{'L/t':>7}" + "".join(f"{f'{n}x{n}':>10}" for n in meshes)]
    for f in _PLATE_FORMULATIONS:
        for s in _PLATE_SLENDERNESS:
            lines.append(f"{f:<8}{s:>7}" + "".join(f"{table[(f, s, n)]:>10.4g}" for n in meshes))
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# commands
# ---------------------------------------------------------------------------

def _build(args):
    """(module, overrides, scene) of ``args.case`` built with ``args.set`` (usage errors named)."""
    try:
        overrides = parse_overrides(args.set)
        module = load_case(args.case)
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    try:
        scene = module.build(**overrides)
    except (TypeError, ValueError) as exc:
        raise _UsageError(f"{args.case}: build({', '.join(overrides)}) failed: {exc}") from None
    return module, overrides, scene


def _cmd_options(args) -> int:
    import dataclasses
    _, _, scene = _build(args)
    lines = [f"{scene.name} ({args.case}); change any of these with --set KEY=VALUE", "case options:"]
    lines += [f"  {k} = {v!r}" for k, v in scene.options.items()] or ["  (none recorded)"]
    lines.append("SceneConfig:")
    lines += [f"  {f.name} = {getattr(scene.config, f.name)!r}" for f in dataclasses.fields(scene.config)]
    print("\n".join(lines))
    return EXIT_OK


def _note(exc, start) -> str:
    """The runner's note on ``exc`` that begins with ``start``, without the
    "skfgrow: " prefix, or ''."""
    notes = [n for n in getattr(exc, "__notes__", ()) if n.startswith(start)]
    return notes[0].removeprefix("skfgrow: ") if notes else ""


def _unsaved(exc) -> str:
    """The runner's note that the last state could not be written, or ''."""
    from .runner import UNSAVED_NOTE
    return _note(exc, UNSAVED_NOTE)


def _cmd_run(args) -> int:
    from .runner import (CHECKPOINT_NAME, SUMMARY_NAME, RunSetupError, recordable, run, solver_warnings,
                         source_dose_report)
    from .scene import GrowthError
    from .solvers import SolverError

    module, overrides, scene = _build(args)
    out = Path(args.out) if args.out else Path("runs") / Path(args.case).stem
    measures = getattr(module, "MEASURES", None)
    dose, told = True, []
    if not args.resume:
        # before the run, so that a user can stop a run that would not be mesh-converged
        from .dose import dose_warnings
        dose = source_dose_report(scene, scene.config.end_time if args.end_time is None else args.end_time)
        told = solver_warnings(scene) + dose_warnings(dose)
        for warning in told:
            print(f"{scene.name}: warning: {warning}", file=sys.stderr)
    try:
        summary = run(scene, out, end_time=args.end_time, output_interval=args.output_interval,
                      checkpoint_interval=args.checkpoint_every, resume=args.resume,
                      progress=False if args.no_progress else None, measures=measures,
                      record={"case_file": str(args.case), "set": recordable(overrides)},
                      source_check=dose)
    except RunSetupError as exc:
        # raised before the first step: bad schedule or no checkpoint to resume
        raise _UsageError(str(exc)) from None
    except KeyboardInterrupt as exc:
        unsaved = _unsaved(exc)
        if not unsaved and not (out / CHECKPOINT_NAME).is_file():     # before the first step
            unsaved = "nothing was saved"
        print(f"{scene.name}: interrupted at step {scene.state.step} (t = {scene.state.time:.6g} s); "
              + (unsaved if unsaved else f"checkpoint {out / CHECKPOINT_NAME}; continue with --resume"),
              file=sys.stderr)
        return EXIT_INTERRUPTED
    except (GrowthError, SolverError, FloatingPointError, OSError) as exc:
        # the failures of a simulation or of its output (a full disk, a path that
        # became unwritable); anything else is a defect and keeps its traceback
        from .runner import WHERE_NOTE
        what = str(exc) if isinstance(exc, (GrowthError, SolverError)) else f"{type(exc).__name__}: {exc}"
        where = _note(exc, WHERE_NOTE)            # a GrowthError names its step itself
        unsaved = _unsaved(exc)
        print(f"{scene.name}: {where or 'failed'}: {what}; "
              + (unsaved if unsaved else f"last good state (step {scene.state.step}) in "
                 f"{out / CHECKPOINT_NAME}, summary {out / SUMMARY_NAME}"), file=sys.stderr)
        return EXIT_FAILED
    m = summary.get("measures") or {}
    shape = ""
    if "height_ratio" in m and m["height_ratio"] is not None:
        shape = f" Final height / size {m['height_ratio']:.4g}"
        if m.get("gaussian_curvature_centre") is not None:
            shape += f", integrated Gaussian curvature in the centre {m['gaussian_curvature_centre']:.4g} rad"
        if m.get("rolled_angle_deg") is not None:
            shape += f", rolled angle {m['rolled_angle_deg']:.1f} deg"
        shape += "."
    history = summary.get("history") or []
    last = {k: v for k, v in (history[-1] if history else {}).items()
            if k not in ("time", "step", "errors") and isinstance(v, (int, float))}
    if last:
        shape += " At the end: " + ", ".join(f"{k} {v:.4g}" for k, v in last.items()) + "."
    resumed = (f" (resumed from step {summary['resumed_from_step']})"
               if summary.get("resumed_from_step") is not None else "")
    print(f"{summary['case']}: {summary['status']} {summary['steps']} steps{resumed} to "
          f"t = {summary['time']:.6g} s on {summary['elements']} elements in "
          f"{summary['wall_time_s']:.3g} s wall ({summary['seconds_per_step']:.3g} s per step)."
          f"{shape} {summary['frames']} frames ({out / 'frame.pvd'}), checkpoint "
          f"{out / CHECKPOINT_NAME}; summary: {out / SUMMARY_NAME}")
    for warning in summary.get("warnings") or []:
        if warning not in told:
            print(f"{summary['case']}: warning: {warning}", file=sys.stderr)
    return EXIT_OK


def _cmd_mesh(args) -> int:
    from .io import read_surface
    from .mesh import SLIVER_QUALITY, surface_report
    try:
        points, triangles = read_surface(args.file, scale=args.scale, orient=args.orient)
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    r = surface_report(points, triangles)
    size = max(r["extent"])
    ex = " x ".join(f"{v:.4g}" for v in r["extent"])
    lines = [
        f"{args.file}: {r['vertices']} vertices, {r['triangles']} triangles, {r['pieces']} piece"
        f"{'s' * (r['pieces'] != 1)}, {r['boundary_loops']} boundary loop{'s' * (r['boundary_loops'] != 1)} "
        f"({r['boundary_edges']} edges), Euler characteristic {r['euler_characteristic']}",
        f"  extent {ex} m (scale {args.scale:g}), area {r['area']:.4g} m^2",
        f"  edges: shortest {r['edge_min']:.3g}, median {r['edge_median']:.3g}, longest "
        f"{r['edge_max']:.3g} m",
        f"  triangle quality (1 = equilateral): lowest {r['quality_min']:.3f}, {r['slivers']} below "
        f"{SLIVER_QUALITY:g} (slivers: a needle's apex under about 5 deg)",
        f"  thickness at L/t = 100: {size / 100:.3g} m (thickness / median edge "
        f"{size / 100 / r['edge_median']:.2f}); "
        f"at L/t = 1000: {size / 1000:.3g} m",
        "  valid: consistently oriented, manifold, no degenerate triangles"
        + (" (after --orient)" if args.orient else "")]
    print("\n".join(lines))
    return EXIT_OK


def _cmd_render(args) -> int:
    from .render import render_series

    run_dir = Path(args.run_dir)
    if not run_dir.is_dir():
        raise _UsageError(f"run directory {str(run_dir)!r} does not exist")
    try:
        result = render_series(run_dir, scalars=args.scalars, gif=not args.no_gif, every=args.every)
    except ValueError as exc:
        raise _UsageError(str(exc)) from None
    where = result.frames[0].parent if result.frames else run_dir
    gif = f" and {result.gif}" if result.gif is not None else ""
    print(f"rendered {len(result.frames)} frames to {where}{gif}")
    return EXIT_OK


def _cmd_verify(args) -> int:
    tables = plate_tables(quick=args.quick)
    print("\n\n".join(_format_plate_table(s, t) for s, t in tables.items()))
    return EXIT_OK


def _bounded(kind, lowest, *, strict):
    """An argparse type: ``kind`` (int or float) that is finite and > (strict) or >= ``lowest``."""
    noun = "an integer" if kind is int else "a number"

    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {noun}, got {text!r}") from None
        if not (value > lowest if strict else value >= lowest) or value == float("inf"):
            bound = f"{'>' if strict else '>='} {lowest}"
            what = noun if kind is int else "a finite number"
            raise argparse.ArgumentTypeError(f"expected {what} {bound}, got {text!r}")
        return value

    return parse


_positive_int = _bounded(int, 1, strict=False)
_non_negative_int = _bounded(int, 0, strict=False)
_positive_float = _bounded(float, 0, strict=True)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="skfgrow", description="Growth of thin tissue with triangular solid-shells.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser("run", help="run a case script", description="Run a case script "
                       "(a Python file defining build(**overrides) -> Scene).")
    r.add_argument("case", help="case script, e.g. cases/bulge.py")
    r.add_argument("--out", help="output directory (default runs/<case stem>)")
    r.add_argument("--end-time", type=_positive_float, help="simulated end time [s] (default: case)")
    r.add_argument("--output-interval", type=_positive_float,
                   help="simulated time between frames [s] (default: case)")
    r.add_argument("--checkpoint-every", type=_non_negative_int, metavar="N",
                   help="steps between checkpoints, 0 = only at the end (default: case)")
    r.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.npz")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="keyword argument for the case's build(), value as a Python literal "
                        "(repeatable)")
    r.set_defaults(func=_cmd_run)

    o = sub.add_parser("options", help="list a case's options and their values",
                       description="Build a case script and print the options it takes, with "
                       "the values it would run with, and its SceneConfig.")
    o.add_argument("case", help="case script, e.g. cases/bulge.py")
    o.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="as for run: see the values a change would give")
    o.set_defaults(func=_cmd_options)

    m = sub.add_parser("mesh", help="check a mesh file and describe it",
                       description="Read a surface mesh file (any format meshio reads, or VTK PolyData) as a "
                       "scene would (skfgrow.io.read_surface) and describe it: size, pieces, "
                       "boundary, edge lengths, triangle quality; or say what is wrong with it.")
    m.add_argument("file", help="mesh file, e.g. cases/data/petal.obj")
    m.add_argument("--scale", type=_positive_float, default=1.0,
                   help="factor from the file's length unit to metres (default 1)")
    m.add_argument("--orient", action="store_true",
                   help="turn triangles round where they disagree with their neighbours")
    m.set_defaults(func=_cmd_mesh)

    g = sub.add_parser("render", help="render a run's frames to PNGs and a GIF")
    g.add_argument("run_dir", help="run directory holding frame.pvd")
    g.add_argument("--scalars", help="point or cell data to colour by (e.g. g, displacement)")
    g.add_argument("--every", type=_positive_int, default=1, metavar="K", help="every K-th frame")
    g.add_argument("--no-gif", action="store_true", help="PNG frames only")
    g.set_defaults(func=_cmd_render)

    v = sub.add_parser("verify", help="print the square-plate verification tables")
    v.add_argument("--quick", action="store_true", help="coarse meshes only (4x4, 8x8)")
    v.set_defaults(func=_cmd_verify)
    return p


def main(argv=None) -> int:
    """Entry point of the ``skfgrow`` command; returns the exit code."""
    try:
        args = _parser().parse_args(argv)
        return args.func(args)
    except _UsageError as exc:
        print(f"skfgrow: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:        # before a run started (building the scene, its checks)
        print("skfgrow: interrupted before the first step; nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as exc:        # --help
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
