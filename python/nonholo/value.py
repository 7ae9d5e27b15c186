"""Value functions on grids over the state: Hamilton–Jacobi reachability, minimum time by
dynamic programming, and the feedback they give.

A problem is posed on a :class:`StateGrid` over (x, y, θ) for a robot's unicycle: V in
``speed`` = (v_lo, v_hi) [m/s] (a Dubins car is (1, 1), a car with reverse (−1, 1); default
(−v_max, v_max)), |ω| ≤ the robot's omega_max. Targets, goals and obstacles are discs
(x, y, radius) [m], one or a list, or a :class:`Map` (by its signed distance, within 0.6 of a cell); the
obstacles are grown by ``inflation`` [m]. Each solve returns a :class:`ValueFunction`:

- :func:`reach_avoid`: ≤ 0 where the target can be reached within ``horizon`` without
  entering an obstacle (Mitchell, Bayen and Tomlin, IEEE TAC 2005; Fisac et al., HSCC 2015);
- :func:`avoid`: > 0 where the obstacles can be avoided over ``horizon``, whatever a
  disturbance bounded by ``disturbance`` (δV, δω) does to the inputs;
- :func:`minimum_time`: the time to the goal [s] (+inf where it cannot be reached).

:class:`ValueController` drives down the value (no reference, no planner), and
:class:`SafetyFilter` lets any controller's command through until the avoid value falls to
``margin``. The tubes use hj_reachability's scheme (WENO5, Lax–Friedrichs, TVD-RK3 at CFL
0.75) in the core, on all cores.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nonholo import _core
from nonholo.control import Controller
from nonholo.errors import InvalidInputError
from nonholo.files import output_file
from nonholo.maps import Map
from nonholo.model import Robot

StateGrid = _core.StateGrid
"""``StateGrid(lo, hi, shape, periodic=(2,))``: a uniform grid over the box [lo, hi] with
``shape[i]`` points along axis i (at least 5); along a periodic axis (the heading) the points
are ``(hi − lo) / n`` apart and ``hi`` is left out, as in hj_reachability."""

Discs = Sequence[float] | Sequence[Sequence[float]]
Region = Discs | Map
"""A target or the obstacles: one disc (x, y, radius) [m], a list of them, or a :class:`Map`
(its occupied and unknown cells, and beyond its edge)."""


def _region(name: str, shapes: Region) -> list[tuple[float, float, float]] | _core.OccupancyGrid:
    """The map's grid, or one disc (x, y, radius) or a list of them as a list."""
    if isinstance(shapes, Map):
        return shapes.grid
    items = list(shapes)  # type: ignore[arg-type]
    if items and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
        items = [items]
    out = []
    for i, disc in enumerate(items):
        try:
            x, y, r = (float(v) for v in disc)  # type: ignore[attr-defined]
        except (TypeError, ValueError):
            raise InvalidInputError(f"{name}[{i}]={disc!r} must be a disc (x, y, radius) [m] (or {name} a Map)") from None
        out.append((x, y, r))
    return out


def _robot(robot: Robot | None) -> Robot:
    if robot is None:
        return Robot()
    if not isinstance(robot, Robot):
        raise InvalidInputError(f"robot must be a nonholo.Robot, got {type(robot).__name__}")
    return robot


def _grid(grid: object) -> _core.StateGrid:
    if not isinstance(grid, _core.StateGrid):
        raise InvalidInputError(f"grid must be a nonholo.StateGrid, got {type(grid).__name__}")
    return grid


def _progress(show: bool, what: str) -> tuple[Callable[[int, int], None] | None, Callable[[], None]]:
    """A tqdm bar fed by the solve's (step, steps), and how to close it."""
    if not show:
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(desc=what, unit="step")

    def update(step: int, steps: int) -> None:
        bar.total = steps
        bar.update(step - bar.n)

    return update, bar.close


def _solve(what: str, progress: bool, solve: Callable[[Callable[[int, int], None] | None], _core.ValueFunction]) -> ValueFunction:
    update, close = _progress(progress, what)
    try:
        return ValueFunction(solve(update))
    finally:
        close()


SolveReport = _core.SolveReport
"""How a value was solved: ``steps`` (Runge–Kutta steps of a tube, or sweeps of the value
iteration), ``time_step`` [s], ``horizon`` [s] (0 for value iteration), ``residual`` [s] (the
value iteration's last change; 0 for a tube), ``converged``."""


class ValueFunction:
    """A value on a grid: ``values`` (an array of the grid's shape), ``meaning`` ('reach',
    'avoid' or 'minimum_time'), the dynamics it was solved for (``speed``, ``omega_max``,
    ``disturbance``) and ``report``. Between the points it is interpolated multilinearly
    (:meth:`at`), and so is its gradient (central differences at the points)."""

    def __init__(self, native: _core.ValueFunction) -> None:
        self._native = native

    grid = property(lambda self: self._native.grid, doc="The :class:`StateGrid`.")
    values = property(lambda self: self._native.values, doc="The values at the grid's points.")
    meaning = property(lambda self: self._native.meaning, doc="'reach', 'avoid' or 'minimum_time'.")
    speed = property(lambda self: tuple(self._native.speed), doc="(v_lo, v_hi) [m/s].")
    omega_max = property(lambda self: self._native.omega_max, doc="The bound on |ω| [rad/s].")
    disturbance = property(lambda self: tuple(self._native.disturbance), doc="(δV [m/s], δω [rad/s]).")

    report = property(lambda self: self._native.report, doc="How it was solved, a :class:`SolveReport`.")

    def _states(self, states: ArrayLike) -> tuple[NDArray[np.float64], bool]:
        array = np.asarray(states, dtype=float)
        one = array.ndim == 1
        return np.ascontiguousarray(np.atleast_2d(array)[:, : len(self.grid.shape)]), one

    def at(self, states: ArrayLike) -> NDArray[np.float64] | float:
        """The value at one state or at states (n, ≥ axes) (a state's further entries, such as
        V, are ignored)."""
        array, one = self._states(states)
        values = self._native.at(array)
        return float(values[0]) if one else values

    def gradient(self, states: ArrayLike) -> NDArray[np.float64]:
        """∇V at one state (axes,) or at states (n, axes)."""
        array, one = self._states(states)
        gradients = self._native.gradient(array).reshape(len(array), -1)
        return gradients[0] if one else gradients

    def contains(self, states: ArrayLike) -> NDArray[np.bool_] | bool:
        """Whether each state is in the value's set: V ≤ 0 (reach), V > 0 (avoid), a finite
        time (minimum time)."""
        array, one = self._states(states)
        inside = self._native.contains(array)
        return bool(inside[0]) if one else inside

    def fraction(self) -> float:
        """The fraction of the grid's points in the set."""
        return self._native.fraction()

    def save(self, path: str | Path) -> Path:
        """Writes the value, its grid and its problem to ``path`` (``.npz``)."""
        out = output_file(path)
        g = self.grid
        np.savez_compressed(out, values=self.values, lo=g.lo, hi=g.hi, shape=g.shape, periodic=np.asarray(g.periodic, dtype=int),
                            meaning=self.meaning, speed=self.speed, omega_max=self.omega_max,
                            disturbance=self.disturbance, report=self._report_row())
        return out if out.suffix == ".npz" else out.with_name(out.name + ".npz")

    def _report_row(self) -> NDArray[np.float64]:
        r = self.report
        return np.array([r.steps, r.time_step, r.horizon, r.residual, r.converged], dtype=float)

    @classmethod
    def load(cls, path: str | Path) -> ValueFunction:
        """The value saved at ``path``; a file that is not one is named with what is missing."""
        try:
            with np.load(path, allow_pickle=False) as f:
                parts: dict[str, Any] = {k: f[k] for k in f.files}
        except (OSError, ValueError) as e:
            raise InvalidInputError(f"{path}: not a saved value ({e})") from None
        needed = {"values", "lo", "hi", "shape", "periodic", "meaning", "speed", "omega_max", "disturbance", "report"}
        missing = needed - parts.keys()
        if missing:
            raise InvalidInputError(f"{path}: not a saved value, it lacks {', '.join(sorted(missing))}")
        steps, time_step, horizon, residual, converged = (float(v) for v in parts["report"])
        grid = StateGrid([float(v) for v in parts["lo"]], [float(v) for v in parts["hi"]], [int(v) for v in parts["shape"]],
                         [int(v) for v in parts["periodic"]])
        native = _core.ValueFunction(grid, np.asarray(parts["values"], dtype=float), str(parts["meaning"]),
                                     [float(v) for v in parts["speed"]], float(parts["omega_max"]),
                                     [float(v) for v in parts["disturbance"]],
                                     SolveReport(int(steps), time_step, horizon, residual, bool(converged)))
        return cls(native)

    def __repr__(self) -> str:
        return f"ValueFunction({self.meaning}, {self.grid!r}, speed={self.speed}, omega_max={self.omega_max})"


def reach_avoid(grid: StateGrid, robot: Robot | None = None, *, target: Region, obstacles: Region = (),
                inflation: float = 0.0, horizon: float, speed: Sequence[float] | None = None,
                disturbance: Sequence[float] = (0.0, 0.0), cfl: float = 0.75, progress: bool = False) -> ValueFunction:
    """The reach-avoid tube over ``horizon`` [s] (a reach tube without ``obstacles``): ≤ 0 where
    ``robot`` can reach ``target`` within the horizon, never entering an obstacle grown by
    ``inflation`` [m], against the input ``disturbance``. ``progress`` shows a bar."""
    g, r = _grid(grid), _robot(robot)
    t, o = _region("target", target), _region("obstacles", obstacles)
    return _solve("reach-avoid", progress, lambda p: _core.reach_avoid(
        g, r, target=t, obstacles=o, inflation=inflation, horizon=horizon, speed=_pair("speed", speed),
        disturbance=_pair("disturbance", disturbance), cfl=cfl, progress=p))


def avoid(grid: StateGrid, robot: Robot | None = None, *, obstacles: Region, inflation: float = 0.0, horizon: float,
          speed: Sequence[float] | None = None, disturbance: Sequence[float] = (0.0, 0.0), cfl: float = 0.75,
          progress: bool = False) -> ValueFunction:
    """The avoid tube over ``horizon`` [s]: > 0 where ``robot`` can stay out of ``obstacles``
    grown by ``inflation`` [m] over the horizon, whatever the input ``disturbance`` (δV, δω)
    does; at horizon 0 it is the signed distance to them."""
    g, r, o = _grid(grid), _robot(robot), _region("obstacles", obstacles)
    return _solve("avoid", progress, lambda p: _core.avoid(
        g, r, obstacles=o, inflation=inflation, horizon=horizon, speed=_pair("speed", speed),
        disturbance=_pair("disturbance", disturbance), cfl=cfl, progress=p))


def minimum_time(grid: StateGrid, robot: Robot | None = None, *, goal: Region, obstacles: Region = (),
                 inflation: float = 0.0, speed: Sequence[float] | None = None,
                 disturbance: Sequence[float] = (0.0, 0.0), method: str = "value_iteration",
                 step: float | None = None, tolerance: float = 1e-6, max_sweeps: int = 10_000,
                 horizon: float | None = None, cfl: float = 0.75, progress: bool = False) -> ValueFunction:
    """The minimum time [s] to ``goal`` around ``obstacles`` (grown by ``inflation`` [m]),
    whatever the input ``disturbance`` (δV, δω) does (``method="level_set"`` only), +inf where
    the goal cannot be reached, by ``method``:

    - ``"value_iteration"``: semi-Lagrangian dynamic programming on Kružkov's transform
      (``step`` τ [s], default the time to cross the larger x, y spacing at top speed); a path
      may not leave the grid's box. ``report.converged`` says whether a sweep changed no time
      by more than ``tolerance`` [s] within ``max_sweeps``. Its interpolation smears the time
      where it jumps (a goal inside the turning circle), biasing it up by up to 0.2 s there.
    - ``"level_set"``: the first time the reach-avoid tube's zero level set (WENO5, TVD-RK3 at
      ``cfl``) reaches each point, up to ``horizon`` [s] (+inf beyond it); exact to the grid's
      cell, but the box's edge is extrapolated: times within a turn of it are not to be
      trusted."""
    g, r = _grid(grid), _robot(robot)
    goals, o = _region("goal", goal), _region("obstacles", obstacles)
    return _solve("minimum time", progress, lambda p: _core.minimum_time(
        g, r, goal=goals, obstacles=o, inflation=inflation, speed=_pair("speed", speed),
        disturbance=_pair("disturbance", disturbance), method=method, step=step,
        tolerance=tolerance, max_sweeps=max_sweeps, horizon=horizon, cfl=cfl, progress=p))


def _pair(name: str, values: Sequence[float] | None) -> list[float] | None:
    if values is None:
        return None
    items = list(values)
    if len(items) != 2:
        raise InvalidInputError(f"{name}={tuple(items)!r} must be 2 numbers")
    return [float(v) for v in items]


class ValueController(Controller):
    """The optimal control of ``value`` on ``robot``, u* = argmin_u ∇V·f(x, u) (argmax for an
    avoid value), as dynamic programming takes it: among the corner controls (the ends of the
    value's speed interval, ±omega_max and 0), the one whose motion over a cell's time ends at
    the least interpolated value (the gradient's where none ends on the grid). It drives to
    the target around the obstacles from any start inside the value's set; a run from a start
    outside it raises InfeasibleError instead of driving. The value's car turns at once: on a
    robot whose omega_dot_max lags it, a path that grazes an obstacle may leave the set."""

    def __init__(self, value: ValueFunction, *, robot: Robot | None = None) -> None:
        if not isinstance(value, ValueFunction):
            raise InvalidInputError(f"value must be a nonholo.ValueFunction, got {type(value).__name__}")
        self.value = value
        super().__init__(robot)

    def _build(self) -> _core.Controller:
        return _core.value_controller(self.value._native, self.robot)


class SafetyFilter(Controller):
    """The least-restrictive safety filter of ``nominal`` by the avoid value ``value`` (Fisac et
    al., IEEE TAC 2019): the nominal command passes unchanged while V(x) > ``margin`` + the
    braking distance at the measured speed, v²/(2 a_max) (the value, in metres of clearance for
    disc obstacles, knows no acceleration bound). At or below it, the command is the one
    nearest the nominal (in V and ω, each over the value's bound on it), among those the
    actuators can reach within a period (the robot's a_max and omega_dot_max), that does not let
    V fall, or where there is none the reachable one that raises it fastest; the mode is then
    'safe', and a run's ``modes`` count the periods in which it stepped in."""

    def __init__(self, nominal: Controller, value: ValueFunction, *, margin: float = 0.1) -> None:
        if not isinstance(nominal, Controller):
            raise InvalidInputError(f"nominal must be a nonholo controller, got {type(nominal).__name__}")
        if not isinstance(value, ValueFunction):
            raise InvalidInputError(f"value must be a nonholo.ValueFunction, got {type(value).__name__}")
        self.nominal, self.value, self.margin = nominal, value, margin
        super().__init__(nominal.robot)

    def _build(self) -> _core.Controller:
        return _core.safety_filter(self.nominal._build(), self.value._native, self.margin)
