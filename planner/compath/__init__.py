"""The CoM path: the smooth curve the centre of mass follows over the terrain.

``planning`` (:func:`plan_com_path`, :class:`PathPlan`) plans it from the spec's waypoints:
``chain`` the chain of Hermite segments through them, ``family`` the one-parameter family
optimum, ``nlp`` the CasADi NLP that shortens it within the corridor (``corridor``), ``length``
its arc length.

It may import the geometry, the model, :mod:`planner.caching` and :mod:`planner.errors`
(numpy; CasADi only for the NLP); never the phase curves, the steps or anything above them.
"""
