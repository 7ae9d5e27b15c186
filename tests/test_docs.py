"""docs/scenarios.md lists exactly the keys that the scenario, sweep and tuning readers accept."""

import re

from conftest import ROOT
from nonholo import _core
from nonholo.scenario import CONTROL, TABLES, TOP
from nonholo.sweep import SWEEP, TRACK
from nonholo.tune import COST, TUNE


def documented() -> dict[str, set[str]]:
    """The keys in the first column of each section's tables, by section."""
    sections: dict[str, set[str]] = {}
    section = ""
    for line in (ROOT / "docs" / "scenarios.md").read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
        elif (key := re.match(r"\| `([^`]+)` \|", line)) is not None:
            sections.setdefault(section, set()).add(key.group(1))
    return sections


def test_the_scenario_table_lists_every_key_the_reader_takes():
    gains = {f"controller.{name}" for kind, defaults in _core.controller_defaults().items() if kind != "posture"
             for name in defaults if name != "period"}
    tables = {f"{table}.{key}" for table, keys in TABLES.items() for key in keys}
    expected = {key for key in TOP if key not in {*TABLES, "controller"}} | tables | gains | {"controller.kind"}
    assert documented()["Scenario"] == expected


def test_the_sweep_and_tuning_tables_list_every_key_their_readers_take():
    assert documented()["Sweep"] == SWEEP | {f"case.{key}" for key in TRACK - CONTROL} | {"case.scenario"}
    assert documented()["Tuning"] == {f"tune.{key}" for key in TUNE} | {f"tune.cost.{key}" for key in COST}
