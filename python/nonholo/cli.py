"""The ``nonholo`` command."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from nonholo.bag import bag_writer, write_bag
from nonholo.control import TRACKERS, FlatnessTracker, PostureRegulator, TrackThenPark
from nonholo.errors import InfeasibleError, InvalidInputError
from nonholo.files import output_folder
from nonholo.model import Robot, wrap_angle
from nonholo.nav import UNITS as NAV_UNITS
from nonholo.nav import navigate
from nonholo.plot import (
    animate_navigation,
    plot_closed_loop,
    plot_comparison,
    plot_navigation,
    plot_robustness,
    plot_sweep,
    plot_time_scaling,
    plot_tuning,
    plot_value,
)
from nonholo.robustness import robustness
from nonholo.runner import SweepInterrupted, run_sweep
from nonholo.scenario import TIMINGS, default_scenario, load_scenario
from nonholo.sim import UNITS as SIM_UNITS
from nonholo.sim import SimResult, simulate
from nonholo.suite import ROBOT, references
from nonholo.sweep import load_sweep
from nonholo.trajectory import LECTURE_GOAL, LECTURE_START, LECTURE_TF, State, Trajectory, plan_flat
from nonholo.tune import load_tuning, tune
from nonholo.value import StateGrid, ValueController, minimum_time, reach_avoid
from nonholo.viewer import write_viewer


def _state(text: Sequence[str]) -> State:
    return State(*(float(v) for v in text))


PARK_TOLERANCE = (0.01, 0.02)
"""The demo parks within 1 cm and 0.02 rad."""


def track_and_park(
    reference: Trajectory, goal: tuple[float, float, float], robot: Robot, *, period: float, omega_n: float,
    input_noise: tuple[float, float], seed: int, park_time: float,
) -> SimResult:
    """The demo's closed loop: the flatness tracker (ζ = 1, ``omega_n``), then the Aicardi
    regulator parks within :data:`PARK_TOLERANCE`, all for ``robot`` and on its plant."""
    tracker = FlatnessTracker.from_damping(reference, zeta=1.0, omega_n=omega_n, robot=robot)
    switch = TrackThenPark(tracker, PostureRegulator(goal, robot=robot), handover_time=0.5, tolerance=PARK_TOLERANCE)
    return simulate(switch, reference=reference, goal=goal, period=period, duration=reference.duration + park_time,
                    input_noise=input_noise, seed=seed, stop_at_goal=PARK_TOLERANCE)


def demo(args: argparse.Namespace) -> int:
    """Plans the lecture's case, time-scales it (lecture's rescaling and time-optimal), runs the
    chosen reference open loop; writes PNG and CSV."""
    if not (math.isfinite(args.park_time) and args.park_time >= 0):
        raise InvalidInputError(f"--park-time={args.park_time!r} must be a finite number >= 0 [s]")
    out = _output_folder(args.out, ("demo.png", "tracking.png", "trajectory.csv"))
    robot = Robot(v_max=args.v_max, omega_max=args.omega_max, a_max=args.a_max, omega_dot_max=args.omega_dot_max)
    plan = plan_flat(args.start, args.goal, args.tf)
    lecture = plan.rescaled(v_max=args.v_max, omega_max=args.omega_max)
    optimal = plan.time_optimal(
        robot, v_start=min(args.start[3], args.v_max), v_end=0.0,
    ).trajectory  # the robot parks at the goal: the fastest law that ends at rest
    scaled = optimal if args.timing == "optimal" else lecture
    times, states = scaled.open_loop(args.dt)
    end = scaled.sample(scaled.duration)
    end_error = math.hypot(states[-1, 0] - end.x[0], states[-1, 1] - end.y[0])
    heading_error = abs(wrap_angle(states[-1, 2] - end.theta[0]))

    references = {"flat plan": plan, "lecture rescaling": lecture, "time-optimal to rest": optimal}
    figure = plot_time_scaling(references, v_max=args.v_max, omega_max=args.omega_max, a_max=args.a_max,
                               omega_dot_max=args.omega_dot_max, driven=states)
    pose = ", ".join
    figure.suptitle(
        f"start ({pose(f'{v:.3g}' for v in args.start)}) → goal ({pose(f'{v:.3g}' for v in args.goal)}), "
        f"tf = {args.tf:g} s; |V| ≤ {args.v_max:g} m/s, |ω| ≤ {args.omega_max:g} rad/s, "
        f"|a| ≤ {args.a_max:g} m/s² (time-optimal), |ω̇| ≤ {args.omega_dot_max:g} rad/s²"
    )
    png = out / "demo.png"
    figure.savefig(png, dpi=110)
    csv = scaled.to_csv(out / "trajectory.csv", args.dt)

    print(
        f"path length {plan.length:.4f} m; v_max = {args.v_max} m/s, omega_max = {args.omega_max} rad/s, "
        f"a_max = {args.a_max} m/s^2, omega_dot_max = {args.omega_dot_max} rad/s^2"
    )
    print(f"{'reference':<20}{'duration [s]':>14}{'peak |V| [m/s]':>16}{'peak |ω| [rad/s]':>18}{'peak |a| [m/s²]':>17}")
    for name, reference in references.items():
        s = reference.sample(np.linspace(0.0, reference.duration, 4001))
        peaks = (np.abs(s.v).max(), np.abs(s.omega).max(), np.abs(s.a).max())
        print(f"{name:<20}{reference.duration:>14.4f}{peaks[0]:>16.4f}{peaks[1]:>18.4f}{peaks[2]:>17.4f}")
    print(f"open-loop run of the {args.timing} reference (RK4, dt = {args.dt} s): "
          f"end-pose error {end_error:.3e} m, {heading_error:.3e} rad")

    # Closed loop, on the same robot: track the scaled reference under input noise, then park.
    goal = (args.goal[0], args.goal[1], args.goal[2])
    run = track_and_park(scaled, goal, robot, period=args.period, omega_n=args.omega_n,
                         input_noise=tuple(args.input_noise), seed=args.seed, park_time=args.park_time)
    figure = plot_closed_loop({"flatness tracker, then Aicardi parking": run}, v_max=args.v_max,
                              omega_max=args.omega_max)
    figure.suptitle(
        f"closed loop at {1 / args.period:g} Hz, input noise σ = {tuple(args.input_noise)} (seed {args.seed})"
    )
    tracking_png = out / "tracking.png"
    figure.savefig(tracking_png, dpi=110)
    m = run.metrics
    print(f"closed loop ({'parked' if run.stopped_at_goal else 'not parked'} at t = {run.t[-1]:.2f} s): "
          f"RMS error {100 * m.rms_position_error:.2f} cm while tracking and parking, "
          f"final error {100 * m.final_position_error:.2f} cm, {m.final_heading_error:.4f} rad")
    print(f"wrote {png}, {tracking_png} and {csv}")
    return 0


def compare(args: argparse.Namespace) -> int:
    """Every tracker on the suite of references, same noise seed; prints a table, writes the figure."""
    if args.robust:
        return compare_robust(args)
    out = _output_folder(args.out, ("compare.png",))
    rows = []
    for ref_name, reference in references().items():
        for name, tracker in TRACKERS.items():
            run = simulate(
                tracker(reference, robot=ROBOT), reference=reference, period=args.period,
                input_noise=tuple(args.input_noise), seed=args.seed,
            )
            rows.append((ref_name, name, run.metrics))
    print(f"period {args.period} s, input noise σ = {tuple(args.input_noise)}, seed {args.seed}")
    print(f"{'reference':<15}{'tracker':<14}{'RMS [cm]':>10}{'max [cm]':>10}{'final [cm]':>12}{'effort':>9}{'saturated':>11}")
    for ref_name, name, m in rows:
        print(f"{ref_name:<15}{name:<14}{100 * m.rms_position_error:>10.3f}{100 * m.max_position_error:>10.3f}"
              f"{100 * m.final_position_error:>12.3f}{m.control_effort:>9.2f}{m.saturated_fraction:>11.2f}")
    title = f"every tracker on the suite: period {args.period} s, input noise σ = {tuple(args.input_noise)}, seed {args.seed}"
    plot_comparison({(r, t): m for r, t, m in rows}, title=title).savefig(out / "compare.png", dpi=110)
    print(f"wrote {out / 'compare.png'}")
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"runs": [{"reference": r, "tracker": t, **dataclasses.asdict(m)} for r, t, m in rows], "units": SIM_UNITS},
            indent=1))
        print(f"wrote {args.json}")
    return 0


def run(args: argparse.Namespace) -> int:
    """Navigates a scenario (the embedded default without a file); writes the figure, the run
    table (CSV with units), the metrics (JSON with a units block) and, if asked, the GIF."""
    scenario = load_scenario(args.scenario) if args.scenario else default_scenario()
    if args.controller not in (None, scenario.controller):
        # The scenario's gains belong to its own tracker; another one runs with its defaults.
        scenario = dataclasses.replace(scenario, controller=args.controller, gains={})
    if args.timing is not None:
        scenario = dataclasses.replace(scenario, timing=args.timing)
    if args.seed is not None:
        scenario = dataclasses.replace(scenario, seed=args.seed)
    if args.mcap:
        bag_writer()  # before the run: without rosbags, say what to install at once
    out = _output_folder(args.out, ("run.png", "run.csv", "metrics.json", "run.gif", "run.html", "bag"))
    started = time.monotonic()

    def progress(t: float, mode: str) -> None:
        print(f"  ... t = {t:6.1f} s, {mode}", file=sys.stderr, flush=True)

    result = navigate(scenario, progress=progress)
    metrics = result.metrics()
    print(f"scenario {scenario.source} on map '{scenario.map_name}', tracker {scenario.controller}, "
          f"timing {scenario.timing}, seed {scenario.seed}, "
          f"{time.monotonic() - started:.2f} s of compute")
    print(f"{'t [s]':>8}  plan (reason)")
    for plan in result.plans:
        print(f"{plan.t:>8.2f}  {plan.reason}: {len(plan.grid_path)} A* cells, reference {plan.reference.duration:.2f} s, "
              f"{plan.reference.length:.2f} m")
    for key in ("status", "failure", "time", "final_position_error", "final_heading_error", "driven_length", "replans",
                "time_tracking", "time_parking"):
        value = metrics[key]
        print(f"  {key:<22}{value:.4f}" if isinstance(value, float) else f"  {key:<22}{value}")
    units = {key: NAV_UNITS[key] for key in metrics if key in NAV_UNITS}
    (out / "metrics.json").write_text(json.dumps({**metrics, "units": units}, indent=1))
    plot_navigation(result).savefig(out / "run.png", dpi=110)
    written = [out / "run.png", result.to_csv(out / "run.csv"), out / "metrics.json"]
    if args.animate:
        written += [Path(p) for p in animate_navigation(result, str(out / "run.gif"))]
    if args.mcap:
        written.append(write_bag(result, out / "bag", overwrite=True))
    if args.html:
        written.append(write_viewer(result, out / "run.html"))
    print("wrote " + ", ".join(map(str, written)))
    return 0 if result.status == "done" else 1


def sweep(args: argparse.Namespace) -> int:
    """Runs a sweep (resuming from its table in --out); writes the run table, the summary and the figure."""
    definition = load_sweep(args.sweep)
    out = output_folder(args.out, what="--out")
    settings = definition.settings()
    print(f"sweep {definition.source}: {len(settings)} settings × {definition.runs} runs, "
          f"{'navigation' if definition.kind == 'navigate' else 'tracking then parking'}"
          + (f", on Ray at {args.ray}" if args.ray else ""))
    try:
        result = run_sweep(definition, out, ray_address=args.ray, progress=not args.quiet)
    except SweepInterrupted as interrupted:
        print(f"nonholo sweep: {interrupted}", file=sys.stderr)
        return 130
    plot_sweep(result).savefig(out / "sweep.png", dpi=110)
    result.files.append(out / "sweep.png")
    labels = [definition.label(s) for s in settings]
    width = max(len("setting"), *map(len, labels)) + 2
    print(f"{'setting':<{width}}{'success [95 %]':>20}{'final p50 [cm]':>16}{'final p95 [cm]':>16}{'RMS [cm]':>10}"
          f"{'to goal p50 [s]':>17}")
    for label, row in zip(labels, result.summary, strict=True):
        rate = f"{row['success_rate']:.2f} [{row['success_low']:.2f}, {row['success_high']:.2f}]"
        print(f"{label:<{width}}{rate:>20}{100 * row['final_position_error_p50']:>16.2f}"
              f"{100 * row['final_position_error_p95']:>16.2f}{100 * row['rms_tracking_error_mean']:>10.2f}"
              f"{row['time_to_goal_p50']:>17.2f}")
    print("wrote " + ", ".join(map(str, result.files)))
    return 0


def tune_gains(args: argparse.Namespace) -> int:
    """Tunes gains on training seeds, judges them on held-out seeds; writes tuned.toml and tune.png."""
    tuning = load_tuning(args.tuning)
    out = _output_folder(args.out, ("tuned.toml", "tune.png"))
    print(f"tuning {tuning.kind} ({' and '.join(tuning.groups)} gains) on {tuning.source}: {tuning.trials} trials, "
          f"{tuning.train_seeds} training seeds × {len(tuning.offsets)} offsets")
    result = tune(tuning, progress=not args.quiet)
    print(f"{'held out':<12}{'mean cost':>12}{'parked':>9}{'RMS [cm]':>10}{'final p95 [cm]':>16}")
    for name, costs, outcomes in (("defaults", result.default_costs, result.default_outcomes),
                                  ("tuned", result.tuned_costs, result.tuned_outcomes)):
        parked = np.mean([o["success"] for o in outcomes])
        rms = np.mean([o["rms_tracking_error"] for o in outcomes])
        final = np.percentile([o["final_position_error"] for o in outcomes], 95)
        print(f"{name:<12}{np.mean(costs):>12.4g}{100 * parked:>8.0f}%{100 * rms:>10.2f}{100 * final:>16.2f}")
    (out / "tuned.toml").write_text(result.toml())
    plot_tuning(result).savefig(out / "tune.png", dpi=110)
    print(result.toml().rstrip())
    print(f"wrote {out / 'tuned.toml'}, {out / 'tune.png'}")
    return 0


VALUE_BOX = ((-5.0, -5.0, -math.pi), (5.0, 5.0, math.pi))
VALUE_TARGET, VALUE_OBSTACLE = (0.0, 0.0, 0.5), (2.0, 0.0, 0.75)
VALUE_STARTS = ((-3.0, 1.0, 0.0), (3.5, 1.5, math.pi), (3.5, -2.5, math.pi / 2), (-1.0, -3.5, math.pi))


def value(args: argparse.Namespace) -> int:
    """The Dubins car's value functions on the issue's problem: the reach-avoid tube, the
    minimum time, and the value controller from a few starts; writes value.png, tube.npz and
    time.npz."""
    out = _output_folder(args.out, ("value.png", "tube.npz", "time.npz"))
    grid = StateGrid(list(VALUE_BOX[0]), list(VALUE_BOX[1]), list(args.shape))
    # The value's car turns at once: its robot's actuators are as quick.
    car = Robot(v_max=1.0, omega_max=1.0, omega_dot_max=50.0)
    started = time.monotonic()
    tube = reach_avoid(grid, car, target=VALUE_TARGET, obstacles=[VALUE_OBSTACLE], horizon=args.horizon, speed=(1, 1),
                       progress=not args.quiet)
    solved_tube = time.monotonic()
    times = minimum_time(grid, car, goal=VALUE_TARGET, obstacles=[VALUE_OBSTACLE], speed=(1, 1), progress=not args.quiet)
    solved_time = time.monotonic()
    # Each run until half a second past its start's minimum time: the car cannot stop.
    runs = [simulate(ValueController(times, robot=car), initial=(*start, 1.0), duration=float(times.at(start)) + 0.5)
            for start in VALUE_STARTS]
    print(f"Dubins car (V = 1 m/s, |ω| ≤ 1 rad/s) on {' × '.join(map(str, args.shape))} points over "
          f"[-5, 5]² × [-π, π), target {VALUE_TARGET}, obstacle {VALUE_OBSTACLE}")
    print(f"  reach-avoid tube over {args.horizon:g} s: {tube.report.steps} steps of {tube.report.time_step:.4f} s, "
          f"{100 * tube.fraction():.2f} % of the grid in the set, {solved_tube - started:.2f} s")
    print(f"  minimum time by value iteration: {times.report.steps} sweeps, residual {times.report.residual:.1e} s, "
          f"{100 * times.fraction():.1f} % of the grid reaches the goal, {solved_time - solved_tube:.2f} s")
    for start, run in zip(VALUE_STARTS, runs, strict=True):
        reached = np.hypot(run.states[:, 0] - VALUE_TARGET[0], run.states[:, 1] - VALUE_TARGET[1]) <= VALUE_TARGET[2]
        arrival = f"reaches the target at t = {run.t[np.argmax(reached)]:.2f} s" if reached.any() else "misses the target"
        print(f"  from ({start[0]:g}, {start[1]:g}, {math.degrees(start[2]):.0f}°): T = {times.at(start):.2f} s, "
              f"the value controller {arrival}")
    plot_value(tube, times, runs=runs, target=[VALUE_TARGET], obstacles=[VALUE_OBSTACLE]).savefig(out / "value.png",
                                                                                                 dpi=110)
    written = [out / "value.png", tube.save(out / "tube.npz"), times.save(out / "time.npz")]
    print("wrote " + ", ".join(map(str, written)))
    return 0


def compare_robust(args: argparse.Namespace) -> int:
    """The robustness matrix on its default grid: prints each tracker's fraction converged per
    noise level and its worst cells, writes robust.png (and the cells as JSON with --json)."""
    out = _output_folder(args.out, ("robust.png",))
    started = time.monotonic()
    result = robustness(seeds=args.seeds, period=args.period)
    noises = list(dict.fromkeys(c.noise for c in result.cells))
    runs = sum(c.runs for c in result.cells)
    print(f"{runs} runs in {time.monotonic() - started:.1f} s: each tracker, then parking, from "
          f"{len({(c.lateral, c.heading) for c in result.cells})} start offsets on "
          f"{len({c.reference for c in result.cells})} references, {args.seeds} seeds; converged = within "
          f"{result.tube:g} m after {result.settle:g} s and parked within {result.tolerance}")
    print(f"converged / lost (strayed past {result.lost_distance:g} m after {result.settle:g} s, or did not park)")
    print(f"{'tracker':<24}" + "".join(f"{'noise ' + str(n):>22}" for n in noises) + f"{'RMS p95 [cm]':>14}  worst cell")
    for tracker in dict.fromkeys(c.tracker for c in result.cells):
        mine = [c for c in result.cells if c.tracker == tracker]
        worst = min(mine, key=lambda c: (c.converged, -c.rms_p95))
        rates = "".join(f"{100 * result.converged(tracker, noise=n):>14.0f}% / {100 * result.lost(tracker, noise=n):3.0f}%"
                        for n in noises)
        print(f"{tracker:<24}{rates}{100 * np.median([c.rms_p95 for c in mine]):>14.1f}  {worst.reference}, "
              f"{worst.lateral:g} m, {worst.heading:g}°, noise {worst.noise}: {100 * worst.converged:.0f} %")
    plot_robustness(result).savefig(out / "robust.png", dpi=110)
    print(f"wrote {out / 'robust.png'}")
    if args.json:
        Path(args.json).write_text(json.dumps({"cells": [dataclasses.asdict(c) for c in result.cells]}, indent=1))
        print(f"wrote {args.json}")
    return 0


def _output_folder(text: str, files: Sequence[str]) -> Path:
    """The output folder, made if need be; says so when it replaces an earlier run's files."""
    out = output_folder(text, what="--out")
    earlier = [name for name in files if (out / name).exists()]
    if earlier:
        print(f"replacing {', '.join(earlier)} of an earlier run in {out}", file=sys.stderr)
    return out


def _seed(text: str) -> int:
    if not text.isdigit():
        raise argparse.ArgumentTypeError(f"seed={text!r} must be an integer >= 0")
    return int(text)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nonholo", description="Motion control for nonholonomic wheeled robots.")
    commands = parser.add_subparsers(dest="command", required=True)
    p = commands.add_parser("demo", help="plan, time-scale and run the lecture's case")
    p.add_argument("--start", nargs=4, type=float, default=list(LECTURE_START), metavar=("X", "Y", "THETA", "V"))
    p.add_argument("--goal", nargs=4, type=float, default=list(LECTURE_GOAL), metavar=("X", "Y", "THETA", "V"))
    p.add_argument("--tf", type=float, default=LECTURE_TF, help=f"final time of the flat plan [s] (default {LECTURE_TF:g})")
    robot = Robot()  # the core's defaults
    p.add_argument("--v-max", type=float, default=robot.v_max, help=f"speed bound [m/s] (default {robot.v_max:g})")
    p.add_argument("--omega-max", type=float, default=robot.omega_max,
                   help=f"turn-rate bound [rad/s] (default {robot.omega_max:g})")
    p.add_argument("--a-max", type=float, default=robot.a_max,
                   help=f"acceleration bound [m/s^2] (default {robot.a_max:g})")
    p.add_argument("--omega-dot-max", type=float, default=robot.omega_dot_max,
                   help=f"turn-acceleration bound [rad/s^2] (default {robot.omega_dot_max:g})")
    p.add_argument("--timing", choices=TIMINGS, default="optimal",
                   help="the reference that is run and written: time-optimal (default) or the lecture's rescaling")
    p.add_argument("--dt", type=float, default=0.01, help="step of the open-loop run and the CSV [s]")
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.add_argument("--period", type=float, default=0.02, help="control period of the closed loop [s]")
    p.add_argument("--omega-n", type=float, default=1.5, help="natural frequency of the flatness tracker [rad/s]")
    p.add_argument("--input-noise", nargs=2, type=float, default=[0.02, 0.05], metavar=("SIGMA_V", "SIGMA_OMEGA"),
                   help="standard deviation of the input noise [m/s, rad/s]")
    p.add_argument("--seed", type=int, default=0, help="seed of the noise")
    p.add_argument("--park-time", type=float, default=30.0, help="time allowed to park after the reference [s]")
    p.set_defaults(run=demo)
    c = commands.add_parser("compare", help="every tracker on the suite of references, one table")
    c.add_argument("--period", type=float, default=0.02, help="control period [s]")
    c.add_argument("--input-noise", nargs=2, type=float, default=[0.02, 0.05], metavar=("SIGMA_V", "SIGMA_OMEGA"))
    c.add_argument("--seed", type=int, default=0)
    c.add_argument("--json", help="also write the table as JSON to this file")
    c.add_argument("--out", default="out/compare", help="output folder of the figure (default out/compare)")
    c.add_argument("--robust", action="store_true", help="the robustness matrix instead: each tracker then parking "
                   "from a grid of start offsets under noise, the fraction that converged, and its basin figure")
    c.add_argument("--seeds", type=int, default=3, help="--robust: seeded runs per cell (default 3)")
    c.set_defaults(run=compare)
    r = commands.add_parser("run", help="navigate a map end to end (a scenario TOML, or the embedded default)")
    r.add_argument("scenario", nargs="?", help="scenario TOML file (default: the embedded office scenario)")
    r.add_argument("--out", default="out/run", help="output folder (default out/run)")
    r.add_argument("--animate", action="store_true",
                   help="also write an animated GIF of the run (and MP4 where ffmpeg is installed)")
    r.add_argument("--html", action="store_true", help="also write run.html, a self-contained viewer of the run "
                   "(map, plans, time slider, V, ω and error over time)")
    r.add_argument("--mcap", action="store_true", help="also write the run as a ROS 2 bag (MCAP) in OUT/bag, for "
                   "Foxglove, RViz and ros2 bag")
    r.add_argument("--controller", choices=tuple(TRACKERS),
                   help="run this tracker (with its default gains) instead of the scenario's")
    r.add_argument("--timing", choices=TIMINGS, help="time the plans this way instead of as the scenario says")
    r.add_argument("--seed", type=_seed, help="seed of the noise instead of the scenario's")
    r.set_defaults(run=run)
    w = commands.add_parser("sweep", help="Monte Carlo sweep: varied settings, seeded runs, statistics per setting")
    w.add_argument("sweep", help="sweep TOML file")
    w.add_argument("--out", default="out/sweep", help="output folder; a sweep resumes from its run table there "
                   "(default out/sweep)")
    w.add_argument("--ray", metavar="ADDRESS", help="run the tasks on the Ray cluster at ADDRESS ('auto', "
                   "'ray://host:10001'), or 'local' to start one here")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    w.set_defaults(run=sweep)
    t = commands.add_parser("tune", help="tune a tracker's and the parking gains by seeded batch simulation (optuna)")
    t.add_argument("tuning", help="tuning TOML file")
    t.add_argument("--out", default="out/tune", help="output folder (default out/tune)")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(run=tune_gains)
    v = commands.add_parser("value", help="value functions of a Dubins car: the reach-avoid tube, the minimum time "
                            "and the value controller, with their figure")
    v.add_argument("--shape", nargs=3, type=int, default=[101, 101, 51], metavar=("NX", "NY", "NTHETA"),
                   help="grid points along x, y and θ (default 101 101 51)")
    v.add_argument("--horizon", type=float, default=2.0, help="horizon of the reach-avoid tube [s] (default 2)")
    v.add_argument("--out", default="out/value", help="output folder (default out/value)")
    v.add_argument("--quiet", action="store_true", help="no progress bar")
    v.set_defaults(run=value)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if hasattr(args, "start"):
        args.start, args.goal = _state(args.start), _state(args.goal)
    try:
        return int(args.run(args))
    except (InvalidInputError, InfeasibleError, ImportError) as error:
        print(f"nonholo {args.command}: {error}", file=sys.stderr)
        return 2
    except OSError as error:  # a file that cannot be written, a cluster out of reach, a closed pipe
        what = f"cannot write '{error.filename}': {error.strerror}" if error.filename else str(error) or repr(error)
        print(f"nonholo {args.command}: {what}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
