"""Closed-loop control: trackers of a reference, the posture regulator, track-then-park.

Every controller answers ``command(t, state) -> (v, omega)`` for the measured state
``(x, y, θ, V)`` and has ``reset()``. The native ones run in the Rust core; a class of your own
with the same two methods can be simulated too (:func:`nonholo.simulate`).

Each native controller is built for a :class:`nonholo.Robot` (``robot=``, default
``Robot()``): its command is the law saturated into the robot's bounds (V and ω scaled
together, so the curvature is kept), and the simulator's plant applies the same robot's
bounds, rates included.
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from nonholo import _core
from nonholo._args import floats, number, numbers
from nonholo.errors import InvalidInputError
from nonholo.model import Robot
from nonholo.trajectory import Trajectory


def _checked_reference(reference: object) -> Trajectory:
    if not isinstance(reference, Trajectory):
        raise InvalidInputError(f"reference must be a nonholo.Trajectory, got {type(reference).__name__}")
    return reference


def _checked_robot(robot: object) -> Robot:
    if robot is None:
        return Robot()
    if not isinstance(robot, Robot):
        raise InvalidInputError(f"robot must be a nonholo.Robot, got {type(robot).__name__}")
    return robot


class Controller:
    """A native controller for ``robot``. Subclasses build their core object in ``_build``."""

    def __init__(self, robot: Robot | None) -> None:
        self.robot = _checked_robot(robot)
        self._native = self._build()

    def _build(self) -> _core.Controller:
        raise NotImplementedError

    def command(self, t: float, state: Sequence[float] | NDArray[np.float64]) -> tuple[float, float]:
        """The command (V [m/s], ω [rad/s]) at time ``t`` [s] for the measured (x, y, θ, V): a
        tuple, a list or a float64 array, read in place."""
        return self._native.command(t, state)

    def command_many(self, ts: ArrayLike, states: ArrayLike) -> NDArray[np.float64]:
        """The commands at times ``ts`` (n,) [s] for the measured ``states`` (n, 4), in order, as
        n calls of :meth:`command` would give them (the controller keeps its state between
        them): array (n, 2) of (V, ω), computed without the GIL."""
        return self._native.command_many(floats("ts", ts, 1), floats("states", states, 2))

    def law(self, t: float, state: Sequence[float] | NDArray[np.float64]) -> tuple[float, float] | None:
        """The law at time ``t`` [s] and the measured (x, y, θ, V), as a pure function, before
        the robot's saturation of the command: (V, ω), or (a [m/s²], ω) for the flatness
        tracker (it integrates a into its speed command; its law is itself bounded by a_max and
        omega_max); None for the MPC and the switch (their command depends on their earlier
        ones)."""
        return self._native.law(t, state)

    def reset(self) -> None:
        """Forgets internal state (integrators, previous commands, the switch's mode)."""
        self._native.reset()

    @property
    def mode(self) -> str:
        """The phase: 'track', 'park', 'align' (turning in place at the goal) or 'safe' (a
        safety filter replaced the nominal command)."""
        return self._native.mode

    @property
    def solver(self) -> _core.SolverTick | None:
        """What the optimization behind the last command did (the MPC's QP): its ``status``
        ('Solved', or why not: 'MaxIterations', 'MaxTime', 'Infeasible', 'NumericalError'),
        ``iterations`` and ``solved``; None for a controller without one or before its first
        command."""
        return self._native.solver


def _settings(fields: Sequence[_core.Field], given: dict[str, Any]) -> dict[str, Any]:
    """Every setting of ``fields``: the ``given`` ones in place of their defaults (the core
    checks them when the controller is built)."""
    return {**{f.name: f.default for f in fields}, **given}


def _settings_doc(fields: Sequence[_core.Field]) -> str:
    """The settings as the docstring lists them: name [unit] = default: meaning."""
    def line(f: _core.Field) -> str:
        unit = f" [{f.unit}]" if f.unit else ""
        return f"    {f.name}{unit} = {f.default!r}: {f.doc}"
    return "\n\nSettings (keyword arguments; the core's fields):\n\n" + "\n".join(map(line, fields))


def _keywords(fields: Sequence[_core.Field], first: str) -> inspect.Signature:
    """The class's signature ``(first, *, <each field>=default, robot=None)``."""
    return inspect.Signature([
        inspect.Parameter(first, inspect.Parameter.POSITIONAL_OR_KEYWORD),
        *(inspect.Parameter(f.name, inspect.Parameter.KEYWORD_ONLY, default=f.default) for f in fields),
        inspect.Parameter("robot", inspect.Parameter.KEYWORD_ONLY, default=None),
    ])


class Tracker(Controller):
    """A tracker of a reference, one of the core's :data:`nonholo._core.TRACKERS` (``kind``):
    its settings are that tracker's fields, given as keyword arguments, the defaults for those
    left out; ``settings`` holds them all."""

    kind: ClassVar[str]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        fields = _core.TRACKERS[cls.kind].fields
        cls.__doc__ = (cls.__doc__ or "") + _settings_doc(fields)
        cls.__signature__ = _keywords(fields, "reference")  # type: ignore[attr-defined]

    def __init__(self, reference: Trajectory, *, robot: Robot | None = None, **settings: Any) -> None:
        self.reference = _checked_reference(reference)
        self.settings = _settings(_core.TRACKERS[self.kind].fields, settings)
        super().__init__(robot)

    def _build(self) -> _core.Controller:
        return _core.tracker(self.kind, self.reference._core, self.robot, self.settings)


class FlatnessTracker(Tracker):
    """Flatness-based dynamic feedback linearization of the extended unicycle (the lecture):
    w = z̈_d + k_p(z_d − z) + k_d(ż_d − ż) per axis, (a, ω) = J⁻¹w. Within the robot: a is
    clamped to ±a_max, ω = w⊥/V to ±omega_max, forward and in reverse; det J = V vanishes only
    at rest, and below 0.01 m/s (or 5 % of a smaller v_max) the V in J is held at ± that floor
    with the sign of V (at V = 0, the reference's direction). The speed command ξ += a·Δt is
    held within the bounds (no wind-up)."""

    kind = "flatness"

    @classmethod
    def from_damping(
        cls, reference: Trajectory, *, zeta: float, omega_n: float, robot: Robot | None = None
    ) -> FlatnessTracker:
        """Both axes with damping ratio ζ and natural frequency ω_n [rad/s]: k_p = ω_n², k_d = 2ζω_n."""
        kp, kd = _core.flatness_gains_from_damping(zeta=number("zeta", zeta), omega_n=number("omega_n", omega_n))
        return cls(reference, kpx=kp, kdx=kd, kpy=kp, kdy=kd, robot=robot)


class PurePursuitTracker(Tracker):
    """Pure pursuit (Coulter 1992): steer on the arc to a target point of the reference at
    least ``lookahead`` [m] from the robot and ``lookahead_time`` [s] ahead; V = V_d + kv·e_x."""

    kind = "pure_pursuit"


PurePursuit = PurePursuitTracker
"""The former name of :class:`PurePursuitTracker`."""


class RegulatedPurePursuitTracker(Tracker):
    """Regulated pure pursuit (Macenski et al. 2023, Nav2's RPP): the lookahead scales with the
    measured speed within [min_lookahead, max_lookahead]; V = V_d + kv·e_x catches up with the
    reference, scaled by R/min_radius on an arc tighter than min_radius (not below
    min_speed); it turns in place at omega_max while the target lies more than rotate_angle
    off the heading."""

    kind = "regulated_pure_pursuit"


class LqrTracker(Tracker):
    """Time-varying LQR on the error dynamics linearized along the reference, gains scheduled
    at ``period`` [s] by a backward Riccati recursion; Q = diag(q) on (e_x, e_y, e_θ),
    R = diag(r) on (δV, δω)."""

    kind = "lqr"


class KanayamaTracker(Tracker):
    """Kanayama et al. (1990): V = V_d cos e_θ + kx·e_x, ω = ω_d + V_d(ky·e_y + kθ·sin e_θ),
    errors in the robot frame."""

    kind = "kanayama"


class MpcTracker(Tracker):
    """MPC over ``horizon`` periods of ``period`` [s] on the tracking error's dynamics,
    Q = diag(q), R = diag(r), within the robot's bounds on V, ω and their rates (the finite
    ones), its QP solved each tick by an interior point with Riccati steps along the horizon.
    Linear time-varying (the dynamics linearized along the reference) by default;
    ``nonlinear=True`` predicts with the nonlinear error dynamics by real-time iteration (Diehl,
    Bock & Schlöder 2005: one Gauss–Newton step per tick, linearized at the previous plan),
    better far from the reference.

    A tick's budget: at most ``max_iterations`` interior-point iterations and ``time_limit`` [s]
    (a finite limit makes runs depend on the machine). A tick stopped by its budget applies the
    plan its iterations reached (a few already track nearly as well as the optimum); an
    infeasible one the last plan's input for that time. Both are counted in
    ``metrics.solver_failures``; a run gives each period's ``solver_failed``, ``solver_status``
    and ``solver_iterations``."""

    kind = "mpc"


class PostureRegulator(Controller):
    """Aicardi et al. (1995) polar-coordinate law to ``goal`` (x, y, θ): V = k1 ρ cos α,
    ω = k2 α + k1 (sin α cos α/α)(α + k3 δ), in the goal frame; gains > 0. Saturated by
    scaling V and ω together, which scales L̇ ≤ 0 by the same factor."""

    def __init__(self, goal: Sequence[float], *, robot: Robot | None = None, **gains: float) -> None:
        self.goal = tuple(numbers("goal", goal))
        self.gains = _settings(_core.PARK_FIELDS, gains)
        super().__init__(robot)

    def _build(self) -> _core.Controller:
        return _core.posture_regulator(list(self.goal), self.robot, self.gains)

    def lyapunov(self, states: ArrayLike) -> NDArray[np.float64]:
        """L = ½ρ² + ½(α² + k3 δ²) at states (n, ≥3)."""
        values, _ = _core.posture_lyapunov(list(self.goal), np.atleast_2d(np.asarray(states, dtype=float)), self.gains)
        return values

    def polar(self, states: ArrayLike) -> NDArray[np.float64]:
        """(ρ [m], α [rad], δ [rad]) of states (n, ≥3) in the goal frame, shape (n, 3)."""
        _, coordinates = _core.posture_lyapunov(list(self.goal), np.atleast_2d(np.asarray(states, dtype=float)),
                                                self.gains)
        return coordinates


class TrackThenPark(Controller):
    """A tracker, then the posture regulator ``park``: hands over at t ≥ T − handover_time
    (T the tracker's reference duration) or within handover_radius [m] of the goal, for good.
    Within 0.6 of the position ``tolerance`` [m] of the goal the robot stops translating and
    turns in place to the goal heading (mode 'align'), and translates again only beyond the
    tolerance (a hysteresis against noise). The regulator must be for the tracker's robot.
    """

    def __init__(self, tracker: Controller, park: PostureRegulator, *, handover_time: float = 0.5,
                 handover_radius: float = 0.0, tolerance: Sequence[float] = (0.05, 0.05)) -> None:
        if not isinstance(tracker, Tracker):
            raise InvalidInputError(f"tracker must be one of nonholo's trackers {sorted(TRACKERS)}, got {type(tracker).__name__}")
        if not isinstance(park, PostureRegulator):
            raise InvalidInputError(f"park must be a nonholo.PostureRegulator, got {type(park).__name__}")
        if park.robot != tracker.robot:
            raise InvalidInputError(f"park is for {park.robot!r}, must be for the tracker's robot {tracker.robot!r}")
        self.tracker, self.park, self.reference_end = tracker, park, tracker.reference.duration
        self.handover_time, self.handover_radius = handover_time, handover_radius
        self.tolerance = tuple(numbers("tolerance", tolerance))
        super().__init__(tracker.robot)

    def _build(self) -> _core.Controller:
        return _core.track_then_park(
            self.tracker._build(), list(self.park.goal), self.park.gains,
            reference_end=self.reference_end, handover_time=number("handover_time", self.handover_time),
            handover_radius=number("handover_radius", self.handover_radius), tolerance=list(self.tolerance),
        )


PostureRegulator.__doc__ = (PostureRegulator.__doc__ or "") + _settings_doc(_core.PARK_FIELDS)
PostureRegulator.__signature__ = _keywords(_core.PARK_FIELDS, "goal")  # type: ignore[attr-defined]



def _tracker_class(kind: str) -> type[Tracker]:
    """The class of the core's tracker ``kind``: the one written here, or one made from the
    core's description (a tracker registered in the core alone)."""
    written = {cls.kind: cls for cls in Tracker.__subclasses__()}
    if kind in written:
        return written[kind]
    name = "".join(part.capitalize() for part in kind.split("_")) + "Tracker"
    return type(name, (Tracker,), {"kind": kind, "__doc__": _core.TRACKERS[kind].summary + ".", "__module__": __name__})


TRACKERS: dict[str, type[Tracker]] = {kind: _tracker_class(kind) for kind in _core.TRACKERS}
"""The trackers by name, as the CLI and scenario files spell them, in the core's order."""
