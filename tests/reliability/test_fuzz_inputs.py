"""Every fuzzed input of every format this suite owns loads, or gives one line naming the file.

The inputs are those of ``benchmarks/fuzz_all.py`` (``tests/fuzz_formats.py``: PCM CSV and SQLite,
trajectory tables, case stores, OpenSCENARIO, openPASS, legacy openPASS, study files), drawn by
hypothesis; ``benchmarks/fuzz_all.py`` runs 10,000 of them with time and memory watched
(docs/reliability.md).
"""

from __future__ import annotations

import random
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzz_formats import FORMATS, outcome

#: Examples per format in the default run (the campaign script runs thousands).
EXAMPLES = 15


@pytest.mark.parametrize("name", sorted(FORMATS))
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_fuzzed_input_loads_or_is_one_line_naming_the_file(name, seed):
    make, load = FORMATS[name]
    with tempfile.TemporaryDirectory() as folder:
        path = make(random.Random(seed), Path(folder))
        kind, message = outcome(load, path)
    assert kind in ("ok", "clean"), message


def test_a_duplicated_pcm_column_is_named(tmp_path):
    import shutil

    from fuzz_formats import PCM_CSV
    from precrash.cases.sources import load_cases
    from precrash.errors import InputError

    folder = tmp_path / "pcm"
    shutil.copytree(PCM_CSV, folder)
    dynamics = folder / "dynamics.csv"
    lines = dynamics.read_text().splitlines()
    header = lines[0].split(",")
    assert "POSX" in [h.strip('"').upper() for h in header]
    position = [h.strip('"').upper() for h in header].index("POSY")
    header[position] = "POSX"
    dynamics.write_text("\n".join([",".join(header)] + lines[1:]) + "\n")
    with pytest.raises(InputError, match=r"file .*dynamics.csv, table dynamics, column POSX: the column name appears twice"):
        load_cases(str(folder))


def test_one_bad_record_rejects_its_case_not_the_store(tmp_path):
    import io
    import json
    import zipfile

    import numpy as np

    from precrash.cases.sources import default_cases, load_cases
    from precrash.cases.store import save_cases

    path = tmp_path / "cases.npz"
    save_cases(default_cases()[:3], path)
    with zipfile.ZipFile(path) as archive:
        arrays = {n[:-4]: np.load(io.BytesIO(archive.read(n))) for n in archive.namelist()}
    meta = json.loads(arrays["meta"].tobytes())
    meta["cases"][1]["ego"]["length_m"] = "long"
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez_compressed(path, **arrays)
    cases = load_cases(str(path))
    assert len(cases) == 2 and [r.case_id for r in cases.rejected] == [meta["cases"][1]["case_id"]]
    assert "ego.length_m is not a number" in cases.rejected[0].reason


def test_an_empty_case_store_is_one_line_not_aborted(tmp_path, capsys):
    from precrash.cli import main

    path = tmp_path / "empty.npz"
    path.write_bytes(b"")
    with pytest.raises(SystemExit) as exit_:
        main(["cases", "info", str(path)])
    assert exit_.value.code == 2
    assert capsys.readouterr().err == f"error: file {path}: the file is empty, not a case store\n"


def test_a_participant_of_1e308_m_is_rejected_not_a_numpy_overflow(recwarn):
    """Found by the campaign: a PCM width of 1e308 m passed and overflowed the footprint arithmetic."""
    from dataclasses import replace

    from precrash.cases.sources import default_cases
    from precrash.errors import InputError

    case = default_cases()[0]
    wide = replace(case, opponent=replace(case.opponent, width_m=1e308))
    with pytest.raises(InputError, match=r"table opponent, case SYN0001, column width_m: width_m 1e\+308 m is more than 100 m"):
        wide.validate()
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_an_obstruction_vertex_beyond_the_coordinate_bound_is_rejected(recwarn):
    import numpy as np

    from precrash.cases.model import validate_polygon
    from precrash.errors import InputError

    with pytest.raises(InputError, match=r"obstruction 1 has vertex 2 beyond 1e\+07 m"):
        validate_polygon(np.array([[0.0, 0.0], [1e308, 0.0], [1.0, 1.0]]), 0)
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)]


def test_a_store_claiming_gigabytes_in_a_small_file_is_refused_before_reading(tmp_path):
    """ego and opp each under the per-array bound, together over the decoded budget: a zip of
    zeros is 1/1000 of its size, so the budget is checked on the headers, before any allocation."""
    import io
    import zipfile

    import numpy as np

    from fuzz_formats import _claim_shapes
    from precrash.cases.sources import default_cases, load_cases
    from precrash.cases.store import save_cases
    from precrash.errors import InputError

    path = tmp_path / "cases.npz"
    save_cases(default_cases()[:2], path)
    with zipfile.ZipFile(path) as archive:
        arrays = {n[:-4]: np.load(io.BytesIO(archive.read(n))) for n in archive.namelist()}
    buffer = io.BytesIO()
    np.savez(buffer, **{name: arrays[name] for name in ("ego", "opp", "mu_series", "meta")})
    path.write_bytes(_claim_shapes(buffer.getvalue(), b"15000000", 2))  # 2 x 360 MB of int32
    with pytest.raises(InputError, match=rf"file {path}: the arrays hold more than 512 MiB decoded"):
        load_cases(str(path))


@pytest.mark.parametrize("line", ["[units]\nlength = {}", "[units]\nspeed = [1]", "[reference]\npoint = {}", "[reference]\npoint = []"])
def test_a_mapping_value_of_the_wrong_toml_type_is_one_line(tmp_path, line):
    """Found by the campaign: a TOML table as a unit raised TypeError (unhashable type: 'dict')."""
    import shutil

    from fuzz_formats import TRAJECTORY_TABLES
    from precrash.cases.sources import load_cases
    from precrash.errors import InputError

    folder = tmp_path / "tables"
    shutil.copytree(TRAJECTORY_TABLES, folder)
    (folder / "mapping.toml").write_text(line + "\n")
    with pytest.raises(InputError, match=r"mapping.toml: \[(units|reference)\] \w+ = .* is not one of"):
        load_cases(str(folder))
