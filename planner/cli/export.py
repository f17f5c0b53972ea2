"""``planner export PLAN.json [--format csv|npz|json] [--dt S] [--out FILE] [--no-verify]``: a
written plan as controller-ready arrays in time (:meth:`planner.Plan.trajectory`).

The plan is certified first (:meth:`planner.Plan.verify`, as ``planner verify``): a plan whose
certificate fails (a hand-edited foothold, a changed velocity) is refused, exit 3, one line per
failed check; ``--no-verify`` exports it anyway.

The CoM state and accelerations, the stance foot, the ground reaction force per unit mass and
the swing foot, every ``--dt`` seconds (default 0.005) and at every apex and transition, with
the contact schedule (npz, json). ``--out`` defaults to ``trajectory.<format>`` beside the plan.
The format follows the extension of ``--out`` when ``--format`` is not given; both given and
disagreeing is bad input. Exit status: 0 written, 2 bad input (an option, or a file that is no
readable plan: one line naming it and the fix), 3 the certificate fails (nothing written) or a
partial plan (status infeasible: written as far as it goes, and "partial plan, certified up to
step k, infeasible at ...").
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from .. import __version__
from ..certify.certificate import failure_lines
from ..errors import SpecError
from ..results.io import NotRegularFile, refuse_irregular
from ..results.plan import Plan
from ..results.trajectory import DEFAULT_DT, FORMATS, write_trajectory
from .common import EXIT_INFEASIBLE, EXIT_OK, EXIT_SPEC, printable
from .outputs import export_format, partial_line
from .verify import read_plan


def check_format(fmt: str, option: str = "--format") -> str:
    """The export format, or a one-line SpecError naming ``option``."""
    if fmt not in FORMATS:
        raise SpecError(f"unknown format {fmt!r}; use one of {', '.join(FORMATS)}", field=option)
    return fmt


def check_dt(text: str) -> float:
    """``--dt`` as a positive number of seconds, or a one-line SpecError."""
    try:
        dt = float(text)
    except ValueError:
        dt = math.nan
    if not (math.isfinite(dt) and dt > 0):
        raise SpecError(f"must be a positive number of seconds, got {text!r}; e.g. --dt 0.005",
                        field="--dt")
    return dt


def export_plan(plan: Plan, target: Path, fmt: str, dt: float = DEFAULT_DT,
                version: str | None = None) -> Path:
    """Write ``plan``'s trajectory to ``target`` as ``fmt``; a ``dt`` too small for the plan is
    bad input (``--dt``), and so is a ``target`` that is not a regular file (``--out``)."""
    try:
        refuse_irregular(target)
    except NotRegularFile as exc:
        raise SpecError(f"{str(target)!r} is {exc.kind}, not a regular file, and is never "
                        "replaced; give a file name", field="--out") from exc
    try:
        traj = plan.trajectory(dt)
    except ValueError as exc:
        if "dt" in str(exc):
            raise SpecError(str(exc), field="--dt") from exc
        raise
    meta = {"problem": plan.name, "status": plan.status, "dt": dt,
            "planner_version": version or __version__}
    return write_trajectory(traj, target, fmt, meta)


def _certificate(plan: Plan, path: Path) -> dict:
    """The plan's certificate (its ``verification``); one that cannot follow the document fails,
    saying why on stderr."""
    try:
        return plan.verify().verification
    except Exception as exc:  # noqa: BLE001 - a document the certificate cannot follow
        print(f"{path}: the certificate cannot read the plan: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        return {"ok": False, "checks": {}}


def _refuse(report: dict, path: Path) -> int:
    """One line per failed check on stderr and the way past it (``--no-verify``): exit 3."""
    for line in failure_lines(report):
        print(f"{path}: {line}", file=sys.stderr)
    print(f"{path}: not exported: the plan fails its certificate (planner verify {path}); "
          "write it again with planner solve, or export it anyway with --no-verify",
          file=sys.stderr)
    return EXIT_INFEASIBLE


def run(args) -> int:
    fmt = export_format(None if args.format is None else check_format(args.format), args.out,
                        FORMATS)
    dt = check_dt(args.dt)
    path = Path(args.plan)
    plan, data = read_plan(path)
    report = None if getattr(args, "no_verify", False) else _certificate(plan, path)
    if report is not None and not report["ok"]:
        return _refuse(report, path)
    target = Path(args.out) if args.out else path.parent / f"trajectory.{fmt}"
    version = data.get("planner_version") if isinstance(data.get("planner_version"), str) else None
    try:
        written = export_plan(plan, target, fmt, dt, version)
    except SpecError:
        raise
    except (ValueError, KeyError, TypeError, IndexError) as exc:
        print(f"{path}: cannot follow the plan in time: {exc}; write it again with planner "
              "solve", file=sys.stderr)
        return EXIT_SPEC
    print(printable(f"wrote {written} ({fmt}, {plan.duration:.4g} s of motion, dt {dt:g} s)"))
    if not plan.ok:     # exported as far as it goes, but it is no plan to the goal
        held = (report if report is not None else _certificate(plan, path)).get("ok", False)
        print(printable(f"{path}: {partial_line(plan, held)} (exported as far as it goes)"),
              file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK
