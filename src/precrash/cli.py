"""The ``precrash`` command line.

Every error precrash raises on purpose is printed as one line, ``error: ...``, with exit code 2;
no traceback. Sub-commands live in small functions here and call the Python API.
"""

from __future__ import annotations

import atexit
import gc
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

import typer

from .errors import PrecrashError, require_extra
from .files import check_output_file, check_output_folder
from .printable import capped, printable

# Plain click help (rich_markup_mode=None): flags are shown as flags, not as "<bool>" options;
# tracebacks of real bugs without local variables (they can hold whole case sets).
app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    rich_markup_mode=None,
    pretty_exceptions_show_locals=False,
    help="Closed-loop pre-crash simulation of intersection braking systems.",
)
cases_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Inspect, list, convert and generate case sets.")
app.add_typer(cases_app, name="cases")
log = logging.getLogger("precrash")


def _print_version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"precrash {__version__}")
        raise typer.Exit()


@app.callback()
def _global_options(
    version: bool = typer.Option(False, "--version", callback=_print_version, is_eager=True, help="print the version and exit"),
    verbose: int = typer.Option(0, "--verbose", "-v", count=True, help="more diagnostics on stderr (-v info, -vv debug)"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="only errors on stderr (no rejected-case lines)"),
) -> None:
    """Closed-loop pre-crash simulation of intersection braking systems."""
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    configure_logging(level)


class _SafeFormatter(logging.Formatter):
    """Log lines with the control characters of ids and values escaped, each line capped."""

    def format(self, record: logging.LogRecord) -> str:
        return capped(printable(super().format(record), lines=True))


def configure_logging(level: int) -> None:
    """Diagnostics of the ``precrash`` loggers to stderr as ``LEVEL: message`` lines."""
    logger = logging.getLogger("precrash")
    logger.setLevel(level)
    if not any(getattr(h, "_precrash_cli", False) for h in logger.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler.setFormatter(_SafeFormatter("%(levelname)s: %(message)s"))
        handler._precrash_cli = True  # type: ignore[attr-defined]
        logger.addHandler(handler)
        logger.propagate = False
    for existing in logger.handlers:
        if getattr(existing, "_precrash_cli", False) and isinstance(existing, logging.StreamHandler):  # ours: always one
            existing.stream = sys.stderr  # the current stderr (test runners swap it)


# Options shared by the commands that simulate (simulate, show, ncap).
_SOURCE_ARG_HELP = "'default', a case store, a PCM database, an openPASS case, an .xosc file (or folder), trajectory tables or ncap:..."
SYSTEM = typer.Option("two-stage", help="none, aeb, v2x or two-stage")
SENSOR_SET = typer.Option("1R1V", "--sensor-set", help="1V, 1R1V or 5R1V")
V2X_TTC = typer.Option(None, "--v2x-ttc", help="TTC threshold of the V2X partial brake [s] (the setting pb.ttc_threshold_s)")
FRICTION_KNOWN = typer.Option(False, "--friction-known", help="the stopping-distance plan knows the road friction (plant.friction_known=true)")
NO_TTE = typer.Option(False, "--no-tte", help="the AEB does not wait for 'no time to evade' (aeb.use_tte=false)")
PREDICTION = typer.Option(None, "--prediction", help="prediction model: cv (the paper's), ca, ctrv, route or intent (prediction.model)")
SET = typer.Option([], "--set", help="NAME=VALUE for any setting, e.g. aeb.ttc_threshold_s=1.0 (repeatable; `precrash settings` lists them)")
ENGINE = typer.Option("kernel", help="kernel (fast) or reference (the plain oracle)")
VIA = typer.Option(None, "--via", help="esmini: play .xosc sources in esmini and read its log (any OpenSCENARIO it plays)")
ESMINI = typer.Option(None, "--esmini", help="the esmini binary for --via esmini (default: $PRECRASH_ESMINI, else esmini on the PATH)")


def configuration(system: str, sensor_set: str, v2x_ttc: float | None = None, friction_known: bool = False,
                  no_tte: bool = False, set_: Sequence[str] = (), prediction: str | None = None):
    """The Configuration the shared options describe.

    An option and a ``--set`` of the same setting (``--v2x-ttc 1.5 --set pb.ttc_threshold_s=2``),
    or two ``--set`` of one setting with different values, are an error naming both. An option
    or setting that does not apply to the system is noted on stderr.
    """
    from .systems.brakes import configure
    from .systems.parameters import parse_override

    given: dict[str, tuple[str, object]] = {}

    def give(name: str, source: str, value) -> None:
        if name in given and given[name][1] != value:
            raise PrecrashError(f"{given[name][0]} and {source} both set {name}; give one")
        given[name] = (source, value)

    for item in set_:
        name, value = parse_override(item)
        give(name, f"--set {item.strip()}", value)
    options = {"pb.ttc_threshold_s": ("--v2x-ttc", v2x_ttc), "plant.friction_known": ("--friction-known", True if friction_known else None),
               "aeb.use_tte": ("--no-tte", False if no_tte else None), "prediction.model": ("--prediction", prediction)}
    for name, (flag, value) in options.items():
        if value is not None:
            shown = f"{flag} {value:g}" if isinstance(value, float) else (f"{flag} {value}" if isinstance(value, str) else flag)
            if name in given:
                raise PrecrashError(f"{shown} and {given[name][0]} both set {name}; give one")
            given[name] = (shown, value)
    config = configure(system, sensor_set, settings={name: value for name, (_, value) in given.items()})
    for name, (source, _) in given.items():
        if not config.applies(name):
            typer.echo(f"note: {source} does not apply to the system {config.system}; it has no effect", err=True)
    return config


def engine_progress(engine: str):
    """Progress for a simulation: the bar in a terminal; for the slow reference engine also plain
    lines on stderr where there is no terminal (a log, a pipe)."""
    if engine not in ("kernel", "reference"):
        raise PrecrashError(f"--engine must be kernel or reference, not {engine!r}")
    return None if engine == "kernel" or sys.stderr.isatty() else "lines"


def write_table(frame, out: Path) -> None:
    """Write a DataFrame as .csv or .parquet, chosen by the file name."""
    suffix = out.suffix.lower()
    check_output_file(out, (".csv", ".parquet"))
    out.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".csv":
        frame.to_csv(out, index=False)
    else:
        from .schema import write_parquet

        write_parquet(frame, out)


@app.command()
def simulate(
    source: str = typer.Argument(..., help=_SOURCE_ARG_HELP),
    system: str = SYSTEM,
    sensor_set: str = SENSOR_SET,
    v2x_ttc: float | None = V2X_TTC,
    friction_known: bool = FRICTION_KNOWN,
    no_tte: bool = NO_TTE,
    set_: list[str] = SET,
    prediction: str | None = PREDICTION,
    paper_filter: bool = typer.Option(False, "--paper-filter", help="keep only the paper's field of effect"),
    engine: str = ENGINE,
    why: str | None = typer.Option(None, "--why", help="print the timeline that explains the cause of one case"),
    out: Path | None = typer.Option(None, "--out", help="outcome table, .csv or .parquet"),
    case: list[str] = typer.Option([], "--case", help="a case id to simulate (repeatable; default: every case)"),
    via: str | None = VIA,
    esmini: str | None = ESMINI,
) -> None:
    """Re-simulate every case of SOURCE with a braking system fitted."""
    import pandas as pd

    from .cases.sources import load_cases
    from .simulation import simulate_configurations, summary_line

    if out is not None:
        check_output_file(out, (".csv", ".parquet"))
        for beside in (".configurations.csv", ".rejected.csv"):  # written next to it
            check_output_file(out.with_name(out.stem + beside), (".csv",))
    progress = engine_progress(engine)
    config = configuration(system, sensor_set, v2x_ttc, friction_known, no_tte, set_, prediction)
    cases = load_cases(source, paper_filter=paper_filter, dt=config.plant.dt_s, case_ids=case or None, via=via, esmini=esmini)
    if len(cases) == 0:
        reasons = "; ".join(f"{r.case_id}: {r.reason}" for r in cases.rejected[:5])
        raise PrecrashError(f"no usable case in {source}" + (f" ({reasons})" if reasons else ""))
    outcomes = simulate_configurations(cases, [config], engine=engine, progress=progress)
    if out is not None:
        write_table(outcomes, out)
        outcomes.precrash.configurations.to_csv(out.with_name(out.stem + ".configurations.csv"), index=False)
        if cases.rejected:
            rejected = out.with_name(out.stem + ".rejected.csv")
            pd.DataFrame([r.as_dict() for r in cases.rejected]).to_csv(rejected, index=False)
            log.warning("%d rejected cases listed in %s", len(cases.rejected), rejected)
    line = summary_line(outcomes)
    typer.echo(f"{config.summary_line()}: {line}")
    for rejection in cases.rejected:
        log.warning("rejected %s: %s", rejection.case_id, rejection.reason)
    if why is not None:
        from .analysis.timeline import explain

        typer.echo(printable(explain(cases, why, config), lines=True))


@app.command("settings")
def settings_command() -> None:
    """List every setting: flat name (for --set and study files), default, kind, meaning, unit and
    where the default comes from (the paper, a MODEL.md or precrash decision, or the calibration
    of the synthetic default set)."""
    from .systems.parameters import SETTINGS
    from .vocabulary import format_value

    for spec in SETTINGS.values():
        kind = "|".join(spec.choices) if spec.choices else spec.kind.__name__
        unit = f" [{spec.unit}]" if spec.unit else ""
        typer.echo(f"{spec.name:34s} {format_value(spec.default):>8s}  {kind:6s} {spec.doc}{unit}; default from: {spec.origin}")


# -- cases info / cases convert ------------------------------------------------------------------
_SOURCE_HELP = "'default', a case store, a PCM database (.mdb/.accdb/.sqlite/CSV folder), an openPASS case, an .xosc file (or folder), trajectory tables (folder or mapping.toml) or ncap:..."
_EGO_HELP = "PCM participant (openPASS/OpenSCENARIO entity) number of the ego, from 1 (default 1)"


@cases_app.command("info")
def cases_info(
    source: str = typer.Argument("default", help=_SOURCE_HELP),
    paper_filter: bool = typer.Option(False, "--paper-filter", help="keep only the paper's field of effect"),
    ego_participant: int | None = typer.Option(None, "--ego-participant", help=_EGO_HELP),
) -> None:
    """Counts and composition of a case set, and what was rejected and why."""
    from .cases.sources import load_cases
    from .cases.summary import composition_table

    cases = load_cases(source, paper_filter=paper_filter, ego_participant=ego_participant)
    typer.echo(printable(composition_table(cases, source), lines=True))


@cases_app.command("convert")
def cases_convert(
    source: str = typer.Argument(..., help=_SOURCE_HELP),
    out: Path = typer.Argument(..., help="the case store to write (.npz)"),
    paper_filter: bool = typer.Option(False, "--paper-filter", help="keep only the paper's field of effect"),
    ego_participant: int | None = typer.Option(None, "--ego-participant", help=_EGO_HELP),
    lossless: bool = typer.Option(False, "--lossless", help="store float64 values (default: compact, 1 mm / 1 µrad resolution)"),
    via: str | None = VIA,
    esmini: str | None = ESMINI,
) -> None:
    """Read, validate and (optionally) filter the cases of SOURCE and write them to a case store."""
    from .cases.sources import load_cases
    from .cases.store import save_cases

    check_output_file(out, (".npz",), "case store")
    cases = load_cases(source, paper_filter=paper_filter, ego_participant=ego_participant, via=via, esmini=esmini)
    for rejection in cases.rejected:
        log.warning("rejected %s: %s", rejection.case_id, rejection.reason)
    if len(cases) == 0:
        raise PrecrashError(f"no usable case in {source} ({len(cases.rejected)} rejected); nothing written")
    save_cases(cases.cases, out, compact=not lossless)
    typer.echo(f"wrote {len(cases)} cases to {out} ({len(cases.rejected)} rejected)")


# -- end of cases info / cases convert ------------------------------------------------------------

# -- cases list and export (issue 15) ---------------------------------------------------------------
@cases_app.command("list")
def cases_list(
    source: str = typer.Argument(..., help=_SOURCE_HELP),
    paper_filter: bool = typer.Option(False, "--paper-filter", help="keep only the paper's field of effect"),
    ego_participant: int | None = typer.Option(None, "--ego-participant", help=_EGO_HELP),
) -> None:
    """The case ids of SOURCE, one line each with a summary; then the rejected ones with their reason."""
    from .cases.listing import case_line
    from .cases.sources import load_cases

    cases = load_cases(source, paper_filter=paper_filter, ego_participant=ego_participant)
    for case in cases.cases:
        typer.echo(printable(case_line(case)))
    for rejection in cases.rejected:
        typer.echo(capped(printable(f"{rejection.case_id}  rejected: {rejection.reason}")))
    log.info("%d cases, %d rejected", len(cases), len(cases.rejected))


@app.command("export")
def export_command(
    source: str = typer.Argument(..., help=_SOURCE_ARG_HELP),
    out: Path = typer.Option(..., "--out", help="folder for tables/ (parquet, csv) and xosc/<system>/"),
    case: list[str] = typer.Option([], "--case", help="a case id to export (repeatable; default: every case)"),
    system: list[str] = typer.Option([], "--system", help="none, aeb, v2x or two-stage (repeatable; default: none, the recorded cases)"),
    sensor_set: str = SENSOR_SET,
    v2x_ttc: float | None = V2X_TTC,
    friction_known: bool = FRICTION_KNOWN,
    no_tte: bool = NO_TTE,
    set_: list[str] = SET,
    prediction: str | None = PREDICTION,
    format_: list[str] = typer.Option([], "--format", help="parquet, csv or xosc (repeatable; default: all three)"),
    paper_filter: bool = typer.Option(False, "--paper-filter", help="keep only the paper's field of effect"),
) -> None:
    """Write the simulated runs (ego with the system, opponent as recorded) as trajectory tables and OpenSCENARIO."""
    from .cases.sources import load_cases
    from .export import export_runs

    check_output_folder(out)
    formats = tuple(format_) or ("parquet", "csv", "xosc")
    if "xosc" in formats:
        require_extra("scenariogeneration", "precrash export's OpenSCENARIO files (leave them out with --format parquet --format csv)", "export")
    configs = [configuration(name, sensor_set, v2x_ttc, friction_known, no_tte, set_, prediction) for name in (system or ["none"])]
    cases = load_cases(source, paper_filter=paper_filter, dt=configs[0].plant.dt_s, case_ids=case or None)
    for rejection in cases.rejected:
        log.warning("rejected %s: %s", rejection.case_id, rejection.reason)
    if len(cases) == 0:
        raise PrecrashError(f"no usable case in {source}; nothing written")
    files = export_runs(cases, None, configs, out, formats=formats)
    typer.echo(f"exported {len(cases)} cases x {len(configs)} systems: {len(files['xosc'])} .xosc files, {len(files['tables'])} table files in {out}")
# -- end of cases list and export ---------------------------------------------------------------------

# ---- precrash show (issue 8: pictures of a case) ------------------------------------------
@app.command()
def show(
    source: str = typer.Argument(..., help=_SOURCE_ARG_HELP),
    case_id: str = typer.Argument(..., help="the case to draw"),
    system: str = SYSTEM,
    sensor_set: str = SENSOR_SET,
    v2x_ttc: float | None = V2X_TTC,
    friction_known: bool = FRICTION_KNOWN,
    no_tte: bool = NO_TTE,
    set_: list[str] = SET,
    prediction: str | None = PREDICTION,
    out: Path = typer.Option(..., "--out", help="the picture: .png or .svg, or .html for the animated page"),
) -> None:
    """Draw one case re-simulated with a system: bird's-eye view, signals, crash cause."""
    from .report.case_page import write_case_page
    from .report.case_plot import save_figure, story_figure, story_of

    suffix = out.suffix.lower()
    check_output_file(out, (".png", ".svg", ".html"))
    config = configuration(system, sensor_set, v2x_ttc, friction_known, no_tte, set_, prediction)
    story = story_of(source, case_id, config=config)
    if suffix == ".html":
        write_case_page(story, out)
    else:
        save_figure(story_figure(story), out)
    typer.echo(printable(f"{story.headline} ({story.configuration_line}) -> {out}"))


# ---- end of precrash show ------------------------------------------------------------------

# -- synthetic case set and case-set figures (issue 3) ----------------------------------------------
@cases_app.command("generate")
def cases_generate(
    n: int = typer.Option(1000, "--n", help="number of cases"),
    seed: int = typer.Option(2025, "--seed", help="random seed (the embedded default set uses 2025)"),
    out: Path = typer.Option(..., "--out", help="case store to write (.npz)"),
) -> None:
    """Generate a synthetic set of intersection crashes (deterministic: same seed, same bytes)."""
    from .cases.store import save_cases
    from .cases.synthetic import generate_cases

    check_output_file(out, (".npz",), "case store")
    if n < 1 or seed < 0:
        raise PrecrashError("--n must be at least 1 and --seed a non-negative integer")
    cases, report = generate_cases(n, seed, progress=None)
    save_cases(cases, out)
    for line in report.lines():
        typer.echo(line)
    typer.echo(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")


@cases_app.command("calibrate")
def cases_calibrate(
    pool: int = typer.Option(2000, "--pool", help="cases drawn per round (the candidate pool)"),
    rounds: int = typer.Option(3, "--rounds", help="rounds (each draws a new pool from the last optimum)"),
    maxiter: int = typer.Option(120, "--maxiter", help="generations of differential evolution per round"),
    popsize: int = typer.Option(10, "--popsize", help="population size multiplier of differential evolution"),
    seed: int = typer.Option(11, "--seed", help="seed of the search (optimiser and pools)"),
    n: int = typer.Option(1000, "--n", help="cases of the regenerated set"),
    set_seed: int = typer.Option(2025, "--set-seed", help="seed of the regenerated set"),
    out: Path = typer.Option(..., "--out", help="calibration record to write (.json; the shipped one is src/precrash/data/synthetic_calibration.json)"),
    store: Path | None = typer.Option(None, "--store", help="also write the regenerated case set here (.npz)"),
    cache: Path | None = typer.Option(None, "--cache", help="folder to keep the simulated pools in (a rerun with the same settings reads them)"),
) -> None:
    """Calibrate the synthetic population to the paper's 18 cause shares (needs the 'calibrate' extra: scipy).

    The shipped record is also where the model's default of evasion.lat_accel_mps2 lives: written
    there (--out src/precrash/data/synthetic_calibration.json), the chosen value is the default
    of every command, the Python API and every preset."""
    require_extra("scipy", "precrash cases calibrate", "calibrate")
    from .cases.synthetic.calibrate import Settings, calibrate, finish, write_record

    if out.suffix.lower() != ".json":
        raise PrecrashError(f"the calibration record must end in .json, not {out.name!r}")
    if store is not None and store.suffix.lower() != ".npz":
        raise PrecrashError(f"the case store must end in .npz, not {store.name!r}")
    if min(pool, rounds, maxiter, popsize, n) < 1 or seed < 0 or set_seed < 0:
        raise PrecrashError("--pool, --rounds, --maxiter, --popsize and --n must be at least 1, the seeds non-negative")
    record = calibrate(Settings(pool_cases=pool, rounds=rounds, maxiter=maxiter, popsize=popsize, seed=seed), log=typer.echo, cache=cache)
    record = finish(record, n, set_seed, store, log=typer.echo)
    write_record(record, out)
    typer.echo(f"wrote {out}")
    typer.echo(shipped_record_note(out, record["evade_lat_accel_mps2"]))


def shipped_record_note(out: Path, evade: float) -> str:
    """Whether the record just written at ``out`` is the shipped one, which holds the model's
    default of evasion.lat_accel_mps2, and what that default now is."""
    from importlib import resources

    from .systems.components import CALIBRATION_FILE

    shipped = Path(str(resources.files("precrash").joinpath(CALIBRATION_FILE)))
    if out.resolve() == shipped.resolve():
        return f"the model's default evasion.lat_accel_mps2 is now {evade:g} m/s^2 (read from {shipped})"
    return (f"the model's default evasion.lat_accel_mps2 is read from {shipped}; this record chose {evade:g} m/s^2: "
            f"write the record there (--out) to make the calibration the default")


@cases_app.command("plot")
def cases_plot(
    source: str = typer.Argument("default", help="any case source"),
    out: Path = typer.Option(..., "--out", help="figure to write (.png, .pdf or .svg)"),
) -> None:
    """Draw the distributions of a case set (types, sides, obstructions, speeds, angles, friction, behaviours)."""
    from .cases.plots import plot_composition
    from .cases.sources import load_cases

    check_output_file(out, (".png", ".pdf", ".svg"), "figure")
    cases = load_cases(source)
    if len(cases) == 0:
        raise PrecrashError(f"no usable case in {source}")
    plot_composition(cases, out, title=f"{source}: {len(cases)} cases")
    typer.echo(f"wrote {out}")
# -- end of issue 3 block ------------------------------------------------------------------------------


# --- precrash ncap: the Euro NCAP junction test points (issue 7) -----------------------------
@app.command()
def ncap(
    protocol: str = typer.Option("2026", "--protocol", help="2023 (AEB Car-to-Car v4.3.1) or 2026 (Crash Avoidance - Frontal Collisions v1.1)"),
    family: str | None = typer.Option(None, "--family", help="one family, e.g. CCCscp, CCFtap, CBNA (default: all)"),
    range_: str | None = typer.Option(None, "--range", help="StandardRange or ExtendedRange (2026; default: both)"),
    system: str = SYSTEM,
    sensor_set: str = SENSOR_SET,
    v2x_ttc: float | None = V2X_TTC,
    friction_known: bool = FRICTION_KNOWN,
    no_tte: bool = NO_TTE,
    control_point: str = typer.Option("front_axle", "--control-point", help="VUT point on the turn path: front_axle (protocol) or rear_axle (esmini)"),
    set_: list[str] = SET,
    prediction: str | None = PREDICTION,
    engine: str = ENGINE,
    out: Path = typer.Option(..., "--out", help="folder for test_points.parquet/.csv, scores.csv, grids.md, grid_*.png"),
) -> None:
    """Run a braking system over the Euro NCAP junction test matrix and score it as the protocol does."""
    from .cases.caseset import CaseSet
    from .cases.ncap import ncap_cases
    from .report.ncap_grid import write_ncap_report
    from .simulation import simulate_configurations

    check_output_folder(out)
    spec = "/".join(part for part in (protocol, family, range_) if part)
    progress = engine_progress(engine)
    config = configuration(system, sensor_set, v2x_ttc, friction_known, no_tte, set_, prediction)
    cases = CaseSet.from_cases(ncap_cases(spec, control_point=control_point, dt=config.plant.dt_s), dt=config.plant.dt_s, strict=True)
    outcomes = simulate_configurations(cases, [config], engine=engine, progress=progress)
    label = config.summary_line()
    files = write_ncap_report(cases, outcomes, out, heading=f"Euro NCAP {spec}: {label}")
    from .report.ncap_score import point_table, score

    for row in score(point_table(cases, outcomes)).itertuples():
        typer.echo(f"{row.protocol} {row.family:7s} {row.range or '-':8s} avoided {row.avoided:3d} of {row.test_points:3d}  points {row.points:.3f} of {row.available:g}")
    typer.echo(f"{label}: grids and tables in {files['markdown'].parent}")
# --- end precrash ncap ---------------------------------------------------------------------------

# -- precrash run: a whole study (study issue) ------------------------------------------------------
def check_run_options(chunk_size: int | None, workers: int | None, executor: str, out: Path) -> None:
    """The options `run` and `sensitivity` share, checked before any work."""
    if chunk_size is not None and chunk_size < 1:
        raise PrecrashError(f"--chunk-size must be at least 1 run, not {chunk_size}")
    if workers is not None and workers < 1:
        raise PrecrashError(f"--workers must be at least 1, not {workers}")
    if executor not in ("local", "processes", "dask"):
        raise PrecrashError(f"--executor must be local, processes or dask, not {executor!r}")
    check_output_folder(out)


@app.command("run")
def run_command(
    study: Path | None = typer.Argument(None, help="study file (TOML); or use --preset"),
    preset: str | None = typer.Option(None, "--preset", help="a study shipped with precrash, e.g. 'paper'"),
    out: Path = typer.Option(..., "--out", help="results folder (a run started again with it resumes)"),
    workers: int | None = typer.Option(None, "--workers", help="threads (local), processes, or Dask workers of a local cluster (default: all cores)"),
    scheduler: str | None = typer.Option(None, "--scheduler", help="address of a running Dask scheduler, e.g. tcp://host:8786"),
    executor: str = typer.Option("local", "--executor", help="local (this process, numba threads), processes (a process pool) or dask"),
    chunk_size: int | None = typer.Option(None, "--chunk-size", help="(case x configuration) runs per chunk [default 1000]"),
    restart: bool = typer.Option(False, "--restart", help="discard the results already in --out", metavar=""),
    prediction: list[str] = typer.Option([], "--prediction", help="sweep every configuration over these prediction models (repeatable): cv, ca, ctrv, route, intent"),
) -> None:
    """Run a study: simulate every configuration, then write tables, figures and report.html."""
    from .results import run_study
    from .study import load_study
    from .study import preset as load_preset

    if (study is None) == (preset is None):
        raise PrecrashError("name a study file or --preset NAME (one of them)")
    check_run_options(chunk_size, workers, executor, out)
    if preset is not None:
        chosen = load_preset(preset)
    else:
        assert study is not None  # exactly one of study and preset: checked above
        chosen = load_study(study)
    if prediction:
        chosen = chosen.with_axis("prediction.model", prediction)
    try:
        results = run_study(chosen, out=out, workers=workers, executor=executor, scheduler=scheduler, chunk_size=chunk_size, restart=restart)
    except KeyboardInterrupt:
        typer.echo(f"interrupted; the finished chunks are kept in {out}: run the same command again to resume", err=True)
        raise typer.Exit(code=130) from None
    timings = results.manifest["timings"]
    cases = results.manifest["cases"]
    runs = cases["n_cases"] * results.manifest["n_configurations"]
    if results.chunks_run and timings.get("runs_per_s"):
        now = results.manifest["sessions"][-1].get("runs", runs) if results.manifest.get("sessions") else runs
        done = (f"= {runs:,} runs" + (" simulated" if now == runs else f", {now:,} of them simulated now")
                + f" in {timings.get('simulate_s') or 0:.1f} s, {timings['runs_per_s']:,.0f} runs/s")
    else:
        done = "already simulated" + ("" if results.repaired else " (every stored file verified)")
    if results.repaired:
        shown = ", ".join(results.repaired[:4]) + (f" and {len(results.repaired) - 4} more" if len(results.repaired) > 4 else "")
        done += f"; repaired {shown} (every other stored file verified)"
    typer.echo(
        f"{results.study.name}: {cases['n_cases']} cases x {results.manifest['n_configurations']} configurations "
        f"{done}; {cases['n_rejected']} cases rejected"
    )
    if results.on_default_set:
        typer.echo("cases: the synthetic default set (made up from public statistics, calibrated on the paper's "
                   "published cause shares): not GIDAS, its numbers are not GIDAS results (docs/synthetic-cases.md)")
    typer.echo(f"report: {out / 'report.html'}")
# -- end of precrash run -------------------------------------------------------------------------------


@app.command("sensitivity")
def sensitivity_command(
    study: str = typer.Argument(..., help="a study file (TOML) or a preset name (e.g. 'assumptions') with a [sensitivity] table"),
    out: Path = typer.Option(..., "--out", help="results folder (a run started again with it resumes)"),
    workers: int | None = typer.Option(None, "--workers", help="threads (local), processes, or Dask workers of a local cluster (default: all cores)"),
    scheduler: str | None = typer.Option(None, "--scheduler", help="address of a running Dask scheduler, e.g. tcp://host:8786"),
    executor: str = typer.Option("local", "--executor", help="local (this process, numba threads), processes (a process pool) or dask"),
    chunk_size: int | None = typer.Option(None, "--chunk-size", help="(case x configuration) runs per chunk: every sample x whole cases [default 100000]"),
    restart: bool = typer.Option(False, "--restart", help="discard the results already in --out", metavar=""),
    method: str | None = typer.Option(None, "--method", help="replace the study's method: oat, sobol or morris"),
    samples: int | None = typer.Option(None, "--samples", help="replace the study's samples (sobol: N, a power of 2; morris: trajectories)"),
) -> None:
    """Sensitivity analysis: what each base configuration's shares depend on (docs/sensitivity.md)."""
    from .results import run_sensitivity
    from .study.indices import MEASURE
    from .study.model import as_study

    check_run_options(chunk_size, workers, executor, out)
    chosen = as_study(study)
    if (method is not None or samples is not None) and chosen.sensitivity is not None:
        chosen = chosen.with_sensitivity(method=method, samples=samples)
    try:
        results = run_sensitivity(chosen, out=out, workers=workers, executor=executor, scheduler=scheduler,
                                  chunk_size=chunk_size, restart=restart)
    except KeyboardInterrupt:
        typer.echo(f"interrupted; the finished chunks are kept in {out}: run the same command again to resume", err=True)
        raise typer.Exit(code=130) from None
    sensitivity = results.run.study.sensitivity
    assert sensitivity is not None  # run_sensitivity refuses a study without one
    manifest = results.run.manifest
    timings = manifest.get("timings", {})
    done = (f"{manifest['n_runs']:,} runs in {timings.get('simulate_s') or 0:.1f} s" if results.run.chunks_run
            else "already simulated (every stored file verified)")
    typer.echo(f"{chosen.name}: {sensitivity.method}, {len(sensitivity.factor)} factors, "
               f"{len(results.plan.bases)} base configurations, {manifest['n_configurations']} configurations, {done}")
    for points in results.plan.bases:
        ranked = results.ranked(points.base.index)
        top = ranked[ranked["applies"]].head(3)
        measure = MEASURE[sensitivity.method]
        words = ", ".join(f"{r.factor} ({getattr(r, measure):.2f})" for r in top.itertuples()) or "no factor applies to this system"
        share = f"avoided {ranked['value'].iloc[0]:.1f} %" if len(ranked) else "no index"
        typer.echo(f"  {points.base.label}: {share}; most: {words}")
    typer.echo(f"report: {out / 'report.html'}")


# -- precrash compare: two studies side by side -----------------------------------------------------
@app.command()
def compare(
    a: Path = typer.Argument(..., help="results folder A (as `precrash run --out` wrote it)"),
    b: Path = typer.Argument(..., help="results folder B"),
    out: Path = typer.Option(..., "--out", help="folder for comparison.md and comparison.csv"),
) -> None:
    """Compare two studies: B - A for every configuration both have, with 95 % intervals."""
    from .report.compare import compare_outcomes, write_comparison
    from .results import load_results

    check_output_folder(out)
    first, second = load_results(a), load_results(b)
    comparison = compare_outcomes(first.outcomes, second.outcomes)
    if comparison.table.empty:
        raise PrecrashError(f"{a} and {b} have no configuration in common (configurations are matched by label)")
    name_a, name_b = f"{first.study.name} ({a})", f"{second.study.name} ({b})"
    files = write_comparison(comparison, out, name_a, name_b)
    avoided = comparison.table[comparison.table["share"] == "Avoided"]
    for row in avoided.itertuples():
        typer.echo(f"{row.config_label}: avoided {row.pct_a:.1f} % -> {row.pct_b:.1f} %, "
                   f"{row.diff_pct:+.1f} pp ({row.diff_lo_pct:+.1f} to {row.diff_hi_pct:+.1f}, {row.method})")
    only = len(comparison.only_a) + len(comparison.only_b)
    typer.echo(f"{len(avoided)} shared configurations{f', {only} on one side only' if only else ''}: {files[1]} and {files[0].name}")
# -- end of precrash compare ---------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``precrash`` script.

    Usage errors are click's (usage line and message, exit code 2); precrash's own errors are
    one line ``error: ...`` with exit code 2.

    Run on the process's own command line (``argv`` None: the script, ``python -m precrash``),
    the process ends with the command: its objects are frozen at exit (:func:`gc.freeze`), so
    that the interpreter's collections while it shuts down do not walk every object the command
    made (numba's type registry, the study's frames: 0.3 of 0.4 s after a study run). Files and
    child processes are closed by their own code and exit handlers, the streams by the interpreter.
    """
    if argv is None:
        atexit.register(gc.freeze)
    try:
        app(args=argv, prog_name="precrash")
    except PrecrashError as error:
        typer.echo(f"error: {capped(printable(error))}", err=True)
        sys.exit(2)
    except OSError as error:
        from .files import DISK_FULL, disk_full_message

        if error.errno not in DISK_FULL:
            raise
        typer.echo(f"error: {disk_full_message(error, 'precrash')}", err=True)
        sys.exit(2)


if __name__ == "__main__":
    main()
