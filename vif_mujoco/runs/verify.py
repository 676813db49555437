"""Every compiled study checks itself against MuJoCo, the model of record.

A few of a study's designs, chosen deterministically (:func:`pick`: spread over the grid, plus
the designs whose metrics are extreme, where the sliders work hardest), are run again on both
the compiled backend and the MuJoCo backend and compared sample for sample. The largest speed
and slider-radius differences must stay within the backends' cross-check tolerances
(:data:`vif_mujoco.backends.AGREE_OMEGA_RAD_S`, :data:`~vif_mujoco.backends.AGREE_RADIUS_M`);
if any does not, :class:`~vif_mujoco.errors.VerificationError` says which.
"""

from __future__ import annotations

import concurrent.futures
import functools
import json
import math
import threading
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np

from ..backends import AGREE_OMEGA_RAD_S, AGREE_RADIUS_M, compare
from ..errors import VerificationError
from .parallel import Meanwhile, WorkerPool
from .runner import Job, Outcome, run_jobs

#: Designs verified by default.
DEFAULT_COUNT = 2
#: Metrics whose extreme designs are always verified: the largest speed deviation on any
#: step (the hardest transient) and the deepest slider travel (most time near the stops).
EXTREMES = (("dev_max_pct", max), ("r1_min_m", min))
#: A run whose sliders begin more contacts with the stops than this is chattering on a stop,
#: and is not picked: each impact's onset depends on where a step falls, so round-off sets
#: the trajectory, and two correct integrators part exponentially (measured on a genset-44kw
#: start-up design with 62 impacts: 2e-8 m apart at 3.0 s, 7e-6 m at 3.2 s, 1.3e-4 m at
#: 3.8 s). Sample-for-sample comparison cannot judge such a run; the pad law it exercises is
#: the one the picked runs with a few impacts verify.
CHATTER_IMPACTS = 10


@dataclass(frozen=True)
class Check:
    """One design run on both backends.

    Attributes:
        index: the design's index in the study.
        name: what the design is.
        why: ``"spread"`` or the metric it is extreme in.
        omega_max_diff_rad_s: largest speed difference over all samples [rad/s].
        radius_max_diff_m: largest slider-radius difference (either slider) [m].
        status: ``"ok"``, ``"disagrees"``, or the failure of either run.
        error: a failure's message.
    """

    index: int
    name: str
    why: str
    omega_max_diff_rad_s: float
    radius_max_diff_m: float
    status: str
    error: str = ""


def spread(items: Sequence, count: int) -> list:
    """``count`` of ``items`` at evenly spaced positions, the first and the last among them."""
    if count <= 0 or not items:
        return []
    return [items[int(pos)] for pos in
            np.unique(np.linspace(0, len(items) - 1, min(count, len(items))).round())]


def guess(jobs: Sequence[Job], count: int) -> list[Job]:
    """The designs :func:`pick` spreads over a study if every run succeeds.

    So that a study can run them on MuJoCo while its own runs go on (:func:`reference_runs`);
    those :func:`pick` does not choose after all cost only that time.
    """
    return spread(jobs, count)


def reference_runs(jobs: Sequence[Job], stop: threading.Event | None = None,
                   into: dict[int, Outcome] | None = None) -> dict[int, Outcome]:
    """The MuJoCo runs :func:`verify` compares with, in this process; by job index.

    One at a time, each put into ``into`` (if given) as it ends; once ``stop`` is set, those
    not started are left out.
    """
    out: dict[int, Outcome] = {} if into is None else into
    for job in jobs:
        if stop is not None and stop.is_set():
            break
        (o,) = run_jobs([job], backend="mujoco", workers=1, with_metrics=False, progress=False)
        out[o.index] = o
    return out


class EarlyReference:
    """MuJoCo runs started before a study's check needs them (:func:`early_reference`).

    A head start, never a wait: calling it gives the runs finished by then, by job index
    (:func:`verify`'s ``reference``; None if none), and no further one starts; the check runs
    the others itself, on the study's workers. :meth:`end` (or leaving its ``with`` block)
    waits for the run under way (a study that ends or stops).

    Args:
        jobs: the designs to run, in order.
    """

    def __init__(self, jobs: Sequence[Job] = ()):
        self._done: dict[int, Outcome] = {}
        self._work = (Meanwhile(functools.partial(reference_runs, list(jobs), into=self._done),
                                stoppable=True) if jobs else None)

    def __call__(self) -> dict[int, Outcome] | None:
        """The runs finished by now (None if none); no run starts after this call."""
        if self._work is not None:
            self._work.stop()
        return dict(self._done) or None  # a copy made under the GIL: the thread may add one

    def end(self) -> None:
        """Start no further run, and wait for the one under way."""
        if self._work is not None:
            self._work.end()

    def __enter__(self) -> EarlyReference:
        return self

    def __exit__(self, *exc) -> None:
        self.end()


def early_reference(jobs: Sequence[Job], *, backend: str, count: int,
                    pool: WorkerPool | None, also: Sequence[Job] = ()) -> EarlyReference:
    """Start the MuJoCo runs of ``also`` and of :func:`guess` now, in a thread of this process.

    For a compiled study on a worker pool: this process has a core to spare while the workers
    start and run, and the check at the end then runs on the workers only the designs not
    done by then. Nothing is started for any other study. ``also`` runs first: the check
    verifies those designs whatever the outcomes.

    Args:
        jobs: the study's jobs.
        backend: the backend the study runs on.
        count: designs :func:`check_study` spreads over the study.
        pool: the study's worker pool (None: no head start).
        also: designs the check verifies whatever the outcomes (its ``also``).
    """
    if pool is None or backend != "compiled" or count <= 0:
        return EarlyReference()
    known = {j.index: j for j in (*also, *guess(jobs, count))}
    return EarlyReference(list(known.values()))


def pick(jobs: Sequence[Job], outcomes: Sequence[Outcome], count: int) -> list[tuple[Job, str]]:
    """The designs to verify: ``count`` spread evenly over the study, plus the extremes.

    Spread designs are taken at evenly spaced positions among the successful runs (a failed run
    has nothing to compare) that do not chatter on a stop (:data:`CHATTER_IMPACTS`); the
    extremes are those runs with the largest or smallest value of each metric of
    :data:`EXTREMES`. Each design appears once.
    """
    ok = [(j, o) for j, o in zip(jobs, outcomes, strict=True) if o.status == "ok"
          and not o.metrics.get("stop_impacts", 0.0) > CHATTER_IMPACTS]
    chosen: dict[int, tuple[Job, str]] = {}
    if count > 0 and ok:
        for j, _ in spread(ok, count):
            chosen.setdefault(j.index, (j, "spread"))
        for key, best in EXTREMES:
            valued = [(o.metrics[key], j) for j, o in ok
                      if isinstance(o.metrics.get(key), float) and math.isfinite(o.metrics[key])]
            if valued:
                j = best(valued, key=lambda v: v[0])[1]
                chosen.setdefault(j.index, (j, f"{best.__name__} {key}"))
    return list(chosen.values())


def verify(chosen: Sequence[tuple[Job, str]], *, workers: int | None = None,
           executor: concurrent.futures.Executor | None = None,
           pool: WorkerPool | None = None,
           reference: dict[int, Outcome] | None = None) -> list[Check]:
    """Run each chosen design on the compiled and the MuJoCo backend and compare them.

    Args:
        chosen: ``(job, why)`` pairs, e.g. from :func:`pick`.
        workers: parallel workers for the MuJoCo runs (default: all cores).
        executor: a ``concurrent.futures`` executor (e.g. Dask's); default a process pool.
        pool: the study's worker pool (:func:`~vif_mujoco.runs.runner.study_pool`), whose
            workers have the compiled kernel loaded: both re-runs go there.
        reference: MuJoCo runs made already (:func:`reference_runs`), by job index: a
            chosen design among them is not run on MuJoCo again.

    Returns:
        One :class:`Check` per design, in order.
    """
    jobs = [j for j, _ in chosen]
    if not jobs:
        return []
    compiled = run_jobs(jobs, backend="compiled", workers=1, with_metrics=False,
                        progress=False, pool=pool)
    done = {i: o for i, o in (reference or {}).items() if o.result is not None}
    more = run_jobs([j for j in jobs if j.index not in done], backend="mujoco",
                    workers=workers, executor=executor, with_metrics=False, progress=False,
                    pool=pool)
    done.update((o.index, o) for o in more)
    checks = []
    for (job, why), c in zip(chosen, compiled, strict=True):
        m = done[job.index]
        if c.status != "ok" or m.status != "ok":
            bad = c if c.status != "ok" else m
            which = "compiled" if bad is c else "mujoco"
            checks.append(Check(job.index, job.label, why, math.nan, math.nan,
                                f"{which} {bad.status}", bad.error))
            continue
        d = compare(c.result, m.result)
        checks.append(Check(job.index, job.label, why, d.omega_rad_s, d.radius_m,
                            "ok" if d.within() else "disagrees"))
    return checks


def check_study(jobs: Sequence[Job], outcomes: Sequence[Outcome], *, backend: str, count: int,
                workers: int | None = None, executor: concurrent.futures.Executor | None = None,
                also: Sequence[tuple[Job, str]] = (),
                pool: WorkerPool | None = None,
                reference: dict[int, Outcome] | None = None) -> list[Check]:
    """A finished study's check against MuJoCo: :func:`pick` and :func:`verify`.

    Only a compiled study with ``count > 0`` is checked (an empty list otherwise).

    Args:
        jobs: the study's jobs.
        outcomes: their outcomes, in the same order.
        backend: the backend the study ran on.
        count: designs spread over the study (the extremes come on top).
        workers: parallel workers for the MuJoCo runs (default: all cores).
        executor: a ``concurrent.futures`` executor (e.g. Dask's); default a process pool.
        also: further ``(job, why)`` to verify, if they succeeded and are not picked already.
        pool: the study's worker pool, if it has one (:func:`verify`).
        reference: MuJoCo runs made already, by job index (:func:`verify`).
    """
    if backend != "compiled" or count <= 0:
        return []
    chosen = pick(jobs, outcomes, count)
    picked = {j.index for j, _ in chosen}
    status = {j.index: o.status for j, o in zip(jobs, outcomes, strict=True)}
    chosen += [(j, why) for j, why in also if status.get(j.index) == "ok"
               and j.index not in picked]
    return verify(chosen, workers=workers, executor=executor, pool=pool, reference=reference)


def summary(checks: Sequence[Check]) -> dict:
    """What ``verify.json`` holds: the tolerances, every check, the largest differences."""
    finite = [c for c in checks if math.isfinite(c.omega_max_diff_rad_s)]
    return {
        "tolerance_omega_rad_s": AGREE_OMEGA_RAD_S, "tolerance_radius_m": AGREE_RADIUS_M,
        "designs": [asdict(c) for c in checks],
        "omega_max_diff_rad_s": max((c.omega_max_diff_rad_s for c in finite), default=None),
        "radius_max_diff_m": max((c.radius_max_diff_m for c in finite), default=None),
        "passed": all(c.status == "ok" for c in checks),
    }


def summary_text(checks: Sequence[Check]) -> str:
    """``verify.json``'s text: :func:`summary` as indented JSON."""
    return json.dumps(summary(checks), indent=2) + "\n"


def raise_if_failed(checks: Sequence[Check]) -> None:
    """Raise :class:`VerificationError` naming the first design that failed its check."""
    for c in checks:
        if c.status == "ok":
            continue
        if c.status == "disagrees":
            raise VerificationError(
                f"the compiled backend disagrees with MuJoCo on {c.name} (run {c.index}): "
                f"speed {c.omega_max_diff_rad_s:.3g} rad/s (tolerance {AGREE_OMEGA_RAD_S:g}), "
                f"slider radius {c.radius_max_diff_m:.3g} m (tolerance {AGREE_RADIUS_M:g})")
        raise VerificationError(f"verifying {c.name} (run {c.index}): the {c.status} run "
                                f"failed: {c.error}")
