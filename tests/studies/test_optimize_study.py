"""The design optimisation: NSGA-II's plumbing on ZDT1's known front, and small optimisations of
genset-44kw (a tiny seed grid, four designs a generation, 11 s scenarios): the front feasible,
non-dominated and no worse than the seeds, the same for a seed on one or two workers, and an
interrupted or shorter optimisation resumed to the uninterrupted front."""

import csv
import json
import math
import signal

import numpy as np
import pytest

from vif_mujoco.errors import Interrupted, ParamError
from vif_mujoco.studies import design
from vif_mujoco.studies.optimize import nsga, study

# ZDT1 (10 variables) after 80 generations of 30: NSGA-II's front is within 0.03 of the true
# front f2 = 1 - sqrt(f1) on average (inverted generational distance; converged runs reach
# ~0.005) and no point is further than 0.1; the front spans f1 from near 0 to near 1.
ZDT1_IGD, ZDT1_GD_MAX, ZDT1_SPAN = 0.03, 0.1, (0.01, 0.95)

GRID = design.DesignGrid(lift_off=(0.0, 0.6), full_out=(1.3,), rho_s=(2700.0,))
# Two seeds and four random designs, then two generations of four.
KW = {"grid": GRID, "pop_size": 4, "budget": 14, "seed": 3, "overrides": ["sim.duration=11"],
      "progress": False, "verify_count": 1, "baseline_count": 2}


def test_the_plumbing_recovers_zdt1s_known_front():
    from pymoo.problems import get_problem

    prob = get_problem("zdt1", n_var=10)
    seen = []

    def evaluate(gen, X):
        F = prob.evaluate(X, return_values_of=["F"])
        seen.append(F)
        return nsga.Batch(F, np.zeros((len(X), 0)))

    init = nsga.initial_population(np.zeros((0, 10)), prob.xl, prob.xu, 30, 1)
    nsga.run(evaluate, lower=prob.xl, upper=prob.xu, n_obj=2, n_constr=0, initial=init,
             pop_size=30, n_gen=80, seed=1)
    F = np.vstack(seen)
    assert len(F) == 30 * 80
    front = F[design.pareto_mask(F)]
    true = prob.pareto_front()
    dist = np.linalg.norm(front[:, None, :] - true[None], axis=2)
    assert dist.min(axis=1).max() < ZDT1_GD_MAX
    assert dist.min(axis=0).mean() < ZDT1_IGD
    assert front[:, 0].min() < ZDT1_SPAN[0] and front[:, 0].max() > ZDT1_SPAN[1]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("opt") / "ref"
    return out, study.optimize(out, workers=1, **KW)


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_the_front_is_feasible_non_dominated_and_no_worse_than_the_seeds(reference):
    out, res = reference
    st = study.setup("genset-44kw", **{k: KW[k] for k in ("grid", "pop_size", "budget",
                                                             "seed", "overrides")},
                     objectives=study.DEFAULT_OBJECTIVES)
    assert len(res.history) == 14 and res.front
    assert all(r["feasible"] for r in res.front)
    F = study._F(st, res.history)
    feasible = np.array([r["feasible"] for r in res.history])
    for r in res.front:
        f = F[r["evaluation"]]
        dominated = np.all(F[feasible] <= f, axis=1) & np.any(F[feasible] < f, axis=1)
        assert not dominated.any()
    # Every feasible design off the front is dominated by one on it.
    on = np.array([r["front"] for r in res.history])
    for i in np.flatnonzero(feasible & ~on):
        assert (np.all(F[on] <= F[i], axis=1) & np.any(F[on] < F[i], axis=1)).any()
    # The seeds are explore's grid; the best of every objective is at least theirs.
    seeds = [r for r in res.history[:len(st.seeds)] if r["feasible"]]
    assert seeds, "no feasible seed: the comparison with the grid says nothing"
    for k in study.DEFAULT_OBJECTIVES:
        best = res.best(k)[f"obj_{k}"]
        assert best <= min(r[f"obj_{k}"] for r in seeds)
    # The files: front.csv the front rows, its objectives obj_*, verify.json the sweep's.
    rows = _rows(out / "front.csv")
    assert [int(r["evaluation"]) for r in rows] == [r["evaluation"] for r in res.front]
    assert {f"obj_{k}" for k in study.DEFAULT_OBJECTIVES} <= set(rows[0])
    assert all(r["feasible"] == "True" for r in rows)
    assert len(_rows(out / "history.csv")) == 14
    checks = json.loads((out / "verify.json").read_text())
    assert checks["passed"] and checks["designs"]
    assert (out / "front.png").stat().st_size > 0
    bases = {r["baseline"] for r in _rows(out / "baselines.csv")}
    assert bases == set(study.BASELINES)


def test_the_best_front_design_on_each_objective_is_compared_with_the_baselines(reference):
    _, res = reference
    compared = {b["evaluation"] for b in res.baselines}
    front = {r["evaluation"]: r for r in res.front}
    for k in study.DEFAULT_OBJECTIVES:
        if k != "mass_kg":
            # The best value found on k is among the compared (recoveries tie often: they are
            # whole record periods, and a tied design off the front may come first).
            assert min(front[e][f"obj_{k}"] for e in compared) == res.best(k)[f"obj_{k}"], k
    # ... besides at most KW's baseline_count spread by mass (lightest and heaviest in).
    by_mass = sorted(res.front, key=lambda r: (r["mass_kg"], r["evaluation"]))
    assert {by_mass[0]["evaluation"], by_mass[-1]["evaluation"]} <= compared
    assert len(compared) <= KW["baseline_count"] + len(study.DEFAULT_OBJECTIVES) - 1


def test_the_gains_over_a_baseline_are_the_front_designs_changes_against_it(reference):
    _, res = reference
    gains = res.gains("rim_mass")
    assert gains
    for g in gains:
        d = next(r for r in res.front if r["evaluation"] == g["evaluation"])
        b = next(r for r in res.baselines if r["evaluation"] == g["evaluation"]
                 and r["baseline"] == "rim_mass")
        v, ref = d["obj_dip_pct"], b["obj_dip_pct"]
        assert g["gain_dip_pct_pct"] == pytest.approx(100 * (v - ref) / abs(ref), rel=1e-12)
        assert g["gain_mass_kg_pct"] == 0.0  # the rim of the same mass


def test_a_seed_gives_the_same_front_on_one_and_two_workers(reference, tmp_path):
    out, _ = reference
    study.optimize(tmp_path, workers=2, **KW)
    for name in ("front.csv", "history.csv", "baselines.csv"):
        assert (tmp_path / name).read_text() == (out / name).read_text()


def test_an_interrupted_optimisation_resumes_to_the_uninterrupted_front(reference, tmp_path,
                                                                        monkeypatch):
    out, _ = reference
    real = study.run_jobs
    calls = []

    def stopping(jobs, **kw):  # the second generation: half its runs, then Ctrl-C
        calls.append(len(jobs))
        if len(calls) == 2:
            real(jobs[:len(jobs) // 2], **kw)
            raise Interrupted(signal.SIGINT)
        return real(jobs, **kw)

    monkeypatch.setattr(study, "run_jobs", stopping)
    with pytest.raises(Interrupted) as stop:
        study.optimize(tmp_path, workers=1, **KW)
    assert stop.value.resumable
    assert not (tmp_path / "front.csv").exists()
    monkeypatch.setattr(study, "run_jobs", real)
    study.optimize(tmp_path, workers=1, resume=True, **KW)
    for name in ("front.csv", "history.csv"):
        assert (tmp_path / name).read_text() == (out / name).read_text()


def test_a_shorter_optimisation_resumed_with_a_larger_budget_is_the_longer_one(reference,
                                                                               tmp_path):
    out, _ = reference
    study.optimize(tmp_path, workers=1, **{**KW, "budget": 10})
    assert len(_rows(tmp_path / "history.csv")) == 10
    study.optimize(tmp_path, workers=1, resume=True, **KW)
    for name in ("front.csv", "history.csv"):
        assert (tmp_path / name).read_text() == (out / name).read_text()


def test_each_setup_runs_its_own_scenarios_after_others_are_gone():
    # Setups made and dropped one after the other (the objects' ids may be reused): each
    # design's runs take their own setup's parameters.
    import gc

    for duration in (11.0, 12.0, 11.0, 13.0):
        st = study.setup("genset-44kw", objectives=study.DEFAULT_OBJECTIVES, budget=14,
                         seed=3, grid=GRID, pop_size=4, overrides=[f"sim.duration={duration}"])
        jobs = study._jobs(st, 0, st.space.values(st.seeds[0]))
        assert {j.params().sim.duration for j in jobs} == {duration}
        del st, jobs
        gc.collect()


@pytest.mark.parametrize("kw, match", [
    ({"budget": 5}, "budget=5: below the initial population"),
    ({"objectives": ("dip_pct", "bogus")}, "unknown objective"),
    ({"objectives": ()}, "give at least one"),
    ({"seed": -1}, "seed=-1"),
    ({"housing": "9"}, "not an SAE J617 size"),
    ({"engine": "paper"}, "cannot run the optimisation's"),
])
def test_bad_input_is_refused_before_any_work(kw, match, tmp_path):
    with pytest.raises(ParamError, match=match):
        study.optimize(tmp_path / "o", **{**KW, **kw})
    assert not (tmp_path / "o").exists()


def test_a_recovery_that_never_comes_is_capped_for_the_optimiser():
    F = nsga.cap(np.array([[math.inf, 1.0], [1.5, math.nan], [3.0, 0.0]]),
                 np.array([2.0, math.inf]))
    assert F[0, 0] == 2.0 and F[1, 0] == 1.5 and F[2, 0] == 2.0 and math.isnan(F[1, 1])
