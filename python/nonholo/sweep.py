"""Monte Carlo sweeps: one case, fields of it varied over a grid of settings, seeded runs of
each setting, and statistics per setting with 95 % confidence intervals.

    runs = 40                  # runs per setting, seeds first_seed … first_seed + runs − 1
    first_seed = 0
    [case]                     # a tracking case: the tracker, then Aicardi parking, on the plant
    reference = "lecture"      # one of the suite's references (those of `nonholo compare`)
    offset = [0.0, 0.0, 0.0]   # start offset from the reference's start: dx [m], dy [m], dθ [rad]
    park_time = 20.0           # time allowed to park after the reference [s]
    delay = 0                  # actuation delay [periods]
    period, tolerance, [case.robot], [case.controller], [case.park], [case.noise] as in a scenario
    # … or a navigation case: scenario = "maze.toml" (a scenario file, or "default", the
    # embedded one), and any scenario field beside it overrides the file's
    [vary]                     # dotted fields of the case, each with a list of values
    "noise.input" = [[0.0, 0.0], [0.02, 0.05]]
    "controller.kpx" = [0.5, 1.0, 2.0]

A run succeeds when the robot ends parked within the tolerance (a navigation run: done, with
no collision and in time). The settings are the product of the varied values.
"""

from __future__ import annotations

import copy
import functools
import itertools
import json
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nonholo.control import TRACKERS, PostureRegulator, TrackThenPark
from nonholo.errors import InvalidInputError
from nonholo.model import Robot
from nonholo.nav import navigate
from nonholo.scenario import (
    CONTROL,
    DEFAULT_SCENARIO,
    TOP,
    FieldReader,
    Scenario,
    control_fields,
    default_scenario_text,
    read_text,
    read_toml,
    scenario_error,
    scenario_from_data,
    tracker_settings,
)
from nonholo.sim import simulate_many
from nonholo.suite import references
from nonholo.trajectory import Trajectory

TRACK = {*CONTROL, "reference", "offset", "park_time", "delay"}
"""The fields of a tracking case."""
SWEEP = {"runs", "first_seed", "case", "vary"}
"""The fields of a sweep file."""
LARGEST = 1e100
"""The largest offset [m, rad], as the core bounds a coordinate (squared distances stay finite)."""
MAX_RUNS = 10_000_000
"""The most runs a sweep may ask for (settings × runs)."""
MAX_SETTINGS = 100_000
"""The most settings a sweep may vary over (each is checked before the first run)."""
OUTCOMES = {
    "success": "",
    "final_position_error": "m",
    "final_heading_error": "rad",
    "time_to_goal": "s",
    "rms_tracking_error": "m",
    "saturated_fraction": "",
    "control_effort": "m^2/s + rad^2/s",
    "solver_failures": "",
}
"""What a run gives, with its unit. time_to_goal is NaN for a run that failed; solver_failures
counts the periods whose tracker optimization (MPC) failed."""


@dataclass(frozen=True)
class TrackingCase:
    """A tracker and then the Aicardi regulator on one of the suite's references, run on the
    robot's plant from the reference's start plus ``offset``."""

    source: str
    reference_name: str
    robot: Robot
    controller: str
    gains: dict[str, Any]
    park: dict[str, float]
    input_noise: tuple[float, float]
    measurement_noise: tuple[float, float, float, float]
    period: float
    tolerance: tuple[float, float]
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    park_time: float = 20.0
    delay: int = 0
    seed: int = 0

    @property
    def reference(self) -> Trajectory:
        return _suite()[self.reference_name]

    def controllers(self, n: int) -> list[TrackThenPark]:
        """n fresh controllers of the case (one per run)."""
        settings = tracker_settings(self.source, self.controller, self.gains, self.period)
        goal = self.reference.sample(self.reference.duration)
        goal_pose = (goal.x[0], goal.y[0], goal.theta[0])
        try:
            return [
                TrackThenPark(
                    TRACKERS[self.controller](self.reference, robot=self.robot, **settings),
                    PostureRegulator(goal_pose, robot=self.robot, **self.park), tolerance=self.tolerance,
                )
                for _ in range(n)
            ]
        except InvalidInputError as error:
            raise scenario_error(self.source, error) from None

    def run(self, seeds: Sequence[int]) -> list[dict[str, Any]]:
        """The outcomes (:data:`OUTCOMES`) of one run per seed, in parallel over the cores."""
        s = self.reference.sample(0.0)
        initial = (s.x[0] + self.offset[0], s.y[0] + self.offset[1], s.theta[0] + self.offset[2], s.v[0])
        metrics = simulate_many(
            self.controllers(len(seeds)), initial=initial, seeds=seeds, reference=self.reference,
            period=self.period, duration=self.reference.duration + self.park_time, input_noise=self.input_noise,
            measurement_noise=self.measurement_noise, delay=self.delay, stop_at_goal=self.tolerance, trajectories=False,
        )
        rows = []
        for m in metrics:
            success = m.final_position_error <= self.tolerance[0] and m.final_heading_error <= self.tolerance[1]
            rows.append(dict(
                success=bool(success), final_position_error=m.final_position_error,
                final_heading_error=m.final_heading_error, time_to_goal=m.time_to_goal if success else math.nan,
                rms_tracking_error=m.rms_position_error, saturated_fraction=m.saturated_fraction,
                control_effort=m.control_effort, solver_failures=m.solver_failures,
            ))
        return rows


@functools.cache
def _suite() -> dict[str, Trajectory]:
    """The suite's references, computed once (three are time-optimal solves)."""
    return references()


def tracking_case(data: dict[str, Any], *, source: str) -> TrackingCase:
    """A tracking case from its table (the fields of :data:`TRACK`), each checked."""
    r = FieldReader(source, data)
    r.keys(data, TRACK, "")
    names = tuple(_suite())
    name = data.get("reference")
    if name not in names:
        raise r.error(f"reference={name!r} must be one of the suite's references: {', '.join(map(repr, names))}")
    delay = r.integer(data, "delay", "", 0, 0, "periods")
    park_time = r.number(data, "park_time", "", 20.0)
    if park_time < 0:
        raise r.error(f"park_time={park_time!r} must be >= 0 [s]")
    offset = r.vector(data, "offset", 3, "[dx, dy, dtheta]", (0.0, 0.0, 0.0))
    if any(abs(v) > LARGEST for v in offset):
        raise r.error(f"offset={list(offset)} must be within ±{LARGEST:g} [m, m, rad]")
    case = TrackingCase(
        source=source, reference_name=name, offset=offset,
        park_time=park_time, delay=delay, **control_fields(r),
    )
    case.controllers(1)  # the gains checked now, not in the first run
    try:
        case.run([])  # and the run's settings, by the core's check of a batch
    except InvalidInputError as error:
        raise scenario_error(source, error) from None
    return case


@dataclass(frozen=True)
class Sweep:
    """A case and the fields varied over it (see the module's documentation)."""

    source: str
    case: dict[str, Any]
    """The case's table, as the file has it."""
    vary: dict[str, list[Any]]
    """The varied dotted fields and their values."""
    runs: int
    first_seed: int = 0
    folder: Path | None = None
    """Where paths of the case are relative to."""

    @property
    def kind(self) -> str:
        """'navigate' (a scenario) or 'track' (a reference of the suite)."""
        return "navigate" if "scenario" in self.case else "track"

    @property
    def seeds(self) -> list[int]:
        return list(range(self.first_seed, self.first_seed + self.runs))

    def settings(self) -> list[dict[str, Any]]:
        """Each combination of the varied values, in order (the last field varies fastest)."""
        return self._settings

    @functools.cached_property
    def _settings(self) -> list[dict[str, Any]]:
        return [dict(zip(self.vary, values, strict=True)) for values in itertools.product(*self.vary.values())]

    def label(self, setting: dict[str, Any]) -> str:
        return ", ".join(f"{key} = {json.dumps(value)}" for key, value in setting.items()) or "the case"

    def task(self, index: int) -> Task:
        """The runs of setting ``index`` as a picklable task (for a process or a Ray worker)."""
        setting = self.settings()[index]
        data = copy.deepcopy(self.case)
        source = f"{self.source} (setting {index}: {self.label(setting)})"
        for key, value in setting.items():
            _assign(data, key, value, source)
        return Task(self.kind, data, source, self.folder)


@dataclass(frozen=True)
class Task:
    """The runs of one setting: the case's table with the setting applied."""

    kind: str
    data: dict[str, Any]
    source: str
    folder: Path | None

    def check(self) -> None:
        """Refuses a bad field before any run, naming the setting."""
        if self.kind == "track":
            tracking_case(self.data, source=self.source)
        else:
            _scenario(self.data, self.source, self.folder, 0)

    def run(self, seeds: Sequence[int]) -> list[dict[str, Any]]:
        """The outcomes (:data:`OUTCOMES`) of one run per seed; a value the runs refuse is
        named with its setting."""
        try:
            if self.kind == "track":
                return tracking_case(self.data, source=self.source).run(seeds)
            return [_navigation_outcome(_scenario(self.data, self.source, self.folder, seed)) for seed in seeds]
        except InvalidInputError as error:
            message = str(error)
            raise InvalidInputError(message if message.startswith(self.source) else f"{self.source}: {message}") from None


def run_task(task: Task, seeds: Sequence[int]) -> list[dict[str, Any]]:
    """``task.run(seeds)``, as a plain function (what a Ray worker calls)."""
    return task.run(seeds)


def _scenario(data: dict[str, Any], source: str, folder: Path | None, seed: int) -> Scenario:
    """The navigation case's scenario with ``seed``: its file, overridden by the case's fields."""
    data = dict(data)
    name = data.pop("scenario")
    if name == "default":
        base, base_source, base_folder = read_toml(default_scenario_text(), DEFAULT_SCENARIO), source, None
    elif isinstance(name, str):
        path = Path(name) if folder is None or Path(name).is_absolute() else folder / name
        base, base_source, base_folder = read_toml(read_text(path, "scenario"), str(path)), source, path.parent
    else:
        raise InvalidInputError(f"{source}: scenario={name!r} must be a scenario file or 'default'")
    for key, value in data.items():
        if key not in TOP:
            raise InvalidInputError(f"{source}: unknown field '{key}'; allowed: scenario, {', '.join(sorted(TOP))}")
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            base[key] = {**base[key], **value}
        else:
            base[key] = value
    base["seed"] = seed
    return scenario_from_data(base, source=base_source, folder=base_folder)


def _navigation_outcome(scenario: Scenario) -> dict[str, Any]:
    result = navigate(scenario)
    m = result.metrics()
    success = result.status == "done"
    return dict(
        success=success, final_position_error=m["final_position_error"], final_heading_error=m["final_heading_error"],
        time_to_goal=m["time"] if success else math.nan, rms_tracking_error=m["rms_tracking_error"],
        saturated_fraction=m["saturated_fraction"], control_effort=m["control_effort"],
        solver_failures=m["solver_failures"],
    )


def _assign(data: dict[str, Any], dotted: str, value: Any, source: str) -> None:
    *tables, name = dotted.split(".")
    for k, table in enumerate(tables):
        data = data.setdefault(table, {})
        if not isinstance(data, dict):
            raise InvalidInputError(f"{source}: '{'.'.join(tables[:k + 1])}' is not a table, so '{dotted}' cannot be varied")
    data[name] = value


def parse_sweep(text: str, *, source: str = "<sweep>", folder: Path | None = None) -> Sweep:
    """A sweep from TOML text; paths are relative to ``folder``."""
    data = read_toml(text, source)
    r = FieldReader(source, data)
    r.keys(data, SWEEP, "")
    runs = r.integer(data, "runs", "", None, 1, maximum=MAX_RUNS)
    counts = {"runs": runs, "first_seed": r.integer(data, "first_seed", "", 0, 0, maximum=2**64 - runs)}
    case, vary = r.table("case"), r.table("vary")
    allowed = TOP | {"scenario"} if "scenario" in case else TRACK
    for key, values in vary.items():
        if key.split(".")[0] not in allowed - {"seed"}:
            raise r.error(f"vary: '{key}' is not a field of the case; allowed: "
                          f"{', '.join(sorted(allowed - {'seed'}))} (seeds come from runs and first_seed)")
        if not isinstance(values, list) or not values:
            raise r.error(f"vary.'{key}'={values!r} must be a non-empty list of values")
    settings = math.prod(len(v) for v in vary.values())
    if settings > MAX_SETTINGS:
        raise r.error(f"vary gives {settings:.3g} settings (the product of its lists' lengths); at most {MAX_SETTINGS:g}")
    if settings * counts["runs"] > MAX_RUNS:
        total = settings * counts["runs"]
        raise r.error(f"{settings} settings × runs={counts['runs']} is {total:.3g} runs; at most {MAX_RUNS:g}")
    sweep = Sweep(source, case, {k: list(v) for k, v in vary.items()}, counts["runs"], counts["first_seed"], folder)
    for i in range(len(sweep.settings())):
        sweep.task(i).check()
    return sweep


def load_sweep(path: str | Path) -> Sweep:
    """Reads a sweep TOML file."""
    path = Path(path)
    return parse_sweep(read_text(path, "sweep"), source=str(path), folder=path.parent)


def chunks(seeds: Sequence[int], size: int) -> Iterator[list[int]]:
    for i in range(0, len(seeds), size):
        yield list(seeds[i:i + size])


__all__ = ["OUTCOMES", "Sweep", "Task", "TrackingCase", "chunks", "load_sweep", "parse_sweep", "run_task", "tracking_case"]
