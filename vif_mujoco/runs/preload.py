"""What the workers' forkserver imports once, before it forks each worker of a pool.

Imported only there (:func:`vif_mujoco.runs.parallel.mp_context` names it): its import is its
work. It imports what a worker's tasks need (the runner, the backends, the metrics) and
readies numba's typing and target contexts, the bulk of loading the compiled kernel from its
cache (they import scipy's BLAS, among much else). Each forked worker then starts with all of
it in memory and loads the kernel itself in a few hundredths of a second, instead of every
worker spending about 1.2 s of a core on it.

The kernel itself is not loaded here: its fast tier runs on numba's OpenMP threading layer,
and a process that has started GNU OpenMP must not fork (numba refuses to). Nothing here
starts a thread.
"""

from __future__ import annotations

import contextlib

from ..analysis import metrics  # noqa: F401 - every study's runs
from ..backends import compiled, mujoco_sim  # noqa: F401 - mujoco_sim: the check on MuJoCo
from . import runner  # noqa: F401

# numba's own API for what its first compile or cache load does; if it moves, each worker
# does it as before.
with contextlib.suppress(Exception):
    from numba.core.registry import cpu_target

    cpu_target.typing_context.refresh()
    cpu_target.target_context.refresh()
