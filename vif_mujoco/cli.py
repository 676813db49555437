"""The command line: ``vif-mujoco COMMAND ...`` (also ``python -m vif_mujoco``).

Each feature module that offers a command defines ``register(subparsers)``, which adds its
parser and sets ``func`` to a callable taking the parsed arguments. Bad input exits with status
2 and one message; an unstable run exits with status 1.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import sys
from pathlib import Path

from .cliargs import add_backend_option, add_flywheel_option, add_param_options, params_from_args
from .params import ParamError
from .results import SimulationError

# Modules that add subcommands, in the order of `vif-mujoco --help`.
COMMAND_MODULES = ("scenario", "render", "figures", "sweep", "report")


def _simulate(args: argparse.Namespace) -> int:
    from .backends import simulate

    p = params_from_args(args)
    out = Path(args.out)
    res = simulate(p, flywheel=args.flywheel, backend=args.backend)
    res.write(out)
    print(format_summary(res.summary()))
    print(f"wrote {out / 'timeseries.csv'} and {out / 'summary.json'}")
    return 0


def _params(args: argparse.Namespace) -> int:
    p = params_from_args(args)
    if args.out:
        p.to_toml(args.out)
        print(f"wrote {args.out}")
    else:
        print(p.to_toml(), end="")
    return 0


def format_summary(s: dict) -> str:
    """Short human-readable summary of :meth:`Result.summary`."""
    lines = [f"{s['flywheel'].upper()} ({s['backend']}), {s['duration_s']:.3g} s simulated "
             f"in {s['wall_time_s']:.3g} s"]
    lines.append("  phase [s]     load [N m]  speed min / max / final [rad/s]")
    for ph in s["phases"]:
        lines.append(f"  {ph['t_start_s']:5.1f}-{ph['t_end_s']:<5.1f}  {ph['T_load_Nm']:9.1f}  "
                     f"{ph['omega_min_rad_s']:8.3f} / {ph['omega_max_rad_s']:8.3f} / "
                     f"{ph['omega_final_rad_s']:8.3f}")
    j, r, f = s["J_vif_kgm2_range"], s["r1_m_range"], s["F_spring_N_range"]
    lines.append(f"  J_vif {j[0]:.4f}-{j[1]:.4f} kg m^2, r1 {r[0]:.4f}-{r[1]:.4f} m, "
                 f"spring force {f[0]:.0f}-{f[1]:.0f} N")
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="vif-mujoco",
        description="Diesel engine with a variable-inertia flywheel (Mahto & Mahato) in MuJoCo.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sp = sub.add_parser("simulate", help="run one scenario; write timeseries.csv, summary.json",
                        description="Run one scenario and write DIR/timeseries.csv (SI units, "
                                    "columns named with units) and DIR/summary.json.")
    add_backend_option(sp)
    add_flywheel_option(sp)
    sp.add_argument("--out", required=True, metavar="DIR", help="output directory")
    add_param_options(sp)
    sp.set_defaults(func=_simulate)
    pp = sub.add_parser("params", help="print the effective parameters as TOML (a config to edit)",
                        description="Print every parameter (SI units) after --engine, --config "
                                    "and --set, as a TOML file that --config reads back.")
    pp.add_argument("--out", metavar="FILE.toml", help="write to this file instead of stdout")
    add_param_options(pp)
    pp.set_defaults(func=_params)
    for name in COMMAND_MODULES:
        if importlib.util.find_spec(f"vif_mujoco.{name}") is not None:
            importlib.import_module(f"vif_mujoco.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ParamError as exc:
        print(f"vif-mujoco: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"vif-mujoco: error: {exc}; no results were written", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
