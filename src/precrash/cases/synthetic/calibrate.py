"""Calibrating the synthetic population to the paper's 18 published cause shares.

``precrash cases calibrate`` (:func:`calibrate`). The targets are the cause shares and avoided
shares of the paper's Figure 4 (AEB 1R/1V, friction unknown) and Figure 5 (V2X partial brake,
2 s), :func:`precrash.analysis.paper_results.calibration_targets`. The free quantities are those
of :mod:`.free`, each within its plausible range, and the TTE lateral acceleration on its grid.
Every other number of the generator and of the model stays.

How it searches, without regenerating a case set per candidate:

1. **Pool.** A pool of cases is generated (:func:`~.generate.generate_cases`) from a proposal
   population (round 1: the middle of every range) and simulated once with the public API
   (:func:`precrash.simulation.simulate_configurations`): the V2X partial brake at 2 s, and the
   AEB 1R/1V at every grid value of the TTE lateral acceleration.
2. **Importance weights.** A candidate population changes only the categorical decisions of a
   stratum (:mod:`.population`); the continuous values of a case given its stratum do not
   depend on it (a rejected draw is drawn again within its stratum). So the share of a cause
   under a candidate is the pool's share weighted by P(stratum | candidate) / P(stratum |
   proposal), exactly, up to sampling noise. Pools of several rounds are combined as one
   mixture proposal.
3. **Search.** :func:`scipy.optimize.differential_evolution` (seeded, one generation's
   candidates evaluated at once) minimises the Huber loss of the errors of the 18 shares
   (squared within the 2-point tolerance, linear beyond it, so a target the population cannot
   reach does not pull the others out of theirs), with penalties that keep every normalised
   share in its range, the mean friction at 0.81 +- 0.01 and the effective
   sample size of the weights above a quarter of the pool.
4. **Next round.** A new pool is drawn from the round's optimum and the search runs again on
   all pools, so that the final estimate rests on cases drawn close to it.
5. **Record.** The optimum (rounded to 0.001) is written to the calibration file; the default
   set is then regenerated from it and the two target configurations simulated on it, and the
   measured errors are added to the record. The shipped record
   (``precrash/data/synthetic_calibration.json``) is also where the model's default of
   ``evasion.lat_accel_mps2`` lives (:func:`precrash.systems.components.calibrated`): written
   there, the chosen value is the default of every entry point.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...analysis.paper_results import SINGLE_STAGE_QUANTITIES, calibration_targets, quantity_masks
from . import calibration as cal
from . import free
from .population import Population

#: Seeds of the pools: pool r of a search with seed S uses seed POOL_SEED_BASE + 100 S + r, so
#: no pool shares a stream with the default set (2025) or another search.
POOL_SEED_BASE = 100_000
#: The Huber loss's bend [percentage points]: the acceptance tolerance of a target.
HUBER_PTS = 2.0
MIN_ESS_SHARE = 0.25


@dataclass(frozen=True)
class Settings:
    """One calibration run: pool size per round, rounds, optimiser budget and seed."""

    pool_cases: int = 3000
    rounds: int = 3
    maxiter: int = 100
    popsize: int = 8
    seed: int = 11


def _aeb(evade: float):
    """The AEB 1R/1V of the paper's Figure 4 (friction unknown, TTE) with the TTE lateral acceleration ``evade``."""
    from ...systems.brakes import configure

    return configure("aeb", "1R1V", friction_known=False, tte=True, evade_lat_accel_mps2=float(evade))


def _v2x():
    """The V2X partial brake at 2 s of the paper's Figure 5 (friction unknown; it does not wait for
    "no time to evade", so the TTE lateral acceleration does not apply to it)."""
    from ...systems.brakes import configure

    return configure("v2x", "1R1V", v2x_ttc_s=2.0, friction_known=False)


def target_vector() -> tuple[list[str], np.ndarray]:
    """Names ('AEB Det', ..., 'V2X 2 s Avoided') and values [%] of the 18 targets, AEB first."""
    by_key = {(r.system, r.quantity): r.value_pct for r in calibration_targets()}
    names, values = [], []
    for system, prefix in (("aeb", "AEB 1R/1V"), ("v2x", "V2X 2 s")):
        for quantity in SINGLE_STAGE_QUANTITIES:
            names.append(f"{prefix} {quantity}")
            values.append(by_key[(system, quantity)])
    return names, np.array(values)


def indicators(outcomes, system: str) -> np.ndarray:
    """(n_cases, 9) booleans: the paper's quantities of one configuration's outcome rows."""
    masks = quantity_masks(outcomes, system, SINGLE_STAGE_QUANTITIES)
    return np.stack([masks[q] for q in SINGLE_STAGE_QUANTITIES], axis=1)


def measure_targets(caseset, evade: float) -> np.ndarray:
    """The 18 target quantities [%] measured on a case set (unweighted shares of the cases)."""
    from ...simulation import simulate_configurations

    out = simulate_configurations(caseset, [_aeb(evade), _v2x()], progress=False)
    n = len(caseset)
    aeb = indicators(out.iloc[:n].reset_index(drop=True), "aeb").mean(axis=0)
    v2x = indicators(out.iloc[n:].reset_index(drop=True), "v2x").mean(axis=0)
    return 100.0 * np.concatenate([aeb, v2x])


# -- the pool and its importance weights -------------------------------------------------------
class _Slots:
    """Maps a vector of free entries to the log-probability of every free decision slot."""

    def __init__(self) -> None:
        self.share_j = [j for j, f in enumerate(free.FREE) if f.key is not None]
        self.chance_j = [j for j, f in enumerate(free.FREE) if f.key is None]
        tables = free.tables()
        self.table_of = np.array([tables.index(free.FREE[j].table) for j in self.share_j])
        self.n_tables = len(tables)
        self.index: dict[tuple, int] = {}
        for slot, j in enumerate(self.share_j):
            self.index[(free.FREE[j].table, free.FREE[j].key)] = slot
        base = len(self.share_j)
        for i, j in enumerate(self.chance_j):
            self.index[(free.FREE[j].table, True)] = base + i
            self.index[(free.FREE[j].table, False)] = base + len(self.chance_j) + i
        self.n = base + 2 * len(self.chance_j)

    def counts(self, decisions: list[tuple]) -> np.ndarray:
        """(n_cases, n_slots) counts of each free decision per case."""
        out = np.zeros((len(decisions), self.n))
        for i, case in enumerate(decisions):
            for decision in case:
                slot = self.index.get(decision)
                if slot is not None:
                    out[i, slot] += 1.0
        return out

    def log_p(self, x: np.ndarray) -> np.ndarray:
        """Log-probability of every slot under candidate ``x`` (n_free,) or candidates (n_free, S)."""
        x = np.clip(np.asarray(x, dtype=float)[: len(free.FREE)], 1e-9, 1.0 - 1e-9)
        shares = x[self.share_j]
        totals = self._table_totals(shares)
        p = x[self.chance_j]
        return np.concatenate([np.log(shares) - np.log(totals[self.table_of]), np.log(p), np.log1p(-p)])

    def normalised(self, x: np.ndarray) -> np.ndarray:
        """``x`` (n_free,) or (n_free, S) with each share table's entries divided by their sum."""
        x = np.clip(np.asarray(x, dtype=float)[: len(free.FREE)], 1e-9, None)
        out = x.copy()
        shares = x[self.share_j]
        out[self.share_j] = shares / self._table_totals(shares)[self.table_of]
        return out

    def _table_totals(self, shares: np.ndarray) -> np.ndarray:
        """Sum of the share entries of each table (rows of ``shares`` are the share slots)."""
        totals = np.zeros((self.n_tables,) + shares.shape[1:])
        np.add.at(totals, self.table_of, shares)
        return totals


@dataclass
class Pool:
    """All pooled cases: decision counts, per-round proposals, and the simulated indicators."""

    slots: _Slots
    counts: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    aeb: np.ndarray = field(default_factory=lambda: np.zeros((len(free.EVADE_LAT_ACCEL_GRID), 0, 9), dtype=bool))
    v2x: np.ndarray = field(default_factory=lambda: np.zeros((0, 9), dtype=bool))
    proposals: list = field(default_factory=list)  # (vector, n_cases)
    log_q: np.ndarray = field(default_factory=lambda: np.zeros(0))
    _indicators: np.ndarray | None = None  # the indicators as one float matrix, made on first use

    def add(self, decisions: list, aeb: np.ndarray, v2x: np.ndarray, proposal: np.ndarray) -> None:
        counts = self.slots.counts(decisions)
        self.counts = counts if self.counts.size == 0 else np.vstack([self.counts, counts])
        self.aeb = np.concatenate([self.aeb, aeb], axis=1)
        self.v2x = np.concatenate([self.v2x, v2x], axis=0)
        self.proposals.append((np.asarray(proposal, dtype=float), len(decisions)))
        total = sum(n for _, n in self.proposals)
        terms = np.stack([math.log(n / total) + self.counts @ self.slots.log_p(v) for v, n in self.proposals])
        peak = terms.max(axis=0)
        self.log_q = peak + np.log(np.exp(terms - peak).sum(axis=0))

    def weights(self, x: np.ndarray) -> np.ndarray:
        """Normalised importance weights of the pooled cases under candidate ``x``."""
        log_w = self.counts @ self.slots.log_p(x) - self.log_q
        w = np.exp(log_w - log_w.max())
        return w / w.sum()

    def estimate(self, x: np.ndarray, grid_index: int) -> tuple[np.ndarray, float]:
        """The 18 target quantities [%] under ``x`` and the effective sample size."""
        est, ess = self.estimates(np.asarray(x, dtype=float)[:, None], np.array([grid_index]))
        return est[:, 0], float(ess[0])

    def estimates(self, x: np.ndarray, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(18, S) target quantities [%] and (S,) effective sample sizes of candidates ``x``
        (n_free (+ 1), S), the AEB at TTE grid indices ``grid`` (S,)."""
        log_w = self.counts @ self.slots.log_p(x) - self.log_q[:, None]
        w = np.exp(log_w - log_w.max(axis=0))
        w /= w.sum(axis=0)
        n_grid, _, n_q = self.aeb.shape
        if self._indicators is None or self._indicators.shape[1] != w.shape[0]:
            self._indicators = np.concatenate([self.aeb.transpose(0, 2, 1).reshape(n_grid * n_q, -1), self.v2x.T]).astype(float)
        all_shares = self._indicators @ w  # (n_grid * 9 + 9, S): every grid value's AEB shares, then the V2X ones
        aeb = all_shares[: n_grid * n_q].reshape(n_grid, n_q, -1)[grid, :, np.arange(w.shape[1])].T
        est = 100.0 * np.vstack([aeb, all_shares[n_grid * n_q :]])
        return est, 1.0 / np.sum(w * w, axis=0)


def _simulate_pool(cases) -> tuple[np.ndarray, np.ndarray]:
    from ...cases.caseset import CaseSet
    from ...simulation import simulate_configurations

    caseset = CaseSet.from_cases(cases, strict=True)
    configs = [_aeb(a) for a in free.EVADE_LAT_ACCEL_GRID] + [_v2x()]
    out = simulate_configurations(caseset, configs, progress=False)
    n = len(caseset)
    blocks = [out.iloc[c * n : (c + 1) * n].reset_index(drop=True) for c in range(len(configs))]
    aeb = np.stack([indicators(b, "aeb") for b in blocks[:-1]])
    return aeb, indicators(blocks[-1], "v2x")


# -- the objective -----------------------------------------------------------------------------
def huber(err: np.ndarray, bend: float = HUBER_PTS) -> np.ndarray:
    """Huber loss of each error [points^2]: err^2 within ``bend``, then linear with the same slope."""
    a = np.abs(np.asarray(err, dtype=float))
    return np.where(a <= bend, a * a, 2.0 * bend * a - bend * bend)


class Objective:
    """The loss of a candidate (free entries, then the TTE grid index) on the pool."""

    def __init__(self, pool: Pool, targets: np.ndarray) -> None:
        self.pool, self.targets, self.evaluations = pool, targets, 0
        self.low, self.high = np.array(free.bounds()).T
        self.dry = [j for j, f in enumerate(free.FREE) if f.table == "friction_band:dry"]
        self.wet = [j for j, f in enumerate(free.FREE) if f.table == "friction_band:wet"]

    def expected_mu(self, shares: np.ndarray) -> np.ndarray:
        """Expected friction of normalised candidates ``shares`` ((n_free,) or (n_free, S))."""
        bands, classes = cal.FRICTION_BANDS, cal.FRICTION_CLASS_SHARES
        total = np.zeros(shares.shape[1:])
        for cls, idx in (("dry", self.dry), ("wet", self.wet)):
            for j in idx:
                key = free.FREE[j].key
                assert key is not None  # friction bands are share tables: each entry has a key
                low, high = bands[cls][key]
                total = total + classes[cls] * shares[j] * 0.5 * (low + high)
        for cls in ("snow", "ice"):
            low, high = bands[cls]["all"]
            total = total + classes[cls] * 0.5 * (low + high)
        return total / sum(classes.values())

    def __call__(self, x: np.ndarray) -> float | np.ndarray:
        """Loss of one candidate (x of shape (n_free + 1,)) or of S at once ((n_free + 1, S), as
        ``differential_evolution(vectorized=True)`` passes them: one matrix product for all)."""
        x = np.asarray(x, dtype=float)
        losses = self.losses(x[:, None] if x.ndim == 1 else x)
        return float(losses[0]) if x.ndim == 1 else losses

    def losses(self, x: np.ndarray) -> np.ndarray:
        """Losses of the candidates ``x`` (n_free + 1, S)."""
        self.evaluations += x.shape[1]
        grid = np.rint(x[-1]).astype(int)
        shares = self.pool.slots.normalised(x)
        est, ess = self.pool.estimates(x, grid)
        loss = huber(est - self.targets[:, None]).sum(axis=0)
        outside = np.sum(np.maximum(self.low[:, None] - shares, 0.0) + np.maximum(shares - self.high[:, None], 0.0), axis=0)
        mu_off = np.maximum(np.abs(self.expected_mu(shares) - free.MU_MEAN) - free.MU_MEAN_TOLERANCE, 0.0)
        ess_short = np.maximum(MIN_ESS_SHARE - ess / len(self.pool.log_q), 0.0)
        return (loss + 1e5 * outside**2 + 1e6 * mu_off**2 + 1e4 * ess_short**2
                + 1e3 * (outside > 0) + 1e3 * (mu_off > 0))


def _population(values: dict) -> Population:
    return cal.population(values)


def _pool_round(n: int, seed: int, proposal: np.ndarray, cache: Path | None) -> tuple[list, np.ndarray, np.ndarray]:
    """Draw and simulate one pool (or read it from ``cache``, keyed by size, seed and proposal)."""
    from .generate import generate_cases

    key = hashlib.sha256(json.dumps([n, seed, [round(float(v), 12) for v in proposal]]).encode()).hexdigest()[:16]
    path = cache / f"pool-{seed}-{n}-{key}.npz" if cache is not None else None
    if path is not None and path.is_file():
        data = np.load(path, allow_pickle=False)
        decisions = json.loads(str(data["decisions"]))
        return [[(t, k) for t, k in case] for case in decisions], data["aeb"], data["v2x"]
    cases, report = generate_cases(n, seed, progress=False, population=_population(free.free_values(proposal)))
    aeb, v2x = _simulate_pool(cases)
    if path is not None:
        assert cache is not None  # path is made only in the cache folder
        cache.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, decisions=json.dumps([list(map(list, d)) for d in report.decisions]), aeb=aeb, v2x=v2x)
    return [list(d) for d in report.decisions], aeb, v2x


def calibrate(settings: Settings, *, log: Callable[[str], None] = print, cache: Path | None = None) -> dict:
    """Run the search (module docstring, steps 1 to 4); returns the calibration record
    (without the measured errors on the regenerated default set: :func:`finish`)."""
    from scipy.optimize import differential_evolution

    started = time.perf_counter()
    names, targets = target_vector()
    pool = Pool(_Slots())
    proposal = np.array([(f.low + f.high) / 2.0 for f in free.FREE])
    proposal = pool.slots.normalised(proposal)
    bounds = free.bounds() + [(0, len(free.EVADE_LAT_ACCEL_GRID) - 1)]
    integrality = [False] * len(free.FREE) + [True]
    rounds, best = [], None
    for r in range(settings.rounds):
        seed = POOL_SEED_BASE + 100 * settings.seed + r
        decisions, aeb, v2x = _pool_round(settings.pool_cases, seed, proposal, cache)
        pool.add(decisions, aeb, v2x, proposal)
        objective = Objective(pool, targets)
        result = differential_evolution(objective, bounds, seed=settings.seed + r, maxiter=settings.maxiter,
                                        popsize=settings.popsize, integrality=integrality, polish=False, tol=1e-8,
                                        vectorized=True, updating="deferred")
        best = result.x
        est, ess = pool.estimate(best, int(round(best[-1])))
        worst = float(np.max(np.abs(est - targets)))
        rounds.append({"round": r + 1, "pool_seed": seed, "pool_cases": settings.pool_cases, "evaluations": objective.evaluations,
                       "loss": float(result.fun), "ess": round(ess, 1), "largest_error_pts": round(worst, 2)})
        log(f"round {r + 1}: pool of {settings.pool_cases} (seed {seed}), {objective.evaluations} evaluations, "
            f"loss {result.fun:.2f}, largest error {worst:.2f} points, ESS {ess:.0f} of {len(pool.log_q)}")
        log(f"  TTE lateral acceleration {free.EVADE_LAT_ACCEL_GRID[int(round(best[-1]))]:g} m/s^2; errors: "
            + ", ".join(f"{name} {e:+.1f}" for name, e in zip(names, est - targets)))
        at_edge = [f"{f.table}/{f.key or 'p'}" for f, v in zip(free.FREE, pool.slots.normalised(best))
                   if min(v - f.low, f.high - v) < 0.01]
        log(f"  at a range edge: {', '.join(at_edge) or 'none'}")
        proposal = pool.slots.normalised(best)
    if best is None:
        raise ValueError(f"calibration needs at least one round, got rounds={settings.rounds}")
    values = free.free_values(best[: len(free.FREE)], digits=3)
    evade = float(free.EVADE_LAT_ACCEL_GRID[int(round(best[-1]))])
    rounded = np.append(free.vector_of(_population(values)), best[-1])
    est, ess = pool.estimate(rounded, int(round(best[-1])))
    record = {
        "population": values,
        "evade_lat_accel_mps2": evade,
        "search": {
            "method": "scipy.optimize.differential_evolution on importance-weighted pools (precrash.cases.synthetic.calibrate)",
            "seed": settings.seed,
            "maxiter": settings.maxiter,
            "popsize": settings.popsize,
            "rounds": rounds,
            "seconds": round(time.perf_counter() - started, 1),
            "targets": {n: float(v) for n, v in zip(names, targets)},
            "pool_estimate_pct": {n: round(float(v), 2) for n, v in zip(names, est)},
            "pool_ess": round(ess, 1),
        },
    }
    return record


def finish(record: dict, n: int, seed: int, store: Path | None, *, log: Callable[[str], None] = print) -> dict:
    """Regenerate the set (``n``, ``seed``) from the record's population, save it to ``store``
    (when given), measure the 18 targets on it and add the errors to the record."""
    from ...cases.caseset import CaseSet
    from ...cases.store import save_cases
    from .generate import generate_cases

    cases, report = generate_cases(n, seed, progress=False, population=_population(record["population"]))
    if store is not None:
        save_cases(cases, store)
        log(f"wrote {store}")
    caseset = CaseSet.from_cases(cases, strict=True)
    measured = measure_targets(caseset, record["evade_lat_accel_mps2"])
    names, targets = target_vector()
    record["search"]["regenerated"] = {"n": n, "seed": seed}
    record["search"]["measured_pct"] = {k: round(float(v), 2) for k, v in zip(names, measured)}
    record["search"]["final_error_pts"] = {k: round(float(v), 2) for k, v in zip(names, measured - targets)}
    worst = float(np.max(np.abs(measured - targets)))
    record["search"]["largest_final_error_pts"] = round(worst, 2)
    log(f"regenerated {n} cases (seed {seed}): largest error on the 18 targets {worst:.2f} points")
    return record


def write_record(record: dict, path: Path) -> None:
    path.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")

