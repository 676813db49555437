"""Command-line options shared by every subcommand (parameters, flywheel, backend)."""

from __future__ import annotations

import argparse
from importlib import resources

from .params import (
    ParamError,
    Params,
    from_dict,
    load_toml,
    merge,
    nest,
    parse_override,
    read_toml,
    to_dict,
)


def engine_presets() -> list[str]:
    """Names of the engine presets shipped in ``vif_mujoco/presets/`` (plus ``paper``)."""
    names = ["paper"]
    folder = resources.files("vif_mujoco") / "presets"
    if folder.is_dir():
        names += sorted(f.name[:-5] for f in folder.iterdir() if f.name.endswith(".toml"))
    return names


def preset_params(name: str) -> Params:
    """Parameters of an engine preset: ``paper`` is Table 2; others are TOML in presets/."""
    if name == "paper":
        return Params()
    if name not in engine_presets():
        raise ParamError(f"--engine {name!r}: unknown preset; known: {', '.join(engine_presets())}")
    path = resources.files("vif_mujoco") / "presets" / f"{name}.toml"
    with resources.as_file(path) as f:
        return load_toml(f)


def add_param_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--engine``, ``--config`` and ``--set`` (applied in that order)."""
    g = parser.add_argument_group("parameters")
    g.add_argument("--engine", default="paper", metavar="NAME",
                   help="engine preset: 'paper' (Table 2 as published, default) or one of ours "
                        f"({', '.join(engine_presets()[1:]) or 'none yet'})")
    g.add_argument("--config", metavar="FILE.toml",
                   help="TOML file of parameters (sections flywheel, springs, friction, stops, "
                        "engine, throttle, governor, sim, load); unset keys keep the preset")
    g.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override one parameter in SI units, e.g. springs.k_s=60000 [N/m], "
                        "friction.C_F=0.2 [N m s/rad], sim.duration=5 [s]; repeatable")


def params_from_args(args: argparse.Namespace) -> Params:
    """Build the run's parameters from ``--engine``, ``--config`` and ``--set``.

    The three are merged key by key, in that order, and validated once, so a combination is
    judged as a whole (a config's timestep with a ``--set`` delay, say).
    """
    data = to_dict(preset_params(args.engine))
    if args.config:
        data = merge(data, read_toml(args.config))
    data = merge(data, nest(dict(parse_override(s) for s in args.set)))
    return from_dict(data)


def add_flywheel_option(parser: argparse.ArgumentParser, allow_both: bool = False) -> None:
    """Add ``--flywheel vif|fif`` (and ``both`` where it makes sense)."""
    choices = ["vif", "fif", "both"] if allow_both else ["vif", "fif"]
    parser.add_argument("--flywheel", choices=choices, default="both" if allow_both else "vif",
                        help="vif: variable-inertia flywheel; fif: fixed-inertia flywheel "
                             "(sliders held at r_max, inertia = the VIF's maximum)"
                             + ("; both: the two side by side" if allow_both else ""))


def add_backend_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--backend mujoco|ode``."""
    from .backends import BACKENDS, DEFAULT_BACKEND

    parser.add_argument("--backend", choices=BACKENDS, default=DEFAULT_BACKEND,
                        help="mujoco: the multibody model; ode: the analytic reference "
                             f"(Eqs. 8-12 with SciPy) (default {DEFAULT_BACKEND})")


def positive_int(text: str) -> int:
    """Argparse type: a whole number >= 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n} must be >= 1")
    return n
