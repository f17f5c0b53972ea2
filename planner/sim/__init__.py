"""The simulation room: plans executed by robots in the MuJoCo physics engine.

What it holds: the ground built from a plan's terrain (:mod:`~planner.sim.ground`), the
reference a controller tracks, sampled from the plan in time (:mod:`~planner.sim.reference`),
the :class:`~planner.sim.controller.Controller` protocol every controller meets, the robot
models and their controllers (the ``point`` robot: :mod:`~planner.sim.point`, its model
:mod:`~planner.sim.point_model`; the articulated ``walker``: its model
:mod:`~planner.sim.walker_model`, its reference :mod:`~planner.sim.walker_reference`, its
whole-body QP :mod:`~planner.sim.wbc` and its controller :mod:`~planner.sim.walker_control`; the
registry :data:`~planner.sim.robots.ROBOTS`), the run loop that steps the engine, reads its
contacts and detects touchdowns, slip, falls and apexes (:mod:`~planner.sim.run`; its contact
measures :mod:`~planner.sim.measures`), the result and its files sim.json, sim.csv, sim.png,
sim.mp4 (:mod:`~planner.sim.result`, :mod:`~planner.sim.figure`, :mod:`~planner.sim.video`;
sim.png drawn by a forked process while ``planner simulate`` plans and runs:
:mod:`~planner.sim.drawing`), the point robot's path-holding force law
(:mod:`~planner.sim.tracking`), when to replan in a run (:mod:`~planner.sim.replanning`), the
largest push survived (:mod:`~planner.sim.push_recovery`), the sweep runs that simulate their
plans (:mod:`~planner.sim.sweep_runs`, a sweep file's ``simulate:`` section) and a speed measure
for ``planner bench`` (:mod:`~planner.sim.bench_hooks`). docs/simulation.md describes it all.

What it may import: the sweeps (:mod:`planner.sweep`, whose runs it extends), the plans
(:mod:`planner.results`, :mod:`planner.planners` to plan a spec), the figures' processes
(:mod:`planner.viz.processes`), the model (:mod:`planner.model`), geometry
(:mod:`planner.geometry`), the spec (:mod:`planner.spec`), the errors, and the engine
(``mujoco``), numpy, matplotlib and imageio. Never the command line (:mod:`planner.cli` imports
this room, not the reverse).
"""
