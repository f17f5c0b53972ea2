"""The robot's model: the dynamics of the point-mass over its stance foot and its limits.

``dynamics`` (gravity, the sagittal and vertical accelerations, the path-curvature bound),
``limits`` (step window, leg length, friction, stance: the limits a candidate foothold must
meet) and ``reasons`` (why a candidate or a step is refused).

It may import the floors below it (:mod:`planner.errors`, the geometry, the spec's plain
records) and numpy, and today imports none of them; never the phase curves, the planners or
the results.
"""
