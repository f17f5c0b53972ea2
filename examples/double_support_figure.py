"""Plan step_up with 0.1 s of double support per step and draw docs/figures/double_support.png:
the swing foot over the terrain, the sagittal phase and each leg's vertical force, the double
supports shaded (docs/double_support.md).

    python examples/double_support_figure.py [OUT.png]
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import yaml

import planner
from planner.viz.double_support import plot_double_support
from planner.viz.plots import save_figure

ROOT = Path(__file__).resolve().parents[1]
DURATION = 0.1


def main(out: Path) -> None:
    spec = yaml.safe_load((ROOT / "problems" / "step_up.yaml").read_text())
    spec["gait"]["double_support"] = DURATION
    spec["solver"] = {"planner": "greedy", "foot_search": "grid"}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plan = planner.solve(planner.load_problem(spec))
    peaks = [sw.peaks() for sw in plan.swings()]
    path = save_figure(plot_double_support(plan, name="step_up"), out)
    print(f"{path}: {len(plan.steps)} steps, swings' horizontal peaks up to "
          f"{max(p['peak_speed'] / p['min_jerk_speed'] for p in peaks):.3f}x speed, "
          f"{max(p['peak_acceleration'] / p['min_jerk_acceleration'] for p in peaks):.3f}x "
          f"acceleration of the minimum-jerk profile, vertical up to "
          f"{max(p['peak_vertical_acceleration'] for p in peaks):.0f} m/s^2")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "figures" / "double_support.png")
