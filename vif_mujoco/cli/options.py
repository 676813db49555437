"""Command-line options shared by the subcommands, each defined once."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence

from ..errors import ParamError
from ..model.params import Params
from ..model.presets import engine_presets, resolve
from ..model.scenarios import ACCEPTANCE_STEPS, SCENARIOS, STEP_S


def add_command(sub, name: str, run, summary: str, description: str) -> argparse.ArgumentParser:
    """Add subcommand ``name`` whose ``func`` is ``run(args)``; return its parser.

    Args:
        sub: the ``add_subparsers`` object.
        name: the command's name.
        run: what the command does, called with the parsed arguments; returns the exit status.
        summary: the line shown in ``vif-mujoco --help``.
        description: the paragraph shown in the command's own ``--help``.
    """
    parser = sub.add_parser(name, help=summary, description=description)
    parser.set_defaults(func=run)
    return parser


def _whole_number(text: str, least: int) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if n < least:
        raise argparse.ArgumentTypeError(f"{n} must be >= {least}")
    return n


def positive_int(text: str) -> int:
    """Argparse type: a whole number >= 1."""
    return _whole_number(text, 1)


def nonnegative_int(text: str) -> int:
    """Argparse type: a whole number >= 0."""
    return _whole_number(text, 0)


def workers_count(text: str) -> int:
    """Argparse type: a number of workers, 1 to ``parallel.MAX_WORKERS``."""
    from ..runs.parallel import MAX_WORKERS

    n = positive_int(text)
    if n > MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"{n}: at most {MAX_WORKERS} workers")
    return n


def _number(text: str, ok, expected: str) -> float:
    """``text`` as a float for which ``ok`` holds (nan for what is not a number)."""
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not ok(v):
        raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")
    return v


def crf_value(text: str) -> float:
    """Argparse type: an H.264 constant rate factor, 0 to 51."""
    return _number(text, lambda v: 0 <= v <= 51, "a number from 0 to 51")


def positive_float(text: str) -> float:
    """Argparse type: a finite number > 0."""
    return _number(text, lambda v: v > 0 and math.isfinite(v), "a number > 0")


def names(text: str, allowed: Sequence[str] | None, what: str) -> list[str]:
    """A comma list of names, each one of ``allowed``, duplicates dropped.

    Raises:
        ParamError: for an empty list or an unknown name, naming the option ``what``.
    """
    out = [n.strip() for n in text.split(",") if n.strip()]
    if not out:
        raise ParamError(f"{what}: no names given")
    bad = [n for n in out if allowed is not None and n not in allowed]
    if bad:
        raise ParamError(f"{what} {', '.join(bad)}: unknown; known: {', '.join(allowed)}")
    return list(dict.fromkeys(out))


#: What a ``--load-profile`` file holds, for the help texts.
LOAD_PROFILE_FORMAT = ("CSV with the header time_s,T_load_Nm, then one row per point [s, N m]; "
                       "linear between points, two rows at one time a step, the last value "
                       "held (or the same as a TOML [load] table, FILE.toml)")


def add_param_options(parser: argparse.ArgumentParser, *, engine_list: bool = False) -> None:
    """Add ``--engine``, ``--scenario``, ``--config``, ``--load-profile`` and ``--set``.

    They are applied in that order (:func:`vif_mujoco.model.presets.resolve`).

    Args:
        parser: the subcommand's parser.
        engine_list: ``--engine`` takes a comma list of presets (sweeps).
    """
    g = parser.add_argument_group("parameters")
    presets = ", ".join(engine_presets()[1:]) or "none yet"
    g.add_argument("--engine", default="paper", metavar="LIST" if engine_list else "NAME",
                   help=("comma list of engine presets, e.g. paper,genset; " if engine_list
                         else "engine preset: ")
                   + f"'paper' (Table 2 as published, default) or one of ours ({presets})")
    g.add_argument("--scenario", default="fig9", choices=SCENARIOS,
                   help="fig9: the paper's Fig. 9, from rated speed under the load profile "
                        "(default); startup: from rest with no load, the starter cranking "
                        "(needs starter.T_stall and engine.omega_fire); acceptance: ISO "
                        "8528-5 load steps of engine.T_rated, 0-"
                        + "-".join(f"{100 * f:g}" for f in ACCEPTANCE_STEPS)
                        + f" %% then 100-0 %%, each held {STEP_S:g} s; irregularity: steady "
                        "rated load, recorded every governor sample, for the cyclic "
                        "irregularity of the firing pulses")
    g.add_argument("--config", metavar="FILE.toml",
                   help="TOML file of parameters (sections flywheel, springs, friction, stops, "
                        "engine, throttle, governor, sim, load); unset keys keep the preset")
    g.add_argument("--load-profile", metavar="FILE.csv",
                   help="load torque profile replacing the [load] of the preset, scenario and "
                        f"config: {LOAD_PROFILE_FORMAT}; "
                        "--set load.* still applies on top")
    g.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override one parameter in SI units, e.g. springs.k_s=60000 [N/m], "
                        "friction.C_F=0.2 [N m s/rad], sim.duration=5 [s]; repeatable")


def params_from_args(args: argparse.Namespace, engine: str | None = None) -> Params:
    """The run's parameters.

    From --engine (or ``engine``), --scenario, --config, --load-profile and --set.
    """
    return resolve(engine or args.engine, config=args.config, overrides=args.set,
                   scenario=args.scenario, load_profile=args.load_profile)


def add_flywheel_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--flywheel vif|fif``."""
    parser.add_argument("--flywheel", choices=["vif", "fif"], default="vif",
                        help="vif: variable-inertia flywheel; fif: fixed-inertia flywheel "
                             "(sliders held at r_max, inertia = the VIF's maximum)")


def add_backend_option(parser: argparse.ArgumentParser, choices: Sequence[str] | None = None,
                       default: str | None = None, help: str | None = None) -> None:
    """Add ``--backend`` (default: the single-run backends of ``vif_mujoco.simulate``)."""
    from ..backends import BACKENDS, DEFAULT_BACKEND

    choices = choices or BACKENDS
    default = default or DEFAULT_BACKEND
    parser.add_argument("--backend", choices=choices, default=default,
                        help=help or "mujoco: the multibody model; ode: the analytic reference "
                                     f"(Eqs. 8-12 with SciPy) (default {default})")


def add_study_backend_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--backend`` for many runs (default compiled) and ``--verify N``."""
    from ..backends import STUDY_BACKENDS
    from ..runs.verify import DEFAULT_COUNT

    parser.add_argument("--backend", choices=STUDY_BACKENDS, default=STUDY_BACKENDS[0],
                        help="compiled: the analytic model compiled for many designs at once, "
                             "verified against MuJoCo (default); batch: the MuJoCo model, many "
                             "simulations stepped together; mujoco: one MuJoCo simulation at a "
                             "time; ode: the adaptive analytic reference")
    parser.add_argument("--verify", type=nonnegative_int, default=DEFAULT_COUNT, metavar="N",
                        help="with --backend compiled, run N designs spread over the study, "
                             "plus the extreme ones, on MuJoCo too and fail (exit 1) if any "
                             "differs by more than the cross-check tolerances (0.01 rad/s, "
                             f"0.1 mm); writes DIR/verify.json; 0 turns it off (default "
                             f"{DEFAULT_COUNT})")


def warn_unverified(args: argparse.Namespace) -> None:
    """Say on stderr that a compiled study runs without its MuJoCo check."""
    if args.backend == "compiled" and args.verify == 0:
        print("vif-mujoco: warning: --verify 0: the compiled results are not checked against "
              "MuJoCo", file=sys.stderr)


def announce_compile(args: argparse.Namespace) -> None:
    """Say on stderr, once, that the compiled backend's kernel is about to be compiled.

    One line when a command on ``--backend compiled`` finds no kernel in the cache: how long
    it takes, where it goes, and that the faster tier follows in the background.
    """
    if getattr(args, "backend", None) != "compiled":
        return
    from ..backends.compiled import kernel_status

    action, seconds, folder = kernel_status()
    if action != "compile":
        return
    where = f"cached in {folder}" if folder else "in memory: no cache folder can be written"
    print(f"vif-mujoco: compiling the compiled backend's kernel once (about {seconds:.0f} s on "
          f"a quiet 2-core machine; {where}); later runs load it", file=sys.stderr, flush=True)


def add_parallel_options(parser: argparse.ArgumentParser, *, dask: bool = True) -> None:
    """Add ``--workers``, ``--no-progress`` and (with ``dask``) ``--executor``, ``--scheduler``."""
    from ..runs.parallel import EXECUTORS, MAX_WORKERS

    g = parser.add_argument_group("running")
    g.add_argument("--workers", type=workers_count, default=None, metavar="N",
                   help=f"parallel workers, at most {MAX_WORKERS} (default: all cores)")
    if dask:
        g.add_argument("--executor", choices=EXECUTORS, default="process",
                       help="process: a process pool here (default); dask: a Dask cluster")
        g.add_argument("--scheduler", metavar="ADDRESS",
                       help="Dask scheduler address, e.g. tcp://HOST:8786 (default: a "
                            "LocalCluster on 127.0.0.1 started for the run); it must answer "
                            "as a Dask scheduler within 10 s, else the command stops (exit 1)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def executor_from_args(args: argparse.Namespace):
    """A context manager giving ``(executor or None, workers)`` for ``--executor``.

    Raises:
        ParamError: for ``--scheduler`` without ``--executor dask``.
    """
    import contextlib

    from ..runs.parallel import DaskExecutor, default_workers

    if args.scheduler is not None and args.executor != "dask":
        raise ParamError("--scheduler is for --executor dask")
    if args.scheduler is not None:
        from ..runs.parallel import check_scheduler

        check_scheduler(args.scheduler)  # malformed: exit 2 before any work
    workers = args.workers or default_workers()

    @contextlib.contextmanager
    def managed():
        if args.executor != "dask":
            yield None, workers
            return
        dask_ex = DaskExecutor(args.scheduler, workers)
        with dask_ex as ex:
            # On a remote cluster, size the batch chunks by its threads, not ours.
            yield ex, (dask_ex.threads() if args.scheduler and not args.workers else workers)

    return managed()


def add_multi_run_options(parser: argparse.ArgumentParser, what: str, table: str) -> None:
    """Add what every multi-run study takes: backend, verification, directory and running.

    ``--backend``, ``--verify``, ``--resume``, ``--overwrite`` and :func:`add_parallel_options`.
    """
    add_study_backend_options(parser)
    add_study_options(parser, what, table)
    add_parallel_options(parser)


def start_workers(args: argparse.Namespace) -> None:
    """For a command that will run on this machine's process pool, start its forkserver now.

    The forkserver readies what the workers need while the command reads its input and builds
    its runs (:func:`vif_mujoco.runs.parallel.start_forkserver`); a command without
    ``--executor`` (not a study) starts nothing.
    """
    from ..runs.parallel import default_workers, start_forkserver

    if getattr(args, "executor", None) == "process" and (args.workers or default_workers()) > 1:
        start_forkserver()


def study_executor(args: argparse.Namespace):
    """:func:`executor_from_args`, after the compiled study's warning and compile notice.

    Warns if it goes unverified and announces a compile of the kernel (one line each).
    """
    warn_unverified(args)
    announce_compile(args)
    return executor_from_args(args)


def add_study_options(parser: argparse.ArgumentParser, what: str, table: str) -> None:
    """Add ``--resume`` and ``--overwrite`` (the directory policy of a multi-run study)."""
    g = parser.add_argument_group("output directory")
    g.add_argument("--resume", action="store_true",
                   help=f"finish the {what} in --out after an interruption: run only the runs "
                        f"missing from it (give the same arguments); the {table} is that of an "
                        "uninterrupted run")
    g.add_argument("--overwrite", action="store_true",
                   help=f"replace the {what} in --out (only its own files) instead of refusing "
                        "a directory that is not empty")
