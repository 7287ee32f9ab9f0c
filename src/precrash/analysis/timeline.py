"""The timeline that explains one case's classification (``precrash simulate --why``).

It reads the case's story (:func:`precrash.analysis.story.case_story`): the same engine run,
signals and causes as the outcome table and the case's picture.
"""

from __future__ import annotations

import math

import numpy as np

from ..cases.caseset import CaseSet
from ..engine.kernel import run_kernel
from ..systems.brakes import Configuration
from ..vocabulary import STAGE_LABELS
from . import counterfactual
from .story import case_story

_STAGE_TITLE = STAGE_LABELS


def _first(t: np.ndarray, mask: np.ndarray) -> float:
    hits = np.flatnonzero(mask)
    return float(t[hits[0]]) if hits.size else math.nan


def _time(value: float) -> str:
    return f"{value:7.2f} s" if math.isfinite(value) else "  never  "


def explain(cases: CaseSet, case_id: str, config: Configuration) -> str:
    """A text timeline: t*, when each condition first held, activations, impact, causes."""
    i = cases.index_of(case_id)
    story = case_story(cases, i, config)
    o = story.outcome
    sig = story.signals
    t = sig["t"]
    lines = [f"case {case_id}: {config.label()}, mu {cases.mu[i]:.2f}"]  # the label names only what applies
    lines.append(f"  recorded first contact   {_time(float(cases.t_contact[i]))}")
    if o["avoided"]:
        lines.append(f"  outcome                  avoided (ego stopped at {_time(_first(t, sig['ego_v'] <= 0.0))})")
    else:
        lines.append(f"  impact                   {_time(o['t_impact_s'])}  ego {o['ego_impact_speed_mps'] * 3.6:.1f} km/h, relative {o['rel_impact_speed_mps'] * 3.6:.1f} km/h")
    evaluated = t < o["t_impact_s"] - 1e-9 if not o["avoided"] else np.ones_like(t, dtype=bool)
    for stage in story.stages:
        summary = story.summaries[stage]
        brake = getattr(config, stage)
        max_decel, ttc_threshold = brake.max_decel_mps2, brake.ttc_threshold_s
        accel_threshold, use_tte = brake.ego_accel_threshold_mps2, brake.use_tte
        t_fire = o[f"t_{stage}_s"]
        lines.append(f"  {_STAGE_TITLE[stage]} ({max_decel:g} m/s^2)")
        lines.append(f"    theoretical TTB threshold t*   {_time(summary['t_star_s'])}")
        conditions = [
            ("detected" + (" (V2X)" if stage == "pb" else " (onboard)"), f"{stage}_known", "t_det_s"),
            ("crash predicted", f"{stage}_predicted", None),
            (f"TTC <= {ttc_threshold:g} s", f"{stage}_ttc_ok", "t_ttc_s"),
            ("TTB <= 0", f"{stage}_ttb_ok", None),
            (f"ego acceleration <= {accel_threshold:g} m/s^2", f"{stage}_accel_ok", "t_ego_a_s"),
        ]
        if use_tte:
            conditions.append(("no time to evade", f"{stage}_no_evade", "t_tte_s"))
        for title, signal, field in conditions:
            text = f"    {title:<32} first {_time(_first(t, evaluated & sig[signal].astype(bool)))}"
            if field is not None and math.isfinite(summary["t_star_s"]):
                after = summary[field]
                late = f" (+{after - summary['t_star_s']:.2f} s)" if math.isfinite(after) else ""
                text += f"   at/after t* {_time(after)}{late}"
            lines.append(text)
        lines.append(f"    activated                      {_time(t_fire)}")
        if stage in story.causes:
            cause = story.causes[stage]
            flags = ", ".join(sorted(cause.flags)) or "none"
            lines.append(f"    cause                          {cause.label}  (flags: {flags})")
    if not o["avoided"] and story.causes:
        lines.append(f"  crash cause: {story.label}")
        answer = counterfactual.explain_case(cases, i, config, run_kernel(cases, [config], np.array([i]), np.array([0]))[0],
                                             run_kernel)
        if answer is not None:
            lines.append("  counterfactual (re-simulated with one cause removed, docs/causes.md):")
            lines += counterfactual.answer_lines(answer)
    return "\n".join(lines)
