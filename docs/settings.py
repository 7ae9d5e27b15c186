"""The gains' table of docs/scenarios.md, read from the core's fields (nonholo._core.TRACKERS
and PARK_FIELDS); ``python docs/settings.py --write`` puts it in place between its markers."""

from __future__ import annotations

import sys
from pathlib import Path

from nonholo import _core

DOC = Path(__file__).parent / "scenarios.md"
BEGIN, END = "<!-- gains: python docs/settings.py --write -->", "<!-- end of gains -->"
ALLOWED = {"gain": "in (0, 1e100]", "positive": "> 0", "non_negative": ">= 0", "positive_or_inf": "> 0 or `inf`",
           "flag": "`true`, `false`"}


def _shown(value: object) -> str:
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, list):
        return "`[" + ", ".join(f"{v:g}" for v in value) + "]`"
    return f"`{value:g}`" if isinstance(value, float) and value == float("inf") else f"{value:g}"


def _allowed(field: _core.Field) -> str:
    if field.kind == "count":
        low, high = field.bounds or (0, 0)
        return f"an integer in [{low}, {high}]" if high < 2**63 else f"an integer >= {low}"
    if field.kind == "gains":
        return f"{field.length} numbers in (0, 1e100]"
    return ALLOWED[field.kind]


def table() -> str:
    """The markdown table: one row per tracker field (but those set at the run's period) and
    per parking gain."""
    rows = ["| key | of | unit | default | allowed | what |", "|---|---|---|---|---|---|"]
    owners = [(f"controller.{f.name}", kind, f) for kind, tracker in _core.TRACKERS.items() for f in tracker.fields
              if not f.run_period] + [(f"park.{f.name}", "park", f) for f in _core.PARK_FIELDS]
    for key, owner, f in owners:
        rows.append(f"| `{key}` | {owner} | {f.unit} | {_shown(f.default)} | {_allowed(f)} | {f.doc} |")
    return "\n".join(rows)


def block() -> str:
    """The table between its markers, as the doc holds it."""
    return f"{BEGIN}\n{table()}\n{END}"


def in_doc() -> str:
    """The block as docs/scenarios.md has it now."""
    text = DOC.read_text(encoding="utf-8")
    return text[text.index(BEGIN):text.index(END) + len(END)]


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        DOC.write_text(DOC.read_text(encoding="utf-8").replace(in_doc(), block()), encoding="utf-8")
    else:
        print(table())
