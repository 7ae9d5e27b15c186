"""Figures draw what happened: a rotated map origin is drawn rotated, the inflation shaded, one
legend entry for the replans."""

import json
import os

import numpy as np
import pytest
from matplotlib.figure import Figure
from nonholo import _core
from nonholo.maps import Map
from nonholo.plot import _draw_map, plot_sweep
from nonholo.runner import run_sweep
from nonholo.sweep import parse_sweep
from PIL import Image


def test_a_rotated_origin_is_drawn_rotated_and_the_inflation_shaded():
    cells = np.zeros((40, 60), dtype=np.uint8)
    cells[10:20, 10:30] = 1
    grid = Map(grid=_core.OccupancyGrid(cells, resolution=0.1, origin=[1.0, 2.0, 0.5]), source="synthetic")
    ax = Figure().add_subplot()
    _draw_map(ax, grid, inflation=0.2)
    image = ax.images[0]
    x0, _, y0, _ = grid.extent()
    unrotated = (x0 + 20.5 * 0.1, y0 + 15.5 * 0.1)  # cell (20, 15) in the image's own frame
    drawn = (image.get_transform() - ax.transData).transform([unrotated])[0]
    assert drawn == pytest.approx(grid.grid.centre_of(20, 15), abs=1e-12)
    shade = image.get_array()
    assert shade[15, 20] == pytest.approx(0.15) and shade[15, 8] == pytest.approx(0.85) and shade[30, 45] == 1.0


def test_the_navigation_figure_has_one_legend_entry_for_all_replans():
    from nonholo.nav import navigate
    from nonholo.plot import plot_navigation
    from nonholo.scenario import default_scenario

    result = navigate(default_scenario())
    assert len(result.plans) >= 2
    fig = plot_navigation(result)
    map_axes, command_axes, error_axes = fig.axes
    labels = [t.get_text() for t in map_axes.get_legend().get_texts()]
    assert labels.count("plan at t = 0") == 1 and labels.count(f"replans ({len(result.plans) - 1})") == 1
    assert not any(label.startswith("plan 1") for label in labels)
    assert "\n" in map_axes.get_title(), "the title is on two lines, not cut off"
    assert {t.get_text() for t in command_axes.get_legend().get_texts()} == {"V [m/s]", "ω [rad/s]", "tracking error [cm]"}
    assert error_axes.get_ylabel().startswith("tracking error [cm]")


def test_a_straight_run_is_not_drawn_as_a_strip():
    import nonholo as nh
    from nonholo.plot import plot_closed_loop

    line = nh.line((0, 0, 0), length=10.0, speed=0.5)
    run = nh.simulate(nh.KanayamaTracker(line), reference=line, initial=(0.0, 0.05, 0.0, 0.5))
    fig = plot_closed_loop({"kanayama": run})
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()  # the equal aspect widens the limits when the figure is drawn
    ax = fig.axes[0]
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert (y1 - y0) > 0.5 * (x1 - x0), ((x0, x1), (y0, y1))


def reddish(frame):
    r, g, b = (frame[..., i].astype(int) for i in range(3))
    return int(np.sum((r > 180) & (g < 120) & (b < 120)))


def test_the_animation_draws_obstacles_from_when_they_appear_plans_and_a_steady_frame(tmp_path):
    from nonholo.nav import navigate
    from nonholo.plot import animate_navigation, navigation_frames
    from nonholo.scenario import default_scenario
    from PIL import Image

    result = navigate(default_scenario())
    appears = result.scenario.obstacles[0].t
    fps, speed = 10, 5.0
    frames = navigation_frames(result, fps=fps, speed=speed)
    times = [*result.t[::round(speed / (fps * result.scenario.period))], result.t[-1]]
    assert len(frames) == len(times) and {f.shape for f in frames} == {frames[0].shape}
    before = [f for f, t in zip(frames, times, strict=True) if t < appears]
    after = [f for f, t in zip(frames, times, strict=True) if t >= appears]
    assert max(map(reddish, before)) + 300 < min(map(reddish, after)), "the box is drawn from when it appears"
    blue = np.all(np.abs(frames[0].astype(int) - [31, 119, 180]) < 30, axis=-1)
    assert blue.sum() > 100, "the first plan is drawn from the start"
    # The still parts do not move: the axis labels under the map are the same in every frame.
    assert all(np.array_equal(f[-40:], frames[0][-40:]) for f in frames)
    written = animate_navigation(result, str(tmp_path / "run.gif"))
    assert written[0] == str(tmp_path / "run.gif")
    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames == len(frames) and gif.size == frames[0].shape[1::-1]


def test_the_animation_is_also_an_mp4_where_ffmpeg_is_installed(tmp_path, monkeypatch):
    """With an ffmpeg on the PATH (here the static one of imageio-ffmpeg), the frames are also an
    H.264 MP4 of the same number of frames and size."""
    import subprocess

    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    from nonholo.nav import navigate
    from nonholo.plot import animate_navigation
    from nonholo.scenario import default_scenario

    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "ffmpeg").symlink_to(imageio_ffmpeg.get_ffmpeg_exe())
    monkeypatch.setenv("PATH", f"{bin_dir}:{os.environ['PATH']}")
    result = navigate(default_scenario())
    gif, mp4 = animate_navigation(result, str(tmp_path / "run.gif"))
    assert mp4 == str(tmp_path / "run.mp4")
    probe = subprocess.run([str(bin_dir / "ffmpeg"), "-i", mp4, "-map", "0:v", "-c", "copy", "-f", "null", "-"],
                           capture_output=True, text=True)
    frames = int(probe.stderr.rsplit("frame=", 1)[1].split()[0])
    with Image.open(gif) as animation:
        assert frames == animation.n_frames
    assert "h264" in probe.stderr and "800x550" in probe.stderr


@pytest.mark.parametrize(("values", "numeric"), [([0.5, 1.0, 1.5, 2.0], True), ([3, 5, 6, 7, 8, 100], False),
                                                 ([2.0, 0.5, 1.0], False), ([1, 2], True)])
def test_a_sweep_is_drawn_on_a_numeric_axis_only_where_its_values_are_about_evenly_spaced(values, numeric, tmp_path):
    text = f"""runs = 1
[case]
reference = "straight"
park_time = 1.0
[case.controller]
kind = "kanayama"
[vary]
"controller.kx" = {values}
"""
    ax = plot_sweep(run_sweep(parse_sweep(text, source="t"), tmp_path, progress=False)).axes[0]
    rates = [line.get_xdata() for line in ax.get_lines() if len(line.get_xdata()) == len(values)][0]
    assert list(rates) == pytest.approx(values if numeric else list(range(len(values))))
    labels = [label.get_text() for label in ax.get_xticklabels()]
    assert (labels == [json.dumps(v) for v in values]) != numeric


def test_thousands_of_obstacles_are_drawn_as_one_collection_and_only_those_that_appeared():
    """10⁴ obstacles once took minutes to draw (a patch and a label each): the figure draws the
    ones that appeared before the run ended as one collection of discs, with their centres and
    radii, and labels at most ANNOTATED of them; the frames show the same discs."""
    import dataclasses

    from matplotlib.collections import EllipseCollection
    from nonholo.nav import navigate
    from nonholo.plot import ANNOTATED, navigation_frames, plot_navigation
    from nonholo.scenario import Obstacle, default_scenario

    rng = np.random.default_rng(3)
    corner = [Obstacle(t=0.0, x=float(x), y=float(y), radius=0.02) for x, y in rng.uniform([14.6, 0.3], [15.4, 0.7], (300, 2))]
    later = [Obstacle(t=1e6, x=float(x), y=float(y), radius=0.05) for x, y in rng.uniform([1, 1], [14, 8], (9700, 2))]
    result = navigate(dataclasses.replace(default_scenario(), obstacles=tuple(corner + later)))
    fig = plot_navigation(result)
    ax = fig.axes[0]
    discs = [c for c in ax.collections if isinstance(c, EllipseCollection)]
    assert len(discs) == 1 and np.array_equal(discs[0].get_offsets(), [(o.x, o.y) for o in corner])
    assert sum(t.get_text().startswith("appears at") for t in ax.texts) == ANNOTATED
    assert "obstacles (300)" in [t.get_text() for t in ax.get_legend().get_texts()]
    frames = navigation_frames(result, fps=1, speed=20.0)
    assert len(frames) >= 2 and reddish(frames[0][300:, 700:]) > 0
