"""The genset section's figures (matplotlib ``Figure`` API, written as PNG)."""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

from ...analysis.cyclic import CYCLE_ANGLE_RAD
from ...analysis.metrics import judged_speed
from ...media.figure_names import flywheel_label
from ...outputs import Staging
from ...runs.plan import Runs
from .. import design_plots
from ..figures import campbell_figure
from ..step_plot import draw_bands
from .genset import COMPARED, ENGINE, KIND, PROFILE_KIND, GensetStudy
from .plots import axes_grid, save

STYLE = {"vif": ("tab:blue", "-"), "fif": ("tab:red", "--"), "fif_mass": ("tab:green", "-.")}
#: The acceptance figure's enlarged window around the first step: before, after [s].
ZOOM_S = (0.05, 0.6)
#: How many engine cycles of the irregularity run's end are drawn.
CYCLES_SHOWN = 2


def _runs(runs: Runs, *tag):
    """``(flywheel, Result, colour, linestyle)`` of each flywheel's kept run of ``tag``."""
    for fw in COMPARED:
        if runs.has_result(*tag, fw):
            yield (fw, runs.result(*tag, fw), *STYLE[fw])


def _pct(r, w: np.ndarray) -> np.ndarray:
    return 100.0 * w / r.params.engine.omega_ref


def acceptance(runs: Runs, st: Staging) -> str:
    """Cycle-mean speed against ISO 8528-5's limits, slider radius and load, per flywheel."""
    fig, axes = axes_grid(n=3, ncols=1, w=9.0, h=3.2)
    # The flywheels differ by tenths of a per cent: the first dip, enlarged.
    # Above the steps, right of the legend: clear of the curves and of the legend.
    zoom = axes[0].inset_axes([0.4, 0.5, 0.2, 0.44])
    for fw, r, colour, ls in _runs(runs, KIND, "acceptance"):
        w = judged_speed(r)
        axes[0].plot(r.time_s, _pct(r, w), color=colour, ls=ls, lw=1.2,
                     label=flywheel_label(fw))
        t1 = r.params.load.times[1]
        near = (r.time_s >= t1 - ZOOM_S[0]) & (r.time_s <= t1 + ZOOM_S[1])
        zoom.plot(r.time_s[near], _pct(r, w)[near], color=colour, ls=ls, lw=1.2)
        if fw == "vif":
            axes[1].plot(r.time_s, 1e3 * r.r1_m, color=colour, lw=1.0, label="slider 1")
            fwp = r.params.flywheel
            for v, name in ((fwp.r_min, "inner stop"), (fwp.r_max, "outer stop")):
                axes[1].axhline(1e3 * v, color="black", lw=0.6, ls=":")
                axes[1].text(r.time_s[0], 1e3 * v, f" {name}", fontsize=7, va="bottom")
            axes[1].set_ylim(0.0, 1.1e3 * fwp.r_max)
            axes[2].plot(r.time_s, r.T_load_Nm, color="black", lw=1.0, label="load torque")
    draw_bands(axes[0])
    zoom.set_title("first step", fontsize=7)
    zoom.tick_params(labelsize=7)
    zoom.grid(True, alpha=0.3)
    axes[0].set_ylabel("cycle-mean speed [% of rated]")
    axes[0].set_title(f"{ENGINE}: ISO 8528-5 load acceptance and rejection", fontsize=10)
    axes[1].set_ylabel(r"VIF slider radius $r_1$ [mm]")
    axes[2].set_ylabel("load torque [N m]")
    for ax in axes:
        ax.set_xlabel("time $t$ [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return save(fig, st, "report_genset_acceptance.png")


def irregularity(runs: Runs, st: Staging) -> str:
    """The last engine cycles at rated load: shaft and generator speed, per flywheel."""
    fig, axes = axes_grid(n=2, ncols=2, w=5.6)
    for fw, r, colour, ls in _runs(runs, KIND, "irregularity"):
        t_cycle = CYCLE_ANGLE_RAD / r.params.engine.omega_ref
        m = r.time_s >= r.time_s[-1] - CYCLES_SHOWN * t_cycle
        t = 1e3 * (r.time_s[m] - r.time_s[m][0])
        axes[0].plot(t, r.omega_rad_s[m], color=colour, ls=ls, lw=1.1,
                     label=flywheel_label(fw))
        gen = r.extra.get("omega_gen_rad_s")
        if gen is not None:
            axes[1].plot(t, gen[m], color=colour, ls=ls, lw=1.1, label=flywheel_label(fw))
    for ax, what in zip(axes, ("shaft", "generator"), strict=True):
        ax.set_xlabel(f"time in the last {CYCLES_SHOWN} engine cycles [ms]")
        ax.set_ylabel(f"{what} speed [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title(f"{ENGINE}, rated load: {what}", fontsize=10)
    return save(fig, st, "report_genset_irregularity.png")


def startup(runs: Runs, st: Staging) -> str:
    """Run-up from rest: speed and flywheel inertia, per flywheel."""
    fig, axes = axes_grid(n=2, ncols=2, w=5.6)
    for fw, r, colour, ls in _runs(runs, KIND, "startup"):
        axes[0].plot(r.time_s, r.omega_rad_s, color=colour, ls=ls, lw=1.2,
                     label=flywheel_label(fw))
        # The whole shaft's inertia: the rim of the VIF's mass is in J_DE (design module).
        axes[1].plot(r.time_s, r.params.engine.J_DE + r.J_vif_kgm2, color=colour, ls=ls,
                     lw=1.2, label=flywheel_label(fw))
    axes[0].set_ylabel(r"shaft speed $\omega_f$ [rad/s]")
    axes[1].set_ylabel(r"engine + flywheel inertia $J_{DE} + J_{vif}$ [kg m$^2$]")
    for ax in axes:
        ax.set_xlabel("time $t$ [s]")
        ax.set_xlim(0.0, 3.0)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"{ENGINE}: start-up from rest", fontsize=10)
    return save(fig, st, "report_genset_startup.png")


def campbell(g: GensetStudy, st: Staging) -> str:
    """The Campbell diagram of the preset's VIF."""
    fig = campbell_figure(g.diagram)["campbell"]
    return save(fig, st, "report_genset_campbell.png", tight=False)


def maps(g: GensetStudy, st: Staging) -> str:
    """The design exploration's maps."""
    return save(design_plots.maps(g.exploration), st, "report_genset_design_maps.png",
                tight=False)


def pareto(g: GensetStudy, st: Staging) -> str:
    """The design exploration's Pareto front."""
    return save(design_plots.pareto(g.exploration), st, "report_genset_pareto.png", tight=False)


def profile(runs: Runs, st: Staging) -> str:
    """Cycle-mean speed under the measured load profile, per flywheel, with the load."""
    fig, axes = axes_grid(n=2, ncols=1, w=9.0, h=3.0)
    for fw, r, colour, ls in _runs(runs, PROFILE_KIND):
        w = judged_speed(r)
        axes[0].plot(r.time_s, _pct(r, w), color=colour, ls=ls, lw=1.2,
                     label=flywheel_label(fw))
        if fw == "vif":
            axes[1].plot(r.time_s, r.T_load_Nm, color="black", lw=1.0, label="load torque")
    axes[0].set_ylabel("cycle-mean speed [% of rated]")
    axes[1].set_ylabel(r"load torque $T_L$ [N m]")
    axes[0].set_title(f"{ENGINE} under the measured load profile", fontsize=10)
    for ax in axes:
        ax.set_xlabel("time $t$ [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return save(fig, st, "report_genset_profile.png")


def makers(runs: Runs, g: GensetStudy, st) -> dict[str, Callable[[], str]]:
    """Each genset figure's maker, by the key the text refers to (each returns its file name)."""
    out = {"genset_acceptance": functools.partial(acceptance, runs, st),
           "genset_irregularity": functools.partial(irregularity, runs, st),
           "genset_startup": functools.partial(startup, runs, st),
           "genset_campbell": functools.partial(campbell, g, st),
           "genset_maps": functools.partial(maps, g, st),
           "genset_pareto": functools.partial(pareto, g, st)}
    if g.profile_load is not None:
        out["genset_profile"] = functools.partial(profile, runs, st)
    return out
