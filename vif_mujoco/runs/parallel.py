"""Where many simulations run: a process pool on this machine, or a Dask cluster.

:class:`WorkerPool` is the package's own process pool (rather than ``ProcessPoolExecutor``),
because a study must survive what that pool does not:

- **a worker that dies** (``kill -9``, the out-of-memory killer) costs only the task it was
  running: the task is reported lost by name, a new worker takes the dead one's place, and the
  other workers' tasks carry on (``ProcessPoolExecutor`` breaks as a whole, failing every
  pending task);
- **Ctrl-C and SIGTERM**: workers ignore SIGINT (Ctrl-C reaches the whole process group; the
  parent decides what happens), and :meth:`WorkerPool.terminate` ends them at once, so a
  stopped study leaves no process behind; :func:`stop_forkserver` ends the forkserver too;
- **a parent that dies** without cleaning up (``kill -9``): each worker watches a pipe whose
  other end only the parent holds, and exits when it closes, instead of finishing its task
  for nobody (and keeping the forkserver alive through the pipe it inherited).
"""

from __future__ import annotations

import collections
import concurrent.futures
import contextlib
import functools
import multiprocessing
import multiprocessing.connection
import os
import re
import signal
import sys
import threading
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import ClusterError, ParamError, VifError

#: ``--executor`` choices.
EXECUTORS = ("process", "dask")
#: Most worker processes (``--workers``): each holds a MuJoCo model and an interpreter
#: (~150 MB), and a local Dask cluster starts them all at once.
MAX_WORKERS = 256


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


#: What the forkserver imports before it forks workers: the parent's main module (Python's
#: default) and the third-party modules every worker loads (numba's array module imports
#: scipy's BLAS when it loads a kernel). About 0.7 s of imports done once: a worker then
#: loads the kernel in about 0.4 s instead of 1.2 s (0.03 s once :mod:`.preload` has set numba
#: up). Nothing here starts a thread of Python's.
PRELOAD = ("__main__", "numpy", "scipy.linalg", "numba", "numba.np.arraymath", "mujoco")
#: One forkserver start at a time (each changes this process's environment for a moment).
_FORKSERVER_START = threading.Lock()


def mp_context() -> multiprocessing.context.BaseContext:
    """The start method of worker processes: forkserver where available.

    Not fork: the caller may hold threads (an EGL renderer's, a Dask client's) that a forked
    child would inherit half-locked. The forkserver itself holds none: it imports
    :data:`PRELOAD` once (and :mod:`.preload`, started by :func:`start_forkserver`),
    and each worker forked from it starts with those loaded.
    """
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context(None)
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(list(PRELOAD))
    return ctx


def start_forkserver() -> None:
    """Start the workers' forkserver now, if it is the start method and not running yet.

    It imports :data:`PRELOAD` and :mod:`.preload` in the background while this
    process goes on (reading its input, building a study's runs), so that the pool's workers
    are ready sooner. Python's forkserver (3.11 to 3.13) imports them on a path of its own, on
    which the working directory comes first, not on the caller's: a checkout there would
    shadow the installed package the caller runs. So it starts without the working directory
    and with the folder of the caller's copy first on its path (``PYTHONSAFEPATH``,
    ``PYTHONPATH``); once started, it restores the caller's environment for its workers.
    """
    if mp_context().get_start_method() != "forkserver":
        return
    from multiprocessing import forkserver

    from . import preload  # here, not at the top: the forkserver imports it first

    with _FORKSERVER_START, preload.environment():
        # This package only in a start of ours: a forkserver started otherwise (on a first
        # Process.start) would import it on the path that puts the working directory first.
        forkserver.set_forkserver_preload([*PRELOAD, preload.__name__])
        try:
            forkserver.ensure_running()
        finally:
            forkserver.set_forkserver_preload(list(PRELOAD))


def stop_forkserver() -> None:
    """End this process's multiprocessing forkserver, if one runs (a new one starts on demand).

    Called after an interruption, so that nothing of the stopped study outlives it.
    """
    # The submodule is imported where a pool started a process; not before (nothing to stop).
    module = sys.modules.get("multiprocessing.forkserver")
    fs = getattr(module, "_forkserver", None)
    pid = getattr(fs, "_forkserver_pid", None)
    if pid is None:
        return
    with contextlib.suppress(OSError):
        # A signal, not only closing our end of its "alive" pipe: a stray process that
        # inherited that pipe would keep it waiting.
        os.kill(pid, signal.SIGTERM)
    try:
        fs._stop()  # closes our end, reaps it, and resets the module's state for a new one
    except Exception:  # noqa: BLE001 - a private API: at least reap the process
        with contextlib.suppress(OSError):
            os.waitpid(pid, 0)


def _watch_parent(lifeline) -> None:
    """Exit this worker as soon as the parent's end of ``lifeline`` closes (the parent died)."""
    with contextlib.suppress(Exception):
        lifeline.poll(None)  # the parent never writes: this returns only at EOF
    os._exit(1)


def _worker_main(conn, lifeline) -> None:
    """A worker's loop: receive ``(task_id, fn, args)``, send back ``(task_id, ok, value)``."""
    # Ctrl-C goes to the whole process group; the parent stops the workers itself.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from .preload import restore_environment

    restore_environment()  # where the forkserver did not (it failed to preload)
    # Not "fork" (the default here) nor "forkserver": for either numba takes a multiprocessing
    # lock, a semaphore the resource tracker reports as leaked when the parent terminates this
    # worker. A worker starts no process of its own.
    with contextlib.suppress(Exception):
        multiprocessing.set_start_method("spawn", force=True)
    threading.Thread(target=_watch_parent, args=(lifeline,), daemon=True).start()
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        task_id, fn, args = msg
        try:
            reply = (task_id, True, fn(*args))
        except VifError as exc:  # the project's own: sent back as it is, to be raised there
            reply = (task_id, False, exc)
        except BaseException as exc:  # noqa: BLE001 - reported to the parent as the task's
            reply = (task_id, False, traceback.format_exception_only(type(exc), exc)[-1].strip())
        try:
            conn.send(reply)
        except Exception as exc:  # noqa: BLE001 - e.g. a result that cannot be pickled
            conn.send((task_id, False, f"result could not be sent back: {exc!r}"))


def _exit_reason(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


@dataclass
class _Worker:
    process: Any
    conn: Any
    lifeline: Any
    task: int | None = None


@dataclass(frozen=True)
class TaskEnd:
    """How a task of a :class:`WorkerPool` ended.

    Attributes:
        task_id: what :meth:`WorkerPool.submit` returned.
        status: ``"done"`` (``value`` is the function's return value), ``"failed"`` (the
            function raised; ``value`` is the exception if it is a
            :class:`~vif_mujoco.errors.VifError`, else its last traceback line) or ``"lost"``
            (the worker process died; ``value`` says how).
        value: see ``status``.
    """

    task_id: int
    status: str
    value: Any


class WorkerPool:
    """Worker processes, each running one task at a time; a dead worker is replaced.

    ``submit`` queues a task, ``next_end`` blocks until one ends and says how. Use as a
    context manager: a normal exit lets idle workers finish, an exception (or Ctrl-C)
    :meth:`terminate` s them.

    Args:
        workers: the number of worker processes (started as tasks need them).
    """

    #: Seconds a terminated worker is given to exit before it is killed.
    TERMINATE_TIMEOUT_S = 1.0

    def __init__(self, workers: int):
        self.size = max(1, int(workers))
        self._ctx = mp_context()
        self._workers: list[_Worker] = []
        self._queue: collections.deque[tuple[int, Callable, tuple]] = collections.deque()
        self._running: dict[int, _Worker] = {}
        self._next_id = 0
        self.lost_workers = 0
        self._closed = False

    def _spawn(self) -> _Worker:
        start_forkserver()  # ours, if no forkserver runs yet (a no-op for another start method)
        conn, child = self._ctx.Pipe(duplex=True)
        lifeline_r, lifeline_w = self._ctx.Pipe(duplex=False)
        proc = self._ctx.Process(target=_worker_main, args=(child, lifeline_r), daemon=True,
                                 name="vif-mujoco worker")
        proc.start()
        child.close()
        lifeline_r.close()
        w = _Worker(proc, conn, lifeline_w)
        self._workers.append(w)
        return w

    def pids(self) -> list[int]:
        """Process ids of the live workers."""
        return [w.process.pid for w in self._workers if w.process.pid is not None]

    def submit(self, fn: Callable, *args) -> int:
        """Queue ``fn(*args)`` (both picklable); return the task's id.

        Raises:
            RuntimeError: once the pool is closed or terminated (a thread still at work on
                it, say, when the study stops).
        """
        if self._closed:
            raise RuntimeError("the worker pool is closed")
        task_id = self._next_id
        self._next_id += 1
        self._queue.append((task_id, fn, args))
        self._dispatch()
        return task_id

    @property
    def pending(self) -> int:
        """Tasks queued or running."""
        return len(self._queue) + len(self._running)

    def _dispatch(self) -> None:
        while self._queue:
            idle = next((w for w in self._workers if w.task is None), None)
            if idle is None:
                if len(self._workers) >= self.size:
                    return
                idle = self._spawn()
            task_id, fn, args = self._queue.popleft()
            try:
                idle.conn.send((task_id, fn, args))
            except (OSError, EOFError):  # died while idle: retire it, try another
                self._queue.appendleft((task_id, fn, args))
                self._retire(idle)
                continue
            idle.task = task_id
            self._running[task_id] = idle

    def _retire(self, w: _Worker) -> None:
        with contextlib.suppress(Exception):
            w.process.join(0.1)
        for c in (w.conn, w.lifeline):
            with contextlib.suppress(Exception):
                c.close()
        self._workers.remove(w)

    def next_end(self) -> TaskEnd:
        """Block until a task ends; return how (tasks end in any order).

        Raises:
            RuntimeError: if no task is pending.
        """
        if not self.pending:
            raise RuntimeError("no task pending")
        while True:
            busy = list(self._running.values())
            if not busy:  # terminated meanwhile (from another thread): nothing will end
                raise RuntimeError("the worker pool is closed")
            waits = [w.conn for w in busy] + [w.process.sentinel for w in busy]
            ready = set(multiprocessing.connection.wait(waits))
            for w in busy:
                reply = None
                if w.conn in ready or w.process.sentinel in ready:
                    try:
                        if w.conn.poll():
                            reply = w.conn.recv()
                    except (EOFError, OSError):
                        reply = None
                    if reply is None and w.process.sentinel not in ready:
                        continue  # spurious wake-up
                else:
                    continue
                task_id = w.task
                if self._running.pop(task_id, None) is None:
                    # Terminated from another thread between the wait and here.
                    raise RuntimeError("the worker pool is closed")
                w.task = None
                if reply is not None:
                    self._dispatch()
                    _, ok, value = reply
                    return TaskEnd(task_id, "done" if ok else "failed", value)
                # The worker died with the task: replace it, report the task lost.
                code = w.process.exitcode
                self._retire(w)
                self.lost_workers += 1
                self._dispatch()
                return TaskEnd(task_id, "lost", f"worker process {w.process.pid} died "
                                                f"({_exit_reason(code)})")

    def close(self) -> None:
        """Let every worker exit once idle (pending tasks are dropped)."""
        self._closed = True
        self._queue.clear()
        for w in list(self._workers):
            if w.task is None:
                with contextlib.suppress(Exception):
                    w.conn.send(None)
        for w in list(self._workers):
            w.process.join(self.TERMINATE_TIMEOUT_S if w.task is None else 0)
        self.terminate()

    def terminate(self) -> None:
        """End every worker now (SIGTERM, then SIGKILL after a second); drop every task."""
        self._closed = True
        self._queue.clear()
        self._running.clear()
        workers, self._workers = list(self._workers), []
        for w in workers:
            if w.process.is_alive():
                with contextlib.suppress(Exception):
                    w.process.terminate()
        for w in workers:
            with contextlib.suppress(Exception):
                w.process.join(self.TERMINATE_TIMEOUT_S)
                if w.process.is_alive():
                    w.process.kill()
                    w.process.join(self.TERMINATE_TIMEOUT_S)
            for c in (w.conn, w.lifeline):
                with contextlib.suppress(Exception):
                    c.close()

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            # Ctrl-C, SIGTERM, or a failure that stops the study (the disk full, the kernel):
            # leave nothing behind, the forkserver included.
            self.terminate()
            stop_forkserver()


class Meanwhile:
    """``fn()`` in a thread of this process while the caller goes on; :meth:`result` waits.

    For work alongside the caller's: a study's check against MuJoCo, which mostly waits on the
    pool's workers, or this process's own (MuJoCo runs for the check, the report's figures).
    A daemon thread: a caller that stops (Ctrl-C reaches the main thread only) terminates the
    pool, which ends a wait on it with an error no one reads.

    Work of its own (drawing, MuJoCo runs in this process) is ``stoppable``: ``fn`` is called
    with an Event that :meth:`end` sets, and it polls that between its steps. A caller that
    stops calls :meth:`end` (or leaves its ``with`` block), and so waits at most one step: a
    thread still in matplotlib's or MuJoCo's C code as the interpreter exits can crash it.
    """

    def __init__(self, fn: Callable[..., Any], *, stoppable: bool = False):
        self._value: Any = None
        self._error: BaseException | None = None
        self._stop = threading.Event()
        work = functools.partial(fn, self._stop) if stoppable else fn
        self._thread = threading.Thread(target=self._run, args=(work,), daemon=True,
                                        name="vif-mujoco meanwhile")
        self._thread.start()

    def stop(self) -> None:
        """Ask ``fn`` to stop at its next step (if stoppable), without waiting for it."""
        self._stop.set()

    def end(self) -> None:
        """Ask ``fn`` to stop (if stoppable) and wait for it; its value or error is dropped."""
        self.stop()
        self._thread.join()

    def __enter__(self) -> Meanwhile:
        return self

    def __exit__(self, *exc) -> None:
        self.end()

    def _run(self, fn: Callable[[], Any]) -> None:
        try:
            self._value = fn()
        except BaseException as exc:  # noqa: BLE001 - raised in the caller's thread
            self._error = exc

    def result(self) -> Any:
        """Wait for ``fn`` and return its value, or raise what it raised."""
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._value


@contextlib.contextmanager
def _sigint_ignored():
    """Ignore SIGINT in the block (main thread only): children started in it inherit that."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


#: Dask address schemes accepted for ``scheduler`` (``HOST:PORT`` alone is ``tcp://``).
SCHEDULER_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
_ADDRESS = re.compile(r"^(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?"
                      r"(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.-]+):(?P<port>[0-9]{1,5})$")
#: Seconds a Dask scheduler is given to answer (connect and handshake) before the study
#: stops: an address where something else answers (a web server) never completes Dask's
#: handshake, and Dask itself would wait for it without end.
DASK_CONNECT_S = 10.0


def check_scheduler(address: object) -> str:
    """``address`` if it is a Dask scheduler address, ``[SCHEME://]HOST:PORT``.

    Raises:
        ParamError: naming it and the form expected (a scheme other than those of
            :data:`SCHEDULER_SCHEMES`, no port, a port above 65535, anything else).
    """
    m = _ADDRESS.match(address) if isinstance(address, str) else None
    scheme = (m.group("scheme") or "tcp").lower() if m else ""
    if m is None or scheme not in SCHEDULER_SCHEMES or not 0 < int(m.group("port")) < 65536:
        shown = repr(address) if len(repr(address)) <= 80 else repr(address)[:77] + "..."
        why = (f"unknown scheme {scheme}://; one of " + ", ".join(
            f"{s}://" for s in SCHEDULER_SCHEMES) if m and scheme not in SCHEDULER_SCHEMES
               else "expected a Dask scheduler address such as tcp://HOST:8786")
        raise ParamError(f"scheduler={shown}: {why}")
    return address


def probe_scheduler(address: str, timeout: float | None = None) -> None:
    """Check that a Dask scheduler answers at ``address`` within ``timeout`` seconds.

    ``timeout`` defaults to :data:`DASK_CONNECT_S`.

    Dask's own connection and handshake, bounded in time (``distributed.Client`` waits for a
    handshake without end if something else listens there).

    Raises:
        ClusterError: nothing answers, or what answers is not a Dask scheduler.
    """
    import asyncio

    from distributed.comm import connect
    from distributed.security import Security

    timeout = DASK_CONNECT_S if timeout is None else timeout

    async def handshake():  # with the TLS settings a Client would take from Dask's config
        comm = await asyncio.wait_for(
            connect(address, timeout=timeout, **Security().get_connection_args("client")),
            timeout)
        await comm.close()

    # In a thread of its own: the caller may be running an event loop (a notebook).
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        probe = pool.submit(asyncio.run, handshake())
        try:
            probe.result()
        except TimeoutError:
            raise ClusterError(f"scheduler={address!r}: no Dask scheduler answered within "
                               f"{timeout:g} s (what answers there does not speak Dask's "
                               "protocol)") from None
        except Exception as exc:  # noqa: BLE001 - refused, unreachable, not Dask's protocol
            why = traceback.format_exception_only(type(exc), exc)[-1].strip()
            raise ClusterError(f"scheduler={address!r}: no Dask scheduler answered within "
                               f"{timeout:g} s ({why[:200]})") from None


class DaskExecutor:
    """A Dask client's concurrent.futures executor as a context manager.

    Connects to ``scheduler`` if given (which must answer as a Dask scheduler within
    :data:`DASK_CONNECT_S` seconds), else starts a ``LocalCluster`` on loopback with
    ``workers`` single-threaded worker processes, closed again on exit.

    Raises:
        ParamError: for a malformed ``scheduler`` address (on construction).
        ClusterError: if no Dask scheduler answers there in time (on entering).
    """

    def __init__(self, scheduler: str | None = None, workers: int = 1):
        self.scheduler = None if scheduler is None else check_scheduler(scheduler)
        self.workers = workers
        self.cluster = self.client = None

    def __enter__(self) -> concurrent.futures.Executor:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:  # pragma: no cover - the extra is missing
            raise ParamError("executor='dask' needs dask.distributed: "
                             "pip install 'vif-mujoco[dask]'") from None
        if self.scheduler:
            probe_scheduler(self.scheduler)
            try:
                self.client = Client(self.scheduler, timeout=DASK_CONNECT_S)
            except OSError as exc:  # it answered the probe, then went away
                raise ClusterError(f"scheduler={self.scheduler!r}: {exc}") from None
        else:
            # Its worker processes start with SIGINT ignored (a disposition they inherit):
            # Ctrl-C reaches the whole process group, and this process closes the cluster.
            with _sigint_ignored():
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
