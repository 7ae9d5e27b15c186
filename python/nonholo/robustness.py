"""Trackers judged by their worst run: a robustness matrix over start offsets, noise and delay.

Each tracker, then the Aicardi regulator (:class:`TrackThenPark`), runs every reference from a
grid of starts off its first pose (``lateral`` [m] to the left, ``longitudinal`` [m] ahead,
``headings`` [°] turned), at rest, under each ``noise`` level (σ_V [m/s], σ_ω [rad/s]) and
actuation ``delays`` [periods], over the seeds 0 … ``seeds`` − 1 (the same seeds in every
cell: the trackers meet the same noise). A run **converged** when its position error stays
within ``tube`` [m] of the reference from ``settle`` [s] until the hand-over to parking, and
it then parks within ``tolerance`` (m, rad) within ``park_time`` [s]. It is **lost** when it
does not park, or when its error exceeds ``lost_distance`` [m] after ``settle``: a run that
is neither has converged to the reference but left the tube now and then (noise). The
batches run on :func:`simulate_many`, on the cores.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from nonholo.control import TRACKERS, PostureRegulator, TrackThenPark
from nonholo.errors import InvalidInputError
from nonholo.model import Robot
from nonholo.sim import BatchRuns, SimResult, simulate_many
from nonholo.suite import ROBOT
from nonholo.suite import references as suite_references
from nonholo.trajectory import Trajectory

Noise = tuple[float, float]

ENVELOPES: dict[str, tuple[float, float]] = {
    "flatness": (0.25, 90.0),
    "pure_pursuit": (0.25, 0.0),
    "regulated_pure_pursuit": (0.0, 0.0),
    "lqr": (0.5, 90.0),
    "kanayama": (1.0, 90.0),
    "mpc": (0.5, 90.0),
}
"""Each tracker's envelope (lateral [m], heading [°]): from a start at rest up to that far to
the side of the first pose of the suite's lecture or figure-eight reference and turned by up to
that much, with its default gains on the suite's robot and input noise up to (0.1 m/s,
0.3 rad/s), no run is lost (:func:`robustness`'s rule). Measured over the whole rectangle
(its lateral offsets 0, 0.25, 0.5, 1 m and headings in steps of 45°) at 200 seeds, with and
without noise: Kanayama 16,000 runs, LQR 12,000, flatness 8,000, pure pursuit 1,600, regulated
pure pursuit 800 (its default min_radius is noise-sensitive from an offset); the MPC at its
edge, 1,200 runs. A test holds each at its edge."""


@dataclass(frozen=True)
class Cell:
    """The runs of one tracker on one reference from one start offset, at one noise level and
    delay: how many converged, and how the rest went."""

    tracker: str
    reference: str
    lateral: float
    longitudinal: float
    heading: float
    noise: Noise
    delay: int
    runs: int
    converged: float
    """The fraction of the runs that converged and parked."""
    lost: float
    """The fraction of the runs that were lost (did not park, or strayed past the lost distance)."""
    rms_median: float
    """The median over the runs of the RMS position error while tracking [m]."""
    rms_p95: float
    """Its 95th percentile [m]."""
    converge_time: float
    """The median time after which the error stays within the tube [s] (inf if none converged)."""
    saturated: float
    """The mean fraction of periods whose command the robot's bounds clipped."""
    effort: float
    """The mean control effort (the metrics' ∫ V² + ω² dt)."""


@dataclass(frozen=True)
class Robustness:
    """The matrix: one :class:`Cell` per tracker × reference × offset × noise × delay, and the
    settings it was run with."""

    cells: tuple[Cell, ...]
    robot: Robot
    tube: float
    settle: float
    lost_distance: float
    tolerance: tuple[float, float]

    def converged(self, tracker: str, **where: object) -> float:
        """The fraction converged over the cells of ``tracker`` that match ``where`` (e.g.
        ``noise=(0.1, 0.3)``), each cell weighed by its runs."""
        return self._fraction("converged", tracker, where)

    def lost(self, tracker: str, **where: object) -> float:
        """The fraction lost, as :meth:`converged`."""
        return self._fraction("lost", tracker, where)

    def _fraction(self, what: str, tracker: str, where: dict[str, object]) -> float:
        chosen = [c for c in self.cells if c.tracker == tracker and all(getattr(c, k) == v for k, v in where.items())]
        if not chosen:
            raise InvalidInputError(f"no cell of tracker={tracker!r} where {where}")
        return sum(getattr(c, what) * c.runs for c in chosen) / sum(c.runs for c in chosen)


def start_off(reference: Trajectory, lateral: float, longitudinal: float, heading: float) -> tuple[float, ...]:
    """The state at rest ``lateral`` [m] to the left of and ``longitudinal`` [m] ahead of the
    reference's first pose, turned by ``heading`` [°]."""
    s = reference.sample([0.0])
    x, y, theta = float(s.x[0]), float(s.y[0]), float(s.theta[0])
    c, n = math.cos(theta), math.sin(theta)
    return (x + longitudinal * c - lateral * n, y + longitudinal * n + lateral * c, theta + math.radians(heading), 0.0)


def tracker_then_park(kind: str, reference: Trajectory, robot: Robot, tolerance: Sequence[float]) -> TrackThenPark:
    """``kind`` with its defaults, then the Aicardi regulator to the reference's last pose."""
    end = reference.sample([reference.duration])
    goal = (float(end.x[0]), float(end.y[0]), float(end.theta[0]))
    return TrackThenPark(TRACKERS[kind](reference, robot=robot), PostureRegulator(goal, robot=robot),
                         tolerance=tuple(tolerance))


@dataclass(frozen=True)
class Verdict:
    """How one tracking-then-parking run went."""

    converged: bool
    lost: bool
    rms: float
    """The RMS position error while tracking [m]."""
    settled: float
    """The time after which the error stays within the tube [s]; inf if it does not."""


def judged(run: SimResult, *, tube: float, settle: float, lost_distance: float, tolerance: Sequence[float]) -> Verdict:
    """The verdict on one tracking-then-parking run; tracking is the periods in mode 'track'
    (the regulator takes over half a second before the reference's end)."""
    modes = np.asarray(run.modes)
    tracking = np.nonzero(modes == "track")[0]
    t, error = run.t[tracking], run.position_error[tracking]
    outside = np.nonzero(error > tube)[0]
    if len(outside) == 0:
        settled = 0.0
    elif outside[-1] + 1 < len(error):
        settled = float(t[outside[-1] + 1])
    else:
        settled = math.inf
    parked = run.metrics.final_position_error <= tolerance[0] and run.metrics.final_heading_error <= tolerance[1]
    strayed = bool(np.any(error[t >= settle] > lost_distance))
    return Verdict(converged=settled <= settle and parked, lost=strayed or not parked,
                   rms=float(np.sqrt(np.mean(error**2))), settled=settled)


def robustness(trackers: Sequence[str] | None = None, *, references: dict[str, Trajectory] | None = None,
               lateral: Sequence[float] = (0.0, 0.25, 0.5, 1.0), longitudinal: Sequence[float] = (0.0,),
               headings: Sequence[float] = (-150.0, -90.0, -45.0, 0.0, 45.0, 90.0, 150.0),
               noise: Sequence[Noise] = ((0.0, 0.0), (0.1, 0.3)), delays: Sequence[int] = (0,), seeds: int = 3,
               robot: Robot = ROBOT, tube: float = 0.1, settle: float = 5.0, lost_distance: float = 0.5,
               park_time: float = 20.0, tolerance: Sequence[float] = (0.05, 0.1), period: float = 0.02) -> Robustness:
    """The robustness matrix (see the module): ``trackers`` by name (default all), on
    ``references`` (default the suite's lecture and figure eight)."""
    kinds = list(TRACKERS) if trackers is None else list(trackers)
    for kind in kinds:
        if kind not in TRACKERS:
            raise InvalidInputError(f"trackers: {kind!r} is not a tracker; allowed: {', '.join(TRACKERS)}")
    if references is None:
        suite = suite_references()
        references = {name: suite[name] for name in ("lecture", "figure eight")}
    if not (isinstance(seeds, int) and seeds >= 1):
        raise InvalidInputError(f"seeds={seeds!r} must be an integer >= 1")
    for name, value in (("tube", tube), ("settle", settle), ("lost_distance", lost_distance), ("park_time", park_time)):
        if not (math.isfinite(value) and value >= 0):
            raise InvalidInputError(f"{name}={value!r} must be a finite number >= 0")
    tolerance = (float(tolerance[0]), float(tolerance[1]))
    offsets = [(a, b, h) for a in lateral for b in longitudinal for h in headings]
    cells = []
    for ref_name, reference in references.items():
        for sigma in noise:
            for delay in delays:
                plan = [(kind, offset) for kind in kinds for offset in offsets]
                duration = reference.duration + park_time
                # Batches of whole cells and at most 5e6 recorded periods (a run's record judges it).
                per_batch = max(1, 5_000_000 // (seeds * (int(duration / period) + 2)))
                for first in range(0, len(plan), per_batch):
                    part = plan[first:first + per_batch]
                    batch: BatchRuns = simulate_many(
                        [tracker_then_park(kind, reference, robot, tolerance) for kind, _ in part for _ in range(seeds)],
                        initial=np.array([start_off(reference, *offset) for _, offset in part for _ in range(seeds)]),
                        seeds=[k for _ in part for k in range(seeds)], reference=reference, period=period,
                        duration=duration, input_noise=sigma, delay=delay, stop_at_goal=tolerance)
                    for i, (kind, (a, b, h)) in enumerate(part):
                        group = batch[i * seeds:(i + 1) * seeds]
                        verdicts = [judged(run, tube=tube, settle=settle, lost_distance=lost_distance,
                                           tolerance=tolerance) for run in group]
                        rms = np.array([v.rms for v in verdicts])
                        times = [v.settled for v in verdicts if v.converged]
                        cells.append(Cell(
                            tracker=kind, reference=ref_name, lateral=a, longitudinal=b, heading=h,
                            noise=(float(sigma[0]), float(sigma[1])), delay=delay, runs=seeds,
                            converged=float(np.mean([v.converged for v in verdicts])),
                            lost=float(np.mean([v.lost for v in verdicts])), rms_median=float(np.median(rms)),
                            rms_p95=float(np.percentile(rms, 95)),
                            converge_time=float(np.median(times)) if times else math.inf,
                            saturated=float(np.mean([r.metrics.saturated_fraction for r in group])),
                            effort=float(np.mean([r.metrics.control_effort for r in group]))))
    return Robustness(cells=tuple(cells), robot=robot, tube=tube, settle=settle, lost_distance=lost_distance,
                      tolerance=tolerance)
