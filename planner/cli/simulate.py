"""``planner simulate SPEC|PLAN.json [--robot point|walker] [--out DIR] [--friction MU]
[--mass-error F] [--timestep S] [--push T:DVX[:DVZ] ...] [--no-replan] [--video] [--quiet]``:
a plan executed by a robot in MuJoCo (docs/simulation.md).

A SPEC (a YAML file or a shipped problem's name) is planned first with its own solver settings
and its plan.json written beside sim.json; a PLAN.json (a file whose name ends in ``.json``) is
certified first, and a plan whose certificate fails is refused (exit 3, nothing simulated).
Writes DIR/sim.json, DIR/sim.csv, DIR/sim.png and, with ``--video``, DIR/sim.mp4.

Exit status: 0 the robot completed the plan; 3 it fell, slipped or stopped short (the reason on
stderr; the files are still written), or the plan is infeasible or not certified; 2 bad input
(an unknown robot, ``--push abc``, ``--mass-error -2``, a friction <= 0, a timestep outside
(0, 0.01]: one line).
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import SpecError
from ..results.plan import Plan
from ..sim.drawing import start as start_drawing
from ..sim.robots import ROBOTS
from ..sim.run import check_options, parse_push, simulate
from .common import (EXIT_INFEASIBLE, EXIT_OK, load_spec, out_dir, report_written, say,
                     solve_or_partial, writable)
from .certifier import certified, start as start_certifier
from .progress import Bar
from .verify import read_plan

#: What ``planner simulate`` writes into ``--out``.
SIM_FILES = ("sim.json", "sim.csv", "sim.png", "sim.mp4", "plan.json")


def _plan_file(path: Path) -> Plan:
    """The certified plan of a plan.json; SpecError when unreadable, exit 3 when not certified."""
    return read_plan(path)[0].verify()


def for_robot(problem, robot: str, quiet: bool = False):
    """``problem`` as the simulated robot plans it (:attr:`~planner.sim.robots.RobotSpec.
    prepare`: the walker's foot radius when the spec sets none, its shank's keep-out before
    risers), each change said in one info line."""
    prepare = ROBOTS[robot].prepare
    if prepare is None:
        return problem
    problem, notes = prepare(problem)
    for note in notes:
        say(f"info: {note}", quiet)
    return problem


def run(args) -> int:
    pushes = [parse_push(text) for text in args.push]
    check_options(args.robot, args.timestep, args.friction, args.mass_error)
    source = Path(args.spec)
    drawing = None
    try:
        if source.suffix.lower() == ".json":
            plan = _plan_file(source)
            refusal = _refusal(source, plan)
            if refusal:
                print(refusal, file=sys.stderr)
                return EXIT_INFEASIBLE
            _warn_unprepared(source, plan, args.robot)
            out = writable(Path(args.out) if args.out else Path("out") / f"{plan.name}_sim",
                           files=SIM_FILES)
            drawing = start_drawing(out / "sim.png")    # loads matplotlib while this simulates
            written = []
        else:
            problem, where = load_spec(args.spec)
            problem = for_robot(problem, args.robot, args.quiet)
            out = writable(out_dir(args, problem), files=SIM_FILES)
            say(f"planning {problem.name} ({where})", args.quiet)
            drawing = start_drawing(out / "sim.png")    # loads matplotlib while this plans
            # loads the certificate's integrator while this plans (the drawing's ends closed)
            certifier = start_certifier(drawing.ends() if drawing is not None else ())
            try:
                plan, failure = solve_or_partial(problem, True)
                plan = certified(plan, certifier)  # an ok plan failing it: infeasible
            finally:
                if certifier is not None:
                    certifier.close()
            written = [plan.save(out / "plan.json")]
            if failure is not None or not plan.ok:
                print(f"infeasible: {failure or plan.message}; nothing simulated",
                      file=sys.stderr)
                return EXIT_INFEASIBLE
        say(f"simulating {plan.name} with the {args.robot} robot", args.quiet)
        bar = Bar("simulating", "s", args.quiet)     # simulated seconds, on a terminal only
        try:
            result = simulate(plan, args.robot, timestep=args.timestep, friction=args.friction,
                              mass_error=args.mass_error, pushes=pushes,
                              replan=not args.no_replan, progress=bar.update_to)
        finally:
            bar.close()
        # (the plan.json simulated: planner view SIM.json finds it there)
        result.plan_info["file"] = str((source if not written else written[0]).resolve())
        for push in result.pushes_not_applied:
            print(f"warning: --push {push['time']:g}:{push['dvx']:g}:{push['dvz']:g} not applied: "
                  f"the run ended at t = {result.duration:.3f} s", file=sys.stderr)
        paths = result.save(out, figure=drawing is None, video=args.video)
        if drawing is not None:
            paths = {**paths, "png": drawing.drawn(result)}
        written += [paths[k] for k in ("json", "csv", "png", "mp4") if k in paths]
    finally:
        if drawing is not None:
            drawing.close()
    if not args.quiet:
        print(result.summary())
        report_written(written)
    if not result.completed:
        print(f"{plan.name}: {result.reason}", file=sys.stderr)
        return EXIT_INFEASIBLE
    return EXIT_OK


def _warn_unprepared(source: Path, plan: Plan, robot: str) -> None:
    """One warning line when the plan's spec lacks what the robot's planning adds to a spec
    (:func:`for_robot`): its footholds were not chosen for this robot's feet (the walker's
    round feet and shanks at risers and vertices)."""
    prepare = ROBOTS[robot].prepare
    notes = prepare(plan.problem)[1] if prepare is not None else ()
    if notes:
        print(f"warning: {source} was planned without what planning for the {robot} robot adds "
              f"({'; '.join(notes)}): its feet may touch the ground where the plan does not "
              f"expect; plan the spec with planner simulate SPEC --robot {robot}",
              file=sys.stderr)


def _refusal(source: Path, plan: Plan) -> str | None:
    """Why the certified plan of a plan.json is not simulated (one line), or None."""
    if not plan.verification.get("ok", False):
        failed = [name for name, c in plan.verification.get("checks", {}).items()
                  if c.get("enforced", True) and not c.get("ok")]
        names = ", ".join(failed) or "see planner verify"
        return f"{source}: refused: its certificate fails ({names}); nothing simulated"
    if not plan.ok:
        return f"{source}: refused: the plan is {plan.status} ({plan.message}); nothing simulated"
    if plan.problem is None:
        raise SpecError(f"{source}: the plan has no spec (its terrain is the ground); write it "
                        "with planner solve")
    return None
