"""The project's registry: the published injury risk functions and the slots they serve.

Every coefficient, domain and provenance note comes from ``shared/reference/injury-functions.md``
(where and how each coefficient set was read, and how sure that is); none was read in the
original paper's tables, so every function says "coefficients as quoted by public
implementations of <source>" (docs/injury.md):

- Wang (2022), NHTSA DOT HS 813 219: MAIS2+, MAIS3+ and fatal by delta-v [mph] for frontal,
  rear-end and all crash modes. Side impacts get the all-modes set, labelled "all crash modes
  (no side curve registered)": the report has no side-impact tables.
- Rosén and Sander (2009): pedestrian fatality by the car's impact speed [km/h], registered for
  cyclists as a labelled conservative stand-in.
- Joksch (1993): fatal by delta-v, the second function of each car-occupant fatal slot.

The registry's order (the first function of a slot serves it unless a study chooses another) is
``default_registry().table()["order"]``. The publications found for the slots that stay empty are kept as
:class:`~precrash.injury.risk.Candidate` entries (docs/injury.md, appendix).
"""

from __future__ import annotations

from .risk import (
    POPULATIONS,
    SEVERITIES,
    Candidate,
    Citation,
    LogisticRisk,
    PowerRisk,
    PrintedValue,
    Registered,
    RiskFunction,
    RiskRegistry,
    RiskSlot,
    SlotEntry,
    verify_printed_values,
)

REFERENCE = "shared/reference/injury-functions.md"

# -- publications found for the slots that stay empty (docs/injury.md, appendix) -----------------

_LUBBE_2022 = Candidate(
    Citation("Lubbe N, Wu Y, Jeppsson H", 2022,
             "Safe speeds: fatality and injury risks of pedestrians, cyclists, motorcyclists, and car drivers "
             "impacting the front of another passenger car as a function of closing speed and age",
             "Traffic Safety Research (2022), article 000006"),
    printed="10 % risk of MAIS3+ (AIS 2015) at a closing speed of 44 km/h for cyclists, 112 km/h for car drivers (abstract)",
    why_not="coefficients (with an age term) are in the article body, not in the stored abstract page")
_TARGET = Candidate(
    Citation("TARGET study, Waymo (authors not shown in the pages read)", None,
             "TARGET setting for high severity collisions: tolerance-based assessment of risk for generalized event thresholds",
             "Traffic Safety Research (tsr.international, article 27552)"),
    printed="10 % MAIS3+ at 49 km/h for cyclists; closing speeds 99 km/h frontal, 73 km/h near side, 126 km/h rear-end (abstract)",
    why_not="the models are re-used from earlier papers; their coefficients (appendix) were not in the stored page opening")
_NIE_2015 = Candidate(
    Citation("Nie J, Li G, Yang J", 2015,
             "A study of fatality risk and head dynamic response of cyclist and pedestrian based on passenger car accident data analysis and simulations",
             "Traffic Inj Prev 16(1):76-83"),
    printed="50 % cyclist fatality risk at a vehicle impact speed of 67.6 km/h (Chinese in-depth data; abstract)",
    why_not="coefficients not in the abstract. A secondary source (the dg_commons package's NieLiYangRiskModel, "
            "read with the code search) gives 1 / (1 + exp(6.929 - 0.095 v)) for cyclists: its 50 % point is "
            "72.9 km/h, not the 67.6 km/h the abstract prints, so it is not this paper's function and was not used")

_HEAD_2012 = Candidate(
    Citation("(authors not shown in the page read; Chalmers University of Technology)", 2012,
             "A study of pedestrian and bicyclist exposure to head injury in passenger car collisions based on "
             "accident data and simulations", "journal article, research.chalmers.se publication 162986"),
    printed="GIDAS bicyclists: 50 % AIS2+ head injury at a vehicle impact speed of 53.66 km/h, AIS3+ at 58.89 km/h (abstract)",
    why_not="head injuries only (AIS of one body region, not MAIS); coefficients not in the abstract")

# -- Joksch (1993) ------------------------------------------------------------------------------

#: Joksch's rule of thumb for the driver fatality risk by delta-v, P = (delta-v / 71 mph)^4
#: (71 mph = 31.74 m/s = 114.26 km/h). Where and how it was read: docs/injury.md.
JOKSCH_1993 = PowerRisk(
    x_ref=31.74 * 3.6,
    exponent=4.0,
    stimulus="delta_v_kmh",
    citation=Citation("Joksch HC", 1993, "Velocity change and fatality risk in a crash -- a rule of thumb",
                      "Accident Analysis and Prevention 25(1):103-104"),
    domain="drivers of cars in collisions, US NASS 1980-1986, total delta-v of the driver's car; one curve for "
           "every impact direction, belt use and age; a rule of thumb whose risk reaches 1 at 31.74 m/s (114 km/h)",
    where_read="https://criticality-metrics.readthedocs.io/en/latest/_sources/velocity-scale/DeltaV.rst.txt: "
               "'Joksch [Joksch1993] presents a model connecting delta-v to the probability P of a two vehicle "
               "collision leading to a fatality using P(A_1) ~ (delta-v / 31.74 m/s)^4.' The exponent is the "
               "paper's own, in its abstract (https://swov.nl/en/publicatie/velocity-change-and-fatality-risk-"
               "crash-rule-thumb): 'The results indicate that the exponent 4 may reasonably reflect the relation "
               "between the fatality risk and delta v'",
    printed=(PrintedValue(x=31.74 * 3.6, risk=1.0, x_tolerance=0.01,
                          where="criticality-metrics, DeltaV page: the reference delta-v 31.74 m/s of "
                                "(delta-v / 31.74 m/s)^4, where the risk reaches 1"),),
    id="joksch1993",
    provenance="constant read in a secondary source (a catalogue of criticality metrics that cites the paper), "
               "the exponent in the primary abstract; the paper's full text was not available",
    confidence="medium (a rule of thumb; secondary source for the constant)",
)

# -- Wang (2022) ---------------------------------------------------------------------------------

WANG_2022 = Citation("Wang J-S", 2022, "MAIS(05/08) injury probability curves as functions of delta V",
                     "NHTSA report DOT HS 813 219, National Highway Traffic Safety Administration")
_WANG_PROVENANCE = ("coefficients as quoted by public implementations of Wang (2022), NHTSA DOT HS 813 219: one "
                    "states it copies the appendix tables verbatim, four more independent files agree on the frontal, "
                    "all-mode and rear-end sets; not read in the report itself (" + REFERENCE + ", section 1)")
_WANG_CONFIDENCE = "medium-high"
#: Crash mode -> (appendix table, what the data hold).
_WANG_MODES = {
    "frontal": ("A-6", "frontal crashes"),
    "rear": ("A-9", "rear-end crashes"),
    "all": ("A-3", "all crash modes (the report has no side-impact tables)"),
}
#: (crash mode, severity) -> (a, b) of P = 1 / (1 + exp(-(a + b dv))), dv the total delta-v [mph].
WANG_COEFFICIENTS: dict[tuple[str, str], tuple[float, float]] = {
    ("all", "MAIS2+"): (-5.1331, 0.1479), ("all", "MAIS3+"): (-6.9540, 0.1637), ("all", "fatal"): (-8.9819, 0.1603),
    ("frontal", "MAIS2+"): (-4.9429, 0.1425), ("frontal", "MAIS3+"): (-6.9774, 0.1620), ("frontal", "fatal"): (-9.0422, 0.1571),
    ("rear", "MAIS2+"): (-6.1818, 0.1482), ("rear", "MAIS3+"): (-8.0329, 0.1793), ("rear", "fatal"): (-12.1982, 0.2255),
}
#: The computed checks of the reference file (worked out from the coefficients, not printed in the report).
_WANG_CHECKS: dict[tuple[str, str], tuple[PrintedValue, ...]] = {
    ("frontal", "MAIS3+"): (PrintedValue(30.0, 0.1074, REFERENCE + ", section 1: frontal MAIS3+ at 30 mph", 5e-5,
                                         unit="mph", computed=True),),
    ("frontal", "fatal"): (PrintedValue(30.0, 0.0130, REFERENCE + ", section 1: frontal fatal at 30 mph", 5e-5,
                                        unit="mph", computed=True),),
    ("rear", "fatal"): (PrintedValue(55.0, 0.551, REFERENCE + ", section 1: rear-end fatal at 55 mph (a summary of the "
                                     "report: 'by delta-v = 55 mph most occupants are killed')", 5e-4,
                                     unit="mph", computed=True),),
}
_SEVERITY_ID = {"MAIS2+": "mais2", "MAIS3+": "mais3", "fatal": "fatal"}


def _wang(mode: str, severity: str) -> LogisticRisk:
    a, b = WANG_COEFFICIENTS[(mode, severity)]
    table, data = _WANG_MODES[mode]
    return LogisticRisk(
        a, b, "delta_v_kmh", WANG_2022,
        domain=f"car occupants, NASS-CDS 2010-2015, MAIS coded in AIS 2005/2008; {data}; stimulus the total "
               f"delta-v of the occupant's vehicle [mph]",
        where_read=f"appendix table {table} of the report, as quoted by public implementations ({REFERENCE})",
        printed=_WANG_CHECKS.get((mode, severity), ()), source_unit="mph",
        id=f"wang2022-{mode}-{_SEVERITY_ID[severity]}", provenance=_WANG_PROVENANCE, confidence=_WANG_CONFIDENCE)


#: Wang (2022) by (crash mode, severity): modes ``frontal``, ``rear``, ``all``.
WANG: dict[tuple[str, str], LogisticRisk] = {key: _wang(*key) for key in WANG_COEFFICIENTS}

# -- Rosén and Sander (2009) ---------------------------------------------------------------------

#: The label it carries in every table and figure.
CYCLIST_STAND_IN = "pedestrian curve (Rosén and Sander 2009) as a conservative stand-in for cyclists"
ROSEN_SANDER_2009 = LogisticRisk(
    -6.9, 0.090, "car_impact_speed_kmh",
    Citation("Rosén E, Sander U", 2009, "Pedestrian fatality risk as a function of car impact speed",
             "Accident Analysis and Prevention 41(3):536-542"),
    domain="adult pedestrians struck by the front of a car, GIDAS 1999-2007; stimulus the car's impact speed [km/h]. "
           "Used for cyclists as a conservative stand-in: Nie, Li and Yang (2015, 50 % fatality at 67.6 km/h for "
           "cyclists, 65.4 km/h for pedestrians) and Lubbe, Wu and Jeppsson (2022) put cyclists at or below "
           "pedestrians at the same speed",
    where_read=f"P(fatal) = 1 / (1 + exp(6.9 - 0.090 v)), as quoted by five or more independent public "
               f"implementations ({REFERENCE}, section 2)",
    printed=tuple(PrintedValue(v, p, f"{REFERENCE}, section 2: computed at {v:.0f} km/h", 5e-5, computed=True)
                  for v, p in ((30.0, 0.0148), (40.0, 0.0356), (50.0, 0.0832))),
    id="rosen-sander2009",
    provenance="coefficients as quoted by public implementations of Rosén and Sander (2009); they reproduce the "
               "abstract's 'more than twice as high' at 50 as at 40 km/h (ratio 2.34) and 'more than five times' "
               "as at 30 km/h (ratio 5.63)",
    confidence="high (for pedestrians; a stand-in for cyclists)",
)

# -- the registry --------------------------------------------------------------------------------

_EMPTY_REASON = "no published function with readable coefficients was found (docs/injury.md, appendix)"
_DRIVER_VS_BICYCLE = ("no function for the driver of a car in a crash with a bicycle: the delta-v curves are fitted on "
                      "crashes between vehicles, and such a driver's delta-v is a few km/h")
#: How the Wang sets serve the car-occupant impact types, and the label each carries.
_WANG_FOR_IMPACT = {
    "frontal": ("frontal", "Wang 2022, frontal"),
    "near_side": ("all", "Wang 2022, all crash modes (no side curve registered)"),
    "far_side": ("all", "Wang 2022, all crash modes (no side curve registered)"),
    "rear": ("rear", "Wang 2022, rear-end"),
}
JOKSCH_LABEL = "Joksch 1993, every impact direction"


def _slot_functions(slot: RiskSlot) -> tuple[Registered, ...]:
    """The functions of a slot in the registry's order (the first serves it by default)."""
    if slot.population == "car_occupant":
        mode, label = _WANG_FOR_IMPACT[slot.impact]
        out = [Registered(WANG[(mode, slot.severity)], label)]
        if slot.severity == "fatal":
            out.append(Registered(JOKSCH_1993, JOKSCH_LABEL))
        return tuple(out)
    if slot.population == "cyclist" and slot.severity == "fatal":
        return (Registered(ROSEN_SANDER_2009, CYCLIST_STAND_IN),)
    return ()


#: Publications found for the slots that stay empty (docs/injury.md, appendix).
_CANDIDATES = {
    "car_occupant_vs_cyclist": (),
    "cyclist": (_LUBBE_2022, _TARGET, _NIE_2015, _HEAD_2012),
}


def _entries() -> dict[str, SlotEntry]:
    entries = {}
    for population, impacts in POPULATIONS.items():
        for impact in impacts:
            for severity in SEVERITIES:
                slot = RiskSlot(population, impact, severity)
                functions = _slot_functions(slot)
                for registered in functions:  # the registry's own check, as register() does it
                    failures = verify_printed_values(registered.function)
                    assert not failures, (slot.key, failures)
                reason = "" if functions else (_DRIVER_VS_BICYCLE if population == "car_occupant_vs_cyclist" else _EMPTY_REASON)
                entries[slot.key] = SlotEntry(slot, functions, reason=reason,
                                              candidates=() if functions else _CANDIDATES.get(population, ()))
    return entries


def default_registry() -> RiskRegistry:
    """The project's registry (a fresh copy): every slot, its functions in order, or why it is empty."""
    return RiskRegistry(_entries())


def registry_for(choices: dict[str, str] | None = None) -> RiskRegistry:
    """The project's registry with a study's choices (slot key -> function id) applied."""
    registry = default_registry()
    return registry.choose(choices) if choices else registry


#: Every function of the project's registry by id.
_ALL: tuple[RiskFunction, ...] = (*WANG.values(), ROSEN_SANDER_2009, JOKSCH_1993)
FUNCTIONS: dict[str, RiskFunction] = {f.id: f for f in _ALL}
