"""The ``nonholo`` command."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from nonholo.errors import InfeasibleError, InvalidInputError
from nonholo.plot import plot_time_scaling
from nonholo.trajectory import State, plan_flat

LECTURE_START = State(0.0, 0.0, -math.pi / 2, 0.5)
LECTURE_GOAL = State(5.0, 5.0, -math.pi / 2, 0.5)


def _state(text: Sequence[str]) -> State:
    return State(*(float(v) for v in text))


def demo(args: argparse.Namespace) -> int:
    """Plans the lecture's case, time-scales it, runs it open loop; writes PNG and CSV."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    plan = plan_flat(args.start, args.goal, args.tf)
    scaled = plan.rescaled(v_max=args.v_max, omega_max=args.omega_max)
    times, states = scaled.open_loop(args.dt)
    goal = scaled.sample(scaled.duration)
    end_error = math.hypot(states[-1, 0] - goal.x[0], states[-1, 1] - goal.y[0])
    heading_error = abs(math.remainder(states[-1, 2] - goal.theta[0], 2 * math.pi))

    figure = plot_time_scaling(
        {"flat plan": plan, "rescaled": scaled}, v_max=args.v_max, omega_max=args.omega_max, driven=states
    )
    pose = ", ".join
    figure.suptitle(
        f"start ({pose(f'{v:.3g}' for v in args.start)}) → goal ({pose(f'{v:.3g}' for v in args.goal)}), "
        f"tf = {args.tf:g} s; bounds V ≤ {args.v_max:g} m/s, |ω| ≤ {args.omega_max:g} rad/s"
    )
    png = out / "demo.png"
    figure.savefig(png, dpi=110)
    csv = scaled.to_csv(out / "trajectory.csv", args.dt)

    rows = []
    for name, reference in [("flat plan", plan), ("rescaled", scaled)]:
        s = reference.sample(np.linspace(0.0, reference.duration, 4001))
        rows.append((name, reference.duration, np.abs(s.v).max(), np.abs(s.omega).max()))
    print(f"path length {plan.length:.4f} m; bounds v_max = {args.v_max} m/s, omega_max = {args.omega_max} rad/s")
    print(f"{'reference':<12}{'duration [s]':>14}{'peak |V| [m/s]':>16}{'peak |ω| [rad/s]':>18}")
    for name, duration, v, w in rows:
        print(f"{name:<12}{duration:>14.4f}{v:>16.4f}{w:>18.4f}")
    print(f"open-loop run (RK4, dt = {args.dt} s): end-pose error {end_error:.3e} m, {heading_error:.3e} rad")
    print(f"wrote {png} and {csv}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nonholo", description="Motion control for nonholonomic wheeled robots.")
    commands = parser.add_subparsers(dest="command", required=True)
    p = commands.add_parser("demo", help="plan, time-scale and run the lecture's case")
    p.add_argument("--start", nargs=4, type=float, default=list(LECTURE_START), metavar=("X", "Y", "THETA", "V"))
    p.add_argument("--goal", nargs=4, type=float, default=list(LECTURE_GOAL), metavar=("X", "Y", "THETA", "V"))
    p.add_argument("--tf", type=float, default=15.0, help="final time of the flat plan [s] (default 15)")
    p.add_argument("--v-max", type=float, default=0.5, help="speed bound [m/s] (default 0.5)")
    p.add_argument("--omega-max", type=float, default=1.0, help="turn-rate bound [rad/s] (default 1)")
    p.add_argument("--dt", type=float, default=0.01, help="step of the open-loop run and the CSV [s]")
    p.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    p.set_defaults(run=demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if hasattr(args, "start"):
        args.start, args.goal = _state(args.start), _state(args.goal)
    try:
        return int(args.run(args))
    except (InvalidInputError, InfeasibleError) as error:
        print(f"nonholo {args.command}: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
