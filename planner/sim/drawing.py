"""sim.png of ``planner simulate``, drawn by a process that loads matplotlib while this one
plans and simulates.

:func:`start` forks the drawing process (Linux, more than one CPU, no other thread:
:func:`planner.viz.processes.can_fork`; otherwise it returns None and the figure is drawn here,
as :meth:`planner.sim.result.SimResult.save` draws it). That process imports matplotlib and the
figure's module at once, then waits for the run's result; :meth:`SimDrawing.drawn` sends it
(pickled), and the other process draws :func:`planner.sim.figure.sim_figure` into a temporary
file beside sim.png, which this one renames onto sim.png: the same bytes as drawn here. Should
the drawing process fail or the result not pickle, the figure is drawn here, which raises what
drawing raises. Stopped (the command fails or is interrupted), the drawing process removes its
temporary file and sim.png is left as it was.
"""

from __future__ import annotations

import os
import pickle
from pathlib import Path

from ..viz.processes import Channel, Temporaries, can_fork, cpus, receive


def start(path, others=()) -> "SimDrawing | None":
    """A :class:`SimDrawing` of the PNG ``path``, started now; None where the figure is drawn
    in this process. ``others``: this process's other children's pipe ends (closed there)."""
    if not can_fork() or cpus() < 2:
        return None
    try:
        return SimDrawing(path, others)
    except OSError:         # no temporary file, pipe or process to be had: drawn here
        return None


class SimDrawing(Channel):
    """The process drawing sim.png (module docstring)."""

    def __init__(self, path, others=()) -> None:
        self.path = Path(path)
        super().__init__(_serve, self.path, others=others)

    def drawn(self, result) -> Path:
        """sim.png of ``result`` written (by the drawing process, or here if it failed)."""
        tmp = None
        if self.pid is not None:
            try:
                self.send(result)
                data = self.answer()
                tmp = pickle.loads(data) if data else None
            except Exception:   # noqa: BLE001 (no pickle, the process gone): drawn here
                tmp = None
            finally:
                self.close()
        if tmp is None:
            from .figure import save_figure  # noqa: PLC0415 - matplotlib loads on first use
            return save_figure(result, self.path)
        return Temporaries.adopt([self.path], [tmp]).publish()[0]


def _serve(path: Path, store: int, commands: int, report: int, parents) -> None:
    """The drawing process: matplotlib loaded, then the result received and drawn into a
    temporary file, whose name is the report; ``parents``: pipe ends closed here."""
    for fd in parents:
        os.close(fd)
    from .figure import sim_figure  # noqa: PLC0415 (matplotlib: loaded here while the parent runs)
    result = receive(commands, store)
    with Temporaries([path]) as temps:
        sim_figure(result).savefig(temps.files[0], format="png")
        os.write(report, pickle.dumps(str(temps.files[0])))
        temps.release()
