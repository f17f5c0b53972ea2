"""The sub-commands of ``planner``, as a table: name, module, help line, arguments.

Each row of :data:`COMMANDS` is a :class:`Command`: its name, the module that runs it
(``planner.cli.<module>``, whose ``run(args)`` returns the exit status), its line in ``planner
--help`` and the function that adds its arguments to its parser. The arguments are defined
here, in this light module (the standard library only), so that
``planner --help``, a command's ``--help`` and the parsing of any command line import no
command module: the chosen command's module, and with it numpy, scipy, CasADi or matplotlib,
is imported only when it runs (:meth:`Command.run`).

A new command is a row here (with its ``add_arguments``) and a module with ``run(args)``. The
few library constants an option's help shows are repeated here (tests/cli/test_commands.py
checks that they agree with the library's own), so that showing them loads nothing.
"""

from __future__ import annotations

import argparse
import importlib
import os
from collections.abc import Callable
from pathlib import Path

__all__ = ["Command", "COMMANDS", "command", "FIGURE_FORMATS", "ANIMATION_FORMATS",
           "TRAJECTORY_FORMATS", "DEFAULT_DT", "ROBOT_NAMES", "DEFAULT_TIMESTEP", "FIGURES_OUT", "BENCH_JSON", "OVERRIDE_HELP",
           "add_spec_argument", "add_set_argument", "add_out_argument", "add_quiet_argument",
           "add_format_argument"]


class Command:
    """One sub-command: ``planner NAME`` runs ``planner.cli.MODULE.run(args)``.

    (A plain class, not a dataclass: :mod:`dataclasses` would load :mod:`inspect` with every
    start of the command line.)
    """

    __slots__ = ("name", "module", "help", "add_arguments", "description", "epilog")

    def __init__(self, name: str, module: str, help: str,
                 add_arguments: Callable[[argparse.ArgumentParser], None],
                 description: str | None = None, epilog: str | None = None) -> None:
        self.name = name
        #: The module under :mod:`planner.cli` whose ``run(args) -> int`` runs the command.
        self.module = module
        #: Its line in ``planner --help``.
        self.help = help
        #: Adds the command's arguments to its (sub-)parser.
        self.add_arguments = add_arguments
        #: The text above the arguments in ``planner NAME --help`` (default: ``help``).
        self.description = description
        self.epilog = epilog

    def __repr__(self) -> str:
        return f"Command({self.name!r}, module={self.module!r})"

    @property
    def module_name(self) -> str:
        return f"{__package__}.{self.module}"

    def run(self, args: argparse.Namespace) -> int:
        """Import the command's module (numpy, scipy, CasADi ... load here) and run it."""
        return importlib.import_module(self.module_name).run(args)


# -- the library constants an option shows ----------------------------------------------------------
#: The figure formats (:data:`planner.viz.plots.FIGURE_FORMATS`).
FIGURE_FORMATS = ("png", "pdf", "svg")
#: The animation formats (:data:`planner.viz.animate.FORMATS`).
ANIMATION_FORMATS = ("gif", "mp4")
#: The trajectory formats and default sampling step [s] (:mod:`planner.results.trajectory`).
TRAJECTORY_FORMATS = ("csv", "npz", "json")
DEFAULT_DT = 0.005
#: The default output folder of ``planner figures`` and report of ``planner bench``.
FIGURES_OUT = str(Path("out") / "figures")
BENCH_JSON = str(Path("out") / "bench.json")
#: The robots of ``planner simulate`` (:data:`planner.sim.robots.ROBOTS`) and its default engine
#: step [s] (:data:`planner.sim.run.DEFAULT_TIMESTEP`).
ROBOT_NAMES = ("point", "walker")
DEFAULT_TIMESTEP = 0.001
#: How a ``--set`` item is written (:data:`planner.overrides.OVERRIDE_HELP`).
OVERRIDE_HELP = ("KEY=VALUE, a dotted spec key and a YAML value, e.g. solver.planner=dp, "
                 "gait.apex_velocity=[0.7,1.3], robot.friction=null, "
                 "com_path.waypoints[0].z=1.0")


# -- the arguments the commands share ---------------------------------------------------------------
def add_spec_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="problem spec: a YAML file, or the name of a shipped "
                                     "problem (see planner problems)")


def add_out_argument(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    shown = default or "out/<problem name>"
    parser.add_argument("--out", default=default, help=f"output folder (default {shown})")


def add_quiet_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    """``--set KEY=VALUE`` (repeatable, into ``args.overrides``): spec overrides applied to the
    spec's mapping before validation (:mod:`planner.overrides`)."""
    parser.add_argument("--set", action="append", default=[], dest="overrides",
                        metavar="KEY=VALUE",
                        help=f"override a spec value (repeatable; later ones win): {OVERRIDE_HELP}")


def add_format_argument(parser: argparse.ArgumentParser, what: str = "the figures") -> None:
    """``--format png|pdf|svg`` (default png, into ``args.figure_format``): the file format of
    ``what``."""
    parser.add_argument("--format", choices=FIGURE_FORMATS, default="png", dest="figure_format",
                        help=f"file format of {what} (default png)")


# -- each command's arguments -----------------------------------------------------------------------
def solve_arguments(p: argparse.ArgumentParser) -> None:
    add_spec_argument(p)
    add_set_argument(p)
    add_out_argument(p)
    p.add_argument("--no-figures", action="store_true", help="write plan.json only")
    p.add_argument("--show", action="store_true",
                   help="also open the figures in interactive windows where a display exists "
                        "(a note otherwise); see also planner view")
    add_quiet_argument(p)
    p.add_argument("--reproducible", action="store_true",
                   help="write every timing in plan.json as 0 (and no timings block): the same "
                        "spec gives the same plan.json byte for byte")
    p.add_argument("--export", metavar="FMT", default=None,
                   help="also write DIR/trajectory.FMT (csv, npz or json; planner export)")
    add_format_argument(p)


def compare_arguments(p: argparse.ArgumentParser) -> None:
    add_spec_argument(p)
    add_set_argument(p)
    add_out_argument(p)
    p.add_argument("--steps", action="store_true",
                   help="also compare the grid search with the NLP optimum at every step of "
                        "the greedy-nlp plan (table, compare.json steps, compare_steps.png)")
    p.add_argument("--no-spacing", action="store_true",
                   help="with --steps: skip measuring the grid spacing needed to match the NLP")
    add_quiet_argument(p)
    add_format_argument(p, "compare.png and compare_steps.png")


def problems_arguments(p: argparse.ArgumentParser) -> None:
    """None: the command lists what is shipped."""


def figures_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default=FIGURES_OUT, help=f"output folder (default {FIGURES_OUT})")
    add_format_argument(p)


def animate_arguments(p: argparse.ArgumentParser) -> None:
    add_spec_argument(p)
    add_out_argument(p)
    p.add_argument("--fps", type=int, default=25, help="frames per second (default 25)")
    p.add_argument("--speed", type=float, default=1.0,
                   help="playback speed against real time (default 1; 0.25: slow motion, four "
                        "times slower); every apex and transition gets a frame at any speed")
    p.add_argument("--format", choices=ANIMATION_FORMATS, default="gif",
                   help="gif (default) or mp4 (needs ffmpeg)")
    add_quiet_argument(p)


BENCH_DESCRIPTION = (
    "The \"Performance II\" section ends the table: each target of the issue as a row (median, "
    "target, pass/miss), the same measurement of the baseline release and the ratio baseline / "
    "now. The baseline is the commit planner.bench.BASELINE_COMMIT, checked out by git worktree "
    "add into a temporary folder (removed afterwards) when the package runs from a git checkout, "
    "or the checkout given by --baseline PATH; it is measured in child processes with PYTHONPATH "
    "at it, in the same run, the two trees taking turns. A row the baseline cannot measure (an "
    "API it lacks) says so.")
BENCH_EPILOG = (
    "Performance II rows: import planner and planner solve (with and without figures) as "
    "whole processes on the 36-step problem (planner.bench.SEQUENCE_SPEC, greedy), the "
    "greedy plan in process, foothold refinement per step, the CoM family (4 free "
    "waypoints x 41 heights), dp and nlp; then plan time vs steps, landscape time vs "
    "candidates and dp time vs candidates in reach. --quick: one repeat, no figures row.")


def bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="small sizes, a few repeats")
    p.add_argument("--json", default=BENCH_JSON,
                   help=f"where to write the JSON report (default {BENCH_JSON})")
    p.add_argument("--baseline", metavar="PATH", default=None,
                   help="a checkout of the baseline release for Performance II (default: "
                        "git worktree add of the start commit into a temporary folder)")
    p.add_argument("--only", metavar="FAMILY", default=None,
                   help="run one benchmark family alone, e.g. performance_iii (no other "
                        "section)")
    p.add_argument("--markdown", metavar="FILE", default=None,
                   help="also write the Performance III table as Markdown to FILE (e.g. "
                        "docs/performance.md)")


def verify_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("plan", metavar="PLAN.json", help="a plan written by planner solve")
    add_quiet_argument(p)


def export_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("plan", metavar="PLAN.json", help="a plan written by planner solve")
    p.add_argument("--format", default=None, metavar="FMT",
                   help=f"{' | '.join(TRAJECTORY_FORMATS)} (default: the extension of --out, "
                        "else csv)")
    p.add_argument("--dt", default=str(DEFAULT_DT), metavar="S",
                   help=f"sampling step in seconds (default {DEFAULT_DT})")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="output file (default trajectory.<format> beside PLAN.json)")
    p.add_argument("--no-verify", action="store_true",
                   help="export without certifying the plan first (by default a plan whose "
                        "certificate fails, e.g. a hand-edited foothold, is refused: exit 3)")
    add_quiet_argument(p)


def _cores() -> int:
    """One worker process per core this process may run on
    (:func:`planner.sweep.execute.default_workers`)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                      # not on Linux
        return max(1, os.cpu_count() or 1)


def schema_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default=None, metavar="FILE",
                   help="write the schema to FILE instead of printing it")


def sweep_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("sweep", help="sweep file: base spec and the values to vary, optionally a "
                                 "simulate: section (every plan in the simulation, pushed) "
                                 "(docs/sweep.md; problems/suite.yaml is the benchmark suite)")
    p.add_argument("--out", default=None, help="output folder (default out/<sweep name>); a "
                                               "re-run with the same folder resumes")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help=f"worker processes of the embedded Dask cluster (default: one per "
                        f"core, {_cores()} here)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on an existing Dask cluster, e.g. tcp://HOST:8786 (started with "
                        "dask scheduler and dask worker --nthreads 1)")
    p.add_argument("--retry-errors", action="store_true",
                   help="run again the runs whose rows say error (internal errors)")
    p.add_argument("--dry-run", action="store_true",
                   help="count the runs (and those already done in --out); run nothing")
    p.add_argument("--no-figures", action="store_true", help="no summary.png")
    add_quiet_argument(p)


def _number(flag: str):
    """An argparse type: a float, or a one-line error naming ``flag`` (exit 2)."""
    def parse(text: str) -> float:
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    parse.__name__ = flag
    return parse


def simulate_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", metavar="SPEC|PLAN.json",
                   help="a problem spec (YAML file or shipped name) or a plan.json")
    p.add_argument("--robot", default="point",
                   help=f"the robot: {', '.join(ROBOT_NAMES)} (default point)")
    add_out_argument(p)
    p.add_argument("--friction", type=_number("--friction"), default=None, metavar="MU",
                   help="friction of the ground (default robot.friction; 1.0 where null)")
    p.add_argument("--mass-error", type=_number("--mass-error"), default=0.0, metavar="F",
                   help="the robot is (1 + F) times robot.mass; the controller knows robot.mass")
    p.add_argument("--timestep", type=_number("--timestep"), default=DEFAULT_TIMESTEP,
                   metavar="S", help=f"engine step in (0, 0.01] s (default {DEFAULT_TIMESTEP})")
    p.add_argument("--push", action="append", default=[], metavar="T:DVX[:DVZ]",
                   help="change the body's velocity by (DVX, DVZ) m/s at time T s (repeatable)")
    p.add_argument("--no-replan", action="store_true",
                   help="keep the original plan after a push or a deviation (tracking "
                        "feedback only)")
    p.add_argument("--video", action="store_true", help="also write sim.mp4")
    add_quiet_argument(p)


def replan_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("plan", metavar="PLAN.json", help="a plan written by planner solve")
    p.add_argument("--stance", required=True, metavar="K",
                   help="index of the stance foothold in the plan's footholds (0 = first)")
    p.add_argument("--x", required=True, metavar="X", help="CoM horizontal position now [m]")
    p.add_argument("--xd", required=True, metavar="XD", help="CoM horizontal velocity now [m/s]")
    p.add_argument("--horizon", default=None, metavar="N",
                   help="new footholds at most before re-joining the old plan (default 4; "
                        "'inf': plan again to the goal)")
    p.add_argument("--recovery", action="store_true",
                   help="where no step meeting gait.min_swing_time brings the apex velocity "
                        "back, allow recovery steps of half that swing time")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="output folder (default: 'replan' beside PLAN.json)")
    add_quiet_argument(p)


def view_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", metavar="PLAN.json|SIM.json",
                   help="a plan written by planner solve, or a sim.json of planner simulate "
                        "(with its sim.csv and plan.json beside it)")
    p.add_argument("--out", default=None, metavar="FILE.html",
                   help="the page to write (default view.html beside the file)")
    p.add_argument("--plan", default=None, metavar="PLAN.json",
                   help="with a sim.json: the plan it simulated (default plan.json beside it)")
    add_quiet_argument(p)


#: The sub-commands, in the order ``planner --help`` lists them.
COMMANDS: tuple[Command, ...] = (
    Command("solve", "solve", "plan a problem and write plan.json and figures", solve_arguments),
    Command("compare", "compare", "the planners side by side on one CoM path (--steps: grid "
            "search vs NLP optimum, step by step)", compare_arguments),
    Command("problems", "problems", "list the shipped problems (solve one by its name)",
            problems_arguments),
    Command("figures", "figures", "regenerate counterparts of the paper's Figs. 1-8",
            figures_arguments),
    Command("animate", "animate", "plan a problem and animate the CoM in time",
            animate_arguments),
    Command("bench", "bench", "time the landscape, the NLP and plans against baselines",
            bench_arguments, description=BENCH_DESCRIPTION, epilog=BENCH_EPILOG),
    Command("verify", "verify", "certify a plan.json again (exit 0 holds, 3 fails)",
            verify_arguments),
    Command("export", "export", "a written plan as arrays in time (csv, npz or json)",
            export_arguments),
    Command("sweep", "sweep", "many plans in parallel on Dask: results table, summary",
            sweep_arguments),
    Command("schema", "schema", "the JSON Schema of a problem spec (editor completion and "
            "checks)", schema_arguments),
    Command("replan", "replan", "a new plan from the measured CoM state over a foothold",
            replan_arguments),
    Command("simulate", "simulate", "execute a plan with a robot in MuJoCo (sim.json, sim.csv, "
            "sim.png)", simulate_arguments),
    Command("view", "view", "one HTML page to zoom and scrub: terrain, CoM, footholds, forces "
            "(no network needed)", view_arguments),
)


def command(name: str) -> Command:
    """The row of :data:`COMMANDS` named ``name``."""
    for row in COMMANDS:
        if row.name == name:
            return row
    raise KeyError(f"no command {name!r}; the commands: {', '.join(c.name for c in COMMANDS)}")
