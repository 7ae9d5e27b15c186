"""Navigation scenarios as TOML files, checked field by field.

    map = "office"                  # a built-in map, or a map_server YAML path (relative to this file)
    start = [1.0, 1.0, 0.0]         # x [m], y [m], θ [rad]; the robot starts at rest
    goal = [14.0, 8.0, 1.5708]
    seed = 0
    period = 0.02                   # control period [s]
    max_time = 120.0                # [s]
    timing = "optimal"              # "optimal" (time-optimal, ends at rest) | "lecture" (the lecture's rescaling)
    margin = 0.05                   # clearance kept beyond the robot's radius [m]
    [robot]    v_max [m/s], omega_max [rad/s], a_max [m/s²], omega_dot_max [rad/s²], radius [m],
               and for a differential drive wheel_radius [m], track_width [m], wheel_speed_max [rad/s]
    [controller] kind = one of nonholo.TRACKERS ("flatness", "pure_pursuit", ...), and its gains
    [park]     k1, k2, k3           # Aicardi gains
    [noise]    input = [σ_V, σ_ω], measurement = [σ_x, σ_y, σ_θ, σ_V]
    [replan]   deviation = 0.3      # [m]
    tolerance = [0.05, 0.05]        # parked within [m, rad]
    [[obstacles]] t, x, y, radius   # a disc that appears at time t
"""

from __future__ import annotations

import datetime
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, cast

from nonholo import _core
from nonholo._args import number
from nonholo.control import TRACKERS
from nonholo.errors import InvalidInputError
from nonholo.maps import BUILTIN, Map, builtin_map, load_map
from nonholo.model import DiffDrive, Robot

ROBOT = ("v_max", "omega_max", "a_max", "omega_dot_max", "radius")
DRIVE = ("wheel_radius", "track_width", "wheel_speed_max")
PARK = {f.name: cast(float, f.default) for f in _core.PARK_FIELDS}
TIMINGS = tuple(_core.TIMINGS)
NOISE = ("input", "measurement")
REPLAN = ("deviation",)
OBSTACLE = ("t", "x", "y", "radius")
TOP = {"map", "start", "goal", "seed", "period", "max_time", "timing", "margin", "robot", "controller", "park",
       "noise", "replan", "tolerance", "obstacles"}
"""The fields of a scenario file."""
TABLES = {"robot": (*ROBOT, *DRIVE), "park": tuple(PARK), "noise": NOISE, "replan": REPLAN, "obstacles": OBSTACLE}
"""The keys of each of a scenario's tables but [controller] (its kind and the tracker's gains)."""


@dataclass(frozen=True)
class Obstacle:
    """A disc of ``radius`` [m] at (x, y) [m] that appears at ``t`` [s]."""

    t: float
    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class Scenario:
    """A navigation task."""

    source: str
    map_name: str
    map: Map
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    robot: Robot = field(default_factory=Robot)
    margin: float = 0.05
    """Clearance kept beyond the robot's radius [m]."""
    timing: str = "optimal"
    """How plans are timed: 'optimal' (time-optimal under all four bounds) or 'lecture'."""
    controller: str = "flatness"
    gains: dict[str, Any] = field(default_factory=dict)
    park: dict[str, float] = field(default_factory=lambda: dict(PARK))
    input_noise: tuple[float, float] = (0.0, 0.0)
    measurement_noise: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    seed: int = 0
    period: float = 0.02
    max_time: float = 120.0
    replan_deviation: float = 0.3
    tolerance: tuple[float, float] = (0.05, 0.05)
    obstacles: tuple[Obstacle, ...] = ()


class FieldReader:
    """Reads the fields of a TOML file's tables, each checked, errors naming the file and the field."""

    def __init__(self, source: str, data: dict[str, Any]) -> None:
        self.source, self.data = source, data

    def error(self, message: str) -> InvalidInputError:
        return InvalidInputError(f"{self.source}: {message}")

    def keys(self, table: dict[str, Any], allowed: set[str], where: str) -> None:
        for key in table:
            if key not in allowed:
                place = f"{where}." if where else ""
                raise self.error(f"unknown field '{place}{key}'; allowed: {', '.join(sorted(allowed))}")

    def number(self, table: dict[str, Any], name: str, where: str, default: float | None = None) -> float:
        if name not in table:
            if default is None:
                raise self.error(f"missing field '{where}{name}' (a number)")
            return default
        try:
            return number(f"{where}{name}", table[name])
        except InvalidInputError as error:
            raise self.error(str(error)) from None

    def integer(self, table: dict[str, Any], name: str, where: str, default: int | None, minimum: int,
                unit: str = "", maximum: int | None = None) -> int:
        """An integer field in [``minimum``, ``maximum``] (a bool is not one)."""
        bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        allowed = f"an integer {bound}{f' [{unit}]' if unit else ''}"
        if name not in table:
            if default is None:
                raise self.error(f"missing field '{where}{name}' ({allowed})")
            return default
        value = table[name]
        if (isinstance(value, bool) or not isinstance(value, int) or value < minimum
                or (maximum is not None and value > maximum)):
            raise self.error(f"{where}{name}={value!r} must be {allowed}")
        return value

    def vector(self, table: dict[str, Any], name: str, size: int, layout: str, default: tuple | None = None) -> tuple:
        if name not in table:
            if default is None:
                raise self.error(f"missing field '{name}' (expected {layout})")
            return default
        value = table[name]
        if (not isinstance(value, list) or len(value) != size
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)):
            raise self.error(f"{name}={value!r} must be {layout}")
        try:
            values = tuple(number(f"{name}[{i}]", v) for i, v in enumerate(value))
        except InvalidInputError as error:
            raise self.error(str(error)) from None
        if not all(math.isfinite(v) for v in values):
            raise self.error(f"{name}={value!r} must be {layout}, each finite")
        return values

    def table(self, name: str) -> dict[str, Any]:
        value = self.data.get(name, {})
        if not isinstance(value, dict):
            raise self.error(f"{name} must be a table ([{name}])")
        return value


def _load_scenario_map(reader: FieldReader, folder: Path | None) -> tuple[str, Map]:
    if "map" not in reader.data:
        raise reader.error(f"missing field 'map' (a built-in map {', '.join(map(repr, BUILTIN))} or a map_server YAML path)")
    name = reader.data["map"]
    if not isinstance(name, str):
        raise reader.error(f"map={name!r} must be a built-in map name or a path")
    if name in BUILTIN:
        return name, builtin_map(name)
    path = Path(name) if folder is None or Path(name).is_absolute() else folder / name
    if not path.is_file():
        raise reader.error(
            f"map='{name}' is neither a built-in map ({', '.join(map(repr, BUILTIN))}) nor an existing file ({path})"
        )
    try:
        return name, load_map(path)
    except InvalidInputError as error:
        raise reader.error(f"map: {error}") from None


def _robot(r: FieldReader) -> Robot:
    """The [robot] table: the core's defaults for what it leaves out; a drive needs its
    wheel_radius and track_width."""
    table = r.table("robot")
    r.keys(table, {*ROBOT, *DRIVE}, "robot")
    bounds = {k: r.number(table, k, "robot.") for k in ROBOT if k in table}
    wheels = {k: r.number(table, k, "robot.") for k in DRIVE if k in table}
    if wheels and not {"wheel_radius", "track_width"} <= wheels.keys():
        raise r.error("robot.wheel_speed_max needs robot.wheel_radius and robot.track_width (a differential drive)")
    try:
        return Robot(**bounds, drive=DiffDrive(**wheels) if wheels else None)
    except InvalidInputError as error:
        raise r.error(f"robot.{error}") from None


def parse_scenario(text: str, *, source: str = "<scenario>", folder: Path | None = None) -> Scenario:
    """A scenario from TOML text; paths are relative to ``folder``."""
    return scenario_from_data(read_toml(text, source), source=source, folder=folder)


MAX_DEPTH = 16
"""The deepest nesting of tables and arrays a nonholo file may have (its own go 4 deep)."""


def read_toml(text: str, source: str) -> dict[str, Any]:
    """The tables of TOML ``text``; ``source`` names it in the error. Refused: nesting deeper
    than :data:`MAX_DEPTH`, and dates or times, which no nonholo file takes."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InvalidInputError(f"{source}: not valid TOML ({error})") from None
    except RecursionError:
        raise InvalidInputError(f"{source}: tables or arrays nest deeper than {MAX_DEPTH}") from None
    stack: list[tuple[str, Any, int]] = [("", data, 0)]
    while stack:
        where, value, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise InvalidInputError(f"{source}: '{where}' nests tables or arrays deeper than {MAX_DEPTH}")
        if isinstance(value, (datetime.date, datetime.time)):
            raise InvalidInputError(f"{source}: {where}={value.isoformat()} is a date or time, which no field takes")
        items = value.items() if isinstance(value, dict) else enumerate(value) if isinstance(value, list) else ()
        for key, item in items:
            name = f"{where}[{key}]" if isinstance(key, int) else f"{where}.{key}" if where else key
            stack.append((name, item, depth + 1))
    return data


def control_fields(r: FieldReader) -> dict[str, Any]:
    """The fields that a scenario shares with a tracking case, as :class:`Scenario` names them:
    robot, controller (kind and gains), park, noise, seed, period and tolerance."""
    data = r.data
    controller = r.table("controller")
    kind = controller.get("kind", "flatness")
    if not isinstance(kind, str) or kind not in TRACKERS:
        raise r.error(f"controller.kind={kind!r} must be one of {', '.join(map(repr, TRACKERS))}")
    park_table = r.table("park")
    r.keys(park_table, set(PARK), "park")
    noise = r.table("noise")
    r.keys(noise, set(NOISE), "noise")
    seed = r.integer(data, "seed", "", 0, 0)
    return dict(
        robot=_robot(r),
        controller=kind,
        gains={k: v for k, v in controller.items() if k != "kind"},
        park={k: r.number(park_table, k, "park.", default) for k, default in PARK.items()},
        input_noise=r.vector(noise, "input", 2, "[sigma_v, sigma_omega]", (0.0, 0.0)),
        measurement_noise=r.vector(noise, "measurement", 4, "[sigma_x, sigma_y, sigma_theta, sigma_v]", (0.0,) * 4),
        seed=seed,
        period=r.number(data, "period", "", 0.02),
        tolerance=r.vector(data, "tolerance", 2, "[position, heading]", (0.05, 0.05)),
    )


CONTROL = {"robot", "controller", "park", "noise", "seed", "period", "tolerance"}
"""The fields of :func:`control_fields`."""


def scenario_from_data(data: dict[str, Any], *, source: str, folder: Path | None = None) -> Scenario:
    """A scenario from the tables of its TOML file, each field checked; paths are relative to ``folder``."""
    r = FieldReader(source, data)
    r.keys(data, TOP, "")
    map_name, grid = _load_scenario_map(r, folder)
    control = control_fields(r)
    timing = data.get("timing", "optimal")
    if not isinstance(timing, str) or timing not in TIMINGS:
        raise r.error(f"timing={timing!r} must be one of {', '.join(map(repr, TIMINGS))}")
    replan = r.table("replan")
    r.keys(replan, set(REPLAN), "replan")
    obstacles = data.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise r.error("obstacles must be an array of tables ([[obstacles]])")
    parsed = []
    for i, o in enumerate(obstacles):
        if not isinstance(o, dict):
            raise r.error(f"obstacles[{i}] must be a table with t, x, y, radius")
        r.keys(o, set(OBSTACLE), f"obstacles[{i}]")
        parsed.append(Obstacle(*(r.number(o, k, f"obstacles[{i}].") for k in OBSTACLE)))
    return Scenario(
        source=source,
        map_name=map_name,
        map=grid,
        start=r.vector(data, "start", 3, "[x, y, theta]"),
        goal=r.vector(data, "goal", 3, "[x, y, theta]"),
        margin=r.number(data, "margin", "", 0.05),
        timing=timing,
        max_time=r.number(data, "max_time", "", 120.0),
        replan_deviation=r.number(replan, "deviation", "replan.", 0.3),
        obstacles=tuple(parsed),
        **control,
    )


# The core's names for the scenario's fields, where they differ (a tracker's period is the
# scenario's).
_FIELDS = {
    **{f.name: f"controller.{f.name}" for kind in _core.TRACKERS.values() for f in kind.fields},
    **{name: f"robot.{name}" for name in ROBOT},
    **{name: f"park.{name}" for name in PARK},
    "period": "period",  # the scenario's, which is also the LQR's
    "input_noise": "noise.input",
    "measurement_noise": "noise.measurement",
    "replan_deviation": "replan.deviation",
    "goal_tolerance": "tolerance",
}


def scenario_error(source: str, error: InvalidInputError) -> InvalidInputError:
    """The core's refusal of a value of the scenario file ``source``, naming the file and the
    field as the file has it (the core's error carries the field it refused: ``field``,
    ``value``, ``allowed``)."""
    field = getattr(error, "field", None)
    if field is None:
        return InvalidInputError(f"{source}: {error}")
    base, _, index = field.partition("[")
    name = _FIELDS.get(base, base) + (f"[{index}" if index else "")
    return InvalidInputError(f"{source}: {name}={error.value} must be {error.allowed}")


def tracker_settings(source: str, kind: str, gains: dict[str, Any], period: float) -> dict[str, Any]:
    """A [controller] table's settings of tracker ``kind``, each key one of the tracker's
    fields; a field set at the run's period (the LQR's schedule) is ``period`` [s], not the
    table's. The core checks the values when it builds the tracker."""
    fields = _core.TRACKERS[kind].fields
    allowed = [f.name for f in fields if not f.run_period]
    for key in gains:
        if key not in allowed:
            raise InvalidInputError(f"{source}: controller.{key} is not a setting of '{kind}'; allowed: {', '.join(allowed)}")
    return {**gains, **{f.name: period for f in fields if f.run_period}}


def tracker_spec(scenario: Scenario) -> _core.TrackerSpec:
    """The scenario's [controller] table as the core's typed tracker settings, the navigator's
    defaults for the rest (an LQR's gains are scheduled at the scenario's period, an MPC
    predicts at its own)."""
    settings = tracker_settings(scenario.source, scenario.controller, scenario.gains, scenario.period)
    try:
        return _core.TrackerSpec(scenario.controller, settings)
    except InvalidInputError as error:
        raise scenario_error(scenario.source, error) from None


def load_scenario(path: str | Path) -> Scenario:
    """Reads a scenario TOML file."""
    path = Path(path)
    return parse_scenario(read_text(path, "scenario"), source=str(path), folder=path.parent)


def read_text(path: Path, what: str) -> str:
    """The UTF-8 text of the ``what`` file at ``path``, or an error that says why not."""
    if not path.is_file():
        raise InvalidInputError(f"{what} file '{path}' does not exist")
    try:
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as error:
        raise InvalidInputError(f"{path}: not UTF-8 text (byte {error.start})") from None


DEFAULT_SCENARIO = "nonholo/scenarios/office.toml"


def default_scenario_text() -> str:
    """The TOML of the embedded default scenario."""
    return (resources.files("nonholo") / "scenarios" / "office.toml").read_text()


def default_scenario() -> Scenario:
    """The embedded default: across the office floor, with an obstacle that appears on the way."""
    return parse_scenario(default_scenario_text(), source=DEFAULT_SCENARIO)


__all__ = ["Obstacle", "Scenario", "default_scenario", "load_scenario", "parse_scenario", "scenario_error", "tracker_spec"]
