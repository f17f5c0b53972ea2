"""One step: choosing the next foothold given the CoM path and the current stance.

``costs`` (the costs of a step), ``landscape`` (a cost over all candidate footholds),
``grid`` (the grid search), ``newton`` and ``refine`` (refining a foothold), ``foot_nlp`` (the
same with CasADi's Ipopt), ``sequence_nlp`` (the whole-sequence NLP), ``chain_newton`` (Newton
on a chain of footholds, the nlp planner's default solver), ``contact`` (contact
forces), ``model`` (a step's problem), ``select`` (picking among candidates), ``double_support`` (each candidate's
double support).

It may import the phase curves, the model, the geometry, :mod:`planner.arrays`,
:mod:`planner.caching` and :mod:`planner.errors` (numpy; CasADi for the NLPs); never the
results or the planners.
"""
