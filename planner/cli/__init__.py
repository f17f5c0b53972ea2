"""The ``planner`` command line: one module per sub-command, and what they share.

``commands`` is the table of sub-commands (name, module, help line, arguments) and ``main`` the
parser and the exit statuses built from it; ``entry`` is the console script (a help request
printed from ``helptext``, the help texts generated from the parser), ``signals`` turns
SIGINT and SIGTERM into exceptions, ``common`` holds what the commands share when they run (the
spec, the output folder, progress lines), ``heartbeat`` the progress line of a whole-sequence
planner's search, ``kinds`` the kinds of file the commands read and write (a file of another
kind named as what it is), ``outputs`` what the commands say of the plans they
read and the files they write (a partial plan's line, the export format, an output folder
that is one run's: its lock, plan.json's ``outputs``, the previous run's files), ``certifier``
the process that loads the certificate's integrator while ``solve`` plans, then certifies the
plan. ``solve``,
``compare``, ``problems``, ``figures``, ``animate``, ``bench``, ``verify``, ``export``,
``sweep``, ``schema``, ``replan``, ``simulate`` and ``view`` each run their command
(``run(args)``), imported only when it runs.

The top floor: it may import every room of the package; nothing in the package imports it.
``commands``, ``main``, ``common``, ``kinds``, ``outputs``, ``signals``, ``helptext`` and ``entry`` import only the
standard library, :mod:`planner.errors` and :mod:`planner.results.io` (itself the standard
library only), so that ``planner --help`` starts without numpy.
"""
