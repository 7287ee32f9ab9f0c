"""One default per setting, everywhere (issue 26, item 1).

- Every configuration of every shipped preset is what :func:`precrash.simulate` gives with the
  settings the preset states for it: the same configuration object and the same outcome rows,
  every column, exactly (the ``paper`` preset on the whole default set, the others on its first
  cases). A value a preset hid from the labels would fail it.
- ``precrash simulate``, ``--why``, ``show``, ``export``, ``ncap``, :func:`precrash.simulate`,
  :func:`precrash.plot_case`, :func:`configure` and a study file resolve the same configuration
  for the same options, with no options at all too.
- Every setting names where its default comes from; ``precrash settings`` and docs/model.md say
  it, and the lateral acceleration of the TTE manoeuvre comes from the calibration.
"""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

import precrash
from cli_support import run_cli
from precrash.cases.caseset import DEFAULT_DT_S
from precrash.cases.sources import default_cases as default_case_list
from precrash.cases.store import save_cases
from precrash.cases.synthetic import calibration as cal
from precrash.study import preset
from precrash.study.model import preset_names, study_from_dict
from precrash.study.sweep import plan_configurations
from precrash.systems.brakes import Configuration, configure
from precrash.systems.components import SOURCES, Plant
from precrash.systems.parameters import SETTINGS
from precrash.systems.sensors import SENSOR_SETS
from precrash.vocabulary import format_value

#: The paper preset's study is run once per session and worker (tests/conftest.py), shared with study/test_paper_preset.py.
pytestmark = pytest.mark.xdist_group("paper-preset")

DOCS = Path(__file__).parents[1] / "docs"
#: Cases of the other presets' sources that the comparison runs (the paper preset runs whole):
#: the prediction preset's ctrv and intent models take about 0.1 s a run on the default set.
OTHER_PRESET_CASES = 8


def keywords(settings) -> dict:
    """Flat names and values as the Python keywords of :func:`precrash.simulate`."""
    return {SETTINGS[name].keyword: value for name, value in settings}


#: The only settings a preset may hold in its study-wide ``parameters`` (which no label shows):
#: options that add columns to every run and change no outcome of the model.
STUDY_WIDE_OPTIONS = {"causes.counterfactual"}


def stated(planned, study) -> dict:
    """What a configuration's label and variant say (its sweep's settings that apply), and the
    study-wide options of :data:`STUDY_WIDE_OPTIONS`."""
    return keywords(planned.parameters) | keywords(study.parameters.items())


def assert_preset_rows(study, runs: pd.DataFrame, cases) -> int:
    """For every configuration of ``study``: the resolved configuration and the outcome rows of
    :func:`precrash.simulate` with what the study states equal the study's. Returns how many."""
    planned = plan_configurations(study)
    assert planned and sorted(runs["config"].unique()) == [p.index for p in planned]
    for p in planned:
        asked = stated(p, study)
        assert configure(p.system, p.sensor_set, **asked) == p.configuration, p.label
        mine = precrash.simulate(cases, p.system, p.sensor_set, progress=False, **asked)
        theirs = runs[runs["config"] == p.index].sort_values("case_index")
        columns = [c for c in mine.columns if c != "config"]
        assert set(columns) <= set(theirs.columns)
        pd.testing.assert_frame_equal(mine[columns].reset_index(drop=True), theirs[columns].reset_index(drop=True),
                                      check_exact=True, obj=p.label)
    return len(planned)


def test_every_paper_configuration_is_what_simulate_gives_on_the_default_set(paper_preset):
    study = paper_preset.study
    cases = precrash.load_cases(study.cases.source, paper_filter=study.cases.paper_filter)
    assert study.cases.source == "default" and len(cases) == paper_preset.manifest["cases"]["n_cases"]
    assert assert_preset_rows(study, paper_preset.runs, cases) == 23
    # the AEB of the overall grid is plainly `precrash simulate default --system aeb --paper-filter`
    aeb = next(p for p in plan_configurations(study) if p.label == "AEB 1R/1V")
    assert aeb.parameters == () and aeb.configuration == configure("aeb")


@pytest.mark.parametrize("name", [n for n in preset_names() if n != "paper"])
def test_every_configuration_of_the_other_presets_is_what_simulate_gives(name):
    study = preset(name)
    data = study.resolved()
    data.pop("sensitivity", None)  # a sensitivity preset: its sweeps are the base configurations its design varies
    data["cases"]["case_ids"] = [f"SYN{i:04d}" for i in range(1, OTHER_PRESET_CASES + 1)] if study.cases.source == "default" else None
    small = study_from_dict(data)
    cases = precrash.load_cases(small.cases.source, paper_filter=small.cases.paper_filter, case_ids=small.cases.case_ids)
    if study.cases.source != "default":
        small = study_from_dict({**data, "cases": {**data["cases"], "case_ids": [str(i) for i in cases.case_ids[:OTHER_PRESET_CASES]]}})
        cases = cases.subset(range(min(OTHER_PRESET_CASES, len(cases))))
    results = precrash.run_study(small, workers=1, progress=False, report=False)
    assert assert_preset_rows(small, results.runs, cases) == len(plan_configurations(study))


@pytest.mark.parametrize("name", preset_names())
def test_a_preset_states_no_default(name):
    """A preset holds what it sweeps or changes on purpose: no single value that is the default."""
    study = preset(name)
    assert set(study.parameters) <= STUDY_WIDE_OPTIONS, "a model setting of every configuration belongs in a sweep, where labels show it"
    restated = [n for n, v in study.parameters.items() if v == SETTINGS[n].default]
    for sweep in study.sweep:
        restated += [f"{sweep.label}: {n}" for n, v in sweep.parameters.items() if not isinstance(v, list) and v == SETTINGS[n].default]
    assert not restated


# -- every entry point resolves the same configuration ---------------------------------------------------
class Resolved(Exception):
    """Raised by a spy once it has seen the configuration: the entry point need not go on."""


@pytest.fixture(scope="module")
def two_cases(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("one-default") / "two.npz"
    save_cases(default_case_list()[:2], path)
    return str(path)


@pytest.fixture
def seen(monkeypatch):
    """The configurations each entry point hands to the layer below it, by entry point."""
    import precrash.analysis.timeline as timeline
    import precrash.export as export
    import precrash.report.case_plot as case_plot
    import precrash.simulation as simulation

    found: dict[str, list[Configuration]] = {}
    state = {"entry": ""}
    real_simulate = simulation.simulate_configurations

    def simulate_configurations(cases, configs, **options):
        found.setdefault(state["entry"], []).extend(configs)
        if state["entry"] == "why":  # --why explains after the simulation: let it run
            return real_simulate(cases, configs, **options)
        raise Resolved

    def explain(cases, case_id, config):
        found.setdefault("why-timeline", []).append(config)
        return ""

    def story_of(cases, case_id, system="two-stage", sensor_set="1R1V", *, config=None, **options):
        found.setdefault(state["entry"], []).append(config if config is not None else configure(system, sensor_set, **options))
        raise Resolved

    def export_runs(cases, case_ids, configs, out, **options):
        found.setdefault(state["entry"], []).extend(configs)
        raise Resolved

    monkeypatch.setattr(simulation, "simulate_configurations", simulate_configurations)
    monkeypatch.setattr(timeline, "explain", explain)
    monkeypatch.setattr(case_plot, "story_of", story_of)
    monkeypatch.setattr(export, "export_runs", export_runs)

    def enter(entry: str, call) -> Configuration:
        state["entry"] = entry
        try:
            call()
        except Resolved:
            pass
        (config,) = found[entry]
        return config

    return enter, found


#: The same configuration as CLI options, as keywords of the API and as a study sweep.
OPTIONS = {
    "defaults": ([], {}, {"systems": ["two-stage"]}),
    "aeb": (["--system", "aeb", "--sensor-set", "1V", "--friction-known", "--prediction", "ca",
             "--set", "aeb.delay_s=0.2", "--set", "evasion.lat_accel_mps2=4.5"],
            dict(system="aeb", sensor_set="1V", friction_known=True, prediction_model="ca", aeb_delay_s=0.2, evade_lat_accel_mps2=4.5),
            {"systems": ["aeb"], "sensor_sets": ["1V"], "friction_known": True,
             "parameters": {"prediction.model": "ca", "aeb.delay_s": 0.2, "evasion.lat_accel_mps2": 4.5}}),
    # (a setting that does not apply, such as evasion.* with --no-tte, is kept and noted by the
    # CLI and the API but not crossed by a study: every option here applies)
    "aeb no TTE": (["--system", "aeb", "--no-tte", "--set", "causes.steering_threshold_deg=12"],
                   dict(system="aeb", tte=False, steering_threshold_deg=12.0),
                   {"systems": ["aeb"], "tte": False, "parameters": {"causes.steering_threshold_deg": 12.0}}),
    "two-stage": (["--system", "two-stage", "--sensor-set", "5R1V", "--v2x-ttc", "1.5", "--set", "v2x.range_m=80"],
                  dict(system="two-stage", sensor_set="5R1V", v2x_ttc_s=1.5, v2x_range_m=80.0),
                  {"systems": ["two-stage"], "sensor_sets": ["5R1V"], "v2x_ttc_s": 1.5, "parameters": {"v2x.range_m": 80.0}}),
}


@pytest.mark.parametrize("name", list(OPTIONS))
def test_every_entry_point_resolves_the_same_configuration(name, seen, two_cases, capsys, tmp_path):
    enter, found = seen
    cli, api, sweep = OPTIONS[name]
    expected = configure(**api)

    def cli_run(*args):
        code, _, err = run_cli(capsys, *args)
        assert code == 0, err

    resolved = {
        "simulate": enter("simulate", lambda: cli_run("simulate", two_cases, *cli)),
        "why": enter("why", lambda: cli_run("simulate", two_cases, *cli, "--why", "SYN0001")),
        "show": enter("show", lambda: cli_run("show", two_cases, "SYN0001", *cli, "--out", str(tmp_path / "a.png"))),
        "ncap": enter("ncap", lambda: cli_run("ncap", "--family", "CCCscp", "--range", "StandardRange", *cli, "--out", str(tmp_path / "ncap"))),
        "precrash.simulate": enter("precrash.simulate", lambda: precrash.simulate(two_cases, **api)),
        "precrash.plot_case": enter("precrash.plot_case", lambda: precrash.plot_case(two_cases, "SYN0001", **api)),
        "study": plan_configurations(study_from_dict({"name": "one", "sweep": [{"label": "s", **sweep}]}))[0].configuration,
    }
    if api.get("system", "two-stage") != "none":  # export's own default system is none: the recorded cases
        export_cli = cli if "--system" in cli else ["--system", "two-stage", *cli]
        resolved["export"] = enter("export", lambda: cli_run("export", two_cases, *export_cli, "--out", str(tmp_path / "runs")))
    resolved["why (timeline)"] = found["why-timeline"][0]
    for entry, config in resolved.items():
        assert config == expected, entry
    if name == "defaults":
        plain = Configuration(system="two-stage", sensor_set="1R1V", onboard=SENSOR_SETS["1R1V"])
        assert expected == plain
        assert expected.evasion.lat_accel_mps2 == cal.EVADE_LAT_ACCEL_MPS2


def test_the_case_grid_is_the_simulation_step():
    assert DEFAULT_DT_S == Plant().dt_s == SETTINGS["plant.dt_s"].default


# -- where each default comes from ------------------------------------------------------------------------
def test_every_setting_names_where_its_default_comes_from():
    assert {spec.source for spec in SETTINGS.values()} <= set(SOURCES)
    assert SETTINGS["evasion.lat_accel_mps2"].source == "calibration"
    assert [n for n, s in SETTINGS.items() if s.source == "calibration"] == ["evasion.lat_accel_mps2"]
    assert SETTINGS["aeb.max_decel_mps2"].source == "paper" and SETTINGS["prediction.horizon_s"].source == "MODEL.md"


def test_the_settings_command_names_the_calibration_as_the_origin(capsys):
    code, stdout, _ = run_cli(capsys, "settings")
    assert code == 0
    (line,) = [line for line in stdout.splitlines() if line.startswith("evasion.lat_accel_mps2 ")]
    assert line.split()[1] == format_value(cal.EVADE_LAT_ACCEL_MPS2)
    assert line.endswith("default from: calibration (synthetic default set, synthetic_calibration.json)")
    by_name = {line.split()[0]: line for line in stdout.splitlines()}
    assert by_name["aeb.max_decel_mps2"].endswith("default from: paper")


def test_the_model_page_lists_every_default_and_its_origin():
    rows = {}
    for line in (DOCS / "model.md").read_text(encoding="utf-8").splitlines():
        match = re.match(r"^\| `([\w.]+)` \| ([^|]*) \| [^|]* \| ([^|]*) \|", line)
        if match:
            rows[match.group(1)] = (match.group(2).strip().strip('"'), match.group(3).strip())
    assert set(rows) == set(SETTINGS)
    for name, spec in SETTINGS.items():
        assert rows[name] == (format_value(spec.default), spec.source), name
