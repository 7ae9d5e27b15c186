"""Regenerates the figures in docs/figures/ from the commands that write them.

    python docs/figures.py            # needs the package installed; viewer.png needs chromium

Each figure is what a user gets from the command beside it, at the size it is written.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

from nonholo.cli import main

ROOT = Path(__file__).resolve().parents[1]
FIGURES = {
    "run.png": (["run"], "run.png"),
    "demo.png": (["demo"], "demo.png"),
    "tracking.png": (["demo"], "tracking.png"),
    "compare.png": (["compare"], "compare.png"),
    "robust.png": (["compare", "--robust"], "robust.png"),
    "sweep.png": (["sweep", "examples/08_trackers.sweep.toml", "--quiet"], "sweep.png"),
    "tune.png": (["tune", "examples/10_tune_flatness.tune.toml", "--quiet"], "tune.png"),
    "value.png": (["value", "--quiet"], "value.png"),
}
"""Each figure: the command that writes it (run from the repository's root, whose relative paths
the figures' titles show), and the file it writes in its --out folder."""


def make(out: Path) -> dict[str, Path]:
    """Runs each command into a folder of its own under ``out``; returns the figures by name."""
    made = {}
    for name, (command, written) in FIGURES.items():
        folder = out / command[0]
        if not (folder / written).exists():
            assert main([*command, "--out", str(folder)]) == 0, command
        made[name] = folder / written
    return made


def viewer_screenshot(out: Path, path: Path, index: int = 900) -> Path | None:
    """A screenshot of the run viewer of the default run at period ``index``, taken in headless
    Chromium (None without it)."""
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        return None
    from playwright.sync_api import sync_playwright

    assert main(["run", "--html", "--out", str(out / "viewer")]) == 0
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1000, "height": 1000})
        page.goto((out / "viewer" / "run.html").as_uri())
        page.evaluate(f"window.viewer.setIndex({index})")
        page.screenshot(path=str(path), full_page=True)
        browser.close()
    return path


if __name__ == "__main__":
    os.chdir(ROOT)
    target = ROOT / "docs" / "figures"
    with tempfile.TemporaryDirectory() as scratch:
        for name, made in make(Path(scratch)).items():
            shutil.copyfile(made, target / name)
            print(f"wrote {target / name}")
        if viewer_screenshot(Path(scratch), target / "viewer.png") is None:
            print("no chromium: viewer.png left as it is", file=sys.stderr)
