"""The designs of a sensitivity analysis: the factors' values at each point.

Saltelli's design for Sobol' indices and Morris's trajectories come from SALib (Herman and Usher
2017; Iwanaga et al. 2022): ``SALib.sample.sobol`` (first-order and total indices only, N (k + 2)
points: A, B and the k matrices A with column i of B) and ``SALib.sample.morris`` (r trajectories
of k + 1 points on a grid of ``levels``). One at a time is two points per factor, ``low`` and
``high``, every other factor left at the base configuration's value (NaN here).
"""

from __future__ import annotations

import warnings

import numpy as np

from .sensitivity import Sensitivity


def _oat(sensitivity: Sensitivity) -> tuple[np.ndarray, list[str]]:
    k = len(sensitivity.factor)
    values = np.full((2 * k, k), np.nan)
    names = []
    for i, factor in enumerate(sensitivity.factor):
        values[2 * i, i], values[2 * i + 1, i] = factor.low, factor.high
        names += [f"{factor.label} low", f"{factor.label} high"]
    return values, names


def design_points(sensitivity: Sensitivity) -> tuple[np.ndarray, list[str]]:
    """The points of the design (one row per point, one column per factor) and their names."""
    if sensitivity.method == "oat":
        return _oat(sensitivity)
    problem = sensitivity.problem()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SALib's notes on sample sizes; the study model checks them
        if sensitivity.method == "sobol":
            from SALib.sample import sobol

            values = sobol.sample(problem, sensitivity.n_samples, calc_second_order=False, scramble=True, seed=sensitivity.seed)
        else:
            from SALib.sample import morris

            values = morris.sample(problem, sensitivity.n_samples, num_levels=sensitivity.levels, seed=sensitivity.seed)
    values = np.asarray(values, dtype=float)
    return values, [f"{sensitivity.method} {j + 1}" for j in range(len(values))]
