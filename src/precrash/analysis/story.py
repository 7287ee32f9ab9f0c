"""The story of one case: what its pictures, its page and ``--why`` show, from one engine run.

:func:`case_story` runs one case in the kernel's recording mode (:func:`~precrash.engine.kernel.record_pair`,
the same code path as the batch run, so the outcome and the causes are those of the outcome
table), classifies the crash, and adds what the engine computes but does not record: the
sensor points (onboard mount point, the opponent's point of recognition, both V2X antennas),
the line of sight between the first two and the point where a view obstruction blocks it. The
key moments of the run (first detection by each sensor in use, each stage's theoretical TTB
threshold t* and activation, impact or standstill) are listed in time order.
:func:`gallery_stories` picks and tells one case per crash cause of an outcome table.

Units are SI (m, s, m/s, m/s^2, rad) throughout; the plots convert for display.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..cases.caseset import CaseSet
from ..cases.model import KIND_CODE, PARTICIPANT_KINDS, TWO_WHEELERS
from ..engine.kernel import record_pair
from ..engine.layout import OUTCOME_FIELDS, OUTPUT_INDEX, SIGNALS, STAGE_NAMES, SUMMARY_FIELDS, summary_slot
from ..geometry import centre_line_points, in_sensor_cone
from ..systems.brakes import Configuration
from ..vocabulary import STAGE_LABELS, SYSTEM_TITLES, cause_label, format_value
from .causes import NO_SYSTEM, StageCause, pair_label, stage_cause

#: Display names of the stages, long and short.
STAGE_TITLES: dict[str, str] = STAGE_LABELS
STAGE_SHORT: dict[str, str] = {"pb": "PB", "aeb": "AEB"}
#: Display names of the systems.
_TWO_WHEELER_CODES = {KIND_CODE[kind] for kind in TWO_WHEELERS}


@dataclass(frozen=True)
class Moment:
    """A key moment of the run: what happened, when, and at which signal index.

    Attributes:
        key: machine name, e.g. ``det_onboard``, ``det_v2x``, ``t_star_aeb``, ``fire_pb``,
            ``impact``, ``standstill``, ``end``.
        label: what a reader sees, e.g. "AEB activation".
        t: time [s] on the case's clock.
        k: index into the signals.
    """

    key: str
    label: str
    t: float
    k: int


@dataclass(frozen=True)
class SensorView:
    """Per-step sensor geometry (arrays aligned with the signals).

    Attributes:
        mount: (T, 2) onboard sensor mount point [m].
        target: (T, 2) the opponent's point of recognition [m].
        ego_antenna, opp_antenna: (T, 2) V2X antennas [m].
        in_cone: (T,) bool, target within the onboard range and opening angle.
        blocked: (T,) bool, the segment mount-target meets a view obstruction.
        block_point: (T, 2) first point of that segment on an obstruction seen from the
            mount point (NaN where the sight is clear).
    """

    mount: np.ndarray
    target: np.ndarray
    ego_antenna: np.ndarray
    opp_antenna: np.ndarray
    in_cone: np.ndarray
    blocked: np.ndarray
    block_point: np.ndarray


@dataclass(frozen=True)
class CaseStory:
    """One case run with one configuration, ready to be drawn (see the module docstring).

    Attributes:
        case_id: the case.
        config: the configuration it ran with.
        outcome: the run's outcome dict (avoided, t_impact_s, speeds, impact angle, t_pb_s, t_aeb_s).
        signals: the run's per-step signals (engine/layout.SIGNALS; the last sample is the impact step).
        stages: the fitted stages ("pb", "aeb").
        recorded_t, recorded_v: the ego's recorded speed [s, m/s] over the recording.
        recorded_path: (n, 2) the ego's recorded positions [m] (the simulated ego keeps this
            path but may stop short of its end).
        ego_size, opp_size: footprint (length, width) [m].
        opp_kind: the opponent's kind ("car", "bicycle", ...).
        mu: road friction [-].
        obstructions: view obstruction polygons, (k, 2) arrays [m].
        scenery: polylines of the source for plotting (road markings, roadside, courses).
        sensors: the per-step sensor geometry.
        moments: the key moments in time order.
        summaries: per stage, the cause summary (t_star_s, t_det_s, ...).
        causes: per stage, the classification (only when the crash was not avoided).
        label: the system's crash cause ("Det", "Fri & TTC", ...), None when avoided.
        focus: index of the moment the sensor cone and V2X range are drawn at (the first
            activation, else the first t*, else the impact or the end of the run).
    """

    case_id: str
    config: Configuration
    outcome: dict
    signals: dict[str, np.ndarray]
    stages: tuple[str, ...]
    recorded_t: np.ndarray
    recorded_v: np.ndarray
    recorded_path: np.ndarray
    ego_size: tuple[float, float]
    opp_size: tuple[float, float]
    opp_kind: str
    mu: float
    obstructions: list[np.ndarray]
    scenery: dict[str, list[np.ndarray]]
    sensors: SensorView
    moments: list[Moment]
    summaries: dict[str, dict]
    causes: dict[str, StageCause] = field(default_factory=dict)
    label: str | None = None
    focus: int = 0

    @property
    def avoided(self) -> bool:
        return bool(self.outcome["avoided"])

    @property
    def onboard_in_use(self) -> bool:
        """Whether a fitted stage listens to the onboard sensor set."""
        return listens_onboard(self.config)

    @property
    def v2x_in_use(self) -> bool:
        """Whether a fitted stage listens to V2X."""
        return self.config.has_pb

    @property
    def headline(self) -> str:
        """The title of every picture: the case and its crash cause (or that it was avoided)."""
        if self.avoided:
            return f"Case {self.case_id}: crash avoided"
        if not self.stages:
            return f"Case {self.case_id}: crash (no system fitted)"
        return f"Case {self.case_id}: crash cause {self.label}"

    @property
    def configuration_line(self) -> str:
        """System, sensor set, thresholds, friction and the outcome in one line."""
        parts = [SYSTEM_TITLES[self.config.system]]
        if self.onboard_in_use:  # the effective sensor: the preset and what was changed of it
            changed = [f"{n}={format_value(v)}" for n, v in self.config.differences().items() if n.startswith("onboard.")]
            parts.append(f"sensor set {self.config.sensor_set}" + (f" ({', '.join(changed)})" if changed else ""))
        if self.config.has_pb:
            parts.append(f"V2X TTC {self.config.pb.ttc_threshold_s:g} s")
        parts.append(f"\u03bc {self.mu:.2f}")
        o = self.outcome
        if self.avoided:
            stop = next((m for m in self.moments if m.key == "standstill"), None)
            parts.append(f"avoided (standstill at {stop.t:.2f} s)" if stop else "avoided")
        else:
            parts.append(f"impact at {o['t_impact_s']:.2f} s, ego {o['ego_impact_speed_mps'] * 3.6:.1f} km/h, relative {o['rel_impact_speed_mps'] * 3.6:.1f} km/h")
        return ", ".join(parts)

    def stage_line(self, stage: str) -> str:
        """A stage's t*, activation and cause in one line."""
        summary = self.summaries[stage]
        t_star, t_fire = summary["t_star_s"], self.outcome[f"t_{stage}_s"]
        name = STAGE_SHORT[stage] if STAGE_SHORT[stage] == STAGE_TITLES[stage] else f"{STAGE_SHORT[stage]} ({STAGE_TITLES[stage]})"
        text = f"{name}, {self.config.value(f'{stage}.max_decel_mps2'):g} m/s\u00b2: t* {_when(t_star)}, activated {_when(t_fire)}"
        if stage in self.causes:
            cause = self.causes[stage]
            flags = ", ".join(sorted(cause.flags)) or "none"
            text += f", cause {cause.label} (flags: {flags})"
        return text


def listens_onboard(config: Configuration) -> bool:
    """Whether a fitted stage of ``config`` listens to the onboard sensor set."""
    return config.has_aeb or (config.has_pb and config.pb.detect == "v2x+onboard")


def _when(t: float) -> str:
    return f"{t:.2f} s" if math.isfinite(t) else "never"


def _first_index(mask: np.ndarray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if hits.size else None


def sensor_view(cases: CaseSet, i: int, config: Configuration, signals: dict[str, np.ndarray]) -> SensorView:
    """The sensor points and the line of sight at every recorded step (MODEL.md section 3)."""
    import shapely

    el, ol = float(cases.ego_length[i]), float(cases.opp_length[i])
    ego_pose = (signals["ego_x"], signals["ego_y"], signals["ego_psi"], el)
    opp_pose = (signals["opp_x"], signals["opp_y"], signals["opp_psi"], ol)
    # points on the centre lines, given as distances or fractions of the length from the front
    mount = centre_line_points(*ego_pose, config.onboard.mount_m)
    target = centre_line_points(*opp_pose, config.onboard.recognition_frac * ol)
    opp_frac = config.v2x.two_wheeler_antenna_frac if int(cases.opp_kind[i]) in _TWO_WHEELER_CODES else config.v2x.opp_antenna_frac
    ego_antenna = centre_line_points(*ego_pose, config.v2x.ego_antenna_frac * el)
    opp_antenna = centre_line_points(*opp_pose, opp_frac * ol)
    in_cone = in_sensor_cone(mount, target, signals["ego_psi"], config.onboard.fov_deg, config.onboard.range_m)

    steps = mount.shape[0]
    blocked = np.zeros(steps, dtype=bool)
    block_point = np.full((steps, 2), np.nan)
    polygons = [shapely.Polygon(poly) for poly in cases.obstructions_of(i)]
    if polygons:
        lines = shapely.linestrings(np.stack([mount, target], axis=1))
        obstacles = shapely.union_all(polygons)
        blocked = shapely.intersects(lines, obstacles)
        hits = np.flatnonzero(blocked)
        # every blocked line of sight cut in one call (a call per step took most of the story's time)
        points, owner = shapely.get_coordinates(shapely.intersection(lines[hits], obstacles), return_index=True)
        for k, crossing in zip(hits, np.split(points, np.cumsum(np.bincount(owner, minlength=hits.size))[:-1])):
            if crossing.shape[0]:
                nearest = np.argmin(np.hypot(crossing[:, 0] - mount[k, 0], crossing[:, 1] - mount[k, 1]))
                block_point[k] = crossing[nearest]
    return SensorView(mount, target, ego_antenna, opp_antenna, in_cone, np.asarray(blocked, dtype=bool), block_point)


def _moments(signals: dict[str, np.ndarray], outcome: dict, stages: tuple[str, ...], summaries: dict, onboard: bool, v2x: bool) -> list[Moment]:
    t = signals["t"]
    found: list[Moment] = []

    def add(key: str, label: str, k: int | None) -> None:
        if k is not None:
            found.append(Moment(key, label, float(t[k]), k))

    def at_time(value: float) -> int | None:
        if not math.isfinite(value):
            return None
        return _first_index(np.isclose(t, value, atol=1e-9, rtol=0.0))

    if onboard:
        add("det_onboard", "onboard detection", _first_index(signals["known_onboard"].astype(bool)))
    if v2x:
        add("det_v2x", "V2X detection", _first_index(signals["known_v2x"].astype(bool)))
    for stage in stages:
        add(f"t_star_{stage}", f"t* {STAGE_SHORT[stage]}", at_time(summaries[stage]["t_star_s"]))
        add(f"fire_{stage}", f"{STAGE_SHORT[stage]} activation", at_time(outcome[f"t_{stage}_s"]))
    last = len(t) - 1
    if not outcome["avoided"]:
        add("impact", "impact", last)
    else:
        braking = np.zeros_like(t, dtype=bool)
        for stage in stages:
            braking |= signals[f"{stage}_active"].astype(bool)
        stop = _first_index(braking & (signals["ego_v"] <= 0.0))
        if stop is not None:
            add("standstill", "standstill", stop)
        else:
            add("end", "end of the run", last)
    return sorted(found, key=lambda m: (m.k, m.key))


def system_cause(config: Configuration, causes: dict[str, StageCause]) -> str:
    """The system's crash-cause label from its stages' classifications (as the outcome table's ``cause``)."""
    if not causes:
        return NO_SYSTEM
    if config.system == "two-stage":
        return pair_label(causes["aeb"].primary, causes["pb"].primary)
    return next(iter(causes.values())).label


def signals_of(record: np.ndarray, stages: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The kernel's recording as named signals: the run's own, and each fitted stage's."""
    signals = {}
    for j, spec in enumerate(SIGNALS):
        stage = spec.name.split("_", 1)[0]
        if stage in STAGE_NAMES and stage not in stages:
            continue
        column = record[:, j]
        signals[spec.name] = column.astype(bool) if spec.unit == "bool" else column.copy()
    return signals


def outcome_of(row: np.ndarray) -> dict:
    """The outcome fields of an engine's output row, as a dict."""
    outcome = {f.name: float(row[OUTPUT_INDEX[f.name]]) for f in OUTCOME_FIELDS}
    outcome["avoided"] = bool(outcome["avoided"] > 0.5)
    return outcome


def case_story(cases: CaseSet, case: str | int, config: Configuration) -> CaseStory:
    """The story of one case (by id or index) with ``config``: one recording run of the kernel,
    the same code path as the batch run, so the causes are those of its outcome row."""
    i = case if isinstance(case, (int, np.integer)) else cases.index_of(case)
    i = int(i)
    row, record = record_pair(cases, i, config)
    stages = tuple(stage for stage, fitted in (("pb", config.has_pb), ("aeb", config.has_aeb)) if fitted)
    signals, outcome = signals_of(record, stages), outcome_of(row)
    mu = float(cases.mu[i])
    summaries = {stage: {name: float(row[summary_slot(stage, name)]) for name in SUMMARY_FIELDS} for stage in stages}
    causes: dict[str, StageCause] = {}
    label = None
    if not outcome["avoided"]:
        causes = {stage: stage_cause(summaries[stage], outcome[f"t_{stage}_s"], mu, stage, config) for stage in stages}
        label = system_cause(config, causes)
    n = int(cases.n_samples[i])
    source_case = cases.cases[i] if i < len(cases.cases) else None
    moments = _moments(signals, outcome, stages, summaries, listens_onboard(config), config.has_pb)
    # the sensor cone and V2X range are drawn at the first activation; without one, at the
    # first t* (when a stage should have fired), else at the end
    chosen = [m for m in moments if m.key.startswith("fire_")] or [m for m in moments if m.key.startswith("t_star_")]
    focus = moments.index(chosen[0]) if chosen else len(moments) - 1
    return CaseStory(
        case_id=str(cases.case_ids[i]),
        config=config,
        outcome=outcome,
        signals=signals,
        stages=stages,
        recorded_t=float(cases.t0[i]) + cases.dt * np.arange(n),
        recorded_v=np.array(cases.ego_v[i, :n]),
        recorded_path=np.stack([cases.ego_x[i, :n], cases.ego_y[i, :n]], axis=1),
        ego_size=(float(cases.ego_length[i]), float(cases.ego_width[i])),
        opp_size=(float(cases.opp_length[i]), float(cases.opp_width[i])),
        opp_kind=PARTICIPANT_KINDS[int(cases.opp_kind[i])],
        mu=mu,
        obstructions=[np.array(poly) for poly in cases.obstructions_of(i)],
        scenery=dict(source_case.scenery) if source_case is not None else {},
        sensors=sensor_view(cases, i, config, signals),
        moments=moments,
        summaries=summaries,
        causes=causes,
        label=label,
        focus=focus,
    )


@dataclass(frozen=True)
class GalleryChoice:
    """One case standing for one crash cause of one configuration (see :func:`gallery_stories`).

    Attributes:
        cause: the crash-cause key (the outcome table's ``cause``; its label is ``story.label``).
        count: how many crashes of the configuration have that cause.
        story: the case's story.
    """

    cause: str
    count: int
    story: CaseStory


def _rows_of(outcomes: pd.DataFrame, config: Configuration) -> pd.DataFrame:
    """The outcome rows of one configuration (matched on the configuration's columns)."""
    mask = pd.Series(True, index=outcomes.index)
    for key, value in config.describe().items():  # None: the setting does not apply to the system
        if key in outcomes.columns and value is not None:
            column = outcomes[key]
            if isinstance(value, float):
                mask &= ((column.astype(float) - value).abs() < 1e-9).fillna(False)
            else:
                mask &= (column.astype(object) == value).fillna(False)
    return outcomes[mask]


def representatives(outcomes: pd.DataFrame, config: Configuration) -> list[tuple[str, str, int]]:
    """(cause key, case_id, count) per crash cause of one configuration: most frequent first
    (ties in the order of the labels), first case."""
    rows = _rows_of(outcomes, config)
    crashes = rows[~rows["avoided"].astype(bool)]
    if crashes.empty or "cause" not in crashes.columns:
        return []
    by_cause = crashes.assign(cause=crashes["cause"].astype(str)).groupby("cause", sort=False)["case_id"]
    first, counts = by_cause.first(), by_cause.size()
    ordered = sorted(counts.items(), key=lambda item: (-item[1], cause_label(item[0])))
    return [(cause, str(first[cause]), int(count)) for cause, count in ordered]


def gallery_stories(outcomes: pd.DataFrame, cases: CaseSet, configs: Iterable[Configuration],
                    max_per_config: int | None = None) -> list[tuple[Configuration, list[GalleryChoice]]]:
    """Per configuration, the story of one case per crash cause of its outcome rows (most
    frequent cause first, the first case in case order), from the fast engine's recording."""
    result = []
    for config in configs:
        chosen = representatives(outcomes, config)
        if max_per_config is not None:
            chosen = chosen[:max_per_config]
        result.append((config, [GalleryChoice(cause, count, case_story(cases, case_id, config)) for cause, case_id, count in chosen]))
    return result
