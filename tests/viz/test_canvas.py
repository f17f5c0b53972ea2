"""Figures without pyplot: ``planner solve --no-figures`` loads no matplotlib (nor CasADi, cvxpy,
Dask, MuJoCo: the plan needs numpy, its certificate scipy's DOP853 and nothing else), and the
plan's figures are drawn on Agg canvases with pyplot never loaded."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FLAT = ROOT / "planner" / "problems" / "flat.yaml"

# runs the command line in this interpreter, then prints the heavy modules it loaded
_PROBE = """
import json, sys
from planner.cli.main import main
status = main(sys.argv[1:])
heavy = ("matplotlib", "cvxpy", "dask", "distributed", "mujoco", "casadi", "jsonschema", "PIL")
loaded = sorted({m.split(".")[0] for m in sys.modules if m.split(".")[0] in heavy})
print(json.dumps({"status": status, "loaded": loaded,
                  "pyplot": "matplotlib.pyplot" in sys.modules}))
"""


def _probe(*args: str) -> dict:
    res = subprocess.run([sys.executable, "-c", _PROBE, *args], capture_output=True, text=True,
                         timeout=600, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.slow   # a whole process, about 2 s
def test_solve_without_figures_loads_no_matplotlib(tmp_path):
    out = _probe("solve", str(FLAT), "--out", str(tmp_path), "--no-figures", "--quiet")
    assert out["status"] == 0
    assert (tmp_path / "plan.json").exists()
    assert out["loaded"] == []


@pytest.mark.slow   # a whole process with its figures, a few seconds
def test_solve_with_figures_never_loads_pyplot(tmp_path):
    out = _probe("solve", str(FLAT), "--out", str(tmp_path), "--quiet")
    assert out["status"] == 0
    assert (tmp_path / "plan.png").stat().st_size > 0
    assert not out["pyplot"]


def test_subplots_is_an_agg_figure_outside_pyplot():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from planner.viz.canvas import release, subplots
    fig, axes = subplots(1, 2, figsize=(4, 2), dpi=50, sharey=True)
    assert isinstance(fig.canvas, FigureCanvasAgg)
    assert len(axes) == 2 and axes[0].get_shared_y_axes().joined(axes[0], axes[1])
    fig.canvas.draw()
    assert fig.canvas.buffer_rgba().shape == (100, 200, 4)
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None:                     # another test loaded it: the figure is not its
        assert fig not in map(pyplot.figure, pyplot.get_fignums())
    release(fig)
