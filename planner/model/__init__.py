"""The robot's model: the dynamics of the point-mass over its stance foot and its limits.

``dynamics`` (gravity, the sagittal and vertical accelerations, the path-curvature bound),
``limits`` (step window, leg length, friction, stance: the limits a candidate foothold must
meet), ``reasons`` (why a candidate or a step is refused) and ``swing`` (the swing foot's
path from the foothold it leaves to the one it lands on, shared by the plan and the
certificate).

It may import the floors below it (:mod:`planner.errors`, the geometry, the spec's plain
records) and numpy; never the phase curves, the planners or
the results.
"""
