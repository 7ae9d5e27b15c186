"""Closed-loop simulation on the robot's plant: zero-order hold, the robot's bounds and rate
limits, actuation delay, seeded input and measurement noise, the exact unicycle step."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, fields
from typing import Any, Literal, Protocol, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nonholo import _core
from nonholo._args import floats, number, numbers
from nonholo.control import Controller
from nonholo.errors import InvalidInputError
from nonholo.model import Robot
from nonholo.tables import Columns, Tabular, input_columns, solver_columns, state_columns
from nonholo.trajectory import Trajectory, TrajectorySample


class ControllerLike(Protocol):
    def command(self, t: float, state: Sequence[float]) -> tuple[float, float]: ...
    def reset(self) -> None: ...


@dataclass(frozen=True)
class Metrics:
    """Metrics of a run (errors against the reference, and its end or the goal)."""

    rms_position_error: float
    """RMS distance to the reference [m] (to its final pose after its end)."""
    max_position_error: float
    """Largest distance to the reference [m]."""
    rms_heading_error: float
    """RMS wrapped heading error [rad]."""
    max_heading_error: float
    """Largest heading error [rad]."""
    final_position_error: float
    """Final distance to the goal [m]."""
    final_heading_error: float
    """Final heading error to the goal [rad]."""
    time_to_goal: float
    """From when the robot stays within the goal tolerance [s] (NaN: never)."""
    control_effort: float
    """∫ (V² + ω²) dt of the applied command."""
    saturated_fraction: float
    """Fraction of periods where a bound clipped the command."""
    solver_failures: int
    """Periods where the controller's optimization was not solved to tolerance (MPC: its QP
    stopped by its budget, the command the plan it reached; or infeasible, the last plan's)."""


@dataclass(frozen=True)
class BatchMetrics:
    """The metrics of a batch of runs as columns: ``batch.final_position_error`` is the array
    (n,) of that metric over the runs (each field of :class:`Metrics`, and ``stopped_at_goal``);
    ``batch[i]`` is run i's :class:`Metrics`, and iterating gives them in order."""

    columns: dict[str, NDArray[Any]]

    def __len__(self) -> int:
        return len(self.columns["stopped_at_goal"])

    def __getitem__(self, i: int) -> Metrics:
        return Metrics(**{f.name: self.columns[f.name][i].item() for f in fields(Metrics)})

    def __iter__(self) -> Iterator[Metrics]:
        return (self[i] for i in range(len(self)))

    def __getattr__(self, name: str) -> NDArray[Any]:
        if name != "columns" and name in self.columns:
            return self.columns[name]
        raise AttributeError(f"BatchMetrics has no column {name!r}")


UNITS = {
    "rms_position_error": "m", "max_position_error": "m", "rms_heading_error": "rad", "max_heading_error": "rad",
    "final_position_error": "m", "final_heading_error": "rad", "time_to_goal": "s", "control_effort": "m^2/s + rad^2/s",
    "saturated_fraction": "", "solver_failures": "",
}
"""The unit of each field of :class:`Metrics`."""


@dataclass(frozen=True)
class SimResult(Tabular):
    """A closed-loop run: one row per control period (``to_csv``, ``to_parquet``: the table of
    :meth:`columns`)."""

    t: NDArray[np.float64]
    """Times [s], (n,)."""
    states: NDArray[np.float64]
    """True states (n, 4): x, y, θ, V."""
    measured: NDArray[np.float64]
    """What the controller measured (n, 4)."""
    commands: NDArray[np.float64]
    """Controller commands (n, 2): V, ω."""
    limited: NDArray[np.float64]
    """What the actuators made of them (n, 2): delayed, within the robot's bounds and rates."""
    applied: NDArray[np.float64]
    """The motion input (n, 2): the limited command plus the input noise."""
    saturated: NDArray[np.bool_]
    """Whether a bound clipped the command, (n,)."""
    solver_failed: NDArray[np.bool_]
    """Whether the controller's optimization failed that period (an MPC tick stopped by its
    budget or infeasible), (n,); ``metrics.solver_failures`` counts them."""
    solver_status: tuple[str, ...]
    """The status of that period's optimization ('Solved', 'MaxIterations', 'MaxTime',
    'Infeasible' or 'NumericalError'; '' where it ran none)."""
    solver_iterations: NDArray[np.int64]
    """Its iterations, (n,); 0 where it ran none."""
    modes: tuple[str, ...]
    """The controller's phase per period: 'track', 'park', 'align' or 'safe' (a safety filter
    replaced the nominal command)."""
    reference: TrajectorySample | None
    """The reference at the same times (its final pose at rest after its end)."""
    errors: NDArray[np.float64] | None
    """(n, 2): distance [m] and |heading difference| [rad] to the reference."""
    metrics: Metrics
    stopped_at_goal: bool

    def columns(self) -> Columns:
        """The run as a table: t; the true state x, y, theta, v; measured_*; command_v,
        command_omega, limited_*, applied_*; reference_x, reference_y, reference_theta,
        position_error, heading_error (with a reference); saturated, solver_failed, solver_status,
        solver_iterations, mode."""
        columns: Columns = {"t": ("s", self.t), **state_columns("", self.states), **state_columns("measured_", self.measured),
                            **input_columns("command_", self.commands), **input_columns("limited_", self.limited),
                            **input_columns("applied_", self.applied)}
        if self.reference is not None and self.errors is not None:
            columns |= {"reference_x": ("m", self.reference.x), "reference_y": ("m", self.reference.y),
                        "reference_theta": ("rad", self.reference.theta), "position_error": ("m", self.errors[:, 0]),
                        "heading_error": ("rad", self.errors[:, 1])}
        return columns | {"saturated": ("", self.saturated),
                          **solver_columns(self.solver_failed, self.solver_status, self.solver_iterations),
                          "mode": ("", self.modes)}

    @property
    def position_error(self) -> NDArray[np.float64]:
        """Distance to the reference [m], (n,) (needs a reference)."""
        if self.errors is None:
            raise ValueError("this run has no reference")
        return self.errors[:, 0]

    @property
    def heading_error(self) -> NDArray[np.float64]:
        """|Wrapped heading difference| to the reference [rad], (n,) (needs a reference)."""
        if self.errors is None:
            raise ValueError("this run has no reference")
        return self.errors[:, 1]


class BatchRuns(list[SimResult]):
    """The runs of a batch with their trajectories: ``batch[i]`` is run i's :class:`SimResult`,
    and each of its arrays per period is also stacked over the runs as an array (n_runs, steps,
    …): ``batch.states`` (n_runs, steps, 4), ``batch.t``, ``batch.commands``, ``measured``,
    ``limited``, ``applied`` and ``errors``; NaN past the end of a run that stopped at the goal."""

    STACKED = ("t", "states", "measured", "commands", "limited", "applied", "errors")

    def __getattr__(self, name: str) -> NDArray[np.float64]:
        if name not in self.STACKED:
            raise AttributeError(f"BatchRuns has no stacked array {name!r}: one of {', '.join(self.STACKED)}")
        arrays = [getattr(run, name) for run in self]
        if any(a is None for a in arrays):
            raise AttributeError(f"{name!r} is None in a run (a run without a reference has no errors)")
        stacked = np.full((len(arrays), max((len(a) for a in arrays), default=0), *np.shape(arrays[0])[1:]), np.nan)
        for i, a in enumerate(arrays):
            stacked[i, :len(a)] = a
        return stacked


def simulate(
    controller: Controller | ControllerLike,
    *,
    initial: Sequence[float] | None = None,
    reference: Trajectory | None = None,
    goal: Sequence[float] | None = None,
    robot: Robot | None = None,
    period: float = 0.02,
    duration: float | None = None,
    input_noise: Sequence[float] = (0.0, 0.0),
    measurement_noise: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    delay: int = 0,
    seed: int = 0,
    stop_at_goal: Sequence[float] | None = None,
) -> SimResult:
    """Runs ``controller`` on the unicycle in closed loop, on the plant of its robot.

    ``initial`` (x, y, θ, V) defaults to the reference's start; ``goal`` (x, y, θ) to its end;
    ``duration`` [s] to the reference's. The plant is the one of the navigator: it holds the
    command for ``period`` [s] after ``delay`` periods, brings it within the robot's bounds on
    V, ω, their rates and the wheels, adds ``input_noise`` (σ_V, σ_ω), steps the unicycle
    exactly, and measures with ``measurement_noise`` (σ_x, σ_y, σ_θ, σ_V), Gaussian from
    ``seed``. The robot is a native controller's own (``robot``, if given, must equal it); a
    controller of your own runs on ``robot`` (default ``Robot()``). ``stop_at_goal``
    (position [m], heading [rad]) ends the run once within it and at rest.
    """
    initial, goal, duration = _defaults(initial, reference, goal, duration)
    target = controller._native if isinstance(controller, Controller) else controller
    out = _core.simulate(
        target,
        numbers("initial", initial),
        robot=robot,
        seed=seed,
        **_settings(reference, goal, period, duration, input_noise, measurement_noise, delay, stop_at_goal),
    )
    return _result(out)


@overload
def simulate_many(
    controllers: Sequence[Controller], *, initial: ArrayLike | None = ..., seeds: Sequence[int] | None = ...,
    reference: Trajectory | None = ..., goal: Sequence[float] | None = ..., period: float = ...,
    duration: float | None = ..., input_noise: Sequence[float] = ..., measurement_noise: Sequence[float] = ...,
    delay: int = ..., stop_at_goal: Sequence[float] | None = ..., trajectories: Literal[True] = ...,
) -> BatchRuns: ...


@overload
def simulate_many(
    controllers: Sequence[Controller], *, initial: ArrayLike | None = ..., seeds: Sequence[int] | None = ...,
    reference: Trajectory | None = ..., goal: Sequence[float] | None = ..., period: float = ...,
    duration: float | None = ..., input_noise: Sequence[float] = ..., measurement_noise: Sequence[float] = ...,
    delay: int = ..., stop_at_goal: Sequence[float] | None = ..., trajectories: Literal[False],
) -> BatchMetrics: ...


def simulate_many(
    controllers: Sequence[Controller],
    *,
    initial: ArrayLike | None = None,
    seeds: Sequence[int] | None = None,
    reference: Trajectory | None = None,
    goal: Sequence[float] | None = None,
    period: float = 0.02,
    duration: float | None = None,
    input_noise: Sequence[float] = (0.0, 0.0),
    measurement_noise: Sequence[float] = (0.0, 0.0, 0.0, 0.0),
    delay: int = 0,
    stop_at_goal: Sequence[float] | None = None,
    trajectories: bool = True,
) -> BatchRuns | BatchMetrics:
    """Runs each of the native ``controllers`` (one object per run, nonholo's own classes) as
    :func:`simulate` would, in parallel over the cores: run i starts at ``initial[i]`` ((n, 4),
    or one state for all; default the reference's start) with noise from ``seeds[i]`` (default
    0, 1, …, n − 1); the other settings are shared. The results equal those of the runs one by
    one, to the last bit: a :class:`BatchRuns`, the runs' results and their arrays stacked
    (``batch.states``: (n, steps, 4)). With ``trajectories=False`` only the runs' metrics come
    back, as :class:`BatchMetrics` (an array per metric: the runs' arrays, and an object per
    run, are the costly part of a large batch), and the :class:`KanayamaTracker` and
    :class:`FlatnessTracker` runs of ``reference`` on one robot go sixteen at a time through
    the CPU's vector unit (AVX-512 or AVX2 where it has them), still to the last bit.
    """
    n = len(controllers)
    if initial is None:
        initial, goal, duration = _defaults(None, reference, goal, duration)
    else:
        _, goal, duration = _defaults((0.0,) * 4, reference, goal, duration)
    one = np.ndim(initial) == 1
    initials = floats("initial", np.tile(floats("initial", initial, 1), (n, 1)) if one else initial, 2)
    if not all(isinstance(c, Controller) for c in controllers):
        raise InvalidInputError("controllers must be nonholo controllers (a controller of your own runs with simulate)")
    seeds = list(range(n)) if seeds is None else list(seeds)
    outs = _core.simulate_many(
        [c._native for c in controllers], initials, seeds,
        **_settings(reference, goal, period, duration, input_noise, measurement_noise, delay, stop_at_goal),
        trajectories=bool(trajectories),
    )
    if isinstance(outs, dict):  # trajectories=False: the metrics' columns
        return BatchMetrics(outs)
    return BatchRuns(_result(out) for out in outs)


def _defaults(
    initial: Sequence[float] | None, reference: Trajectory | None, goal: Sequence[float] | None, duration: float | None
) -> tuple[Sequence[float], Sequence[float] | None, float]:
    """The initial state, goal and duration, defaulting to the reference's start, end and duration."""
    if initial is None:
        if reference is None:
            raise InvalidInputError("initial=None must be a state (x, y, theta, v) when there is no reference")
        s = reference.sample(0.0)
        initial = (s.x[0], s.y[0], s.theta[0], s.v[0])
    if goal is None and reference is not None:
        end = reference.sample(reference.duration)
        goal = (end.x[0], end.y[0], end.theta[0])
    if duration is None:
        if reference is None:
            raise InvalidInputError("duration=None must be a number [s] when there is no reference")
        duration = reference.duration
    return initial, goal, duration


def _settings(
    reference: Trajectory | None, goal: Sequence[float] | None, period: float, duration: float,
    input_noise: Sequence[float], measurement_noise: Sequence[float], delay: int, stop_at_goal: Sequence[float] | None,
) -> dict[str, Any]:
    """The run's settings as the core takes them, each checked by name."""
    return dict(
        reference=None if reference is None else reference._core,
        goal=None if goal is None else numbers("goal", goal),
        period=number("period", period),
        duration=number("duration", duration),
        input_noise=numbers("input_noise", input_noise),
        measurement_noise=numbers("measurement_noise", measurement_noise),
        delay=delay,
        stop_at_goal=None if stop_at_goal is None else numbers("stop_at_goal", stop_at_goal),
    )


def _result(out: dict[str, Any]) -> SimResult:
    return SimResult(
        t=out["t"],
        states=out["states"],
        measured=out["measured"],
        commands=out["commands"],
        limited=out["limited"],
        applied=out["applied"],
        saturated=np.asarray(out["saturated"], dtype=bool),
        solver_failed=np.asarray(out["solver_failed"], dtype=bool),
        solver_status=tuple(out["solver_status"]),
        solver_iterations=np.asarray(out["solver_iterations"], dtype=np.int64),
        modes=tuple(out["modes"]),
        reference=None if out["reference"] is None else TrajectorySample.from_array(out["reference"]),
        errors=out["errors"],
        metrics=Metrics(**out["metrics"]),
        stopped_at_goal=out["stopped_at_goal"],
    )
