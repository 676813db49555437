"""Process pools for running many simulations at once."""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import os


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def process_pool(workers: int) -> concurrent.futures.ProcessPoolExecutor:
    """A pool of ``workers`` processes started by forkserver where available.

    Not fork: the caller may hold threads (an EGL renderer's, a Dask client's) that a forked
    child would inherit half-locked.
    """
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else None)
    return concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
