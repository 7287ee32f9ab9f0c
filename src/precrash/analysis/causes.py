"""Why a crash was not avoided: the automatic crash-cause analysis (MODEL.md section 6).

Two steps, so that both engines feed the same classification:

1. A **summary** per stage of the closed-loop run: the theoretical TTB threshold t* (first time
   at which, with the true opponent state, a crash is predicted and TTB <= 0), the first time
   at or after t* at which each trigger condition holds (Detection with the stage's own
   sensor, TTE, TTC threshold, Ego acceleration; the others with the true opponent state), and
   the Steering and Opponent-acceleration flags. The kernel folds its signals into this summary
   as it runs; :func:`precrash.engine.summary.summary_from_signals` derives it from the
   reference's per-step signals.
2. The **classification** (:func:`stage_cause`, :func:`classify_outcomes`) of a summary:
   trigger-related cause (the condition that delays activation furthest past t*; ties in the
   order Detection, TTE, TTC, Ego acceleration) when the stage fired later than t* + dt or
   never; else Friction when mu g is below the plan's deceleration; then Steering, Opponent
   acceleration, Not classified. Every flag that holds is reported; for ``two-stage`` the
   cause is the pair (AEB cause, partial-brake cause). Causes are keys (``fri``, ``fri&ttc``);
   :mod:`precrash.vocabulary` makes their labels.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..engine.summary import FIRST_HOLD, SUMMARY_FIELDS
from ..schema import CAUSE_DTYPE, FLAGS, STAGE_CAUSE_DTYPE
from ..systems.brakes import Configuration
from ..vocabulary import CAUSE_LABELS, NO_SYSTEM, NO_SYSTEM_KEY, cause_label, pair_key, pair_label

#: Short labels, as in the paper's figures (see :mod:`precrash.vocabulary`).
LABELS = CAUSE_LABELS
#: Trigger-related causes in their tie-breaking order.
TRIGGER_CAUSES: tuple[str, ...] = ("det", "tte", "ttc", "ego_a")

__all__ = ["FLAGS", "LABELS", "NO_SYSTEM", "NO_SYSTEM_KEY", "StageCause", "TRIGGER_CAUSES", "classify_outcomes",
           "pair_key", "pair_label", "stage_cause", "stage_causes"]


@dataclass(frozen=True)
class StageCause:
    """The classification of one stage: its primary cause and every flag that holds."""

    primary: str  # a cause key (precrash.vocabulary.CAUSE_KEYS)
    flags: frozenset[str]

    @property
    def label(self) -> str:
        return cause_label(self.primary)


@dataclass(frozen=True)
class _Terms:
    """What the classification of one stage needs of a configuration."""

    dt_s: float
    g_mps2: float
    friction_known: bool
    max_decel_mps2: float
    switched_on: frozenset[str]  # the trigger conditions the stage has (TTE, TTC and Ego acceleration can be off)


def _terms(config: Configuration, stage: str) -> _Terms:
    brake = getattr(config, stage)
    on = {"det"} | {name for name, used in (("tte", brake.use_tte), ("ttc", brake.use_ttc), ("ego_a", brake.use_ego_accel)) if used}
    return _Terms(config.plant.dt_s, config.plant.g_mps2, config.plant.friction_known, brake.max_decel_mps2, frozenset(on))


def stage_causes(summary: dict[str, np.ndarray], t_fire: np.ndarray, mu: np.ndarray, stage: str, config: Configuration):
    """Classify one stage for many crashes at once (arrays aligned; see the module docstring).

    ``config``: the configuration the runs were made with. Returns (primary cause keys as an object
    array, {flag: bool array}).
    """
    terms = _terms(config, stage)
    t_star = np.asarray(summary["t_star_s"], dtype=float)
    t_fire = np.asarray(t_fire, dtype=float)
    mu = np.asarray(mu, dtype=float)
    has_star = np.isfinite(t_star)
    with np.errstate(invalid="ignore"):
        late = has_star & (~np.isfinite(t_fire) | (np.rint((t_fire - t_star) / terms.dt_s) > 1))
    causes = [name for name in TRIGGER_CAUSES if name in terms.switched_on]
    delays = np.stack([
        np.where(np.isfinite(first := np.asarray(summary[FIRST_HOLD[name]], dtype=float)), first - t_star, np.inf)
        for name in causes
    ])
    trigger = np.array(causes, dtype=object)[np.argmax(delays, axis=0)]  # argmax keeps the first of ties
    maximum = terms.max_decel_mps2
    plan = np.minimum(maximum, mu * terms.g_mps2) if terms.friction_known else np.full_like(mu, maximum)
    flags = {name: late & (trigger == name) for name in causes}
    flags["fri"] = has_star & ~late & (mu * terms.g_mps2 < plan - 1e-12)
    flags["ste"] = np.asarray(summary["steering"], dtype=float) > 0.5
    flags["opp_a"] = np.asarray(summary["opp_accel"], dtype=float) > 0.5
    primary = np.select([late, flags["fri"], flags["ste"], flags["opp_a"]], [trigger, "fri", "ste", "opp_a"], "nc").astype(object)
    return primary, flags


def stage_cause(summary: dict, t_fire: float, mu: float, stage: str, config: Configuration) -> StageCause:
    """Classify one stage of one crash that was not avoided (see the module docstring)."""
    arrays = {name: np.array([summary.get(name, np.nan)], dtype=float) for name in SUMMARY_FIELDS}
    primary, flags = stage_causes(arrays, np.array([t_fire]), np.array([mu]), stage, config)
    return StageCause(str(primary[0]), frozenset(name for name, held in flags.items() if held[0]))


def classify_outcomes(outcomes: pd.DataFrame, config: Configuration, mu: np.ndarray) -> pd.DataFrame:
    """Cause columns for an outcome table of one configuration (rows aligned with ``mu``).

    ``outcomes`` holds the stage summaries as floats (NaN where absent). Adds ``cause`` (the
    system's cause key: the stage's, the 2-stage pair ``aeb&pb``, or ``no_system``),
    ``cause_aeb``, ``cause_pb`` (categoricals of cause keys) and one boolean column
    ``flag_{stage}_{flag}`` per stage and flag. Avoided cases get no cause (missing values).
    """
    crashed = ~outcomes["avoided"].to_numpy(dtype=bool)
    n = len(outcomes)
    columns: dict[str, Any] = {}  # made first, the frame once: a column at a time costs more than the classification
    keys: dict[str, np.ndarray] = {}
    for stage, fitted in (("aeb", config.has_aeb), ("pb", config.has_pb)):
        column = np.full(n, None, dtype=object)
        flags: dict[str, np.ndarray] = {}
        if fitted:
            summary = {name: outcomes[f"{stage}_{name}"].to_numpy(dtype=float) for name in SUMMARY_FIELDS}
            primary, flags = stage_causes(summary, outcomes[f"t_{stage}_s"].to_numpy(dtype=float), mu, stage, config)
            column[crashed] = primary[crashed]
            keys[stage] = primary
        for flag in FLAGS:
            columns[f"flag_{stage}_{flag}"] = crashed & flags[flag] if flag in flags else np.zeros(n, dtype=bool)
        columns[f"cause_{stage}"] = pd.Categorical(column, dtype=STAGE_CAUSE_DTYPE)
    cause = np.full(n, None, dtype=object)
    if not keys:
        cause[crashed] = NO_SYSTEM_KEY
    elif config.system == "two-stage":
        cause[crashed] = [pair_key(a, b) for a, b in zip(keys["aeb"][crashed], keys["pb"][crashed])]
    else:
        cause[crashed] = next(iter(keys.values()))[crashed]
    columns["cause"] = pd.Categorical(cause, dtype=CAUSE_DTYPE)
    order = ["cause", "cause_aeb", "cause_pb"] + [f"flag_{stage}_{flag}" for stage in ("aeb", "pb") for flag in FLAGS]
    return pd.DataFrame({name: columns[name] for name in order}, index=outcomes.index)
