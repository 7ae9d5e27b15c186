"""Batch closed-loop simulation: ns per robot-step of ``nh.simulate_many`` (Kanayama's law on the
plant, metrics only) on 1 and 2 threads, against the same law in vectorized numpy float64 code
in the same run, at N = 1e3, 1e4, 1e5 robots; and the flatness tracker's runs on 2 threads.

    python benches/batch.py [--write]

Both run the law, its saturation into the robot's |V| ≤ 1 m/s and |ω| ≤ 2 rad/s (one factor),
Gaussian input noise and the exact unicycle step, for 1000 periods of 20 ms from starts spread
around the lecture's flat plan, and both report each robot's RMS position error. The robot has
no rate bounds, so the plant's rate limits do nothing in either. Both evaluate the reference
once per period for all robots; the core runs the robots sixteen at a time in the lanes of the
CPU's vector unit (AVX-512 or AVX2, chosen at run time), each run equal to its `simulate` to the bit.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time

import nonholo as nh
import numpy as np
from _report import machine, report

STEPS, PERIOD = 1000, 0.02
ROBOT = nh.Robot(v_max=1.0, omega_max=2.0, a_max=math.inf, omega_dot_max=math.inf)
NOISE = (0.02, 0.05)
GAINS = dict(kx=1.0, ky=4.0, ktheta=2.0)


def reference() -> nh.Trajectory:
    return nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 20.0)


def starts(n: int) -> np.ndarray:
    s = reference().sample(0.0)
    rng = np.random.default_rng(1)
    return np.column_stack([s.x[0] + rng.normal(0, 0.1, n), s.y[0] + rng.normal(0, 0.1, n),
                            s.theta[0] + rng.normal(0, 0.1, n), np.full(n, s.v[0])])


def numpy_batch(initial: np.ndarray, seed: int = 0) -> np.ndarray:
    """Kanayama's law, saturated, noisy, stepped exactly, for all robots at once; RMS errors."""
    x, y, theta = (initial[:, i].copy() for i in range(3))
    ts = np.arange(STEPS) * PERIOD
    r = reference().sample(ts)
    rng = np.random.default_rng(seed)
    squared = np.zeros(len(x))
    for k in range(STEPS):
        dx, dy = r.x[k] - x, r.y[k] - y
        c, s = np.cos(theta), np.sin(theta)
        ex, ey = c * dx + s * dy, -s * dx + c * dy
        eth = np.arctan2(np.sin(r.theta[k] - theta), np.cos(r.theta[k] - theta))
        v = r.v[k] * np.cos(eth) + GAINS["kx"] * ex
        w = r.omega[k] + r.v[k] * (GAINS["ky"] * ey + GAINS["ktheta"] * np.sin(eth))
        scale = np.minimum(1.0, np.minimum(ROBOT.v_max / np.maximum(np.abs(v), 1e-300),
                                           ROBOT.omega_max / np.maximum(np.abs(w), 1e-300)))
        v, w = scale * v + rng.normal(0, NOISE[0], len(x)), scale * w + rng.normal(0, NOISE[1], len(x))
        squared += dx * dx + dy * dy
        turn = w * PERIOD
        small = np.abs(turn) < 1e-9
        chord = np.where(small, v * PERIOD, 2 * v / np.where(small, 1.0, w) * np.sin(turn / 2))
        x += chord * np.cos(theta + turn / 2)
        y += chord * np.sin(theta + turn / 2)
        theta += turn
    return np.sqrt(squared / STEPS)


def ours(initial: np.ndarray, law: str) -> tuple[float, np.ndarray]:
    """One simulate_many call of ``law``'s trackers (its wall time [s]) and the RMS errors."""
    tracked = reference()
    make = {"kanayama": lambda: nh.KanayamaTracker(tracked, robot=ROBOT, **GAINS),
            "flatness": lambda: nh.FlatnessTracker(tracked, robot=ROBOT)}[law]
    controllers = [make() for _ in range(len(initial))]
    start = time.perf_counter()
    metrics = nh.simulate_many(controllers, initial=initial, reference=tracked, period=PERIOD,
                               duration=(STEPS - 1) * PERIOD, input_noise=NOISE, trajectories=False)
    elapsed = time.perf_counter() - start
    return elapsed, metrics.rms_position_error


def measure_ours(n: int, repeats: int, law: str) -> None:
    """In a child with RAYON_NUM_THREADS set: prints the median time and the mean RMS error."""
    initial = starts(n)
    runs = [ours(initial, law) for _ in range(repeats)]
    print(statistics.median(t for t, _ in runs), float(np.mean(runs[0][1])))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", action="store_true", help="write the table to docs/benchmarks.md")
    parser.add_argument("--child", nargs=3, metavar=("N", "REPEATS", "LAW"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        measure_ours(int(args.child[0]), int(args.child[1]), args.child[2])
        return
    lines = [
        "## Batch closed loop against numpy",
        "",
        f"Kanayama's law on the plant, {STEPS} periods, metrics only; median wall time per "
        f"robot-step ({machine()}). numpy: the same law, saturation, noise and exact step, vectorized over the "
        "robots. The flatness tracker's runs (no numpy version) in the last column but one. `python benches/batch.py`",
        "",
        "| robots | numpy [ns] | nonholo, 1 thread [ns] | nonholo, 2 threads [ns] | numpy / nonholo (2) | 2 threads / 1 |"
        " flatness, 2 threads [ns] | mean RMS error numpy / nonholo [cm] |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for n in (1_000, 10_000, 100_000):
        repeats = 3 if n < 100_000 else 2
        initial = starts(n)
        numpy_times = []
        for _ in range(repeats):
            start = time.perf_counter()
            rms_numpy = numpy_batch(initial)
            numpy_times.append(time.perf_counter() - start)
        per, rms = {}, {}
        for threads, law in ((1, "kanayama"), (2, "kanayama"), (2, "flatness")):
            env = {**os.environ, "RAYON_NUM_THREADS": str(threads)}
            out = subprocess.run([sys.executable, __file__, "--child", str(n), str(repeats), law], env=env, check=True,
                                 capture_output=True, text=True).stdout.split()
            per[threads, law], rms[law] = float(out[0]), float(out[1])
        scale = 1e9 / (n * STEPS)
        t_np, t1, t2 = (statistics.median(numpy_times) * scale, per[1, "kanayama"] * scale, per[2, "kanayama"] * scale)
        lines.append(f"| {n:,} | {t_np:.0f} | {t1:.1f} | {t2:.1f} | {t_np / t2:.2f} | {t1 / t2:.2f} | "
                     f"{per[2, 'flatness'] * scale:.1f} | {100 * np.mean(rms_numpy):.2f} / {100 * rms['kanayama']:.2f} |")
        print(lines[-1], flush=True)
    report("batch", lines, write=args.write)


if __name__ == "__main__":
    main()
