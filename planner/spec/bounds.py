"""What a spec may ask for: the accepted choices, and the bounds on input size and work
(docs/spec.md, "Limits on input")."""

from __future__ import annotations

# (the limits of reading a file, and of a terrain's vertices, where they are applied)
from ..geometry.terrain import MAX_TERRAIN_POINTS  # noqa: F401
from ..yaml_io import MAX_FILE_BYTES, MAX_MAGNITUDE, MAX_YAML_DEPTH, MAX_YAML_NODES  # noqa: F401

#: Most candidate footholds per step, (max - min step length) / grid_step [-].
MAX_GRID_CANDIDATES = 100_000
#: Largest ``com_path.z_samples`` [-] (the path family evaluates z_samples^2 curves per segment).
MAX_Z_SAMPLES = 1001
#: Largest ``gait.max_steps``, ``solver.ipopt_max_iter``, ``solver.perturbation_steps`` and
#: ``solver.velocity_levels`` [-].
MAX_STEPS = 100_000
MAX_IPOPT_ITER = 1_000_000
MAX_PERTURBATION_STEPS = 1_000_000
MAX_VELOCITY_LEVELS = 101

PHASES = ("exact", "perturbation")
TRANSITIONS = ("root", "polyfit")
FOOT_SEARCHES = ("grid", "nlp")
PATH_SEARCHES = ("family", "nlp")
TIE_BREAKS = ("progress", "nearest")
FOOT_SOLVERS = ("newton", "ipopt")
DOUBLE_SUPPORT_PROFILES = ("smoothstep", "linear")
#: The built-in planners (``solver.planner``; a user may register more in Python).
PLANNER_NAMES = ("greedy", "dp", "nlp")

#: The slowest apex velocity supported [m/s]. The CoM crawls over its foot near an unstable
#: equilibrium: the stance times grow like log(1/v) and the integrated times' errors with them,
#: so below this neither the plan's timing nor its certificate is to be trusted.
MIN_APEX_VELOCITY = 0.01
