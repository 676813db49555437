"""The study report: the paper's claims against this model, presets, VIF vs FIF, when it helps.

:func:`make_report` runs every simulation the report needs as one study
(:func:`vif_mujoco.runs.runner.run_jobs`, batched MuJoCo on all cores by default) and writes
``DIR/REPORT.md`` with its figures (``DIR/report_*.png``), the numbers behind the claims
(``DIR/claims.json``) and every run's metrics (``DIR/runs.csv``). Every number in the report is
computed in that run; nothing is typed in but the paper's own values, which are quoted as such.
``quick`` shortens the paper's runs to 6 s (the first load step only) and thins the sweeps and
the genset's design grid, for tests.

The parts: :mod:`.plan` (the runs; their outcomes by tag are a
:class:`vif_mujoco.runs.plan.Runs`), :mod:`.claims` (one function per claim of the paper),
:mod:`.analysis` (the tables as data), :mod:`.plots` (figures), :mod:`.summary` (the first
screen: the answer per set, the one definition of deviation and recovery, the runs' count),
:mod:`.markdown` (the text),
:mod:`.text` (numbers and tables as Markdown); the real genset's study in :mod:`.genset` (runs
and data), :mod:`.genset_plots` and :mod:`.genset_text`; the validated sets (calibrated to
published tests, with their alternators) in :mod:`.validated`.
"""

from __future__ import annotations

import functools
import json
import threading
import time
from collections.abc import Callable
from pathlib import Path

from ...errors import OutputError
from ...outputs import Staging, as_path, prepare_study_dir
from ...runs import verify
from ...runs.journal import Journal, identity
from ...runs.parallel import Meanwhile
from ...runs.plan import Plan, Runs
from ...runs.runner import raise_if_lost, run_jobs, study_pool
from ..design import evaluate
from ..sweep import write_csv
from . import analysis, genset, genset_plots, plots, validated
from .claims import paper_claims
from .family import section as family_section
from .markdown import Findings, render_report
from .plan import SERIES_KINDS, ReportPlan, build_plan

__all__ = ["REPORT_FILES", "REPORT_MARKERS", "Findings", "ReportPlan", "Runs", "build_plan",
           "make_report"]

#: The report's journal and the directory of its kept time series (for ``resume``).
JOURNAL = "runs.journal.jsonl"
RESULTS_DIR = "runs.results"
#: Every file the report writes (glob patterns), and what marks a report directory.
REPORT_FILES = ("REPORT.md", "claims.json", "runs.csv", "verify.json", "report_*.png", JOURNAL,
                f"{RESULTS_DIR}/run*.npy")
REPORT_MARKERS = ("REPORT.md", "runs.csv", JOURNAL)


def make_report(out: str | Path, *, quick: bool = False, backend: str = "compiled",
                workers: int | None = None, executor=None, progress: bool = True,
                verify_count: int = 0, resume: bool = False, overwrite: bool = False,
                load_profile: str | Path | None = None,
                family: str | Path | None = None) -> Findings:
    """Run the report's simulations and write ``out/REPORT.md``, figures, claims and runs.

    Every finished run goes to the journal ``out/runs.journal.jsonl`` at once (the plotted
    runs' samples to ``out/runs.results/``), so an interrupted report keeps them (and
    ``out/runs.csv`` lists them) and ``resume`` runs only the rest. The report's text, figures
    and claims are published together once every run is in.

    Args:
        out: output directory.
        quick: 6 s runs and thinned sweeps (for tests; numbers are not the full report's).
        backend: see :data:`vif_mujoco.backends.STUDY_BACKENDS`.
        workers: parallel workers (default: all cores).
        executor: a ``concurrent.futures`` executor (e.g. Dask's); default a process pool.
        progress: progress bar on stderr.
        verify_count: with the compiled backend, designs spread over the study to verify on
            MuJoCo, plus the extremes (:mod:`vif_mujoco.runs.verify`); written to
            ``out/verify.json`` and stated in the report.
        resume: finish the report in ``out`` (same ``quick`` and ``backend``).
        overwrite: replace a report in ``out`` (its files only) instead of refusing.
        load_profile: a measured load profile (``time_s,T_load_Nm`` CSV, or TOML) to run the
            genset under too (a section of its own).
        family: a family study's output directory, whose table by set size ends the report
            (:func:`vif_mujoco.studies.report.family.section`; None: one line on how to make
            it).

    Returns:
        The :class:`Findings` the report was written from.

    Raises:
        OutputError: ``out`` cannot be written or is refused (see
            :func:`vif_mujoco.outputs.prepare_study_dir`).
        LostRunsError: if runs were lost to dying workers (the others are kept; ``resume``).
        Interrupted: on Ctrl-C or SIGTERM, after keeping what finished.
        VerificationError: if a verified design disagrees with MuJoCo (after writing).
    """
    out = as_path(out, "out", error=OutputError)
    plan = build_plan(quick, load_profile)  # a bad profile fails here, before any work
    by_size = family_section(family)  # so does a directory that is no family study
    resuming = prepare_study_dir(out, what="report", markers=REPORT_MARKERS,
                                 files=REPORT_FILES, dirs=(RESULTS_DIR,), resume=resume,
                                 overwrite=overwrite)
    start = time.perf_counter()
    about = {"quick": quick, "backend": backend, "load_profile": plan.load_profile}
    journal = Journal(out / JOURNAL, identity(plan.jobs, backend=backend, quick=quick),
                      about=about, jobs=plan.jobs,
                      results_dir=out / RESULTS_DIR, resume=resuming, what="report",
                      files=REPORT_FILES)

    def write_runs() -> None:
        idx = sorted(journal.done)
        write_csv(out / "runs.csv", [plan.jobs[i] for i in idx], [journal.done[i] for i in idx])

    also = [(_genset_job(plan), f"{genset.ENGINE} load acceptance")]
    run = functools.partial(_run_part, plan, journal, backend=backend, workers=workers,
                            executor=executor, progress=progress)
    try:
        # One pool for every run and their check. This process's own work alongside (MuJoCo
        # runs for the check, then figures) ends before the pool does, however the report ends.
        with (study_pool(workers, executor) as pool,
              verify.early_reference(plan.jobs, backend=backend, count=verify_count,
                                     pool=pool, also=[j for j, _ in also]) as reference):
            with journal:
                # The runs outside the design grid first: their figures are drawn in this
                # process while the workers run the grid.
                first = plan.part(grid=False)
                drawn = Meanwhile(functools.partial(_first_figures, plan, first,
                                                    run(first, "report", pool), reference.end),
                                  stoppable=True)
                with drawn:
                    run(plan.part(grid=True), "report, design grid", pool)
                    outcomes = [journal.done[j.index] for j in plan.jobs]
                    if any(o.status == "lost" for o in outcomes):
                        write_runs()
                        raise_if_lost(outcomes, "report", out / "runs.csv")
                    # Every run is in the journal: a stop from here on (the check against
                    # MuJoCo, the figures and text) keeps them as a stop during the runs does.
                    # The check runs on the pool's workers while this process finishes the
                    # figures and writes runs.csv and the text.
                    check = functools.partial(
                        verify.check_study, plan.jobs, outcomes, backend=backend,
                        count=verify_count, workers=workers, executor=executor, pool=pool,
                        also=also, reference=reference())
                    checks_of = Meanwhile(check).result if pool is not None else check
                    first_figures = drawn.result()
            write_runs()
            checks, findings = _write(out, plan, outcomes, first_figures, checks_of, backend,
                                      start, by_size)
    except KeyboardInterrupt as exc:
        write_runs()
        raise journal.interrupted(exc, len(plan.jobs), out / "runs.csv") from None
    verify.raise_if_failed(checks)
    return findings


def _genset_job(plan: ReportPlan):
    """The genset's VIF through the load steps, where the sliders move most: verified too.

    The genset's physics (pulses, torque build-up, coupling) is then checked on MuJoCo.
    """
    return plan.jobs[plan.tags.index((genset.KIND, "acceptance", "vif"))]


def _run_part(plan: ReportPlan, journal: Journal, part: Plan, label: str, pool, **kw) -> list:
    """Run the jobs of ``part`` not in the journal yet; return all of its outcomes, in order.

    The runs whose series the report plots keep their Results, the others only metrics.
    """
    kept = frozenset(j.index for j, t in zip(plan.jobs, plan.tags, strict=True)
                     if t[0] in SERIES_KINDS)
    run_jobs([j for j in part.jobs if j.index not in journal.done], keep_results=kept,
             label=label, on_outcomes=journal.append, pool=pool, **kw)
    return [journal.done[j.index] for j in part.jobs]


def _first_figures(plan: ReportPlan, first: Plan, outcomes: list, after: Callable[[], None],
                   stop: threading.Event
                   ) -> tuple[dict[str, str], genset.GensetStudy, list, plots.Drawn] | None:
    """The figures of the runs outside the design grid, drawn into memory.

    Args:
        plan: the report's runs.
        first: those outside the design grid (``plan.part(grid=False)``).
        outcomes: their outcomes, in the order of ``first.jobs``.
        after: called first: ends the check's head start on MuJoCo (its run under way), so
            that one thread of this process at a time runs Python (two of them, each holding
            the interpreter's lock in turn, both ran several times slower).
        stop: once set, no further figure is drawn (None is returned).

    Returns:
        ``(figures, g, jde, drawn)``: the figures' file names by key, the genset's study, the
        J_DE study's rows, and the figures themselves (PNG bytes by file name).
    """
    after()
    runs = Runs(first, outcomes)
    drawn = plots.Drawn()
    jde = analysis.jde_study(runs, plan.j_de)
    by_index = {j.index: o for j, o in zip(first.jobs, outcomes, strict=True)}
    gd = plan.genset_design
    exploration = evaluate(gd, [by_index[j.index] for j in gd.jobs])
    g = genset.study(runs, exploration, profile_load=(
        genset.profile_params(plan.load_profile).load if plan.load_profile else None))
    makers = {"speed": functools.partial(plots.speed_by_engine, runs, drawn),
              "claims": functools.partial(plots.parameter_effects, runs, plan, drawn),
              "jde": functools.partial(plots.jde_study, jde, drawn),
              **genset_plots.makers(runs, g, drawn)}
    figures = {}
    for key, make in makers.items():
        if stop.is_set():
            return None
        figures[key] = make()
    return figures, g, jde, drawn


def _write(out: Path, plan: ReportPlan, outcomes: list, first_figures: tuple,
           checks_of: Callable[[], list], backend: str, start: float, by_size: str = ""):
    """Write the report's text, figures and claims (all together), with the study's check.

    ``first_figures`` is what :func:`_first_figures` drew; ``checks_of()`` gives the check
    against MuJoCo (:func:`vif_mujoco.runs.verify.check_study`), called once the figures are
    drawn (it may be running meanwhile).

    Returns:
        ``(checks, findings)``.
    """
    runs = Runs(plan, outcomes)
    first, g, jde, drawn = first_figures
    with Staging(out) as st:
        drawn.stage(st)
        space = analysis.design_space(runs, plan)
        figures = {**first, "design": plots.design_space(space, st)}
        claims = paper_claims(runs, plan)
        checks = checks_of()
        if checks:
            st.write_text("verify.json", verify.summary_text(checks))
        findings = Findings(runs, plan, claims, jde, space, figures,
                            time.perf_counter() - start, backend, checks, g,
                            validated.study(runs, quick=plan.quick))
        # The answer by set size, computed elsewhere (many minutes): appended as it is.
        st.write_text("REPORT.md", render_report(findings).rstrip("\n") + "\n\n" + by_size)
        st.write_text("claims.json", json.dumps([c.as_dict() for c in claims], indent=2) + "\n")
    return checks, findings
