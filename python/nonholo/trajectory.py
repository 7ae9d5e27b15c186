"""Time-parameterized references: sampling, tables, CSV export, time scaling."""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nonholo import _core
from nonholo._args import number, numbers, short
from nonholo.errors import InvalidInputError
from nonholo.model import DiffDrive, Robot
from nonholo.tables import Columns, write_csv, write_parquet

if TYPE_CHECKING:
    from nonholo.path import Path

FIELDS = ("t", "x", "y", "theta", "v", "omega", "a", "omega_dot", "kappa", "dkappa_ds", "xd", "yd", "xdd", "ydd")
UNITS = dict(zip(FIELDS, ("s", "m", "m", "rad", "m/s", "rad/s", "m/s^2", "rad/s^2", "1/m", "1/m^2", "m/s", "m/s",
                          "m/s^2", "m/s^2"), strict=True))
"""The unit of each field."""
"""Columns of a sample, in order: time [s], pose [m, m, rad], V [m/s], ω [rad/s], a [m/s²],
ω̇ [rad/s²], the path's curvature κ [1/m] and dκ/ds [1/m²] (infinite at a rest end where the
heading turns), ẋ, ẏ [m/s], ẍ, ÿ [m/s²]."""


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
    omega_dot: NDArray[np.float64]
    kappa: NDArray[np.float64]
    dkappa_ds: NDArray[np.float64]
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
        """All fields, shape (n, 14), columns in the order of :data:`FIELDS`."""
        return np.column_stack([getattr(self, f) for f in FIELDS])


def _times(t: ArrayLike, name: str = "t", what: str = "times [s]") -> NDArray[np.float64]:
    """``t`` as a contiguous 1-D float64 array (a scalar as one value)."""
    try:
        times = np.asarray(t, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}={short(t)} must be a number or a 1-D array of {what}") from None
    if times.ndim > 1:
        raise InvalidInputError(f"{name} has shape {times.shape}, expected a scalar or a 1-D array of {what}")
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

    @property
    def path(self) -> Path:
        """The geometric path, without its timing law."""
        from nonholo.path import Path  # the path module builds on this one

        return Path(self._core.path)

    def sample(self, t: ArrayLike) -> TrajectorySample:
        """Samples at times ``t`` [s], a scalar or 1-D array with values in [0, duration]."""
        return TrajectorySample.from_array(self._core.sample(_times(t)))

    def table(self, dt: float) -> TrajectorySample:
        """Samples at 0, dt, 2dt, … and at the final time."""
        return TrajectorySample.from_array(self._core.table(number("dt", dt)))

    def to_csv(self, path: str | pathlib.Path, dt: float) -> pathlib.Path:
        """Writes :meth:`table` at step ``dt`` [s] as CSV: a units line, a header of
        :data:`FIELDS`, a row per sample (:mod:`nonholo.tables`)."""
        return write_csv(pathlib.Path(path), self._columns(dt))

    def to_parquet(self, path: str | pathlib.Path, dt: float) -> pathlib.Path:
        """Writes :meth:`table` at step ``dt`` [s] as Parquet, each unit in its field's
        metadata (needs pyarrow)."""
        return write_parquet(pathlib.Path(path), self._columns(dt))

    def _columns(self, dt: float) -> Columns:
        table = self.table(dt).as_array()
        return {f: (UNITS[f], table[:, i]) for i, f in enumerate(FIELDS)}

    def rescaled(self, *, v_max: float, omega_max: float, grid: int = 1000, drive: DiffDrive | None = None) -> Trajectory:
        """The same path rescaled in time (the lecture's law) so that |V| ≤ v_max [m/s] and
        |ω| ≤ omega_max [rad/s]: Ṽ = min(V, v_max, omega_max·V/|ω|); with a ``drive``, each
        wheel within its limit as well."""
        return Trajectory(self._core.rescaled(v_max=number("v_max", v_max), omega_max=number("omega_max", omega_max),
                                              grid=grid, drive=drive))

    def time_optimal(self, robot: Robot, *, v_start: float | None = None, v_end: float | None = None,
                     **options: Any) -> TimeOptimalResult:
        """The fastest timing law on the same path within ``robot``'s bounds, from ``v_start`` to
        ``v_end`` [m/s], which default to this reference's speeds at its ends; the options are
        those of :meth:`nonholo.path.Path.time_optimal`."""
        ends = self.sample([0.0, self.duration]).v
        return self.path.time_optimal(
            robot,
            v_start=float(ends[0]) if v_start is None else v_start,
            v_end=float(ends[1]) if v_end is None else v_end,
            **options,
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


class TimeOptimalResult:
    """A time-optimal timing law and how it was found; each array is made when first read."""

    def __init__(self, core: _core.TimeOptimalResult) -> None:
        self._core = core

    @cached_property
    def trajectory(self) -> Trajectory:
        """The reference on the same path under the optimal law."""
        return Trajectory(self._core.trajectory)

    @cached_property
    def knot_times(self) -> NDArray[np.float64]:
        """Times of the grid knots [s]."""
        return self._core.knot_times

    @cached_property
    def arc_length(self) -> NDArray[np.float64]:
        """Arc length s at the knots [m]: with :attr:`speed`, the speed profile V(s)."""
        return self._core.arc_length

    @cached_property
    def speed(self) -> NDArray[np.float64]:
        """V at the knots [m/s]."""
        return self._core.speed

    @cached_property
    def active(self) -> tuple[str, ...]:
        """Name of the bound active at each knot (``"v_max"``, ``"a_max"``, …, ``"none"``)."""
        return tuple(self._core.active)

    @property
    def caveat(self) -> str | None:
        """None when every bound holds at every instant of the law (within 1e-6); otherwise why
        it holds at the grid knots only."""
        return self._core.caveat

    @property
    def certified(self) -> bool:
        """Whether every bound holds at every instant of the law."""
        return self.caveat is None

    @property
    def refinements(self) -> int:
        """Rounds of local grid refinement."""
        return self._core.refinements

    @property
    def compute_time(self) -> float:
        """Wall time of the native computation [s]."""
        return self._core.compute_time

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
