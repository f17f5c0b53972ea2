"""The certificate: the project's independent judge of a written plan.

``planner.certify`` checks a plan document (plan.json, or :meth:`planner.Plan.to_dict`) against
the model alone: it integrates every stance again in time (scipy's DOP853), recomputes every
strain energy, transition, limit, contact and swing, and reports each number with its error.
It may import the plan's document helpers, the spec, the geometry and the model; never the
planners or their phase-curve code (a judge does not reuse what it judges).

``certificate`` (:func:`verify_plan`, :func:`verify_document`), ``document`` (reading the
document), ``integration`` (the stances integrated again), ``energy`` (strain energies),
``contact`` (friction, leg, unilateral), ``schedule`` (timing and swings), ``checks`` (the
check records), ``ode`` (a thin adapter over scipy's DOP853: dense output, events, a cap on
its work) and ``brackets`` (bracketing roots).
"""
