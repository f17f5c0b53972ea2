"""The examples and the tour notebook run as shipped."""

from __future__ import annotations

import json
import runpy
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))
#: Examples that take about a second or more (the quick selection stays under 30 s); the
#: extension examples' behaviour is checked in tests/planners/test_extensions.py.
SLOW_EXAMPLES = {"custom_cost.py", "custom_terrain.py", "custom_planner.py", "apex_sweep.py",
                 "grid_vs_nlp.py", "suite_table.py", "double_support_figure.py"}


def test_examples_are_present():
    names = {p.name for p in EXAMPLES}
    assert {"build_in_code.py", "grid_vs_nlp.py", "apex_sweep.py", "custom_cost.py"} <= names


@pytest.mark.parametrize("script", [pytest.param(p, marks=pytest.mark.slow)
                                    if p.name in SLOW_EXAMPLES else p for p in EXAMPLES],
                         ids=lambda p: p.name)
def test_example_runs(script, monkeypatch, capsys):
    monkeypatch.setattr(sys, "argv", [str(script)])
    monkeypatch.setenv("MPLBACKEND", "Agg")
    runpy.run_path(str(script), run_name="__main__")
    assert capsys.readouterr().out.strip()
    plt.close("all")


def _notebook():
    return json.loads((ROOT / "examples" / "tour.ipynb").read_text(encoding="utf-8"))


def test_tour_notebook_is_valid_nbformat4():
    nb = _notebook()
    assert nb["nbformat"] == 4 and isinstance(nb["metadata"], dict)
    kinds = {c["cell_type"] for c in nb["cells"]}
    assert kinds == {"markdown", "code"}
    for cell in nb["cells"]:
        assert isinstance(cell["source"], list) and all(isinstance(s, str) for s in cell["source"])
        if cell["cell_type"] == "code":
            assert cell["outputs"] == [] and "execution_count" in cell
            compile("".join(cell["source"]), "tour.ipynb", "exec")


@pytest.mark.slow
def test_tour_notebook_code_runs(monkeypatch):
    monkeypatch.chdir(ROOT / "examples")
    src = "\n".join("".join(c["source"]) for c in _notebook()["cells"]
                    if c["cell_type"] == "code")
    exec(compile(src, "tour.ipynb", "exec"), {"__name__": "tour"})
    plt.close("all")
