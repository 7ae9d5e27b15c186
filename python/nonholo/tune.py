"""Gain tuning by seeded batch simulation: optuna's TPE sampler (Bergstra et al. 2011) picks the
tracker's and the parking regulator's gains that minimise a stated cost over a training set
of seeds and start offsets; the result is judged against the defaults on held-out seeds.

    [case]                      # a tracking case, as in a sweep (nonholo.sweep)
    reference = "lecture"
    [tune]
    gains = ["controller", "park"]   # the tracker's gains, the Aicardi k1–k3, or both
    offsets = [[0.0, 0.0, 0.0], [0.3, -0.2, 0.5]]   # start offsets dx [m], dy [m], dθ [rad]
    train_seeds = 8             # seeds 0 … 7 at each offset
    test_seeds = 24             # held out: seeds 100 000 … at each offset
    trials = 60
    seed = 0                    # the sampler's
    [tune.cost]                 # the cost of a run, averaged over the runs:
    rms_tracking_error = 1.0    # × RMS distance to the reference [m]
    final_position_error = 10.0 # × final distance to the goal [m]
    failure = 1.0               # × 1 for a run that did not park within the tolerance
    control_effort = 0.0        # × ∫ (V² + ω²) dt

The searched ranges are the core's: each field's ``search`` (log-uniform or uniform, per
component of a list such as the LQR's q), read by :func:`search_space`.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nonholo import _core
from nonholo.errors import InvalidInputError
from nonholo.scenario import FieldReader, read_text, read_toml
from nonholo.sweep import tracking_case

HELD_OUT = 100_000
"""The first held-out seed: far from any training seed."""
COST = {"rms_tracking_error": 1.0, "final_position_error": 10.0, "failure": 1.0, "control_effort": 0.0}
"""The default weights of the cost."""
TUNE = ("gains", "offsets", "train_seeds", "test_seeds", "trials", "seed")
"""The fields of a tuning's [tune] table but [tune.cost] (:data:`COST`)."""
LARGEST_WEIGHT = 1e100
"""The largest weight of the cost (a sum of weighted outcomes stays finite)."""
MAX_SEEDS = 100_000
"""The most training or held-out seeds at each offset."""
MAX_TRIALS = 100_000
"""The most trials (optuna's sampler is quadratic in them)."""
Parameter = tuple[_core.Field, tuple[float, float, bool]]
"""A searched parameter: its field and its range (low, high, log)."""


def search_space(kind: str, groups: Sequence[str]) -> dict[str, Parameter]:
    """The parameters a tuning of tracker ``kind`` searches over the tables ``groups``
    ('controller', 'park'): each searched field (each component of a list field), named
    ``table.field`` or ``table.field[i]``, with its range."""
    tables = {"controller": _core.TRACKERS[kind].fields, "park": _core.PARK_FIELDS}
    return {f"{table}.{f.name}" + (f"[{i}]" if f.length else ""): (f, searched)
            for table in groups for f in tables[table] for i, searched in enumerate(f.search)}


@dataclass(frozen=True)
class Tuning:
    """A tuning problem (see the module's documentation)."""

    source: str
    case: dict[str, Any]
    groups: tuple[str, ...]
    offsets: tuple[tuple[float, float, float], ...]
    train_seeds: int
    test_seeds: int
    trials: int
    seed: int
    cost: dict[str, float]

    @property
    def kind(self) -> str:
        return str(self.case.get("controller", {}).get("kind", "flatness"))

    def with_gains(self, gains: dict[str, Any]) -> dict[str, Any]:
        """The case's table with ``gains`` (as a scenario names them: 'controller' and 'park'
        tables) in place of its own."""
        data = copy.deepcopy(self.case)
        for table, values in gains.items():
            data[table] = {**data.get(table, {}), **values}
        return data

    def evaluate(self, data: dict[str, Any], seeds: Sequence[int]) -> tuple[list[float], list[dict[str, Any]]]:
        """The cost and the outcomes of each run of the case ``data``, at every offset and seed."""
        outcomes = []
        for offset in self.offsets:
            case = tracking_case({**data, "offset": list(offset)}, source=self.source)
            outcomes += case.run(seeds)
        costs = [sum(w * (not o["success"] if name == "failure" else o[name]) for name, w in self.cost.items())
                 for o in outcomes]
        return costs, outcomes


def scenario_gains(kind: str, params: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """A trial's parameters (as :func:`search_space` names them) as a scenario's tables:
    [controller] (kind and gains) and [park]."""
    tables: dict[str, dict[str, Any]] = {}
    components: dict[tuple[str, str], dict[int, float]] = {}
    for key, value in params.items():
        table, _, name = key.partition(".")
        name, _, index = name.partition("[")
        values = tables.setdefault(table, {"kind": kind} if table == "controller" else {})
        if index:
            components.setdefault((table, name), {})[int(index.rstrip("]"))] = float(value)
            values[name] = None  # in the fields' order
        else:
            values[name] = value
    for (table, name), parts in components.items():
        tables[table][name] = [parts[i] for i in sorted(parts)]
    return tables


def parse_tuning(text: str, *, source: str = "<tuning>") -> Tuning:
    """A tuning problem from TOML text, each field checked."""
    data = read_toml(text, source)
    r = FieldReader(source, data)
    r.keys(data, {"case", "tune"}, "")
    case, tune = r.table("case"), r.table("tune")
    r.keys(tune, {*TUNE, "cost"}, "tune")
    tracking_case(case, source=source)  # the case checked now
    groups = tune.get("gains", ["controller", "park"])
    if (not isinstance(groups, list) or not groups or not all(isinstance(g, str) for g in groups)
            or not set(groups) <= {"controller", "park"}):
        raise r.error(f"tune.gains={groups!r} must list 'controller', 'park' or both")
    offsets = tune.get("offsets", [[0.0, 0.0, 0.0]])
    if not isinstance(offsets, list) or not offsets:
        raise r.error(f"tune.offsets={offsets!r} must be a non-empty list of [dx, dy, dtheta]")
    parsed = tuple(r.vector({f"tune.offsets[{i}]": o}, f"tune.offsets[{i}]", 3, "[dx, dy, dtheta]")
                   for i, o in enumerate(offsets))
    limits = {"train_seeds": MAX_SEEDS, "test_seeds": MAX_SEEDS, "trials": MAX_TRIALS, "seed": 2**32 - 1}
    counts = {name: r.integer(tune, name, "tune.", default, 0 if name == "seed" else 1, maximum=limits[name])
              for name, default in (("train_seeds", 8), ("test_seeds", 24), ("trials", 60), ("seed", 0))}
    weights = tune.get("cost", {})
    if not isinstance(weights, dict):
        raise r.error("tune.cost must be a table of weights")
    r.keys(weights, set(COST), "tune.cost")
    cost = {name: r.number(weights, name, "tune.cost.", default) for name, default in COST.items()}
    for name, weight in cost.items():
        if not 0 <= weight <= LARGEST_WEIGHT:
            raise r.error(f"tune.cost.{name}={weight!r} must be a weight in [0, {LARGEST_WEIGHT:g}]")
    if not any(cost.values()):
        raise r.error(f"tune.cost={cost} must not be all 0")
    return Tuning(source, case, tuple(groups), parsed, cost=cost, **counts)


def load_tuning(path: str | Path) -> Tuning:
    """Reads a tuning TOML file."""
    path = Path(path)
    return parse_tuning(read_text(path, "tuning"), source=str(path))


@dataclass(frozen=True)
class TuneResult:
    """The tuned gains, and both sets of gains judged on the held-out seeds."""

    tuning: Tuning
    gains: dict[str, dict[str, Any]]
    """The tuned gains as a scenario's tables ([controller] and/or [park])."""
    trial_costs: list[float]
    """The training cost of each trial, in order."""
    default_costs: list[float]
    """The cost of each held-out run with the case's own gains (every offset, every seed)."""
    default_outcomes: list[dict[str, Any]]
    tuned_costs: list[float]
    tuned_outcomes: list[dict[str, Any]]

    @property
    def default_cost(self) -> float:
        """The defaults' mean cost on the held-out runs."""
        return float(np.mean(self.default_costs))

    @property
    def tuned_cost(self) -> float:
        return float(np.mean(self.tuned_costs))

    def toml(self) -> str:
        """The tuned gains as scenario-ready TOML tables."""
        lines = [f"# Tuned by nonholo tune on {self.tuning.source}: held-out cost {self.tuned_cost:.6g} "
                 f"(defaults {self.default_cost:.6g})."]
        for table, values in self.gains.items():
            lines += ["", f"[{table}]"]
            lines += [f"{k} = {_toml_value(v)}" for k, v in values.items()]
        return "\n".join(lines) + "\n"


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list):
        return "[" + ", ".join(map(_toml_value, value)) + "]"
    return repr(value)


def tune(tuning: Tuning, *, progress: bool = True) -> TuneResult:
    """Minimises the training cost over :func:`search_space` with optuna's seeded TPE sampler, then
    evaluates the defaults and the tuned gains on the held-out seeds."""
    try:
        import optuna
    except ImportError:
        raise InvalidInputError("nonholo tune needs optuna: pip install 'nonholo[tune]'") from None
    space = search_space(tuning.kind, tuning.groups)
    train = list(range(tuning.train_seeds))

    def objective(trial: Any) -> float:
        params = {name: (trial.suggest_int(name, int(lo), int(hi)) if f.kind == "count" else
                         trial.suggest_float(name, lo, hi, log=log)) for name, (f, (lo, hi, log)) in space.items()}
        costs, _ = tuning.evaluate(tuning.with_gains(scenario_gains(tuning.kind, params)), train)
        cost = float(np.mean(costs))
        return cost if math.isfinite(cost) else 1e9

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(sampler=optuna.samplers.TPESampler(seed=tuning.seed))
    study.optimize(objective, n_trials=tuning.trials, show_progress_bar=progress)
    gains = scenario_gains(tuning.kind, study.best_params)
    held_out = list(range(HELD_OUT, HELD_OUT + tuning.test_seeds))
    default = tuning.evaluate(tuning.case, held_out)
    tuned = tuning.evaluate(tuning.with_gains(gains), held_out)
    return TuneResult(tuning, gains, [t.value for t in study.trials if t.value is not None], *default, *tuned)


__all__ = ["COST", "HELD_OUT", "TuneResult", "Tuning", "load_tuning", "parse_tuning", "scenario_gains", "search_space",
           "tune"]
