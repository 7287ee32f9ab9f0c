"""Sensitivity indices of a study's shares: the estimators of SALib on the outcomes of a sample plan.

For every base configuration, every *output* is a share of all its cases in percent: the avoided
share and each crash cause's share (the primary cause key, for the 2-stage brake its pair), each
unweighted and weighted by the case weights (:mod:`precrash.analysis.metrics`). Per output and
factor:

- one at a time: the output at ``low``, at the base configuration and at ``high``; the *swing*
  (largest minus smallest of the three, percentage points) ranks the factors;
- Sobol': first-order and total indices ``S1``, ``ST`` with their confidence half-widths
  (``SALib.analyze.sobol``, bootstrap); ``ST`` ranks;
- Morris: ``mu``, ``mu_star`` (with its half-width) and ``sigma`` of the elementary effects
  (``SALib.analyze.morris``): the change of the share over one step of the grid divided by the
  step as a fraction of the factor's range, i.e. percentage points over the whole range low to
  high; ``mu_star`` ranks.

An output that is the same at every point (variance 0: nothing moves it) has every index 0;
the estimators are not called on it (Sobol's divide by the variance).
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from .plan import BasePoints, SamplePlan
from .sensitivity import Sensitivity

#: The output that the report ranks by first.
AVOIDED = "avoided"
#: Per method, the column that ranks the factors, and the columns of its indices.
MEASURE = {"oat": "swing", "sobol": "ST", "morris": "mu_star"}
INDEX_COLUMNS = {
    "oat": ("value_low", "value_high", "swing"),
    "sobol": ("S1", "S1_conf", "ST", "ST_conf"),
    "morris": ("mu", "mu_star", "mu_star_conf", "sigma"),
}


def output_shares(runs: pd.DataFrame) -> pd.DataFrame:
    """Per configuration (index ``config``) and output (columns ``(output, weighted)``) the
    share of its cases in percent: ``avoided`` and each cause key that occurs."""
    avoided = runs["avoided"].to_numpy(dtype=bool)
    weights = runs["weight"].to_numpy(dtype=float)
    causes = runs["cause"].astype("string").fillna("")
    indicators = {AVOIDED: avoided}
    for key in sorted(set(causes[~avoided])):
        if key:
            indicators[key] = ((causes == key).to_numpy() & ~avoided)
    columns = {}
    config = runs["config"].to_numpy()
    for name, mask in indicators.items():
        frame = pd.DataFrame({"config": config, "hit": mask.astype(float), "w": weights, "wh": weights * mask})
        sums = frame.groupby("config", sort=True)[["hit", "w", "wh"]].agg(["sum", "count"])
        columns[(name, False)] = 100 * sums[("hit", "sum")] / sums[("hit", "count")]
        columns[(name, True)] = 100 * sums[("wh", "sum")] / sums[("w", "sum")]
    shares = pd.DataFrame(columns)
    shares.columns = pd.MultiIndex.from_tuples(shares.columns, names=["output", "weighted"])
    return shares


def _oat(sensitivity: Sensitivity, y: np.ndarray, base: float) -> list[dict]:
    rows = []
    for i, _ in enumerate(sensitivity.factor):
        low, high = y[2 * i], y[2 * i + 1]
        rows.append({"value_low": low, "value_high": high, "swing": max(low, high, base) - min(low, high, base)})
    return rows


def _sobol(sensitivity: Sensitivity, y: np.ndarray) -> list[dict]:
    from SALib.analyze import sobol

    si = sobol.analyze(sensitivity.problem(), y, calc_second_order=False, num_resamples=sensitivity.resamples,
                       conf_level=sensitivity.confidence, seed=sensitivity.seed)
    return [{key: float(si[key][i]) for key in INDEX_COLUMNS["sobol"]} for i in range(len(sensitivity.factor))]


def _morris(sensitivity: Sensitivity, x: np.ndarray, y: np.ndarray) -> list[dict]:
    from SALib.analyze import morris

    si = morris.analyze(sensitivity.problem(), x, y, num_resamples=sensitivity.resamples, conf_level=sensitivity.confidence,
                        num_levels=sensitivity.levels, seed=sensitivity.seed)
    return [{key: float(si[key][i]) for key in INDEX_COLUMNS["morris"]} for i in range(len(sensitivity.factor))]


def _indices(sensitivity: Sensitivity, points: BasePoints, y: np.ndarray, base: float) -> list[dict]:
    """One row of indices per factor for the output values ``y`` (one per point)."""
    method = sensitivity.method
    if method == "oat":
        return _oat(sensitivity, y, base)
    if np.ptp(np.append(y, base)) == 0:  # nothing moves this output: every index is 0
        return [dict.fromkeys(INDEX_COLUMNS[method], 0.0) for _ in sensitivity.factor]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SALib on outputs that some design columns leave constant
        if method == "sobol":
            return _sobol(sensitivity, y)
        return _morris(sensitivity, points.values, y)


def sensitivity_indices(plan: SamplePlan, sensitivity: Sensitivity, runs: pd.DataFrame) -> pd.DataFrame:
    """The indices of every factor for every output of every base configuration, long form.

    Columns: ``config`` and ``label`` of the base, ``system``, ``sensor_set``, ``output``,
    ``weighted``, ``factor``, ``settings``, ``low``, ``high``, ``applies`` (whether any of the
    factor's settings applies to the base's system; one that does not has every index 0 by
    construction), ``value`` (the output at the base configuration, %),
    the method's indices (:data:`INDEX_COLUMNS`) and ``rank`` (1: the factor that moves the output
    most, by :data:`MEASURE`).
    """
    shares = output_shares(runs)
    rows = []
    for points in plan.bases:
        base = points.base
        for output, weighted in shares.columns:
            column = shares[(output, weighted)]
            y = column.reindex(points.configs).to_numpy(dtype=float)
            base_value = float(column.get(base.index, np.nan))
            if np.isnan(base_value) and np.isnan(y).all():
                continue
            y = np.nan_to_num(y)  # an output that no run of this base has (a cause of another system): 0 %
            base_value = 0.0 if np.isnan(base_value) else base_value
            if output != AVOIDED and not y.any() and base_value == 0:
                continue  # a cause of another system (the avoided share is kept, at 0 % too)
            for factor, index in zip(sensitivity.factor, _indices(sensitivity, points, y, base_value)):
                rows.append({"config": base.index, "label": base.label, "system": base.system, "sensor_set": base.sensor_set,
                             "output": output, "weighted": bool(weighted), "factor": factor.label,
                             "settings": " ".join(factor.settings), "low": factor.low, "high": factor.high,
                             "applies": any(base.configuration.applies(n) for n in factor.settings),
                             "value": base_value, **index})
    frame = pd.DataFrame(rows)
    if frame.empty:
        return frame
    measure = MEASURE[sensitivity.method]
    frame["rank"] = (frame.groupby(["config", "output", "weighted"], sort=False)[measure]
                     .rank(ascending=False, method="min").astype(int))
    frame["_causes_last"] = frame["output"] != AVOIDED
    frame = frame.sort_values(["config", "weighted", "_causes_last", "output", "rank", "factor"], kind="stable", ignore_index=True)
    return frame.drop(columns="_causes_last")
