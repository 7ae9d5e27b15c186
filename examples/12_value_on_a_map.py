"""The minimum time to a goal on the maze map, by dynamic programming, and the value's own
controller driving there from the far corner: no planner, no reference, the walls grown by
the robot's radius and a margin."""

import nonholo as nh
import numpy as np
from nonholo.maps import Map, builtin_map

maze = builtin_map("maze")
x0, x1, y0, y1 = maze.extent()
grid = nh.StateGrid([x0, y0, -np.pi], [x1, y1, np.pi], [101, 101, 36])
# The value's car turns at once: so does this robot (omega_dot_max).
robot = nh.Robot(v_max=0.5, omega_max=1.0, omega_dot_max=20.0, radius=0.2)
time_to_goal = nh.minimum_time(grid, robot, goal=(9.0, 9.0, 0.3), obstacles=maze, inflation=robot.radius + 0.1,
                               speed=(0.5, 0.5))
start = (1.0, 1.0, np.pi / 2)
expected = time_to_goal.at(start)
run = nh.simulate(nh.ValueController(time_to_goal, robot=robot), initial=(*start, 0.5), duration=expected + 5.0)
reached = np.hypot(run.states[:, 0] - 9.0, run.states[:, 1] - 9.0) <= 0.3
arrival = run.t[np.argmax(reached)]
print(f"minimum time from {start}: {expected:.1f} s ({time_to_goal.report.steps} sweeps); "
      f"the value controller reached the goal at t = {arrival:.1f} s")
# It reached the goal no later than the value said (value iteration's times are a little
# long) and never put its footprint on a wall.
assert reached.any() and 0.9 * expected < arrival <= expected + 0.5
footprint = Map(grid=maze.grid.inflated(robot.radius), source="maze, grown by the radius")
assert all(footprint.is_free(x, y) for x, y in run.states[: np.argmax(reached) + 1, :2])
