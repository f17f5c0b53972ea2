"""``planner verify PLAN.json [--quiet]``: certify a written plan again, from the file alone.

Exit status: 0 when the certificate holds, 3 when it does not (one line per failed check on
stderr: the check, the plan.json field, the value and its tolerance), 2 when the file cannot
be read as a plan (missing, not JSON, not a plan object).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..results.certificate import failure_lines
from ..results.plan import Plan
from .common import EXIT_INFEASIBLE, EXIT_OK, EXIT_SPEC, add_quiet_argument, say

#: The keys without which a mapping is not a plan at all (exit 2 rather than a failed check).
PLAN_KEYS = ("status", "com_path", "footholds", "steps")


def register(sub) -> None:
    p = sub.add_parser("verify", help="certify a plan.json again (exit 0 holds, 3 fails)")
    p.add_argument("plan", metavar="PLAN.json", help="a plan written by planner solve")
    add_quiet_argument(p)
    p.set_defaults(func=run)


def read(path: Path) -> tuple[dict | None, str]:
    """The plan.json mapping, or None and why it is not one."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"{path}: cannot read: {exc.strerror if isinstance(exc, OSError) else exc}"
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        return None, f"{path}: not JSON: {exc}"
    if not isinstance(data, dict) or not all(k in data for k in PLAN_KEYS):
        return None, f"{path}: not a plan object (plan.json needs {', '.join(PLAN_KEYS)})"
    return data, ""


def run(args) -> int:
    path = Path(args.plan)
    data, why = read(path)
    if data is None:
        print(why, file=sys.stderr)
        return EXIT_SPEC
    try:
        plan = Plan.from_dict(data)
    except Exception as exc:  # noqa: BLE001 - any unreadable field: the file is not a plan
        print(f"{path}: not a readable plan: {type(exc).__name__}: {exc}", file=sys.stderr)
        return EXIT_SPEC
    report = plan.verify().verification
    if report["ok"]:
        say(f"{path}: certificate holds ({len(report['checks'])} checks, "
            f"{report['seconds']:.3f} s)", args.quiet)
        return EXIT_OK
    for line in failure_lines(report):
        print(f"{path}: {line}", file=sys.stderr)
    return EXIT_INFEASIBLE
