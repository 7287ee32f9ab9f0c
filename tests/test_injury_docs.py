"""docs/injury.md: its Python code blocks run, and its registry table matches the registry (filled,
the functions in order, the labels)."""

from __future__ import annotations

import re
from pathlib import Path

from precrash.injury import default_registry

DOC = Path(__file__).resolve().parent.parent / "docs" / "injury.md"


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_worked_example_runs():
    blocks = python_blocks(DOC.read_text(encoding="utf-8"))
    assert blocks
    for block in blocks:
        exec(compile(block, str(DOC), "exec"), {})


def test_the_registry_table_says_what_the_registry_holds():
    text = DOC.read_text(encoding="utf-8")
    registry = default_registry()
    for slot in registry.slots():
        row = next(line for line in text.splitlines()
                   if line.startswith(f"| {slot.population} / {slot.impact} /")
                   and slot.severity in [s.strip() for s in line.split("|")[1].split("/")[2].split(",")])
        filled = registry.function(slot) is not None
        assert row.split("|")[2].strip().startswith("yes" if filled else "no"), slot.key
        functions = row.split("|")[3]
        ids = registry.entry(slot).ids
        assert all(f"`{i}`" in functions for i in ids), slot.key  # every function of the slot, in order
        assert [functions.index(f"`{i}`") for i in ids] == sorted(functions.index(f"`{i}`") for i in ids), slot.key
        if filled:
            assert registry.label(slot) in row, slot.key
