"""The kernel and the reference agree on every run, with no tolerance but impact speeds.

Every comparison asks for the same avoided flag, the same activation step of each stage, the
same impact step, impact speeds within 1e-6 m/s, and the same causes (``cause``, ``cause_aeb``,
``cause_pb`` and every ``flag_*`` column). The same holds between a case and the same case
moved by a rigid motion (rotated, translated up to 10 km, its clock shifted). The default run
compares samples (:func:`behaviour_sample`: a case of every kind of run the kernel finds); the
full sets run under ``@pytest.mark.slow``.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from factories import varied_cases
from precrash.cases.builders import crossing_case
from precrash.cases.caseset import CaseSet
from precrash.simulation import simulate_configurations
from precrash.systems.brakes import configure
from precrash.vocabulary import cause_label
from rigid import move_case

#: Every system of the default run (MODEL.md section 5), on the paper's sensor set.
SYSTEMS = {
    "none": dict(system="none"),
    "aeb": dict(system="aeb", sensor_set="1R1V"),
    "v2x": dict(system="v2x", v2x_ttc_s=2.0),
    "two-stage": dict(system="two-stage", sensor_set="1R1V", v2x_ttc_s=1.5),
}
#: Options off the default path: each switches on a branch of the model.
VARIANTS = {
    "two-stage 1V 1.25 s": dict(system="two-stage", sensor_set="1V", v2x_ttc_s=1.25),
    "aeb known friction, no TTE": dict(system="aeb", sensor_set="1R1V", friction_known=True, tte=False),
    "v2x detected onboard too": dict(system="v2x", v2x_ttc_s=1.5, pb_detect_onboard=True),
    "two-stage 5R1V friction circle": dict(system="two-stage", sensor_set="5R1V", v2x_ttc_s=2.0, friction_circle=True),
    "aeb Scanlon-like": dict(system="aeb", sensor_set="1R1V", aeb_ttc_threshold_s=1.0, onboard_delay_s=0.25),
    "v2x lossy channel": dict(system="v2x", v2x_ttc_s=2.0, v2x_penetration_rate=0.7, v2x_message_interval_s=0.1,
                              v2x_pdr_at_range=0.5, v2x_track_timeout_s=0.2, v2x_seed=3),
    # the counterfactual removals' settings (docs/causes.md)
    "two-stage ideal detection, gates off": dict(system="two-stage", sensor_set="1V", v2x_ttc_s=2.0, aeb_ideal_detection=True,
                                                 pb_ideal_detection=True, aeb_use_ttc=False, pb_use_ego_accel=False),
    "aeb no TTC, no ego acceleration": dict(system="aeb", sensor_set="1R1V", aeb_use_ttc=False, aeb_use_ego_accel=False),
}
TIMES = ("t_impact_s", "t_pb_s", "t_aeb_s")
SPEEDS = ("ego_impact_speed_mps", "opp_impact_speed_mps", "rel_impact_speed_mps")


@pytest.fixture(scope="module")
def varied300() -> list:
    """300 random cases: turning and accelerating participants, obstructions, low friction."""
    return varied_cases(300, seed=11)


def steps(outcomes: pd.DataFrame, t0: np.ndarray, dt: float) -> pd.DataFrame:
    """Impact and activation times as steps on each run's own grid (-1: none)."""
    return pd.DataFrame({
        column: np.where(np.isnan(times := outcomes[column].to_numpy()), -1, np.rint((times - t0) / dt)).astype(np.int64)
        for column in TIMES
    })


def assert_same_runs(a: pd.DataFrame, b: pd.DataFrame, t0_a: np.ndarray, t0_b: np.ndarray, dt: float) -> None:
    """Same outcome, activation and impact steps, causes; impact speeds within 1e-6 m/s."""
    assert len(a) == len(b)
    a, b = a.reset_index(drop=True), b.reset_index(drop=True)
    np.testing.assert_array_equal(a["avoided"].to_numpy(), b["avoided"].to_numpy(), err_msg=str(a.loc[a["avoided"] != b["avoided"], "case_id"].tolist()))
    pd.testing.assert_frame_equal(steps(a, t0_a, dt), steps(b, t0_b, dt))
    for column in SPEEDS:
        np.testing.assert_allclose(a[column], b[column], rtol=0.0, atol=1e-6, equal_nan=True, err_msg=column)
    causes = ["cause", "cause_aeb", "cause_pb"] + [c for c in a.columns if c.startswith("flag_")]
    pd.testing.assert_frame_equal(a[causes], b[causes])


def compare_engines(cases: CaseSet, config) -> pd.DataFrame:
    kernel = simulate_configurations(cases, [config], engine="kernel")
    reference = simulate_configurations(cases, [config], engine="reference")
    assert_same_runs(kernel, reference, cases.t0, cases.t0, cases.dt)
    # same clock in both engines: the times themselves are equal, not only their steps
    for column in TIMES:
        np.testing.assert_array_equal(kernel[column].to_numpy(), reference[column].to_numpy(), err_msg=column)
    return kernel


def moved(cases: list, seed: int) -> list:
    """Each case rotated by any angle, translated up to 10 km and its clock shifted."""
    rng = np.random.default_rng(seed)
    out = []
    for case in cases:
        distance, direction = rng.uniform(0.0, 10_000.0), rng.uniform(-math.pi, math.pi)
        shift = (distance * math.cos(direction), distance * math.sin(direction))
        out.append(move_case(case, rng.uniform(-math.pi, math.pi), shift, rng.uniform(-1e5, 1e5)))
    return out


def behaviour_sample(cases: CaseSet, config, spread: int = 8) -> CaseSet:
    """A few cases of ``cases`` that between them show every behaviour the kernel finds there
    with ``config``: for each kind of run (avoided or not, ``cause``, ``cause_aeb``,
    ``cause_pb``, which stages fired) its shortest case, then for each cause flag set in some
    run and in none of those, its shortest case, then ``spread`` cases evenly over the set.

    The kernel runs the whole set in a fraction of a second; the reference then compares far
    more kinds of run per second than on evenly spaced cases (on the default set with the
    2-stage brake, 25 kinds against 7 in 40 evenly spaced cases)."""
    outcomes = simulate_configurations(cases, [config], engine="kernel").reset_index(drop=True)
    assert outcomes["case_id"].tolist() == list(cases.case_ids)
    fired = outcomes[["t_aeb_s", "t_pb_s"]].notna()
    kinds = outcomes[["avoided", "cause", "cause_aeb", "cause_pb"]].astype(object).fillna("-").join(fired)
    by_length = np.argsort(cases.n_samples, kind="stable")
    chosen: list[int] = []
    for _, members in kinds.iloc[by_length].groupby(list(kinds.columns), sort=True, dropna=False):
        chosen.append(int(members.index[0]))
    for flag in (column for column in outcomes.columns if column.startswith("flag_")):
        shown = outcomes[flag].to_numpy(dtype=bool)
        if shown.any() and not shown[chosen].any():
            chosen.append(int(next(i for i in by_length if shown[i])))
    chosen += np.linspace(0, len(cases) - 1, spread).astype(int).tolist()
    return cases.subset(np.unique(chosen))


# -- the default case set -------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_engines_equal_on_default_sample(default_cases, name):
    config = configure(**SYSTEMS[name])
    compare_engines(behaviour_sample(default_cases, config), config)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_engines_equal_on_whole_default_set(default_cases, name):
    compare_engines(default_cases, configure(**SYSTEMS[name]))


# -- 300 varied cases -----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def varied300_set(varied300) -> CaseSet:
    return CaseSet.from_cases(varied300, strict=True)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_engines_equal_on_varied_sample(varied300_set, name):
    config = configure(**SYSTEMS[name])
    outcomes = compare_engines(behaviour_sample(varied300_set, config), config)
    if name != "none":  # a real test: each fitted system avoids some and fails some
        assert 0 < outcomes["avoided"].sum() < len(outcomes)


@pytest.mark.parametrize("name", list(VARIANTS))
def test_engines_equal_with_options(varied300_set, name):
    config = configure(**VARIANTS[name])
    compare_engines(behaviour_sample(varied300_set, config), config)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SYSTEMS) + list(VARIANTS))
def test_engines_equal_on_all_varied(varied300, name):
    compare_engines(CaseSet.from_cases(varied300, strict=True), configure(**{**SYSTEMS, **VARIANTS}[name]))


# -- rigid motions --------------------------------------------------------------------------------
def compare_moved(cases: list, config, seed: int) -> None:
    original = CaseSet.from_cases(cases, strict=True)
    shifted = CaseSet.from_cases(moved(cases, seed), strict=True)
    assert np.array_equal(original.n_samples, shifted.n_samples)
    assert np.array_equal(original.k_contact, shifted.k_contact)
    kernel = compare_engines(shifted, config)
    assert_same_runs(kernel, simulate_configurations(original, [config], engine="kernel"), shifted.t0, original.t0, original.dt)


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_engines_equal_on_moved_sample(varied300, name):
    compare_moved(varied300[2::15], configure(**SYSTEMS[name]), seed=5)


def test_engines_equal_on_moved_default_sample(default_cases):
    cases = [default_cases.cases[i] for i in range(3, len(default_cases), 40)]
    compare_moved(cases, configure(**SYSTEMS["two-stage"]), seed=6)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SYSTEMS) + list(VARIANTS))
def test_engines_equal_on_all_moved(varied300, name):
    compare_moved(varied300, configure(**{**SYSTEMS, **VARIANTS}[name]), seed=7)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_engines_equal_on_moved_default_set(default_cases, name):
    compare_moved(list(default_cases.cases), configure(**SYSTEMS[name]), seed=8)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    index=st.integers(0, 299),
    angle=st.floats(-math.pi, math.pi),
    x=st.floats(-10_000.0, 10_000.0),
    y=st.floats(-10_000.0, 10_000.0),
    time_shift=st.floats(-1e5, 1e5),
    name=st.sampled_from(["aeb", "v2x", "two-stage"]),
)
def test_outcomes_invariant_under_rigid_motions(varied300, index, angle, x, y, time_shift, name):
    case = varied300[index]
    config = configure(**SYSTEMS[name])
    original = CaseSet.from_cases([case], strict=True)
    shifted = CaseSet.from_cases([move_case(case, angle, (x, y), time_shift)], strict=True)
    for engine in ("kernel", "reference"):
        assert_same_runs(
            simulate_configurations(shifted, [config], engine=engine),
            simulate_configurations(original, [config], engine=engine),
            shifted.t0, original.t0, original.dt,
        )


# -- issue 18: 70 m/s against 70 m/s ----------------------------------------------------------------
def test_fast_crossing_is_the_same_in_both_engines():
    """At 6.04 s the footprints are 1.4e-10 m apart (the opponent's rear just clears the ego's
    side): no overlap, so no crash at that step (MODEL.md section 2: the first step at which
    they overlap). The reference used to count gaps below 1e-9 m as overlaps."""
    cases = CaseSet.from_cases([crossing_case("x", 252, 252)], strict=True)
    for name in SYSTEMS:
        outcomes = compare_engines(cases, configure(**SYSTEMS[name]))
        if name in ("aeb", "two-stage"):
            assert bool(outcomes["avoided"].iloc[0])


# -- the kernel's recording mode (what pictures and --why show) ------------------------------------
@pytest.mark.parametrize("name", ["aeb", "two-stage"])
def test_kernel_recording_equals_reference_signals(varied300, name):
    """The kernel's recording (stories, pictures, --why) has the reference's per-step signals:
    every condition flag equal, continuous signals equal to rounding."""
    from precrash.analysis.story import case_story
    from precrash.engine.reference import simulate_case

    cases = CaseSet.from_cases(varied300[3:300:25], strict=True)
    config = configure(**SYSTEMS[name])
    outcomes = simulate_configurations(cases, [config], engine="kernel")
    for i in range(len(cases)):
        story = case_story(cases, i, config)
        reference = simulate_case(cases, i, config, record=True).signals
        assert set(reference) <= set(story.signals)
        for signal, values in reference.items():
            mine = story.signals[signal]
            assert mine.shape == values.shape, signal
            if values.dtype == bool:
                np.testing.assert_array_equal(mine, values, err_msg=signal)
            else:
                np.testing.assert_allclose(mine, values.astype(float), rtol=1e-9, atol=1e-6, err_msg=signal)
        assert story.label == (None if outcomes["avoided"].iloc[i] else cause_label(outcomes["cause"].iloc[i]))
