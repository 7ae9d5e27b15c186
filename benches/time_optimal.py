"""Time-optimal scaling: nonholo against TOPP-RA (PyPI ``toppra``) on three paths.

The lecture's flat path (|V| ≤ 0.5 m/s, |ω| ≤ 1 rad/s, |a| ≤ 0.5 m/s², |ω̇| ≤ 2 rad/s², at
0.5 m/s at both ends), a waypoint spline and the S-curve κ(s) = 0.8 sin(2πs/6) over 12 m (both
under 1, 0.6, 0.5, 0.3, rest to rest). TOPP-RA gets the unicycle's bounds exactly: the path
[x, y, θ, s](s) by arc length (a cubic spline through 20001 samples of nonholo's geometry) with
velocity and acceleration bounds on its θ and s coordinates. nonholo runs at the knots only, as
TOPP-RA does, and certified (every bound at every instant). Each law is then checked densely,
20 samples per knot interval of TOPP-RA's, 200000 of nonholo's.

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

BIG = 1e6
LECTURE = nh.Robot(v_max=0.5, omega_max=1.0, a_max=0.5, omega_dot_max=2.0)
TIGHT = nh.Robot(v_max=1.0, omega_max=0.6, a_max=0.5, omega_dot_max=0.3)


def cases() -> list[tuple[str, nh.Path, nh.Robot, float]]:
    """(name, path, robot, speed at both ends [m/s])."""
    lecture = nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0).path
    spline = nh.waypoint_path([(0, 0), (2, 1), (4, -0.5), (6, 1.5), (8, 0), (10, 1)], headings=(0.0, 0.0))
    s = np.linspace(0.0, 12.0, 1201)
    s_curve = nh.curvature_path(s, 0.8 * np.sin(2 * np.pi * s / 6))
    return [("lecture flat path", lecture, LECTURE, 0.5), ("waypoint spline", spline, TIGHT, 0.0),
            ("S-curve κ(s)", s_curve, TIGHT, 0.0)]


def toppra_problem(path: nh.Path, robot: nh.Robot):
    s = np.linspace(0.0, path.length, 20001)
    g = path.geometry(s)
    spline = ta.SplineInterpolator(s, np.column_stack([g.x, g.y, g.theta, s]))
    vlim = np.array([[-BIG, BIG], [-BIG, BIG], [-robot.omega_max, robot.omega_max], [-robot.v_max, robot.v_max]])
    alim = np.array([[-BIG, BIG], [-BIG, BIG], [-robot.omega_dot_max, robot.omega_dot_max],
                     [-robot.a_max, robot.a_max]])
    return spline, [ta.constraint.JointVelocityConstraint(vlim), ta.constraint.JointAccelerationConstraint(alim)]


def toppra_solve(spline, constraints, grid: int, speed: float):
    gridpoints = np.linspace(0.0, spline.duration, grid + 1)
    algorithm = ta.algorithm.TOPPRA(constraints, spline, gridpoints=gridpoints, parametrizer="ParametrizeConstAccel")
    return algorithm.compute_trajectory(speed, speed)


def toppra_worst(trajectory, robot: nh.Robot, grid: int) -> float:
    """Largest |value|/bound of V, ω, a, ω̇ over 20 samples per grid interval of TOPP-RA's law."""
    t = np.linspace(0.0, trajectory.duration, 20 * grid + 1)
    velocity, acceleration = trajectory(t, 1), trajectory(t, 2)
    return float(max(np.abs(velocity[:, 3]).max() / robot.v_max, np.abs(velocity[:, 2]).max() / robot.omega_max,
                     np.abs(acceleration[:, 3]).max() / robot.a_max,
                     np.abs(acceleration[:, 2]).max() / robot.omega_dot_max))


def nonholo_worst(result, robot: nh.Robot) -> float:
    s = result.trajectory.sample(np.linspace(0.0, result.duration, 200001))
    return float(max(np.abs(s.v).max() / robot.v_max, np.abs(s.omega).max() / robot.omega_max,
                     np.abs(s.a).max() / robot.a_max, np.abs(s.omega_dot).max() / robot.omega_dot_max))


def median_time(call, repeats: int) -> tuple[float, object]:
    result = call()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = call()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def wall_and_core(call, repeats: int) -> tuple[float, float, float, object]:
    """Median wall time of a nonholo call [s], median core time it reports [s], the median of
    their ratio per call, and the last result."""
    result = call()
    pairs = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = call()
        pairs.append((time.perf_counter() - start, result.compute_time))
    walls, cores = zip(*pairs, strict=True)
    return statistics.median(walls), statistics.median(cores), statistics.median(w / c for w, c in pairs), result


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", action="store_true", help="write the table to docs/benchmarks.md")
    args = parser.parse_args()
    ta.setup_logging("WARNING")
    lines = [
        "## Time-optimal scaling against TOPP-RA",
        "",
        f"TOPP-RA {version('toppra')} from PyPI, given the unicycle's bounds on the path by arc length; nonholo at "
        "the knots only (TOPP-RA's collocation) and certified (the default: every bound at every instant, the "
        "grid refined where that costs time). Wall times are medians of Python calls; the core's time is the "
        "solve as the core reports it. The worst ratio is the largest |value|/bound between knots, sampled "
        f"densely. {machine()}. Reproduce: `pip install toppra && python benches/time_optimal.py`.",
        "",
        "| path | grid | TOPP-RA T [s] | TOPP-RA [ms] | TOPP-RA worst ratio | nonholo at knots T [s] | wall [ms] "
        "| core [ms] | wall/core | speed-up | nonholo certified T [s] (intervals) | wall [ms] | core [ms] "
        "| wall/core | worst ratio | speed-up |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, path, robot, speed in cases():
        spline, constraints = toppra_problem(path, robot)
        for grid in (1000, 100000):
            repeats = 1 if grid == 100000 else 9
            t_ta, trajectory = median_time(partial(toppra_solve, spline, constraints, grid, speed), repeats)
            options = dict(v_start=speed, v_end=speed, grid=grid)
            t_knots, core_knots, ratio_knots, knots = wall_and_core(
                partial(path.time_optimal, robot, hold="knots", rounds=0, **options), 3 * repeats)
            t_cert, core_cert, ratio_cert, cert = wall_and_core(partial(path.time_optimal, robot, **options), 3 * repeats)
            lines.append(
                f"| {name} | {grid} | {trajectory.duration:.5f} | {1e3 * t_ta:.1f} | "
                f"{toppra_worst(trajectory, robot, grid):.4f} | {knots.duration:.5f} | {1e3 * t_knots:.3f} | "
                f"{1e3 * core_knots:.3f} | {ratio_knots:.2f} | {t_ta / t_knots:.0f}× | "
                f"{cert.duration:.5f} ({len(cert.knot_times) - 1}) | "
                f"{1e3 * t_cert:.2f} | {1e3 * core_cert:.2f} | {ratio_cert:.2f} | "
                f"{nonholo_worst(cert, robot):.6f} | {t_ta / t_cert:.1f}× |"
            )
            print(lines[-1], flush=True)
    report("time-optimal", lines, write=args.write)


if __name__ == "__main__":
    main()
