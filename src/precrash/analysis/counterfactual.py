"""Counterfactual crash causes: re-simulate each crash with one cause removed (docs/causes.md).

The rule-based analysis (:mod:`.causes`) names the condition that was binding; this module asks
whether removing it would have saved the crash. Every crash that a configuration does not avoid
is simulated again once per *removal*, with everything else as it was:

- ``det``: the stages' sensors see the opponent from the first step (setting
  ``<stage>.ideal_detection``: no occlusion, range, field of view or V2X loss);
- ``tte``, ``ttc``, ``ego_a``: the trigger condition switched off (``<stage>.use_tte``,
  ``<stage>.use_ttc``, ``<stage>.use_ego_accel``);
- ``fri_known``: the plan knows the road's friction (``plant.friction_known``);
- ``fri_1``: the road's friction raised to 1 (a case transform);
- ``ste``: both participants' paths straightened from the start of the TTC window (heading held,
  speed profile kept; a case transform);
- ``opp_a``: the opponent's speed held constant from the first step at which a stage knows it
  (a case transform).

Where no single removal saves a crash, pairs and then triples of the causes of
:data:`COMBINED` are tried (Friction as ``fri_1``): at most :data:`MAX_RUNS_PER_CRASH` runs per
crash. Removals that cannot change a run (a condition that is already off, friction already 1, an
opponent never known) are not run and count as not saving it. The runs of a chunk of crashes are
one engine call per order (singles, pairs, triples).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..cases.caseset import CaseSet
from ..engine.layout import OUTPUT_INDEX, STAGE_NAMES, summary_slot
from ..systems.brakes import Configuration

#: Every single removal, in the order of the outcome columns ``cf_saved_<removal>``.
REMOVALS: tuple[str, ...] = ("det", "tte", "ttc", "ego_a", "fri_known", "fri_1", "ste", "opp_a")
#: The causes that pairs and triples are made of (Friction as friction 1).
COMBINED: tuple[str, ...] = ("det", "tte", "ttc", "ego_a", "fri_1", "ste", "opp_a")
#: The largest set of removals tried.
MAX_ORDER = 3
#: Removals that change the case rather than the configuration.
CASE_TRANSFORMS: tuple[str, ...] = ("fri_1", "ste", "opp_a")
#: The transforms that change the motions: their transformed case is also replayed without a system
#: (does the crash happen at all without the cause?).
REPLAYED: tuple[str, ...] = ("ste", "opp_a")
#: The bound on re-simulations of one crash: every single removal and the replays, then every pair and
#: triple of COMBINED.
MAX_RUNS_PER_CRASH = len(REMOVALS) + len(REPLAYED) + math.comb(len(COMBINED), 2) + math.comb(len(COMBINED), 3)
#: The marker of a replay without a system in a task's removals.
NO_SYSTEM = "no_system"
#: Crashes searched per engine call of each order (bounds the memory of the transformed cases).
CRASH_CHUNK = 512

#: A function that runs (case index, configuration index) pairs: the kernel's ``run_kernel`` or
#: the reference engine in a loop; returns the output rows (layout.OUTPUT_FIELDS).
Runner = Callable[[CaseSet, list[Configuration], np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Crash:
    """One crash to explain: the case, its configuration and what the factual run says."""

    case: int  # index in the case set
    config: int  # index in the configurations
    k_impact: int  # step of the simulated impact
    k_known: int  # first step at which a fitted stage knows the opponent (-1: never)


@dataclass
class Answer:
    """What the re-simulations say about one crash."""

    saved: dict[str, bool | None]  # per single removal; None: it cannot change the run
    replay_crash: dict[str, bool | None] = dataclasses.field(default_factory=dict)  # per REPLAYED: crash without a system
    order: int | None = None  # size of the smallest set of removals that saves it (None: none within the bound)
    sets: list[tuple[str, ...]] = dataclasses.field(default_factory=list)  # every set of that size that saves it
    runs: int = 0


def crash_of(row: np.ndarray, case: int, config_index: int, t0: float, dt: float) -> Crash:
    """A :class:`Crash` from a factual output row of a crash."""
    k_impact = int(round((row[OUTPUT_INDEX["t_impact_s"]] - t0) / dt))
    known = [row[summary_slot(stage, "t_known_s")] for stage in STAGE_NAMES]
    finite = [t for t in known if np.isfinite(t)]
    k_known = int(round((min(finite) - t0) / dt)) if finite else -1
    return Crash(case, config_index, k_impact, k_known)


def _fitted(config: Configuration):
    return [getattr(config, stage) for stage in STAGE_NAMES if getattr(config, f"has_{stage}")]


def applicable(config: Configuration, cases: CaseSet, crash: Crash) -> tuple[str, ...]:
    """The removals that can change this crash's run (the others leave it as it was)."""
    stages = _fitted(config)
    i = crash.case
    mu = float(cases.mu[i])
    found = []
    for name in REMOVALS:
        if name == "det":
            ok = any(not s.ideal_detection for s in stages)
        elif name == "tte":
            ok = any(s.use_tte for s in stages)
        elif name == "ttc":
            ok = any(s.use_ttc for s in stages)
        elif name == "ego_a":
            ok = any(s.use_ego_accel for s in stages)
        elif name == "fri_known":
            ok = not config.plant.friction_known and any(mu * config.plant.g_mps2 < s.max_decel_mps2 for s in stages)
        elif name == "fri_1":
            ok = mu < 1.0
        elif name == "ste":
            ok = True
        else:  # opp_a: only while known, and only where the recording goes on (past it the speed is held anyway)
            ok = 0 <= crash.k_known < int(cases.n_samples[i]) - 1
        if ok:
            found.append(name)
    return tuple(found)


def removed_configuration(config: Configuration, removals: Sequence[str]) -> Configuration:
    """The configuration with the setting removals of ``removals`` applied (on every fitted stage)."""
    fields = {"det": ("ideal_detection", True), "tte": ("use_tte", False), "ttc": ("use_ttc", False),
              "ego_a": ("use_ego_accel", False)}
    if NO_SYSTEM in removals:
        return dataclasses.replace(config, system="none")
    changes: dict[str, object] = {}
    for name in removals:
        if name in fields:
            field, value = fields[name]
            changes.update({f"{stage}.{field}": value for stage in STAGE_NAMES if getattr(config, f"has_{stage}")})
        elif name == "fri_known":
            changes["plant.friction_known"] = True
    return config.with_settings(changes) if changes else config


def steering_window_start(config: Configuration, k_contact: int, k_impact: int, dt: float) -> int:
    """First step of the straightening: the start of the TTC window (the largest TTC threshold of the
    fitted stages) before the earlier of the recorded contact ``k_contact`` and the simulated impact."""
    threshold = max(s.ttc_threshold_s for s in _fitted(config))
    return max(0, min(k_contact, k_impact) - int(math.floor(threshold / dt + 1e-9)))


def _straighten(x: np.ndarray, y: np.ndarray, psi: np.ndarray, s: np.ndarray, k0: int) -> None:
    """From sample k0 on, the path is the straight line along the heading at k0 (in place): the
    same arc lengths, so the same speed profile."""
    x0, y0, psi0 = float(x[k0]), float(y[k0]), float(psi[k0])
    ahead = s[k0:] - s[k0]
    x[k0:] = x0 + ahead * math.cos(psi0)
    y[k0:] = y0 + ahead * math.sin(psi0)
    psi[k0:] = psi0


def _hold_speed(x, y, psi, v, a, s, n: int, k_known: int, dt: float) -> None:
    """From sample k_known on, the opponent keeps its speed at k_known along its path (in place);
    past the path's end it goes straight on along the last heading."""
    xs, ys, psis, ss = x[:n].copy(), y[:n].copy(), psi[:n].copy(), s[:n].copy()
    held = float(v[k_known])
    want = ss[k_known] + held * dt * np.arange(x.shape[0] - k_known)
    inside = want <= ss[-1]
    extra = want - ss[-1]
    x[k_known:] = np.where(inside, np.interp(want, ss, xs), xs[-1] + extra * math.cos(psis[-1]))
    y[k_known:] = np.where(inside, np.interp(want, ss, ys), ys[-1] + extra * math.sin(psis[-1]))
    psi[k_known:] = np.where(inside, np.interp(want, ss, psis), psis[-1])
    v[k_known:] = held
    a[k_known:] = 0.0


def transform_case(cases: CaseSet, row: int, removals: Sequence[str], config: Configuration, crash: Crash) -> None:
    """Apply the case transforms of ``removals`` to row ``row`` of ``cases`` (a private copy), in place:
    friction 1, then the straightening, then the held opponent speed."""
    n = int(cases.n_samples[row])
    if "fri_1" in removals:
        cases.mu[row] = max(float(cases.mu[row]), 1.0)
    opp_s = cases.opp_s[row].copy()  # the arc lengths, which neither transform changes
    if "ste" in removals:
        k0 = steering_window_start(config, int(cases.k_contact[row]), crash.k_impact, cases.dt)
        if k0 < n:
            _straighten(cases.ego_x[row], cases.ego_y[row], cases.ego_psi[row], cases.ego_s[row], k0)
            _straighten(cases.opp_x[row], cases.opp_y[row], cases.opp_psi[row], opp_s, k0)
    if "opp_a" in removals and 0 <= crash.k_known < n:
        _hold_speed(cases.opp_x[row], cases.opp_y[row], cases.opp_psi[row], cases.opp_v[row], cases.opp_a[row],
                    opp_s, n, crash.k_known, cases.dt)


def _variant_runs(cases: CaseSet, configs: Sequence[Configuration], crashes: Sequence[Crash],
                  tasks: Sequence[tuple[int, tuple[str, ...]]], run: Runner) -> np.ndarray:
    """Run every task (crash index, removals) in one engine call; returns ``avoided`` per task."""
    rows: list[int] = []  # case index of each row of the variant case set
    row_of: dict[tuple[int, tuple[str, ...]], int] = {}
    config_list: list[Configuration] = []
    config_of: dict[tuple[int, tuple[str, ...]], int] = {}
    pair_case, pair_config = [], []
    for crash_index, removals in tasks:
        crash = crashes[crash_index]
        shape = tuple(r for r in removals if r in CASE_TRANSFORMS)
        key = (crash_index if shape else -1 - crash.case, shape)  # untransformed: one row per case
        if key not in row_of:
            row_of[key] = len(rows)
            rows.append(crash.case)
        settings = tuple(r for r in removals if r not in CASE_TRANSFORMS)
        ckey = (crash.config, settings)
        if ckey not in config_of:
            config_of[ckey] = len(config_list)
            config_list.append(removed_configuration(configs[crash.config], settings))
        pair_case.append(row_of[key])
        pair_config.append(config_of[ckey])
    variants = cases.subset(rows)  # its arrays are copies: the transforms change them in place
    variants = dataclasses.replace(variants, mu=variants.mu.copy())
    for (crash_index, shape), row in row_of.items():
        if shape:
            crash = crashes[crash_index]
            transform_case(variants, row, shape, configs[crash.config], crash)
    variants = dataclasses.replace(variants)  # a fresh object: no arc lengths cached from before the transforms
    out = run(variants, config_list, np.asarray(pair_case, dtype=np.int64), np.asarray(pair_config, dtype=np.int64))
    return out[:, OUTPUT_INDEX["avoided"]] > 0.5


def explain(cases: CaseSet, configs: Sequence[Configuration], crashes: Sequence[Crash], run: Runner) -> list[Answer]:
    """Search every crash: the single removals, then (where none saves it) pairs, then triples."""
    answers: list[Answer] = []
    for start in range(0, len(crashes), CRASH_CHUNK):
        answers += _explain_chunk(cases, configs, crashes[start:start + CRASH_CHUNK], run)
    return answers


def _explain_chunk(cases: CaseSet, configs: Sequence[Configuration], crashes: Sequence[Crash], run: Runner) -> list[Answer]:
    usable = [applicable(configs[c.config], cases, c) for c in crashes]
    answers = [Answer(saved={name: (False if name in use else None) for name in REMOVALS},
                      replay_crash={name: None for name in REPLAYED}) for use in usable]
    open_ = list(range(len(crashes)))
    for order in range(1, MAX_ORDER + 1):
        tasks = []
        for index in open_:
            names = usable[index] if order == 1 else tuple(r for r in COMBINED if r in usable[index])
            tasks += [(index, combo) for combo in itertools.combinations(names, order)]
            if order == 1:
                tasks += [(index, (name, NO_SYSTEM)) for name in REPLAYED if name in usable[index]]
        if not tasks:
            break
        avoided = _variant_runs(cases, configs, crashes, tasks, run)
        for (index, combo), saved in zip(tasks, avoided):
            answer = answers[index]
            answer.runs += 1
            if NO_SYSTEM in combo:
                answer.replay_crash[combo[0]] = not bool(saved)
                continue
            if order == 1:
                answer.saved[combo[0]] = bool(saved)
            if saved:
                answer.order = order
                answer.sets.append(combo)
        open_ = [index for index in open_ if answers[index].order is None]
    return answers


def set_text(sets: Sequence[tuple[str, ...]]) -> str:
    """The sets as stored in ``cf_sets``: removals joined by '+', sets by '|' ('' for none)."""
    return "|".join("+".join(combo) for combo in sets)


def explain_case(cases: CaseSet, i: int, config: Configuration, row: np.ndarray, run: Runner) -> Answer | None:
    """The counterfactual answer for case ``i`` whose factual output row is ``row`` (None: avoided
    or no system fitted)."""
    if row[OUTPUT_INDEX["avoided"]] > 0.5 or not (config.has_aeb or config.has_pb):
        return None
    crash = crash_of(row, i, 0, float(cases.t0[i]), cases.dt)
    return explain(cases, [config], [crash], run)[0]


def answer_lines(answer: Answer) -> list[str]:
    """The answer as the lines of ``--why``."""
    lines = []
    for name in REMOVALS:
        saved = answer.saved[name]
        text = "cannot change the run" if saved is None else ("avoided" if saved else "crash")
        if answer.replay_crash.get(name) is not None:
            text += ", " + ("a crash" if answer.replay_crash[name] else "no crash") + " without a system"
        lines.append(f"    {REMOVAL_WORDS[name]:<46} {text}")
    if answer.order is None:
        lines.append(f"    no set of up to {MAX_ORDER} removals avoids it ({answer.runs} runs)")
    else:
        sets = "; ".join(" + ".join(combo) for combo in answer.sets)
        lines.append(f"    smallest saving set{'s' if len(answer.sets) > 1 else ''} ({answer.order}): {sets}  ({answer.runs} runs)")
    return lines


#: What each removal does, in words (``--why``).
REMOVAL_WORDS: dict[str, str] = {
    "det": "det: sensors see the opponent from the start",
    "tte": "tte: 'no time to evade' switched off",
    "ttc": "ttc: TTC threshold switched off",
    "ego_a": "ego_a: ego-acceleration gate switched off",
    "fri_known": "fri_known: the plan knows the friction",
    "fri_1": "fri_1: road friction 1",
    "ste": "ste: both paths straight in the TTC window",
    "opp_a": "opp_a: opponent speed held once known",
}
