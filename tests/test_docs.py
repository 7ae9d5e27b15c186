"""docs/scenarios.md lists exactly the keys that the scenario, sweep and tuning readers accept."""

import importlib.util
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
    gains = {f"controller.{f.name}" for kind in _core.TRACKERS.values() for f in kind.fields if not f.run_period}
    tables = {f"{table}.{key}" for table, keys in TABLES.items() for key in keys}
    expected = {key for key in TOP if key not in {*TABLES, "controller"}} | tables | gains | {"controller.kind"}
    assert documented()["Scenario"] == expected


def test_the_gains_table_is_the_cores_description():
    """The table of gains is made from the core's fields (python docs/settings.py --write)."""
    spec = importlib.util.spec_from_file_location("settings_doc", ROOT / "docs" / "settings.py")
    assert spec is not None and spec.loader is not None
    settings = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(settings)
    assert settings.in_doc() == settings.block()
    assert "| `controller.ktheta` | kanayama | 1/m | 2 | in (0, 1e100] | gain on the heading error |" in settings.table()


def test_the_sweep_and_tuning_tables_list_every_key_their_readers_take():
    assert documented()["Sweep"] == SWEEP | {f"case.{key}" for key in TRACK - CONTROL} | {"case.scenario"}
    assert documented()["Tuning"] == {f"tune.{key}" for key in TUNE} | {f"tune.cost.{key}" for key in COST}
