"""The worker pool: a dead worker costs only its task, and no worker outlives its parent."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from vif_mujoco.runs.parallel import WorkerPool

#: How long a worker may take to notice its parent died and exit [s].
ORPHAN_EXIT_S = 5.0


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _run_all(pool: WorkerPool) -> dict[int, tuple[str, object]]:
    ends = {}
    while pool.pending:
        end = pool.next_end()
        ends[end.task_id] = (end.status, end.value)
    return ends


def test_a_task_that_kills_its_worker_is_lost_alone_and_the_pool_goes_on():
    with WorkerPool(2) as pool:
        ok1 = pool.submit(divmod, 7, 2)
        dead = pool.submit(os._exit, 3)
        ok2 = [pool.submit(pow, 2, k) for k in range(6)]
        ends = _run_all(pool)
        assert ends[ok1] == ("done", (3, 1))
        assert [ends[t] for t in ok2] == [("done", 2**k) for k in range(6)]
        status, why = ends[dead]
        assert status == "lost" and "exit status 3" in why
        assert pool.lost_workers == 1
        # The pool goes on: a new worker is started when one is needed.
        t1, t2 = pool.submit(time.sleep, 0.2), pool.submit(abs, -5)
        assert _run_all(pool) == {t1: ("done", None), t2: ("done", 5)}
        assert len(pool.pids()) == 2 and all(_alive(p) for p in pool.pids())


def test_a_task_that_raises_is_reported_failed_with_its_message():
    with WorkerPool(1) as pool:
        t = pool.submit(int, "abc")
        ends = _run_all(pool)
    assert ends[t][0] == "failed" and "invalid literal" in ends[t][1]


def test_terminate_ends_busy_workers_at_once():
    pool = WorkerPool(2)
    pool.submit(time.sleep, 60)
    pool.submit(time.sleep, 60)
    pids = pool.pids()
    assert len(pids) == 2
    start = time.monotonic()
    pool.terminate()
    assert time.monotonic() - start < 2 * WorkerPool.TERMINATE_TIMEOUT_S
    assert not any(_alive(p) for p in pids)


def test_an_exception_in_the_with_block_terminates_the_workers():
    with pytest.raises(KeyboardInterrupt), WorkerPool(1) as pool:
        pool.submit(time.sleep, 60)
        pids = pool.pids()
        raise KeyboardInterrupt
    assert not any(_alive(p) for p in pids)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs Linux /proc")
def test_workers_exit_when_their_parent_is_killed(tmp_path):
    # A parent killed with SIGKILL cleans nothing up; its busy worker must still go.
    script = textwrap.dedent("""
        import os, signal, sys, time
        from vif_mujoco.runs.parallel import WorkerPool
        pool = WorkerPool(1)
        pool.submit(time.sleep, 120)
        print(pool.pids()[0], flush=True)
        time.sleep(0.5)
        os.kill(os.getpid(), signal.SIGKILL)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            cwd=tmp_path)
    worker = int(proc.stdout.readline())
    proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    deadline = time.monotonic() + ORPHAN_EXIT_S
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(worker)


def test_a_worker_forked_after_the_preload_runs_the_compiled_kernel(tmp_path):
    # The forkserver imports parallel.PRELOAD and this package's preload, then forks every
    # worker: what they load must leave the process safe to fork (no thread started, numba's
    # included), and the child must run the kernel.
    script = textwrap.dedent("""
        import importlib, json, os, threading
        import vif_mujoco
        os.environ["VIF_MUJOCO_FORKSERVER"] = json.dumps({
            "package": os.path.realpath(vif_mujoco.__file__), "environment": {}})
        importlib.import_module("vif_mujoco.runs.preload")  # as the forkserver: first of ours
        from vif_mujoco.runs.parallel import PRELOAD
        for name in PRELOAD[1:]:
            importlib.import_module(name)
        import sys
        assert "vif_mujoco.backends.compiled" in sys.modules  # the preload did its work
        assert threading.active_count() == 1
        pid = os.fork()
        if pid == 0:
            from vif_mujoco import Params
            from vif_mujoco.backends import compiled
            p = Params().replace(**{"sim.duration": 0.2})
            res = compiled.run_compiled([p], flywheel="vif", threads=1)[0]
            os._exit(0 if res.time_s[-1] == 0.2 else 3)
        _, status = os.waitpid(pid, 0)
        raise SystemExit(os.waitstatus_to_exitcode(status))
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr


def test_the_package_preload_forgets_another_copy_of_the_package_and_restores_the_environment(
        tmp_path):
    # The forkserver's path might find another copy than the caller's: the preload must then
    # leave nothing of it for the workers (and say so with an ImportError, which the
    # forkserver ignores), and give the caller's environment back either way.
    script = textwrap.dedent("""
        import json, os, sys
        os.environ["VIF_MUJOCO_FORKSERVER"] = json.dumps({
            "package": "/elsewhere/vif_mujoco/__init__.py",
            "environment": {"PYTHONSAFEPATH": None, "VIF_TEST_RESTORED": "yes"}})
        os.environ["PYTHONSAFEPATH"] = "1"
        try:
            import vif_mujoco.runs.preload
        except ImportError as exc:
            print("ImportError", "/elsewhere" in str(exc))
        print([m for m in sys.modules if m.startswith("vif_mujoco")],
              "VIF_MUJOCO_FORKSERVER" in os.environ, "PYTHONSAFEPATH" in os.environ,
              os.environ.get("VIF_TEST_RESTORED"))
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.stdout.split("\n")[:2] == ["ImportError True", "[] False False yes"], proc.stderr


def test_importing_the_package_preload_elsewhere_does_nothing(tmp_path):
    script = textwrap.dedent("""
        import os, sys
        before = dict(os.environ)
        import vif_mujoco.runs.preload
        print(dict(os.environ) == before, "vif_mujoco.backends.compiled" in sys.modules)
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert proc.stdout.split() == ["True", "False"], proc.stderr


def test_workers_run_the_callers_package_not_one_in_the_working_directory(tmp_path):
    # Python 3.11's forkserver imports its preload with its own path, on which the working
    # directory comes first: a package of the same name there (a checkout beside an
    # installed copy) must not become the workers'.
    fake = tmp_path / "vif_mujoco" / "backends"
    fake.mkdir(parents=True)
    (tmp_path / "vif_mujoco" / "__init__.py").write_text("")
    (fake / "__init__.py").write_text("")
    (fake / "mjcf.py").write_text("def model_path():\n    return 'the fake'\n")
    script = textwrap.dedent("""
        import sys
        sys.path[:] = [p for p in sys.path if p not in ("", ".")]  # the caller's own package
        from vif_mujoco.backends import mjcf
        from vif_mujoco.runs.parallel import WorkerPool
        with WorkerPool(1) as pool:
            pool.submit(mjcf.model_path)
            end = pool.next_end()
        print(end.status, end.value, mjcf.model_path())
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    status, worker, caller = proc.stdout.split()
    assert status == "done" and worker == caller and worker.endswith("vif_engine.xml")


def test_pools_start_their_workers_from_a_forkserver_that_preloads():
    from vif_mujoco.runs import parallel

    ctx = parallel.mp_context()
    if ctx.get_start_method() != "forkserver":
        pytest.skip("no forkserver on this platform")
    from multiprocessing import forkserver

    # This package's preload only while a start of ours is under way (see start_forkserver).
    assert list(parallel.PRELOAD) == forkserver._forkserver._preload_modules


def test_workers_start_with_the_package_loaded_and_the_callers_environment():
    import os

    from vif_mujoco.runs import parallel

    if parallel.mp_context().get_start_method() != "forkserver":
        pytest.skip("no forkserver on this platform")
    parallel.stop_forkserver()  # a forkserver of this test's own start
    with parallel.WorkerPool(1) as pool:
        pool.submit(_loaded_and_environment)
        end = pool.next_end()
    assert end.status == "done", end.value
    loaded, environment = end.value
    assert loaded == {"vif_mujoco.runs.runner": True, "vif_mujoco.backends.compiled": True}
    assert environment == {k: os.environ.get(k) for k in _started_with()}


def _started_with() -> tuple[str, ...]:
    """What the forkserver is started with (and restores for its workers)."""
    from vif_mujoco.runs import preload

    return (*preload.PATH_VARIABLES, preload.PRELOAD_ENV)


def _loaded_and_environment():
    """In a worker: which modules the forkserver had loaded, and the worker's environment."""
    import os

    names = ("vif_mujoco.runs.runner", "vif_mujoco.backends.compiled")
    return {n: n in sys.modules for n in names}, {k: os.environ.get(k) for k in _started_with()}


def test_meanwhile_gives_the_value_or_raises_the_error_in_the_caller():
    from vif_mujoco.runs.parallel import Meanwhile

    assert Meanwhile(lambda: 42).result() == 42
    with pytest.raises(ZeroDivisionError):
        Meanwhile(lambda: 1 / 0).result()


def test_a_stoppable_meanwhile_ends_at_its_next_step_when_its_block_is_left():
    # A study that stops waits for its own thread's step at hand, not for all of its work.
    import threading

    from vif_mujoco.runs.parallel import Meanwhile

    steps, started = [], threading.Event()

    def work(stop):
        for i in range(100):
            if stop.is_set():
                return "stopped"
            steps.append(i)
            started.set()
            time.sleep(0.05)
        return "all done"

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt), Meanwhile(work, stoppable=True):
        started.wait(5)
        raise KeyboardInterrupt
    assert time.perf_counter() - t0 < 2.0 and 1 <= len(steps) < 100
    assert Meanwhile(work, stoppable=True).result() == "all done"


def test_a_thread_at_work_on_a_terminated_pool_stops_and_starts_no_worker():
    # The report checks its designs in a thread while it draws; a stop terminates the pool
    # under it. The thread's wait must end, and it must not start workers to run a task again.
    from vif_mujoco.runs.parallel import Meanwhile

    pool = WorkerPool(1)
    pool.submit(time.sleep, 60)

    def drain():
        while True:
            end = pool.next_end()
            if end.status == "lost":  # as run_jobs runs a lost task again
                pool.submit(time.sleep, 60)

    work = Meanwhile(drain)
    time.sleep(0.5)
    pool.terminate()
    with pytest.raises(RuntimeError, match="closed"):
        work.result()
    assert pool.pids() == []
