"""From avoided crashes to people: delta-v, injury risk, expected casualties and the yearly
benefit with bootstrap intervals (docs/injury.md). Self-contained: it takes plain arrays and
DataFrames, so the study, the report and the readers can call it without coupling to them.
"""

from .benefit import case_benefit, case_casualties, expected_casualties, participant_table, yearly_benefit  # noqa: F401
from .bootstrap import CaseBootstrap, percentile_interval, weighted_share, weighted_total  # noqa: F401
from .changed import raised_harm_runs  # noqa: F401
from .delta_v import PLASTIC_RESTITUTION, DeltaV, delta_v, delta_v_from_headings, impact_sector, occupant_impact  # noqa: F401
from .masses import DEFAULT_MASS_KG, case_masses, default_mass_kg, draw_masses_kg  # noqa: F401
from .published import FUNCTIONS, JOKSCH_1993, ROSEN_SANDER_2009, WANG, default_registry, registry_for  # noqa: F401
from .risk import (  # noqa: F401
    Citation,
    LogisticRisk,
    PowerRisk,
    PrintedValue,
    RiskRegistry,
    RiskSlot,
    verify_printed_values,
)
