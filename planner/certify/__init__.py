"""The certificate: the project's independent judge of a written plan.

``planner.certify`` checks a plan document (plan.json, or :meth:`planner.Plan.to_dict`) against
the model alone: it integrates every stance again with its own integrator, recomputes every
strain energy, transition, limit, contact and swing, and reports each number with its error.
It may import the plan's document helpers, the spec, the geometry and the model; never the
planners or their phase-curve code (a judge does not reuse what it judges).

``certificate`` (:func:`verify_plan`, :func:`verify_document`), ``document`` (reading the
document), ``integration`` (the stances integrated again), ``energy`` (strain energies),
``contact`` (friction, leg, unilateral), ``schedule`` (timing and swings), ``double_support``
(both feet down: times and both legs), ``checks`` (the
check records), ``rk`` and ``brackets`` (the integrator and bracketing roots).
"""
