"""The plan: what the planners return and what is written of it.

``plan`` (:class:`Plan`, its steps and summary), ``records`` (the per-step records),
``serialize`` and ``io`` (plan.json, atomic writes), ``trajectory`` (the plan in time, ``planner
export``), ``swing`` (the swing foot), ``ds_samples``
(the trajectory's double-support samples), ``report`` (tables), ``uncertified`` (a plan the
certificate rejects).

It may import the steps, the phase curves, the model, the geometry and the spec; never the
planners. Two lazy, one-line upward calls: :meth:`Plan.verify` loads :mod:`planner.certify`
(the judge sits above what it judges) and :meth:`Plan.plot` loads :mod:`planner.viz`.
"""
