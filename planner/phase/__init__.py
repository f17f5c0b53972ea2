"""Phase space: the CoM's velocity along its path over one stance foot, in the paper's
phase-space formulation (docs/math.md).

``ode`` (the phase ODE), ``curves`` (:class:`PhaseCurves`: the curves of many candidates at
once), ``panels`` (where a curve's panels lie: breaks, grading towards a slow apex, the path's
geometry at their nodes), ``spectral`` (the Chebyshev panels they are held in),
``perturbation`` (the paper's Euler steps, solved over a batch at once), ``transition``
(where two stances meet), ``energy`` (the strain energy S), ``double_support`` (the
sliding-pivot curve with both feet down, its x_td/x_lo solved), ``double_support_newton``
(the same x_td/x_lo by Newton with a fresh Jacobian per iterate: the replanner's),
``symbolic`` (the same in CasADi for the NLPs).

It may import the model, the geometry and :mod:`planner.arrays` (numpy; CasADi for
``symbolic``); never the steps, the planners or the results.
"""
