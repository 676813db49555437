"""The main job: the Fig. 9 scenario, VIF against FIF, with results, figures and a video.

``vif-mujoco fig9 --out renders`` writes::

    renders/fig9/vif/timeseries.csv, summary.json    the VIF run
    renders/fig9/fif/timeseries.csv, summary.json    the FIF run
    renders/fig9/comparison.json                     VIF - FIF per load phase
    renders/fig9_*.png                               Fig. 9 a-f
    renders/fig9_vif_vs_fif.mp4                      side-by-side co-rotating video
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .backends import simulate
from .cliargs import add_backend_option, add_param_options, params_from_args
from .results import Result


def compare(vif: Result, fif: Result) -> dict:
    """Per load phase, the VIF's speeds minus the FIF's [rad/s], from the two summaries."""
    sv, sf = vif.summary(), fif.summary()
    phases = []
    for pv, pf in zip(sv["phases"], sf["phases"], strict=True):
        phases.append({
            "t_start_s": pv["t_start_s"], "t_end_s": pv["t_end_s"], "T_load_Nm": pv["T_load_Nm"],
            **{f"{k}_vif": pv[k] for k in ("omega_min_rad_s", "omega_max_rad_s",
                                            "omega_final_rad_s")},
            **{f"{k}_fif": pf[k] for k in ("omega_min_rad_s", "omega_max_rad_s",
                                            "omega_final_rad_s")},
            "d_omega_min_rad_s": pv["omega_min_rad_s"] - pf["omega_min_rad_s"],
            "d_omega_final_rad_s": pv["omega_final_rad_s"] - pf["omega_final_rad_s"],
        })
    return {"backend": vif.backend, "vif": sv, "fif": sf, "phases": phases}


def format_comparison(c: dict) -> str:
    """A short table of the comparison for the terminal."""
    lines = ["Fig. 9 scenario, VIF vs FIF (speed min / final [rad/s]):",
             "  phase [s]   load [N m]      VIF min / final      FIF min / final   VIF-FIF final"]
    for ph in c["phases"]:
        lines.append(
            f"  {ph['t_start_s']:4.0f}-{ph['t_end_s']:<4.0f} {ph['T_load_Nm']:9.0f}   "
            f"{ph['omega_min_rad_s_vif']:8.3f} / {ph['omega_final_rad_s_vif']:8.3f}   "
            f"{ph['omega_min_rad_s_fif']:8.3f} / {ph['omega_final_rad_s_fif']:8.3f}   "
            f"{ph['d_omega_final_rad_s']:+9.4f}")
    j = c["vif"]["J_vif_kgm2_range"]
    r = c["vif"]["r1_m_range"]
    f = c["vif"]["F_spring_N_range"]
    lines.append(f"  VIF: J_vif {j[0]:.4f}-{j[1]:.4f} kg m^2, r1 {r[0]:.4f}-{r[1]:.4f} m, "
                 f"spring force {f[0]:.0f}-{f[1]:.0f} N")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the main job (see the module docstring)."""
    p = params_from_args(args)
    out = Path(args.out)
    results: dict[str, Result] = {}
    if not args.no_video:
        from . import render

        # The video's simulations are the MuJoCo runs themselves: reuse their Results.
        video = out / "fig9_vif_vs_fif.mp4"
        print(f"rendering VIF and FIF side by side into {video} ...", flush=True)
        stats = render.render_video(p, flywheel="both", out=video, fps=args.fps,
                                    width=args.width, height=args.height)
        if args.backend == "mujoco":
            results = stats.results
    for fly in ("vif", "fif"):
        if fly not in results:
            print(f"simulating {fly.upper()} ({args.backend}) ...", flush=True)
            results[fly] = simulate(p, flywheel=fly, backend=args.backend)
    for fly, res in results.items():
        res.write(out / "fig9" / fly)
    comparison = compare(results["vif"], results["fif"])
    (out / "fig9" / "comparison.json").write_text(json.dumps(comparison, indent=2) + "\n")
    print(format_comparison(comparison))
    if not args.no_figures:
        from . import figures

        figs = figures.fig9(results["vif"], results["fif"], out)
        print(f"wrote {len(figs)} figures fig9_*.png to {out}")
    print(f"wrote {out / 'fig9'}/{{vif,fif}}/timeseries.csv, summary.json, comparison.json")
    return 0


def register(sub) -> None:
    """Add the ``fig9`` subcommand."""
    sp = sub.add_parser(
        "fig9", help="the main job: Fig. 9 scenario, VIF vs FIF, results + figures + video",
        description="Run the Fig. 9 load profile (0/280/70/280/70/0 N m, 3 s each) with the VIF "
                    "and the FIF; write time series, summaries, the VIF-FIF comparison, Fig. 9 "
                    "a-f and a side-by-side video into DIR.")
    sp.add_argument("--out", default="renders", metavar="DIR",
                    help="output directory (default renders)")
    add_backend_option(sp)
    sp.add_argument("--no-figures", action="store_true", help="skip the Fig. 9 plots")
    sp.add_argument("--no-video", action="store_true", help="skip the video")
    sp.add_argument("--fps", type=int, default=30, help="video frame rate [frames/s]")
    sp.add_argument("--width", type=int, default=640, help="video width [pixels]")
    sp.add_argument("--height", type=int, default=480, help="video height [pixels]")
    add_param_options(sp)
    sp.set_defaults(func=run)
