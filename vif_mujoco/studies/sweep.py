"""Parameter sweeps: a grid of runs, in parallel, one CSV row of parameters and metrics per run.

``START:STOP:N`` is ``N`` evenly spaced values from START to STOP inclusive; ``a,b,c`` a list
(any TOML values); for a list-valued parameter (``load.times``, ``load.torques``) each value is
a TOML array and values are separated by ``;``: ``load.torques=[0,280,70];[0,200,50]``. A key
may be swept once. The grid is every combination of engines, swept values and flywheels, in
that order (flywheel fastest, so a design's VIF and FIF rows are neighbours); above
``max_runs`` (:data:`MAX_RUNS` by default) it is refused unless asked for. ``DIR/sweep.csv``
has one row per run, in grid order: ``index, engine, flywheel``, the swept keys, ``status``
(``ok``, ``invalid``: a parameter value broke a rule, ``unstable``: the run diverged, ``error``:
anything else, ``lost``: its worker process died twice), ``error`` (the message), then the
metrics of :func:`vif_mujoco.analysis.metrics.run_metrics`. A failed run keeps its row and
never stops the others. ``DIR/sweep.json`` records how the sweep ran (workers, executor, wall
time, its state: ``running``, ``complete``, ``incomplete`` with lost runs, ``interrupted`` by
Ctrl-C or SIGTERM, ``stopped`` by a failure of the machine such as a kernel that cannot be
built or a full disk); it is the only output that depends on them: each run is
computed alone or in a batch whose members do not interact, so the rows are identical however
many workers run them.

Nothing finished is lost: each run's row goes to the journal ``DIR/sweep.journal.jsonl`` as
soon as it finishes (:mod:`vif_mujoco.runs.journal`), ``sweep.csv`` is rewritten from it
(atomically, finished rows in grid order) at most every :data:`CSV_REFRESH_S` (longer for a
large table) and when the sweep ends or is stopped, and ``resume`` runs only the runs the
journal lacks, giving the ``sweep.csv`` of an uninterrupted sweep. The directory policy (a
non-empty ``DIR`` needs ``resume`` or ``overwrite``) is
:func:`vif_mujoco.outputs.prepare_study_dir`.

The runs themselves go through :func:`vif_mujoco.runs.runner.run_jobs`.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import csv
import itertools
import json
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ClusterError, KernelError, OutputError, ParamError, VifError, WriteError
from ..model.coerce import named
from ..model.params import check_value, is_list_field, parse_value
from ..outputs import as_path, atomic_path, prepare_study_dir, write_text
from ..runs import verify
from ..runs.journal import Journal, identity
from ..runs.runner import STATUS, Job, Outcome, run_jobs, study_pool

#: Largest grid run without an explicit ``max_runs`` (``--max-runs``): at ~8 runs/s on two
#: cores, 10000 Fig. 9 runs are about 20 minutes.
MAX_RUNS = 10_000
#: Most values one ``START:STOP:N`` may ask for (the values are made before the grid is
#: counted).
MAX_VALUES = 1_000_000
#: Seconds between rewrites of ``sweep.csv`` while the sweep runs (the journal has every row
#: at once), and at least this many times the last rewrite's own time, so that rewriting a
#: large table (~0.13 ms a row) costs at most a twentieth of the sweep.
CSV_REFRESH_S = 5.0
CSV_REFRESH_COST = 20.0
#: The files a sweep writes into its directory (glob patterns), and what marks one.
JOURNAL = "sweep.journal.jsonl"
#: The compiled sweep's check against MuJoCo (:mod:`vif_mujoco.runs.verify`).
VERIFY = "verify.json"
SWEEP_FILES = ("sweep.csv", "sweep.json", JOURNAL, VERIFY, "timeseries/run*.csv")
SWEEP_MARKERS = ("sweep.csv", "sweep.json", JOURNAL)

# --- specification ---------------------------------------------------------------------------


def _value(item: str, where: str) -> Any:
    try:
        return parse_value(item)
    except ParamError as exc:
        raise ParamError(f"{where}: {exc}") from None


def parse_values(spec: str, key: str = "...") -> list[Any]:
    """Values of one swept parameter's ``SPEC``: ``START:STOP:N``, ``a,b,c`` or ``[..];[..]``.

    Args:
        spec: the text after ``KEY=``.
        key: the parameter, for messages.

    Raises:
        ParamError: for a malformed specification, naming the key.
    """
    where = named("param", f"{key}={spec}")
    spec = spec.strip()
    if spec.startswith("[") or ";" in spec:
        values = [_value(item, where) for item in spec.split(";") if item.strip()]
        if not values:
            raise ParamError(f"{where}: no values")
        return values
    parts = spec.split(":")
    if len(parts) == 3:
        try:
            start, stop, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise ParamError(f"{where}: START:STOP:N needs two numbers and a whole number N"
                             ) from None
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise ParamError(f"{where}: START and STOP must be finite numbers")
        if not 1 <= n <= MAX_VALUES:
            raise ParamError(f"{where}: N must be from 1 to {MAX_VALUES}")
        return np.linspace(start, stop, n).tolist()
    if len(parts) != 1:
        raise ParamError(f"{where}: expected START:STOP:N, a comma list, or for a list-valued "
                         "parameter [a,b];[c,d]")
    values = [_value(item, where) for item in spec.split(",") if item.strip()]
    if not values:
        raise ParamError(f"{where}: no values")
    return values


def parse_param(text: str) -> tuple[str, list[Any]]:
    """``KEY=SPEC`` to ``(key, values)``; the key must name a parameter, the values its type.

    A list-valued parameter (``load.torques``) takes ``[a,b,c];[d,e,f]``: one TOML array per
    value, separated by ``;``.

    Raises:
        ParamError: for an unknown key, a malformed specification or a value of the wrong
            type; the message names the key.
    """
    key, eq, spec = text.partition("=")
    key = key.strip()
    if not eq or not key:
        raise ParamError(f"{named('param', text)}: expected KEY=START:STOP:N or KEY=a,b,c")
    try:
        listed = is_list_field(key)
    except ParamError as exc:
        raise ParamError(f"{named('param', text)}: {exc}") from None
    if listed and not (spec.strip().startswith("[") or ";" in spec):
        raise ParamError(f"{named('param', text)}: {key} is a list; give one TOML array per "
                         f"value, separated by ';', e.g. {key}=[0,280,70];[0,200,50]")
    values = parse_values(spec, key)
    for i, v in enumerate(values):
        try:
            check_value(key, v)
        except ParamError as exc:
            raise ParamError(f"{named('param', key)}: value {i + 1}: {exc}") from None
    if listed:
        values = [tuple(v) for v in values]
    return key, values


def parse_params(texts: Sequence[str]) -> list[tuple[str, list[Any]]]:
    """Every swept parameter of a sweep (``KEY=SPEC`` each); a key given twice is an error.

    Raises:
        ParamError: as :func:`parse_param`, or for a repeated key (naming it).
    """
    params = [parse_param(t) for t in texts]
    seen: set[str] = set()
    for key, _ in params:
        if key in seen:
            raise ParamError(f"{named('param', key)}: given more than once; give all its "
                             "values at once")
        seen.add(key)
    return params


def grid_size(n_bases: int, params: Sequence[tuple[str, Sequence[Any]]],
              n_flywheels: int) -> int:
    """Number of runs of a grid (without making it)."""
    return n_bases * math.prod(len(v) for _, v in params) * n_flywheels


def grid(bases: dict[str, dict], params: Sequence[tuple[str, Sequence[Any]]],
         flywheels: Sequence[str], *, max_runs: int | None = MAX_RUNS) -> list[Job]:
    """Every combination of engine, swept values and flywheel, flywheel varying fastest.

    Args:
        bases: nested parameter dict per engine name, in sweep order.
        params: ``(key, values)`` per swept parameter.
        flywheels: ``"vif"`` and/or ``"fif"``.
        max_runs: refuse a larger grid (None: no limit).

    Raises:
        ParamError: for a grid of more than ``max_runs`` runs, or a key swept twice.
    """
    keys = [k for k, _ in params]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ParamError(f"{named('param', dup)}: given more than once")
    n = grid_size(len(bases), params, len(flywheels))
    if max_runs is not None and n > max_runs:
        raise ParamError(f"the sweep has {n} runs, more than max_runs={max_runs}; give "
                         f"max_runs={n} to run it")
    runs = []
    for engine, base in bases.items():
        for combo in itertools.product(*[v for _, v in params]):
            for fw in flywheels:
                runs.append(Job(len(runs), fw, base, tuple(zip(keys, combo, strict=True)),
                                engine=engine))
    return runs


# --- output ----------------------------------------------------------------------------------

def _cell(v: Any) -> str:
    if isinstance(v, float):  # repr: the shortest exact form; 'nan', 'inf', '-inf' as they are
        return repr(v)
    if isinstance(v, list | tuple):  # a list-valued parameter, written as its TOML array
        return "[" + ", ".join(_cell(x) for x in v) + "]"
    return str(v)


def rows(runs: Sequence[Job], outcomes: Sequence[Outcome]) -> tuple[list[str], list[dict]]:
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


def write_csv(path: str | Path, runs: Sequence[Job], outcomes: Sequence[Outcome]) -> None:
    """Write ``sweep.csv`` atomically (one row per run, grid order; floats in full precision)."""
    header, table = rows(runs, outcomes)
    with atomic_path(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(header)
        for row in table:
            w.writerow([_cell(row[h]) if h in row else "" for h in header])


def read_csv(path: str | Path) -> list[dict[str, str]]:
    """Rows of a ``sweep.csv`` as dicts of strings."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def timeseries_name(r: Job) -> str:
    """File name of a run's time series under ``DIR/timeseries/``."""
    return f"run{r.index:05d}_{r.engine}_{r.flywheel}.csv"


# --- the sweep -------------------------------------------------------------------------------

def _journal(out: Path, runs: Sequence[Job], ident: dict, about: dict, resume: bool,
             overwrite: bool) -> Journal:
    """The sweep's journal in ``out``, the directory policy applied first."""
    resuming = prepare_study_dir(out, what="sweep", markers=SWEEP_MARKERS, files=SWEEP_FILES,
                                 dirs=("timeseries",), resume=resume, overwrite=overwrite)
    if resuming and not (out / JOURNAL).exists():
        raise OutputError(f"{named('out', str(out))} holds a sweep without its journal "
                          f"{JOURNAL} (written by an older version?): it cannot be resumed; add "
                          "overwrite=True")
    return Journal(out / JOURNAL, ident, about=about, jobs=runs, resume=resuming, what="sweep",
                   files=SWEEP_FILES)


def run_sweep(runs: Sequence[Job], out: str | Path, *, backend: str = "compiled",
              workers: int, executor: concurrent.futures.Executor | None = None,
              timeseries: bool = False, progress: bool = True, verify_count: int = 0,
              about: dict | None = None, settings: dict | None = None,
              resume: bool = False, overwrite: bool = False) -> dict:
    """Run a sweep's runs and write ``out/sweep.csv``, ``out/sweep.json`` (and time series).

    With the compiled backend and ``verify_count > 0``, some designs are then checked against
    MuJoCo (:mod:`vif_mujoco.runs.verify`, ``out/verify.json``), on the sweep's worker pool.

    Args:
        runs: the runs, e.g. from :func:`grid`.
        out: output directory.
        backend: see :data:`vif_mujoco.backends.STUDY_BACKENDS`.
        workers: parallel workers (also sizes the batch chunks).
        executor: a ``concurrent.futures`` executor (e.g. Dask's); default a process pool.
        timeseries: also write each run's time series to ``out/timeseries/``.
        progress: progress bar on stderr.
        verify_count: with the compiled backend, designs spread over the sweep to verify on
            MuJoCo (and the extremes: :func:`vif_mujoco.runs.verify.pick`); 0 verifies none.
        about: the arguments that make the runs (recorded in the journal and
            ``sweep.json``); a resume with other runs is told which of them differ.
        settings: how the sweep runs (executor, ...), recorded in ``sweep.json`` only.
        resume: finish the sweep in ``out``: run only the runs its journal lacks (or lost).
        overwrite: replace a sweep in ``out`` (its files only) instead of refusing.

    Returns:
        The contents of ``sweep.json``.

    Raises:
        OutputError: ``out`` cannot be written or is refused (another sweep to resume, or
            a sweep without ``resume`` or ``overwrite``).
        Interrupted: on Ctrl-C or SIGTERM, after writing what finished (``kept`` says what).
        VerificationError: if a verified design disagrees with MuJoCo (after writing).
    """
    out = as_path(out, "out", error=OutputError)
    about = dict(about or {})
    journal = _journal(out, runs, identity(runs, backend=backend, timeseries=timeseries), about,
                       resume, overwrite)
    by_index = {r.index: r for r in runs}
    before = len(journal.done)
    todo = [r for r in runs if r.index not in journal.done]
    last_csv, csv_cost = time.perf_counter(), 0.0

    def write_tables(state: str, wall: float, verified: int = 0) -> dict:
        idx = sorted(journal.done)
        write_csv(out / "sweep.csv", [by_index[i] for i in idx], [journal.done[i] for i in idx])
        counts = {s: sum(o.status == s for o in journal.done.values()) for s in STATUS}
        n_now = len(journal.done) - before
        info = {"runs": len(runs), "state": state, "status": counts, "backend": backend,
                "workers": workers, "verified": verified, "wall_time_s": wall,
                "runs_this_time": n_now,
                "runs_resumed": before,
                "runs_per_s": n_now / wall if wall > 0 and n_now else None,
                **about, **(settings or {}), "identity": journal.identity}
        write_text(out / "sweep.json", json.dumps(info, indent=2) + "\n")
        return info

    def save(outs: list[Outcome]) -> None:
        nonlocal last_csv, csv_cost
        for o in outs:
            if o.result is not None:
                o.result.to_csv(out / "timeseries" / timeseries_name(by_index[o.index]))
                o.result = None  # written: do not keep thousands of runs in memory
        journal.append(outs)
        now = time.perf_counter()
        if now - last_csv >= max(CSV_REFRESH_S, CSV_REFRESH_COST * csv_cost):
            write_tables("running", now - start)
            last_csv = time.perf_counter()
            csv_cost = last_csv - now

    start = time.perf_counter()
    try:
        with (study_pool(workers, executor) as pool,
              verify.early_reference(runs, backend=backend, count=verify_count,
                                     pool=pool) as reference):
            with journal:
                write_tables("running", 0.0)
                run_jobs(todo, backend=backend, workers=workers, executor=executor,
                         keep_results=timeseries, progress=progress, label="sweep",
                         on_outcomes=save, pool=pool)
            # Every run is in the journal: what follows (the check against MuJoCo, the final
            # tables) is stopped as cleanly as the runs, the table complete for what finished.
            checks = verify.check_study(runs, [journal.done[r.index] for r in runs],
                                        backend=backend, count=verify_count, workers=workers,
                                        executor=executor, pool=pool, reference=reference())
        if checks:
            write_text(out / VERIFY, verify.summary_text(checks))
        lost = any(o.status == "lost" for o in journal.done.values())
        info = write_tables("incomplete" if lost else "complete", time.perf_counter() - start,
                            verified=len(checks))
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: keep what finished, then stop
        write_tables("interrupted", time.perf_counter() - start)
        raise journal.interrupted(exc, len(runs), out / "sweep.csv") from None
    except (KernelError, ClusterError, WriteError):  # the study cannot go on: keep its rows
        with contextlib.suppress(VifError):
            write_tables("stopped", time.perf_counter() - start)
        raise
    verify.raise_if_failed(checks)
    return info
