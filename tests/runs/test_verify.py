"""Which designs a compiled study verifies on MuJoCo, and how two runs are compared."""


from vif_mujoco.runs import verify
from vif_mujoco.runs.runner import Job, Outcome


def _study(metrics: list[dict], statuses: list[str] | None = None):
    statuses = statuses or ["ok"] * len(metrics)
    jobs = [Job(i, "vif", {}) for i in range(len(metrics))]
    outs = [Outcome(i, s, metrics=m) for i, (m, s) in enumerate(zip(metrics, statuses,
                                                                     strict=True))]
    return jobs, outs


def test_pick_spreads_over_the_study_and_adds_the_extremes():
    jobs, outs = _study([{"dev_max_pct": float(v), "r1_min_m": 0.1} for v in range(10)]
                        + [{"dev_max_pct": 1.0, "r1_min_m": 0.05}])
    got = {j.index: why for j, why in verify.pick(jobs, outs, 2)}
    assert got[0] == "spread" and got[10] == "spread"
    assert got[9] == "max dev_max_pct"
    assert 10 in got  # the smallest r1_min_m, already there as a spread design
    assert len(got) == 3


def test_pick_skips_failed_and_chattering_runs():
    chatter = verify.CHATTER_IMPACTS + 1
    jobs, outs = _study([{"dev_max_pct": 99.0, "stop_impacts": float(chatter)},
                         {"dev_max_pct": 98.0},
                         {"dev_max_pct": 1.0, "stop_impacts": float(verify.CHATTER_IMPACTS)},
                         {"dev_max_pct": 5.0}],
                        ["ok", "unstable", "ok", "ok"])
    got = {j.index for j, _ in verify.pick(jobs, outs, 4)}
    assert got == {2, 3}


def test_pick_of_nothing_is_nothing():
    jobs, outs = _study([{"dev_max_pct": 1.0}])
    assert verify.pick(jobs, outs, 0) == []


def test_the_guess_is_what_pick_spreads_when_every_run_succeeds():
    for n, count in ((1, 2), (7, 2), (11, 3), (40, 4)):
        jobs, outs = _study([{"dev_max_pct": 1.0, "r1_min_m": 0.1}] * n)
        spread = [j for j, why in verify.pick(jobs, outs, count) if why == "spread"]
        assert verify.guess(jobs, count) == spread
    assert verify.guess(jobs, 0) == []


def test_a_design_already_run_on_mujoco_is_compared_with_that_run():
    from vif_mujoco import Params
    from vif_mujoco.model.params import to_dict
    from vif_mujoco.runs.runner import run_chunk

    job = Job(0, "vif", to_dict(Params().replace(**{"sim.duration": 3.5})))
    (compiled,) = run_chunk([job], "compiled", with_metrics=False)
    # Handed the compiled run itself as the "MuJoCo" run, the check finds no difference at
    # all: it compared with what it was given instead of running MuJoCo (which differs by
    # round-off and more once the load steps at 3 s).
    (check,) = verify.verify([(job, "spread")], workers=1, reference={0: compiled})
    assert check.status == "ok" and check.omega_max_diff_rad_s == 0.0
    (fresh,) = verify.verify([(job, "spread")], workers=1)
    assert fresh.status == "ok" and fresh.omega_max_diff_rad_s > 0.0


def test_early_reference_runs_the_guessed_and_the_also_designs_once_each(monkeypatch):
    jobs, _ = _study([{"dev_max_pct": 1.0}] * 5)
    ran = []

    def record(chosen, stop, into):
        ran.extend(j.index for j in chosen)
        into.update({j.index: Outcome(j.index, "ok") for j in chosen})
        return into

    monkeypatch.setattr(verify, "reference_runs", record)
    with verify.early_reference(jobs, backend="compiled", count=2, pool=object(),
                                also=[jobs[4], jobs[2]]) as reference:
        reference.end()
        assert set(reference()) == {0, 2, 4}
    assert ran == [4, 2, 0]  # those verified whatever the outcomes first


def test_the_check_takes_the_early_runs_done_and_starts_no_more(monkeypatch):
    # A head start, never a wait: the check takes what is done; no further early run starts.
    import threading
    import time

    jobs, _ = _study([{"dev_max_pct": 1.0}] * 3)
    release, ran = threading.Event(), []

    def run_jobs(chosen, **_kw):
        ran.append(chosen[0].index)
        if chosen[0].index == 1:
            release.wait(10)
        return [Outcome(chosen[0].index, "ok")]

    monkeypatch.setattr(verify, "run_jobs", run_jobs)
    with verify.EarlyReference(jobs) as early:
        deadline = time.monotonic() + 10
        while len(ran) < 2 and time.monotonic() < deadline:  # run 0 done, run 1 under way
            time.sleep(0.01)
        assert set(early()) == {0}
        release.set()
    assert ran == [0, 1]
    assert verify.EarlyReference(())() is None


def test_reference_runs_leave_out_those_not_started_once_told_to_stop():
    import threading

    stop = threading.Event()
    stop.set()
    jobs, _ = _study([{"dev_max_pct": 1.0}] * 3)
    assert verify.reference_runs(jobs, stop) == {}


def test_the_early_reference_is_only_a_head_start(monkeypatch):
    jobs, _ = _study([{"dev_max_pct": 1.0}] * 5)
    assert verify.early_reference(jobs, backend="compiled", count=2, pool=None)() is None
    assert verify.early_reference(jobs, backend="mujoco", count=2, pool=object())() is None

    def broken(*args):
        raise OSError("no MuJoCo here")

    monkeypatch.setattr(verify, "reference_runs", broken)
    # A failure there is not the study's: the check runs its designs itself.
    assert verify.early_reference(jobs, backend="compiled", count=2, pool=object())() is None
