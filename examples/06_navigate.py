"""Navigate the maze scenario from Python and print where the robot parked."""

from pathlib import Path

from nonholo.nav import navigate
from nonholo.scenario import load_scenario

scenario = load_scenario(Path(__file__).with_name("03_maze.toml"))
result = navigate(scenario)
m = result.metrics()
print(f"{m['status']} after {m['time']:.1f} s: {100 * m['final_position_error']:.1f} cm, "
      f"{m['final_heading_error']:.3f} rad from the goal, {m['replans']} replans")
assert m["status"] == "done", m
