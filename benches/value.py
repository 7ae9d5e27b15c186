"""The reach-avoid tube of a Dubins car: nonholo's core against hj_reachability (PyPI, JAX on
the CPU, float32), the same scheme (WENO5, Lax–Friedrichs, TVD-RK3 at CFL 0.75), in one run.

The problem: V = 1 m/s, |ω| ≤ 1 rad/s on [−5, 5]² × [−π, π), θ periodic; the target is the
disc of 0.5 m at the origin, the obstacle the disc of 0.75 m at (2, 0); horizon 2 s.

    pip install hj-reachability "jax[cpu]" && python benches/value.py [--write]
"""

from __future__ import annotations

import argparse
from functools import partial
from importlib.metadata import version

import hj_reachability as hj
import jax.numpy as jnp
import nonholo as nh
import numpy as np
from _report import machine, report, timed_alternately

BOX = ([-5.0, -5.0, -np.pi], [5.0, 5.0, np.pi])


class Dubins(hj.ControlAndDisturbanceAffineDynamics):
    def __init__(self) -> None:
        zero = hj.sets.Box(jnp.zeros(1), jnp.zeros(1))
        super().__init__("min", "max", hj.sets.Box(jnp.array([-1.0]), jnp.array([1.0])), zero)

    def open_loop_dynamics(self, s, t):
        return jnp.array([jnp.cos(s[2]), jnp.sin(s[2]), 0.0])

    def control_jacobian(self, s, t):
        return jnp.array([[0.0], [0.0], [1.0]])

    def disturbance_jacobian(self, s, t):
        return jnp.zeros((3, 1))


def solve_theirs(settings, dynamics, grid, target):
    """hj_reachability's value at −2 s, computed to the end (JAX runs asynchronously)."""
    return hj.solve(settings, dynamics, grid, np.array([0.0, -2.0]), target, progress_bar=False)[-1].block_until_ready()


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--write", action="store_true", help="write the table into docs/benchmarks.md")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    dynamics, robot = Dubins(), nh.Robot(v_max=1, omega_max=1)
    rows = []
    for shape in ((51, 51, 26), (101, 101, 51)):
        grid = hj.Grid.from_lattice_parameters_and_boundary_conditions(hj.sets.Box(np.array(BOX[0]), np.array(BOX[1])),
                                                                         shape, periodic_dims=2)
        target = jnp.linalg.norm(grid.states[..., :2], axis=-1) - 0.5
        obstacle = 0.75 - jnp.linalg.norm(grid.states[..., :2] - jnp.array([2.0, 0.0]), axis=-1)
        settings = hj.SolverSettings.with_accuracy("very_high", hamiltonian_postprocessor=hj.solver.backwards_reachable_tube,
                                                   value_postprocessor=hj.solver.static_obstacle(obstacle))
        theirs_call = partial(solve_theirs, settings, dynamics, grid, target)
        ours_call = partial(nh.reach_avoid, nh.StateGrid(*BOX, list(shape)), robot, target=(0, 0, 0.5),
                            obstacles=[(2, 0, 0.75)], horizon=2.0, speed=(1, 1))
        t_theirs, t_ours, tube, ours = timed_alternately(theirs_call, ours_call,
                                                         args.repeats)
        theirs = np.asarray(tube)
        points, steps = int(np.prod(shape)), ours.report.steps
        rows.append((shape, points, steps, t_theirs, t_ours, np.abs(ours.values - theirs).max(),
                     abs(ours.fraction() - np.mean(theirs <= 0)), 1e9 * t_ours / (points * steps)))
    lines = [
        "## HJ reachability against hj_reachability",
        "",
        f"The reach-avoid tube of a Dubins car (V = 1 m/s, |ω| ≤ 1 rad/s, target the disc of 0.5 m at the origin, obstacle "
        f"the disc of 0.75 m at (2, 0), horizon 2 s, on [−5, 5]² × [−π, π)), with hj_reachability "
        f"{version('hj-reachability')} (JAX {version('jax')}, float32) and nonholo's core (float32 lanes over the cores), "
        f"the same scheme: WENO5, a Lax–Friedrichs Hamiltonian, TVD-RK3 at CFL 0.75. Median of {args.repeats} solves each, "
        f"in turn, after a warm-up (JAX's compilation). {machine()}. Reproduce: "
        "`pip install hj-reachability \"jax[cpu]\" && python benches/value.py`.",
        "",
        "| grid | points | RK3 steps | hj_reachability [s] | nonholo [s] | speed-up | ns a point a step | largest difference | "
        "set fraction difference |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for shape, points, steps, t_theirs, t_ours, diff, fraction, ns in rows:
        lines.append(f"| {'×'.join(map(str, shape))} | {points:,} | {steps} | {t_theirs:.3f} | {t_ours:.3f} | "
                     f"{t_theirs / t_ours:.1f}× | {ns:.1f} | {diff:.1e} | {fraction:.1e} |")
    report("value", lines, write=args.write)


if __name__ == "__main__":
    main()
