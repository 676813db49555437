"""Run many simulations: the one engine behind sweeps, figure sweeps and the report.

A study is a list of :class:`Job` (parameters, flywheel, a name). :func:`run_jobs` cuts it into
chunks (single runs, or for the ``compiled`` and ``batch`` backends up to :data:`CHUNK_MAX`
designs run at once), runs them in this process, a process pool or any ``concurrent.futures``
executor (a Dask client's), and returns one :class:`Outcome` per job in job order. Two
policies:

- record and carry on (sweeps, the report): a failed run is an Outcome with its status
  (``invalid``: a parameter broke a rule; ``unstable``: the run diverged; ``error``: anything
  else) and the others run on;
- ``fail_fast`` (figures, where a missing line would mislead): the first failure cancels what
  has not started and is raised, its message starting with the job's name.

Each chunk's outcomes are handed to ``on_outcomes`` as soon as the chunk finishes, so callers
can write them at once.

A worker process that dies (killed, out of memory) is not a result of the model: its chunk's
runs are run again, each on its own (so that one run that crashes its worker cannot take its
chunk-mates with it; the batch backend's runs do not depend on their batch), and a run lost
:data:`RETRIES` + 1 times is recorded with status ``lost``. On the process pool the dead worker
is replaced and the others carry on; on an executor (Dask) any exception a chunk's future
raises counts as such a loss (Dask itself first reschedules tasks of a dead worker). Ctrl-C
or SIGTERM (:class:`~vif_mujoco.errors.Interrupted`) cancels the runs not started and
terminates the workers at once.

A failure of the machine rather than of a run (:data:`INFRASTRUCTURE`: the compiled kernel
cannot be built, a file cannot be written), or any :class:`~vif_mujoco.errors.VifError` a
chunk raises outside its runs, is never recorded as the runs' ``error``: it is raised, in
this process, from a worker or from the executor alike, and stops the study.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import math
import traceback
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..backends import FLYWHEELS, STUDY_BACKENDS
from ..backends.results import Result
from ..errors import (
    ClusterError,
    KernelError,
    LostRunsError,
    ParamError,
    SimulationError,
    VifError,
    WriteError,
)
from ..model.coerce import check_choice
from ..model.params import Params, from_dict
from .parallel import WorkerPool, default_workers
from .progress import Progress

#: Backends that run a chunk of designs at once, and the largest chunk of each: for ``batch``
#: large enough that the per-sample Python cost of the vectorised governor is shared by many
#: simulations, for ``compiled`` large enough that a chunk's fixed cost (a few ms) vanishes;
#: both small enough to keep every worker busy.
CHUNK_MAX = {"batch": 256, "compiled": 2048}
#: Chunks per worker, by backend: for ``batch`` a few, so that a slow last chunk does not
#: leave cores idle while each chunk's fixed cost (the governor's Python loop over the samples)
#: stays small; for ``compiled`` more, because a study's runs differ in cost by up to 8x (the
#: report: 11 113 runs took 51.4 s on two workers in 7 chunks, 44.6 s in 25, 45.9 s in 49,
#: 33.4 s of one core each at best) while a chunk costs only a few ms.
CHUNKS_PER_WORKER = {"batch": 2, "compiled": 12}
#: What an Outcome's status can be: ``stalled`` is a run whose engine stalled (a result, with
#: its metrics, apart from a numerically ``unstable`` one); ``lost`` is a run whose worker
#: process died every time.
STATUS = ("ok", "stalled", "invalid", "unstable", "error", "lost")
#: The statuses of a run that gave a result (the others are failures).
RESULTS = ("ok", "stalled")
#: How many times a run whose worker died is run again before it is recorded as ``lost``.
RETRIES = 1
#: Failures of the machine, not of a run: never recorded as a run's ``error``; they stop the
#: study (exit status 1), its finished runs kept.
INFRASTRUCTURE = (KernelError, ClusterError, WriteError)


def _base_params(base: dict) -> Params:
    """``from_dict(base)``, once per base dict while it lives.

    A grid's jobs share their base dict, and keep sharing it through a pickled chunk.
    """
    key = id(base)
    hit = _BASES.get(key)
    if hit is None or hit[0] is not base:
        hit = (base, from_dict(base))
        if len(_BASES) >= _BASES_MAX:
            _BASES.clear()
        _BASES[key] = hit
    return hit[1]


#: The parameters of the base dicts seen lately, by their ``id`` (with the dict itself, so that
#: a new dict reusing a dead one's ``id`` is not mistaken for it).
_BASES: dict[int, tuple[dict, Params]] = {}
_BASES_MAX = 64


@dataclass(frozen=True)
class Job:
    """One simulation of a study.

    Attributes:
        index: position in the study (the order of the outcomes).
        flywheel: ``"vif"`` or ``"fif"``.
        base: nested parameter dict (:func:`vif_mujoco.model.params.to_dict`) the values go on.
        values: ``(key, value)`` overrides of this run, e.g. the swept values.
        engine: engine preset name, for tables.
        name: what the run is, for messages (default ``"run <index>"``).
        refine_timestep: integrate with a finer step where the stop pads need one, keeping the
            governor's samples (:func:`vif_mujoco.backends.mjcf.with_stable_timestep`).
    """

    index: int
    flywheel: str
    base: dict = field(compare=False, repr=False)
    values: tuple[tuple[str, Any], ...] = ()
    engine: str = ""
    name: str = ""
    refine_timestep: bool = False

    @classmethod
    def of(cls, index: int, params: Params, flywheel: str, **kw) -> Job:
        """A job running ``params`` as they are."""
        from ..model.params import to_dict

        return cls(index, flywheel, to_dict(params), **kw)

    def params(self) -> Params:
        """The run's parameters; raises ParamError for an invalid value."""
        p = _base_params(self.base).with_values(self.values)
        if self.refine_timestep and self.flywheel == "vif":
            from ..backends.mjcf import with_stable_timestep

            p = with_stable_timestep(p)
        return p

    @property
    def label(self) -> str:
        """The name used in messages."""
        return self.name or f"run {self.index}"


@dataclass
class Outcome:
    """What a run gave back: status, error message, metrics, and the result if asked for."""

    index: int
    status: str
    error: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)
    result: Result | None = None


def failure(index: int, exc: BaseException) -> Outcome:
    """The Outcome of a run that raised ``exc``."""
    if isinstance(exc, ParamError):
        return Outcome(index, "invalid", str(exc))
    if isinstance(exc, SimulationError | FloatingPointError):
        return Outcome(index, "unstable", str(exc))
    last = traceback.format_exception_only(type(exc), exc)[-1].strip()
    return Outcome(index, "error", last)


def _finish(done: list[tuple[int, Result]], keep_results, with_metrics: bool
            ) -> dict[int, Outcome]:
    """The Outcomes of finished runs ``(index, result)``, their metrics computed together."""
    if not with_metrics:
        return {i: Outcome(i, "stalled" if res.stalled else "ok", "", {}, res)
                for i, res in done}
    from ..analysis.metrics import run_metrics, run_metrics_many

    try:
        rows = run_metrics_many([res for _, res in done])
    except Exception:  # noqa: BLE001 - find the run whose metrics fail: it fails alone
        rows = []
        for i, res in done:
            try:
                rows.append(run_metrics(res))
            except Exception as exc:  # noqa: BLE001
                rows.append(failure(i, exc))
    out = {}
    for (i, res), row in zip(done, rows, strict=True):
        if isinstance(row, Outcome):
            out[i] = row
            continue
        keep = keep_results if isinstance(keep_results, bool) else i in keep_results
        out[i] = Outcome(i, "stalled" if res.stalled else "ok", "", row, res if keep else None)
    return out


def run_chunk(jobs: Sequence[Job], backend: str, keep_results: bool | Collection[int] = False,
              with_metrics: bool = True, threads: int | None = None) -> list[Outcome]:
    """Run some jobs here; never raises for a failing run (its Outcome says why).

    Args:
        jobs: the jobs.
        backend: one of :data:`~vif_mujoco.backends.STUDY_BACKENDS`.
        keep_results: return each run's :class:`Result` in its Outcome (or only the runs'
            whose indices are in it).
        with_metrics: compute :func:`vif_mujoco.analysis.metrics.run_metrics` per run (without,
            the Result is always kept).
        threads: threads of the compiled backend (default: all cores; 1 in a worker process,
            where the processes share the cores).

    Returns:
        One :class:`Outcome` per job, in the order of ``jobs``.
    """
    out: dict[int, Outcome] = {}
    ready: list[tuple[Job, Params]] = []
    for job in jobs:
        try:
            ready.append((job, job.params()))
        except Exception as exc:  # noqa: BLE001 - every failure becomes an Outcome
            out[job.index] = failure(job.index, exc)
    if backend in CHUNK_MAX and ready:
        if backend == "batch":
            from ..backends.batch import simulate_batch as run_many
        else:
            from ..backends.compiled import run_compiled

            def run_many(ps, *, flywheel):
                return run_compiled(ps, flywheel=flywheel, threads=threads)

        for fw in FLYWHEELS:
            group = [(j, p) for j, p in ready if j.flywheel == fw]
            if not group:
                continue
            results = run_many([p for _, p in group], flywheel=fw)
            done = []
            for (j, _), res in zip(group, results, strict=True):
                if isinstance(res, BaseException):
                    out[j.index] = failure(j.index, res)
                else:
                    done.append((j.index, res))
            out.update(_finish(done, keep_results, with_metrics))
    else:
        from ..backends import simulate

        for j, p in ready:
            try:
                res = simulate(p, flywheel=j.flywheel, backend=backend)
            except INFRASTRUCTURE:  # not the run's doing: stops the study
                raise
            except Exception as exc:  # noqa: BLE001
                out[j.index] = failure(j.index, exc)
                continue
            out.update(_finish([(j.index, res)], keep_results, with_metrics))
    return [out[j.index] for j in jobs]


def chunks(jobs: Sequence[Job], backend: str, workers: int) -> list[list[Job]]:
    """Cut the jobs into work items: single runs, or slices of one flywheel.

    The backends of :data:`CHUNK_MAX` get slices holding runs of one flywheel (one model
    layout), at most ``CHUNK_MAX`` runs, about ``CHUNKS_PER_WORKER[backend]`` per worker so
    that workers finish together; VIF chunks (the costlier model) come first, to be scheduled first.
    """
    if backend not in CHUNK_MAX:
        return [[j] for j in jobs]
    size = max(1, min(CHUNK_MAX[backend],
                      math.ceil(len(jobs) / max(workers * CHUNKS_PER_WORKER[backend], 1))))
    out = []
    for fw in FLYWHEELS:
        group = [j for j in jobs if j.flywheel == fw]
        n = math.ceil(len(group) / size)
        out += [list(c) for c in np.array_split(np.array(group, dtype=object), n)] if n else []
    return out


def raise_failure(job: Job, outcome: Outcome) -> None:
    """Raise a failed Outcome as the error it records, the job's name in front."""
    cls = {"invalid": ParamError, "unstable": SimulationError,
           "lost": LostRunsError}.get(outcome.status, VifError)
    raise cls(f"{job.label}: {outcome.error}")


def raise_if_lost(outcomes: Sequence[Outcome], what: str, kept: object) -> None:
    """Raise :class:`LostRunsError` if any run of a study was lost to dying workers.

    Args:
        outcomes: the study's outcomes.
        what: the study, for the message (``"report"``).
        kept: where its finished runs are kept (a path), for the message.
    """
    lost = [o for o in outcomes if o.status == "lost"]
    if lost:
        raise LostRunsError(f"{len(lost)} of the {what}'s runs were lost (their worker process "
                            f"died each time they ran; {lost[0].error}); the others are kept "
                            f"in {kept}: run it again with the same arguments and resume=True")


@contextlib.contextmanager
def study_pool(workers: int | None, executor: concurrent.futures.Executor | None):
    """One worker pool for a whole study, its runs and their check against MuJoCo.

    Yields a :class:`~vif_mujoco.runs.parallel.WorkerPool` of ``workers`` (default: all
    cores), to pass as ``pool=`` to :func:`run_jobs` and
    :func:`~vif_mujoco.runs.verify.check_study`, so that the workers start and load the
    compiled kernel once; None where the study runs on ``executor`` or in this process.
    """
    workers = workers or default_workers()
    if executor is not None or workers <= 1:
        yield None
        return
    with WorkerPool(workers) as pool:
        yield pool


def run_jobs(jobs: Sequence[Job], *, backend: str = "compiled", workers: int | None = None,
             executor: concurrent.futures.Executor | None = None,
             keep_results: bool | Collection[int] = False,
             with_metrics: bool = True, fail_fast: bool = False, progress: bool = True,
             label: str = "runs",
             on_outcomes: Callable[[list[Outcome]], None] | None = None,
             retries: int = RETRIES, pool: WorkerPool | None = None) -> list[Outcome]:
    """Run every job, in parallel; outcomes come back in job order.

    Args:
        jobs: the jobs; their ``index`` must be unique.
        backend: one of :data:`~vif_mujoco.backends.STUDY_BACKENDS`.
        workers: parallel workers (default: all cores, at most one per chunk); also sizes the
            batch chunks. 1 without an ``executor`` runs everything in this process.
        executor: a ``concurrent.futures`` executor to submit to (e.g. a Dask client's
            ``get_executor()``); default a :class:`~vif_mujoco.runs.parallel.WorkerPool` of
            ``workers`` processes.
        keep_results: keep each run's :class:`Result` in its Outcome, or only those of the
            runs whose indices are in it (a study that plots some of its runs: one pool for
            all of them).
        with_metrics: compute each run's metrics (see :func:`run_chunk`).
        fail_fast: on the first failed run, cancel the runs not started and raise its error
            (:class:`~vif_mujoco.errors.ParamError`, :class:`~vif_mujoco.errors.SimulationError`,
            :class:`~vif_mujoco.errors.LostRunsError` or :class:`~vif_mujoco.errors.VifError`),
            the job's name in front.
        progress: draw a progress bar on stderr.
        label: the progress bar's prefix.
        on_outcomes: called with each finished chunk's outcomes, as they come.
        retries: times a run whose worker died is run again before it is recorded ``lost``.
        pool: a :class:`~vif_mujoco.runs.parallel.WorkerPool` to run on and leave open (a
            study that calls this many times, one generation each: its workers and their
            compiled kernels are started once); default a pool of ``workers`` per call.

    Returns:
        One :class:`Outcome` per job, in the order of ``jobs``.
    """
    check_choice("backend", backend, STUDY_BACKENDS)
    workers = workers or default_workers()
    work = chunks(jobs, backend, workers)
    by_index = {j.index: j for j in jobs}
    done: dict[int, Outcome] = {}

    def take(outs: list[Outcome]) -> None:
        for o in outs:
            done[o.index] = o
        bar.advance(len(outs), failed=sum(o.status not in RESULTS for o in outs))
        if fail_fast:
            for o in outs:
                if o.status not in RESULTS:
                    raise_failure(by_index[o.index], o)
        if on_outcomes:
            on_outcomes(outs)

    def lost(chunk: list[Job], attempt: int, why: str) -> list[list[Job]]:
        """The chunks to run again for a lost chunk (none: its runs are recorded lost)."""
        if attempt < retries:
            bar.note(f"{label}: {why}; running its {len(chunk)} run(s) again")
            return [[j] for j in chunk]
        take([Outcome(j.index, "lost", f"{why} ({attempt + 1} times)") for j in chunk])
        return []

    args = (backend, keep_results, with_metrics)
    with Progress(len(jobs), label, enabled=progress) as bar:
        if executor is None and pool is None and min(workers, len(work)) <= 1:
            for c in work:
                take(run_chunk(c, *args))
        elif executor is None:
            _on_pool(work, min(workers, len(work)), args, take, lost, pool)
        else:
            _on_executor(work, executor, args, take, lost)
    return [done[j.index] for j in jobs]


# A work item's runs are handed to ``take``; a lost one to ``lost(chunk, attempt, why)``, which
# returns what to run again. In worker processes, which share the cores, the compiled backend
# gets one thread per task (the trailing 1 of the task's arguments).

def _on_pool(work: list[list[Job]], workers: int, args: tuple, take, lost,
             pool: WorkerPool | None = None) -> None:
    """Run the work items on a :class:`~vif_mujoco.runs.parallel.WorkerPool`.

    On ``pool``, left open for the caller's next call, or on a new pool of ``workers``.
    """
    with contextlib.nullcontext(pool) if pool is not None else WorkerPool(workers) as pool:
        tasks = {pool.submit(run_chunk, c, *args, 1): (c, 0) for c in work}
        while pool.pending:
            end = pool.next_end()
            c, attempt = tasks.pop(end.task_id)
            if end.status == "done":
                take(end.value)
            elif end.status == "failed":  # run_chunk itself raised: not the model's doing
                if isinstance(end.value, BaseException):  # the kernel, a disk: stop the study
                    raise end.value
                take([Outcome(j.index, "error", end.value) for j in c])
            else:
                for again in lost(c, attempt, end.value):
                    tasks[pool.submit(run_chunk, again, *args, 1)] = (again, attempt + 1)


def _on_executor(work: list[list[Job]], executor: concurrent.futures.Executor, args: tuple,
                 take, lost) -> None:
    """Run the work items on a ``concurrent.futures`` executor (a Dask client's, say)."""
    futures: dict[concurrent.futures.Future, tuple[list[Job], int]] = {}
    try:
        for c in work:
            futures[executor.submit(run_chunk, c, *args, 1)] = (c, 0)
        while futures:
            finished, _ = concurrent.futures.wait(
                list(futures), return_when=concurrent.futures.FIRST_COMPLETED)
            for fut in finished:
                c, attempt = futures.pop(fut)
                try:
                    outs = fut.result()
                except VifError:  # run_chunk's own (the kernel): stops the study, as here
                    raise
                except Exception as exc:  # noqa: BLE001 - the worker or the cluster failed
                    why = traceback.format_exception_only(type(exc), exc)[-1].strip()
                    for again in lost(c, attempt, why):
                        futures[executor.submit(run_chunk, again, *args, 1)] = (again,
                                                                                attempt + 1)
                    continue
                take(outs)
    finally:
        for fut in futures:
            fut.cancel()
