"""How many of esmini's own scenarios precrash loads through esmini (``--via esmini``).

    python benchmarks/esmini_resources.py ESMINI_TREE/resources/xosc [--esmini PATH]

For every ``.xosc`` scenario of the folder (catalog and parameter-distribution files are
skipped): the number of vehicles it declares (its ``Vehicle`` entities, catalogs resolved by
precrash's reader; where precrash cannot read its entities, the entities of esmini's log), and
for those with two or more, whether ``load_cases(file, via="esmini")`` gives a usable case, or
the reason it is rejected (the reader's error or the case-set validation). Prints a Markdown
table of the outcomes (the one in docs/data-formats.md) and one line per scenario on stderr.
"""

from __future__ import annotations

import argparse
import collections
import re
import sys
import tempfile
import time
from pathlib import Path

from precrash.cases.esmini import read_esmini_log, run_esmini
from precrash.cases.openscenario import foreign_format_message, scenario_bodies
from precrash.cases.sources import load_cases
from precrash.cases.xmlsafe import parse_xml
from precrash.errors import InputError


def vehicles(file: Path, esmini: str | None) -> int | None:
    """Vehicle entities of a scenario (None: not a scenario)."""
    try:
        if foreign_format_message(parse_xml(file)) is not None:
            return None
        bodies, _ = scenario_bodies(file)
        return sum(body.category == "Vehicle" for body in bodies.values())
    except InputError:
        with tempfile.TemporaryDirectory() as folder:
            try:
                return len(read_esmini_log(run_esmini(file, Path(folder) / "log.csv", esmini=esmini)).entities)
            except InputError:
                return 0


def reason(text: str) -> str:
    """A rejection reason without the file names and numbers that make each one unique."""
    text = re.sub(r"file \S+: ", "", text)
    text = re.sub(r"\([^)]*\)", "(...)", text)
    return re.sub(r"-?\d+(\.\d+)?(e-?\d+)?", "N", text)[:140]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--esmini", default=None)
    args = parser.parse_args()
    files = sorted(args.folder.glob("*.xosc"))
    counts: collections.Counter[str] = collections.Counter()
    many = 0
    started = time.perf_counter()
    for file in files:
        n = vehicles(file, args.esmini)
        if n is None or n < 2:
            print(f"{file.name}: {n} vehicles, skipped", file=sys.stderr)
            continue
        many += 1
        try:
            cases = load_cases(str(file), via="esmini", esmini=args.esmini)
            outcome = "loaded" if len(cases) else "rejected: " + reason(cases.rejected[0].reason)
        except InputError as error:
            outcome = "rejected: " + reason(str(error))
        counts[outcome] += 1
        print(f"{file.name}: {n} vehicles, {outcome}", file=sys.stderr)
    print(f"{len(files)} .xosc files, {many} with two or more vehicles ({time.perf_counter() - started:.0f} s)\n")
    print("| outcome | scenarios |\n| --- | ---: |")
    for outcome, count in counts.most_common():
        print(f"| {outcome} | {count} |")


if __name__ == "__main__":
    main()
