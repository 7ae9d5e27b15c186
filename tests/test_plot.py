"""Figures draw what happened: a rotated map origin is drawn rotated, the inflation shaded, one
legend entry for the replans."""

import numpy as np
import pytest
from matplotlib.figure import Figure
from nonholo import _core
from nonholo.maps import Map
from nonholo.plot import _draw_map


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
    map_axes, command_axes = fig.axes
    labels = [t.get_text() for t in map_axes.get_legend().get_texts()]
    assert labels.count("plan at t = 0") == 1 and labels.count(f"replans ({len(result.plans) - 1})") == 1
    assert not any(label.startswith("plan 1") for label in labels)
    assert "\n" in map_axes.get_title(), "the title is on two lines, not cut off"
    assert {t.get_text() for t in command_axes.get_legend().get_texts()} == {"V [m/s]", "ω [rad/s]"}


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
