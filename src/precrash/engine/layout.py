"""What a run produces, declared once: the output row of both engines and the recorded signals.

:data:`OUTPUT_FIELDS` is the row every (case, configuration) run fills, in this order, in both
engines: the outcome, then per stage (partial brake, AEB) the crash-cause summary of
:data:`SUMMARY_FIELDS`. The kernel's slots, the reference's rows and the outcome table's
columns are made from it by name; nothing is numbered by hand.

:data:`SIGNALS` are the per-step signals a recording run keeps (``record=True`` in the
reference, the kernel's recording mode), named as in the reference's ``CaseRun.signals``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Field:
    """One value of a run: its name (the outcome table's column), unit and meaning."""

    name: str
    unit: str
    doc: str


#: The stages, in the order of the engines' stage tables.
STAGE_NAMES: tuple[str, ...] = ("pb", "aeb")

OUTCOME_FIELDS: tuple[Field, ...] = (
    Field("avoided", "bool", "no overlap until the end of the run"),
    Field("t_impact_s", "s", "time of the first overlap (NaN when avoided)"),
    Field("ego_impact_speed_mps", "m/s", "ego speed at the impact (0 when avoided)"),
    Field("opp_impact_speed_mps", "m/s", "opponent speed at the impact (0 when avoided)"),
    Field("rel_impact_speed_mps", "m/s", "magnitude of the relative velocity at the impact (0 when avoided)"),
    Field("impact_angle_deg", "deg", "opponent heading minus ego heading at the impact, in (-180, 180]"),
    Field("t_pb_s", "s", "activation of the V2X partial brake (NaN: never)"),
    Field("t_aeb_s", "s", "activation of the AEB (NaN: never)"),
)

#: The crash-cause summary of one stage (MODEL.md section 6, step 1).
SUMMARY_SPEC: tuple[Field, ...] = (
    Field("t_star_s", "s", "theoretical TTB threshold t*: first step with a crash predicted and TTB <= 0 (true state)"),
    Field("t_det_s", "s", "first step at or after t* at which the stage's sensor knows the opponent"),
    Field("t_tte_s", "s", "first step at or after t* with no time to evade (TTE stages only)"),
    Field("t_ttc_s", "s", "first step at or after t* with TTC <= the stage's threshold"),
    Field("t_ego_a_s", "s", "first step at or after t* with ego acceleration <= the stage's threshold"),
    Field("t_known_s", "s", "first step at which the stage's sensor knows the opponent (any time)"),
    Field("steering", "bool", "ego or opponent heading range over [t_i - TTC threshold, t_i] above the threshold"),
    Field("opp_accel", "bool", "|opponent acceleration| above the threshold while known, before the crash"),
)
SUMMARY_FIELDS: tuple[str, ...] = tuple(f.name for f in SUMMARY_SPEC)
#: Which summary field holds the first time (at or after t*) that each trigger condition holds.
FIRST_HOLD = {"det": "t_det_s", "tte": "t_tte_s", "ttc": "t_ttc_s", "ego_a": "t_ego_a_s"}
#: The summary fields that are times (on the case's clock once reported).
SUMMARY_TIMES: tuple[str, ...] = tuple(f.name for f in SUMMARY_SPEC if f.unit == "s")

OUTPUT_FIELDS: tuple[Field, ...] = OUTCOME_FIELDS + tuple(
    Field(f"{stage}_{f.name}", f.unit, f"{stage}: {f.doc}") for stage in STAGE_NAMES for f in SUMMARY_SPEC
)
OUTPUT_INDEX: dict[str, int] = {f.name: i for i, f in enumerate(OUTPUT_FIELDS)}
N_OUT = len(OUTPUT_FIELDS)


def summary_slot(stage: str, name: str) -> int:
    """The output slot of one summary field of one stage."""
    return OUTPUT_INDEX[f"{stage}_{name}"]


#: Per-step signals of a recording run; per stage the trigger conditions with the true state.
RUN_SIGNALS: tuple[Field, ...] = (
    Field("t", "s", "time on the case's clock"),
    Field("ego_x", "m", "ego centre x"), Field("ego_y", "m", "ego centre y"), Field("ego_psi", "rad", "ego heading"),
    Field("ego_v", "m/s", "ego speed"), Field("ego_a", "m/s^2", "ego acceleration at the step"),
    Field("ego_s", "m", "ego arc length along its path"),
    Field("command", "m/s^2", "commanded deceleration"), Field("decel", "m/s^2", "achieved deceleration"),
    Field("opp_x", "m", "opponent centre x"), Field("opp_y", "m", "opponent centre y"),
    Field("opp_psi", "rad", "opponent heading"), Field("opp_v", "m/s", "opponent speed"),
    Field("opp_a", "m/s^2", "opponent acceleration"),
    Field("visible_onboard", "bool", "point of recognition visible to the onboard set"),
    Field("known_onboard", "bool", "known to the onboard set (visible over the delay)"),
    Field("visible_v2x", "bool", "a V2X track is alive"), Field("known_v2x", "bool", "known via V2X"),
)
STAGE_SIGNALS: tuple[Field, ...] = (
    Field("known", "bool", "known to the stage's sensor"),
    Field("predicted", "bool", "crash predicted within the horizon"),
    Field("ttc", "s", "time to collision (inf: none predicted)"),
    Field("ttc_ok", "bool", "TTC <= threshold"),
    Field("x_crash", "m", "ego distance to the opponent's tube"),
    Field("x_stop", "m", "stopping distance under the stage's plan"),
    Field("ttb", "s", "time to brake (x_crash - x_stop) / v"),
    Field("ttb_ok", "bool", "TTB <= 0"),
    Field("accel_ok", "bool", "ego acceleration <= threshold"),
    Field("no_evade", "bool", "no time to evade (TTE stages only)"),
    Field("ready", "bool", "every condition but Detection holds"),
    Field("active", "bool", "the stage has fired"),
)
SIGNALS: tuple[Field, ...] = RUN_SIGNALS + tuple(
    Field(f"{stage}_{f.name}", f.unit, f"{stage}: {f.doc}") for stage in STAGE_NAMES for f in STAGE_SIGNALS
)
SIGNAL_INDEX: dict[str, int] = {f.name: i for i, f in enumerate(SIGNALS)}
N_SIGNALS = len(SIGNALS)
