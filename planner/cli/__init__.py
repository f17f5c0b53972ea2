"""The ``planner`` command line: one module per sub-command, and what they share.

``commands`` is the table of sub-commands (name, module, help line, arguments) and ``main`` the
parser and the exit statuses built from it; ``entry`` is the console script, ``signals`` turns
SIGINT and SIGTERM into exceptions, ``common`` holds what the commands share when they run (the
spec, the output folder, progress lines), ``heartbeat`` the progress line of a whole-sequence
planner's search. ``solve``, ``compare``, ``problems``, ``figures``,
``animate``, ``bench``, ``verify``, ``export``, ``sweep``, ``schema`` and ``simulate`` each run
their command (``run(args)``), imported only when it runs.

The top floor: it may import every room of the package; nothing in the package imports it.
``commands``, ``main``, ``common``, ``signals`` and ``entry`` import only the standard library
and :mod:`planner.errors`, so that ``planner --help`` starts without numpy.
"""
