"""The command line: ``vif-mujoco COMMAND ...`` (also ``python -m vif_mujoco``).

One module per subcommand, each with ``register(subparsers)`` (its parser, ``func`` set to its
``run(args)``); the options they share are defined once in :mod:`.options`. This package is the
only place that parses arguments: every command is a thin layer over library functions.

Exit statuses, each with one line on stderr, never a traceback: 0 done; 2 bad input (an
option, a parameter, a config file, an output path), found before any work; 1 a run that went
unstable, runs lost to dying workers, or a file that could not be written; 130 and 143
interrupted by SIGINT (Ctrl-C) and SIGTERM, after keeping what had finished.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
import signal
import sys
import threading

from ..errors import Interrupted, ParamError, SimulationError, VifError
from .flags import to_flags

#: Subcommand modules, in the order of ``vif-mujoco --help``.
COMMANDS = ("simulate", "params", "fig9", "render", "view", "figures", "sweep", "explore",
            "optimize", "family", "calibrate", "report")


#: Subcommands that run their study on this machine's process pool unless told otherwise
#: (``--executor``, ``--workers``): where neither is given, :func:`main` starts the workers'
#: forkserver before the command's own imports (:func:`starts_workers_early`).
POOL_COMMANDS = ("sweep", "explore", "optimize", "family", "report")
#: Options after which the pool, or whether there is one, is only known from the parsed
#: arguments (:func:`vif_mujoco.cli.options.start_workers` decides then).
_POOL_OPTIONS = ("--executor", "--workers", "--help", "-h")


#: Longest error line printed. A library message shows a value in full only up to
#: :data:`vif_mujoco.outputs.SHOWN_CHARS`; this is the last guard.
MAX_MESSAGE_CHARS = 2000


def one_line(text: str) -> str:
    """``text`` as one line: control characters (a newline in a path) escaped, cut if long."""
    from ..outputs import shorten

    out = "".join(c if 32 <= ord(c) != 127 else repr(c)[1:-1] for c in text)
    return shorten(out, MAX_MESSAGE_CHARS)


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (the usage is in ``--help``)."""

    def error(self, message: str):
        """Print ``PROG: error: MESSAGE`` and exit with status 2."""
        self.exit(2, one_line(f"{self.prog}: error: {message} (see {self.prog} --help)") + "\n")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser with every subcommand, or with only ``command``'s options.

    Args:
        command: the subcommand about to run: only its module registers its options (some
            import the study they describe, seconds of imports); the others appear in
            ``vif-mujoco --help`` by their summary alone. None: every subcommand in full.
    """
    parser = Parser(
        prog="vif-mujoco",
        description="Diesel engine with a variable-inertia flywheel (Mahto & Mahato) in MuJoCo.",
        epilog="Exit status: 0 done; 1 a run went unstable, runs were lost to dying workers, "
               "or a file could not be written; 2 bad input (nothing was run); 130/143 "
               "interrupted by SIGINT/SIGTERM (a sweep or report keeps its finished runs: "
               "--resume).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"{__name__}.{name}")
        if command is None or name == command:
            module.register(sub)
        else:
            sub.add_parser(name, help=module.SUMMARY)
    return parser


def starts_workers_early(argv: list[str]) -> bool:
    """Whether ``argv`` runs a study on this machine's pool for sure: start its forkserver now.

    Then :func:`main` starts the forkserver before the command's own imports: its imports
    (about 1.2 s of one core) overlap the command's (numpy, MuJoCo, the study: about 0.5 s),
    and the workers are ready that much sooner. Only for the default pool (:data:`POOL_COMMANDS`
    given none of ``--executor``, ``--workers``, ``--help``, on more than one core); in any
    other case the parsed arguments decide (:func:`vif_mujoco.cli.options.start_workers`).
    """
    from ..runs.parallel import default_workers

    return (_command(argv) in POOL_COMMANDS and default_workers() > 1
            and not any(a.split("=")[0] in _POOL_OPTIONS for a in argv))


def _command(argv: list[str]) -> str | None:
    """The subcommand ``argv`` runs, if it names one first; else None (every one in full)."""
    return argv[0] if argv and argv[0] in COMMANDS else None


#: Signals that stop a command cleanly (it keeps what finished, ends its workers).
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: A third stop signal while the first one's clean-up runs exits at once.
HARD_STOP_AFTER = 3


@contextlib.contextmanager
def stop_signals_raise():
    """While the block runs, SIGINT and SIGTERM raise :class:`Interrupted` (once).

    Later signals do not interrupt the clean-up the first one started (it ends workers and
    writes what finished, within a few seconds), but a third exits at once.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    count = 0

    def handler(signum, frame):
        nonlocal count
        count += 1
        if count == 1:
            raise Interrupted(signum)
        if count >= HARD_STOP_AFTER:
            os._exit(128 + signum)

    previous = {s: signal.signal(s, handler) for s in STOP_SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _error(text: str) -> None:
    """Print a library error on stderr in the command line's words (options, not arguments)."""
    print(one_line(f"vif-mujoco: error: {to_flags(text)}"), file=sys.stderr, flush=True)


def _interrupted(stop: Interrupted, since: int) -> str:
    """The one line of an interruption: what was kept, else what was written, else nothing.

    ``since``: :func:`vif_mujoco.outputs.published_count` when the command started.
    """
    from ..outputs import published, published_count

    n = published_count() - since
    if stop.kept:
        how = "; to finish, run the same command with --resume" if stop.resumable else ""
        tail = f": {stop.kept}{how}"
    elif n > 0:
        more = f" and {n - 1} more" if n > 1 else ""
        tail = f" after writing its results ({published(since)[-1]}{more})"
    else:
        tail = "; no results were written"
    return one_line(f"vif-mujoco: interrupted by {stop.signal_name}{tail}")


_WRAPPED = re.compile(r"\bInterrupted: interrupted by (SIG[A-Z]+)")


def wrapped_interrupt(exc: BaseException) -> Interrupted | None:
    """The :class:`Interrupted` inside ``exc``, if a C extension wrapped one in its own error.

    ctypes does (OpenGL's EGL calls, while a frame is rendered): a Ctrl-C while it converts
    an argument becomes ``ctypes.ArgumentError("argument 1: Interrupted: interrupted by
    SIGINT")``, which no ``except KeyboardInterrupt`` sees.
    """
    seen = exc
    while seen is not None:
        if isinstance(seen, Interrupted):
            return seen
        seen = seen.__cause__ or seen.__context__
    m = _WRAPPED.search(str(exc))
    if m and m.group(1) in signal.Signals.__members__:
        return Interrupted(signal.Signals[m.group(1)])
    return None


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    from ..outputs import published_count
    from ..runs.parallel import start_forkserver, stop_forkserver

    since = published_count()
    argv = sys.argv[1:] if argv is None else list(argv)
    # Decided before the start, so that a command stopped during it still ends the forkserver.
    early = starts_workers_early(argv)
    done = False
    try:
        with stop_signals_raise():
            if early:
                start_forkserver()  # before the command's imports (this module's are light)
            args = build_parser(_command(argv)).parse_args(argv)
            from .options import start_workers

            start_workers(args)
            status = int(args.func(args) or 0)
            done = True
            return status
    except KeyboardInterrupt as exc:  # Interrupted, or a Ctrl-C outside the main thread
        stop = exc if isinstance(exc, Interrupted) else Interrupted(signal.SIGINT)
        print(_interrupted(stop, since), file=sys.stderr, flush=True)
        return stop.exit_status
    except ParamError as exc:
        _error(str(exc))
        return 2
    except SimulationError as exc:
        _error(f"{exc}; no results were written")
        return 1
    except VifError as exc:
        _error(str(exc))
        return 1
    except OSError as exc:  # a disk filling up, a file removed under us
        _error(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc))
        return 1
    except Exception as exc:
        stop = wrapped_interrupt(exc)
        if stop is None:
            raise
        print(_interrupted(stop, since), file=sys.stderr, flush=True)
        return stop.exit_status
    finally:
        # A command that did not finish (bad input, a stop, a failure) leaves no forkserver
        # behind, one still at its imports included.
        if early and not done:
            stop_forkserver()
