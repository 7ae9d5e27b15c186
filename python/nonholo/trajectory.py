"""Time-parameterized references: sampling, tables, CSV export, time scaling."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nonholo import _core
from nonholo._args import number, numbers
from nonholo.errors import InvalidInputError
from nonholo.model import Robot

FIELDS = ("t", "x", "y", "theta", "v", "omega", "a", "xd", "yd", "xdd", "ydd")
"""Columns of a sample, in order: time [s], pose [m, m, rad], V [m/s], ω [rad/s], a [m/s²],
ẋ, ẏ [m/s], ẍ, ÿ [m/s²]."""


class State(NamedTuple):
    """A boundary state of the extended unicycle: position [m], heading [rad], speed [m/s]."""

    x: float
    y: float
    theta: float
    v: float = 0.0


LECTURE_START, LECTURE_GOAL = (State(*s) for s in _core.LECTURE_CASE[:2])
"""The lecture's planning case: from (0, 0) to (5, 5) m, heading −π/2 and at 0.5 m/s at both ends."""
LECTURE_TF: float = _core.LECTURE_CASE[2]
"""The lecture's final time [s]."""


@dataclass(frozen=True)
class TrajectorySample:
    """Samples of a reference, one array of shape (n,) per field of :data:`FIELDS`."""

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    v: NDArray[np.float64]
    omega: NDArray[np.float64]
    a: NDArray[np.float64]
    xd: NDArray[np.float64]
    yd: NDArray[np.float64]
    xdd: NDArray[np.float64]
    ydd: NDArray[np.float64]

    @classmethod
    def from_array(cls, table: NDArray[np.float64]) -> TrajectorySample:
        return cls(*(table[:, i] for i in range(len(FIELDS))))

    @property
    def pose(self) -> NDArray[np.float64]:
        """Poses, shape (n, 3): [x, y, θ]."""
        return np.column_stack([self.x, self.y, self.theta])

    def as_array(self) -> NDArray[np.float64]:
        """All fields, shape (n, 11), columns in the order of :data:`FIELDS`."""
        return np.column_stack([getattr(self, f) for f in FIELDS])


_CSV_ROWS = 65536
"""Rows converted to Python floats at a time when writing CSV."""


def _times(t: ArrayLike) -> NDArray[np.float64]:
    try:
        times = np.asarray(t, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"t={t!r:.60} must be a number or a 1-D array of times [s]") from None
    if times.ndim > 1:
        raise InvalidInputError(f"t has shape {times.shape}, expected a scalar or a 1-D array of times [s]")
    return np.ascontiguousarray(np.atleast_1d(times))


class Trajectory:
    """A reference on [0, duration]: a geometric path composed with a timing law.

    Every kind (a flat plan, its rescaling, a time-optimal law) is one of these, so every
    consumer samples them the same way.
    """

    def __init__(self, core: _core.Trajectory) -> None:
        self._core = core

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return self._core.duration

    @property
    def length(self) -> float:
        """Length of the geometric path [m]."""
        return self._core.length

    def sample(self, t: ArrayLike) -> TrajectorySample:
        """Samples at times ``t`` [s], a scalar or 1-D array with values in [0, duration]."""
        return TrajectorySample.from_array(self._core.sample(_times(t)))

    def table(self, dt: float) -> TrajectorySample:
        """Samples at 0, dt, 2dt, … and at the final time."""
        return TrajectorySample.from_array(self._core.table(number("dt", dt)))

    def to_csv(self, path: str | Path, dt: float) -> Path:
        """Writes :meth:`table` at step ``dt`` [s] as CSV with a header of :data:`FIELDS`."""
        path = Path(path)
        with path.open("w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(FIELDS)
            table = self.table(dt).as_array()
            for start in range(0, len(table), _CSV_ROWS):  # as Python floats a chunk at a time
                writer.writerows(table[start:start + _CSV_ROWS].tolist())
        return path

    def rescaled(self, *, v_max: float, omega_max: float, grid: int = 1000) -> Trajectory:
        """The same path rescaled in time (the lecture's law) so that |V| ≤ v_max [m/s] and
        |ω| ≤ omega_max [rad/s]: Ṽ = min(V, v_max, omega_max·V/|ω|)."""
        return Trajectory(self._core.rescaled(v_max=number("v_max", v_max), omega_max=number("omega_max", omega_max),
                                              grid=grid))

    def time_optimal(
        self,
        robot: Robot,
        *,
        v_start: float | None = None,
        v_end: float | None = None,
        grid: int = 1000,
        between_tolerance: float = 0.01,
        switch_rounds: int = 1,
        slow_start: bool = False,
    ) -> TimeOptimalResult:
        """The fastest timing law on the same path within ``robot``'s bounds: |V| ≤ v_max
        [m/s], |ω| ≤ omega_max [rad/s], |a| ≤ a_max [m/s²], |ω̇| ≤ omega_dot_max [rad/s²] and
        its drive's wheel-speed limit (TOPP-RA reachability analysis on ``grid`` intervals,
        refined where the active bound switches and where a bound is exceeded between knots by
        more than ``between_tolerance``). ``v_start``/``v_end`` [m/s] default to this
        reference's speeds at its ends; with ``slow_start`` the law may start slower than
        ``v_start``, at the fastest speed the bounds allow there (replanning in motion). A
        bound that cannot be met raises :class:`InfeasibleError`.
        """
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot must be a nonholo.Robot, got {type(robot).__name__}")
        ends = self.sample([0.0, self.duration]).v
        trajectory, times, arc_length, active, between, refinements, elapsed = self._core.time_optimal(
            robot,
            v_start=float(ends[0]) if v_start is None else number("v_start", v_start),
            v_end=float(ends[1]) if v_end is None else number("v_end", v_end),
            grid=grid,
            between_tolerance=number("between_tolerance", between_tolerance),
            switch_rounds=switch_rounds,
            slow_start=bool(slow_start),
        )
        result = Trajectory(trajectory)
        return TimeOptimalResult(
            trajectory=result,
            knot_times=times,
            arc_length=arc_length,
            speed=result.sample(times).v,
            active=tuple(active),
            between_ratio=between,
            refinements=refinements,
            compute_time=elapsed,
        )

    def uniform(self, duration: float) -> Trajectory:
        """The same path at constant speed: s(t) = t·L/duration."""
        return Trajectory(self._core.uniform(number("duration", duration)))

    def open_loop(self, dt: float, *, model: str = "unicycle") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The reference's inputs integrated through a model by RK4 at step ≤ ``dt`` [s] from
        its start: ``"unicycle"`` takes (V, ω), states (n, 3) [x, y, θ]; ``"extended"`` takes
        (a, ω), states (n, 4) [x, y, θ, V]. Returns (times (n,), states)."""
        return self._core.open_loop(number("dt", dt), model=model)

    def __repr__(self) -> str:
        return f"Trajectory(duration={self.duration:.6g} s, length={self.length:.6g} m)"


@dataclass(frozen=True)
class TimeOptimalResult:
    """A time-optimal timing law: the trajectory and how it was found."""

    trajectory: Trajectory
    """The reference on the same path under the optimal law."""
    knot_times: NDArray[np.float64]
    """Times of the grid knots [s]."""
    arc_length: NDArray[np.float64]
    """Arc length s at the knots [m]: with :attr:`speed`, the speed profile V(s)."""
    speed: NDArray[np.float64]
    """V at the knots [m/s]."""
    active: tuple[str, ...]
    """Name of the bound active at each knot (``"v_max"``, ``"a_max"``, …, ``"none"``)."""
    between_ratio: float | None
    """Largest |value|/bound between knots (≤ 1 + between_tolerance); None when not checked
    (``between_tolerance=inf``)."""
    refinements: int
    """Rounds of local grid refinement."""
    compute_time: float
    """Wall time of the native computation [s]."""

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return self.trajectory.duration


def plan_flat(
    start: State | tuple[float, float, float, float],
    goal: State | tuple[float, float, float, float],
    tf: float,
    *,
    basis: str = "auto",
    rest_acceleration: float | None = None,
) -> Trajectory:
    """Plans the unicycle from ``start`` to ``goal`` in ``tf`` [s] by differential flatness.

    States are (x [m], y [m], θ [rad], V [m/s]) with V ≥ 0. ``basis``: ``"cubic"`` (the
    lecture's: position and velocity at both ends; both ends must move), ``"quintic"``
    (acceleration too, so that a rest end keeps its heading), or ``"auto"`` (cubic unless an
    end is at rest). ``rest_acceleration`` [m/s²]: tangential acceleration at a rest end,
    default 6·D/tf² with D the start–goal distance.
    """
    return Trajectory(
        _core.plan_flat(
            numbers("start", start),
            numbers("goal", goal),
            number("tf", tf),
            basis=basis,
            rest_acceleration=None if rest_acceleration is None else number("rest_acceleration", rest_acceleration),
        )
    )


def line(start: tuple[float, float, float], *, length: float, speed: float) -> Trajectory:
    """A straight line from the pose ``start`` (x, y, θ), ``length`` [m] at ``speed`` [m/s]."""
    x, y, theta = numbers("start", start, 3, "(x, y, theta)")
    return Trajectory(_core.line(x, y, theta, length=number("length", length), speed=number("speed", speed)))


def circle(center: tuple[float, float], *, radius: float, speed: float, laps: float = 1.0) -> Trajectory:
    """A counter-clockwise circle about ``center`` from its lowest point, at ``speed`` [m/s]."""
    cx, cy = numbers("center", center, 2, "(x, y)")
    return Trajectory(
        _core.circle(cx, cy, radius=number("radius", radius), speed=number("speed", speed), laps=number("laps", laps))
    )


def figure_eight(center: tuple[float, float], *, size: float, period: float, laps: int = 1) -> Trajectory:
    """A figure eight x = a sin(2πt/T), y = (a/2) sin(4πt/T) about ``center``, a = ``size`` [m]."""
    cx, cy = numbers("center", center, 2, "(x, y)")
    return Trajectory(_core.figure_eight(cx, cy, size=number("size", size), period=number("period", period), laps=laps))
