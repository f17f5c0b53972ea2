"""``planner replan PLAN.json --stance K --x X --xd XD [--horizon N] [--out DIR]``: a new plan
from the CoM state the robot is in (:func:`planner.replan`, docs/replanning.md).

The plan is read from its plan.json (it carries its spec); the new plan starts on foothold K
with the apex velocity of the phase curve through (X [m], XD [m/s]), is certified and written
to DIR/plan.json (default: a ``replan`` folder beside PLAN.json).
Exit status: 0 written (its certificate holds), 2 bad input (one line naming the flag or file
and the fix), 3 the state cannot be recovered ("cannot recover: ...") or the new plan fails its
certificate.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..certify.certificate import failure_lines
from ..errors import SpecError
from ..planners.replan import replan
from .common import EXIT_INFEASIBLE, EXIT_OK, say, writable
from .verify import read_plan


def _number(text: str, flag: str, example: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise SpecError(f"must be a finite number, got {text!r}; e.g. {flag} {example}",
                        field=flag)
    return value


def _index(text: str, flag: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise SpecError(f"must be a whole number (a foothold index), got {text!r}; e.g. "
                        f"{flag} 1", field=flag) from None


def _horizon(text: str | None):
    if text is None:
        return None
    if text.strip().lower() in ("inf", "infinity"):
        return math.inf
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise SpecError(f"must be a whole number >= 1 or 'inf', got {text!r}; e.g. "
                        "--horizon 4", field="--horizon")
    return value


def run(args) -> int:
    stance = _index(args.stance, "--stance")
    x, xd = _number(args.x, "--x", "0.35"), _number(args.xd, "--xd", "1.1")
    horizon = _horizon(args.horizon)
    path = Path(args.plan)
    plan, _data = read_plan(path)
    out = writable(Path(args.out) if args.out else path.parent / "replan", "--out",
                   ("plan.json",))
    try:
        new = replan(plan, stance, x, xd, horizon=horizon, recovery=args.recovery)
    except SpecError as exc:
        flag = {"stance": "--stance", "x": "--x", "horizon": "--horizon"}.get(exc.field)
        if flag is None:
            raise SpecError(f"{path}: {exc}", field=None) from exc
        raise SpecError(str(exc).split(": ", 1)[-1], field=flag) from exc
    new = new.verify()
    written = new.save(out / "plan.json")
    report = new.verification
    say(f"replanned from foothold {stance} (x={plan.footholds[stance][0]:.4f} m) at "
        f"apex {new.apex_velocity:.4f} m/s: {len(new.steps)} steps, "
        f"{new.timings.get('replan', math.nan) * 1e3:.1f} ms", args.quiet)
    for warning in new.warnings:
        say(f"  {warning}", args.quiet)
    if not report["ok"]:
        for line in failure_lines(report):
            print(f"{written}: {line}", file=sys.stderr)
        return EXIT_INFEASIBLE
    print(f"wrote {written}")
    return EXIT_OK
