"""Every code block of README.md and docs/*.md runs, so that the docs cannot drift from the code.

One test per Markdown file; its blocks run in order in one fresh working folder (a later block
may read what an earlier one wrote). What a block's fence says decides what happens:

- ```` ``` ```` (no language), ```` ```sh ````, ```` ```bash ````, ```` ```shell ````: every line is a
  ``precrash ...`` or ``make ...`` command (``# ...`` comments and ``\\`` continuations allowed);
  each runs and must exit with code 0. ``precrash`` runs in the test's process (``precrash.cli.main``).
- ```` ```python ````: the blocks of one file are exec'd in order in one namespace.
- ```` ```toml ````: parsed; a study file (one with ``[[sweep]]``) is validated as a study.
- ```` ```text ```` (or ``console``, ``output``): not run. This is how a block opts out: output
  samples, tables printed by a command, anything that is not a command to type.

Any other fence language fails the test (say ``text`` if a block is not meant to run).

Where the documented command is heavy or needs what the repository cannot ship (a GIDAS
database, a Dask cluster), :data:`SUBSTITUTIONS` replaces a piece of its text with a small
stand-in before it runs; every entry must still occur in the docs, so the map cannot rot.
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import subprocess
import time
import tomllib
from pathlib import Path

import pytest

from precrash.cli import main
from precrash.study import preset
from precrash.study.model import study_from_dict

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
SHELL, PYTHON, TOML, NOT_RUN = {"", "sh", "bash", "shell"}, {"python", "py"}, {"toml"}, {"text", "console", "output"}
PCM = str(ROOT / "tests" / "data" / "pcm" / "pcm_v5.mdb")
#: Documented text -> what runs instead (each key must occur in some block), and why.
SUBSTITUTIONS: dict[str, str] = {
    # the blocks run in a fresh folder: the repository's test data by its absolute path (first,
    # so that the paths put in below are not rewritten again)
    "tests/data/": str(ROOT / "tests" / "data") + "/",
    # the paper preset is 1000 cases x 23 configurations: paper-small.toml has its sweeps at 1R/1V and
    # V2X TTC 2 s (5 configurations) on one case, in this process (no pool to start)
    "--preset paper": "paper-small.toml --workers 1",
    # the counterfactual preset on one case (SYN0005, a crash of each of its systems)
    "--preset counterfactual": "counterfactual-small.toml --workers 1",
    # the assumptions preset is 1,155 configurations x 1000 cases: two of its factors, one at a time, on one case
    "sensitivity assumptions": "sensitivity sensitivity-small.toml --workers 1",
    'run_study("paper"': 'run_study("paper-small.toml", workers=1',
    # a study file of your own: a small one (one case x 2 configurations)
    "my-study.toml": "small-study.toml",
    # GIDAS databases cannot ship: the PCM 5 fixture stands in
    "gidas_pcm.mdb": PCM,
    "db.mdb": PCM,
    # two cores here, not eight
    "--workers 8": "--workers 1",
    # an existing Dask cluster: the one this test starts
    "tcp://head:8786": "{scheduler}",
    # a new synthetic set: 20 cases, written here rather than over the package's data
    "--n 1000": "--n 20",
    "src/precrash/data/default_cases.npz": "default_cases.npz",
    # the calibration of the default set (8 minutes): one tiny round, a regenerated set of 20 cases, written here
    "--pool 3000 --rounds 3 --maxiter 100 --popsize 8": "--pool 30 --rounds 1 --maxiter 1 --popsize 2 --n 20",
    "src/precrash/data/synthetic_calibration.json": "synthetic_calibration.json",
    # your own trajectory tables: the example of docs/data-formats.md
    "my-trajectories/": str(ROOT / "tests" / "data" / "trajectory-tables") + "/",
    # make's recipes are printed, not run (make test would run this suite; make run is the
    # `precrash run --preset paper` command above, which runs)
    "make run": "make -n run",
    "make test": "make -n test",
    "make lint": "make -n lint",  # make test runs it before this suite
}


def code_blocks(path: Path) -> list[tuple[int, str, str]]:
    """(line number, fence language, text) of every fenced block of a Markdown file."""
    blocks, text = [], path.read_text(encoding="utf-8")
    for match in re.finditer(r"^```([\w+-]*)[^\n]*\n(.*?)^```", text, re.S | re.M):
        blocks.append((text.count("\n", 0, match.start()) + 1, match.group(1).lower(), match.group(2)))
    return blocks


def substitute(text: str, scheduler: str = "") -> str:
    for documented, used in SUBSTITUTIONS.items():
        text = text.replace(documented, used.format(scheduler=scheduler))
    return text


def shell_commands(block: str) -> list[str]:
    """The commands of a shell block, continuation lines joined, comments removed."""
    joined = block.replace("\\\n", " ")
    commands = []
    for line in joined.splitlines():
        words = shlex.split(line, comments=True)
        if words:
            commands.append(shlex.join(words))
    return commands


def write_stand_ins(folder: Path) -> None:
    """The small study files the substitutions name."""
    paper = preset("paper").model_dump(mode="json")
    paper["cases"] = {"source": "default", "case_ids": ["SYN0005"]}
    for sweep in paper["sweep"]:
        sweep["sensor_sets"] = ["1R1V"]
        if "pb.ttc_threshold_s" in sweep["parameters"]:
            sweep["parameters"]["pb.ttc_threshold_s"] = [2.0]
    (folder / "paper-small.toml").write_text(_toml(paper), encoding="utf-8")
    counterfactual = preset("counterfactual").model_dump(mode="json")
    counterfactual["cases"] = {"source": "default", "case_ids": ["SYN0005"]}
    (folder / "counterfactual-small.toml").write_text(_toml(counterfactual), encoding="utf-8")
    assumptions = preset("assumptions").model_dump(mode="json", exclude_none=True)
    assumptions["cases"] = {"source": "default", "case_ids": ["SYN0005"]}
    assumptions["sensitivity"] = {"method": "oat", "factor": assumptions["sensitivity"]["factor"][:2]}
    (folder / "sensitivity-small.toml").write_text(study_from_dict(assumptions).to_toml(), encoding="utf-8")
    small = {"name": "small", "description": "one case, two configurations",
             "cases": {"source": "default", "case_ids": ["SYN0005"]},
             "sweep": [{"label": "grid", "systems": ["aeb", "two-stage"], "sensor_sets": ["1R1V"], "v2x_ttc_s": [2.0]}]}
    (folder / "small-study.toml").write_text(_toml(small), encoding="utf-8")


def _toml(data: dict) -> str:
    """A study dict as TOML (the few shapes a study has: scalars, lists, tables, [[sweep]])."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        return repr(v)

    lines = [f"{k} = {value(v)}" for k, v in data.items() if not isinstance(v, (dict, list)) and v is not None]
    lines += ["", "[cases]"] + [f"{k} = {value(v)}" for k, v in data["cases"].items() if v is not None]
    for sweep in data["sweep"]:
        lines += ["", "[[sweep]]"] + [f"{k} = {value(v)}" for k, v in sweep.items() if v is not None and k != "parameters"]
        if sweep.get("parameters"):
            lines += ["[sweep.parameters]"] + [f"{k} = {value(v)}" for k, v in sweep["parameters"].items()]
    return "\n".join(lines) + "\n"


def run_shell(command: str, folder: Path) -> None:
    """Run one documented command in ``folder``: precrash in this process (as its console script
    does, without a fresh interpreter per command), make as a program."""
    words = shlex.split(command)
    assert words[0] in ("precrash", "make"), f"a shell block runs precrash or make commands, not {command!r} (use ```text)"
    started = time.perf_counter()
    if words[0] == "make":
        result = subprocess.run([*words, "-C", str(ROOT)], cwd=folder, capture_output=True, text=True, timeout=60)
        code, errors = result.returncode, result.stderr
    else:
        stderr = io.StringIO()
        with contextlib.redirect_stderr(stderr):
            try:
                main(words[1:])
                code = 0
            except SystemExit as exit_:
                code = exit_.code if isinstance(exit_.code, int) else 1
        errors = stderr.getvalue()
    print(f"{time.perf_counter() - started:6.1f} s  {command}")
    assert code == 0, f"{command}\nexit {code}\n{errors[-2000:]}"


@pytest.fixture(scope="module")
def scheduler():
    """A local Dask cluster for the documented `--scheduler` command (started once, when needed)."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        yield cluster.scheduler_address


def test_every_substitution_is_still_in_the_docs():
    text = "".join(block for path in DOCS for _, _, block in code_blocks(path))
    assert [key for key in SUBSTITUTIONS if key not in text] == []


def test_every_fence_says_what_it_is():
    for path in DOCS:
        for line, language, _ in code_blocks(path):
            assert language in SHELL | PYTHON | TOML | NOT_RUN, f"{path.name}:{line}: fence ```{language} (use ```text for a block that does not run)"


@pytest.mark.parametrize("path", DOCS, ids=[p.relative_to(ROOT).as_posix() for p in DOCS])
def test_every_code_block_runs(path, tmp_path, request, monkeypatch):
    blocks = code_blocks(path)
    write_stand_ins(tmp_path)
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__docs__"}
    for line, language, text in blocks:
        where = f"{path.name}:{line}"
        if language in SHELL:
            needs_cluster = "tcp://head:8786" in text
            address = request.getfixturevalue("scheduler") if needs_cluster else ""
            for command in shell_commands(substitute(text, address)):
                run_shell(command, tmp_path)
        elif language in PYTHON:
            code = compile(substitute(text), where, "exec")
            exec(code, namespace)  # noqa: S102  (the docs' own examples)
        elif language in TOML:
            data = tomllib.loads(text)
            if "sweep" in data:
                study_from_dict(data, file=where)
