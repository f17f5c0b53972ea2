"""planner: phase-space planning of CoM paths and footstep placements over rough planar terrain.

The public names (CONTRACT.md) are importable from here; the modules hold the rest.
"""

from .errors import InfeasibleError, PlannerError, SpecError
from .spec import ComPathSpec, Gait, Problem, Robot, SolverOptions, Waypoint, load_problem
from .terrain import Terrain
from .terrain_generators import GENERATORS
from .hermite import HermiteSegment
from .path import ComPath
from .ogh import Curve, coh_region, hermite_curve, is_single_ogh, ogh_curve, ogh_scales, ogh_scales_qp
from .path_planning import PathPlan, plan_com_path
from .dynamics import G, contact_lever, sagittal_acceleration
from .phase import PhaseCurves, phase_curve
from .transition import Transitions, step_transitions
from .energy import strain_energy
from .landscape import Landscape, StepModel, cost_landscape
from .plan import Plan, StepRecord
from .planning import solve
from .verify import verify_plan

__version__ = "0.1.0"

__all__ = [
    "PlannerError", "SpecError", "InfeasibleError",
    "load_problem", "Problem", "Robot", "Waypoint", "ComPathSpec", "Gait", "SolverOptions",
    "Terrain", "GENERATORS", "HermiteSegment", "ComPath",
    "Curve", "ogh_curve", "hermite_curve", "coh_region", "is_single_ogh", "ogh_scales",
    "ogh_scales_qp", "PathPlan", "plan_com_path", "verify_plan",
    "G", "contact_lever", "sagittal_acceleration",
    "PhaseCurves", "phase_curve", "Transitions", "step_transitions", "strain_energy",
    "Landscape", "StepModel", "cost_landscape", "Plan", "StepRecord", "solve",
]
