"""Value functions: the HJ tubes against hj_reachability and closed forms, the minimum time
against Dubins path lengths, and the closed loops they give."""

from __future__ import annotations

import nonholo as nh
import numpy as np
import pytest
from nonholo import _core
from nonholo.maps import Map

BOX = ([-5.0, -5.0, -np.pi], [5.0, 5.0, np.pi])


def test_the_reach_avoid_tube_equals_hj_reachability_on_the_dubins_problem():
    hj = pytest.importorskip("hj_reachability")
    jnp = pytest.importorskip("jax.numpy")

    class Dubins(hj.ControlAndDisturbanceAffineDynamics):
        def __init__(self):
            zero = hj.sets.Box(jnp.zeros(1), jnp.zeros(1))
            super().__init__("min", "max", hj.sets.Box(jnp.array([-1.0]), jnp.array([1.0])), zero)

        def open_loop_dynamics(self, s, t):
            return jnp.array([jnp.cos(s[2]), jnp.sin(s[2]), 0.0])

        def control_jacobian(self, s, t):
            return jnp.array([[0.0], [0.0], [1.0]])

        def disturbance_jacobian(self, s, t):
            return jnp.zeros((3, 1))

    shape = (51, 51, 26)
    grid = hj.Grid.from_lattice_parameters_and_boundary_conditions(hj.sets.Box(np.array(BOX[0]), np.array(BOX[1])), shape,
                                                                     periodic_dims=2)
    target = jnp.linalg.norm(grid.states[..., :2], axis=-1) - 0.5
    obstacle = 0.75 - jnp.linalg.norm(grid.states[..., :2] - jnp.array([2.0, 0.0]), axis=-1)
    settings = hj.SolverSettings.with_accuracy("very_high", hamiltonian_postprocessor=hj.solver.backwards_reachable_tube,
                                               value_postprocessor=hj.solver.static_obstacle(obstacle))
    theirs = np.asarray(hj.solve(settings, Dubins(), grid, np.array([0.0, -2.0]), target, progress_bar=False)[-1])
    ours = nh.reach_avoid(nh.StateGrid(*BOX, list(shape)), nh.Robot(v_max=1, omega_max=1), target=(0, 0, 0.5),
                          obstacles=[(2, 0, 0.75)], horizon=2.0, speed=(1, 1))
    assert np.abs(ours.values - theirs).max() <= 1e-3
    assert abs(ours.fraction() - np.mean(theirs <= 0)) <= 1e-3
    # The steps it reports cover the horizon, the last one shorter than the CFL step.
    r = ours.report
    assert r.converged and r.horizon == 2.0 and (r.steps - 1) * r.time_step < 2.0 <= r.steps * r.time_step + 1e-12


def straight_line_tube(n: int, t: float = 1.0, r: float = 0.5) -> tuple[nh.ValueFunction, np.ndarray]:
    """The reach tube of a robot that only drives along its heading (omega_max ≈ 0), forward or
    back at 1 m/s, to a disc at the origin, and on the θ = 0 slice the Hopf–Lax closed form
    V(x, y) = min over |s| ≤ t of l(x + s, y) = hypot(max(|x| − t, 0), y) − r."""
    grid = nh.StateGrid([-2.0, -2.0, -np.pi], [2.0, 2.0, np.pi], [n, n, 8])
    value = nh.reach_avoid(grid, nh.Robot(v_max=1, omega_max=1e-9), target=(0, 0, r), horizon=t, speed=(-1, 1))
    x, y = np.meshgrid(grid.coordinates(0), grid.coordinates(1), indexing="ij")
    exact = np.hypot(np.maximum(np.abs(x) - t, 0), y) - r
    return value, exact


def test_a_tube_along_the_heading_is_the_hopf_lax_closed_form_and_converges_on_refinement():
    errors = []
    for n in (41, 81):
        value, exact = straight_line_tube(n)
        theta0 = list(value.grid.coordinates(2)).index(0.0)
        slice_ = value.values[:, :, theta0]
        errors.append(np.mean(np.abs(slice_ - exact)))
        assert np.abs(slice_ - exact).max() < 0.05
    order = np.log2(errors[0] / errors[1])
    assert order > 0.9, errors


def test_the_avoid_value_of_a_robot_that_can_stop_is_the_distance_to_the_obstacle():
    grid = nh.StateGrid(*BOX, [41, 41, 16])
    value = nh.avoid(grid, nh.Robot(v_max=1, omega_max=1), obstacles=[(1, 1, 0.5)], horizon=1.0)
    x, y = np.meshgrid(grid.coordinates(0), grid.coordinates(1), indexing="ij")
    distance = np.hypot(x - 1, y - 1) - 0.5
    # H ≥ 0 everywhere (V = 0 is allowed), so the tube keeps l: to single precision's rounding.
    assert np.abs(value.values - distance[:, :, None]).max() < 1e-4
    assert value.meaning == "avoid"


def square_map() -> tuple[Map, np.ndarray]:
    """A 4 m × 3 m map at 0.1 m, its origin at (−2, −1.5), with a wall and a block; and the
    blocked squares (x0, y0) of its cells."""
    cells = np.zeros((30, 40), dtype=np.uint8)
    cells[5:25, 18:20] = 1   # the wall: x from −0.2 to 0, y from −1 to 1
    cells[2:6, 30:34] = 2    # an unknown block
    rows, cols = np.nonzero(cells)
    return Map(grid=_core.OccupancyGrid(cells, resolution=0.1, origin=[-2.0, -1.5, 0.0]), source="test"), \
        np.column_stack([-2.0 + 0.1 * cols, -1.5 + 0.1 * rows])


def test_a_map_is_an_obstacle_by_its_signed_distance_to_within_a_cell():
    grid = nh.StateGrid([-2.5, -2.0, -np.pi], [2.5, 2.0, np.pi], [51, 41, 8])
    area, squares = square_map()
    value = nh.avoid(grid, nh.Robot(v_max=1, omega_max=1), obstacles=area, inflation=0.25, horizon=0.1)
    x, y = (a.ravel() for a in np.meshgrid(grid.coordinates(0), grid.coordinates(1), indexing="ij"))
    # Brute force, apart from the core's transform: the distance to the nearest blocked
    # square, or past the map's edge; inside the blocked region, minus the distance to free
    # space (the free squares).
    def to_squares(corners):
        dx = np.maximum(np.maximum(corners[None, :, 0] - x[:, None], x[:, None] - corners[None, :, 0] - 0.1), 0)
        dy = np.maximum(np.maximum(corners[None, :, 1] - y[:, None], y[:, None] - corners[None, :, 1] - 0.1), 0)
        return np.hypot(dx, dy).min(axis=1)
    inside_map = (x > -2) & (x < 2) & (y > -1.5) & (y < 1.5)
    edge = np.minimum.reduce([x + 2, 2 - x, y + 1.5, 1.5 - y])
    blocked = ~inside_map | (to_squares(squares) == 0)
    free_cells = np.argwhere(area.cells() == 0)
    free = np.column_stack([-2.0 + 0.1 * free_cells[:, 1], -1.5 + 0.1 * free_cells[:, 0]])
    exact = np.where(blocked, -to_squares(free), np.minimum(to_squares(squares), edge))
    found = value.values[:, :, 0].ravel() + 0.25
    # The transform between the cells' centres less half a cell, bilinear between them: within
    # 0.6 of a cell (0.055 m here), and of the right sign beyond it.
    assert np.abs(found - exact).max() <= 0.06, np.abs(found - exact).max()
    assert np.all(np.sign(found[np.abs(exact) > 0.06]) == np.sign(exact[np.abs(exact) > 0.06]))


def test_the_minimum_time_goes_around_a_wall_of_the_map_and_is_inf_where_the_goal_is_walled_in():
    grid = nh.StateGrid([-2.0, -1.5, -np.pi], [2.0, 1.5, np.pi], [41, 31, 36])
    area, _ = square_map()
    car = nh.Robot(v_max=1, omega_max=2)
    value = nh.minimum_time(grid, car, goal=(1.0, 0.0, 0.3), obstacles=area, inflation=0.1, speed=(-1, 1),
                            method="level_set", horizon=8.0)
    # Behind the wall: no shorter than around its grown end, (−1, 0) → (−0.1, ±1.1) → the
    # goal's edge; and reached.
    around = np.hypot(0.9, 1.1) + np.hypot(1.1, 1.1) - 0.3
    behind = value.at([[-1.0, 0.0, a] for a in np.linspace(-3, 3, 12)])
    assert np.all(np.isfinite(behind)) and np.all(behind >= around - 0.1), (behind, around)
    # Walled in by unknown cells: never.
    cells = area.cells().copy()
    cells[10:20, 28:38] = 2
    cells[12:18, 30:36] = 0
    boxed = Map(grid=_core.OccupancyGrid(cells, resolution=0.1, origin=[-2.0, -1.5, 0.0]), source="boxed")
    value = nh.minimum_time(grid, car, goal=(-1.0, 0.0, 0.3), obstacles=boxed, speed=(-1, 1))
    assert value.at([1.3, 0.0, 0.0]) == np.inf and np.isfinite(value.at([-1.5, 0.0, 0.0]))


def dubins_length(start: np.ndarray, goals: np.ndarray, radius: float) -> np.ndarray:
    """The shortest Dubins path [m] from start (x, y, θ) to each goal (m, 3): the least of the
    six words LSL, RSR, LSR, RSL, RLR, LRL (Shkel and Lumelsky, 2001), each checked by driving
    it, for turns of `radius`."""
    dx, dy = (goals[:, 0] - start[0]) / radius, (goals[:, 1] - start[1]) / radius
    d, phi = np.hypot(dx, dy), np.arctan2(dy, dx)
    a, b = np.mod(start[2] - phi, 2 * np.pi), np.mod(goals[:, 2] - phi, 2 * np.pi)
    sa, ca, sb, cb, cab = np.sin(a), np.cos(a), np.sin(b), np.cos(b), np.cos(a - b)
    m = lambda v: np.mod(v, 2 * np.pi)  # noqa: E731
    words = {}
    with np.errstate(invalid="ignore"):
        p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
        t1 = np.arctan2(cb - ca, d + sa - sb)
        words["LSL"] = (m(-a + t1), np.sqrt(p2), m(b - t1))
        p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
        t1 = np.arctan2(ca - cb, d - sa + sb)
        words["RSR"] = (m(a - t1), np.sqrt(p2), m(-b + t1))
        p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
        p = np.sqrt(p2)
        t2 = np.arctan2(-ca - cb, d + sa + sb) - np.arctan2(-2.0, p)
        words["LSR"] = (m(-a + t2), p, m(-b + t2))
        p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)
        p = np.sqrt(p2)
        t2 = np.arctan2(ca + cb, d - sa - sb) - np.arctan2(2.0, p)
        words["RSL"] = (m(a - t2), p, m(b - t2))
        c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8
        p = m(2 * np.pi - np.arccos(c))
        t = m(a - np.arctan2(ca - cb, d - sa + sb) + p / 2)
        words["RLR"] = (t, p, m(a - b - t + p))
        c = (6 - d * d + 2 * cab - 2 * d * (sa - sb)) / 8
        p = m(2 * np.pi - np.arccos(c))
        t = m(-a - np.arctan2(ca - cb, d + sa - sb) + p / 2)
        words["LRL"] = (t, p, m(-a + b - t + p))
    turns = {"L": 1.0, "S": 0.0, "R": -1.0}
    best = np.full(len(goals), np.inf)
    for word, segments in words.items():
        lengths = np.nan_to_num(np.stack(segments), nan=np.inf)
        ok = np.all(np.isfinite(lengths), axis=0)
        # Drive the word and keep it only where it ends at the goal.
        x, y, th = np.full(len(goals), start[0]), np.full(len(goals), start[1]), np.full(len(goals), start[2])
        for letter, length in zip(word, np.where(ok, lengths, 0.0), strict=True):
            k, s = turns[letter], length * radius
            if k == 0:
                x, y = x + s * np.cos(th), y + s * np.sin(th)
            else:
                new = th + k * length
                x, y = x + k * radius * (np.sin(new) - np.sin(th)), y - k * radius * (np.cos(new) - np.cos(th))
                th = new
        heading_error = np.abs(np.angle(np.exp(1j * (th - goals[:, 2]))))
        arrives = ok & (np.hypot(x - goals[:, 0], y - goals[:, 1]) < 1e-6) & (heading_error < 1e-6)
        best = np.where(arrives, np.minimum(best, lengths.sum(axis=0) * radius), best)
    return best


def test_the_dubins_oracle_drives_its_words_to_the_goal():
    rng = np.random.default_rng(3)
    goals = np.column_stack([rng.uniform(-4, 4, (200, 2)), rng.uniform(-np.pi, np.pi, 200)])
    lengths = dubins_length(np.zeros(3), goals, 1.0)
    assert np.all(np.isfinite(lengths))
    assert np.all(lengths >= np.hypot(goals[:, 0], goals[:, 1]) - 1e-9)
    # Straight ahead, and a half turn to the left.
    assert dubins_length(np.zeros(3), np.array([[2.0, 0, 0]]), 1.0)[0] == pytest.approx(2.0)
    assert dubins_length(np.zeros(3), np.array([[0, 2.0, np.pi]]), 1.0)[0] == pytest.approx(np.pi)


@pytest.fixture(scope="module")
def dubins_time() -> nh.ValueFunction:
    grid = nh.StateGrid([-4.0, -4.0, -np.pi], [4.0, 4.0, np.pi], [81, 81, 72])
    return nh.minimum_time(grid, nh.Robot(v_max=1, omega_max=1), goal=(0, 0, 0.3), speed=(1, 1))


def dubins_cell_ranges(value: nh.ValueFunction) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Seeded starts 0.6–2.8 m from a goal disc of 0.3 m, the value there, and the range of the
    exact Dubins lengths over the grid cell around each (±h in x, y, θ): the time to a disc
    changes fast near paths that graze it."""
    rng = np.random.default_rng(11)
    angles, headings = np.linspace(0, 2 * np.pi, 90, endpoint=False), np.linspace(-np.pi, np.pi, 90, endpoint=False)
    a, h = np.meshgrid(angles, headings)
    goals = np.column_stack([0.3 * np.cos(a.ravel()), 0.3 * np.sin(a.ravel()), h.ravel()])
    starts = np.column_stack([rng.uniform(-2, 2, (40, 2)), rng.uniform(-np.pi, np.pi, 40)])
    starts = starts[np.hypot(starts[:, 0], starts[:, 1]) > 0.6]
    offsets = np.stack(np.meshgrid(*[[-1, 0, 1]] * 3, indexing="ij"), -1).reshape(-1, 3) * np.array(value.grid.spacings)
    ranges = np.array([[f(dubins_length(s + o, goals, 1.0).min() for o in offsets) for f in (min, max)] for s in starts])
    return starts, value.at(starts), ranges


def test_the_minimum_time_of_a_dubins_car_is_never_below_the_dubins_length_and_at_most_a_quarter_second_above(
        dubins_time):
    _, times, ranges = dubins_cell_ranges(dubins_time)
    assert dubins_time.report.converged
    assert np.all(times >= ranges[:, 0] - 0.1)
    assert np.all(times <= ranges[:, 1] + 0.25)


def test_the_value_iteration_turns_a_car_heading_away_from_the_goal_around(dubins_time):
    """Where the path first leads away, the interpolation mixes in neighbours that cannot
    reach the goal; on Kružkov's transform they cost little (a stand-in of 1e9 s for +∞ made
    these starts hundreds of seconds or unreachable)."""
    rng = np.random.default_rng(2)
    r, phi = rng.uniform(2.0, 2.8, 12), rng.uniform(-np.pi, np.pi, 12)
    a, h = np.meshgrid(np.linspace(0, 2 * np.pi, 90, endpoint=False), np.linspace(-np.pi, np.pi, 90, endpoint=False))
    goals = np.column_stack([0.3 * np.cos(a.ravel()), 0.3 * np.sin(a.ravel()), h.ravel()])
    starts = np.column_stack([r * np.cos(phi), r * np.sin(phi), phi])
    # The turn away from the goal stays within the grid (|x|, |y| ≤ 2.8 + 1 < 4).
    lengths = np.array([dubins_length(s, goals, 1.0).min() for s in starts])
    assert np.all(lengths > r + 2.0)
    assert np.all(np.abs(dubins_time.at(starts) - lengths) <= 0.25)


@pytest.mark.xfail(strict=True, reason="the value iteration is biased high (up to 0.18 s over the cell's range at "
                                        "81x81x72) on 8 of 38 starts whose goal lies inside their turning circle")
def test_the_value_iteration_time_of_a_dubins_car_is_the_dubins_length_within_a_cell(dubins_time):
    _, times, ranges = dubins_cell_ranges(dubins_time)
    assert np.all(times <= ranges[:, 1] + 0.1)


def test_the_level_set_time_of_a_dubins_car_is_the_dubins_length_within_a_cell():
    grid = nh.StateGrid([-4.0, -4.0, -np.pi], [4.0, 4.0, np.pi], [81, 81, 72])
    value = nh.minimum_time(grid, nh.Robot(v_max=1, omega_max=1), goal=(0, 0, 0.3), speed=(1, 1),
                            method="level_set", horizon=10.0)
    assert value.report.horizon == 10.0 and value.report.steps * value.report.time_step >= 10.0 - 1e-9
    starts, times, ranges = dubins_cell_ranges(value)
    # Within the exact lengths over the cell, to a tenth of a second (a step of 0.1 m).
    assert np.all(times >= ranges[:, 0] - 0.1) and np.all(times <= ranges[:, 1] + 0.1)
    # 0 in the goal, nothing finite beyond the horizon.
    assert value.at([[0.0, 0.0, 1.0]])[0] == 0.0
    assert value.values[np.isfinite(value.values)].max() <= 10.0


@pytest.mark.parametrize("method", ["value_iteration", "level_set"])
def test_the_minimum_time_of_a_car_with_reverse_is_the_reeds_shepp_length(method):
    """Against rsplan's Reeds–Shepp lengths (Reeds and Shepp, 1990), an implementation apart
    from ours: with reverse the time is continuous, so the point's own length is the oracle."""
    from rsplan import planner

    grid = nh.StateGrid([-4.0, -4.0, -np.pi], [4.0, 4.0, np.pi], [81, 81, 72])
    value = nh.minimum_time(grid, nh.Robot(v_max=1, omega_max=1), goal=(0, 0, 0.3), speed=(-1, 1), method=method,
                            horizon=6.0 if method == "level_set" else None)
    rng = np.random.default_rng(11)
    starts = np.column_stack([rng.uniform(-2, 2, (30, 2)), rng.uniform(-np.pi, np.pi, 30)])
    starts = starts[np.hypot(starts[:, 0], starts[:, 1]) > 0.6][:20]
    a, h = np.meshgrid(np.linspace(0, 2 * np.pi, 24, endpoint=False), np.linspace(-np.pi, np.pi, 24, endpoint=False))
    goals = np.column_stack([0.3 * np.cos(a.ravel()), 0.3 * np.sin(a.ravel()), h.ravel()])
    # All 48 words of each pose pair, the shortest kept (rsplan's own choice prefers fewer segments).
    lengths = np.array([min(min(p.total_length for p in planner._solve_path(tuple(s), tuple(g), 1.0, 10.0))
                            for g in goals) for s in starts])
    # Within a cell's time (h = 0.1 m at 1 m/s); the goal's 24 × 24 poses leave the oracle a
    # little long.
    assert np.all(np.abs(value.at(starts) - lengths) <= 0.1)


def test_a_disturbance_on_the_speed_slows_the_minimum_time_by_the_speed_it_leaves():
    """Against δV on V = 1 m/s the worst case drives at 1 − δV: from a start heading straight
    at the goal disc the time is its distance over 1 − δV; nowhere is it shorter than without."""
    grid = nh.StateGrid([-3.0, -3.0, -np.pi], [3.0, 3.0, np.pi], [61, 61, 36])
    car = nh.Robot(v_max=1, omega_max=1)
    solve = lambda d: nh.minimum_time(grid, car, goal=(0, 0, 0.3), speed=(1, 1), disturbance=d,  # noqa: E731
                                      method="level_set", horizon=8.0)
    nominal, robust = solve((0.0, 0.0)), solve((0.25, 0.0))
    finite = np.isfinite(nominal.values) & np.isfinite(robust.values)
    assert np.all(robust.values[finite] >= nominal.values[finite] - 1e-3)
    starts = np.array([[-r, 0.0, 0.0] for r in (1.0, 1.5, 2.0)] + [[0.0, r, -np.pi / 2] for r in (1.0, 1.5, 2.0)])
    distance = np.hypot(starts[:, 0], starts[:, 1]) - 0.3
    assert np.abs(robust.at(starts) - distance / 0.75).max() < 0.1
    assert np.abs(nominal.at(starts) - distance).max() < 0.1
    with pytest.raises(nh.InvalidInputError, match=r"disturbance=\[0.25, 0.0\] must be \(0, 0\) for method='value_iteration'"):
        nh.minimum_time(grid, car, goal=(0, 0, 0.3), speed=(1, 1), disturbance=(0.25, 0.0))


def test_the_value_controller_reaches_the_goal_around_the_obstacle_from_starts_inside_its_set():
    grid = nh.StateGrid([-4.0, -4.0, -np.pi], [4.0, 4.0, np.pi], [81, 81, 72])
    # The value's car turns at once: a robot whose omega_dot_max lags it may leave the set (at
    # the default 2 rad/s², 2 of these 200 runs touch the obstacle).
    robot = nh.Robot(v_max=1, omega_max=1, omega_dot_max=50)
    # The obstacle of radius 0.6 m, inflated by 0.15 m: a cell and a half, for the paths
    # between the points and the noise.
    value = nh.minimum_time(grid, robot, goal=(0, 0, 0.5), obstacles=[(1.5, 0, 0.75)], speed=(1, 1))
    rng = np.random.default_rng(5)
    candidates = np.column_stack([rng.uniform(-3, 3, (2000, 2)), rng.uniform(-np.pi, np.pi, 2000)])
    times = value.at(candidates)
    starts = candidates[np.isfinite(times) & (times < 6)][:200]
    assert len(starts) == 200
    controllers = [nh.ValueController(value, robot=robot) for _ in starts]
    # At the Dubins speed from the start: the value knows no acceleration bound.
    runs = nh.simulate_many(controllers, initial=np.column_stack([starts, np.ones(len(starts))]), duration=9.0,
                            input_noise=(0.02, 0.05))
    closest, touched = [], []
    for run in runs:
        xy = run.states[:, :2]
        distance = np.hypot(xy[:, 0], xy[:, 1])
        closest.append(distance.min())
        # Until it reaches the goal (a cell's width h = 0.1 m around it), it stays off the obstacle.
        reached = np.argmax(distance <= 0.6) if distance.min() <= 0.6 else len(xy)
        touched.append(np.hypot(xy[: reached + 1, 0] - 1.5, xy[: reached + 1, 1]).min() <= 0.6)
    closest = np.array(closest)
    assert np.all(closest <= 0.6), starts[closest > 0.6]
    assert not any(touched), starts[np.array(touched)]


def test_a_value_controller_refuses_a_start_outside_its_set(dubins_time):
    controller = nh.ValueController(dubins_time, robot=nh.Robot(v_max=1, omega_max=1))
    outside = dubins_time.values == np.inf
    i, j, k = np.argwhere(outside)[0]
    g = dubins_time.grid
    start = (g.coordinates(0)[i], g.coordinates(1)[j], g.coordinates(2)[k], 0.0)
    with pytest.raises(nh.InfeasibleError, match=r"outside the minimum_time value's set: V = inf"):
        nh.simulate(controller, initial=start, duration=1.0)
    with pytest.raises(nh.InvalidInputError, match=r"initial=\[9.0, 0.0, 0.0\] must be inside the grid"):
        nh.simulate(controller, initial=(9.0, 0.0, 0.0, 0.0), duration=1.0)


@pytest.mark.parametrize("kind", sorted(nh.TRACKERS))
def test_the_safety_filter_keeps_each_tracker_off_an_obstacle_on_its_reference(kind):
    robot = nh.Robot(v_max=1, omega_max=2)
    grid = nh.StateGrid([-2.0, -2.0, -np.pi], [6.0, 2.0, np.pi], [81, 41, 36])
    # A margin of a cell; the filter adds the braking distance at the measured speed.
    obstacle, margin = (2.0, 0.0, 0.4), 0.1
    safe = nh.avoid(grid, robot, obstacles=[obstacle], horizon=1.0, disturbance=(0.05, 0.0))
    reference = nh.line((0.0, 0.0, 0.0), length=4.0, speed=0.5)
    rng = np.random.default_rng(sorted(nh.TRACKERS).index(kind))
    interventions = 0
    for seed in range(40):
        start = (*rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.1, 0.1), 0.0)
        tracker = nh.TRACKERS[kind](reference, robot=robot)
        run = nh.simulate(nh.SafetyFilter(tracker, safe, margin=margin), reference=reference, initial=start,
                          input_noise=(0.05, 0.0), seed=seed)
        assert np.hypot(run.states[:, 0] - 2.0, run.states[:, 1]).min() > obstacle[2], (kind, seed)
        stepped_in = np.array([m == "safe" for m in run.modes])
        measured = run.measured[stepped_in]
        braking = measured[:, 3] ** 2 / (2 * robot.a_max)
        assert np.all(safe.at(measured) <= margin + braking + 1e-9)
        interventions += stepped_in.sum()
    assert interventions > 0


def test_a_value_round_trips_through_its_file(tmp_path, dubins_time):
    path = dubins_time.save(tmp_path / "dubins.npz")
    again = nh.ValueFunction.load(path)
    assert again.grid == dubins_time.grid and again.meaning == "minimum_time" and again.speed == (1.0, 1.0)
    assert np.array_equal(again.values, dubins_time.values) and again.report == dubins_time.report
    (tmp_path / "other.npz").write_bytes(b"not a zip")
    with pytest.raises(nh.InvalidInputError, match="not a saved value"):
        nh.ValueFunction.load(tmp_path / "other.npz")


def test_bad_value_problems_are_named():
    with pytest.raises(nh.InvalidInputError, match=r"shape\[2\]=3 must be >= 5 points"):
        nh.StateGrid(*BOX, [11, 11, 3])
    with pytest.raises(nh.InvalidInputError, match=r"hi\[0\]=-6.0 must be > lo\[0\]=-5.0"):
        nh.StateGrid([-5, -5, -np.pi], [-6, 5, np.pi], [11, 11, 8])
    grid = nh.StateGrid(*BOX, [11, 11, 8])
    with pytest.raises(nh.InvalidInputError, match=r"target\[0\].radius=-1.0 must be > 0"):
        nh.reach_avoid(grid, target=(0, 0, -1), horizon=1.0)
    with pytest.raises(nh.InvalidInputError, match=r"speed\[1\]=3.0 must be within ±v_max=1.0"):
        nh.reach_avoid(grid, nh.Robot(v_max=1), target=(0, 0, 1), horizon=1.0, speed=(0, 3))
    with pytest.raises(nh.InvalidInputError, match=r"horizon=0.0 must be > 0"):
        nh.avoid(grid, obstacles=(0, 0, 1), horizon=0.0)
    with pytest.raises(nh.InvalidInputError, match=r"obstacles\[1\]='ab' must be a disc"):
        nh.avoid(grid, obstacles=[(0, 0, 1), "ab"], horizon=1.0)
    value = nh.avoid(grid, obstacles=(0, 0, 1), horizon=0.5)
    with pytest.raises(nh.InvalidInputError, match=r"states\[1\]=\[0.0, 7.0, 0.0\] must be inside the grid"):
        value.at([[0, 0, 0], [0, 7, 0]])
    with pytest.raises(nh.InvalidInputError, match=r"horizon=None must be the longest time to solve for \[s\], "
                                                   r"needed by method='level_set'"):
        nh.minimum_time(grid, goal=(0, 0, 1), method="level_set")
    with pytest.raises(nh.InvalidInputError, match=r"method=\"dp\" must be one of value_iteration, level_set"):
        nh.minimum_time(grid, goal=(0, 0, 1), method="dp")
    with pytest.raises(nh.InvalidInputError, match="an avoid value"):
        nh.SafetyFilter(nh.KanayamaTracker(nh.line((0, 0, 0), length=1, speed=0.5)),
                        nh.reach_avoid(grid, target=(0, 0, 1), horizon=0.5))


def test_the_value_command_writes_the_values_it_solved_and_their_figure(tmp_path, capsys):
    from nonholo.cli import main

    assert main(["value", "--shape", "41", "41", "24", "--horizon", "1.5", "--out", str(tmp_path), "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert printed.count("the value controller reaches the target") == 4, printed
    grid = nh.StateGrid(*BOX, [41, 41, 24])
    tube = nh.ValueFunction.load(tmp_path / "tube.npz")
    again = nh.reach_avoid(grid, nh.Robot(v_max=1, omega_max=1), target=(0, 0, 0.5), obstacles=[(2, 0, 0.75)],
                           horizon=1.5, speed=(1, 1))
    assert tube.grid == grid and np.array_equal(tube.values, again.values)
    assert f"{100 * again.fraction():.2f} % of the grid in the set" in printed
    assert nh.ValueFunction.load(tmp_path / "time.npz").meaning == "minimum_time"
    assert (tmp_path / "value.png").stat().st_size > 50_000
    assert main(["value", "--shape", "41", "41", "3", "--out", str(tmp_path)]) == 2
    assert "shape[2]=3 must be >= 5 points" in capsys.readouterr().err
