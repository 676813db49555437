"""``optimize``: NSGA-II over the VIF's design space on a genset, as a study on disk.

:func:`optimize` seeds the initial population with ``explore``'s grid (so the front is never
worse than the grid's best on any objective), adds random designs, and runs NSGA-II one
generation at a time: each generation's designs that pass the constraints known before a run
(:func:`vif_mujoco.studies.optimize.constraints.static`) run the genset scenarios on the
compiled backend as one batch of the runner. Every finished run goes into
``DIR/optimize.journal.jsonl`` at once: the optimiser is deterministic for a seed, so a
resumed optimisation replays the journal's runs and runs only what is missing, whatever the
budget (a larger one continues where the smaller stopped). It writes

- ``DIR/history.csv``: every evaluation (generation, design variables, derived quantities,
  ``obj_*``, constraint values ``g_*``, ``feasible``, ``front``);
- ``DIR/front.csv``: the feasible non-dominated designs of the whole history;
- ``DIR/baselines.csv`` and ``DIR/front.png``: front designs against plain flywheels;
- ``DIR/verify.json``: front designs re-run on MuJoCo (:mod:`vif_mujoco.runs.verify`).
"""

from __future__ import annotations

import functools
import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import OutputError, ParamError
from ...model import inertia
from ...model.params import Params, to_dict
from ...model.presets import resolve
from ...model.scenarios import STEP_S, missing_for
from ...outputs import Staging, as_path, prepare_study_dir
from ...runs import verify
from ...runs.journal import Journal, canonical, identity
from ...runs.parallel import default_workers
from ...runs.runner import Job, Outcome, raise_if_lost, run_jobs, study_pool
from .. import design
from ..explore import rows_csv
from . import constraints as cons
from . import nsga
from .space import VARIABLES, DesignSpace, hub_mass, space_for

JOURNAL = "optimize.journal.jsonl"
FILES = ("front.csv", "history.csv", "baselines.csv", "front.png", "verify.json", JOURNAL)
MARKERS = ("front.csv", JOURNAL)
#: The objectives (all minimised), their units, and the scenario each needs.
OBJECTIVES = {"dip_pct": ("%", "acceptance"), "recovery_s": ("s", "acceptance"),
              "irregularity": ("-", "irregularity"), "ready_s": ("s", "startup"),
              "startup_s": ("s", "startup"), "mass_kg": ("kg", None)}
DEFAULT_OBJECTIVES = ("dip_pct", "recovery_s", "irregularity", "ready_s", "mass_kg")
#: The optimiser's view of a recovery that never comes (``inf``): a whole load step [s].
RECOVERY_CAP_S = STEP_S
#: The constraints: the static ones, then those from the runs (``runs``: every run finished
#: and every objective is a number).
CONSTRAINTS = (*cons.NAMES, "runs")
#: Front designs run against the baselines (spread over the front by mass), and verified.
BASELINE_COUNT, VERIFY_COUNT = 8, 3
#: Index of a baseline run: far beyond any evaluation's, tied to its design's evaluation.
BASELINE_OFFSET = 10**9
#: The plain flywheels a front design is compared with; ``rim_radius`` has ``fif``'s inertia
#: and so its runs (only its mass differs).
BASELINES = ("fif", "rim_mass", "rim_radius")


@dataclass
class OptimizeResult:
    """What an optimisation found.

    Attributes:
        history: one dict per evaluation (see the module docstring).
        front: the rows of the feasible non-dominated designs.
        baselines: per front design compared, one row per baseline.
        checks: the MuJoCo checks.
        objectives: the objectives' names.
    """

    history: list[dict] = field(default_factory=list)
    front: list[dict] = field(default_factory=list)
    baselines: list[dict] = field(default_factory=list)
    checks: list = field(default_factory=list)
    objectives: tuple[str, ...] = DEFAULT_OBJECTIVES

    def gains(self, baseline: str = "rim_mass") -> list[dict]:
        """Each compared front design's change against a baseline, per objective [%].

        ``100 (design - baseline)/|baseline|`` (:func:`vif_mujoco.studies.design.change_pct`):
        negative where the VIF is better; ``nan`` where either is not a number.

        Args:
            baseline: one of :data:`BASELINES`.
        """
        by = {r["evaluation"]: r for r in self.front}
        out = []
        for b in self.baselines:
            d = by.get(b["evaluation"])
            if b["baseline"] == baseline and d is not None:
                out.append({"evaluation": b["evaluation"], "mass_kg": d["mass_kg"],
                            **{f"gain_{k}_pct": design.change_pct(d[f"obj_{k}"],
                                                                 b[f"obj_{k}"])
                               for k in self.objectives}})
        return out

    def best(self, objective: str) -> dict | None:
        """The feasible evaluation best in ``objective``."""
        rows = [r for r in self.history if r["feasible"]
                and not math.isnan(r[f"obj_{objective}"])]
        return min(rows, key=lambda r: r[f"obj_{objective}"]) if rows else None


@dataclass(frozen=True)
class Setup:
    """An optimisation's fixed parts: scenarios' parameters, space, limits, seeds."""

    engine: str
    objectives: tuple[str, ...]
    scenarios: tuple[str, ...]
    bases: dict[str, Params]
    space: DesignSpace
    limits: cons.Limits
    seeds: np.ndarray
    pop_size: int
    n_gen: int
    seed: int

    @functools.cached_property
    def base_dicts(self) -> dict[str, dict]:
        """``bases`` as plain dicts, one object per scenario for the setup's life.

        A job's base: the runner parses each object once, whatever the number of its jobs.
        """
        return {s: to_dict(p) for s, p in self.bases.items()}


def check_objectives(objectives: Sequence[str]) -> tuple[str, ...]:
    """The objectives, checked (ParamError naming an unknown or repeated one)."""
    objs = tuple(objectives)
    if not objs:
        raise ParamError("objectives=(): give at least one")
    for o in objs:
        if o not in OBJECTIVES:
            raise ParamError(f"objectives={o!r}: unknown objective; one of "
                             f"{', '.join(OBJECTIVES)}")
    if len(set(objs)) != len(objs):
        raise ParamError(f"objectives={','.join(objs)!r}: one is given twice")
    return objs


#: The default mass budget as a multiple of the preset's own VIF and hub [-] (our assumption:
#: room for a heavier design, within half as much again as the flywheel the preset has).
MASS_BUDGET_FACTOR = 1.5


def default_mass_budget(space: DesignSpace) -> float:
    """The default mass budget [kg]: :data:`MASS_BUDGET_FACTOR` times the preset's VIF and hub."""
    p = space.base
    return MASS_BUDGET_FACTOR * (inertia.vif_mass(p.flywheel)
                                 + hub_mass(p, p.engine.J_DE - space.J_engine_kg_m2))


def setup(engine: str, *, objectives: Sequence[str], budget: int, seed: int,
          overrides: Sequence[str] = (), config=None, grid: design.DesignGrid | None = None,
          pop_size: int = nsga.DEFAULT_POP_SIZE, bounds: dict | None = None,
          limits: cons.Limits | None = None, housing: str | None = None,
          mass_budget_kg: float | None = None) -> Setup:
    """Everything an optimisation needs, checked before any work (ParamError if bad)."""
    objs = check_objectives(objectives)
    for name, v in (("budget", budget), ("pop_size", pop_size), ("seed", seed)):
        if isinstance(v, bool) or not isinstance(v, int) or v < (0 if name == "seed" else 1):
            raise ParamError(f"{name}={v!r}: must be a whole number >= "
                             f"{0 if name == 'seed' else 1}")
    scen = ["acceptance", "irregularity"]  # chatter under load needs both
    scen += ["startup"] if any(OBJECTIVES[o][1] == "startup" for o in objs) else []
    p0 = resolve(engine, config=config, overrides=overrides)
    for s in scen:
        missing = missing_for(p0, s)
        if missing:
            raise ParamError(f"engine {engine!r} cannot run the optimisation's {s} scenario: "
                             f"needs {' and '.join(missing)}")
    bases = {s: resolve(engine, config=config, overrides=overrides, scenario=s) for s in scen}
    space = space_for(engine, bases["acceptance"], bounds=bounds)
    if limits is None:
        limits = cons.Limits(cons.housing_radius(bases["acceptance"], housing),
                          mass_budget_kg or default_mass_budget(space))
    grid = grid or design.DesignGrid()
    seeds = np.array([space.from_explore(d) for d in
                      design.designs(bases["acceptance"], grid)])
    n_init = len(seeds) + pop_size
    return Setup(engine, objs, tuple(scen), bases, space, limits, seeds, pop_size,
                 nsga.generations(budget, n_init, pop_size), seed)


def _jobs(st: Setup, e: int, values, *, flywheel: str = "vif", index0: int | None = None,
          extra: tuple = (), tag: str = "") -> list[Job]:
    n = len(st.scenarios)
    first = e * n if index0 is None else index0
    # A light slider's pad mode can be too fast for the preset's step: the runs take a finer
    # one where the pads need it (the governor's samples kept), as MuJoCo would have to.
    return [Job(first + i, flywheel, st.base_dicts[s], (*values, *extra), engine=st.engine,
                name=f"{s} design {e}{tag}", refine_timestep=True)
            for i, s in enumerate(st.scenarios)]


def describe(st: Setup, x: np.ndarray) -> tuple[dict, tuple | None]:
    """A design's row before its runs (variables, derived, static constraints) and its values.

    The values are None if the design is no valid VIF or breaks a static constraint (it is not
    run; the optimiser sees its violation).
    """
    row = dict(st.space.named(x))
    row["material"] = list(st.space.materials)[
        min(max(int(math.floor(row["material"])), 0), len(st.space.materials) - 1)]
    g = dict.fromkeys(CONSTRAINTS, math.nan)
    try:
        values = st.space.values(x)
        p = st.bases["acceptance"].with_values(values)
    except ParamError as exc:
        row.update({"invalid": str(exc), **{f"g_{k}": 1.0 for k in CONSTRAINTS}})
        return row, None
    der = st.space.derived(p)
    row.update(der)
    g.update(cons.static(p, st.limits, material=row["material"], mass_kg=der["mass_kg"],
                      lift_off=row["lift_off"], full_out=row["full_out"]))
    row.update({f"g_{k}": v for k, v in g.items()})
    row["invalid"] = ""
    ok = all(g[k] <= 0 for k in cons.NAMES if k != "chatter")
    return row, (values if ok else None)


def objectives_of(row: dict, metrics: dict[str, dict]) -> dict[str, float]:
    """Every objective of :data:`OBJECTIVES` from the runs' metrics (``nan`` if not run)."""
    acc, irr, start = (metrics.get(s, {}) for s in ("acceptance", "irregularity", "startup"))
    obj = design.objectives(acc, irr, start) if acc else {}
    return {"dip_pct": obj.get("dip_pct", math.nan),
            "recovery_s": obj.get("recovery_s", math.nan),
            "irregularity": obj.get("irregularity", math.nan),
            "ready_s": start.get("ready_to_load_s", math.nan),
            "startup_s": start.get("startup_reach_s", math.nan),
            "mass_kg": row.get("mass_kg", math.nan)}


def finish_row(st: Setup, row: dict, outcomes: dict[str, Outcome] | None) -> dict:
    """A design's row completed with its runs' objectives and the run constraints."""
    metrics = {s: o.metrics for s, o in (outcomes or {}).items() if o.status == "ok"}
    obj = objectives_of(row, metrics)
    row.update({f"obj_{k}": obj[k] for k in st.objectives})
    if outcomes is not None:
        impacts = sum(metrics.get(s, {}).get("stop_impacts", 0.0)
                      for s in ("acceptance", "irregularity"))
        failed = [s for s, o in outcomes.items() if o.status != "ok"]
        numbers = all(not math.isnan(obj[k]) for k in st.objectives)
        row["g_chatter"] = cons.chatter(impacts)
        row["g_runs"] = 0.0 if not failed and numbers else 1.0
        row["failed"] = ",".join(f"{s} {outcomes[s].status}" for s in failed)
    else:
        row.setdefault("failed", "")
    row["feasible"] = bool(not row["invalid"] and outcomes is not None and
                           all(row[f"g_{k}"] <= 0 for k in CONSTRAINTS))
    return row


def front_mask(st: Setup, rows: Sequence[dict]) -> np.ndarray:
    """Which rows are feasible and non-dominated (objectives as the optimiser sees them)."""
    feas = [i for i, r in enumerate(rows) if r["feasible"]]
    mask = np.zeros(len(rows), dtype=bool)
    if feas:
        F = _F(st, [rows[i] for i in feas])
        mask[feas] = design.pareto_mask(F)
    return mask


def _F(st: Setup, rows: Sequence[dict]) -> np.ndarray:
    F = np.array([[r[f"obj_{k}"] for k in st.objectives] for r in rows], dtype=float)
    caps = np.array([RECOVERY_CAP_S if k == "recovery_s" else math.inf for k in st.objectives])
    return nsga.cap(F, caps)


#: The optimiser's view of a design it could not judge (not run, or a failed run).
UNJUDGED = 1e9


def _batch(st: Setup, rows: Sequence[dict]) -> nsga.Batch:
    F = _F(st, rows)
    F[np.isnan(F)] = UNJUDGED
    G = np.array([[r[f"g_{k}"] for k in CONSTRAINTS] for r in rows], dtype=float)
    G[np.isnan(G)] = 0.0  # a constraint of the runs, for a design not run: its static ones say
    return nsga.Batch(F, G)


def _settings(st: Setup, overrides: Sequence[str], backend: str) -> dict:
    """What makes an optimisation's runs what they are (its journal's identity; no budget)."""
    digest = hashlib.sha256(canonical({s: to_dict(p) for s, p in st.bases.items()}).encode())
    return {"backend": backend, "engine": st.engine, "overrides": list(overrides),
            "objectives": list(st.objectives), "seed": st.seed, "pop_size": st.pop_size,
            "seeds_sha256": hashlib.sha256(st.seeds.tobytes()).hexdigest(),
            "bounds": {k: list(v) for k, v in st.space.bounds.items()},
            "limits": canonical(st.limits.__dict__), "params_sha256": digest.hexdigest()}


class _Evaluations:
    """Evaluates generations through the runner, every run kept in the journal."""

    def __init__(self, st: Setup, journal: Journal, *, backend: str, workers, executor,
                 progress: bool, pool):
        self.st, self.journal = st, journal
        self.run_args = {"backend": backend, "workers": workers, "executor": executor,
                         "progress": progress, "pool": pool}
        self.history: list[dict] = []

    def run(self, jobs: list[Job], label: str) -> dict[int, Outcome]:
        todo = [j for j in jobs if j.index not in self.journal.done]
        if todo:
            run_jobs(todo, label=label, on_outcomes=self.journal.append, **self.run_args)
        outcomes = {j.index: self.journal.done[j.index] for j in jobs}
        raise_if_lost(list(outcomes.values()), "optimisation", self.journal.path)
        return outcomes

    def __call__(self, gen: int, X: np.ndarray) -> nsga.Batch:
        st = self.st
        first = len(self.history)
        described = [describe(st, x) for x in X]
        jobs: dict[int, list[Job]] = {}
        for i, (_, values) in enumerate(described):
            if values is not None:
                jobs[first + i] = _jobs(st, first + i, values)
        done = self.run([j for js in jobs.values() for j in js],
                        f"optimize {gen + 1}/{st.n_gen}")
        rows = []
        for i, (row, _) in enumerate(described):
            e = first + i
            outs = ({s: done[j.index] for s, j in zip(st.scenarios, jobs[e], strict=True)}
                    if e in jobs else None)
            rows.append(finish_row(st, {"evaluation": e, "generation": gen, **row}, outs))
        self.history += rows
        return _batch(st, rows)


def optimize(out: str | Path | None, *, engine: str = "genset-44kw",
             objectives: Sequence[str] = DEFAULT_OBJECTIVES, budget: int = 3000, seed: int = 0,
             overrides: Sequence[str] = (), config=None, grid: design.DesignGrid | None = None,
             pop_size: int = nsga.DEFAULT_POP_SIZE, bounds: dict | None = None,
             limits: cons.Limits | None = None, housing: str | None = None,
             mass_budget_kg: float | None = None, backend: str = "compiled",
             workers: int | None = None, executor=None, progress: bool = True,
             verify_count: int = VERIFY_COUNT, baseline_count: int = BASELINE_COUNT,
             resume: bool = False, overwrite: bool = False) -> OptimizeResult:
    """Optimise a VIF for a genset with NSGA-II; write the front and its checks into ``out``.

    Args:
        out: output directory (None: a temporary journal, nothing written).
        engine: engine preset.
        objectives: names of :data:`OBJECTIVES`, all minimised.
        budget: evaluations (rounded down to whole generations; at least the initial
            population, the grid's designs and ``pop_size`` random ones).
        seed: the optimiser's random seed (the same front for a seed, whatever ``workers``).
        overrides: ``KEY=VALUE`` overrides on every run.
        config: a TOML file under them.
        grid: explore's grid whose designs seed the initial population (default
            :class:`~vif_mujoco.studies.design.DesignGrid`).
        pop_size: the population NSGA-II keeps, and the random designs added to the seeds.
        bounds: bounds of variables of :data:`~vif_mujoco.studies.optimize.space.VARIABLES`
            to change.
        limits: the constraints' limits (default: the engine's housing, ``housing`` if given,
            and ``mass_budget_kg`` or :func:`default_mass_budget`).
        housing: an SAE housing size of
            :data:`~vif_mujoco.studies.optimize.constraints.HOUSING_BORE_M`.
        mass_budget_kg: the mass budget [kg].
        backend: a study backend (``compiled``: the generation as one batch).
        workers: parallel workers (default: all cores).
        executor: a ``concurrent.futures`` executor (e.g. Dask's); default a process pool.
        progress: progress bars on stderr.
        verify_count: front designs re-run on MuJoCo (compiled backend only).
        baseline_count: front designs spread by mass run against the plain flywheels,
            besides the best on each objective (:func:`_compared`; 0: none).
        resume: finish the optimisation in ``out`` (same arguments; any budget).
        overwrite: replace an optimisation in ``out`` (its files only).

    Raises:
        ParamError: bad input (before any work). OutputError: ``out`` refused.
        Interrupted: on Ctrl-C or SIGTERM, after keeping every finished run.
        LostRunsError, VerificationError: as for a sweep.
    """
    st = setup(engine, objectives=objectives, budget=budget, seed=seed, overrides=overrides,
               config=config, grid=grid, pop_size=pop_size, bounds=bounds, limits=limits,
               housing=housing, mass_budget_kg=mass_budget_kg)
    if out is None:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            return optimize(tmp, engine=engine, objectives=objectives, budget=budget, seed=seed,
                            overrides=overrides, config=config, grid=grid, pop_size=pop_size,
                            bounds=bounds, limits=limits, housing=housing,
                            mass_budget_kg=mass_budget_kg, backend=backend, workers=workers,
                            executor=executor, progress=progress, verify_count=verify_count,
                            baseline_count=baseline_count)
    out = as_path(out, "out", error=OutputError)
    resuming = prepare_study_dir(out, what="optimisation", markers=MARKERS, files=FILES,
                                 resume=resume, overwrite=overwrite)
    settings = _settings(st, overrides, backend)
    journal = Journal(out / JOURNAL, identity([], **settings), about={"engine": engine},
                      resume=resuming, what="optimisation", files=FILES)
    # The runs to come are known only as they come: at most every design's scenarios; once
    # the search is done, exactly those in the journal.
    total = budget * len(st.scenarios)
    try:
        workers = workers or default_workers()
        # One pool for every generation: its workers start (and load the kernel) once.
        with journal, study_pool(workers, executor) as pool:
            ev = _Evaluations(st, journal, backend=backend, workers=workers, executor=executor,
                              progress=progress, pool=pool)
            nsga.run(ev, lower=st.space.lower, upper=st.space.upper, n_obj=len(st.objectives),
                     n_constr=len(CONSTRAINTS), initial=nsga.initial_population(
                         st.seeds, st.space.lower, st.space.upper, st.pop_size, st.seed),
                     pop_size=st.pop_size, n_gen=st.n_gen, seed=st.seed)
            total = len(journal.done)
            res = _result(st, ev.history)
            chosen = _compared(st, res.front, baseline_count)
            res.baselines = _baselines(st, ev, chosen)
            total = len(journal.done)
            checks = _verify(st, chosen, verify_count, backend, workers, executor, pool)
        res.checks = checks
        _write(out, st, res)
    except KeyboardInterrupt as exc:
        raise journal.interrupted(exc, total, out / JOURNAL) from None
    verify.raise_if_failed(checks)
    return res


def _result(st: Setup, history: list[dict]) -> OptimizeResult:
    mask = front_mask(st, history)
    for r, on in zip(history, mask, strict=True):
        r["front"] = bool(on)
    return OptimizeResult(history, [r for r in history if r["front"]], [], [], st.objectives)


def vector(st: Setup, row: dict) -> np.ndarray:
    """The design vector of a history row (its material by name)."""
    names = list(st.space.materials)
    return np.array([float(names.index(row[k])) if k == "material" else row[k]
                     for k in VARIABLES])


def _spread(rows: Sequence[dict], count: int) -> list[dict]:
    """Up to ``count`` rows spread evenly over the front by mass (lightest and heaviest in)."""
    return verify.spread(sorted(rows, key=lambda r: (r["mass_kg"], r["evaluation"])), count)


def _compared(st: Setup, front: Sequence[dict], count: int) -> list[dict]:
    """The front designs run against the plain flywheels, by mass.

    Up to ``count`` spread over the front by mass (:func:`_spread`) and, besides them, the
    front's best design on each objective but the mass (ties to the earlier evaluation), so
    that the gains per objective include the design a user would take for it; none for
    ``count = 0``.
    """
    if count <= 0:
        return []
    chosen = {r["evaluation"]: r for r in _spread(front, count)}
    for o in st.objectives:
        rows = [r for r in front if not math.isnan(r[f"obj_{o}"])]
        if o != "mass_kg" and rows:
            best = min(rows, key=lambda r: (r[f"obj_{o}"], r["evaluation"]))
            chosen.setdefault(best["evaluation"], best)
    return sorted(chosen.values(), key=lambda r: (r["mass_kg"], r["evaluation"]))


def _baselines(st: Setup, ev: _Evaluations, rows: Sequence[dict]) -> list[dict]:
    """Each row's plain flywheels and their objectives.

    The FIF of its largest inertia, the rims of its mass and of its outer radius (the module
    docstring).
    """
    jobs: dict[tuple[int, str], list[Job]] = {}
    n = len(st.scenarios)
    params = {}
    for r in rows:
        e = r["evaluation"]
        values = st.space.values(vector(st, r))
        p = params[e] = st.space.base.with_values(values)
        base = BASELINE_OFFSET + e * 2 * n
        jobs[(e, "fif")] = _jobs(st, e, values, flywheel="fif", index0=base, tag=" fif")
        try:
            J_rim = inertia.rim_inertia(p.flywheel, r["mass_kg"])
        except ParamError:
            continue  # no rim of that mass fits: no such baseline
        J_DE = st.space.J_engine_kg_m2 + J_rim - inertia.J_vif_max(p.flywheel)
        if J_DE > 0:
            jobs[(e, "rim_mass")] = _jobs(st, e, values, flywheel="fif", index0=base + n,
                                          extra=(("engine.J_DE", J_DE),), tag=" rim_mass")
    done = ev.run([j for js in jobs.values() for j in js], "baselines")
    out = []
    for r in rows:
        e = r["evaluation"]
        p = params[e]
        J_max = r["J_hub_kg_m2"] + r["J_vif_max_kg_m2"]
        masses = {"fif": r["mass_kg"], "rim_mass": r["mass_kg"],
                  "rim_radius": hub_mass(p, J_max) if J_max > 0 else 0.0}
        for b in BASELINES:
            key = (e, "fif" if b == "rim_radius" else b)
            if key not in jobs:
                continue
            outs = {s: done[j.index] for s, j in zip(st.scenarios, jobs[key], strict=True)}
            metrics = {s: o.metrics for s, o in outs.items() if o.status == "ok"}
            obj = objectives_of({"mass_kg": masses[b]}, metrics)
            out.append({"evaluation": e, "baseline": b,
                        **{f"obj_{k}": obj[k] for k in st.objectives}})
    return out


def _verify(st: Setup, rows, count, backend, workers, executor, pool=None) -> list:
    """The acceptance runs of up to ``count`` front designs, re-run on MuJoCo (on ``pool``)."""
    if backend != "compiled" or count <= 0:
        return []
    chosen = []
    for r in _spread(rows, count):
        values = st.space.values(vector(st, r))
        chosen.append((_jobs(st, r["evaluation"], values)[0], "front"))
    return verify.verify(chosen, workers=workers, executor=executor, pool=pool)


def _write(out: Path, st: Setup, res: OptimizeResult) -> None:
    from .plots import front_figure

    with Staging(out) as stg:
        stg.write_text("history.csv", rows_csv(res.history))
        stg.write_text("front.csv", rows_csv(res.front))
        stg.write_text("baselines.csv", rows_csv(res.baselines))
        if res.checks:
            stg.write_text("verify.json", verify.summary_text(res.checks))
        front_figure(res, st.objectives).savefig(stg.path("front.png"), format="png")
