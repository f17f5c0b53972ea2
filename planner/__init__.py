"""planner: phase-space planning of CoM paths and footstep placements over rough planar terrain.

The public names (README, docs/spec.md) are importable from here; the subpackages hold the rest:
``geometry`` (curves, path, terrain), ``model`` (dynamics, limits, reasons), ``phase`` (phase
curves, transitions, strain energy), ``compath`` (the CoM path), ``step`` (costs, landscapes,
foothold searches), ``planners`` (footstep planners, :func:`solve`), ``results`` (the plan,
plan.json, the certificate), ``spec`` (YAML specs), ``viz`` (figures) and ``cli``.
"""

from .errors import InfeasibleError, PlannerError, SpecError
from .spec.loader import ComPathSpec, Gait, Problem, Robot, SolverOptions, Waypoint, load_problem
from .geometry.terrain import Terrain, TerrainModel
from .geometry.generators import GENERATORS
from .geometry.hermite import HermiteSegment
from .geometry.path import ComPath
from .geometry.ogh import Curve, coh_region, hermite_curve, is_single_ogh, ogh_curve, ogh_scales, ogh_scales_qp
from .compath.planning import PathPlan, plan_com_path
from .model.dynamics import G, contact_lever, sagittal_acceleration
from .model.limits import (Candidates, CandidateLimit, Friction, LegLength, Limit, NoStep,
                           Stance, StanceLimit, StepWindow, Unilateral)
from .model.reasons import Reason
from .phase.curves import PhaseCurves, phase_curve
from .phase.transition import Transitions, step_transitions
from .phase.energy import strain_energy
from .step.costs import StepCost, StrainEnergy
from .step.landscape import Landscape, cost_landscape
from .step.model import StepModel
from .results.plan import Plan
from .results.records import StepRecord
from .planners import PLANNERS, Planner, register_planner, solve
from .results.certificate import verify_plan

__version__ = "0.1.0"

__all__ = [
    "PlannerError", "SpecError", "InfeasibleError",
    "load_problem", "Problem", "Robot", "Waypoint", "ComPathSpec", "Gait", "SolverOptions",
    "Terrain", "TerrainModel", "GENERATORS", "HermiteSegment", "ComPath",
    "Curve", "ogh_curve", "hermite_curve", "coh_region", "is_single_ogh", "ogh_scales",
    "ogh_scales_qp", "PathPlan", "plan_com_path", "verify_plan",
    "G", "contact_lever", "sagittal_acceleration",
    "Limit", "StanceLimit", "CandidateLimit", "Stance", "Candidates", "StepWindow", "NoStep",
    "LegLength", "Unilateral", "Friction", "Reason",
    "PhaseCurves", "phase_curve", "Transitions", "step_transitions", "strain_energy",
    "StepCost", "StrainEnergy", "Landscape", "StepModel", "cost_landscape", "Plan", "StepRecord",
    "solve", "Planner", "PLANNERS", "register_planner",
]
