r"""Parameter sweeps: a grid of runs, in parallel, one CSV row of parameters and metrics per run.

    vif-mujoco sweep --param springs.k_s=50000:62000:7 --param friction.C_F=0.01,0.1,0.3 \
        --flywheel vif,fif --engine paper,genset --out DIR [--timeseries] [--workers N] \
        [--executor process|dask] [--scheduler ADDRESS] [--backend batch|mujoco|ode]

``START:STOP:N`` is ``N`` evenly spaced values from START to STOP inclusive; ``a,b,c`` a list
(any TOML values). The grid is every combination of engines, swept values and flywheels, in that
order (flywheel fastest, so a design's VIF and FIF rows are neighbours). ``DIR/sweep.csv`` has
one row per run, in grid order: ``index, engine, flywheel``, the swept keys, ``status`` (``ok``,
``invalid``: a parameter value broke a rule, ``unstable``: the run diverged, ``error``: anything
else), ``error`` (the message), then the metrics of :func:`vif_mujoco.metrics.run_metrics`.
A failed run keeps its row and never stops the others. ``DIR/sweep.json`` records how the sweep
ran (workers, executor, wall time); it is the only output that depends on them: each run is
computed alone or in a batch whose members do not interact, so the rows are identical however
many workers run them.

Work is cut into chunks (one run each, or up to ``BATCH_MAX`` runs of the ``batch`` backend,
which steps many MuJoCo simulations at once), submitted to a ``concurrent.futures`` executor: a
process pool on this machine, or a Dask cluster through ``Client.get_executor()``.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import csv
import dataclasses
import itertools
import json
import math
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import metrics
from .backends import FLYWHEELS
from .cliargs import add_param_options, engine_presets, params_from_args, positive_int
from .parallel import default_workers, process_pool
from .params import SECTIONS, ParamError, Params, from_dict, parse_override, to_dict
from .progress import Progress
from .results import Result, SimulationError

BACKENDS = ("batch", "mujoco", "ode")
EXECUTORS = ("process", "dask")
# Runs per chunk of the batch backend: large enough that the per-sample Python cost of the
# vectorised governor is shared by many simulations, small enough to keep every worker busy.
BATCH_MAX = 256
# Batch chunks per worker: a few, so that a slow last chunk does not leave cores idle, while
# each chunk's fixed cost (the governor's Python loop over the samples) stays small.
CHUNKS_PER_WORKER = 2
STATUS = ("ok", "invalid", "unstable", "error")


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes:
        index: position in the grid (row order of ``sweep.csv``).
        engine: engine preset name.
        flywheel: ``"vif"`` or ``"fif"``.
        values: swept ``(key, value)`` pairs of this run.
        base: nested parameter dict of the engine preset with ``--config``/``--set`` applied
            (see :func:`vif_mujoco.params.to_dict`); the swept values go on top of it.
    """

    index: int
    engine: str
    flywheel: str
    values: tuple[tuple[str, Any], ...]
    base: dict = field(compare=False, repr=False)

    def params(self) -> Params:
        """The run's parameters; raises ParamError for an invalid value."""
        return from_dict(self.base).replace(**dict(self.values))


@dataclass
class Outcome:
    """What a run gave back: status, error message, metrics, and the result if asked for."""

    index: int
    status: str
    error: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    result: Result | None = None


# --- specification ---------------------------------------------------------------------------

def parse_values(spec: str) -> list[Any]:
    """Values of one ``--param`` right-hand side: ``START:STOP:N`` or ``a,b,c``.

    Raises:
        ParamError: for a malformed specification.
    """
    parts = spec.split(":")
    if len(parts) == 3:
        try:
            start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise ParamError(f"--param ...={spec!r}: START:STOP:N needs two numbers and a "
                             "whole number N") from None
        if n < 1:
            raise ParamError(f"--param ...={spec!r}: N must be >= 1")
        return np.linspace(start, stop, n).tolist()
    if len(parts) != 1:
        raise ParamError(f"--param ...={spec!r}: expected START:STOP:N or a comma list")
    values = [parse_override(f"v={item}")[1] for item in spec.split(",") if item.strip()]
    if not values:
        raise ParamError(f"--param ...={spec!r}: no values")
    return values


def parse_param(text: str) -> tuple[str, list[Any]]:
    """``KEY=SPEC`` to ``(key, values)``; the key must name a parameter.

    Raises:
        ParamError: for an unknown key or a malformed specification.
    """
    key, eq, spec = text.partition("=")
    key = key.strip()
    if not eq or not key:
        raise ParamError(f"--param {text!r}: expected KEY=START:STOP:N or KEY=a,b,c")
    section, _, name = key.partition(".")
    if section not in SECTIONS or name not in {f.name for f in
                                               dataclasses.fields(SECTIONS[section])}:
        raise ParamError(f"--param {key!r}: not a parameter (SECTION.FIELD, e.g. springs.k_s)")
    return key, parse_values(spec.strip())


def grid(bases: dict[str, dict], params: Sequence[tuple[str, Sequence[Any]]],
         flywheels: Sequence[str]) -> list[RunSpec]:
    """Every combination of engine, swept values and flywheel, flywheel varying fastest.

    Args:
        bases: nested parameter dict per engine name, in sweep order.
        params: ``(key, values)`` per swept parameter.
        flywheels: ``"vif"`` and/or ``"fif"``.
    """
    keys = [k for k, _ in params]
    runs = []
    for engine, base in bases.items():
        for combo in itertools.product(*[v for _, v in params]):
            for fw in flywheels:
                runs.append(RunSpec(len(runs), engine, fw, tuple(zip(keys, combo, strict=True)),
                                    base))
    return runs


# --- running ---------------------------------------------------------------------------------

def _simulate_one(p: Params, flywheel: str, backend: str) -> Result:
    from .backends import simulate

    return simulate(p, flywheel, backend="mujoco" if backend == "batch" else backend)


def _failure(index: int, exc: BaseException) -> Outcome:
    if isinstance(exc, ParamError):
        return Outcome(index, "invalid", str(exc))
    if isinstance(exc, SimulationError | FloatingPointError):
        return Outcome(index, "unstable", str(exc))
    last = traceback.format_exception_only(type(exc), exc)[-1].strip()
    return Outcome(index, "error", last)


def _finish(index: int, res: Result, keep: bool) -> Outcome:
    try:
        row = metrics.run_metrics(res)
    except Exception as exc:  # noqa: BLE001 - a run whose metrics fail fails alone
        return _failure(index, exc)
    return Outcome(index, "ok", "", row, res if keep else None)


def run_chunk(runs: Sequence[RunSpec], backend: str, keep_results: bool = False) -> list[Outcome]:
    """Run some runs of a sweep; never raises for a failing run (its Outcome says why).

    Args:
        runs: the runs.
        backend: ``"batch"`` (MuJoCo, many simulations stepped together), ``"mujoco"`` or
            ``"ode"``.
        keep_results: return each run's :class:`Result` too (for ``--timeseries``).

    Returns:
        One :class:`Outcome` per run, in the order of ``runs``.
    """
    out: dict[int, Outcome] = {}
    ready: list[tuple[RunSpec, Params]] = []
    for r in runs:
        try:
            ready.append((r, r.params()))
        except Exception as exc:  # noqa: BLE001 - every failure becomes a row
            out[r.index] = _failure(r.index, exc)
    if backend == "batch" and ready:
        from .batch import simulate_batch

        for fw in FLYWHEELS:
            group = [(r, p) for r, p in ready if r.flywheel == fw]
            if not group:
                continue
            results = simulate_batch([p for _, p in group], fw)
            for (r, _), res in zip(group, results, strict=True):
                out[r.index] = (_failure(r.index, res) if isinstance(res, BaseException)
                                else _finish(r.index, res, keep_results))
    else:
        for r, p in ready:
            try:
                res = _simulate_one(p, r.flywheel, backend)
            except Exception as exc:  # noqa: BLE001
                out[r.index] = _failure(r.index, exc)
                continue
            out[r.index] = _finish(r.index, res, keep_results)
    return [out[r.index] for r in runs]


def chunks(runs: Sequence[RunSpec], backend: str, workers: int) -> list[list[RunSpec]]:
    """Cut the runs into work items: single runs, or for ``batch`` slices of one flywheel.

    Batch chunks hold runs of one flywheel (one MuJoCo model layout) and at most
    :data:`BATCH_MAX` runs, about ``CHUNKS_PER_WORKER`` per worker so that workers finish
    together; VIF chunks (the costlier model) come first, to be scheduled first.
    """
    if backend != "batch":
        return [[r] for r in runs]
    size = max(1, min(BATCH_MAX, math.ceil(len(runs) / max(workers * CHUNKS_PER_WORKER, 1))))
    out = []
    for fw in FLYWHEELS:
        group = [r for r in runs if r.flywheel == fw]
        n = math.ceil(len(group) / size)
        out += [list(c) for c in np.array_split(np.array(group, dtype=object), n)] if n else []
    return out


def run_sweep(runs: Sequence[RunSpec], backend: str = "batch", workers: int | None = None,
              executor: concurrent.futures.Executor | None = None, keep_results: bool = False,
              progress: bool = True,
              on_outcomes: Callable[[list[Outcome]], None] | None = None) -> list[Outcome]:
    """Run every run of a sweep in parallel; outcomes come back in grid order.

    Args:
        runs: the runs (e.g. from :func:`grid`).
        backend: ``"batch"``, ``"mujoco"`` or ``"ode"``.
        workers: parallel workers (default: all cores); also sizes the batch chunks.
        executor: a ``concurrent.futures`` executor to submit to (e.g. a Dask client's
            ``get_executor()``); default a process pool of ``workers`` processes, or the
            calling process itself when ``workers == 1``.
        keep_results: keep each run's :class:`Result` in its Outcome.
        progress: draw a progress bar on stderr.
        on_outcomes: called with each finished chunk's outcomes.

    Returns:
        One :class:`Outcome` per run, in the order of ``runs``.
    """
    workers = workers or default_workers()
    work = chunks(runs, backend, workers)
    bar = Progress(len(runs), "sweep", enabled=progress)
    done: dict[int, Outcome] = {}

    def take(outs: list[Outcome]) -> None:
        for o in outs:
            done[o.index] = o
        bar.advance(len(outs), failed=sum(o.status != "ok" for o in outs))
        if on_outcomes:
            on_outcomes(outs)

    if executor is None and workers == 1:
        for c in work:
            take(run_chunk(c, backend, keep_results))
    else:
        own = executor is None
        ex = executor or process_pool(workers)
        try:
            futures = {ex.submit(run_chunk, c, backend, keep_results): c for c in work}
            for fut in concurrent.futures.as_completed(futures):
                try:
                    outs = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker fails its runs only
                    outs = [_failure(r.index, exc) for r in futures[fut]]
                take(outs)
        finally:
            if own:
                ex.shutdown()
    return [done[r.index] for r in runs]


class DaskExecutor:
    """A Dask client's concurrent.futures executor as a context manager.

    Connects to ``scheduler`` if given, else starts a ``LocalCluster`` on loopback with
    ``workers`` single-threaded worker processes, closed again on exit.
    """

    def __init__(self, scheduler: str | None = None, workers: int = 1):
        self.scheduler, self.workers = scheduler, workers
        self.cluster = self.client = None

    def __enter__(self) -> concurrent.futures.Executor:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - the extra is missing
            raise ParamError("--executor dask needs dask.distributed: "
                             "pip install 'vif-mujoco[dask]'") from None
        if self.scheduler:
            self.client = Client(self.scheduler)
        else:
            self.cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                        processes=True, protocol="tcp", host="127.0.0.1",
                                        scheduler_port=0, dashboard_address=None)
            self.client = Client(self.cluster)
        return self.client.get_executor()

    def threads(self) -> int:
        """Worker threads in the cluster (to size the batch chunks)."""
        return max(1, sum(self.client.nthreads().values())) if self.client else self.workers

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


# --- output ----------------------------------------------------------------------------------

def _cell(v: Any) -> str:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else repr(v))
    return str(v)


def rows(runs: Sequence[RunSpec], outcomes: Sequence[Outcome]) -> tuple[list[str], list[dict]]:
    """Header and rows of ``sweep.csv``: identification, swept values, status, metrics."""
    keys = list(dict.fromkeys(k for r in runs for k, _ in r.values))
    metric_keys = list(dict.fromkeys(k for o in outcomes for k in o.metrics))
    header = ["index", "engine", "flywheel", *keys, "status", "error", *metric_keys]
    table = []
    for r, o in zip(runs, outcomes, strict=True):
        row = {"index": r.index, "engine": r.engine, "flywheel": r.flywheel, **dict(r.values),
               "status": o.status, "error": o.error, **o.metrics}
        table.append(row)
    return header, table


def write_csv(path: str | Path, runs: Sequence[RunSpec], outcomes: Sequence[Outcome]) -> None:
    """Write ``sweep.csv`` (one row per run, grid order; floats in full precision)."""
    header, table = rows(runs, outcomes)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in table:
            w.writerow([_cell(row[h]) if h in row else "" for h in header])


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Rows of a ``sweep.csv`` as dicts of strings."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def timeseries_name(r: RunSpec) -> str:
    """File name of a run's time series under ``DIR/timeseries/``."""
    return f"run{r.index:05d}_{r.engine}_{r.flywheel}.csv"


# --- command line ----------------------------------------------------------------------------

def _names(text: str, allowed: Sequence[str] | None, what: str) -> list[str]:
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ParamError(f"{what}: no names given")
    bad = [n for n in names if allowed is not None and n not in allowed]
    if bad:
        raise ParamError(f"{what} {', '.join(bad)}: unknown; known: {', '.join(allowed)}")
    return list(dict.fromkeys(names))


def bases_from_args(args: argparse.Namespace, engines: Sequence[str]) -> dict[str, dict]:
    """Nested parameter dict per engine: the preset, then ``--config``, then ``--set``."""
    out = {}
    for name in engines:
        ns = argparse.Namespace(**{**vars(args), "engine": name})
        out[name] = to_dict(params_from_args(ns))
    return out


def _main(args: argparse.Namespace) -> int:
    engines = _names(args.engine, engine_presets(), "--engine")
    flywheels = _names(args.flywheel, FLYWHEELS, "--flywheel")
    params = [parse_param(t) for t in args.param]
    if args.scheduler and args.executor != "dask":
        raise ParamError("--scheduler is for --executor dask")
    bases = bases_from_args(args, engines)
    runs = grid(bases, params, flywheels)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    workers = args.workers or default_workers()
    if args.timeseries:
        (out / "timeseries").mkdir(exist_ok=True)

    def save_series(outs: list[Outcome]) -> None:
        for o in outs:
            if o.result is not None:
                o.result.to_csv(out / "timeseries" / timeseries_name(runs[o.index]))
                o.result = None  # written: do not keep thousands of runs in memory

    start = time.perf_counter()
    kw = dict(backend=args.backend, workers=workers, keep_results=args.timeseries,
              progress=not args.no_progress, on_outcomes=save_series)
    if args.executor == "dask":
        dask_ex = DaskExecutor(args.scheduler, workers)
        with dask_ex as ex:
            if args.scheduler and not args.workers:
                kw["workers"] = workers = dask_ex.threads()
            outcomes = run_sweep(runs, executor=ex, **kw)
    else:
        outcomes = run_sweep(runs, **kw)
    wall = time.perf_counter() - start
    write_csv(out / "sweep.csv", runs, outcomes)
    counts = {s: sum(o.status == s for o in outcomes) for s in STATUS}
    info = {"runs": len(runs), "status": counts, "backend": args.backend,
            "executor": args.executor, "scheduler": args.scheduler, "workers": workers,
            "wall_time_s": wall, "runs_per_s": len(runs) / wall if wall > 0 else None,
            "engines": engines, "flywheels": flywheels,
            "params": {k: v for k, v in params}, "set": args.set, "config": args.config}
    (out / "sweep.json").write_text(json.dumps(info, indent=2) + "\n")
    print(f"{len(runs)} runs in {wall:.3g} s ({len(runs) / max(wall, 1e-9):.3g} runs/s): "
          + ", ".join(f"{n} {s}" for s, n in counts.items() if n))
    print(f"wrote {out / 'sweep.csv'}" + (f" and {out / 'timeseries'}/" if args.timeseries
                                          else ""))
    return 0


def register(subparsers) -> None:
    """Add the ``sweep`` subcommand."""
    sp = subparsers.add_parser(
        "sweep", help="parameter sweep in parallel; one CSV row of metrics per run",
        description="Run a grid of scenarios (every combination of --param values, engines and "
                    "flywheels) in parallel and write DIR/sweep.csv: one row per run with its "
                    "parameters, status (ok, invalid, unstable, error), error message and "
                    "transient metrics (ISO 8528-5 class per load step). --engine takes a "
                    "comma list of presets, e.g. --engine paper,genset.")
    sp.add_argument("--param", action="append", default=[], metavar="KEY=SPEC",
                    help="swept parameter: KEY=START:STOP:N (N evenly spaced values, both ends "
                         "included) or KEY=a,b,c; SI units; repeatable (a grid of all "
                         "combinations)")
    sp.add_argument("--flywheel", default="vif,fif", metavar="LIST",
                    help="comma list of vif, fif (default both)")
    sp.add_argument("--out", required=True, metavar="DIR", help="output directory")
    sp.add_argument("--timeseries", action="store_true",
                    help="also write each run's time series to DIR/timeseries/")
    sp.add_argument("--workers", type=positive_int, default=None, metavar="N",
                    help="parallel workers (default: all cores)")
    sp.add_argument("--executor", choices=EXECUTORS, default="process",
                    help="process: a process pool here (default); dask: a Dask cluster")
    sp.add_argument("--scheduler", metavar="ADDRESS",
                    help="Dask scheduler address, e.g. tcp://HOST:8786 (default: a "
                         "LocalCluster on 127.0.0.1 started for the sweep)")
    sp.add_argument("--backend", choices=BACKENDS, default="batch",
                    help="batch: the MuJoCo model, many simulations stepped together (default); "
                         "mujoco: one MuJoCo simulation at a time; ode: the analytic reference")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_param_options(sp)
    sp.set_defaults(func=_main)
