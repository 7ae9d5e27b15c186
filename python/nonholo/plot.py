"""Figures (matplotlib). Nothing here computes: it draws what the core returned."""

from __future__ import annotations

import bisect
import itertools
import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from nonholo.files import output_file
from nonholo.maps import Map
from nonholo.nav import NavResult
from nonholo.sim import Metrics, SimResult
from nonholo.trajectory import Trajectory
from nonholo.value import ValueFunction

if TYPE_CHECKING:
    from matplotlib.collections import EllipseCollection

    from nonholo.robustness import Robustness
    from nonholo.runner import SweepResult
    from nonholo.scenario import Obstacle
    from nonholo.tune import TuneResult


def _pose_arrow(ax: Axes, pose: Sequence[float], color: str, label: str) -> None:
    x, y, theta = pose[0], pose[1], pose[2]
    ax.annotate(
        "", xy=(x + 0.5 * np.cos(theta), y + 0.5 * np.sin(theta)), xytext=(x, y),
        arrowprops={"arrowstyle": "->", "color": color, "lw": 2},
    )
    ax.plot([x], [y], "o", color=color, label=label)


def plot_time_scaling(
    references: dict[str, Trajectory],
    *,
    v_max: float,
    omega_max: float,
    a_max: float | None = None,
    omega_dot_max: float | None = None,
    driven: NDArray[np.float64] | None = None,
    samples: int = 1500,
) -> Figure:
    """The path (left: the references share it, so it is drawn once), and V, ω, a, ω̇ over
    time against their bounds, one line per reference.

    ``driven``: states (n, ≥2) of a run to draw on the path, e.g. the open-loop run.
    """
    fig = Figure(figsize=(13, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 3)
    ax_path = fig.add_subplot(grid[:, 0])
    rates = [fig.add_subplot(grid[i, j]) for i in range(2) for j in (1, 2)]
    first = next(iter(references.values()))
    s = first.sample(np.linspace(0.0, first.duration, samples))
    ax_path.plot(s.x, s.y, color="tab:blue", lw=1.5, label="path (every timing law's)")
    panels = [("v", v_max, "V", "m/s"), ("omega", omega_max, "ω", "rad/s"), ("a", a_max, "a", "m/s²"),
              ("omega_dot", omega_dot_max, "ω̇", "rad/s²")]
    for (name, reference), style in zip(references.items(), ["--", "-", ":", "-."], strict=False):
        s = reference.sample(np.linspace(0.0, reference.duration, samples))
        label = f"{name} (T = {reference.duration:.2f} s)"
        for ax, (field, _, _, _) in zip(rates, panels, strict=True):
            ax.plot(s.t, getattr(s, field), style, lw=1.2, label=label)
    if driven is not None:
        ax_path.plot(driven[:, 0], driven[:, 1], color="k", lw=0.8, ls=":", label="driven (open loop)")
    ends = first.sample([0.0, first.duration])
    _pose_arrow(ax_path, ends.pose[0], "tab:green", "start")
    _pose_arrow(ax_path, ends.pose[1], "tab:red", "goal")
    ax_path.set(xlabel="x [m]", ylabel="y [m]", title="path", aspect="equal")
    ax_path.legend(loc="best")
    for ax, (_, bound, symbol, unit) in zip(rates, panels, strict=True):
        if bound is not None and np.isfinite(bound):
            ax.axhline(bound, color="tab:red", lw=1, label=f"±{symbol}_max")
            ax.axhline(-bound, color="tab:red", lw=1)
        ax.set(xlabel="t [s]", ylabel=f"{symbol} [{unit}]")
        ax.grid(alpha=0.3)
    rates[0].legend(loc="best", fontsize="small")
    rates[0].set_title("speed, turn rate and their rates against the bounds")
    return fig


def plot_closed_loop(
    runs: dict[str, SimResult],
    *,
    v_max: float | None = None,
    omega_max: float | None = None,
) -> Figure:
    """Driven paths against the reference (left); position and heading errors and the applied
    commands over time (right), one line per run."""
    fig = Figure(figsize=(12, 8), layout="constrained")
    grid = fig.add_gridspec(3, 2)
    ax_path = fig.add_subplot(grid[:, 0])
    ax_e, ax_h, ax_u = (fig.add_subplot(grid[i, 1]) for i in range(3))
    first = next(iter(runs.values()))
    if first.reference is not None:
        ax_path.plot(first.reference.x, first.reference.y, "k--", lw=1, label="reference", zorder=3)
    for name, run in runs.items():
        ax_path.plot(run.states[:, 0], run.states[:, 1], lw=2, alpha=0.7, label=name)
        parked = [i for i, mode in enumerate(run.modes) if mode != "track"]
        if parked:
            for ax in (ax_e, ax_h, ax_u):
                ax.axvline(run.t[parked[0]], color="tab:gray", lw=0.8, ls="--")
            ax_path.plot(*run.states[parked[0], :2], "s", color="tab:gray", label=f"hand-over to parking, {name}")
        if run.reference is not None:
            ax_e.semilogy(run.t, np.maximum(run.position_error, 1e-6), lw=1, label=name)
            ax_h.semilogy(run.t, np.maximum(run.heading_error, 1e-6), lw=1, label=name)
        ax_u.plot(run.t, run.applied[:, 0], lw=1, label=f"V, {name}")
        ax_u.plot(run.t, run.applied[:, 1], lw=1, ls=":", label=f"ω, {name}")
    start, end = first.states[0], first.states[-1]
    _pose_arrow(ax_path, start[:3], "tab:green", "start")
    _pose_arrow(ax_path, end[:3], "tab:red", "end")
    ax_path.set(xlabel="x [m]", ylabel="y [m]", title="driven paths", aspect="equal", adjustable="datalim")
    ax_path.legend(loc="best", fontsize="small")
    ax_e.set(ylabel="position error [m]", title="tracking errors (to the final pose after the reference ends)")
    ax_h.set(ylabel="heading error [rad]")
    ax_u.set(xlabel="t [s]", ylabel="V [m/s], ω [rad/s]", title="applied commands")
    for bound in (v_max, omega_max):
        if bound is not None:
            ax_u.axhline(bound, color="tab:red", lw=0.8)
            ax_u.axhline(-bound, color="tab:red", lw=0.8)
    for ax in (ax_e, ax_h, ax_u):
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize="x-small")
    return fig


def _draw_map(ax: Axes, grid: Map, inflation: float = 0.0) -> None:
    """The map (white free, black occupied, grey unknown) with its origin's yaw; with
    ``inflation`` [m], the cells within it of an obstacle shaded light."""
    from matplotlib.transforms import Affine2D

    cells = grid.cells()
    shade = np.array([1.0, 0.15, 0.6])[cells]
    if inflation > 0:
        inflated = grid.grid.inflated(inflation).cells()
        shade = np.where((cells == 0) & (inflated != 0), 0.85, shade)
    x0, y0, yaw = grid.origin
    image = ax.imshow(shade, cmap="gray", vmin=0, vmax=1, origin="lower", extent=grid.extent(), interpolation="nearest")
    if yaw:
        image.set_transform(Affine2D().rotate_around(x0, y0, yaw) + ax.transData)
        corners = Affine2D().rotate_around(x0, y0, yaw).transform(
            [(e0, e1) for e0 in grid.extent()[:2] for e1 in grid.extent()[2:]])
        ax.set_xlim(corners[:, 0].min(), corners[:, 0].max())
        ax.set_ylim(corners[:, 1].min(), corners[:, 1].max())


def plot_navigation(result: NavResult, *, footprint_every: float = 2.0) -> Figure:
    """The map with its inflation shaded, the driven path with the robot's footprint every
    ``footprint_every`` [s], each plan above it (the first solid, the replans dashed), the
    obstacles that appeared and the goal; under it V and ω against their bounds, and the
    tracking error (where a reference is tracked) over time."""
    from matplotlib.patches import Circle

    s = result.scenario
    fig = Figure(figsize=(12, 9), layout="constrained")
    grid = fig.add_gridspec(2, 1, height_ratios=[3.2, 1])
    ax, ax_u = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    _draw_map(ax, result.final_map, s.robot.radius + s.margin)
    ax.plot([], [], "s", color="0.85", label=f"inflation ({s.robot.radius + s.margin:g} m)")
    ax.plot(result.states[:, 0], result.states[:, 1], color="tab:orange", lw=2.2, alpha=0.6, label="driven", zorder=2)
    stride = max(1, int(round(footprint_every / s.period)))
    for state in result.states[::stride]:
        ax.add_patch(Circle((state[0], state[1]), s.robot.radius, fill=False, color="tab:orange", lw=0.6, zorder=2))
        ax.plot([state[0], state[0] + s.robot.radius * np.cos(state[2])],
                [state[1], state[1] + s.robot.radius * np.sin(state[2])], color="tab:orange", lw=0.6, zorder=2)
    for k, plan in enumerate(result.plans):
        ref = plan.reference.sample(np.linspace(0, plan.reference.duration, 600))
        first = k == 0
        ax.plot(plan.grid_path[:, 0], plan.grid_path[:, 1], ":", color="tab:gray", lw=0.8, zorder=3,
                label="A* path" if first else None)
        replans = f"replans ({len(result.plans) - 1})" if k == 1 else None
        ax.plot(ref.x, ref.y, "-" if first else "--", color="tab:blue" if first else "tab:purple",
                lw=1.1, zorder=4, label="plan at t = 0" if first else replans)
    appeared = [o for o in s.obstacles if o.t <= result.t[-1]]
    if appeared:
        ax.add_collection(_discs(ax, appeared, facecolors="none", edgecolors="tab:red", linestyles="--", linewidths=1,
                                 zorder=5))
        ax.plot([], [], "o", mfc="none", mec="tab:red", label=f"obstacles ({len(appeared)})")
    for o in appeared[:ANNOTATED]:
        ax.annotate(f"appears at {o.t:g} s", (o.x, o.y + o.radius), color="tab:red", fontsize="small", ha="center",
                    va="bottom")
    _pose_arrow(ax, s.start, "tab:green", "start")
    _pose_arrow(ax, s.goal, "tab:red", "goal")
    m = result.summary
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal")
    ax.set_title(f"{s.map_name}: {result.status} at t = {m['time']:.1f} s, final error {100 * m['final_position_error']:.1f} cm, "
                 f"{m['final_heading_error']:.3f} rad, {result.metrics()['replans']} replan(s)\n"
                 f"tracker {s.controller}, timing {s.timing}, seed {s.seed}", fontsize="medium")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", borderaxespad=0)
    ax_u.plot(result.t, result.limited[:, 0], lw=1, label="V [m/s]")
    ax_u.plot(result.t, result.limited[:, 1], lw=1, label="ω [rad/s]")
    for bound, colour in [(s.robot.v_max, "tab:blue"), (s.robot.omega_max, "tab:orange")]:
        if np.isfinite(bound):
            ax_u.axhline(bound, color=colour, lw=0.6, ls=":")
            ax_u.axhline(-bound, color=colour, lw=0.6, ls=":")
    for plan in result.plans[1:]:
        ax_u.axvline(plan.t, color="tab:purple", lw=0.6, ls="--")
    ax_u.set(xlabel="t [s]", ylabel="command within the robot")
    ax_e = ax_u.twinx()
    ax_e.plot(result.t, 100 * result.errors[:, 0], color="tab:red", lw=0.9, label="tracking error [cm]")
    ax_e.set_ylabel("tracking error [cm] (while tracking)", color="tab:red")
    ax_e.set_ylim(bottom=0)
    if result.t[-1] > result.t[0]:
        ax_u.set_xlim(result.t[0], result.t[-1])
    ax_u.grid(alpha=0.3)
    lines = ax_u.get_legend_handles_labels()
    more = ax_e.get_legend_handles_labels()
    ax_u.legend(lines[0] + more[0], lines[1] + more[1], loc="upper left", bbox_to_anchor=(1.06, 1.0), fontsize="small",
                borderaxespad=0)
    return fig


ANNOTATED = 12
"""The most obstacles whose time of appearance a figure writes beside them."""


def _discs(ax: Axes, obstacles: Sequence[Obstacle] | Sequence[Sequence[float]], **style: object) -> EllipseCollection:
    """The obstacles (with x, y and radius, or (x, y, radius) [m]) as one collection of discs in
    data units (thousands draw in one call)."""
    from matplotlib.collections import EllipseCollection

    rows = np.array([tuple(o) if isinstance(o, Sequence) else (o.x, o.y, o.radius) for o in obstacles]).reshape(-1, 3)
    diameters = 2 * rows[:, 2]
    return EllipseCollection(diameters, diameters, np.zeros(len(rows)), units="xy", offsets=rows[:, :2],
                             offset_transform=ax.transData, **style)


def navigation_frames(result: NavResult, *, fps: int = 10, speed: float = 5.0) -> list[NDArray[np.uint8]]:
    """Frames (RGB, h × w × 3) of the run at ``speed``× real time: the map as it was at the
    start, each obstacle from when it appears, each plan from when it was made (the one in
    force dashed blue, earlier ones pale), the driven path and the robot. The still parts are
    drawn once and each frame draws only what moves on a copy of them."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    s = result.scenario
    fig = Figure(figsize=(8, 5.5), dpi=100, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    _draw_map(ax, s.map, s.robot.radius + s.margin)
    ax.set(aspect="equal", xlabel="x [m]", ylabel="y [m]")
    _pose_arrow(ax, s.goal, "tab:red", "goal")
    title = ax.set_title(" ", family="monospace")
    canvas.draw()  # the layout, once: the frames must not jitter
    fig.set_layout_engine("none")
    appearing = sorted((o for o in s.obstacles if o.t <= result.t[-1]), key=lambda o: o.t)
    times = [o.t for o in appearing]
    obstacles = _discs(ax, appearing, facecolors="tab:red", alpha=0.8, animated=True)
    ax.add_collection(obstacles)
    plans = []
    for plan in result.plans:
        ref = plan.reference.sample(np.linspace(0, plan.reference.duration, 300))
        plans.append(ax.add_line(Line2D(ref.x, ref.y, ls="--", lw=1, color="tab:blue", animated=True)))
    trail = ax.add_line(Line2D([], [], color="tab:orange", lw=1.5, animated=True))
    body = Circle((0, 0), s.robot.radius, color="tab:orange", alpha=0.8, animated=True)
    ax.add_patch(body)
    nose = ax.add_line(Line2D([], [], color="k", lw=1.5, animated=True))
    title.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    stride = max(1, int(round(speed / (fps * s.period))))
    frames = []
    for i in [*range(0, len(result.t), stride), len(result.t) - 1]:
        t = result.t[i]
        canvas.restore_region(background)
        shown = bisect.bisect_right(times, t)
        if shown:
            diameters = [2 * o.radius for o in appearing[:shown]]
            obstacles.set_offsets([(o.x, o.y) for o in appearing[:shown]])
            obstacles.set_widths(diameters)
            obstacles.set_heights(diameters)
            obstacles.set_angles(np.zeros(shown))
            ax.draw_artist(obstacles)
        made = [k for k, plan in enumerate(result.plans) if plan.t <= t]
        for k in made:
            plans[k].set(color="tab:blue" if k == made[-1] else "#a5d8ff", alpha=1.0)
            ax.draw_artist(plans[k])
        x, y, theta = result.states[i, :3]
        trail.set_data(result.states[: i + 1, 0], result.states[: i + 1, 1])
        body.center = (x, y)
        nose.set_data([x, x + 1.5 * s.robot.radius * np.cos(theta)], [y, y + 1.5 * s.robot.radius * np.sin(theta)])
        title.set_text(f"t = {t:6.1f} s   {result.modes[i]:<6}   plans {len(made):>2}")
        for artist in (trail, body, nose, title):
            ax.draw_artist(artist)
        frames.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    return frames


def animate_navigation(result: NavResult, path: str, *, fps: int = 10, speed: float = 5.0) -> list[str]:
    """Writes the run's frames (:func:`navigation_frames`) as a GIF to ``path``, and beside it
    as MP4 (H.264) where ffmpeg is on the PATH; returns the files written."""
    import shutil
    import subprocess

    from PIL import Image

    path = str(output_file(path))
    frames = navigation_frames(result, fps=fps, speed=speed)
    # One palette for every frame, from the first and the last (all colours appear by then).
    palette = Image.fromarray(np.concatenate([frames[0], frames[-1]])).quantize(colors=64, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    written = [path]
    if shutil.which("ffmpeg"):
        mp4 = str(Path(path).with_suffix(".mp4"))
        h, w = frames[0].shape[:2]
        subprocess.run(["ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
                        "-r", str(fps), "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", mp4],
                       input=b"".join(f.tobytes() for f in frames), check=True)
        written.append(mp4)
    return written


def plot_comparison(metrics: dict[tuple[str, str], Metrics], *, title: str) -> Figure:
    """Every tracker on every reference (``metrics`` by (reference, tracker)): grouped bars of
    the RMS and the largest position error, the final error and the saturated fraction."""
    references = list(dict.fromkeys(r for r, _ in metrics))
    trackers = list(dict.fromkeys(t for _, t in metrics))
    figure = Figure(figsize=(12, 7), layout="constrained")
    axes = figure.subplots(2, 2, sharex=True)
    panels = [(axes[0, 0], "rms_position_error", "RMS position error [m]", True),
              (axes[0, 1], "max_position_error", "largest position error [m]", True),
              (axes[1, 0], "final_position_error", "final position error [m]", True),
              (axes[1, 1], "saturated_fraction", "periods saturated (fraction)", False)]
    width = 0.8 / len(trackers)
    x = np.arange(len(references))
    for ax, name, label, log in panels:
        for k, tracker in enumerate(trackers):
            values = [getattr(metrics[(r, tracker)], name) for r in references]
            ax.bar(x + (k - (len(trackers) - 1) / 2) * width, values, width, label=tracker, color=f"C{k}")
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, axis="y")
    for ax in axes[1]:
        ax.set_xticks(x, references, rotation=20, ha="right")
    axes[0, 0].legend(fontsize=8, ncols=len(trackers), loc="lower left", bbox_to_anchor=(0.0, 1.02))
    figure.suptitle(title)
    return figure


def plot_robustness(result: Robustness) -> Figure:
    """The robustness matrix: per tracker, its basin of attraction (the fraction of runs that
    converged, over the lateral offset and the heading turned, at the highest noise level, all
    references together), and the fraction converged against the noise level."""
    cells = result.cells
    trackers = list(dict.fromkeys(c.tracker for c in cells))
    laterals = sorted({c.lateral for c in cells})
    headings = sorted({c.heading for c in cells})
    noises = list(dict.fromkeys(c.noise for c in cells))
    columns = (len(trackers) + 1 + 1) // 2
    figure = Figure(figsize=(3.6 * columns + 1.0, 7.4), layout="constrained")
    axes = figure.subplots(2, columns, squeeze=False).ravel()
    image = None
    for ax, tracker in zip(axes, trackers, strict=False):
        rate = np.array([[result.converged(tracker, lateral=a, heading=h, noise=noises[-1]) for h in headings]
                         for a in laterals])
        image = ax.imshow(rate, origin="lower", aspect="auto", cmap="RdYlGn", vmin=0, vmax=1)
        ax.set_xticks(range(len(headings)), [f"{h:g}" for h in headings], fontsize=8)
        ax.set_yticks(range(len(laterals)), [f"{a:g}" for a in laterals], fontsize=8)
        ax.set_xlabel("heading turned [°]")
        ax.set_ylabel("lateral offset [m]")
        ax.set_title(f"{tracker}: {100 * result.converged(tracker, noise=noises[-1]):.0f} % converged", fontsize=10)
    assert image is not None
    curves = axes[len(trackers)]
    levels = np.arange(len(noises))
    for k, tracker in enumerate(trackers):
        curves.plot(levels, [result.converged(tracker, noise=n) for n in noises], "o-", color=f"C{k}", label=tracker)
    curves.set_xticks(levels, [f"({n[0]:g}, {n[1]:g})" for n in noises], fontsize=8)
    curves.set_xlabel("input noise (σ_V [m/s], σ_ω [rad/s])")
    curves.set_ylabel("fraction converged")
    curves.set_ylim(0, 1.05)
    curves.grid(alpha=0.3)
    curves.legend(fontsize=7)
    for ax in axes[len(trackers) + 1:]:
        ax.set_visible(False)
    figure.colorbar(image, ax=list(axes[: len(trackers)]), label="fraction converged", shrink=0.6)
    runs = sum(c.runs for c in cells)
    figure.suptitle(f"robustness: {runs} runs; converged = within {result.tube:g} m after {result.settle:g} s, then "
                    f"parked within ({result.tolerance[0]:g} m, {result.tolerance[1]:g} rad); basins at noise "
                    f"{noises[-1]}", fontsize=10)
    return figure


def plot_sweep(result: SweepResult) -> Figure:
    """A sweep against its last varied field (numbers about evenly spaced on a numeric axis,
    other values side by side, labelled), one colour per combination of the other varied
    fields: the success rate with its 95 % Wilson interval, and the distributions of the final
    error, the RMS tracking error and the time to goal (boxes: quartiles; whiskers: 5–95 %)."""
    sweep, summary = result.sweep, result.summary
    keys = list(sweep.vary)
    along = sweep.vary[keys[-1]] if keys else [None]
    groups = [dict(zip(keys[:-1], values, strict=True)) for values in itertools.product(*(sweep.vary[k] for k in keys[:-1]))]
    numeric = bool(keys) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in along)
    if numeric and len(along) > 2:  # a numeric axis only where it does not crowd some settings
        gaps = np.diff(np.array(along, dtype=float))
        numeric = bool(np.all(gaps > 0) and gaps.max() <= 3 * gaps.min())
    x = np.array(along, dtype=float) if numeric else np.arange(len(along), dtype=float)
    spacing = float(np.min(np.diff(np.sort(x)))) if len(x) > 1 else 1.0
    width = 0.8 * spacing / len(groups)
    offsets = [(g - (len(groups) - 1) / 2) * width for g in range(len(groups))]
    figure = Figure(figsize=(12, 8.5), layout="constrained")
    axes = figure.subplots(2, 2)
    ax = axes[0, 0]
    for g, (group, offset) in enumerate(zip(groups, offsets, strict=True)):
        rows = summary[g * len(along):(g + 1) * len(along)]
        rate = np.array([row["success_rate"] for row in rows])
        below = rate - np.array([row["success_low"] for row in rows])
        above = np.array([row["success_high"] for row in rows]) - rate
        label = ", ".join(f"{k} = {json.dumps(v)}" for k, v in group.items()) or None
        ax.errorbar(x + offset, rate, yerr=[below, above], fmt="o-", capsize=3, color=f"C{g}", label=label)
    ax.set_ylim(-0.03, 1.03)
    ax.set_ylabel("success rate (95 % interval)")
    ax.set_title("parked within tolerance" + (", no collision, in time" if sweep.kind == "navigate" else ""), fontsize=10)
    if len(groups) > 1:
        ax.legend(fontsize=8, loc="lower left")
    panels = [(axes[0, 1], "final_position_error", "final position error [m]", True),
              (axes[1, 0], "rms_tracking_error", "RMS tracking error [m]", True),
              (axes[1, 1], "time_to_goal", "time to goal [s] (runs that succeeded)", False)]
    for ax, outcome, label, log in panels:
        positive = True
        for g, offset in enumerate(offsets):
            values = [np.array([r[outcome] for r in result.runs
                                if r["setting"] == g * len(along) + j and np.isfinite(r[outcome])]) for j in range(len(along))]
            shown = [j for j, v in enumerate(values) if len(v)]
            if shown:
                colour = f"C{g}"
                ax.boxplot([values[j] for j in shown], positions=x[shown] + offset, widths=0.85 * width, whis=(5, 95),
                           manage_ticks=False, boxprops={"color": colour}, whiskerprops={"color": colour},
                           capprops={"color": colour}, medianprops={"color": colour, "lw": 2},
                           flierprops={"markersize": 2, "markeredgecolor": colour})
            positive &= all(np.all(values[j] > 0) for j in shown)
        if log and positive:
            ax.set_yscale("log")
        ax.set_ylabel(label)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.set_xlabel(keys[-1] if keys else "")
        if not numeric:
            ax.set_xticks(x, [json.dumps(v) for v in along] if keys else ["the case"], fontsize=8)
        ax.set_xlim(x.min() - 0.6 * spacing, x.max() + 0.6 * spacing)
    figure.suptitle(f"sweep {sweep.source}: {len(summary)} settings × {sweep.runs} runs "
                    f"(seeds {sweep.first_seed}–{sweep.first_seed + sweep.runs - 1}), "
                    f"{'navigation' if sweep.kind == 'navigate' else 'tracking then parking'}")
    return figure


def plot_tuning(result: TuneResult) -> Figure:
    """A tuning: the training cost of each trial and the best so far, and the held-out runs'
    cost, RMS tracking error and final error with the defaults and with the tuned gains."""
    figure = Figure(figsize=(13, 4.2), layout="constrained")
    axes = figure.subplots(1, 4)
    costs = np.array(result.trial_costs)
    ax = axes[0]
    ax.plot(np.arange(1, len(costs) + 1), costs, ".", color="0.5", label="trial")
    ax.plot(np.arange(1, len(costs) + 1), np.minimum.accumulate(costs), "-", color="C3", label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("training cost")
    ax.legend(fontsize=8)
    held = [("cost", result.default_costs, result.tuned_costs),
            ("RMS tracking error [m]", [o["rms_tracking_error"] for o in result.default_outcomes],
             [o["rms_tracking_error"] for o in result.tuned_outcomes]),
            ("final position error [m]", [o["final_position_error"] for o in result.default_outcomes],
             [o["final_position_error"] for o in result.tuned_outcomes])]
    success = [np.mean([o["success"] for o in outcomes]) for outcomes in (result.default_outcomes, result.tuned_outcomes)]
    labels = [f"defaults\n({100 * success[0]:.0f} % parked)", f"tuned\n({100 * success[1]:.0f} % parked)"]
    for ax, (name, default, tuned) in zip(axes[1:], held, strict=True):
        ax.boxplot([default, tuned], whis=(5, 95), widths=0.5, flierprops={"markersize": 2})
        ax.set_xticks([1, 2], labels, fontsize=8)
        ax.set_ylabel(f"held-out {name}")
        if min(min(default), min(tuned)) > 0:
            ax.set_yscale("log")
    for ax in axes:
        ax.grid(alpha=0.3)
    t = result.tuning
    figure.suptitle(f"tuning {t.kind} ({' and '.join(t.groups)} gains) on {t.source}: {t.trials} trials on "
                    f"{t.train_seeds} seeds × {len(t.offsets)} offsets; held out: {t.test_seeds} seeds × "
                    f"{len(t.offsets)} offsets, mean cost {result.default_cost:.3g} → {result.tuned_cost:.3g}", fontsize=10)
    return figure


def plot_value(tube: ValueFunction, time: ValueFunction | None = None, *, runs: Sequence[SimResult] = (),
               target: Sequence[Sequence[float]] = (), obstacles: Sequence[Sequence[float]] = (),
               area: Map | None = None, headings: int = 4) -> Figure:
    """A value over (x, y, θ): ``headings`` θ-slices of ``tube`` with its zero level set (the
    set's edge); the zero level sets of every other slice stacked in 3-D over θ (the
    isosurface, as contours); and, with ``time``, the minimum time at the heading of the first
    run with ``runs`` (the value controller's paths) over it. ``target`` and ``obstacles`` are
    discs (x, y, radius) [m], ``area`` a map drawn under the slices."""
    grid = tube.grid
    x, y, thetas = (np.asarray(grid.coordinates(axis)) for axis in range(3))
    extent = (x[0], x[-1], y[0], y[-1])
    figure = Figure(figsize=(4 * headings, 8.6), layout="constrained")
    rows = figure.add_gridspec(2, headings)
    scale = float(np.abs(tube.values).max()) or 1.0
    image, top = None, []
    for column, k in enumerate(np.linspace(0, len(thetas), headings, endpoint=False).astype(int)):
        ax = figure.add_subplot(rows[0, column])
        top.append(ax)
        if area is not None:
            _draw_map(ax, area)
        image = ax.imshow(tube.values[:, :, k].T, origin="lower", extent=extent, cmap="RdBu", vmin=-scale, vmax=scale,
                          alpha=0.85)
        ax.contour(x, y, tube.values[:, :, k].T, levels=[0.0], colors="k", linewidths=1.5)
        _regions(ax, target, obstacles)
        # The slice's heading, drawn in its upper left corner.
        corner = (x[0] + 0.12 * (x[-1] - x[0]), y[-1] - 0.12 * (y[-1] - y[0]))
        ax.annotate("", xy=(corner[0] + 0.08 * (x[-1] - x[0]) * np.cos(thetas[k]),
                            corner[1] + 0.08 * (x[-1] - x[0]) * np.sin(thetas[k])),
                    xytext=corner, arrowprops={"arrowstyle": "->", "lw": 2})
        ax.set_title(f"θ = {np.degrees(thetas[k]):.0f}°")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
    inside = {"reach": "≤ 0: reaches the target", "avoid": "> 0: keeps off", "minimum_time": "[s]"}[tube.meaning]
    assert image is not None
    figure.colorbar(image, ax=top, label=f"{tube.meaning} value ({inside})", shrink=0.8)
    stacked = figure.add_subplot(rows[1, : headings // 2], projection="3d")
    for k in range(0, len(thetas), 2):
        if tube.values[:, :, k].min() < 0 < tube.values[:, :, k].max():
            stacked.contour(x, y, tube.values[:, :, k].T, levels=[0.0], offset=thetas[k], zdir="z",
                            colors=[_heading_colour(k / len(thetas))], linewidths=1)
    stacked.set_zlim(thetas[0], thetas[-1])
    stacked.set_xlim(x[0], x[-1])
    stacked.set_ylim(y[0], y[-1])
    stacked.set_xlabel("x [m]")
    stacked.set_ylabel("y [m]")
    stacked.set_zlabel("θ [rad]")
    stacked.set_title(f"the set's edge over θ (horizon {tube.report.horizon:g} s, {100 * tube.fraction():.1f} % of the grid)")
    if time is not None:
        ax = figure.add_subplot(rows[1, headings // 2:])
        heading = runs[0].states[0, 2] if runs else 0.0
        k = int(np.argmin(np.abs(np.angle(np.exp(1j * (thetas - heading))))))
        finite = np.where(np.isfinite(time.values[:, :, k]), time.values[:, :, k], np.nan)
        # Up to the 90th percentile: the long times along the box's edge would wash out the rest.
        levels = np.linspace(0.0, float(np.ceil(np.nanpercentile(finite, 90))), 21)
        shown = ax.contourf(x, y, finite.T, levels=levels, cmap="viridis", extend="max")
        ax.contour(x, y, finite.T, levels=levels[::2], colors="w", linewidths=0.5)
        figure.colorbar(shown, ax=ax, label="minimum time [s]")
        _regions(ax, target, obstacles)
        for run in runs:
            ax.plot(run.states[:, 0], run.states[:, 1], "-", color="tab:orange", lw=1.5)
            _pose_arrow(ax, list(run.states[0, :3]), "tab:orange", "")
        ax.set_title(f"minimum time at θ = {np.degrees(thetas[k]):.0f}° and the value controller's runs")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
        ax.set_xlim(x[0], x[-1])
        ax.set_ylim(y[0], y[-1])
    return figure


def _heading_colour(fraction: float) -> tuple[float, float, float, float]:
    """A colour along the heading's circle (twilight), for ``fraction`` of the turn."""
    from matplotlib import colormaps

    return colormaps["twilight"](fraction)


def _regions(ax: Axes, target: Sequence[Sequence[float]], obstacles: Sequence[Sequence[float]]) -> None:
    """The target discs (green outline) and the obstacle discs (grey)."""
    if len(target):
        ax.add_collection(_discs(ax, target, facecolors="none", edgecolors="tab:green", linewidths=2))
    if len(obstacles):
        ax.add_collection(_discs(ax, obstacles, facecolors="0.4", edgecolors="k", linewidths=1))
