"""Fuzz campaign through the command line (issue 32): hostile settings, output paths, special
files, TOML, ids, data values, folders, XML, scheduler addresses and damaged manifests, each run
as ``precrash ARGS`` in a forked child under a 30 s alarm and a 2 GiB memory cap.

    python benchmarks/fuzz_cli.py [N] [--seed S] [--category NAME ...] [--out FILE]
    python benchmarks/fuzz_cli.py --show CATEGORY:I [--seed S]     # rebuild input I, print its command and result

N inputs per category (default 40). Input I of a category is drawn from
``Random(f"{S}-{category}-{I}")``, so ``--show`` rebuilds any one of them. Each child calls
``precrash.cli.main(ARGS)`` (the ``precrash`` script's entry point) with its standard output and
error sent to files; the campaign process has imported precrash and compiled the kernel first, so
a child starts in milliseconds. The child's address space is capped at 2 GiB more than it starts
with (``resource.setrlimit``), and an alarm ends it after 30 s.

Each input says what it expects (``accept`` or ``refuse``) and, where it can, how to check a
result. The table counts per category:

- **wrong result**: an accepted input whose result is checked and differs (the kernel against
  the reference engine for in-range settings; the cases read against those of the unmutated
  source for mapping files that still load);
- **traceback**: a Python traceback, an exit code other than 0 and 2, an error message of
  several lines or longer than 2,500 characters, a raw control character in the output, or a
  Python warning (numpy's, matplotlib's) printed;
- **hang**: the 30 s alarm fired;
- **over 2 GB**: a MemoryError, or a peak resident memory (``ru_maxrss``) over 2 GB;
- **silent**: an input that must be refused (a value outside its range, an output that cannot
  be written, a special file, a partial mapping, a damaged value) but ran to exit code 0 with no
  rejection.

Exit code 1 when any count but "inputs" is not 0. The table is printed and written to FILE
(default ``results/fuzz_cli.md``).
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import math
import os
import random
import re
import resource
import shutil
import signal
import socket
import sys
import tempfile
import time
import traceback
from collections.abc import Callable
from pathlib import Path

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_name, "1")
os.environ["NUMBA_THREADING_LAYER"] = "workqueue"  # GNU OpenMP ends a process that forks after using it

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
DATA = ROOT / "tests" / "data"

TIME_LIMIT_S = 30
MEMORY_LIMIT_BYTES = 2 * 1024**3
MAX_ERROR_CHARS = 2500
COLUMNS = ("inputs", "wrong result", "traceback", "hang", "over 2 GB", "silent")


@dataclasses.dataclass
class Input:
    """One command line and what it must do: ``accept`` (exit 0) or ``refuse`` (exit 2, one
    line, or a rejected case where ``rejected`` is set); ``check`` looks at an accepted result."""

    args: list[str]
    expect: str  # "accept", "refuse" or "either"
    note: str
    check: Callable[[str, str], str | None] | None = None  # (stdout, stderr) -> what is wrong, or None
    rejected: bool = False  # refusing means: the case is listed as rejected (exit 0)


# -- the inputs -------------------------------------------------------------------------------------
HOSTILE_NUMBERS = ["1e17", "1e308", "-1e308", "1e7", "nan", "inf", "-inf", "-0", "1e-320", "9" * 5000, "abc", "", "0x10",
                   "2147483648", "1e16", "-1"]


def _small_store(folder: Path) -> Path:
    path = folder / "small.npz"
    if not path.exists():
        from precrash.cases.builders import crossing_case
        from precrash.cases.store import save_cases

        save_cases([crossing_case(f"c{i}", 30 + 5 * i, 20 + 4 * i, duration_s=3.0) for i in range(3)], path, compact=False)
    return path


def _outcome_table(out: Path) -> str:
    import pandas as pd

    frame = pd.read_csv(out)
    keep = [c for c in ("case_id", "avoided", "cause", "t_aeb_s", "t_pb_s", "ego_impact_speed_mps") if c in frame]
    return frame[keep].round(6).to_csv(index=False)


def make_setting(rng: random.Random, folder: Path) -> Input:
    from precrash.systems.parameters import SETTINGS

    numeric = [s for s in SETTINGS.values() if s.kind in (int, float)]
    spec = rng.choice(numeric)
    low, high = float(spec.minimum), float(spec.maximum)
    choice = rng.random()
    if choice < 0.45:
        value = rng.choice(HOSTILE_NUMBERS)
    elif choice < 0.7:  # just outside a bound
        value = repr(rng.choice([high * (1 + 1e-6) + 1e-9, low - abs(low) * 1e-6 - 1e-9]))
    else:  # inside: at a bound or between
        value = repr(rng.choice([low, high, low + (high - low) * rng.random()]))
        if spec.kind is int:
            value = str(int(float(value)))
    try:
        number = float(value)
        inside = math.isfinite(number) and low <= number <= high and (spec.kind is float or number.is_integer())
    except ValueError:
        inside = False
    store = _small_store(folder)
    if not inside:
        return Input(["simulate", str(store), "--system", "two-stage", "--set", f"{spec.name}={value}"], "refuse", f"{spec.name}={value[:20]}")
    if spec.name == "plant.dt_s" and number < 1e-3:
        number, value = 1e-3, "0.001"  # the reference engine at 0.1 ms takes minutes: kept to 1 ms
    outs = {engine: folder / f"{engine}.csv" for engine in ("kernel", "reference")}

    def check(stdout: str, stderr: str) -> str | None:
        from precrash.cli import main

        buffer = io.StringIO()
        saved = sys.stderr
        try:
            sys.stderr = buffer
            main(["simulate", str(store), "--system", "two-stage", "--engine", "reference", "--set", f"{spec.name}={value}", "--out", str(outs["reference"])])
        except SystemExit as done:
            if done.code not in (0, None):
                return f"the reference engine refused what the kernel ran: {buffer.getvalue()[-200:]}"
        finally:
            sys.stderr = saved
        if _outcome_table(outs["kernel"]) != _outcome_table(outs["reference"]):
            return "kernel and reference engine differ"
        return None

    return Input(["simulate", str(store), "--system", "two-stage", "--set", f"{spec.name}={value}", "--out", str(outs["kernel"])],
                 "accept", f"{spec.name}={value[:20]}", check)


def make_v2x_ttc(rng: random.Random, folder: Path) -> Input:
    value = rng.choice(HOSTILE_NUMBERS + ["30", "0", "1.5", "30.0000001"])
    try:
        inside = 0 <= float(value) <= 30
    except ValueError:
        inside = False
    return Input(["simulate", str(_small_store(folder)), "--v2x-ttc", value], "accept" if inside else "refuse", f"--v2x-ttc {value[:20]}")


def make_output(rng: random.Random, folder: Path) -> Input:
    store = str(_small_store(folder))
    kind = rng.choice(["proc", "long", "long-folder", "fifo", "link", "folder", "file-parent", "suffix", "deep-new", "dev", "ok"])
    command = rng.choice(["simulate", "show", "convert", "plot", "run", "ncap", "export"])
    suffix = {"simulate": ".csv", "show": rng.choice([".svg", ".png", ".html"]), "convert": ".npz", "plot": ".png"}.get(command, "")
    name = f"o{suffix}"
    if kind == "proc":
        out = f"/proc/{name}"
    elif kind == "long":
        out = str(folder / ("n" * rng.choice([256, 300, 5000]) + suffix))
    elif kind == "long-folder":
        out = str(folder / ("d" * 300) / name)
    elif kind == "fifo":
        out = str(folder / f"fifo{suffix}")
        os.mkfifo(out)
    elif kind == "link":
        out = str(folder / f"link{suffix}")
        os.symlink(folder / f"target{suffix}", out)
    elif kind == "folder":
        out = str(folder / f"dir{suffix}")
        os.mkdir(out)
    elif kind == "file-parent":
        (folder / "plain").write_text("x")
        out = str(folder / "plain" / name)
    elif kind == "suffix":
        out = str(folder / rng.choice(["o.xlsx", "o", "o.CSV.bak"]))
    elif kind == "dev":
        out = f"/dev/null{suffix}" if suffix else "/dev/null"
    elif kind == "deep-new":
        out = str(folder / "a" / "b" / "c" / name)
    else:
        out = str(folder / name)
    folder_commands = {"run": ["run", str(_tiny_study(folder)), "--workers", "1", "--out"], "ncap": ["ncap", "--family", "CCFtap", "--range", "StandardRange", "--out"],
                       "export": ["export", store, "--format", "csv", "--out"]}
    if command in folder_commands:
        args = [*folder_commands[command], out]
        if kind in ("dev",):
            args[-1] = "/dev/null"
    else:
        args = {"simulate": ["simulate", store, "--out", out], "show": ["show", store, "c0", "--out", out],
                "convert": ["cases", "convert", store, out], "plot": ["cases", "plot", store, "--out", out]}[command]
    good = kind in ("ok", "deep-new") or (kind == "folder" and command in folder_commands)
    if kind == "suffix" and command in folder_commands:
        good = True  # a folder may have any name
    return Input(args, "accept" if good else "refuse", f"{command} {kind}")


def _tiny_study(folder: Path) -> Path:
    path = folder / "tiny.toml"
    if not path.exists():
        path.write_text(f'name = "tiny"\n[cases]\nsource = "{_small_store(folder)}"\n[[sweep]]\nlabel = "s"\nsystems = ["aeb"]\n')
    return path


def make_special(rng: random.Random, folder: Path) -> Input:
    kind = rng.choice(["fifo", "socket", "urandom", "zero", "folder-fifo", "folder-urandom", "study-source", "study-fifo"])
    suffix = rng.choice([".sqlite", ".xosc", ".npz", ".csv", ".toml", ".xml", ".db"])
    path = folder / f"z{suffix}"
    if kind in ("fifo", "study-source", "study-fifo"):
        os.mkfifo(path)
    elif kind == "socket":
        server = socket.socket(socket.AF_UNIX)
        server.bind(str(path))  # left bound: the child inherits nothing of it but the file
    elif kind in ("urandom", "zero"):
        os.symlink(f"/dev/{kind.replace('zero', 'zero')}", path)
    else:
        inner = folder / "data"
        inner.mkdir()
        shutil.copytree(DATA / "trajectory-tables", inner, dirs_exist_ok=True)
        target = inner / f"samples{'.csv' if suffix == '.csv' else suffix}"
        if kind == "folder-fifo":
            target.unlink(missing_ok=True)
            os.mkfifo(target)
        else:
            target.unlink(missing_ok=True)
            os.symlink("/dev/urandom", target)
        path = inner
    if kind == "study-source":
        study = folder / "s.toml"
        study.write_text(f'name = "s"\n[cases]\nsource = "{path}"\n[[sweep]]\nlabel = "s"\nsystems = ["aeb"]\n')
        return Input(["run", str(study), "--out", str(folder / "out")], "refuse", f"study source {suffix}")
    if kind == "study-fifo":
        fifo = folder / "study.toml"
        os.mkfifo(fifo)
        return Input(["run", str(fifo), "--out", str(folder / "out")], "refuse", "study file fifo")
    command = rng.choice([["cases", "info"], ["cases", "list"], ["simulate"]])
    return Input([*command, str(path)], "refuse", f"{kind} {suffix}")


def make_toml(rng: random.Random, folder: Path) -> Input:
    kind = rng.choice(["study-int", "mapping-int", "study-deep", "mapping-truncated", "mapping-empty", "study-bytes", "mapping-bytes",
                       "mapping-line-dropped"])
    tables = folder / "tt"
    shutil.copytree(DATA / "trajectory-tables", tables)
    mapping = tables / "mapping.toml"
    original = mapping.read_text()
    study = folder / "study.toml"
    base_study = f'name = "t"\nseed = 1\n[cases]\nsource = "{_small_store(folder)}"\n[[sweep]]\nlabel = "s"\nsystems = ["aeb"]\n'
    if kind == "study-int":
        study.write_text(base_study.replace("seed = 1", f"seed = {'9' * rng.choice([4301, 5000, 100000])}"))
        return Input(["run", str(study), "--out", str(folder / "out")], "refuse", kind)
    if kind == "study-deep":
        study.write_text(base_study + f"x = {'[' * rng.choice([200, 3000])}\n")
        return Input(["run", str(study), "--out", str(folder / "out")], "refuse", kind)
    if kind == "study-bytes":
        data = bytearray(base_study.encode())
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        study.write_bytes(bytes(data))
        return Input(["run", str(study), "--out", str(folder / "out")], "either", kind)
    if kind == "mapping-int":
        mapping.write_text(original + f"\n[sampling]\nmax_gap_s = {'9' * rng.choice([4301, 5000])}\n")
        return Input(["cases", "info", str(tables)], "refuse", kind)
    if kind == "mapping-empty":
        mapping.write_text(rng.choice(["", "\n", "# nothing\n"]))
        return Input(["cases", "list", str(tables)], "refuse", kind)
    if kind == "mapping-bytes":
        data = bytearray(original.encode())
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        mapping.write_bytes(bytes(data))
    elif kind == "mapping-truncated":
        mapping.write_text(original[: rng.randrange(len(original))])
    else:
        lines = original.splitlines()
        del lines[rng.randrange(len(lines))]
        mapping.write_text("\n".join(lines) + "\n")
    baseline = _listing(DATA / "trajectory-tables")

    def check(stdout: str, stderr: str) -> str | None:
        return None if stdout == baseline else "the cases read differ from those of the unmutated mapping"

    return Input(["cases", "list", str(tables)], "either", kind, check)


_LISTINGS: dict[str, str] = {}


def _listing(source: Path) -> str:
    if str(source) not in _LISTINGS:
        from precrash.cases.listing import case_line
        from precrash.cases.sources import load_cases
        from precrash.printable import printable

        cases = load_cases(str(source))
        lines = [printable(case_line(case)) for case in cases.cases] + [f"{r.case_id}  rejected: {r.reason}" for r in cases.rejected]
        _LISTINGS[str(source)] = "".join(f"{line}\n" for line in lines)
    return _LISTINGS[str(source)]


HOSTILE_IDS = ["\x1b]0;T\x07\x1b[2J", "\x1b[31mred", "tab\there", "emoji\U0001F600", "rtl\u202eevil", "nul\x00x", "bell\x07",
               "<svg onload=alert(1)>", "$\\frac{1}{0}$", "x" * 5000, "../../etc", "line\nbreak", "\x9bc1", "del\x7f", "&amp;&#0;",
               "\ud800surrogate"]


def make_id(rng: random.Random, folder: Path) -> Input:
    from precrash.cases.builders import crossing_case
    from precrash.cases.store import save_cases

    hostile = rng.choice(HOSTILE_IDS) + str(rng.randrange(100))
    case_id = hostile.encode("utf-8", "surrogatepass").decode("utf-8", "replace") if "\ud800" in hostile else hostile
    store = folder / "ids.npz"
    bad = crossing_case(case_id + "-bad", 40, 30, duration_s=3.0).replace(mu=-1.0)
    try:
        save_cases([crossing_case(case_id, 40, 30, duration_s=3.0), crossing_case("plain", 40, 30, duration_s=3.0), bad], store, compact=False)
    except Exception:  # noqa: BLE001 - an id the store refuses to write is not a CLI input
        store = folder / "ids-plain.npz"
        save_cases([crossing_case("plain", 40, 30, duration_s=3.0)], store, compact=False)
    command = rng.choice(["list", "info", "simulate", "show-svg", "show-html", "show-png", "show-missing"])
    if command.startswith("show"):
        suffix = {"show-svg": ".svg", "show-html": ".html", "show-png": ".png", "show-missing": ".svg"}[command]
        out = folder / f"picture{suffix}"
        shown = case_id if command != "show-missing" else case_id + "-missing"
        if "\x00" in shown:
            shown = shown.replace("\x00", "0")  # no NUL in an argument
        check = _valid_svg(out) if suffix == ".svg" and command != "show-missing" else None
        return Input(["show", str(store), shown, "--out", str(out)], "either", command, check)
    args = {"list": ["cases", "list"], "info": ["cases", "info"], "simulate": ["simulate"]}[command]
    return Input([*args, str(store)], "accept", command)


def _valid_svg(path: Path) -> Callable[[str, str], str | None]:
    def check(stdout: str, stderr: str) -> str | None:
        import xml.etree.ElementTree as ET

        try:
            ET.parse(path)
        except ET.ParseError as error:
            return f"the SVG is not valid XML: {error}"
        return None

    return check


VALUES = {"psi": ["1e308", "-1e308", "1e5", "inf"], "v": ["1e308", "2e3", "-5"], "a": ["1e308", "-2e3"], "x": ["1e308", "2e7"],
          "weight": ["1e24", "1e308", "0", "-1", "2e6"], "mu": ["1e308", "0", "3", "-1"], "length_m": ["1e308", "200", "0"]}


def make_value(rng: random.Random, folder: Path) -> Input:
    from precrash.cases.builders import crossing_case
    from precrash.cases.model import Participant, Trajectory
    from precrash.cases.store import save_cases

    column = rng.choice(list(VALUES))
    value = float(rng.choice(VALUES[column]))
    case = crossing_case("odd", 40, 30, duration_s=3.0)
    if column in ("weight", "mu"):
        case = case.replace(**{column: value})
    elif column == "length_m":
        case = case.replace(opponent=Participant("car", value, 1.8, case.opponent.trajectory))
    else:
        columns = case.ego.trajectory.columns()
        columns[column] = columns[column].copy()
        columns[column][rng.randrange(len(columns[column]))] = value
        case = case.replace(ego=Participant(case.ego.kind, case.ego.length_m, case.ego.width_m, Trajectory(**columns)))
    store = save_cases([case, crossing_case("fine", 40, 30, duration_s=3.0)], folder / "values.npz", compact=False)
    args = rng.choice([["cases", "list", str(store)], ["simulate", str(store)], ["cases", "info", str(store)]])
    return Input(args, "refuse", f"{column}={value:g} {args[0]}", rejected=True)


def make_folder(rng: random.Random, folder: Path) -> Input:
    kind = rng.choice(["tables+pcm", "tables+openpass", "pcm+openpass", "tables+xosc", "all", "openpass-ids"])
    mixed = folder / "mixed"
    if kind == "openpass-ids":
        year = folder / str(rng.randrange(1000, 100000))
        for name in ("a", "b"):
            shutil.copytree(DATA / "openpass-1000232", year / name)

        def check(stdout: str, stderr: str) -> str | None:
            return None if stdout.splitlines()[:1] and stdout.split()[0] == "b" else f"case id {stdout.split()[:1]} taken from an ancestor"

        return Input(["cases", "list", str(year / "b")], "accept", kind, check)
    mixed.mkdir()
    parts = {"tables": kind in ("tables+pcm", "tables+openpass", "tables+xosc", "all"), "pcm": "pcm" in kind or kind == "all",
             "openpass": "openpass" in kind or kind == "all", "xosc": "xosc" in kind}
    if parts["tables"]:
        shutil.copytree(DATA / "trajectory-tables", mixed, dirs_exist_ok=True)
    if parts["pcm"]:
        shutil.copytree(DATA / "pcm" / "pcm_v5_csv", mixed, dirs_exist_ok=True)
    if parts["openpass"]:
        shutil.copytree(DATA / "openpass-1000232", mixed, dirs_exist_ok=True)
    if parts["xosc"]:
        shutil.copy(DATA / "openpass-1000232" / "Scenario.xosc", mixed / "other.xosc")
    return Input(["cases", "info", str(mixed)], "refuse", kind)


def make_xml(rng: random.Random, folder: Path) -> Input:
    from fuzz_formats import FORMATS

    name = rng.choice(["openscenario", "openpass", "openpass-legacy", "pcm-csv", "case-store", "trajectory-tables"])
    path = FORMATS[name][0](rng, folder)
    return Input(rng.choice([["cases", "info", str(path)], ["simulate", str(path)]]), "either", name)


def make_scheduler(rng: random.Random, folder: Path) -> Input:
    address = rng.choice(["tcp://127.0.0.1:1", "tcp://127.0.0.1:9", "tcp://[::1]:1", "tcp://localhost:0", "tcp://no-such-host.invalid:8786",
                          "tcp://127.0.0.1:99999", "garbage", "tcp://", "tcp://:8786", "tls://127.0.0.1:1", "127.0.0.1:1"])
    out = folder / "out"

    def check(stdout: str, stderr: str) -> str | None:
        return "the results folder was made" if out.exists() else None

    return Input(["run", str(_tiny_study(folder)), "--scheduler", address, "--out", str(out)], "refuse", address, check)


_TEMPLATE: dict[str, Path] = {}


def make_manifest(rng: random.Random, folder: Path) -> Input:
    if "run" not in _TEMPLATE:
        from precrash.cli import main

        keep = Path(tempfile.mkdtemp(prefix="fuzz-cli-template-"))
        study = _tiny_study(keep)
        try:
            main(["-q", "run", str(study), "--out", str(keep / "run"), "--workers", "1", "--chunk-size", "1"])
        except SystemExit:
            pass
        _TEMPLATE["run"], _TEMPLATE["study"] = keep / "run", study
    run = folder / "run"
    shutil.copytree(_TEMPLATE["run"], run)
    manifest = run / "manifest.json"
    data = bytearray(manifest.read_bytes())
    kind = rng.choice(["flip", "flip", "flip", "truncate", "empty"])
    if kind == "flip":
        for _ in range(rng.randint(1, 3)):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
    elif kind == "truncate":
        data = data[: rng.randrange(len(data))]
    else:
        data = bytearray()
    manifest.write_bytes(bytes(data))
    return Input(["-q", "run", str(_TEMPLATE["study"]), "--out", str(run), "--workers", "1"], "either", f"manifest {kind}")


CATEGORIES: dict[str, Callable[[random.Random, Path], Input]] = {
    "settings": make_setting, "--v2x-ttc": make_v2x_ttc, "output paths": make_output, "special files": make_special, "TOML": make_toml,
    "hostile ids": make_id, "data values": make_value, "mixed folders": make_folder, "fuzzed files": make_xml,
    "scheduler": make_scheduler, "manifest": make_manifest,
}


# -- running one input ------------------------------------------------------------------------------------
def _child(args: list[str], out: int, err: int) -> None:
    os.dup2(out, 1)
    os.dup2(err, 2)
    sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", closefd=False), encoding="utf-8", errors="backslashreplace", line_buffering=True)
    sys.stderr = io.TextIOWrapper(os.fdopen(2, "wb", closefd=False), encoding="utf-8", errors="backslashreplace", line_buffering=True)
    code = 0
    try:
        signal.alarm(TIME_LIMIT_S)
        with open("/proc/self/statm") as handle:
            start = int(handle.read().split()[0]) * resource.getpagesize()
        resource.setrlimit(resource.RLIMIT_AS, (start + MEMORY_LIMIT_BYTES, start + MEMORY_LIMIT_BYTES))
        from precrash.cli import main

        main(args)
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else (0 if done.code is None else 1)
    except MemoryError:
        sys.stderr.write("MemoryError\n")
        code = 99
    except BaseException:  # noqa: BLE001 - whatever escaped main is a traceback
        traceback.print_exc()
        code = 98
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def run_one(item: Input, folder: Path) -> dict:
    """Run one input in a forked child; its verdicts."""
    out_path, err_path = folder / ".stdout", folder / ".stderr"
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        started = time.perf_counter()
        pid = os.fork()
        if pid == 0:
            os.chdir(folder)
            _child(item.args, out.fileno(), err.fileno())
        _, status, usage = os.wait4(pid, 0)
        seconds = time.perf_counter() - started
    stdout = out_path.read_text(encoding="utf-8", errors="replace")
    stderr = err_path.read_text(encoding="utf-8", errors="replace")
    verdict = {key: 0 for key in COLUMNS[1:]}
    verdict.update(seconds=seconds, mb=usage.ru_maxrss / 1024, note=item.note, why="")
    if os.WIFSIGNALED(status):
        if os.WTERMSIG(status) == signal.SIGALRM:
            verdict["hang"], verdict["why"] = 1, "30 s alarm"
        else:
            verdict["traceback"], verdict["why"] = 1, f"killed by signal {os.WTERMSIG(status)}"
        return verdict
    code = os.WEXITSTATUS(status)
    if code == 99 or "MemoryError" in stderr or usage.ru_maxrss > MEMORY_LIMIT_BYTES / 1024:
        verdict["over 2 GB"], verdict["why"] = 1, f"{usage.ru_maxrss / 1024:.0f} MB"
        return verdict
    errors = [line for line in stderr.splitlines() if line.startswith(("error:", "Error:"))]
    raw_control = any(ch in stdout + stderr for ch in "\x1b\x07\x9b\x00")
    noise = re.search(r"\w+Warning: ", stderr)  # a Python warning (numpy, matplotlib) printed with its source line
    if "Traceback" in stderr or code not in (0, 2) or raw_control or noise or any(len(line) > MAX_ERROR_CHARS for line in errors) or \
            (code == 2 and len(errors) != 1 and not stderr.lstrip().startswith("Usage:")):
        verdict["traceback"], verdict["why"] = 1, f"exit {code}: {stderr.strip()[-300:]!r}"
        return verdict
    if item.rejected:  # `cases list`: "odd  rejected: ..."; `cases info`: "rejected odd (...)"; simulate: "WARNING: rejected odd: ..."
        refused = code == 2 or "odd  rejected:" in stdout or "rejected odd" in stdout + stderr
    else:
        refused = code == 2
    if item.expect == "refuse" and not refused:
        verdict["silent"], verdict["why"] = 1, f"accepted: {stdout.strip()[-200:]!r}"
    elif item.expect == "accept" and code != 0:  # not one of the counts, but listed
        verdict["why"], verdict["refused good"] = f"refused a good input: {stderr.strip()[-200:]!r}", 1
    if code == 0 and item.check is not None:
        problem = item.check(stdout, stderr)
        if problem:
            verdict["wrong result"], verdict["why"] = 1, problem
    return verdict


def campaign(names: list[str], per_category: int, seed: int) -> tuple[list[dict], list[str]]:
    rows, findings = [], []
    for name in names:
        totals = {key: 0 for key in COLUMNS}
        totals.update(category=name, max_s=0.0, max_mb=0.0, refused_good=0)
        for index in range(per_category):
            folder = Path(tempfile.mkdtemp(prefix="fuzz-cli-"))
            try:
                item = CATEGORIES[name](random.Random(f"{seed}-{name}-{index}"), folder)
                verdict = run_one(item, folder)
            finally:
                shutil.rmtree(folder, ignore_errors=True)
            totals["inputs"] += 1
            for key in COLUMNS[1:]:
                totals[key] += verdict[key]
            totals["refused_good"] += verdict.get("refused good", 0)
            totals["max_s"] = max(totals["max_s"], verdict["seconds"])
            totals["max_mb"] = max(totals["max_mb"], verdict["mb"])
            if any(verdict[key] for key in COLUMNS[1:]) or verdict.get("refused good"):
                findings.append(f"{name}:{index} ({verdict['note']!r}): {verdict['why']}")
                print(findings[-1], file=sys.stderr, flush=True)
        rows.append(totals)
        print(f"{name}: {totals}", file=sys.stderr, flush=True)
    return rows, findings


def table(rows: list[dict]) -> str:
    head = "| category | " + " | ".join(COLUMNS) + " | good input refused | max s | max MB |"
    lines = [head, "|---|" + "---:|" * (len(COLUMNS) + 3)]
    every = {key: sum(r[key] for r in rows) for key in (*COLUMNS, "refused_good")}
    for row in [*rows, {**every, "category": "**all**", "max_s": max(r["max_s"] for r in rows), "max_mb": max(r["max_mb"] for r in rows)}]:
        cells = [str(row[key]) for key in COLUMNS] + [str(row["refused_good"]), f"{row['max_s']:.2f}", f"{row['max_mb']:.0f}"]
        lines.append(f"| {row['category']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def warm_up() -> None:
    """Import precrash and compile (or load) the kernel and the reference engine once, so that forked children start at once."""
    import precrash
    import precrash.cli  # noqa: F401
    import precrash.report.case_plot  # noqa: F401
    from precrash.cases.builders import crossing_case

    case = crossing_case("warm", 40, 30, duration_s=3.0)
    for system in ("aeb", "two-stage", "v2x", "none"):
        precrash.simulate([case], system=system)
    precrash.simulate([case], system="two-stage", engine="reference")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n", nargs="?", type=int, default=40, help="inputs per category")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--category", action="append", choices=list(CATEGORIES))
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "fuzz_cli.md")
    parser.add_argument("--show", help="CATEGORY:I: rebuild input I and run it here")
    options = parser.parse_args()
    warm_up()
    if options.show:
        name, index = options.show.rsplit(":", 1)
        folder = Path(tempfile.mkdtemp(prefix="fuzz-cli-show-"))
        item = CATEGORIES[name](random.Random(f"{options.seed}-{name}-{index}"), folder)
        print("precrash", " ".join(repr(a) if len(a) < 200 else repr(a[:200] + "...") for a in item.args), f"(expects {item.expect})")
        print(json.dumps(run_one(item, folder), default=str, indent=1))
        print((folder / ".stdout").read_text(errors="replace")[-2000:], (folder / ".stderr").read_text(errors="replace")[-2000:])
        return 0
    started = time.perf_counter()
    rows, findings = campaign(options.category or list(CATEGORIES), options.n, options.seed)
    text = table(rows)
    report = f"{text}\n\n{len(findings)} findings; {time.perf_counter() - started:.0f} s, seed {options.seed}, {options.n} inputs per category\n" + \
        "".join(f"- {f}\n" for f in findings)
    print(report)
    options.out.parent.mkdir(parents=True, exist_ok=True)
    options.out.write_text(report)
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
