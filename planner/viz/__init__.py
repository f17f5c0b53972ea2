"""Figures: the plans drawn with matplotlib.

``plots`` (the plan figures and their files), ``timeline`` (the plan in time), ``figures`` (the
counterparts of the paper's Figs. 1-8; ``paper_data`` plans the paper's problems for them),
``animate`` (the CoM moving, gif or mp4), ``compare`` and ``sweep`` (the figures of ``planner
compare`` and ``planner sweep``), ``layout`` (fixed layouts and the DPI), ``background`` and
``processes`` (drawing in child processes while planning goes on).

It may import the planners, the results and every room below them (matplotlib, numpy); never the
sweeps, the benchmarks or the command line.
"""
