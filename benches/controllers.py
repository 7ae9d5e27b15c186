"""Controllers: per-tick cost natively and from Python against plain-Python laws, and the
tracking metrics of every tracker on the fixed suite with seeded noise.

    python benches/controllers.py [--write]

The native column comes from `cargo bench -p nonholo --bench controllers`, run here. The
plain-Python baselines compute the same Kanayama and flatness laws within the same robot's
bounds, with the lecture's cubic evaluated in plain Python, for the same reference (the
lecture's flat plan).
"""

from __future__ import annotations

import argparse
import math
import subprocess
from pathlib import Path

import nonholo as nh
import numpy as np
from _report import machine, report, timed
from nonholo.suite import ROBOT, references

ROOT = Path(__file__).resolve().parents[1]
CALLS = 20000


def lecture_cubic():
    """The lecture's cubic as plain-Python coefficient lists (x and y)."""
    tf = 15.0
    a = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, tf, tf**2, tf**3], [0, 1, 2 * tf, 3 * tf**2]], dtype=float)
    cx = np.linalg.solve(a, [0.0, 0.0, 5.0, 0.0]).tolist()
    cy = np.linalg.solve(a, [0.0, -0.5, 5.0, -0.5]).tolist()
    return cx, cy


def saturate(v, omega):
    """(V, ω) scaled by one factor into the suite robot's |V| ≤ v_max, |ω| ≤ omega_max."""
    scale = min(1.0, ROBOT.v_max / abs(v) if v else 1.0, ROBOT.omega_max / abs(omega) if omega else 1.0)
    return scale * v, scale * omega


class PythonKanayama:
    """Kanayama et al. (1990) in plain Python, the reference evaluated in plain Python."""

    def __init__(self, kx=1.0, ky=4.0, ktheta=2.0):
        self.cx, self.cy = lecture_cubic()
        self.kx, self.ky, self.ktheta = kx, ky, ktheta

    def reference(self, t):
        cx, cy = self.cx, self.cy
        x = cx[0] + t * (cx[1] + t * (cx[2] + t * cx[3]))
        y = cy[0] + t * (cy[1] + t * (cy[2] + t * cy[3]))
        xd, yd = cx[1] + t * (2 * cx[2] + 3 * t * cx[3]), cy[1] + t * (2 * cy[2] + 3 * t * cy[3])
        xdd, ydd = 2 * cx[2] + 6 * t * cx[3], 2 * cy[2] + 6 * t * cy[3]
        v = math.hypot(xd, yd)
        return x, y, math.atan2(yd, xd), v, (xd * ydd - yd * xdd) / (v * v), xd, yd, xdd, ydd

    def command(self, t, state):
        x, y, theta, v, omega, *_ = self.reference(t)
        c, s = math.cos(state[2]), math.sin(state[2])
        dx, dy = x - state[0], y - state[1]
        ex, ey = c * dx + s * dy, -s * dx + c * dy
        et = math.remainder(theta - state[2], 2 * math.pi)
        return saturate(v * math.cos(et) + self.kx * ex, omega + v * (self.ky * ey + self.ktheta * math.sin(et)))


class PythonFlatness(PythonKanayama):
    """The lecture's flatness law in plain Python."""

    def command(self, t, state):
        x, y, _, _, _, xd, yd, xdd, ydd = self.reference(t)
        c, s = math.cos(state[2]), math.sin(state[2])
        w1 = xdd + 1.0 * (x - state[0]) + 2.0 * (xd - state[3] * c)
        w2 = ydd + 1.0 * (y - state[1]) + 2.0 * (yd - state[3] * s)
        a = max(-ROBOT.a_max, min(ROBOT.a_max, c * w1 + s * w2))
        v = state[3]
        omega = max(-ROBOT.omega_max, min(ROBOT.omega_max, (-s * w1 + c * w2) / v)) if v > 0 else 0.0
        return saturate(max(-ROBOT.v_max, min(ROBOT.v_max, v + a * 0.02)), omega)


def per_call(command, calls: int = CALLS) -> float:
    states = [(0.01 * (k % 7), 0.02 * (k % 5), 0.1 * (k % 3), 0.4) for k in range(calls)]
    times = [15.0 * k / calls for k in range(calls)]

    def run() -> None:
        for t, state in zip(times, states, strict=True):
            command(t, state)

    return timed(run, 5)[0] / calls


def native_table() -> dict[str, float]:
    out = subprocess.run(["cargo", "bench", "-q", "-p", "nonholo", "--bench", "controllers"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    rows = [line.strip("|").split("|") for line in out.splitlines() if line.startswith("| ") and "ns/call" not in line]
    return {name.strip(): float(value) for name, value in rows}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", action="store_true", help="write the tables to docs/benchmarks.md")
    args = parser.parse_args()
    plan = nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0)
    python_side = {
        "flatness": nh.FlatnessTracker(plan, robot=ROBOT),
        "pure_pursuit": nh.PurePursuit(plan, robot=ROBOT),
        "lqr": nh.LqrTracker(plan, robot=ROBOT),
        "kanayama": nh.KanayamaTracker(plan, robot=ROBOT),
        "mpc": nh.MpcTracker(plan, robot=ROBOT),
        "mpc, no rate bounds": nh.MpcTracker(plan, robot=ROBOT.replace(a_max=math.inf, omega_dot_max=math.inf)),
        "posture (Aicardi)": nh.PostureRegulator((5, 5, -math.pi / 2), robot=ROBOT),
    }
    baselines = {"flatness": PythonFlatness(), "kanayama": PythonKanayama()}
    native = native_table()
    lines = [
        "## Controllers: cost of one tick",
        "",
        "Tracking the lecture's flat plan; median of 5 (7 natively) repeats of 20 000 calls (200 for MPC). "
        f"{machine()}. Reproduce: `python benches/controllers.py`.",
        "",
        "| controller | native [ns] | from Python [ns] | plain-Python law [ns] | plain Python / from Python |",
        "|---|---:|---:|---:|---:|",
    ]
    for name, controller in python_side.items():
        calls = 200 if name.startswith("mpc") else CALLS
        from_python = per_call(controller.command, calls)
        baseline = per_call(baselines[name].command) if name in baselines else math.nan
        ratio = f"{baseline / from_python:.1f}×" if name in baselines else "—"
        base = f"{1e9 * baseline:.0f}" if name in baselines else "—"
        lines.append(f"| {name} | {native[name]:.0f} | {1e9 * from_python:.0f} | {base} | {ratio} |")
    lines += [
        "",
        "## Tracking on the fixed suite",
        "",
        "Each tracker with its default gains on the suite's robot (|V| ≤ 1 m/s, |ω| ≤ 2 rad/s, |a| ≤ 1 m/s², "
        "|ω̇| ≤ 4 rad/s²; the time-optimal references are timed at half of it), starting on the reference, at 50 Hz, "
        "on the plant of that robot; seeded input noise "
        "σ = (0.02 m/s, 0.05 rad/s), seed 0; noise-free in brackets. RMS and largest distance to the reference [cm]. "
        "Reproduce: `python benches/controllers.py` (or `nonholo compare`).",
        "",
        "| reference | " + " | ".join(nh.TRACKERS) + " |",
        "|---|" + "---:|" * len(nh.TRACKERS),
    ]
    for ref_name, reference in references().items():
        cells = []
        for tracker in nh.TRACKERS.values():
            noisy = nh.simulate(tracker(reference, robot=ROBOT), reference=reference, period=0.02,
                                input_noise=(0.02, 0.05), seed=0)
            clean = nh.simulate(tracker(reference, robot=ROBOT), reference=reference, period=0.02)
            cells.append(f"{100 * noisy.metrics.rms_position_error:.2f} / {100 * noisy.metrics.max_position_error:.2f} "
                         f"({100 * clean.metrics.max_position_error:.2f})")
        lines.append(f"| {ref_name} | " + " | ".join(cells) + " |")
    report("controllers", lines, write=args.write)


if __name__ == "__main__":
    main()
