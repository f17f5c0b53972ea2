"""``python -m planner`` runs the command line."""

import sys

if __name__ == "__main__":      # not when a worker process of a sweep re-imports the main module
    from .cli.entry import run

    sys.exit(run())
