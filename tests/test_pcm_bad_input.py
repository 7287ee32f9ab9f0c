"""Bad PCM input: one clear error or rejection naming file, table, case, column and row."""

from __future__ import annotations

import shutil

import pytest

from pcm_helpers import (
    BAD_COLUMNS_MDB,
    CASE_IDS,
    LEGACY_CSV,
    LEGACY_MDB,
    V5_CSV,
    V5_SQLITE,
    case_is,
    copy_folder,
    edit_rows,
    read_csv,
    run_cli,
    set_value,
    write_csv,
)
from precrash.cases.pcm import read_pcm
from precrash.cases.pcm_tables import mdbtools_available
from precrash.errors import InputError

BACKENDS = ["access-parser"] + (["mdbtools"] if mdbtools_available() else [])


def _rejection(rejected, case_id):
    hits = [r for r in rejected if r.case_id == case_id]
    assert len(hits) == 1, rejected
    return hits[0].reason


def _loads_others(cases, bad):
    assert [c.case_id for c in cases] == [c for c in CASE_IDS if c != bad]


# -- damaged or incomplete files: nothing can be read -------------------------------------------
@pytest.fixture()
def truncated_mdb(tmp_path):
    """The shared fixture's truncated file: the first 60 % of the bytes of pcm_legacy.mdb."""
    data = LEGACY_MDB.read_bytes()
    path = tmp_path / "pcm_legacy_truncated.mdb"
    path.write_bytes(data[: len(data) * 60 // 100])
    assert path.stat().st_size == 373555
    return path


@pytest.mark.parametrize("backend", BACKENDS)
def test_truncated_access_file_is_one_clear_error(truncated_mdb, backend):
    with pytest.raises(InputError) as error:
        read_pcm(truncated_mdb, backend=backend)
    assert str(error.value) == f"file {truncated_mdb}: the file is truncated or damaged: 373555 bytes is not a whole number of 4096-byte pages"


@pytest.mark.parametrize("backend", BACKENDS)
def test_access_file_cut_on_a_page_boundary_is_an_error_too(tmp_path, backend):
    data = LEGACY_MDB.read_bytes()
    path = tmp_path / "cut.mdb"
    path.write_bytes(data[: 4096 * 92])  # inside the dynamics pages, a whole number of pages
    with pytest.raises(InputError) as error:
        read_pcm(path, backend=backend)
    message = str(error.value)
    assert message.startswith(f"file {path}, table ")
    assert ("cannot read" in message) or ("damaged" in message)


def test_not_an_access_file(tmp_path):
    path = tmp_path / "notes.mdb"
    path.write_text("hello")
    with pytest.raises(InputError, match="not a Microsoft Access database"):
        read_pcm(path)


def test_not_an_sqlite_file(tmp_path):
    path = tmp_path / "cases.sqlite"
    path.write_bytes(b"\x00" * 4096)
    with pytest.raises(InputError, match=r"^file .*cases.sqlite: .*SQLite"):
        read_pcm(path)


@pytest.mark.parametrize("backend", BACKENDS)
def test_missing_column_psi_names_table_and_column(backend):
    with pytest.raises(InputError) as error:
        read_pcm(BAD_COLUMNS_MDB, backend=backend)
    assert (error.value.file, error.value.table, error.value.column) == (str(BAD_COLUMNS_MDB), "dynamics", "PSI")
    assert "missing column PSI in dynamics" in str(error.value)


@pytest.mark.parametrize("table", ["participant_data", "dynamics"])
def test_missing_required_table(tmp_path, table):
    folder = copy_folder(V5_CSV, tmp_path)
    (folder / f"{table}.csv").unlink()
    with pytest.raises(InputError, match=f"no table {table}"):
        read_pcm(folder)


def test_dynamics_of_neither_layout(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    header, rows = read_csv(folder / "dynamics.csv")
    write_csv(folder / "dynamics.csv", ["CASE", *header[1:]], rows)
    with pytest.raises(InputError, match="neither PCM layout"):
        read_pcm(folder)


def test_malformed_csv_row_names_the_row(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    with (folder / "global_data.csv").open("a") as handle:
        handle.write("9000003,0,0\n")
    with pytest.raises(InputError) as error:
        read_pcm(folder)
    assert str(error.value).startswith(f"file {folder / 'global_data.csv'}, table global_data, row 4 (line 5): the row has 3 fields")


# -- bad values: the case is rejected, the others load ------------------------------------------
def test_non_numeric_value_rejects_its_case_only(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    [row] = edit_rows(folder / "dynamics.csv", lambda r: r["FALL"] == "9000001" and r["STEP"] == "1.5", set_value("XPOS", "12,5"))
    cases, rejected = read_pcm(folder)
    _loads_others(cases, "9000001")
    assert _rejection(rejected, "9000001") == (
        f"file {folder / 'dynamics.csv'}, table dynamics, case 9000001, column XPOS, row {row} (line {row + 1}): '12,5' is not a finite number"
    )


def test_empty_value_rejects_its_case(tmp_path):
    folder = copy_folder(V5_CSV, tmp_path)
    [row] = edit_rows(folder / "participant_data.csv", case_is("1000232", "CASEID"), set_value("LENGTH", ""))
    cases, rejected = read_pcm(folder)
    _loads_others(cases, "1000232")
    assert _rejection(rejected, "1000232") == (
        f"file {folder / 'participant_data.csv'}, table participant_data, case 1000232, column LENGTH, row {row} (line {row + 1}): the value is empty"
    )


def test_case_with_one_participant_is_rejected(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    edit_rows(folder / "participant_data.csv", lambda r: r["FALL"] == "9000002" and r["BETNR"] == "2", lambda r: None)
    edit_rows(folder / "dynamics.csv", lambda r: r["FALL"] == "9000002" and r["BETNR"] == "2", lambda r: None, first_only=False)
    cases, rejected = read_pcm(folder)
    _loads_others(cases, "9000002")
    assert _rejection(rejected, "9000002") == (
        f"file {folder / 'participant_data.csv'}, table participant_data, case 9000002, column BETNR, row 5 (line 6): "
        "the case has one participant (1); a crash needs two"
    )


def test_time_not_increasing_names_the_row(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    [row] = edit_rows(folder / "dynamics.csv", lambda r: r["FALL"] == "1000232" and r["BETNR"] == "2" and r["STEP"] == "2.5", set_value("STEP", "2.48"))
    cases, rejected = read_pcm(folder)
    _loads_others(cases, "1000232")
    assert _rejection(rejected, "1000232") == (
        f"file {folder / 'dynamics.csv'}, table dynamics, case 1000232, column STEP, row {row} (line {row + 1}): "
        "time is not increasing for participant 2: 2.48 s follows 2.49 s"
    )


def test_repeated_time_is_not_increasing(tmp_path):
    folder = copy_folder(V5_CSV, tmp_path)
    [row] = edit_rows(folder / "dynamics.csv", lambda r: r["CASEID"] == "9000002" and r["TIME"] == "0.01", set_value("TIME", "0"))
    _, rejected = read_pcm(folder)
    reason = _rejection(rejected, "9000002")
    assert f"column TIME, row {row} (line {row + 1}): time is not increasing for participant 1: 0 s follows 0 s" in reason


def test_unknown_type_code_is_rejected(tmp_path):
    folder = copy_folder(V5_CSV, tmp_path)
    [row] = edit_rows(folder / "participant_data.csv", lambda r: r["CASEID"] == "9000001" and r["PARTID"] == "2", set_value("PARTTYPE", "7"))
    cases, rejected = read_pcm(folder)
    _loads_others(cases, "9000001")
    assert _rejection(rejected, "9000001") == (
        f"file {folder / 'participant_data.csv'}, table participant_data, case 9000001, column PARTTYPE, row {row} (line {row + 1}): "
        "unknown PCM type code 7 of participant 2 (known: 0 car, 1 pedestrian, 2 motorcycle, 3 bicycle, 4 truck)"
    )


def test_obstruction_with_two_points_is_rejected(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    removed = edit_rows(folder / "view_object.csv", lambda r: r["FALL"] == "9000001" and r["POINTNO"] in ("3", "4"), lambda r: None, first_only=False)
    assert removed == [8, 9]
    cases, rejected = read_pcm(folder)
    _loads_others(cases, "9000001")
    assert _rejection(rejected, "9000001") == (
        f"file {folder / 'view_object.csv'}, table view_object, case 9000001, column LINENO, row 6 (line 7): "
        "line 1: obstruction 1 has 2 distinct points; a polygon needs at least 3"
    )


def test_friction_out_of_range_is_rejected(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    [row] = edit_rows(folder / "participant_data.csv", lambda r: r["FALL"] == "9000001" and r["BETNR"] == "1", set_value("MUE", "0"))
    _, rejected = read_pcm(folder)
    assert _rejection(rejected, "9000001").endswith(f"case 9000001, column MUE, row {row} (line {row + 1}): friction 0 out of (0, 2]")


def test_rows_without_a_case_id_are_listed(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    [row] = edit_rows(folder / "dynamics.csv", lambda r: r["FALL"] == "9000002", set_value("FALL", ""))
    cases, rejected = read_pcm(folder)
    assert [c.case_id for c in cases] == CASE_IDS  # 9000002 still has 250 ego samples
    reasons = {r.case_id: r.reason for r in rejected}
    assert reasons[""].startswith(f"file {folder / 'dynamics.csv'}, table dynamics, column FALL, row {row} (line {row + 1}): 1 row(s) without a usable FALL")


def test_every_case_bad_raises_with_the_reasons(tmp_path):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    edit_rows(folder / "participant_data.csv", lambda r: True, set_value("TYPEPCM", "x"), first_only=False)
    with pytest.raises(InputError) as error:
        read_pcm(folder)
    message = str(error.value)
    assert message.startswith(f"file {folder}: no case could be read (3 rejected): ")
    assert "column TYPEPCM, row 1 (line 2): 'x' is not a finite number" in message


def test_sqlite_with_a_text_in_a_number_column(tmp_path):
    import sqlite3

    path = tmp_path / "pcm.sqlite"
    shutil.copy(V5_SQLITE, path)
    path.chmod(0o644)
    with sqlite3.connect(path) as connection:
        connection.execute("UPDATE dynamics SET POSY = 'n/a' WHERE CASEID = '9000002' AND PARTID = 2 AND TIME = 1.0")
        (rowid,) = connection.execute("SELECT rowid FROM dynamics WHERE CASEID = '9000002' AND PARTID = 2 AND TIME = 1.0").fetchone()
    cases, rejected = read_pcm(path)
    _loads_others(cases, "9000002")
    assert _rejection(rejected, "9000002") == f"file {path}, table dynamics, case 9000002, column POSY, row {rowid}: 'n/a' is not a finite number"


# -- the command line: exit code 2, one line, no traceback --------------------------------------
def test_cli_truncated_file_exits_2_without_traceback(truncated_mdb, capsys):
    code, out, err = run_cli(["cases", "info", str(truncated_mdb)], capsys)
    assert code == 2 and out == ""
    assert err == f"error: file {truncated_mdb}: the file is truncated or damaged: 373555 bytes is not a whole number of 4096-byte pages\n"


def test_cli_missing_column_exits_2(capsys):
    code, _, err = run_cli(["cases", "info", str(BAD_COLUMNS_MDB)], capsys)
    assert code == 2 and err.startswith("error: file ") and "column PSI: missing column PSI in dynamics" in err
    assert "Traceback" not in err and err.count("\n") == 1


def test_cli_lists_rejected_cases_and_loads_the_others(tmp_path, capsys):
    folder = copy_folder(LEGACY_CSV, tmp_path)
    edit_rows(folder / "participant_data.csv", lambda r: r["FALL"] == "9000001" and r["BETNR"] == "2", set_value("TYPEPCM", "9"))
    code, out, _ = run_cli(["cases", "info", str(folder)], capsys)
    assert code == 0
    assert out.splitlines()[0] == f"{folder}: 2 cases admitted, 1 rejected"
    assert "rejected 9000001" in out and "unknown PCM type code 9" in out and "column TYPEPCM, row 4" in out
