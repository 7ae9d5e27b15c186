"""Tables as files: CSV whose first line, a comment, gives each column's unit (read it with
``pandas.read_csv(path, comment="#")``, or a table of numbers alone with
``numpy.genfromtxt(path, delimiter=",", names=True)``; a list is a cell of JSON text), and
Parquet, with the units in the schema's metadata, where pyarrow is installed.

Numbers are written in their shortest exact form, so a table read back equals what was written.
"""

from __future__ import annotations

import csv
import importlib.util
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

UNITS_PREFIX = "# units: "


def has_parquet() -> bool:
    """Whether Parquet can be written here (pyarrow is installed)."""
    return importlib.util.find_spec("pyarrow") is not None


def _cell(value: Any) -> Any:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return value


def units_line(units: dict[str, str]) -> str:
    """The comment line that names each column's unit ('-' for none)."""
    return UNITS_PREFIX + ", ".join(f"{name} [{unit or '-'}]" for name, unit in units.items())


class CsvTable:
    """A CSV table written row by row, flushed after each batch of rows (an interrupted writer
    keeps what it wrote): ``units`` maps each column to its unit, in order."""

    def __init__(self, path: Path, units: dict[str, str], *, append: bool = False) -> None:
        self.path, self.columns = path, list(units)
        self.file = path.open("a" if append else "w", newline="", encoding="utf-8")
        self.writer = csv.writer(self.file)
        if not append:
            self.file.write(units_line(units) + "\n")
            self.writer.writerow(self.columns)
            self.file.flush()

    def write(self, rows: Iterable[dict[str, Any]]) -> None:
        for row in rows:
            self.writer.writerow([_cell(row[c]) for c in self.columns])
        self.file.flush()

    def close(self) -> None:
        self.file.close()

    def __enter__(self) -> CsvTable:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


def write_csv(path: Path, units: dict[str, str], rows: Iterable[dict[str, Any]]) -> Path:
    """Writes ``rows`` (dicts with the columns of ``units``) as a CSV table."""
    with CsvTable(path, units) as table:
        table.write(rows)
    return path


def read_csv(path: Path) -> tuple[dict[str, str], list[dict[str, str]]]:
    """The units and the rows (as text) of a table written by :class:`CsvTable`."""
    with path.open(newline="", encoding="utf-8") as file:
        first = file.readline()
        if not first.startswith(UNITS_PREFIX):
            raise ValueError(f"{path} has no units line (its first line must start with '{UNITS_PREFIX.strip()}')")
        reader = csv.reader(file)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path} has no header row")
        cells = [cell.strip() for cell in first[len(UNITS_PREFIX):].split(", ")]
        units = {name: _unit(cell) for name, cell in zip(header, cells, strict=False)}
        rows = [dict(zip(header, row, strict=True)) for row in reader if row]
    return units, rows


def _unit(cell: str) -> str:
    unit = cell.rpartition("[")[2][:-1]
    return "" if unit == "-" else unit


def write_parquet(path: Path, units: dict[str, str], rows: Sequence[dict[str, Any]]) -> Path:
    """Writes ``rows`` as a Parquet table (needs pyarrow), each column's unit in the schema's
    field metadata (``unit``); lists and tables as JSON text."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = {name: [row[name] if not isinstance(row[name], (list, tuple, dict)) else json.dumps(row[name])
                      for row in rows] for name in units}
    table = pa.table(columns)
    fields = [field.with_metadata({"unit": units[field.name]}) for field in table.schema]
    pq.write_table(table.cast(pa.schema(fields)), path)
    return path


__all__ = ["CsvTable", "has_parquet", "read_csv", "units_line", "write_csv", "write_parquet"]
