"""precrash: prospective safety assessment of intersection braking systems.

The public API, small on purpose::

    import precrash
    cases = precrash.load_cases("default")            # or a PCM database, openPASS case, ...
    outcomes = precrash.simulate(cases, system="two-stage", sensor_set="1R1V", v2x_ttc_s=2.0)

``simulate`` returns a pandas DataFrame with one row per case (columns: :mod:`precrash.schema`;
``outcomes.precrash.configurations`` and ``outcomes.precrash.rejected`` are the tables that come
with it, see :mod:`precrash.simulation`). ``precrash.plot_case(cases, "SYN0005", system="aeb")``
returns the picture of one case as a matplotlib Figure (see :mod:`precrash.report.case_plot`).
A whole study (the paper's grid, or a study file
of your own) runs with::

    results = precrash.run_study("paper", out="results/paper")   # preset name, TOML file or Study
    results.outcomes, results.summary(), results.tables()
    results = precrash.load_results("results/paper")
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .version import __version__

# The API is imported on first use (PEP 562): `import precrash` and `precrash --help` stay quick,
# and numba, pandas and matplotlib load only when a command needs them.
_API: dict[str, str] = {
    "ConfigurationError": ".errors",
    "InputError": ".errors",
    "PrecrashError": ".errors",
    "load_cases": ".cases.sources",
    "simulate": ".simulation",
    "SYSTEMS": ".systems.brakes",
    "Configuration": ".systems.brakes",
    "configure": ".systems.brakes",
    "SENSOR_SETS": ".systems.sensors",
    "Study": ".study",
    "load_study": ".study",
    "StudyResults": ".results",
    "load_results": ".results",
    "run_study": ".results",
    "run_sensitivity": ".results",
    "load_sensitivity": ".results",
    "plot_case": ".report.case_plot",
}

__all__ = [*sorted(_API), "__version__"]

if TYPE_CHECKING:  # for type checkers and IDEs: the same names, imported eagerly
    from .cases.sources import load_cases  # noqa: F401
    from .errors import ConfigurationError, InputError, PrecrashError  # noqa: F401
    from .report.case_plot import plot_case  # noqa: F401
    from .results import StudyResults, load_results, load_sensitivity, run_sensitivity, run_study  # noqa: F401
    from .simulation import simulate  # noqa: F401
    from .study import Study, load_study  # noqa: F401
    from .systems.brakes import SYSTEMS, Configuration, configure  # noqa: F401
    from .systems.sensors import SENSOR_SETS  # noqa: F401


def __getattr__(name: str) -> Any:
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'precrash' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
