"""planner: phase-space planning of CoM paths and footstep placements over rough planar terrain.

The public names (README, docs/spec.md) are importable from here, each loaded on first use; the
subpackages hold the rest:
``geometry`` (curves, path, terrain), ``spec`` (YAML specs), ``model`` (dynamics, limits,
reasons), ``phase`` (phase curves, transitions, strain energy), ``compath`` (the CoM path),
``step`` (costs, landscapes, foothold searches), ``results`` (the plan, plan.json, its
trajectory), ``certify`` (the certificate, the independent judge of a plan), ``planners``
(footstep planners, :func:`solve`), ``viz`` (figures), ``sweep`` (many plans on Dask),
``bench`` (benchmarks) and ``cli`` (the command line), in that order from the bottom: each may
import only those before it (tests/test_architecture.py), and each ``__init__`` says what its
room holds. This top module may import every room, each name on first use.
"""

import importlib

from .errors import InfeasibleError, PlannerError, SpecError

#: Where each public name lives; imported on first use, so that ``import planner`` is light
#: (numpy, scipy, CasADi and cvxpy load with the first name that needs them).
_LAZY = {
    "ComPathSpec": ".spec.loader",
    "Gait": ".spec.loader",
    "Problem": ".spec.loader",
    "Robot": ".spec.loader",
    "SolverOptions": ".spec.loader",
    "Waypoint": ".spec.loader",
    "load_problem": ".planners.budget",
    "Terrain": ".geometry.terrain",
    "TerrainModel": ".geometry.terrain",
    "GENERATORS": ".geometry.generators",
    "HermiteSegment": ".geometry.hermite",
    "ComPath": ".geometry.path",
    "Curve": ".geometry.ogh",
    "coh_region": ".geometry.ogh",
    "hermite_curve": ".geometry.ogh",
    "is_single_ogh": ".geometry.ogh",
    "ogh_curve": ".geometry.ogh",
    "ogh_scales": ".geometry.ogh",
    "ogh_scales_qp": ".geometry.ogh_qp",
    "PathPlan": ".compath.planning",
    "plan_com_path": ".compath.planning",
    "G": ".model.dynamics",
    "contact_lever": ".model.dynamics",
    "sagittal_acceleration": ".model.dynamics",
    "Candidates": ".model.limits",
    "CandidateLimit": ".model.limits",
    "Friction": ".model.limits",
    "LegLength": ".model.limits",
    "Limit": ".model.limits",
    "NoStep": ".model.limits",
    "Stance": ".model.limits",
    "StanceLimit": ".model.limits",
    "StepWindow": ".model.limits",
    "StepLimit": ".model.limits",
    "TransitionWindow": ".model.limits",
    "Unilateral": ".model.limits",
    "Reason": ".model.reasons",
    "PhaseCurves": ".phase.curves",
    "phase_curve": ".phase.curves",
    "Transitions": ".phase.transition",
    "step_transitions": ".phase.transition",
    "strain_energy": ".phase.energy",
    "StepCost": ".step.costs",
    "StrainEnergy": ".step.costs",
    "Landscape": ".step.landscape",
    "cost_landscape": ".step.landscape",
    "StepModel": ".step.model",
    "Plan": ".results.plan",
    "StepRecord": ".results.records",
    "PLANNERS": ".planners",
    "Planner": ".planners",
    "register_planner": ".planners",
    "solve": ".planners",
    "replan": ".planners.replan",
    "verify_plan": ".certify.certificate",
    "simulate": ".sim.run",
    "SimResult": ".sim.result",
}

__version__ = "0.1.0"

__all__ = [
    "PlannerError", "SpecError", "InfeasibleError",
    "load_problem", "Problem", "Robot", "Waypoint", "ComPathSpec", "Gait", "SolverOptions",
    "Terrain", "TerrainModel", "GENERATORS", "HermiteSegment", "ComPath",
    "Curve", "ogh_curve", "hermite_curve", "coh_region", "is_single_ogh", "ogh_scales",
    "ogh_scales_qp", "PathPlan", "plan_com_path", "verify_plan",
    "G", "contact_lever", "sagittal_acceleration",
    "Limit", "StanceLimit", "CandidateLimit", "Stance", "Candidates", "StepWindow", "NoStep",
    "StepLimit", "TransitionWindow",
    "LegLength", "Unilateral", "Friction", "Reason",
    "PhaseCurves", "phase_curve", "Transitions", "step_transitions", "strain_energy",
    "StepCost", "StrainEnergy", "Landscape", "StepModel", "cost_landscape", "Plan", "StepRecord",
    "solve", "Planner", "PLANNERS", "register_planner", "replan", "simulate", "SimResult",
]


def __getattr__(name: str):
    """A public name, imported from its module on first use (then cached in the package)."""
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'planner' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
