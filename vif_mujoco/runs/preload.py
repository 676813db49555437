"""What the workers' forkserver loads of this package, once, before it forks them.

:func:`vif_mujoco.runs.parallel.start_forkserver` starts the forkserver within
:func:`environment` and has it import this module after the third-party ones. Python's
forkserver (3.11 to 3.13) imports on a path of its own, on which the working directory comes
first, not on the caller's: a checkout there would shadow the installed package the caller
runs. So the forkserver starts without the working directory on its path and with the folder
of the caller's copy first (``PYTHONSAFEPATH``, ``PYTHONPATH``), and told that copy
(:data:`PRELOAD_ENV`).

Importing this module acts there only (with :data:`PRELOAD_ENV` set, and before
:mod:`.parallel`; anywhere else it does nothing): it restores the caller's environment,
checks that the package it imported is the caller's copy, then imports the modules a
worker's tasks use and sets numba's compiler up
(:func:`vif_mujoco.backends.kernel.ready_compiler`), starting no thread, so that every worker
forked afterwards starts with them: about 0.3 s of each worker's start, done once. Where any
of that fails, it forgets this package and raises ImportError, which the forkserver ignores:
each worker then imports the package itself.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys

#: What :func:`environment` tells the forkserver (JSON): the caller's copy of this package and
#: the environment to restore once the forkserver has started.
PRELOAD_ENV = "VIF_MUJOCO_FORKSERVER"
#: The variables :func:`environment` sets for the forkserver's start.
PATH_VARIABLES = ("PYTHONPATH", "PYTHONSAFEPATH")

_TOP = __name__.partition(".")[0]


@contextlib.contextmanager
def environment():
    """This process's environment as the forkserver is to start with, for the block.

    Other threads see it too, for that moment: a process they start then imports this
    package from the caller's copy as well.
    """
    package = sys.modules[_TOP].__file__
    saved = {k: os.environ.get(k) for k in (*PATH_VARIABLES, PRELOAD_ENV)}
    if package is None:  # not a regular package on disk: nothing to point the path at
        yield
        return
    package = os.path.realpath(package)
    folder = os.path.dirname(os.path.dirname(package))
    os.environ[PRELOAD_ENV] = json.dumps({"package": package,
                                          "environment": {k: saved[k] for k in PATH_VARIABLES}})
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (folder, saved["PYTHONPATH"]) if p)
    os.environ["PYTHONSAFEPATH"] = "1"
    try:
        yield
    finally:
        _set_environment(saved)


def restore_environment() -> dict | None:
    """In the forkserver (or a worker it forked): the caller's environment back.

    Returns:
        What :func:`environment` told it (``package``: the real path of the caller's
        ``__init__.py`` of this package), or None where it was not started so (then nothing
        changes).
    """
    told = os.environ.pop(PRELOAD_ENV, None)
    if told is None:
        return None
    told = json.loads(told)
    _set_environment(told["environment"])
    return told


def _set_environment(values: dict[str, str | None]) -> None:
    """Set each variable of ``values``, or unset it where its value is None."""
    for k, v in values.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def prepare(package: str) -> None:
    """Import what a worker's tasks use and set numba's compiler up.

    Args:
        package: the real path of the caller's ``__init__.py`` of this package.

    Raises:
        ImportError: if this process imported another copy of the package.
    """
    here = os.path.realpath(sys.modules[_TOP].__file__ or "")
    if here != package:
        raise ImportError(f"the forkserver found {here}, not the caller's {package}")
    from ..analysis import metrics, steps  # noqa: F401
    from ..backends import compiled, kernel, mujoco_sim  # noqa: F401
    from . import runner, verify  # noqa: F401

    kernel.ready_compiler()


def _forget() -> None:
    """Remove this package from ``sys.modules``: each worker imports its own."""
    for name in [m for m in sys.modules if m == _TOP or m.startswith(f"{_TOP}.")]:
        del sys.modules[name]


# Only the forkserver imports this module before the pool's own: a worker, which runs the
# pool's loop, only has the environment restored (where the forkserver failed to).
if PRELOAD_ENV in os.environ and f"{__package__}.parallel" not in sys.modules:
    try:
        prepare(restore_environment()["package"])
    except Exception as exc:  # noqa: BLE001 - the forkserver must start, with less preloaded
        _forget()
        raise ImportError(f"the forkserver preloads none of {_TOP}: {exc}") from exc
