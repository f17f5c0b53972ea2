"""Figures: the plans drawn with matplotlib (and one interactive page with plotly).

``plots`` (the plan figures and their files), ``phase_portrait`` (phase.png, double supports
marked), ``double_support`` (the figure of a plan with double support: swing feet, phase and
each leg's force), ``timeline`` (the plan in time), ``figures`` (the
counterparts of the paper's Figs. 1-8; ``paper_data`` plans the paper's problems for them),
``animate`` (the CoM moving, gif or mp4), ``compare`` and ``sweep`` (the figures of ``planner
compare`` and ``planner sweep``), ``push_map`` (the push-recovery heat map of ``planner
sweep``), ``layout`` (fixed layouts and the DPI), ``canvas`` (figures on the Agg canvas, no
pyplot), ``background`` and
``processes`` (drawing in child processes while planning goes on), ``view`` (one self-contained
HTML page of a plan or a simulation: zoom, pan and a time slider; plotly), ``show`` (the plan's
figures in windows where a display exists).

It may import the planners, the results and every room below them (matplotlib, plotly, numpy); never the
sweeps, the benchmarks or the command line.
"""
