"""Shared bits of the benchmarks: median times, machine line, printing and writing a section of
docs/benchmarks.md."""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"


def timed(call: Callable[[], object], repeats: int) -> tuple[float, object]:
    """Median wall time of ``call`` [s] over ``repeats`` runs after one warm-up, and the result
    of the warm-up."""
    result = call()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def timed_alternately(
    first: Callable[[], object], second: Callable[[], object], repeats: int
) -> tuple[float, float, object, object]:
    """Median wall times [s] of two calls run in turn ``repeats`` times after one warm-up each, so
    that both see the same state of the shared machine, and the results of the warm-ups."""
    results = first(), second()
    times: tuple[list[float], list[float]] = ([], [])
    for _ in range(repeats):
        for call, record in zip((first, second), times, strict=True):
            start = time.perf_counter()
            call()
            record.append(time.perf_counter() - start)
    return statistics.median(times[0]), statistics.median(times[1]), *results


def vector_unit() -> str:
    """The widest vector instructions the CPU has of those the core uses: AVX-512, AVX2 or neither."""
    try:
        flags = next((line for line in Path("/proc/cpuinfo").read_text().splitlines() if line.startswith("flags")), "")
    except OSError:
        return "vector unit unknown"
    words = set(flags.split())
    return "AVX-512" if "avx512f" in words else "AVX2" if "avx2" in words else "no AVX2"


def machine() -> str:
    return f"{platform.machine()} ({vector_unit()}), {os.cpu_count()} cores, Python {platform.python_version()}"


def write_section(name: str, body: str) -> None:
    """Replaces the section between ``<!-- name -->`` markers in docs/benchmarks.md."""
    begin, end = f"<!-- {name} -->", f"<!-- /{name} -->"
    text = DOC.read_text() if DOC.exists() else "# Benchmarks\n"
    block = f"{begin}\n{body.rstrip()}\n{end}"
    if begin in text:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    DOC.write_text(text)


def report(name: str, lines: list[str], *, write: bool) -> None:
    """Prints the section's lines and, with ``write``, puts them into docs/benchmarks.md."""
    table = "\n".join(lines)
    print(table)
    if write:
        write_section(name, table)
