"""Paths of your own: through waypoints, by curvature along arc length (lines, arcs, clothoids,
composed with ``+``), or planned on a map. A path is the geometry alone; a timing law makes it a
:class:`~nonholo.Trajectory`, which every tracker and the simulator take.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nonholo import _core
from nonholo._args import number, numbers, short
from nonholo.errors import InvalidInputError
from nonholo.maps import Map, builtin_map
from nonholo.model import Robot
from nonholo.trajectory import TimeOptimalResult, Trajectory, _times

GEOMETRY_FIELDS = ("s", "x", "y", "theta", "kappa", "dkappa_ds")
"""Columns of :meth:`Path.geometry`: arc length [m], position [m], heading [rad], curvature
[1/m], its derivative along the path [1/m²]."""

_ORIGIN = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class PathGeometry:
    """A path at arc lengths, one array of shape (n,) per field of :data:`GEOMETRY_FIELDS`."""

    s: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    theta: NDArray[np.float64]
    kappa: NDArray[np.float64]
    dkappa_ds: NDArray[np.float64]


class Path:
    """A geometric path: a curve in the plane with a continuous heading."""

    def __init__(self, core: _core.Path) -> None:
        self._core = core

    @property
    def length(self) -> float:
        """Length [m]."""
        return self._core.length

    def geometry(self, s: ArrayLike) -> PathGeometry:
        """Pose, curvature κ and dκ/ds at arc lengths ``s`` [m] (each in [0, length])."""
        table = self._core.geometry(_times(s, "s", "arc lengths [m]"))
        return PathGeometry(*(table[:, i] for i in range(len(GEOMETRY_FIELDS))))

    def __add__(self, other: Path) -> Path:
        """This path, then ``other`` continuing from its end pose (curvature paths only)."""
        if not isinstance(other, Path):
            return NotImplemented
        return Path(self._core.then(other._core))

    def uniform(self, duration: float) -> Trajectory:
        """The path at constant speed length/``duration`` [s]."""
        return Trajectory(self._core.uniform(number("duration", duration)))

    def time_optimal(
        self,
        robot: Robot,
        *,
        v_start: float = 0.0,
        v_end: float = 0.0,
        grid: int = 1000,
        hold: str = "everywhere",
        rounds: int = 2,
        tolerance: float = 1e-3,
        slow_start: bool = False,
        a_lat_max: float = math.inf,
    ) -> TimeOptimalResult:
        """The fastest timing law on the path within ``robot``'s bounds, |V| ≤ v_max [m/s],
        |ω| ≤ omega_max [rad/s], |a| ≤ a_max [m/s²], |ω̇| ≤ omega_dot_max [rad/s²], its
        drive's wheel speeds, and a lateral acceleration V²|κ| ≤ ``a_lat_max`` [m/s²], from
        ``v_start`` to ``v_end`` [m/s] (TOPP-RA's reachability analysis, Pham & Pham 2018).

        ``hold="everywhere"`` (the default) makes every bound hold at every instant of the law,
        by the enclosure of the path's derivatives over each grid interval; ``"knots"`` imposes
        them at the ``grid`` knots only, as TOPP-RA does. ``rounds`` of refinement split the
        intervals where the active bound switches or where holding it between knots costs more
        than ``tolerance`` of the bound. With ``slow_start`` the law may start slower than
        ``v_start``, at the fastest speed the bounds allow there (replanning in motion). A bound
        that cannot be met raises :class:`InfeasibleError`.
        """
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot must be a nonholo.Robot, got {type(robot).__name__}")
        return TimeOptimalResult(
            self._core.time_optimal(
                robot,
                v_start=number("v_start", v_start),
                v_end=number("v_end", v_end),
                grid=grid,
                hold=hold,
                rounds=rounds,
                tolerance=number("tolerance", tolerance),
                slow_start=bool(slow_start),
                a_lat_max=number("a_lat_max", a_lat_max),
            )
        )

    def __repr__(self) -> str:
        return f"Path(length={self.length:.6g} m)"


def _pose(name: str, pose: Sequence[float]) -> list[float]:
    return numbers(name, pose, 3, "(x, y, theta)")


def waypoint_path(
    points: ArrayLike, headings: tuple[float | None, float | None] | None = None
) -> Path:
    """A C² cubic spline through the (x, y) ``points`` [m], parameterized by chord length.

    ``headings`` = (start, goal) [rad] clamps the tangent at each end (None leaves that end
    free, with no curvature there); by default both ends are free.
    """
    table = np.asarray(points, dtype=object)
    if table.ndim != 2 or table.shape[1] != 2:
        raise InvalidInputError(f"points={short(points)} must be a sequence of (x, y) pairs")
    pairs = [numbers(f"points[{i}]", p, 2, "(x, y)") for i, p in enumerate(table)]
    start, goal = (None, None) if headings is None else _ends(headings)
    return Path(_core.waypoint_path(pairs, start, goal))


def _ends(headings: Iterable[float | None]) -> tuple[float | None, float | None]:
    values = list(headings) if isinstance(headings, Iterable) else []
    if len(values) != 2:
        raise InvalidInputError(f"headings={short(headings)} must be (start, goal) headings [rad], each or None")
    start, goal = (None if h is None else number(f"headings[{i}]", h) for i, h in enumerate(values))
    return start, goal


def curvature_path(s: ArrayLike, kappa: ArrayLike, start: Sequence[float] = _ORIGIN) -> Path:
    """The path from the pose ``start`` whose curvature is ``kappa`` [1/m] at arc lengths ``s``
    [m] (non-decreasing; a repeated value is a jump of κ), linear in between: a clothoid on each
    piece, integrated exactly (Gauss–Legendre on pieces that turn ≤ 0.25 rad)."""
    return Path(_core.curvature_path(numbers("s", np.ravel(s)), numbers("kappa", np.ravel(kappa)), _pose("start", start)))


def line_path(length: float, start: Sequence[float] = _ORIGIN) -> Path:
    """A straight line of ``length`` [m] from the pose ``start``."""
    return Path(_core.line_path(_pose("start", start), number("length", length)))


def arc_path(radius: float, angle: float, start: Sequence[float] = _ORIGIN) -> Path:
    """A circular arc of ``radius`` [m] turning by ``angle`` [rad] (> 0 to the left)."""
    return Path(_core.arc_path(_pose("start", start), number("radius", radius), number("angle", angle)))


def clothoid_path(length: float, kappa_start: float, kappa_end: float, start: Sequence[float] = _ORIGIN) -> Path:
    """A clothoid of ``length`` [m] whose curvature goes linearly from ``kappa_start`` to
    ``kappa_end`` [1/m]."""
    return Path(
        _core.clothoid_path(
            _pose("start", start), number("length", length), number("kappa_start", kappa_start),
            number("kappa_end", kappa_end),
        )
    )


def compose(paths: Iterable[Path]) -> Path:
    """The curvature paths one after the other, each continuing from the previous one's end
    (the first one's start pose is kept)."""
    items = list(paths)
    if not items or not all(isinstance(p, Path) for p in items):
        raise InvalidInputError(f"paths={short(paths)} must be a non-empty sequence of nonholo paths")
    result = items[0]
    for p in items[1:]:
        result = result + p
    return result


def plan_path(map: Map | str, start: Sequence[float], goal: Sequence[float], *, clearance: float) -> Path:
    """A smooth path on ``map`` (a :class:`~nonholo.maps.Map` or a built-in map's name) from the
    pose ``start`` to the pose ``goal``, ``clearance`` [m] (the robot's radius and a margin) from
    every occupied cell: A* on the inflated map, line-of-sight shortcuts, a C² spline, checked
    against the map."""
    if isinstance(map, str):
        map = builtin_map(map)
    if not isinstance(map, Map):
        raise InvalidInputError(f"map={short(map)} must be a nonholo.maps.Map or a built-in map's name")
    grid = map.grid
    return Path(_core.plan_path(grid, _pose("start", start), _pose("goal", goal), number("clearance", clearance)))
