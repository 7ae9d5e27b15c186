"""Time-optimal scaling: nonholo's core against TOPP-RA (PyPI ``toppra``) on one path.

The lecture's flat path, |V| ≤ 0.5 m/s, |ω| ≤ 1 rad/s, |a| ≤ 0.5 m/s², |ω̇| ≤ 2 rad/s², at
0.5 m/s at both ends. TOPP-RA gets the unicycle limits exactly: the path [x, y, θ, s](u) with
velocity and acceleration bounds on its θ and s coordinates (a cubic spline through 20001
samples of the path). Both solve on the same uniform grid; nonholo also runs with its default
refinement (bounds within 1 % between knots).

    pip install toppra && python benches/time_optimal.py [--write]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from functools import partial
from importlib.metadata import version

import nonholo as nh
import numpy as np
import toppra as ta
from _report import machine, report

V_MAX, OMEGA_MAX, A_MAX, OMEGA_DOT_MAX, V_END = 0.5, 1.0, 0.5, 2.0, 0.5
BIG = 1e6


def toppra_problem(plan: nh.Trajectory):
    u = np.linspace(0.0, plan.duration, 20001)
    s = plan.sample(u)
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (s.v[1:] + s.v[:-1]) * np.diff(u))])
    path = ta.SplineInterpolator(u, np.column_stack([s.x, s.y, s.theta, arc]))
    vlim = np.array([[-BIG, BIG], [-BIG, BIG], [-OMEGA_MAX, OMEGA_MAX], [-V_MAX, V_MAX]])
    alim = np.array([[-BIG, BIG], [-BIG, BIG], [-OMEGA_DOT_MAX, OMEGA_DOT_MAX], [-A_MAX, A_MAX]])
    return path, [ta.constraint.JointVelocityConstraint(vlim), ta.constraint.JointAccelerationConstraint(alim)]


def toppra_solve(path, constraints, grid: int, rate_end: float) -> float:
    gridpoints = np.linspace(0.0, path.duration, grid + 1)
    algorithm = ta.algorithm.TOPPRA(constraints, path, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel")
    trajectory = algorithm.compute_trajectory(rate_end, rate_end)
    return float(trajectory.duration)


def native_time(plan: nh.Trajectory, options: dict) -> float:
    """The core's own compute time [s] of one time-optimal solve."""
    return nh.Trajectory.time_optimal(plan, **options).compute_time


def paired(toppra_call, native_call, repeats: int) -> tuple[float, float, float]:
    """TOPP-RA's wall time and nonholo's native time [s], measured alternately so that both see
    the same state of the shared machine: the median of each and of their ratio."""
    toppra_call()
    pairs = []
    for _ in range(repeats):
        start = time.perf_counter()
        toppra_call()
        elapsed = time.perf_counter() - start
        pairs.append((elapsed, statistics.median(native_call() for _ in range(9))))
    toppra, native = zip(*pairs, strict=True)
    return statistics.median(toppra), statistics.median(native), statistics.median(t / n for t, n in pairs)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", action="store_true", help="write the table to docs/benchmarks.md")
    args = parser.parse_args()
    ta.setup_logging("WARNING")
    plan = nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0)
    path, constraints = toppra_problem(plan)
    rate_end = V_END / 0.5  # u̇ = V/(ds/du), ds/du = 0.5 m/s at both ends of the plan
    robot = nh.Robot(v_max=V_MAX, omega_max=OMEGA_MAX, a_max=A_MAX, omega_dot_max=OMEGA_DOT_MAX)
    bounds = dict(robot=robot, v_start=V_END, v_end=V_END)
    rows = []
    for grid in (100, 1000, 10000):
        repeats = 5 if grid == 10000 else 15
        same = dict(bounds, grid=grid, between_tolerance=math.inf, switch_rounds=0)
        ours = nh.Trajectory.time_optimal(plan, **same)
        refined = nh.Trajectory.time_optimal(plan, **dict(bounds, grid=grid))
        native_refined = np.median([nh.Trajectory.time_optimal(plan, **dict(bounds, grid=grid)).compute_time for _ in range(31)])
        duration_toppra = toppra_solve(path, constraints, grid, rate_end)
        time_toppra, native, ratio = paired(partial(toppra_solve, path, constraints, grid, rate_end),
                                            partial(native_time, plan, same), repeats)
        rows.append((grid, duration_toppra, ours.duration, refined.duration, len(refined.knot_times) - 1,
                     time_toppra, native, ratio, native_refined, refined.between_ratio))
    lines = [
        "## Time-optimal scaling against TOPP-RA",
        "",
        f"Lecture path, |V| ≤ {V_MAX} m/s, |ω| ≤ {OMEGA_MAX} rad/s, |a| ≤ {A_MAX} m/s², |ω̇| ≤ {OMEGA_DOT_MAX} rad/s², "
        f"{V_END} m/s at both ends. Median times; TOPP-RA {version('toppra')} from PyPI, nonholo's native time as the core "
        f"reports it; the two are timed alternately and the speed-up is the median of the paired ratios. {machine()}. "
        "Reproduce: `pip install toppra && python benches/time_optimal.py`.",
        "",
        "| grid | TOPP-RA T [s] | nonholo T, same grid [s] | ΔT | nonholo T, refined [s] (intervals) | TOPP-RA [ms] "
        "| nonholo same grid [ms] | ns/point | speed-up | nonholo refined [ms] | worst bound ratio between knots, refined |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for grid, t_ta, t_same, t_ref, n_ref, c_ta, c_same, ratio, c_ref, between in rows:
        lines.append(
            f"| {grid} | {t_ta:.5f} | {t_same:.5f} | {100 * (t_same - t_ta) / t_ta:+.3f} % | {t_ref:.5f} ({n_ref}) | "
            f"{1e3 * c_ta:.2f} | {1e3 * c_same:.4f} | {1e9 * c_same / grid:.0f} | {ratio:.0f}× | {1e3 * c_ref:.3f} | "
            f"{between:.4f} |"
        )
    report("time-optimal", lines, write=args.write)


if __name__ == "__main__":
    main()
