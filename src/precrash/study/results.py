"""What a study run holds: the runs, the configurations table, the study and its manifest.

:class:`StudyRun` is the study layer's result (the runner returns it, :func:`load_run` reads
one back from a results folder). The outcome table joins the runs with the identifying columns
of the configurations table on ``config``; swept settings come from the study's plan, never
from column positions. Tables, figures and the report are made above this layer
(:class:`precrash.results.StudyResults`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import InputError, PrecrashError
from ..systems.brakes import HEADLINE
from .model import Study, study_from_dict
from .plan import planned_configurations
from .store import MANIFEST, STUDY_FILE, ResultsStore, sort_outcomes
from .sweep import configurations_frame, swept_parameters

#: Columns of the configurations table joined onto every run of the outcome table.
IDENTIFYING = ("sweep", "label", "variant")


class StudyRun:
    """A study's runs.

    Attributes:
        runs: one row per (configuration, case): the columns of :mod:`precrash.schema` and
            ``case_index``, sorted by ``config`` then ``case_index``.
        outcomes: the runs joined with ``sweep``, ``label``, ``variant``, the headline settings
            (``pb.ttc_threshold_s``, ``plant.friction_known``, ``aeb.use_tte``; missing where they
            do not apply) and the swept settings, on ``config``.
        study: the :class:`Study` that was run.
        manifest: provenance and timings (see :mod:`precrash.study.store`).
        directory: the results folder, or None for a run kept in memory.
        chunks_run: how many chunks this session simulated (0 for a run read from its folder).
        repaired: the files of the folder this session found missing or damaged and made again,
            as ``path missing`` or ``path damaged`` (:attr:`~precrash.study.store.ResultsStore.repaired`).
    """

    chunks_run: int
    repaired: list[str]

    def __init__(self, runs: pd.DataFrame, study: Study, manifest: dict[str, Any], directory: str | Path | None = None,
                 *, configurations: pd.DataFrame | None = None):
        self.runs = runs
        self.study = study
        self.manifest = manifest
        self.directory = Path(directory) if directory is not None else None
        self.chunks_run = 0
        self.repaired = []
        if configurations is None:
            configurations = configurations_frame(planned_configurations(study))
        self._configurations = configurations
        self.outcomes = self._join(runs)

    def _join(self, runs: pd.DataFrame) -> pd.DataFrame:
        columns = ["config", *IDENTIFYING, *dict.fromkeys([*HEADLINE, *self.parameters])]
        runs = runs.drop(columns=[c for c in columns[1:] if c in runs.columns])  # an outcome table given as runs
        joined = runs.merge(self._configurations[columns], on="config", how="left", validate="many_to_one")
        order = [c for c in runs.columns[: list(runs.columns).index("avoided")]] + columns[1:]
        order += [c for c in joined.columns if c not in order]
        return sort_outcomes(joined[order])

    def __repr__(self) -> str:
        where = f", directory={str(self.directory)!r}" if self.directory else ""
        return f"{type(self).__name__}(study={self.study.name!r}, rows={len(self.runs)}, configurations={len(self._configurations)}{where})"

    @property
    def parameters(self) -> list[str]:
        """The swept settings (flat names), in the order of the study file."""
        stored = self.manifest.get("swept_parameters")
        return list(stored) if stored is not None else swept_parameters(planned_configurations(self.study))

    @property
    def rejected(self) -> pd.DataFrame:
        """Cases that were not simulated, with the reason."""
        return pd.DataFrame(self.manifest.get("rejected", []), columns=["case_id", "source", "reason"])

    def configurations(self) -> pd.DataFrame:
        """One row per configuration: ``config``, sweep, label, variant, system, sensor set and
        every setting by its flat name (missing where it does not apply)."""
        return self._configurations


def read_run(directory: str | Path, *, partial: bool = False) -> tuple[pd.DataFrame, Study, dict[str, Any], pd.DataFrame]:
    """(runs, study, manifest, configurations) of a results folder, every recorded file verified first.

    A missing, damaged (content hash), extra or duplicated file is an error naming the file. A
    run that did not finish is an error, unless ``partial`` (then the runs are the chunks that
    were done).
    """
    directory = Path(directory)
    store = ResultsStore(directory)
    manifest = store.read_manifest()
    if manifest is None or not (directory / STUDY_FILE).is_file():
        raise InputError(f"not a precrash results folder (no {MANIFEST} or {STUDY_FILE})", file=str(directory))
    store.manifest = manifest
    finished = manifest.get("status") == "complete" and (manifest.get("stages", {}).get("parts") or {}).get("complete")
    if not finished and not partial:
        raise InputError(
            f"the run did not finish (status {manifest.get('status')!r}); run the study again with this folder "
            "to finish it, or load_results(..., partial=True)",
            file=str(directory),
        )
    store.verify()
    try:
        data = tomllib.loads((directory / STUDY_FILE).read_text(encoding="utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as error:
        raise InputError(f"not a readable study file ({error})", file=str(directory / STUDY_FILE)) from None
    study = study_from_dict(data, file=str(directory / STUDY_FILE))
    runs = store.read_outcomes(verify=False)
    expected = manifest.get("n_runs")
    if not partial and expected is not None and len(runs) != expected:
        raise PrecrashError(f"{directory}: holds {len(runs)} outcome rows, the run has {expected}")
    return runs, study, manifest, store.read_configurations()


def load_run(directory: str | Path, *, partial: bool = False) -> StudyRun:
    """A :class:`StudyRun` read from its results folder (see :func:`read_run`)."""
    runs, study, manifest, configurations = read_run(directory, partial=partial)
    return StudyRun(runs, study, manifest, directory, configurations=configurations)
