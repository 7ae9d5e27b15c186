"""Tables as files: CSV whose first line, a comment, gives each column's unit (read it with
``pandas.read_csv(path, comment="#")``, or a table of numbers alone with
``numpy.genfromtxt(path, delimiter=",", names=True, skip_header=1)``; a list is a cell of JSON
text), and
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

from nonholo.files import output_file

UNITS_PREFIX = "# units: "
CHUNK = 65536
"""Rows converted to text at a time."""


def has_parquet() -> bool:
    """Whether Parquet can be written here (pyarrow is installed)."""
    return importlib.util.find_spec("pyarrow") is not None


def _cell(value: Any) -> Any:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(float(value))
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
        self.path, self.columns = output_file(path), list(units)
        self.file = self.path.open("a" if append else "w", newline="", encoding="utf-8")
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


Columns = dict[str, tuple[str, Any]]
"""A table by columns: each name with its unit and its values (an array or a sequence)."""


STATE = (("x", "m"), ("y", "m"), ("theta", "rad"), ("v", "m/s"))
"""The fields of an extended unicycle's state and their units."""


def state_columns(prefix: str, states: Any) -> Columns:
    """Columns ``<prefix>x``, ``…y``, ``…theta``, ``…v`` of states (n, 4)."""
    return {f"{prefix}{name}": (unit, states[:, i]) for i, (name, unit) in enumerate(STATE)}


def input_columns(prefix: str, inputs: Any) -> Columns:
    """Columns ``<prefix>v`` [m/s] and ``<prefix>omega`` [rad/s] of inputs (n, 2)."""
    return {f"{prefix}v": ("m/s", inputs[:, 0]), f"{prefix}omega": ("rad/s", inputs[:, 1])}


def solver_columns(failed: Any, status: Sequence[str], iterations: Any) -> Columns:
    """Columns ``solver_failed``, ``solver_status`` (the QP's status, "" where the period ran no
    optimization) and ``solver_iterations`` of a run's periods."""
    return {"solver_failed": ("", failed), "solver_status": ("", status), "solver_iterations": ("", iterations)}


def columns_of(units: dict[str, str], rows: Sequence[dict[str, Any]]) -> Columns:
    """The columns of ``rows`` (dicts with the keys of ``units``)."""
    return {name: (unit, [row[name] for row in rows]) for name, unit in units.items()}


def write_parquet(path: str | Path, columns: Columns) -> Path:
    """Writes ``columns`` as Parquet (needs pyarrow: ``pip install "nonholo[parquet]"``), each
    unit in its field's metadata (``unit``); a list or a table in a cell is JSON text."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ImportError('writing Parquet needs pyarrow: pip install "nonholo[parquet]"') from None
    values = {name: v.tolist() if hasattr(v, "tolist") else list(v) for name, (_, v) in columns.items()}
    def array(v: list[Any]) -> Any:
        cells = [json.dumps(x) if isinstance(x, (list, tuple, dict)) else x for x in v]
        # Seeds past int64 (up to 2^64 - 1) as unsigned integers.
        large = any(isinstance(x, int) and not isinstance(x, bool) and x >= 2**63 for x in cells)
        return pa.array(cells, type=pa.uint64() if large else None)

    table = pa.table({name: array(v) for name, v in values.items()})
    fields = [field.with_metadata({"unit": columns[field.name][0]}) for field in table.schema]
    path = output_file(path)
    pq.write_table(table.cast(pa.schema(fields)), path)
    return path


def write_csv(path: str | Path, columns: Columns) -> Path:
    """Writes ``columns`` as CSV: the units line, the header, a row per entry; a list or a
    table in a cell is JSON text."""
    path = output_file(path)
    with path.open("w", newline="", encoding="utf-8") as file:
        file.write(units_line({name: unit for name, (unit, _) in columns.items()}) + "\n")
        writer = csv.writer(file)
        writer.writerow(list(columns))
        n = len(next(iter(columns.values()))[1]) if columns else 0
        for start in range(0, n, CHUNK):  # as Python values a chunk at a time
            chunk = [v[start:start + CHUNK] for _, v in columns.values()]
            chunk = [c.tolist() if hasattr(c, "tolist") else list(c) for c in chunk]
            writer.writerows([_cell(x) for x in row] for row in zip(*chunk, strict=True))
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


class Tabular:
    """A result that is a table: ``columns()``, written by ``to_csv`` and ``to_parquet``."""

    def columns(self) -> Columns:
        raise NotImplementedError

    def to_csv(self, path: str | Path) -> Path:
        """Writes :meth:`columns` as CSV with a units line (:mod:`nonholo.tables`)."""
        return write_csv(path, self.columns())

    def to_parquet(self, path: str | Path) -> Path:
        """Writes :meth:`columns` as Parquet, each unit in its field's metadata (needs pyarrow)."""
        return write_parquet(path, self.columns())


__all__ = ["STATE", "Columns", "CsvTable", "Tabular", "columns_of", "has_parquet", "input_columns", "read_csv",
           "state_columns", "units_line", "write_csv", "write_parquet"]
