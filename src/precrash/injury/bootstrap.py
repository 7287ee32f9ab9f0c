"""Seeded nonparametric bootstrap over cases, vectorised (docs/injury.md, "Intervals").

Cases are resampled with replacement, n out of n, each with its expansion weight; every
statistic of one configuration and the paired differences between configurations use the
*same* resamples (so a difference keeps the pairing of a case with itself). The interval is
the percentile interval of the bootstrap distribution (Efron and Tibshirani 1993, *An
Introduction to the Bootstrap*, ch. 13).

A weighted total sum(w x) estimates the population total when the weights are inverse
selection probabilities (Hansen-Hurwitz for sampling with replacement); resampling the cases
reproduces that sampling, which is what the coverage test of tests/test_injury_bootstrap.py
simulates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_N_BOOT = 2000
DEFAULT_SEED = 16
LEVEL_95 = 0.95


@dataclass(frozen=True)
class CaseBootstrap:
    """``counts[b, i]``: how often case i is drawn in resample b (each row sums to n)."""

    counts: np.ndarray
    seed: int

    @classmethod
    def create(cls, n_cases: int, n_boot: int = DEFAULT_N_BOOT, seed: int = DEFAULT_SEED) -> CaseBootstrap:
        if n_cases < 1 or n_boot < 1:
            raise ValueError("the bootstrap needs at least one case and one resample")
        rng = np.random.default_rng(seed)
        # n draws with replacement per resample, tallied per case (a multinomial(n, 1/n) row).
        draws = rng.integers(0, n_cases, size=(n_boot, n_cases))
        flat = (draws + n_cases * np.arange(n_boot)[:, None]).ravel()
        counts = np.bincount(flat, minlength=n_boot * n_cases).reshape(n_boot, n_cases).astype(np.float64)
        return cls(counts, seed)

    @property
    def n_cases(self) -> int:
        return self.counts.shape[1]

    def totals(self, per_case: np.ndarray) -> np.ndarray:
        """Bootstrap distribution of sum(per_case) (per_case already weighted)."""
        v = np.asarray(per_case, dtype=np.float64)
        if v.shape != (self.n_cases,):
            raise ValueError(f"expected {self.n_cases} values, got shape {v.shape}")
        return self.counts @ v


def percentile_interval(samples: np.ndarray, level: float = LEVEL_95) -> tuple[float, float]:
    """The central ``level`` percentile interval of bootstrap samples (NaN if any is NaN)."""
    s = np.asarray(samples, dtype=np.float64)
    if s.size == 0 or not np.all(np.isfinite(s)):
        return float("nan"), float("nan")
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(s, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def weighted_total(values, weights, boot: CaseBootstrap, level: float = LEVEL_95) -> tuple[float, float, float]:
    """sum(w x) with its bootstrap interval: (estimate, lo, hi)."""
    wx = np.asarray(weights, dtype=np.float64) * np.asarray(values, dtype=np.float64)
    return float(wx.sum()), *percentile_interval(boot.totals(wx), level)


def weighted_share(mask, weights, boot: CaseBootstrap, level: float = LEVEL_95, *,
                   weight_totals: np.ndarray | None = None) -> tuple[float, float, float]:
    """sum(w [mask]) / sum(w) with its bootstrap interval: (estimate, lo, hi), in 0..1.

    ``weight_totals``: ``boot.totals(weights)``, where the caller has it already (the same for
    every configuration of a study; each product is 2000 x n multiply-adds)."""
    w = np.asarray(weights, dtype=np.float64)
    m = np.asarray(mask, dtype=bool)
    total = w.sum()
    estimate = float(w[m].sum() / total) if total > 0 else float("nan")
    den = boot.totals(w) if weight_totals is None else weight_totals
    num = boot.totals(np.where(m, w, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = num / den
    return estimate, *percentile_interval(ratio, level)
