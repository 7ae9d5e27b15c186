"""A navigation run as one self-contained HTML file (``nonholo run --html``): the map with its
inflation, each plan from when it was made, obstacles from when they appear, the driven path
and the robot's footprint under a time slider (and play), and V, ω, the tracking error and
the mode over time (with the ticks where the MPC's QP was not solved), linked to the slider; the
readout gives the QP's status at the slider's time. The run is embedded as JSON; the page's
JavaScript is the hand-written ``viewer.html`` beside this module: no server, no network."""

from __future__ import annotations

import base64
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from nonholo.files import output_file
from nonholo.nav import NavResult

SPEED = 5.0
"""Play speed: simulated seconds per second."""


def _numbers(values: Any) -> list[float | None]:
    """Floats rounded to 1e-6 (a micrometre, a microradian), None for NaN."""
    return [round(v, 6) if math.isfinite(v) else None for v in np.asarray(values, dtype=float).tolist()]


def viewer_data(result: NavResult) -> dict[str, Any]:
    """What the page draws, as JSON-ready values."""
    s = result.scenario
    cells = s.map.cells().astype(np.uint8)
    inflated = s.map.grid.inflated(s.robot.radius + s.margin).cells()
    codes = np.where((cells == 0) & (inflated != 0), 3, cells).astype(np.uint8)  # 3: within the inflation
    plans = []
    for plan in result.plans:
        samples = plan.samples()
        plans.append({"t": plan.t, "reason": plan.reason, "x": _numbers(samples.x), "y": _numbers(samples.y)})
    return {
        "title": f"{s.source}: map '{s.map_name}', tracker {s.controller}, timing {s.timing}, seed {s.seed} — "
                 f"{result.status} at t = {result.t[-1]:.2f} s, {len(result.plans) - 1} replans",
        "map": {"width": int(cells.shape[1]), "height": int(cells.shape[0]), "resolution": s.map.resolution,
                "origin": list(s.map.origin), "cells": base64.b64encode(codes.tobytes()).decode("ascii")},
        "inflation": s.robot.radius + s.margin,
        "obstacles": [{"t": o.t, "x": o.x, "y": o.y, "radius": o.radius} for o in s.obstacles],
        "goal": list(s.goal),
        "radius": s.robot.radius,
        "bounds": {"v_max": s.robot.v_max if math.isfinite(s.robot.v_max) else None,
                   "omega_max": s.robot.omega_max if math.isfinite(s.robot.omega_max) else None},
        "speed": SPEED,
        "plans": plans,
        "run": {"t": _numbers(result.t), "x": _numbers(result.states[:, 0]), "y": _numbers(result.states[:, 1]),
                "theta": _numbers(result.states[:, 2]), "v": _numbers(result.states[:, 3]),
                "omega": _numbers(result.applied[:, 1]), "error": _numbers(result.errors[:, 0]), "mode": list(result.modes),
                "solver": [f"{status} ({iterations} iterations)" if status else ""
                           for status, iterations in zip(result.solver_status, result.solver_iterations.tolist(),
                                                         strict=True)],
                "solver_failed": result.solver_failed.tolist()},
    }


def write_viewer(result: NavResult, path: str | Path) -> Path:
    """Writes the run's viewer page to ``path``."""
    page = (resources.files("nonholo") / "viewer.html").read_text(encoding="utf-8")
    data = json.dumps(viewer_data(result), separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    path = output_file(path)
    path.write_text(page.replace("/*RUN*/", data), encoding="utf-8")
    return path


__all__ = ["viewer_data", "write_viewer"]
