"""``planner animate SPEC [--out DIR] [--fps N] [--speed F] [--format gif|mp4] [--quiet]``: plan
a problem and write DIR/animation.gif (or .mp4) of the CoM moving along its path in time, with
progress lines on stderr while it renders. mp4 needs ffmpeg: asked for without it, exit 2."""

from __future__ import annotations

from ..errors import SpecError
from .common import EXIT_OK, load_spec, out_dir, report_infeasible, say, solve_or_partial, writable


def run(args) -> int:
    if args.fps < 1:
        raise SpecError(f"must be a positive integer, got {args.fps}", field="--fps")
    if not args.speed > 0 or args.speed != args.speed or args.speed == float("inf"):
        raise SpecError(f"must be a positive number, got {args.speed:g}", field="--speed")
    from ..viz.background import use_agg     # the drawing settings: loaded only to draw
    use_agg()                     # files only (Agg, chosen before pyplot): no window
    from ..viz.animate import animate_plan, can_write, plan_timeline   # matplotlib: to draw
    if not can_write(args.format):
        raise SpecError(f"{args.format} needs ffmpeg, which is not installed: install ffmpeg "
                        "or use --format gif", field="--format")
    problem, source = load_spec(args.spec)
    out = writable(out_dir(args, problem))
    say(f"planning {problem.name} ({source})", args.quiet)
    plan, failure = solve_or_partial(problem, quiet=True)
    if not plan.steps:
        return report_infeasible(failure)
    written = animate_plan(plan, out / f"animation.{args.format}", fps=args.fps,
                           fmt=args.format, speed=args.speed,
                           progress=None if args.quiet else say)
    print(f"wrote {written} ({len(plan.steps)} steps, "
          f"{plan_timeline(plan).duration:.2f} s of motion)")
    if failure is not None:
        return report_infeasible(failure)
    return EXIT_OK
