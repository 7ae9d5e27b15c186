"""A*: nonholo's core against pyastar2d (PyPI) and a plain-Python heapq A*, in one run.

Seeded random grids (20 % blocked) of 100², 500² and 1000² cells, corner to corner, and the
MovingAI maps' scenarios (every 10th line of each file). nonholo returns the optimal
8-connected path without cutting occupied corners; pyastar2d solves an easier problem (it
cuts corners and counts a diagonal move as 1), so its path length under our rule is reported
beside its time. The plain-Python A* (random grids only) also counts its expansions and how
many of them have f < C*: every A* with the octile heuristic must expand those, which bounds
what any optimal plain A* can do on the grid; nonholo expands jump points instead, and on a
long search labels move counts to the goal (inside an ellipse bounded by an estimate of the
cost) for a sharper heuristic.

    pip install pyastar2d && python benches/astar.py [--write]
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import math
from functools import partial
from importlib.metadata import version
from pathlib import Path

import nonholo as nh
import numpy as np
import pyastar2d
from _report import machine, report, timed, timed_alternately

MOVINGAI = Path(__file__).resolve().parents[2] / "shared" / "data" / "movingai"
SQRT2 = math.sqrt(2.0)


def python_astar(free: np.ndarray, start, goal, optimum: float) -> tuple[float, int, int] | None:
    """A plain-Python heapq A* with the same rule and octile heuristic ((column, row) cells):
    (cost, expansions, expansions with f below ``optimum``)."""
    h, w = free.shape
    rows = free.tolist()

    def octile(x, y):
        dx, dy = abs(x - goal[0]), abs(y - goal[1])
        return max(dx, dy) + (SQRT2 - 1) * min(dx, dy)

    cost = {start: 0.0}
    heap = [(octile(*start), start)]
    closed = set()
    below = 0
    while heap:
        f, node = heapq.heappop(heap)
        if node in closed:
            continue
        below += f < optimum - 1e-9
        if node == goal:
            return cost[node], len(closed) + 1, below
        closed.add(node)
        x, y = node
        g = cost[node]
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            nx, ny = x + dx, y + dy
            if 0 <= nx < w and 0 <= ny < h and rows[ny][nx] and (nx, ny) not in closed:
                if dx and dy and not (rows[y][nx] and rows[ny][x]):
                    continue
                candidate = g + (SQRT2 if dx and dy else 1.0)
                if candidate < cost.get((nx, ny), math.inf):
                    cost[(nx, ny)] = candidate
                    heapq.heappush(heap, (candidate + octile(nx, ny), (nx, ny)))
    return None


def pyastar2d_replica_expansions(free: np.ndarray, start, goal) -> int:
    """How many nodes pyastar2d's loop pops before the goal ((column, row) cells): a heapq copy
    of its rule (corner cutting, every move costs 1, Chebyshev heuristic, no closed set). Ties
    are broken first in, first out; pyastar2d's heap breaks them its own way, which moves the
    count by about 10 %."""
    h, w = free.shape
    rows = free.tolist()
    order = itertools.count()
    cost = {start: 0}
    heap = [(0, 0, start)]
    pops = 0
    while heap:
        _, _, node = heap[0]
        if node == goal:
            return pops
        heapq.heappop(heap)
        pops += 1
        x, y = node
        for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            nx, ny = x + dx, y + dy
            if 0 <= nx < w and 0 <= ny < h and rows[ny][nx] and cost[node] + 1 < cost.get((nx, ny), math.inf):
                cost[(nx, ny)] = cost[node] + 1
                heapq.heappush(heap, (cost[node] + 1 + max(abs(nx - goal[0]), abs(ny - goal[1])), next(order), (nx, ny)))
    raise ValueError("goal unreachable")


def length_under_our_rule(path: np.ndarray) -> float:
    steps = np.abs(np.diff(path, axis=0)).sum(axis=1)
    return float(np.sum(np.where(steps == 2, SQRT2, 1.0)))


def random_grid(n: int, seed: int) -> np.ndarray:
    """A seeded grid, 20 % blocked, whose opposite corners are connected (the first such seed)."""
    while True:
        free = np.random.default_rng(seed).random((n, n)) > 0.2
        free[0, 0] = free[-1, -1] = True
        if nh._core.astar_cells(free, (0, 0), (n - 1, n - 1)) is not None:
            return free
        seed += 1


def compare(free: np.ndarray, queries: list[tuple[tuple[int, int], tuple[int, int]]], *, python: bool, repeats: int):
    weights = np.where(free, 1.0, np.inf).astype(np.float32)
    ours_time = peer_time = python_time = 0.0
    expansions = labelled = python_expansions = python_below = peer_expansions = 0
    excess = []
    for start, goal in queries:
        # pyastar2d takes (row, column).
        peer = partial(pyastar2d.astar_path, weights, (start[1], start[0]), (goal[1], goal[0]), allow_diagonal=True)
        ours, theirs, found, path = timed_alternately(partial(nh._core.astar_cells, free, start, goal), peer, repeats)
        if found is None:
            continue
        _, cost, count, labels = found
        ours_time += ours
        peer_time += theirs
        expansions += count
        labelled += labels
        excess.append(length_under_our_rule(path[:, ::-1]) / cost - 1.0)
        if python:
            t, (oracle, count, below) = timed(partial(python_astar, free, start, goal, cost), 1)
            python_time += t
            python_expansions += count
            python_below += below
            assert abs(oracle - cost) < 1e-6
            peer_expansions += pyastar2d_replica_expansions(free, start, goal)
    n = len(excess)
    python_counts = (python_expansions / n, python_below / n, peer_expansions / n) if python else None
    return (n, ours_time / n, peer_time / n, (python_time / n if python else math.nan), expansions / n,
            labelled / n, python_counts, max(excess), min(excess))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", action="store_true", help="write the table to docs/benchmarks.md")
    args = parser.parse_args()
    rows = []
    for n in (100, 500, 1000):
        free = random_grid(n, seed=n)
        rows.append((f"random {n}² (20 % blocked)", *compare(free, [((0, 0), (n - 1, n - 1))], python=True, repeats=9)))
    if MOVINGAI.is_dir():
        for name in ["dao/arena2", "dao/den312d", "bg512/AR0011SR", "maze/maze512-1-0", "room/8room_000",
                     "random/random512-10-0", "street/Berlin_0_512"]:
            lines = (MOVINGAI / f"{name}.map").read_text().splitlines()
            height, width = int(lines[1].split()[1]), int(lines[2].split()[1])
            free = np.array([[ch in ".GS" for ch in row[:width]] for row in lines[4:4 + height]])
            scen = [line.split() for line in (MOVINGAI / f"{name}.map.scen").read_text().splitlines()[1:]]
            queries = [((int(f[4]), int(f[5])), (int(f[6]), int(f[7]))) for f in scen if len(f) >= 9][::10]
            rows.append((f"MovingAI {name} ({len(queries)} scenarios)", *compare(free, queries, python=False, repeats=1)))
    lines = [
        "## A* against pyastar2d and plain Python",
        "",
        f"Per plan, median of 9 runs on the random grids, one run per MovingAI scenario (every 10th line), nonholo "
        f"and pyastar2d in turn. nonholo "
        f"runs A* over jump points and counts the jump points it expands; where it predicts a long search it labels "
        f"cells with their move count to the goal for a sharper heuristic, inside the octile ellipse that an estimate "
        f"of the cost bounds (cells labelled, per plan, when it does); "
        f"the plain-Python A* expands cells, and "
        f"the cells with f < C* among them must be expanded by any A* with the octile heuristic. pyastar2d "
        f"{version('pyastar2d')} from PyPI cuts corners and counts a diagonal as 1: its path's length under the "
        f"benchmark's rule (diagonal √2, no corner cutting) is given as excess over the optimum. nonholo's time includes "
        f"the call from Python and the copy of the grid. pyastar2d's expansions on the random grids are counted by a "
        f"Python copy of its loop (ties broken first in, first out; its own heap breaks them otherwise, about 10 % "
        f"either way). {machine()}. Reproduce: "
        "`pip install pyastar2d && python benches/astar.py`.",
        "",
        "| grid | plans | nonholo [ms] | pyastar2d [ms] | plain Python [ms] | pyastar2d / nonholo | nonholo jump points | "
        "nonholo cells labelled | plain A* expansions (f < C*) | pyastar2d expansions (ns each) | pyastar2d length excess |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, n, ours, peer, python, expansions, labelled, python_counts, worst, best in rows:
        py = f"{1e3 * python:.1f}" if not math.isnan(python) else "—"
        plain = f"{python_counts[0]:.0f} ({python_counts[1]:.0f})" if python_counts else "—"
        theirs = f"{python_counts[2]:.0f} ({1e9 * peer / python_counts[2]:.0f})" if python_counts else "—"
        lines.append(f"| {name} | {n} | {1e3 * ours:.3f} | {1e3 * peer:.3f} | {py} | {peer / ours:.2f}× | {expansions:.0f} | "
                     f"{labelled:.0f} | {plain} | {theirs} | {100 * best:+.1f} % … {100 * worst:+.1f} % |")
    report("astar", lines, write=args.write)


if __name__ == "__main__":
    main()
