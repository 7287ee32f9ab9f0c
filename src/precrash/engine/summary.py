"""The crash-cause summary of a run, per stage (MODEL.md section 6, step 1), folded once.

The summary is what the crash-cause analysis needs of a closed-loop run: the theoretical TTB
threshold t*, the first time at or after t* at which each trigger condition holds, and the
Steering and Opponent-acceleration flags (fields: :data:`~.layout.SUMMARY_SPEC`). Both
engines fold their per-step signals into it with the same two functions, as they run:
:func:`fold_step` every evaluated step, :func:`fold_steering` at the impact.
:mod:`precrash.analysis.causes` classifies it.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .layout import FIRST_HOLD, SUMMARY_FIELDS, SUMMARY_TIMES

C_T_STAR, C_T_DET, C_T_TTE, C_T_TTC, C_T_ACC, C_T_KNOWN, C_STEER, C_OPP_ACC = (
    SUMMARY_FIELDS.index(name)
    for name in ("t_star_s", "t_det_s", "t_tte_s", "t_ttc_s", "t_ego_a_s", "t_known_s", "steering", "opp_accel")
)
N_SUMMARY = len(SUMMARY_FIELDS)
N_SUMMARY_TIMES = len(SUMMARY_TIMES)
assert SUMMARY_FIELDS[:N_SUMMARY_TIMES] == SUMMARY_TIMES  # the times come first

__all__ = ["FIRST_HOLD", "SUMMARY_FIELDS", "fold_step", "fold_steering", "new_summary"]


def new_summary(n_stages: int) -> np.ndarray:
    """Empty summaries of ``n_stages`` stages, one row each (times +inf, flags 0)."""
    summary = np.full((n_stages, N_SUMMARY), math.inf)
    summary[:, N_SUMMARY_TIMES:] = 0.0
    return summary


@nb.njit(cache=True, inline="always", error_model="numpy")
def fold_step(summary, stage, t, fired, known, opp_accel_high, predicted, ttb_ok, ttc_ok, accel_ok, use_tte, no_evade):
    """Fold one evaluated step (at time t [s], before any impact) into row ``stage`` of the
    summaries (the 2-D array is passed whole: no array view per step in the kernel's loop).

    ``fired``: the stage fired at an earlier step (its summary is then complete: every
    condition held at the activation, so only the Opponent-acceleration flag can change).
    The other arguments are the step's trigger conditions with the true opponent state,
    Detection with the stage's sensor.
    """
    if known and opp_accel_high:
        summary[stage, C_OPP_ACC] = 1.0
    if known and summary[stage, C_T_KNOWN] == math.inf:
        summary[stage, C_T_KNOWN] = t
    if fired:
        return
    if summary[stage, C_T_STAR] == math.inf and predicted and ttb_ok:
        summary[stage, C_T_STAR] = t
    if summary[stage, C_T_STAR] < math.inf:
        if known and summary[stage, C_T_DET] == math.inf:
            summary[stage, C_T_DET] = t
        if ttc_ok and summary[stage, C_T_TTC] == math.inf:
            summary[stage, C_T_TTC] = t
        if accel_ok and summary[stage, C_T_ACC] == math.inf:
            summary[stage, C_T_ACC] = t
        if use_tte and no_evade and summary[stage, C_T_TTE] == math.inf:
            summary[stage, C_T_TTE] = t


@nb.njit(cache=True, inline="always", error_model="numpy")
def waits_for_detection(summary, stage, use_tte):
    """Whether a stage's summary has every first time but Detection (t*, TTC, ego acceleration
    and, with TTE, no time to evade): until the sensor knows the opponent, a step then changes
    nothing (the detection time, the Opponent-acceleration flag and the activation all need it)."""
    return (summary[stage, C_T_STAR] < math.inf and summary[stage, C_T_TTC] < math.inf
            and summary[stage, C_T_ACC] < math.inf and (not use_tte or summary[stage, C_T_TTE] < math.inf))


@nb.njit(cache=True, inline="always", error_model="numpy")
def needs_tte(summary, stage, use_tte, known, others_ok, star_now):
    """Whether a step's "no time to evade" matters: for the activation (``others_ok``: every
    other condition holds), or for the summary (t* found, now or before: ``star_now`` is a
    crash predicted with TTB <= 0 at this step, and the TTE time not yet found)."""
    if not use_tte:
        return False
    star = summary[stage, C_T_STAR] < math.inf or star_now
    return (known and others_ok) or (star and summary[stage, C_T_TTE] == math.inf)


@nb.njit(cache=True, inline="always", error_model="numpy")
def fold_steering(summary, stage, ego_psi, opp_psi, k_impact, ttc_threshold_s, dt, threshold_rad):
    """The Steering flag at the impact step ``k_impact``: the heading range of the ego or the
    opponent over [t_i - TTC threshold, t_i] (steps of the headings arrays) above the threshold."""
    k_from = k_impact - int(math.floor(ttc_threshold_s / dt + 1e-9))
    if k_from < 0:
        k_from = 0
    lo_e, hi_e, lo_o, hi_o = math.inf, -math.inf, math.inf, -math.inf
    for k in range(k_from, k_impact + 1):
        lo_e, hi_e = min(lo_e, ego_psi[k]), max(hi_e, ego_psi[k])
        lo_o, hi_o = min(lo_o, opp_psi[k]), max(hi_o, opp_psi[k])
    if hi_e - lo_e > threshold_rad or hi_o - lo_o > threshold_rad:
        summary[stage, C_STEER] = 1.0


@nb.njit(cache=True, inline="always", error_model="numpy")
def write_summary(row, first_slot, summary, stage, t0, fitted):
    """Report a stage's summary into an output row from ``first_slot``: times on the case's
    clock (t0 + t), never-held times and unfitted stages as NaN."""
    for f in range(N_SUMMARY):
        value = summary[stage, f]
        if not fitted or value == math.inf:
            row[first_slot + f] = np.nan
        elif f < N_SUMMARY_TIMES:
            row[first_slot + f] = t0 + value
        else:
            row[first_slot + f] = value
