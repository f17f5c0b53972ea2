"""``planner view PLAN.json|SIM.json [--plan PLAN.json] [--out FILE.html]``: one self-contained HTML page to zoom
and scrub instead of reading PNGs (:mod:`planner.viz.view`).

A plan.json shows its terrain, CoM path, footholds, a time slider moving the CoM, the stance leg
and the swing foot, and the ground reaction forces; a sim.json (``planner simulate``) shows the
simulated CoM and forces (sim.csv beside it) against its plan (plan.json beside it, or
``--plan``). The page
carries plotly.js inline: it needs no network. ``--out`` defaults to ``view.html`` beside the
file. Exit status: 0 written, 2 a file that is neither (one line naming it and what is wanted).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import SpecError
from ..results.io import write_atomic
from ..results.plan import Plan
from .common import EXIT_OK, report_written, say
from .verify import read_plan

#: The sim.csv columns the page shows.
SIM_COLUMNS = ("t", "x", "z", "ref_x", "ref_z", "foot_x", "foot_z", "fx", "fz")


def _is_sim(path: Path) -> bool:
    """Whether ``path`` is a sim.json (its ``engine`` and ``reached_goal``)."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return False
    return isinstance(data, dict) and "engine" in data and "reached_goal" in data


def _simulated_plan(sim: Path) -> Path:
    """The plan.json beside a sim.json, else the one its ``plan.file`` names (``planner
    simulate PLAN.json --out DIR`` writes sim.json away from the plan)."""
    beside = sim.with_name("plan.json")
    if beside.is_file():
        return beside
    named = json.loads(sim.read_text(encoding="utf-8")).get("plan", {})
    named = named.get("file") if isinstance(named, dict) else None
    return Path(named) if isinstance(named, str) and named else beside


def _plan(path: Path) -> Plan:
    try:
        return read_plan(path)[0]
    except SpecError as exc:
        raise SpecError(str(exc).replace("this command reads", "planner view reads")) from None


def _sim_samples(path: Path) -> dict[str, np.ndarray]:
    """sim.csv's columns that the page shows."""
    csv = path.with_name("sim.csv")
    try:
        table = np.genfromtxt(csv, delimiter=",", names=True)
    except (OSError, ValueError) as exc:
        raise SpecError(f"{csv}: cannot read the simulation's rows ({exc}); keep sim.csv beside "
                        f"{path.name} (planner simulate writes both)") from exc
    missing = [c for c in SIM_COLUMNS if c not in (table.dtype.names or ())]
    if missing:
        raise SpecError(f"{csv}: no column {', '.join(missing)}; write it again with planner "
                        "simulate")
    return {c: np.atleast_1d(table[c]).astype(float) for c in SIM_COLUMNS}


def run(args) -> int:
    from ..viz.view import view_page          # plotly: loaded only to draw
    source = Path(args.file)
    if source.is_file() and _is_sim(source):
        plan_path = Path(args.plan) if args.plan else _simulated_plan(source)
        if not plan_path.is_file():
            raise SpecError(f"{source}: no plan.json beside it nor at its plan.file; give the "
                            "simulated plan with --plan PLAN.json", field="--plan")
        plan, samples = _plan(plan_path), _sim_samples(source)
        reference = {"x": samples["ref_x"], "z": samples["ref_z"]}
        title = f"{plan.name}: simulated ({source})"
        options = {"force_label": "ground reaction force [N]"}
    else:
        plan, samples, reference, title, options = _plan(source), None, None, None, {}
    if plan.problem is None:
        raise SpecError(f"{source}: the plan has no spec (no terrain to draw); write it with "
                        "planner solve")
    target = Path(args.out) if args.out else source.with_name("view.html")
    if target.is_dir():
        raise SpecError(f"{str(target)!r} is a folder; give a file name", field="--out")
    say(f"drawing {source} ...", args.quiet)
    page = view_page(plan, samples, title, reference, **options)
    report_written([write_atomic(target, page)])
    return EXIT_OK
