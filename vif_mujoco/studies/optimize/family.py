"""The answer by set size: ``optimize`` on every set of the family, against the same-mass rim.

:func:`family_study` runs :func:`vif_mujoco.studies.optimize.study.optimize` for each preset
into ``DIR/<preset>/`` (each resumable from its own journal), then tabulates, per set and per
objective, the best change a compared front design makes against the plain steel rim of its
mass (the optimisation's ``rim_mass`` baseline, :meth:`OptimizeResult.gains`) with
:func:`vif_mujoco.studies.report.family.compare`. It writes

- ``DIR/family.md``: the table (:func:`~vif_mujoco.studies.report.family.markdown_table`) and
  sentences computed from it (where a VIF pays, by how much, per objective);
- ``DIR/family.csv``: per set, each objective's VIF and rim values, the change and the design;
- ``DIR/family.png``: the change per objective against the set's rating (log axis);
- ``DIR/family.json``: what was run (presets, objectives per preset, budget, seed).

Objectives per set: the requested ones the set can compute. A set without a starter or firing
speed (:func:`vif_mujoco.model.scenarios.missing_for`) has no start-up, so no ``ready_s`` or
``startup_s``; a mean-value engine (no ``engine.orders``) has no cyclic irregularity. The mass
is an objective of the search but not of the table: against the rim of the same mass its change
is zero by construction.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

from ...errors import OutputError, ParamError, VerificationError
from ...model.presets import preset_params, resolve
from ...model.scenarios import missing_for
from ...outputs import Staging, as_path, prepare_study_dir, write_text
from ..explore import rows_csv
from ..report import family as table
from . import nsga
from .study import (
    BASELINE_COUNT,
    DEFAULT_OBJECTIVES,
    FILES,
    JOURNAL,
    OBJECTIVES,
    VERIFY_COUNT,
    OptimizeResult,
    check_objectives,
    optimize,
    setup,
)

FAMILY_FILES = (table.FAMILY_MD, "family.csv", "family.png", table.FAMILY_JSON)
#: A change smaller than this is no gain (our threshold: within what a different seed or a
#: larger budget moves a front's best; an engineer would not choose a flywheel for it) [%].
PAYS_PCT = 1.0
#: Objectives that need a start-up run, and the one that needs firing pulses.
STARTUP_OBJECTIVES = ("ready_s", "startup_s")


def objectives_for(name: str, wanted: Sequence[str], *, overrides: Sequence[str] = ()
                   ) -> tuple[str, ...]:
    """The objectives of ``wanted`` that preset ``name`` can compute (module docstring)."""
    p = resolve(name, overrides=overrides)
    no_start = bool(missing_for(p, "startup"))
    return tuple(o for o in wanted
                 if not (o in STARTUP_OBJECTIVES and no_start)
                 and not (o == "irregularity" and not p.engine.orders))


def check_presets(presets: Sequence[str]) -> tuple[str, ...]:
    """The presets, checked (ParamError naming an unknown, repeated or sizeless one)."""
    names = tuple(presets)
    if not names:
        raise ParamError("presets=(): give at least one")
    if len(set(names)) != len(names):
        raise ParamError(f"presets={','.join(names)!r}: one is given twice")
    for n in names:
        p = preset_params(n)  # ParamError for an unknown preset
        if not p.alternator.S_rated_kVA > 0:
            raise ParamError(f"presets: {n!r} has no alternator rating "
                             "(alternator.S_rated_kVA), so no set size")
    return names


def plan(presets: Sequence[str], objectives: Sequence[str], **setup_kw
         ) -> dict[str, tuple[str, ...]]:
    """Each preset's objectives, every set's input checked (ParamError) before any work.

    Args:
        presets: see :func:`check_presets`.
        objectives: the objectives wanted.
        **setup_kw: ``budget``, ``seed`` and the other arguments of :func:`~.study.setup`.
    """
    names = check_presets(presets)
    check_objectives(objectives)
    per = {}
    for n in names:
        per[n] = objectives_for(n, objectives, overrides=setup_kw.get("overrides", ()))
        if not per[n]:
            raise ParamError(f"objectives={','.join(objectives)!r}: preset {n!r} can compute "
                             "none of them")
        setup(n, objectives=per[n], **setup_kw)
    return per


def prepare_dir(out: str | Path, names: Sequence[str], *, resume: bool, overwrite: bool,
                dry_run: bool = False) -> bool:
    """A family study's directory policy (:func:`vif_mujoco.outputs.prepare_study_dir`)."""
    files = (*FAMILY_FILES, *(f"{n}/{f}" for n in names for f in FILES))
    return prepare_study_dir(out, what="family study", markers=FAMILY_FILES[::3],
                             files=files, dirs=names, resume=resume, overwrite=overwrite,
                             dry_run=dry_run)


def family_study(out: str | Path, *, presets: Sequence[str] = table.FAMILY,
                 objectives: Sequence[str] = DEFAULT_OBJECTIVES, budget: int, seed: int = 0,
                 overrides: Sequence[str] = (), grid=None,
                 pop_size: int = nsga.DEFAULT_POP_SIZE, backend: str = "compiled",
                 workers: int | None = None, executor=None, progress: bool = True,
                 verify_count: int = VERIFY_COUNT, baseline_count: int = BASELINE_COUNT,
                 resume: bool = False, overwrite: bool = False
                 ) -> list[table.FamilyRow]:
    """Optimise a VIF for each set of the family; write the table by set size into ``out``.

    Args:
        out: output directory (each set's optimisation in ``out/<preset>/``).
        presets: engine presets with an alternator (default the family, 31 kVA to 2 MVA).
        objectives: the objectives wanted (each set gets those it can compute).
        budget: evaluations per set (see :func:`~.study.optimize`).
        seed: the optimiser's seed, the same for every set.
        overrides: ``KEY=VALUE`` overrides on every run of every set.
        grid: explore's grid seeding each optimisation.
        pop_size: NSGA-II's population.
        backend: a study backend (as for :func:`~.study.optimize`).
        workers: parallel workers (default: all cores).
        executor: a ``concurrent.futures`` executor; default a process pool.
        progress: progress bars on stderr.
        verify_count: front designs per set re-run on MuJoCo.
        baseline_count: front designs per set spread by mass run against the plain
            flywheels, besides each objective's best.
        resume: finish the family study in ``out`` (each optimisation from its journal).
        overwrite: replace a family study in ``out`` (its files and its sets' files).

    Returns:
        The table's rows, smallest set first.

    Raises:
        ParamError: bad input (before any work). OutputError: ``out`` refused.
        Interrupted: on Ctrl-C or SIGTERM, keeping every finished set and run.
        VerificationError: a set's front designs disagree with MuJoCo: raised after every
            set ran and the table was written (those sets marked in it).
    """
    kw = {"budget": budget, "seed": seed, "overrides": overrides, "grid": grid,
          "pop_size": pop_size}
    per = plan(presets, objectives, **kw)
    names = tuple(per)
    out = as_path(out, "out", error=OutputError)
    resuming = prepare_dir(out, names, resume=resume, overwrite=overwrite)
    about = {"study": "family", "presets": list(names), "objectives": per, "budget": budget,
             "seed": seed, "pop_size": pop_size, "overrides": list(overrides)}
    # The record first: an interrupted family study is one to resume.
    write_text(out / table.FAMILY_JSON, json.dumps(about, indent=2) + "\n")
    results, failed = {}, {}
    run = {"engine": None, "objectives": None, "backend": backend, "workers": workers,
           "executor": executor, "progress": progress, "baseline_count": baseline_count, **kw}
    for n in names:
        sub = out / n
        run.update(engine=n, objectives=per[n])
        try:
            results[n] = optimize(sub, verify_count=verify_count, overwrite=overwrite,
                                  resume=resuming and (sub / JOURNAL).exists(), **run)
        except VerificationError as exc:
            # Its files are written (verify.json says where it disagrees): the other sets
            # still run, and the study fails once the table is written, naming it.
            failed[n] = str(exc)
            results[n] = optimize(sub, verify_count=0, resume=True, **run)  # all replayed
    keys = [k for k in OBJECTIVES if k != "mass_kg" and any(k in o for o in per.values())]
    rows = table.compare(names, {n: best_against_rim(r, keys) for n, r in results.items()})
    _write(out, rows, results, per, failed)
    if failed:
        raise VerificationError("; ".join(f"{n}: {m}" for n, m in failed.items())
                                + f" (the table is written, {out / table.FAMILY_MD}, with "
                                "these sets marked)")
    return rows


def best_against_rim(res: OptimizeResult, keys: Sequence[str]) -> tuple[dict, dict]:
    """Per objective of ``keys``, the compared front design best against the rim of its mass.

    Returns:
        ``(vif, rim)``: that design's value and its rim's (``<objective>_evaluation``: the
        design's evaluation), per objective; ``nan`` (``n/a`` in the table) for an objective
        the set does not optimise or no compared design has a finite change for.
    """
    gains = res.gains("rim_mass")
    front = {r["evaluation"]: r for r in res.front}
    rims = {b["evaluation"]: b for b in res.baselines if b["baseline"] == "rim_mass"}
    vif, rim = dict.fromkeys(keys, math.nan), dict.fromkeys(keys, math.nan)
    for k in keys:
        finite = [g for g in gains if k in res.objectives
                  and math.isfinite(g[f"gain_{k}_pct"])]
        if finite:
            e = min(finite, key=lambda g: (g[f"gain_{k}_pct"], g["evaluation"]))["evaluation"]
            vif[k], rim[k] = front[e][f"obj_{k}"], rims[e][f"obj_{k}"]
            rim[f"{k}_evaluation"] = e
    return vif, rim


def findings(rows: Sequence[table.FamilyRow]) -> list[str]:
    """Sentences computed from the table: per objective, where a VIF pays and by how much."""
    keys = list(dict.fromkeys(k for r in rows for k in r.change_pct))
    gains = sum(1 for r in rows for v in r.change_pct.values() if v <= -PAYS_PCT)
    cells = sum(1 for r in rows for v in r.change_pct.values() if math.isfinite(v))
    out = [f"- In all: {gains} of the {cells} set-and-objective cells with a number are a gain "
           f"of {PAYS_PCT:g} % or more."]
    for k in keys:
        have = [r for r in rows if math.isfinite(r.change_pct.get(k, math.nan))]
        pays = [r for r in have if r.change_pct[k] <= -PAYS_PCT]
        if not have:
            out.append(f"- `{k}`: no set has a number.")
        elif not pays:
            lo, hi = (f(r.change_pct[k] for r in have) for f in (min, max))
            out.append(f"- `{k}`: the VIF does not pay on {_sets(len(have))} (changes from "
                       f"{lo:+.1f} to {hi:+.1f} %).")
        else:
            best = min(pays, key=lambda r: r.change_pct[k])
            where = ", ".join(f"{r.kva:g}" for r in pays)
            share = (_sets(1) if len(have) == 1 else
                     f"{len(pays)} of the {len(have)} sets")
            out.append(f"- `{k}`: the VIF pays on {share} ({where} kVA); most at "
                       f"{best.kva:g} kVA (`{best.name}`), {best.change_pct[k]:+.1f} %.")
    return out


def _sets(n: int) -> str:
    return "the one set" if n == 1 else f"the {n} sets"


def markdown(rows: Sequence[table.FamilyRow], per: Mapping[str, Sequence[str]],
             about: Mapping, failed: Mapping[str, str] | None = None) -> str:
    """``family.md``: the table, the findings, and what each set was optimised for.

    ``failed``: per set whose front designs disagreed with MuJoCo, the check's message.
    """
    objs = "; ".join(f"`{n}`: {', '.join(o)}" for n, o in per.items())
    checks = [f"**Not verified**: `{n}`'s MuJoCo check failed ({m}); its row is the compiled "
              "backend's only." for n, m in (failed or {}).items()]
    return "\n".join([
        table.HEADING, "",
        f"Each set's VIF optimised by `vif-mujoco family` (NSGA-II, budget {about['budget']} "
        f"evaluations per set, seed {about['seed']}); the design compared is, per objective, "
        f"the front design (of up to {about['baseline_count']}: spread by mass, and the best "
        "on each objective) that gains most on the plain steel rim of its mass (VIF and "
        "hub).", "",
        table.markdown_table(rows),
        f"Where a VIF pays (a gain of at least {PAYS_PCT:g} %):", "", *findings(rows), "",
        f"Objectives optimised per set (n/a: the set cannot compute it, no starter or no "
        f"firing pulses, or no compared design had a number): {objs}. The mass is optimised "
        "but not tabulated: against the rim of the same mass its change is zero.", "",
        *[x + "\n" for x in checks]])


def _write(out: Path, rows, results: Mapping[str, OptimizeResult], per, failed) -> None:
    from .plots import family_figure

    about = json.loads((out / table.FAMILY_JSON).read_text(encoding="utf-8"))
    about["baseline_count"] = max((len({b["evaluation"] for b in r.baselines})
                                   for r in results.values()), default=0)
    keys = list(rows[0].change_pct) if rows else []
    csv_rows = []
    for r in rows:
        row = {"set": r.name, "kva": r.kva, "objectives": " ".join(per[r.name])}
        for k in keys:
            row.update({f"vif_{k}": r.vif.get(k, math.nan), f"rim_{k}": r.rim.get(k, math.nan),
                        f"change_{k}_pct": r.change_pct.get(k, math.nan),
                        f"evaluation_{k}": r.rim.get(f"{k}_evaluation", "")})
        csv_rows.append(row)
    with Staging(out) as stg:
        stg.write_text("family.csv", rows_csv(csv_rows))
        family_figure(rows, keys).savefig(stg.path("family.png"), format="png")
        stg.write_text(table.FAMILY_MD, markdown(rows, per, about, failed))
