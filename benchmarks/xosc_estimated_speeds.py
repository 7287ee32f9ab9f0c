"""How much do outcomes move when an exported OpenSCENARIO case is read with speeds estimated
from its positions (as other tools read it) instead of precrash's per-vertex properties?

The first 100 cases of the default set are exported (system ``none``) as .xosc, the
``precrash.speed`` and ``precrash.acceleration`` properties are removed, the files are read back
(speeds and accelerations then come from the timed positions, :mod:`precrash.cases.kinematics`)
and simulated with the six configurations of the round trip of tests/test_export.py, with the
model's defaults. Printed: runs whose avoided flag differs, and runs whose activation time of a
stage differs by more than one step.

Usage: ``python benchmarks/xosc_estimated_speeds.py``
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import numpy as np

import precrash
from precrash.export import export_runs
from precrash.simulation import simulate_configurations
from precrash.systems.brakes import configure

CONFIGS = [configure("none", "1R1V"), configure("aeb", "1R1V"), configure("v2x", "1R1V"), configure("two-stage", "1R1V"),
           configure("two-stage", "5R1V"), configure("aeb", "1V", friction_known=True)]
CARRIED = re.compile(r'\s*<Property name="precrash\.(speed|acceleration)" value="[^"]*"\s*/>')


def outcomes(cases):
    frame = simulate_configurations(cases, CONFIGS, progress=False, causes=False)
    return frame.sort_values(["config", "case_id"], kind="stable").reset_index(drop=True)


def main() -> None:
    cases = precrash.load_cases("default").subset(range(100))
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        export_runs(cases, list(cases.case_ids), [configure("none")], out, formats=("xosc",))
        for path in (out / "xosc" / "none").glob("*.xosc"):
            path.write_text(CARRIED.sub("", path.read_text(encoding="utf-8")), encoding="utf-8")
        estimated = precrash.load_cases(str(out / "xosc" / "none"))
    a, b = outcomes(cases), outcomes(estimated)
    assert (a["case_id"].to_numpy() == b["case_id"].to_numpy()).all()
    moved = np.zeros(len(a), dtype=bool)
    for column in ("t_pb_s", "t_aeb_s"):
        x, y = a[column].to_numpy(float), b[column].to_numpy(float)
        moved |= (np.isnan(x) != np.isnan(y)) | (np.abs(np.nan_to_num(x) - np.nan_to_num(y)) > cases.dt + 1e-9)
    flipped = a["avoided"].to_numpy() != b["avoided"].to_numpy()
    print(f"{len(a)} runs (100 cases x {len(CONFIGS)} configurations): avoided flag differs in {int(flipped.sum())}, "
          f"a stage's activation moves by more than one step in {int(moved.sum())}")


if __name__ == "__main__":
    main()
