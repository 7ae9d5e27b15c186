"""Runs a sweep: its tasks on this machine's cores, or on a Ray cluster, each finished task's
runs appended to the run table at once. An interrupted sweep (Ctrl-C) keeps every finished
run, and the same sweep run again on the same folder resumes from its table: it runs only
the missing ones and gives the same numbers as an uninterrupted sweep."""

from __future__ import annotations

import json
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm

from nonholo.errors import InvalidInputError
from nonholo.files import output_folder
from nonholo.stats import STATISTICS, summarize
from nonholo.sweep import OUTCOMES, Sweep, chunks, run_task
from nonholo.tables import CsvTable, columns_of, has_parquet, read_csv, write_csv, write_parquet

RUNS_FILE, SUMMARY_FILE = "runs.csv", "summary.csv"
TRACKING_CHUNK = 64
"""Runs per task of a tracking sweep: one batch simulation, in parallel over the cores."""
POLL = 0.1
"""How often, in seconds, a waiting sweep looks whether it was interrupted."""


class SweepInterrupted(Exception):
    """The sweep was interrupted; its finished runs are in its table."""

    def __init__(self, finished: int, total: int, table: Path) -> None:
        super().__init__(f"interrupted with {finished} of {total} runs finished, kept in {table}; "
                         "run the same sweep on the same folder to resume")
        self.finished, self.total, self.table = finished, total, table


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep: its runs and their statistics per setting."""

    sweep: Sweep
    runs: list[dict[str, Any]]
    """One row per run, by setting and seed: setting, the varied fields, seed, outcomes."""
    summary: list[dict[str, Any]]
    """One row per setting: setting, the varied fields, and the statistics of its runs."""
    files: list[Path]


def run_units(sweep: Sweep) -> dict[str, str]:
    """The run table's columns and their units."""
    return {"setting": "", **dict.fromkeys(sweep.vary, ""), "seed": "", **OUTCOMES}


def run_sweep(sweep: Sweep, out: Path, *, ray_address: str | None = None, progress: bool = True) -> SweepResult:
    """Runs what ``out``'s run table lacks of ``sweep`` (locally, or on the Ray cluster at
    ``ray_address``, 'local' to start one here), then writes the summary (CSV, and Parquet
    where pyarrow is installed); its figure is :func:`nonholo.plot.plot_sweep`'s. Raises
    :class:`SweepInterrupted` on Ctrl-C."""
    out = output_folder(out)
    settings = sweep.settings()
    path = out / RUNS_FILE
    finished = _finished_runs(path, sweep)
    total = len(settings) * sweep.runs
    size = TRACKING_CHUNK if sweep.kind == "track" else 1
    todo = [(i, seeds) for i in range(len(settings))
            for seeds in chunks([s for s in sweep.seeds if (i, s) not in finished], size)]
    execute = _on_ray(ray_address) if ray_address is not None else _on_threads(sweep)
    with CsvTable(path, run_units(sweep), append=bool(finished)) as table, \
            tqdm(total=total, initial=len(finished), unit="run", disable=not progress, desc="sweep") as bar, \
            _ctrl_c() as stop:
        try:
            for i, seeds, outcomes in execute(sweep, todo, stop.is_set):
                rows = [_run_row(sweep, i, seed, outcome) for seed, outcome in zip(seeds, outcomes, strict=True)]
                table.write(rows)
                finished.update({(i, row["seed"]): row for row in rows})
                bar.update(len(rows))
        except KeyboardInterrupt:
            stop.set()
        if stop.is_set():
            raise SweepInterrupted(len(finished), total, path)
    runs = [finished[key] for key in sorted(finished)]
    summary = [{"setting": i, **{k: json.dumps(v) for k, v in setting.items()},
                **summarize([r for r in runs if r["setting"] == i])} for i, setting in enumerate(settings)]
    summary_units = {k: "" for k in summary[0]} | _summary_units()
    files = [path, write_csv(out / SUMMARY_FILE, columns_of(summary_units, summary))]
    if has_parquet():
        files += [write_parquet(out / "runs.parquet", columns_of(run_units(sweep), runs)),
                  write_parquet(out / "summary.parquet", columns_of(summary_units, summary))]
    return SweepResult(sweep, runs, summary, files)


def _summary_units() -> dict[str, str]:
    units = {"runs": "", "success_rate": "", "success_low": "", "success_high": ""}
    for outcome, statistics in STATISTICS.items():
        for name in statistics:
            for suffix in ("", "_low", "_high"):
                units[f"{outcome}_{name}{suffix}"] = OUTCOMES[outcome]
    return units


def _run_row(sweep: Sweep, index: int, seed: int, outcome: dict[str, Any]) -> dict[str, Any]:
    setting = sweep.settings()[index]
    return {"setting": index, **{k: json.dumps(v) for k, v in setting.items()}, "seed": seed, **outcome}


def _finished_runs(path: Path, sweep: Sweep) -> dict[tuple[int, int], dict[str, Any]]:
    """The runs of ``sweep`` already in the table at ``path``; refuses a table of another sweep."""
    if not path.exists():
        return {}
    try:
        units, rows = read_csv(path)
    except (ValueError, OSError) as error:
        raise InvalidInputError(f"cannot resume from {path}: {error}") from None
    if list(units) != list(run_units(sweep)):
        raise InvalidInputError(f"{path} is the table of another sweep (columns {', '.join(units)}); "
                                "use another output folder, or remove it to start again")
    settings, seeds = sweep.settings(), set(sweep.seeds)
    finished = {}
    for number, row in enumerate(rows, start=3):  # after the units line and the header
        try:
            i, seed = int(row["setting"]), int(row["seed"])
            outcome = {k: row[k] == "true" if k == "success" else float(row[k]) for k in OUTCOMES}
        except (KeyError, TypeError, ValueError):
            raise InvalidInputError(f"{path}, line {number}, is not a run of this sweep (a value is missing or not a number); "
                                    "use another output folder, or remove it to start again") from None
        expected = {k: json.dumps(v) for k, v in settings[i].items()} if i < len(settings) else None
        if expected is None or any(row[k] != v for k, v in expected.items()) or seed not in seeds:
            raise InvalidInputError(f"{path} holds setting {i}, seed {seed}, which this sweep does not have; "
                                    "use another output folder, or remove it to start again")
        finished[(i, seed)] = _run_row(sweep, i, seed, outcome)
    return finished


@contextmanager
def _ctrl_c() -> Iterator[threading.Event]:
    """An event that Ctrl-C sets, so that the sweep stops between tasks rather than wherever
    the interrupt lands (inside a lock of the thread pool, it would hang). A second Ctrl-C is a
    KeyboardInterrupt again. Only the main thread receives signals: elsewhere the event stays unset."""
    stop = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    previous = signal.getsignal(signal.SIGINT)

    def interrupted(signum: int, frame: object) -> None:
        stop.set()
        signal.signal(signal.SIGINT, previous)

    signal.signal(signal.SIGINT, interrupted)
    try:
        yield stop
    finally:
        signal.signal(signal.SIGINT, previous)


Executor = Iterator[tuple[int, list[int], list[dict[str, Any]]]]
Stopped = Callable[[], bool]


def _on_threads(sweep: Sweep) -> Any:
    """Tasks on a thread pool: one at a time for a tracking sweep (each a batch over the
    cores), one per core for navigation runs (the navigator runs without the GIL)."""
    workers = 1 if sweep.kind == "track" else os.cpu_count() or 1

    def execute(sweep: Sweep, todo: Sequence[tuple[int, list[int]]], stopped: Stopped) -> Executor:
        tasks = {i: sweep.task(i) for i, _ in todo}
        with ThreadPoolExecutor(workers) as pool:
            pending: dict[Future[list[dict[str, Any]]], tuple[int, list[int]]] = {
                pool.submit(run_task, tasks[i], seeds): (i, seeds) for i, seeds in todo
            }
            try:
                while pending:
                    if stopped():  # the tasks not started are dropped, the started ones kept
                        pending = {f: key for f, key in pending.items() if not f.cancel()}
                    done, _ = wait(pending, timeout=POLL, return_when=FIRST_COMPLETED)
                    for future in done:
                        i, seeds = pending.pop(future)
                        yield i, seeds, future.result()
            finally:
                for future in pending:
                    future.cancel()

    return execute


def _on_ray(address: str) -> Any:
    """Tasks on a Ray cluster (``address``, or 'local' for an instance started here), each
    task a batch of runs; the same numbers as on threads."""
    try:
        import ray
    except ImportError:
        raise InvalidInputError("--ray needs Ray: pip install 'nonholo[ray]'") from None

    def execute(sweep: Sweep, todo: Sequence[tuple[int, list[int]]], stopped: Stopped) -> Executor:
        if not ray.is_initialized():
            if address == "local":
                ray.init(include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
        remote = ray.remote(run_task)
        pending = {remote.remote(sweep.task(i), seeds): (i, seeds) for i, seeds in todo}
        try:
            while pending and not stopped():
                done, _ = ray.wait(list(pending), num_returns=1, timeout=POLL)
                for ref in done:
                    i, seeds = pending.pop(ref)
                    yield i, seeds, ray.get(ref)
        finally:
            for ref in pending:
                ray.cancel(ref)

    return execute


__all__ = ["SweepInterrupted", "SweepResult", "run_sweep", "run_units"]
