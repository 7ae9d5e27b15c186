"""Controllers: per-tick cost natively and from Python against plain-Python laws, the MPC's
tick over its horizon against OSQP (PyPI ``osqp``) on the same sparse QP, and the tracking
metrics of every tracker on the fixed suite with seeded noise.

    pip install osqp && python benches/controllers.py [--write]

The native column comes from `cargo bench -p nonholo --bench controllers`, run here. The
plain-Python baselines compute the same Kanayama and flatness laws within the same robot's
bounds, with the lecture's cubic evaluated in plain Python, for the same reference (the
lecture's flat plan).
"""

from __future__ import annotations

import argparse
import math
import statistics
import subprocess
import time
from importlib.metadata import version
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


def mpc_ticks(plan: nh.Trajectory, robot: nh.Robot, horizon: int, ticks: int = 200, nonlinear: bool = False) -> list[float]:
    """The times [s] of MPC ticks from Python at 50 Hz along the plan, 5 cm off."""
    mpc = nh.MpcTracker(plan, robot=robot, horizon=horizon, period=0.02, nonlinear=nonlinear)
    s = plan.sample(np.linspace(0.0, 4.0, ticks))
    states = [(x + 0.05, y - 0.03, th + 0.05, v) for x, y, th, v in zip(s.x, s.y, s.theta, s.v, strict=True)]
    times = []
    for t, state in zip(s.t, states, strict=True):
        start = time.perf_counter()
        mpc.command(float(t), state)
        times.append(time.perf_counter() - start)
    return times


def mpc_tick(plan: nh.Trajectory, robot: nh.Robot, horizon: int, nonlinear: bool = False) -> float:
    """The median time [s] of an MPC tick (:func:`mpc_ticks`)."""
    return statistics.median(mpc_ticks(plan, robot, horizon, nonlinear=nonlinear))


def osqp_tick(plan: nh.Trajectory, robot: nh.Robot, horizon: int, ticks: int = 200) -> float:
    """Median time [s] of one tick of the same sparse QP in OSQP from Python: errors and inputs
    as variables, the dynamics as equalities, bounds on V, ω and their rates, warm-started from
    the previous tick, the linearization rebuilt at every tick."""
    import osqp
    import scipy.sparse as sp

    dt, n = 0.02, horizon
    q, r = [10.0, 10.0, 1.0], [0.1, 0.1]
    rates = math.isfinite(robot.a_max)
    cols = 5 * n
    weights = np.array([r[c % 5] if c % 5 < 2 else q[c % 5 - 2] for c in range(cols)])

    def problem(t: float, e0: np.ndarray, previous: tuple[float, float]):
        rows, cols_, vals, lower, upper = [], [], [], [], []
        s = plan.sample(np.minimum(t + dt * np.arange(n), plan.duration))
        for k in range(n):
            a = np.array([[1, s.omega[k] * dt, 0], [-s.omega[k] * dt, 1, s.v[k] * dt], [0, 0, 1]])
            b = np.array([[dt, 0], [0, 0], [0, dt]])
            for i in range(3):
                row = 3 * k + i
                rows.append(row), cols_.append(5 * k + 2 + i), vals.append(1.0)
                for j in range(2):
                    rows.append(row), cols_.append(5 * k + j), vals.append(-b[i, j])
                if k > 0:
                    for j in range(3):
                        rows.append(row), cols_.append(5 * (k - 1) + 2 + j), vals.append(-a[i, j])
                rhs = (a @ e0)[i] if k == 0 else 0.0
                lower.append(rhs), upper.append(rhs)
        row = 3 * n
        for k in range(n):
            ud, before = (s.v[k], s.omega[k]), previous if k == 0 else (s.v[k - 1], s.omega[k - 1])
            for i, (limit, rate) in enumerate([(robot.v_max, robot.a_max * dt), (robot.omega_max, robot.omega_dot_max * dt)]):
                rows.append(row), cols_.append(5 * k + i), vals.append(1.0)
                lower.append(-limit - ud[i]), upper.append(limit - ud[i])
                row += 1
                if rates:
                    rows.append(row), cols_.append(5 * k + i), vals.append(1.0)
                    if k > 0:
                        rows.append(row), cols_.append(5 * (k - 1) + i), vals.append(-1.0)
                    lower.append(-rate - (ud[i] - before[i])), upper.append(rate - (ud[i] - before[i]))
                    row += 1
        a = sp.csc_matrix((vals, (rows, cols_)), shape=(row, cols))
        return a, np.array(lower), np.array(upper)

    s = plan.sample(np.linspace(0.0, 4.0, ticks))
    solver = osqp.OSQP()
    a, lower, upper = problem(0.0, np.array([0.05, -0.03, 0.05]), (s.v[0], s.omega[0]))
    solver.setup(sp.diags(weights).tocsc(), np.zeros(cols), a, lower, upper, verbose=False, warm_starting=True,
                 eps_abs=1e-6, eps_rel=1e-6)
    previous, times = (s.v[0], s.omega[0]), []
    for t in s.t:
        start = time.perf_counter()
        a, lower, upper = problem(float(t), np.array([0.05, -0.03, 0.05]), previous)
        solver.update(Ax=a.data, l=lower, u=upper)
        result = solver.solve()
        times.append(time.perf_counter() - start)
        previous = (s.v[0] + result.x[0], s.omega[0] + result.x[1])
    return statistics.median(times)


def native_tables() -> tuple[dict[str, float], dict[int, tuple[float, float]]]:
    """The native bench's tables: ns a call per controller, and the MPC's median and slowest
    tick [ns] with rate bounds per horizon."""
    out = subprocess.run(["cargo", "bench", "-q", "-p", "nonholo", "--bench", "controllers"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    rows = [[cell.strip() for cell in line.strip("|").split("|")] for line in out.splitlines()
            if line.startswith("| ") and "ns/" not in line]
    calls = {row[0]: float(row[1]) for row in rows if len(row) == 2}
    horizons = {int(row[0]): (float(row[2]), float(row[3])) for row in rows if len(row) == 4 and row[1] == "yes"}
    return calls, horizons


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", action="store_true", help="write the tables to docs/benchmarks.md")
    args = parser.parse_args()
    plan = nh.plan_flat((0, 0, -math.pi / 2, 0.5), (5, 5, -math.pi / 2, 0.5), 15.0)
    python_side = {
        "flatness": nh.FlatnessTracker(plan, robot=ROBOT),
        "pure_pursuit": nh.PurePursuitTracker(plan, robot=ROBOT),
        "regulated_pure_pursuit": nh.RegulatedPurePursuitTracker(plan, robot=ROBOT),
        "lqr": nh.LqrTracker(plan, robot=ROBOT),
        "kanayama": nh.KanayamaTracker(plan, robot=ROBOT),
        "mpc": nh.MpcTracker(plan, robot=ROBOT),
        "mpc, no rate bounds": nh.MpcTracker(plan, robot=ROBOT.replace(a_max=math.inf, omega_dot_max=math.inf)),
        "posture (Aicardi)": nh.PostureRegulator((5, 5, -math.pi / 2), robot=ROBOT),
    }
    baselines = {"flatness": PythonFlatness(), "kanayama": PythonKanayama()}
    native, native_mpc = native_tables()
    lines = [
        "## Controllers: cost of one tick",
        "",
        "Tracking the lecture's flat plan; median of 5 (21 natively) repeats of 20 000 calls (200 for MPC). "
        f"{machine()}. Reproduce: `python benches/controllers.py`.",
        "",
        "| controller | native [ns] | from Python [ns] | `command_many`, per state [ns] | plain-Python law [ns] "
        "| plain Python / from Python |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for name, controller in python_side.items():
        calls = 200 if name.startswith("mpc") else CALLS
        from_python = per_call(controller.command, calls)
        baseline = per_call(baselines[name].command) if name in baselines else math.nan
        ratio = f"{baseline / from_python:.1f}×" if name in baselines else "—"
        base = f"{1e9 * baseline:.0f}" if name in baselines else "—"
        ts = np.linspace(0.0, 15.0, calls)
        states = np.array([(0.01 * (k % 7), 0.02 * (k % 5), 0.1 * (k % 3), 0.4) for k in range(calls)])
        batch = timed(lambda c=controller, ts=ts, states=states: c.command_many(ts, states), 5)[0] / calls
        lines.append(f"| {name} | {native[name]:.0f} | {1e9 * from_python:.0f} | {1e9 * batch:.0f} | {base} | {ratio} |")
    no_rates = ROBOT.replace(a_max=math.inf, omega_dot_max=math.inf)
    lines += [
        "",
        "## MPC over its horizon, against OSQP",
        "",
        "One tick at 50 Hz along the lecture's flat plan, 5 cm off, the linearization rebuilt at every tick; "
        "median of 200 ticks, and the slowest of them (a robot's budget is set by its worst tick). "
        "nonholo: its stage-wise interior point (Riccati steps), natively (`cargo bench -p nonholo --bench "
        "controllers`) and from Python. OSQP "
        f"{version('osqp')} from Python on the same sparse QP (its matrix built with scipy at each tick, "
        "warm-started). Reproduce: `pip install osqp && python benches/controllers.py`.",
        "",
        "| horizon | nonholo, V and ω bounds [µs] | with rate bounds [µs] | slowest, with rate bounds [µs] "
        "| natively, with rate bounds: median / slowest [µs] | OSQP, with rate bounds [µs] | OSQP / nonholo |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for horizon in (5, 10, 20, 40):
        plain, rated = mpc_tick(plan, no_rates, horizon), mpc_ticks(plan, ROBOT, horizon)
        median, other = statistics.median(rated), osqp_tick(plan, ROBOT, horizon)
        native_median, native_slowest = native_mpc[horizon]
        lines.append(f"| {horizon} | {1e6 * plain:.0f} | {1e6 * median:.0f} | {1e6 * max(rated):.0f} "
                     f"| {native_median / 1e3:.0f} / {native_slowest / 1e3:.0f} | {1e6 * other:.0f} "
                     f"| {other / median:.2f} |")
        print(lines[-1], flush=True)
    lines += [
        "",
        "## Linear and nonlinear MPC from far off the reference",
        "",
        "Horizon 20 at 0.05 s on the suite's robot, starting at rest 0.5 m beside the reference's start and turned "
        "by the angle shown; RMS and final distance to the reference [cm], median tick from Python [µs]. "
        "The nonlinear MPC makes one real-time iteration per tick on the error's nonlinear dynamics. "
        "Reproduce: `python benches/controllers.py`.",
        "",
        "| reference | heading off | linear RMS / final | nonlinear RMS / final | linear tick | nonlinear tick |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    far = {"line": nh.line((0, 0, 0), length=12.0, speed=0.5),
           "circle": nh.circle((0, 0), radius=1.5, speed=0.5, laps=2), "lecture": references()["lecture"]}
    for ref_name, reference in far.items():
        for turn in (math.pi / 2, 2.5):
            s0 = reference.sample(0.0)
            start = (s0.x[0] - 0.5 * math.sin(s0.theta[0]), s0.y[0] + 0.5 * math.cos(s0.theta[0]), s0.theta[0] + turn, 0.0)
            cells = []
            for nonlinear in (False, True):
                run = nh.simulate(nh.MpcTracker(reference, horizon=20, nonlinear=nonlinear, robot=ROBOT),
                                  reference=reference, initial=start, period=0.05)
                cells.append(f"{100 * run.metrics.rms_position_error:.1f} / {100 * run.metrics.final_position_error:.2f}")
            ticks = [mpc_tick(reference, ROBOT, 20, nonlinear=nonlinear) for nonlinear in (False, True)]
            lines.append(f"| {ref_name} | {math.degrees(turn):.0f}° | {cells[0]} | {cells[1]} | {1e6 * ticks[0]:.0f} | "
                         f"{1e6 * ticks[1]:.0f} |")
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
