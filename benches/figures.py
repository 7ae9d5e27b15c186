"""Figures: the wall time of the default run's PNG and of its animation (GIF), median of three,
against the issue's budget of the PNG's time × frames / 10.

    python benches/figures.py [--write]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from _report import machine, report, timed
from nonholo.nav import navigate
from nonholo.plot import animate_navigation, navigation_frames, plot_navigation
from nonholo.scenario import default_scenario


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", action="store_true", help="write the table to docs/benchmarks.md")
    args = parser.parse_args()
    result = navigate(default_scenario())
    frames = len(navigation_frames(result))
    with tempfile.TemporaryDirectory() as scratch:
        png, _ = timed(lambda: plot_navigation(result).savefig(Path(scratch) / "run.png", dpi=110), 3)
        gif, _ = timed(lambda: animate_navigation(result, str(Path(scratch) / "run.gif")), 3)
    lines = [
        "## Figures of a run",
        "",
        f"The default scenario's run, median of 3 ({machine()}). `python benches/figures.py`",
        "",
        "| figure | frames | wall time [s] | budget: PNG × frames / 10 [s] |",
        "|---|---:|---:|---:|",
        f"| run.png | 1 | {png:.2f} | — |",
        f"| run.gif | {frames} | {gif:.2f} | {png * frames / 10:.2f} |",
    ]
    report("figures", lines, write=args.write)


if __name__ == "__main__":
    main()
