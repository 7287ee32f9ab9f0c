"""The tables of docs/prediction.md: every prediction model on the default set, openPASS case
1000232 and the Euro NCAP turning grids (CCFtap, CMFtap), per system.

Usage: ``python docs/make_prediction_tables.py > /tmp/tables.md`` (a few minutes on 2 cores);
paste the output into docs/prediction.md. Every number is simulated by this script.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

import precrash
from precrash.cases.caseset import CaseSet
from precrash.cases.ncap import ncap_cases
from precrash.report.ncap_score import point_table, score

ROOT = Path(__file__).resolve().parents[1]
MODELS = ("cv", "ca", "ctrv", "route", "intent")
SYSTEMS = {
    "AEB 1R/1V": dict(system="aeb", sensor_set="1R1V"),
    "V2X 2 s": dict(system="v2x", v2x_ttc_s=2.0),
    "2-stage 1R/1V 2 s": dict(system="two-stage", sensor_set="1R1V", v2x_ttc_s=2.0),
}


def steering_share(outcomes: pd.DataFrame) -> float:
    """Percent of the cases whose crash one of the stages lost to Steering."""
    stages = [outcomes[c] for c in ("cause_aeb", "cause_pb") if c in outcomes]
    hit = pd.concat([s == "ste" for s in stages], axis=1).any(axis=1)
    return 100.0 * float(hit.mean())


def default_set_table() -> str:
    """The default set as the ``prediction`` preset runs it (the model's defaults, as every table here)."""
    cases = precrash.load_cases("default", paper_filter=True)
    lines = ["| model | " + " | ".join(f"{name}: avoided / Ste" for name in SYSTEMS) + " |",
             "|---|" + "---|" * len(SYSTEMS)]
    for model in MODELS:
        cells = []
        for keywords in SYSTEMS.values():
            out = precrash.simulate(cases, prediction_model=model, progress=False, **keywords)
            cells.append(f"{100 * out['avoided'].mean():.1f} % / {steering_share(out):.1f} %")
        lines.append(f"| {model} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def openpass_table() -> str:
    cases = precrash.load_cases(str(ROOT / "tests" / "data" / "openpass-1000232"))
    lines = ["| model | " + " | ".join(SYSTEMS) + " |", "|---|" + "---|" * len(SYSTEMS)]
    for model in MODELS:
        cells = []
        for keywords in SYSTEMS.values():
            row = precrash.simulate(cases, prediction_model=model, progress=False, **keywords).iloc[0]
            cells.append("avoided" if row["avoided"] else f"crash at {row['ego_impact_speed_mps'] * 3.6:.1f} km/h ({row['cause']})")
        lines.append(f"| {model} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


#: The NCAP grids also with the AEB that does not wait for "no time to evade" (at turning speeds
#: an evasion stays possible until late, and the AEB with TTE loses points to TTE).
NCAP_SYSTEMS = {**SYSTEMS, "AEB 1R/1V, no TTE": dict(system="aeb", sensor_set="1R1V", tte=False)}


def ncap_table() -> str:
    lines = ["| protocol | family | system | " + " | ".join(f"{m}: avoided / points" for m in ("cv", "route", "intent")) + " |",
             "|---|---|---|" + "---|" * 3]
    for protocol in ("2023", "2026"):
        for family in ("CCFtap", "CMFtap"):
            try:
                raw = ncap_cases(f"{protocol}/{family}", dt=0.01)
            except Exception as error:  # a family the protocol does not have
                print(f"skip {protocol}/{family}: {error}", file=sys.stderr)
                continue
            cases = CaseSet.from_cases(raw, dt=0.01, strict=True)
            for name, keywords in NCAP_SYSTEMS.items():
                cells = []
                for model in ("cv", "route", "intent"):
                    out = precrash.simulate(cases, prediction_model=model, progress=False, **keywords)
                    scored = score(point_table(cases, out))
                    cells.append(f"{int(out['avoided'].sum())} of {len(out)} / "
                                 f"{scored['points'].sum():.3f} of {scored['available'].sum():g}")
                lines.append(f"| {protocol} | {family} | {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    if sys.argv[1:] == ["ncap"]:
        print(ncap_table())
        raise SystemExit
    print("### Default set (synthetic, calibrated to the paper's shares; not GIDAS), as the prediction preset runs it\n")
    print(default_set_table())
    print("\n### openPASS case 1000232\n")
    print(openpass_table())
    print("\n### Euro NCAP turning grids\n")
    print(ncap_table())
