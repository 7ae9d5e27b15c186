"""Typed stubs of the native module (checked against it by tests/test_stubs.py)."""

import numpy as np
from numpy.typing import NDArray

class InvalidInputError(ValueError): ...
class InfeasibleError(RuntimeError): ...

class Trajectory:
    @property
    def duration(self) -> float: ...
    @property
    def length(self) -> float: ...
    def sample(self, t: NDArray[np.float64]) -> NDArray[np.float64]: ...
    def table(self, dt: float) -> NDArray[np.float64]: ...
    def rescaled(self, *, v_max: float, omega_max: float, grid: int) -> Trajectory: ...
    def uniform(self, duration: float) -> Trajectory: ...
    def time_optimal(
        self,
        *,
        v_max: float,
        omega_max: float,
        a_max: float,
        omega_dot_max: float,
        drive: DiffDrive | None,
        v_start: float,
        v_end: float,
        grid: int,
        between_tolerance: float,
        switch_rounds: int,
        slow_start: bool,
    ) -> tuple[Trajectory, NDArray[np.float64], NDArray[np.float64], list[str], float | None, int, float]: ...
    def open_loop(self, dt: float, *, model: str = "unicycle") -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...

class DiffDrive:
    def __init__(self, *, wheel_radius: float, track_width: float, wheel_speed_max: float = ...) -> None: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def track_width(self) -> float: ...
    @property
    def wheel_speed_max(self) -> float: ...
    def wheel_speeds(self, v: float, omega: float) -> list[float]: ...
    def body_velocity(self, wheel_left: float, wheel_right: float) -> list[float]: ...
    def saturate(self, v: float, omega: float) -> list[float]: ...

TIMINGS: list[str]
LECTURE_CASE: tuple[tuple[float, float, float, float], tuple[float, float, float, float], float]

def plan_flat(
    start: list[float], goal: list[float], tf: float, *, basis: str = "auto", rest_acceleration: float | None = None
) -> Trajectory: ...
def unicycle_step(state: list[float], input: list[float], dt: float, *, method: str = "exact") -> list[float]: ...
def extended_step(state: list[float], input: list[float], dt: float, *, method: str = "exact") -> list[float]: ...
def wrap_angle(angle: float) -> float: ...

class Controller:
    def command(self, t: float, state: list[float]) -> list[float]: ...
    def reset(self) -> None: ...

def flatness_tracker(
    reference: Trajectory, *, kpx: float, kdx: float, kpy: float, kdy: float, v_min: float, v_max: float
) -> Controller: ...
def flatness_gains_from_damping(*, zeta: float, omega_n: float) -> tuple[float, float]: ...
def controller_defaults() -> dict[str, dict[str, float | int | list[float]]]: ...
def pure_pursuit(reference: Trajectory, *, lookahead: float, lookahead_time: float, kv: float) -> Controller: ...
def lqr_tracker(reference: Trajectory, *, q: list[float], r: list[float], period: float) -> Controller: ...
def kanayama_tracker(reference: Trajectory, *, kx: float, ky: float, ktheta: float) -> Controller: ...
def mpc_tracker(
    reference: Trajectory,
    *,
    horizon: int,
    period: float,
    q: list[float],
    r: list[float],
    v_max: float,
    omega_max: float,
    a_max: float,
    omega_dot_max: float,
) -> Controller: ...
def posture_regulator(goal: list[float], *, k1: float, k2: float, k3: float) -> Controller: ...
def posture_lyapunov(
    goal: list[float], states: NDArray[np.float64], *, k1: float, k2: float, k3: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def track_then_park(
    tracker: Controller,
    park_goal: list[float],
    *,
    k1: float,
    k2: float,
    k3: float,
    reference_end: float,
    handover_time: float,
    handover_radius: float,
) -> Controller: ...
def simulate(
    controller: object,
    initial: list[float],
    *,
    reference: Trajectory | None,
    goal: list[float] | None,
    period: float,
    duration: float,
    input_noise: list[float],
    measurement_noise: list[float],
    v_max: float,
    omega_max: float,
    a_max: float,
    delay: int,
    seed: int,
    stop_at_goal: list[float] | None,
) -> tuple[
    NDArray[np.float64],
    list[bool],
    list[tuple[str, float]],
    bool,
    tuple[NDArray[np.float64], NDArray[np.float64]] | None,
]: ...
def line(x: float, y: float, theta: float, *, length: float, speed: float) -> Trajectory: ...
def circle(cx: float, cy: float, *, radius: float, speed: float, laps: float) -> Trajectory: ...
def figure_eight(cx: float, cy: float, *, size: float, period: float, laps: int) -> Trajectory: ...

class OccupancyGrid:
    def __init__(self, cells: NDArray[np.uint8], *, resolution: float, origin: list[float]) -> None: ...
    @staticmethod
    def from_image(
        image: NDArray[np.uint8],
        *,
        resolution: float,
        origin: list[float],
        occupied_thresh: float,
        free_thresh: float,
        negate: bool,
    ) -> OccupancyGrid: ...
    @property
    def resolution(self) -> float: ...
    @property
    def origin(self) -> list[float]: ...
    def cells(self) -> NDArray[np.uint8]: ...
    def inflated(self, radius: float) -> OccupancyGrid: ...
    def cell_of(self, x: float, y: float) -> tuple[int, int] | None: ...
    def centre_of(self, column: int, row: int) -> list[float]: ...
    def astar(self, start: list[float], goal: list[float]) -> tuple[NDArray[np.float64], float, int]: ...

def astar_cells(
    free: NDArray[np.bool_], start: tuple[int, int], goal: tuple[int, int]
) -> tuple[NDArray[np.uint64], float, int, int] | None: ...

def astar_cells_many(
    free: NDArray[np.bool_], queries: NDArray[np.uint64]
) -> tuple[NDArray[np.float64], NDArray[np.uint64]]: ...

class Navigator:
    def __init__(
        self,
        map: OccupancyGrid,
        *,
        start: list[float],
        goal: list[float],
        radius: float,
        margin: float,
        v_max: float,
        omega_max: float,
        a_max: float,
        omega_dot_max: float,
        timing: str,
        controller: str,
        gains: dict[str, object],
        park: list[float],
        period: float,
        input_noise: list[float],
        measurement_noise: list[float],
        seed: int,
        replan_deviation: float,
        goal_tolerance: list[float],
        max_time: float,
        obstacles: list[list[float]],
    ) -> None: ...
    def run_until(self, t: float) -> str: ...
    def status(self) -> tuple[str, float, str | None]: ...
    def record(self) -> tuple[NDArray[np.float64], list[str]]: ...
    def plans(self) -> list[tuple[float, str, NDArray[np.float64], Trajectory]]: ...
    def metrics(self) -> list[tuple[str, float]]: ...
    def map(self) -> OccupancyGrid: ...
