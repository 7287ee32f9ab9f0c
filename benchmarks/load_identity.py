"""Does this working tree load every case source exactly as a previous git revision does?

Each version (this tree, and ``--baseline REV``, default ``HEAD~1``, extracted with ``git
archive`` as ``run_profile.py`` does) runs in a subprocess of its own and writes a snapshot:

- ``load_cases`` of the default set, of random case sets of ``tests/factories.py``, of
  perturbed copies of them (shifted, turned, resized, swapped, re-timed, broken: every
  rejection reason), of raw synthetic draws (before the generator's checks), of the example
  crossings, of Euro NCAP and of every source under ``tests/data``; with and without the paper
  filter, on the 10 ms grid and on another one, and with ``strict=True``;
- per case of those lists, :func:`~precrash.cases.filters.contact_zones` and the validation
  error (or the exception either raises).

The snapshots are compared: the same exceptions with the same messages, the same case ids
and rejections (with their reasons) in the same order, and every array of every
:class:`~precrash.cases.caseset.CaseSet` bit for bit (dtype, shape and bytes).

Usage: ``python benchmarks/load_identity.py [--baseline REV] [--quick]`` (exit status 1 when
they differ).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import pickle
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
#: Sources under tests/data that load_cases reads (a bad one is compared by its error).
DATA_SOURCES = (
    "pcm/pcm_v5.mdb", "pcm/pcm_legacy.mdb", "pcm/pcm_v5.sqlite", "pcm/pcm_v5_csv", "pcm/pcm_legacy_csv",
    "pcm/pcm_bad_columns.mdb", "openpass-1000232", "openpass-legacy-case01", "openpass-1000232/Scenario.xosc",
    "trajectory-tables", "trajectory-tables/mapping.toml",
)  # fmt: skip


def _perturbed(cases: list, seed: int) -> list:
    """Copies of ``cases``, each changed in one random way (see the module docstring)."""
    from precrash.cases.model import PARTICIPANT_KINDS, Trajectory

    rng = np.random.default_rng(seed)
    out = []
    for case in cases:
        ego, opp = case.ego, case.opponent
        columns = opp.trajectory.columns()
        how = int(rng.integers(9))
        if how == 0:  # shifted: overlapped at the start, or never touching
            shift = rng.uniform(-4.0, 4.0, size=2)
            columns = {**columns, "x": columns["x"] + shift[0], "y": columns["y"] + shift[1]}
        elif how == 1:  # turned: other faces meet (rear, front to front, parallel)
            columns = {**columns, "psi": columns["psi"] + rng.choice([rng.uniform(-math.pi, math.pi), math.pi / 2, math.pi, 0.0])}
        elif how == 2:  # resized
            opp = dataclasses.replace(opp, length_m=float(rng.uniform(0.3, 12.0)), width_m=float(rng.uniform(0.3, 3.0)))
        elif how == 3:  # swapped roles (or an unknown kind)
            ego, opp = opp, ego
            if rng.random() < 0.3:
                opp = dataclasses.replace(opp, kind=str(rng.choice(PARTICIPANT_KINDS)))
        elif how == 4:  # re-timed off the grid, or shortened
            factor, offset = rng.uniform(0.5, 2.0), rng.uniform(-0.05, 0.05)
            columns = {**columns, "t": columns["t"] * factor + offset}
            if rng.random() < 0.3:
                columns = {name: values[: int(rng.integers(1, len(values) + 1))] for name, values in columns.items()}
        elif how == 5:  # a broken value
            name = str(rng.choice(["t", "x", "y", "psi", "v", "a"]))
            values = columns[name].copy()
            values[int(rng.integers(len(values)))] = rng.choice([math.nan, math.inf, -1.0, 1e8, values[0]])
            columns = {**columns, name: values}
        elif how == 6:  # friction or weight out of range
            case = case.replace(mu=float(rng.choice([0.0, 2.5, math.nan, 0.5])), weight=float(rng.choice([0.0, 1.0, -1.0])))
        elif how == 7:  # a touch exactly: the opponent moved back by its penetration at a sample
            columns = {**columns, "x": columns["x"] - rng.uniform(0.0, 0.3), "y": columns["y"] + rng.uniform(-0.3, 0.3)}
        opp = dataclasses.replace(opp, trajectory=Trajectory(**columns)) if how != 3 else opp
        out.append(case.replace(ego=ego, opponent=opp))
    return out


def _synthetic_draws(n: int, seed: int) -> list:
    """Raw synthetic cases (constructed, not checked), many of them rejected by the filter."""
    from precrash.cases.synthetic.construct import Rejected, construct_case
    from precrash.cases.synthetic.scenario import draw_scenario, draw_stratum

    rng = np.random.default_rng(seed)
    cases = []
    for i in range(n):
        try:
            cases.append(construct_case(draw_scenario(rng, draw_stratum(rng)), rng, f"RAW{i:04d}", "raw"))
        except Rejected:
            continue
    return cases


def _outcome(function):
    """What ``function()`` returns, or the type and message of what it raises."""
    try:
        return ("ok", function())
    except Exception as error:  # noqa: BLE001 - any exception is part of the behaviour
        return ("error", type(error).__name__, str(error))


def _caseset(cases) -> dict:
    arrays = {spec.name: getattr(cases, spec.name) for spec in dataclasses.fields(cases)}
    out = {name: value for name, value in arrays.items() if isinstance(value, (np.ndarray, float))}
    out["cases"] = [c.case_id for c in cases.cases]
    out["rejected"] = [r.as_dict() for r in cases.rejected]
    return out


def snapshot(quick: bool) -> dict:
    """Every outcome of the module docstring, keyed by a label."""
    import precrash
    from precrash.cases.builders import example_crossings
    from precrash.cases.filters import contact_zones

    sys.path.insert(0, str(ROOT / "tests"))
    from factories import varied_cases

    size = 200 if quick else 1000
    lists = {
        "varied-11": varied_cases(size, seed=11),
        "varied-7": varied_cases(size // 2, seed=7),
        "perturbed-5": _perturbed(varied_cases(size, seed=5), 5),
        "perturbed-6": _perturbed(varied_cases(size // 2, seed=6), 6),
        "synthetic-raw": _synthetic_draws(size // 4, 3),
        "crossings": example_crossings(),
    }
    sources: dict[str, object] = {"default": "default", "ncap:2023": "ncap:2023", "ncap:2026": "ncap:2026"}
    sources.update({name: str(DATA / name) for name in DATA_SOURCES})
    sources.update(lists)
    out: dict[str, object] = {}
    for label, source in sources.items():
        for paper in (True, False):
            def load(dt=0.01, strict=False, source=source, paper=paper):
                return _caseset(precrash.load_cases(source, paper_filter=paper, dt=dt, strict=strict))

            out[f"{label} paper={paper}"] = _outcome(load)
            if label in ("default", "perturbed-5", "pcm/pcm_v5.sqlite"):
                out[f"{label} paper={paper} dt=0.02"] = _outcome(lambda load=load: load(dt=0.02))
            if label.startswith("perturbed"):
                out[f"{label} paper={paper} strict"] = _outcome(lambda load=load: load(strict=True))
    for label, cases in lists.items():
        out[f"{label} zones"] = [_outcome(lambda case=case: contact_zones(case)) for case in cases]
        out[f"{label} validate"] = [_outcome(lambda case=case: case.validate() and None) for case in cases]
    return out


def differences(old, new, label: str = "") -> list[str]:
    """Where two snapshots (or parts of them) differ, as readable lines."""
    if isinstance(old, np.ndarray) or isinstance(new, np.ndarray):
        same = (isinstance(old, np.ndarray) and isinstance(new, np.ndarray) and old.dtype == new.dtype
                and old.shape == new.shape and np.array_equal(old, new, equal_nan=old.dtype.kind == "f")
                and (old.dtype.kind == "O" or old.tobytes() == new.tobytes()))
        return [] if same else [f"{label}: arrays differ"]
    if isinstance(old, dict) and isinstance(new, dict):
        if old.keys() != new.keys():
            return [f"{label}: keys {sorted(set(old) ^ set(new))} in one only"]
        return [line for key in old for line in differences(old[key], new[key], f"{label}/{key}")]
    if isinstance(old, (list, tuple)) and isinstance(new, (list, tuple)):
        if len(old) != len(new):
            return [f"{label}: {len(old)} != {len(new)} items"]
        return [line for i, (a, b) in enumerate(zip(old, new)) for line in differences(a, b, f"{label}[{i}]")]
    if isinstance(old, float) and isinstance(new, float) and math.isnan(old) and math.isnan(new):
        return []
    return [] if old == new else [f"{label}: {old!r:.300} != {new!r:.300}"]


def _snapshot_of(src: Path, out: Path, quick: bool) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(out.parent / f"numba-{src.parent.name}"))
    command = [sys.executable, __file__, "--write", str(out)] + (["--quick"] if quick else [])
    subprocess.run(command, env=env, check=True)
    with out.open("rb") as file:
        return pickle.load(file)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="HEAD~1", help="git revision to compare with [HEAD~1]")
    parser.add_argument("--quick", action="store_true", help="smaller random sets")
    parser.add_argument("--write", help=argparse.SUPPRESS)  # the subprocess: write the snapshot here
    args = parser.parse_args()
    if args.write:
        with open(args.write, "wb") as file:
            pickle.dump(snapshot(args.quick), file)
        return
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base"
        base.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline, "src"], capture_output=True, check=True)
        subprocess.run(["tar", "-x", "-C", str(base)], input=archive.stdout, check=True)
        old = _snapshot_of(base / "src", Path(tmp) / "old.pickle", args.quick)
        new = _snapshot_of(ROOT / "src", Path(tmp) / "new.pickle", args.quick)
    found = differences(old, new)
    kept = sum(len(v[1]["cases"]) for v in old.values() if isinstance(v, tuple) and v[0] == "ok")
    print(f"{len(old)} outcomes compared ({kept} kept cases in all) against {args.baseline}: "
          + ("identical" if not found else f"{len(found)} differences"))
    for line in found[:50]:
        print("  " + line)
    sys.exit(1 if found else 0)


if __name__ == "__main__":
    main()
