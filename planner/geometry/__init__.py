"""Plane geometry: terrain, curves and the CoM path's graph, as pure maths.

``terrain`` (:class:`Terrain`: height, slope and kinks of the ground), ``generators`` (the
shipped terrain models) and ``bridge`` (the ground the CoM corridor follows over holes); ``ogh``, ``hermite``, ``cubic`` and ``polynomial`` (the optimised
geometric Hermite curves and their pieces; ``ogh_symbolic`` the same curves in CasADi for the
path NLP, ``ogh_qp`` the OGH step as the paper's QP), ``path`` (:class:`ComPath`, the path as a graph z(x)),
``graph`` (its derivatives), ``backend`` (numpy or CasADi, by the values' type), ``profile``
(a height profile from vertices, two at one x a vertical riser, or from a CSV file: the room's
one reader of a file).

The bottom floor above :mod:`planner.errors`, :mod:`planner.yaml_io` (its size limit),
:mod:`planner.caching` and :mod:`planner.arrays`:
it may import only those (numpy; CasADi and cvxpy on first use, by the functions that need
them).
"""
