"""Statistics of a setting's runs, each with a 95 % confidence interval: the success rate
(Wilson's score interval), percentiles and means (percentile bootstrap, seeded)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

Z95 = 1.959963984540054
"""The standard normal's 97.5 % quantile: two-sided 95 % intervals."""


def wilson_interval(successes: int, n: int) -> tuple[float, float]:
    """Wilson's 95 % score interval of a success rate (Wilson 1927): sound near 0 and 1, where
    the normal approximation is not."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    scale = 1 + Z95**2 / n
    centre = (p + Z95**2 / (2 * n)) / scale
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / scale
    return (0.0 if successes == 0 else centre - half), (1.0 if successes == n else centre + half)


def bootstrap_interval(
    values: np.ndarray, statistic: Callable[[np.ndarray], np.ndarray], *, resamples: int = 2000, seed: int = 0
) -> tuple[float, float]:
    """Percentile-bootstrap 95 % interval of ``statistic`` (applied along the last axis) of
    ``values`` (Efron 1979), from seeded resamples: NaN for no values."""
    if len(values) == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    estimates = statistic(values[rng.integers(0, len(values), (resamples, len(values)))])
    low, high = np.percentile(estimates, [2.5, 97.5])
    return float(low), float(high)


STATISTICS = {
    "final_position_error": ("p50", "p95"),
    "final_heading_error": ("p50", "p95"),
    "time_to_goal": ("p50",),
    "rms_tracking_error": ("mean",),
    "saturated_fraction": ("mean",),
    "control_effort": ("mean",),
    "solver_failures": ("mean",),
}
"""The statistics of each outcome in a summary; time to goal over the runs that succeeded."""


def _statistic(name: str) -> Callable[[np.ndarray], np.ndarray]:
    if name == "mean":
        return lambda v: np.mean(v, axis=-1)
    q = float(name[1:])
    return lambda v: np.percentile(v, q, axis=-1)


def summarize(outcomes: Sequence[dict[str, Any]]) -> dict[str, float]:
    """The statistics of a setting's runs: runs, the success rate and its Wilson interval, and
    each of :data:`STATISTICS` with its bootstrap interval (``<outcome>_<statistic>``,
    ``…_low``, ``…_high``)."""
    n = len(outcomes)
    successes = sum(bool(o["success"]) for o in outcomes)
    low, high = wilson_interval(successes, n)
    out: dict[str, float] = {"runs": n, "success_rate": successes / n if n else math.nan,
                             "success_low": low, "success_high": high}
    for outcome, statistics in STATISTICS.items():
        values = np.array([o[outcome] for o in outcomes if outcome != "time_to_goal" or o["success"]], dtype=float)
        for name in statistics:
            f = _statistic(name)
            key = f"{outcome}_{name}"
            out[key] = float(f(values)) if len(values) else math.nan
            out[f"{key}_low"], out[f"{key}_high"] = bootstrap_interval(values, f)
    return out


__all__ = ["STATISTICS", "bootstrap_interval", "summarize", "wilson_interval"]
