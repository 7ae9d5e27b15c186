"""Navigate a map end to end: plan (A*), smooth, time-scale, track, park, replan."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from nonholo import _core
from nonholo.errors import InvalidInputError
from nonholo.maps import Map
from nonholo.scenario import Scenario, scenario_error, tracker_spec
from nonholo.tables import Columns, Tabular, input_columns, solver_columns, state_columns
from nonholo.trajectory import Trajectory, TrajectorySample


@dataclass(frozen=True)
class Plan:
    """A plan the navigator made."""

    t: float
    """When [s]."""
    reason: str
    """Why: 'start', 'strayed … m from the plan', 'obstacle on the plan', 'obstacle ahead' (the collision monitor)."""
    grid_path: NDArray[np.float64]
    """The A* path, (n, 2) cell centres [m]."""
    reference: Trajectory
    """The reference on the smooth path, timed as the scenario says (its time starts at ``t``)."""

    def samples(self, spacing: float = 0.05) -> TrajectorySample:
        """The reference sampled about every ``spacing`` [m] along it (to draw or publish it)."""
        reference = self.reference
        count = max(2, math.ceil(reference.length / spacing))
        return reference.sample(np.linspace(0.0, reference.duration, count))


UNITS = {
    "time": "s", "final_position_error": "m", "final_heading_error": "rad", "driven_length": "m", "time_tracking": "s",
    "time_parking": "s", "rms_tracking_error": "m", "max_tracking_error": "m", "control_effort": "m^2/s + rad^2/s",
    "saturated_fraction": "", "solver_failures": "", "seed": "", "plans": "", "replans": "",
}
"""The unit of each number of :meth:`NavResult.metrics`."""


@dataclass(frozen=True)
class NavResult(Tabular):
    """A navigation run, one row per control period (``to_csv``, ``to_parquet``: the table of
    :meth:`columns`)."""

    scenario: Scenario
    t: NDArray[np.float64]
    states: NDArray[np.float64]
    """True states (n, 4): x, y, θ, V."""
    estimates: NDArray[np.float64]
    """The noisy estimates the navigator acted on (n, 4)."""
    commands: NDArray[np.float64]
    """The navigator's commands (n, 2): V, ω."""
    limited: NDArray[np.float64]
    """What the actuators made of them (n, 2): within the robot's bounds and rates."""
    applied: NDArray[np.float64]
    """The motion input (n, 2): the limited command plus the input noise."""
    modes: tuple[str, ...]
    """Mode per period: plan, escape (driving straight away from an obstacle the robot's disc
    touches, where no plan can start), stop (braking to plan again at rest, where no plan could
    be made in motion), turn (in place, before a plan made at rest), track, park, done, failed."""
    reference: NDArray[np.float64]
    """The reference pose tracked (n, 3): x [m], y [m], θ [rad]; NaN in the periods without one
    (planning, turning in place, parking)."""
    errors: NDArray[np.float64]
    """(n, 2): distance [m] and |heading difference| [rad] of the true state to the reference
    tracked; NaN where none is."""
    saturated: NDArray[np.bool_]
    """Whether a limit of the robot changed the command, (n,)."""
    solver_failed: NDArray[np.bool_]
    """Whether the tracker's optimization failed (an MPC tick over its budget or infeasible), (n,)."""
    solver_status: tuple[str, ...]
    """The status of the tracker's optimization per period ('Solved', 'MaxIterations', …; '' where it ran none)."""
    solver_iterations: NDArray[np.int64]
    """Its iterations, (n,); 0 where it ran none."""
    plans: tuple[Plan, ...]
    final_map: Map
    """The map with the obstacles that appeared."""
    status: str
    """'done' or 'failed'."""
    failure: str | None
    summary: dict[str, float]
    """The core's summary numbers (time, final errors, driven length, time per phase, tracking
    error, effort, saturated fraction, periods whose tracker optimization failed)."""

    def columns(self) -> Columns:
        """The run as a table: t; the true state x, y, theta, v; estimate_*; command_v,
        command_omega, limited_*, applied_*; reference_x, reference_y, reference_theta and
        position_error and heading_error (NaN where no reference is tracked); saturated, solver_failed,
        solver_status, solver_iterations, mode."""
        r = self.reference
        return {"t": ("s", self.t), **state_columns("", self.states), **state_columns("estimate_", self.estimates),
                **input_columns("command_", self.commands), **input_columns("limited_", self.limited),
                **input_columns("applied_", self.applied), "reference_x": ("m", r[:, 0]), "reference_y": ("m", r[:, 1]),
                "reference_theta": ("rad", r[:, 2]), "position_error": ("m", self.errors[:, 0]),
                "heading_error": ("rad", self.errors[:, 1]), "saturated": ("", self.saturated),
                **solver_columns(self.solver_failed, self.solver_status, self.solver_iterations),
                "mode": ("", self.modes)}

    def metrics(self) -> dict[str, float | int | str | None]:
        """Summary numbers of the run, with its status, tracker, timing law, seed and number of plans."""
        s = self.scenario
        return {"status": self.status, "failure": self.failure, "controller": s.controller, "timing": s.timing,
                "seed": s.seed, **self.summary,
                "plans": len(self.plans), "replans": max(len(self.plans) - 1, 0)}


def navigate(scenario: Scenario, *, progress: Callable[[float, str], None] | None = None) -> NavResult:
    """Runs ``scenario``; ``progress(t, mode)`` is called about once a second of wall time."""
    s = scenario
    tracker = tracker_spec(s)
    try:
        navigator = _core.Navigator(
            s.map.grid,
            start=list(s.start),
            goal=list(s.goal),
            robot=s.robot,
            margin=s.margin,
            timing=s.timing,
            tracker=tracker,
            park=s.park,
            period=s.period,
            input_noise=list(s.input_noise),
            measurement_noise=list(s.measurement_noise),
            seed=s.seed,
            replan_deviation=s.replan_deviation,
            goal_tolerance=list(s.tolerance),
            max_time=s.max_time,
            obstacles=[[o.t, o.x, o.y, o.radius] for o in s.obstacles],
        )
    except InvalidInputError as error:
        raise scenario_error(s.source, error) from None
    last_report = time.monotonic()
    chunk = 2.0
    while True:
        mode, t, _ = navigator.status()
        if mode in ("done", "failed"):
            break
        navigator.run_until(t + chunk)
        if progress is not None and time.monotonic() - last_report > 1.0:
            progress(*navigator.status()[1::-1])
            last_report = time.monotonic()
    mode, _, failure = navigator.status()
    record = navigator.record()
    plans = tuple(Plan(p["t"], p["reason"], p["grid_path"], Trajectory(p["reference"])) for p in navigator.plans())
    return NavResult(
        scenario=s,
        t=record["t"],
        states=record["states"],
        estimates=record["estimates"],
        commands=record["commands"],
        limited=record["limited"],
        applied=record["applied"],
        modes=tuple(record["modes"]),
        reference=record["reference"],
        errors=record["errors"],
        saturated=np.asarray(record["saturated"], dtype=bool),
        solver_failed=np.asarray(record["solver_failed"], dtype=bool),
        solver_status=tuple(record["solver_status"]),
        solver_iterations=np.asarray(record["solver_iterations"], dtype=np.int64),
        plans=plans,
        final_map=Map(grid=navigator.map(), source=s.map.source),
        status=mode,
        failure=failure,
        summary=navigator.metrics(),
    )
