"""Study files: validation (a typo names the key and the allowed ones), ranges, presets, resolved form."""

from __future__ import annotations

import subprocess
import sys
import tomllib

import pytest

from precrash.errors import InputError
from precrash.study import load_study, preset, preset_names
from precrash.study.model import study_from_dict
from precrash.study.sweep import plan_configurations

from .conftest import small_study


def write(tmp_path, text: str):
    path = tmp_path / "study.toml"
    path.write_text(text)
    return path


def test_a_typo_in_a_sweep_key_names_the_key_and_the_allowed_ones(tmp_path):
    path = write(tmp_path, 'name = "x"\n[[sweep]]\nlabel = "a"\nsytems = ["aeb"]\n')
    with pytest.raises(InputError) as error:
        load_study(path)
    message = str(error.value)
    assert str(path) in message
    assert "unknown key 'sytems' in sweep[1]" in message
    assert "allowed keys: label, systems, sensor_sets, parameters" in message


def test_a_typo_at_the_top_level_and_in_the_cases_table(tmp_path):
    with pytest.raises(InputError, match=r"unknown key 'sed'; allowed keys: name, description, seed, cases, parameters, injury, sweep"):
        study_from_dict(small_study(sed=3))
    bad = small_study()
    bad["cases"] = {"sorce": "default"}
    with pytest.raises(InputError, match=r"unknown key 'sorce' in cases; allowed keys: source, paper_filter, case_ids"):
        study_from_dict(bad)


def test_a_typo_in_a_setting_name_gets_did_you_mean():
    bad = small_study()
    bad["sweep"][0]["parameters"] = {"aeb.ttc_treshold_s": [1.0]}
    with pytest.raises(InputError, match=r"sweep\[1\]\.parameters: unknown setting 'aeb.ttc_treshold_s'; did you mean aeb.ttc_threshold_s"):
        study_from_dict(bad)
    bad["sweep"][0]["parameters"] = {"aeb_ttc_threshold_s": [1.0]}  # the Python spelling: not in study files
    with pytest.raises(InputError, match=r"unknown setting 'aeb_ttc_threshold_s'; did you mean aeb.ttc_threshold_s\?"):
        study_from_dict(bad)


@pytest.mark.parametrize(
    "change, expected",
    [
        ({"systems": ["abs"]}, "unknown system 'abs'"),
        ({"sensor_sets": ["2R"]}, "unknown sensor set '2R'"),
        ({"v2x_ttc_s": {"start": 2.0, "stop": 1.0, "step": 0.5}}, "range stop 1.0 is below its start 2.0"),
        ({"v2x_ttc_s": {"start": 1.0, "stopp": 2.0, "step": 0.5}}, "unknown key 'stopp' in a range"),
        ({"parameters": {"aeb.max_decel_mps2": 50.0}}, "aeb.max_decel_mps2 = 50.0 is above its maximum 20.0"),
        ({"friction_known": True, "parameters": {"plant.friction_known": True}}, "the sweep key 'friction_known' and parameters.plant.friction_known set the same setting"),
        ({"parameters": {"plant.friction_circle": 1.0}}, "plant.friction_circle expects true or false"),
        ({"parameters": {"pb.detect": "radar"}}, "pb.detect expects one of 'v2x' or 'v2x\\+onboard'"),
        ({"friction_known": "maybe"}, "plant.friction_known expects true or false"),
    ],
)
def test_bad_values_are_errors_that_name_the_key(change, expected):
    bad = small_study()
    bad["sweep"][0].update(change)
    with pytest.raises(InputError, match=expected):
        study_from_dict(bad)


def test_ranges_expand_inclusively_and_without_rounding_noise():
    study = small_study()
    study["sweep"][0]["parameters"] = {"aeb": {"ttc_threshold_s": {"start": 0.5, "stop": 1.5, "step": 0.1}}}  # TOML's dotted key
    study["sweep"][0]["v2x_ttc_s"] = {"start": 1.0, "stop": 2.0, "num": 3}
    parsed = study_from_dict(study)
    assert parsed.sweep[0].parameters["aeb.ttc_threshold_s"] == [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5]
    assert parsed.sweep[0].parameters["pb.ttc_threshold_s"] == [1.0, 1.5, 2.0]
    assert list(parsed.sweep[0].parameters) == ["pb.ttc_threshold_s", "aeb.ttc_threshold_s"]  # convenience keys first


def test_the_resolved_study_loads_back_equal_and_keeps_its_hash(tmp_path):
    study = study_from_dict(small_study())
    path = write(tmp_path, study.to_toml())
    again = load_study(path)
    assert again == study
    assert again.study_hash() == study.study_hash()
    assert study_from_dict(small_study(seed=2)).study_hash() != study.study_hash()


def test_a_file_source_is_relative_to_the_study_file(tmp_path):
    (tmp_path / "cases.npz").write_bytes(b"")
    study = small_study()
    study["cases"] = {"source": "cases.npz"}
    path = write(tmp_path, "")
    import tomli_w

    path.write_text(tomli_w.dumps(study))
    assert load_study(path).cases.source == str((tmp_path / "cases.npz").resolve())


def test_the_paper_preset_is_the_papers_grid():
    assert "paper" in preset_names()
    planned = plan_configurations(preset("paper"))
    labels = [p.label for p in planned]
    # 3 AEB (one per sensor set: the V2X TTC does not apply) + 9 V2X + 9 2-stage + known friction + Scanlon.
    assert len(planned) == 23
    assert labels[:4] == ["AEB 1V", "AEB 1R/1V", "AEB 5R/1V", "V2X partial brake 1V, V2X TTC 2 s"]
    assert "2-stage brake 5R/1V, V2X TTC 1.25 s" in labels
    assert labels[-2] == "AEB 1R/1V (known friction, no TTE)"
    scanlon = planned[-1].configuration
    assert (scanlon.aeb.ttc_threshold_s, scanlon.onboard.delay_s, scanlon.aeb.delay_s) == (1.0, 0.25, 0.12)
    assert planned[-1].label == "AEB 1R/1V (aeb.ttc_threshold_s=1, onboard.delay_s=0.25)"
    known = planned[-2].configuration
    assert known.plant.friction_known and not known.aeb.use_tte


def test_an_unknown_preset_lists_the_presets():
    from precrash.errors import ConfigurationError

    with pytest.raises(ConfigurationError, match="unknown preset 'papr'; presets: .*paper"):
        preset("papr")


def test_the_cli_reports_a_typo_in_one_line_with_exit_code_2(tmp_path):
    path = write(tmp_path, 'name = "x"\n[[sweep]]\nlabel = "a"\nsystems = ["aeb"]\nsensor_set = ["1V"]\n')
    done = subprocess.run(
        [sys.executable, "-m", "precrash.cli", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True, text=True,
    )
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "unknown key 'sensor_set' in sweep[1]" in lines[0] and "sensor_sets" in lines[0]
    assert not (tmp_path / "out").exists()


def test_the_preset_toml_is_valid_toml_with_comments():
    from importlib import resources

    text = (resources.files("precrash") / "study" / "presets" / "paper.toml").read_text()
    assert tomllib.loads(text)["name"] == "paper"
