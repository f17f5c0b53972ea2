"""The certificate: the project's independent judge of a written plan.

``planner.certify`` checks a plan document (plan.json, or :meth:`planner.Plan.to_dict`) against
the model alone: it integrates every stance again in time (scipy's DOP853), recomputes every
strain energy, transition, limit, contact and swing, and reports each number with its error.
A judge does not reuse what it judges: it reads the document, not the plan's objects.

``certificate`` (:func:`verify_plan`, :func:`verify_document`), ``document`` (reading the
document), ``consistency`` (the document against itself and its spec), ``integration`` (the
stances integrated again), ``energy`` (strain energies), ``contact`` (friction, leg,
unilateral), ``schedule`` (timing and swings), ``double_support`` (both feet down: times and
both legs), ``foot_radius`` (no foothold within the foot's radius of a turning terrain
vertex), ``checks`` (the check records), ``ode`` (a thin adapter over scipy's DOP853: dense
output, events, a cap on its work) and ``brackets`` (bracketing roots).

It may import ``errors``, ``geometry``, ``spec`` and ``model`` (the swing rule included,
:mod:`planner.model.swing`); never ``phase``, ``compath``, ``step``, ``results`` or the planners
(tests/certify/test_certificate_numerics.py checks it in a fresh process).
"""
