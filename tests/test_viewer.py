"""The run viewer in a real headless Chromium: no console errors, the slider moves the robot to
the run's pose at that time (read off the drawn pixels), and the page is not blank."""

import dataclasses
import io
import math
import shutil

import numpy as np
import pytest
from nonholo.nav import navigate
from nonholo.scenario import default_scenario
from nonholo.viewer import write_viewer

sync_api = pytest.importorskip("playwright.sync_api")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium (Debian's package) on this machine")


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield chromium
        chromium.close()


def opened(browser, result, folder):
    """The viewer page of ``result`` in headless Chromium, and the list of console errors it logs."""
    path = write_viewer(result, folder / "run.html")
    page = browser.new_page(viewport={"width": 1000, "height": 1000})
    errors = []
    page.on("console", lambda message: errors.append(message.text) if message.type == "error" else None)
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.goto(path.as_uri())
    page.wait_for_function("window.viewer !== undefined")
    return page, errors


@pytest.fixture(scope="module")
def page(browser, tmp_path_factory):
    result = navigate(default_scenario())
    page, errors = opened(browser, result, tmp_path_factory.mktemp("viewer"))
    return page, result, errors


def slide(page, k):
    page.evaluate(f"s => {{ s.value = '{k}'; s.dispatchEvent(new Event('input')); }}",
                  page.locator("#slider").element_handle())


def pixel(page, x, y):
    return page.evaluate(f"Array.from(document.getElementById('map').getContext('2d')"
                         f".getImageData({round(x)}, {round(y)}, 1, 1).data.slice(0, 3))")


def robot_is_drawn_at(page, result, k):
    """The pixel half a radius beside the robot's centre (off its heading line) has the robot's colour."""
    transform, colour = page.evaluate("window.viewer.transform"), page.evaluate("window.viewer.robot")
    x, y, theta = result.states[k, :3]
    side = 0.5 * result.scenario.robot.radius
    wx, wy = x - side * math.sin(theta), y + side * math.cos(theta)
    u, v = transform["ox"] + transform["scale"] * wx, transform["oy"] - transform["scale"] * wy
    return np.abs(np.array(pixel(page, u, v)) - colour).max() <= 2


def test_the_page_loads_without_console_errors(page):
    page, result, errors = page
    assert errors == []
    assert page.locator("#slider").get_attribute("max") == str(len(result.t) - 1)
    assert "office" in page.locator("#title").inner_text()
    assert "QP" not in page.locator("#legend").inner_text(), "a run without a QP has no QP entry"


def test_the_slider_moves_the_robot_to_the_run_at_that_time(page):
    page, result, errors = page
    n = len(result.t)
    for k in (0, n // 3, 2 * n // 3):
        slide(page, k)
        assert page.evaluate("window.viewer.index()") == k
        assert robot_is_drawn_at(page, result, k)
        assert not robot_is_drawn_at(page, result, (k + n // 2) % n), "the robot is drawn once, where it is"
        assert f"t = {result.t[k]:.2f} s" in page.locator("#readout").inner_text()
    page.locator("#slider").focus()
    page.keyboard.press("End")
    assert page.evaluate("window.viewer.index()") == n - 1 and robot_is_drawn_at(page, result, n - 1)
    assert errors == []


def test_the_screenshot_is_not_blank(page):
    page, result, _ = page
    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(page.screenshot(full_page=True))).convert("RGB"), dtype=float)
    assert image.shape[0] > 800 and image.std() > 20
    orange = np.all(np.abs(image - [232, 89, 12]) < 10, axis=-1)
    assert orange.sum() > 200, "the driven path and the robot are drawn"


def test_the_readout_gives_the_mpcs_qp_status_at_the_sliders_time(browser, tmp_path):
    capped = dataclasses.replace(default_scenario(), controller="mpc", gains={"max_iterations": 10}, max_time=4.0)
    result = navigate(capped)
    status = np.array(result.solver_status)
    failed, solved = np.flatnonzero(result.solver_failed), np.flatnonzero(~result.solver_failed & (status != ""))
    assert len(failed) and len(solved), "a capped MPC fails some ticks and solves others"
    page, errors = opened(browser, result, tmp_path)
    assert "QP was not solved" in page.locator("#legend").inner_text()
    for k in (int(failed[0]), int(solved[0]), 0):
        slide(page, k)
        readout = page.locator("#readout").inner_text()
        if status[k]:
            assert f"QP {status[k]} ({result.solver_iterations[k]} iterations)" in readout
        else:
            assert "QP" not in readout
    assert errors == []
