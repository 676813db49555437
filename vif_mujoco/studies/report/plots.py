"""The report's figures (matplotlib ``Figure`` API, written as PNG); each returns its file name."""

from __future__ import annotations

import io
import math
from pathlib import Path

import matplotlib
import matplotlib.colors
import matplotlib.ticker
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ...analysis.metrics import ISO_CLASSES
from ...media.figure_names import FLYWHEEL_SHORT, flywheel_label
from ...outputs import Staging
from ...runs.plan import Runs
from .analysis import Comparison, DesignSpace
from .plan import ENGINES, ReportPlan

DPI = 100


def axes_grid(w: float = 6.4, h: float = 4.0, n: int = 1, ncols: int = 1):
    """A figure of ``n`` panels of ``w`` x ``h`` inches in ``ncols`` columns, and its axes."""
    fig = Figure(figsize=(w * ncols, h * math.ceil(n / ncols)), dpi=DPI)
    FigureCanvasAgg(fig)
    axes = fig.subplots(math.ceil(n / ncols), ncols, squeeze=False).ravel()
    return fig, axes


class Drawn(dict):
    """Figures drawn into memory, PNG bytes by file name, staged once the report is written.

    For the figures drawn in a thread while the rest of the report's runs go on: a report
    stopped meanwhile leaves no file of them.
    """

    def stage(self, st: Staging) -> None:
        """Write every figure into the staging area ``st``."""
        for name, png in self.items():
            st.path(name).write_bytes(png)


def save(fig: Figure, out: Path | Staging | Drawn, name: str, *, tight: bool = True) -> str:
    """Write ``fig`` as ``name`` (PNG) into a directory, a staging area or memory; return ``name``.

    ``tight``: lay it out first (not for a figure its maker laid out already).
    """
    if tight:
        fig.tight_layout()
    if isinstance(out, Drawn):
        png = io.BytesIO()
        fig.savefig(png, format="png")
        out[name] = png.getvalue()
    else:
        fig.savefig(out.path(name) if isinstance(out, Staging) else out / name, format="png")
    return name


def speed_by_engine(runs: Runs, out: Path) -> str:
    """Speed against time, VIF and FIF, one panel per engine preset."""
    fig, axes = axes_grid(n=len(ENGINES), ncols=len(ENGINES), w=5.0)
    for ax, e in zip(axes, ENGINES, strict=True):
        for fw, colour in (("fif", "tab:red"), ("vif", "tab:blue")):
            if runs.has_result("fig9", e, fw):
                r = runs.result("fig9", e, fw)
                ax.plot(r.time_s, r.omega_rad_s, color=colour, lw=1.2, label=flywheel_label(fw),
                        ls="-" if fw == "vif" else "--")
        ax.set_title(f"engine preset '{e}'", fontsize=10)
        ax.set_xlabel("time $t$ [s]")
        ax.set_ylabel(r"shaft speed $\omega_f$ [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 9 load profile: speed, VIF against FIF")
    return save(fig, out, "report_fig9_speed.png")


def parameter_effects(runs: Runs, plan: ReportPlan, out: Path) -> str:
    """Effects of C_F, k_s and R_sfrtn on the paper preset (Figs. 10-12 in brief)."""
    fig, axes = axes_grid(n=3, ncols=3, w=5.0)
    # The legend's title names the parameter (symbol in mathtext); its entries are values.
    sets = (("C_F", plan.c_f, "omega_rad_s", r"shaft speed $\omega_f$ [rad/s]",
             "{:g} N m s/rad", r"shaft friction $C_F$"),
            ("k_s", plan.k_s, "r1_m", r"slider radius $r_1$ [m]", "{:g} N/m",
             r"spring stiffness $k_s$"),
            ("R_sfrtn", plan.r_sfrtn, "r1_m", r"slider radius $r_1$ [m]", "{:g} N s/m",
             r"slider friction $R_{sfrtn}$"))
    for ax, (kind, values, column, ylabel, label, name) in zip(axes, sets, strict=True):
        for i, v in enumerate(values):
            r = runs.result(kind, v)
            ax.plot(r.time_s, getattr(r, column), lw=1.0, color=matplotlib.colormaps["viridis"](
                0.9 * i / max(len(values) - 1, 1)), label=label.format(v))
        ax.set_xlabel("time $t$ [s]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, title=name, title_fontsize=7)
        ax.set_title(f"paper preset, VIF: effect of {name}", fontsize=10)
    return save(fig, out, "report_claims_parameters.png")


def jde_study(rows: list[Comparison], out: Path) -> str:
    """Deviation and VIF reduction against J_DE, ISO classes marked."""
    fig, axes = axes_grid(n=2, ncols=2, w=5.6)
    J = np.array([r.J_DE for r in rows])
    for fw, colour, marker in (("fif", "tab:red", "s"), ("vif", "tab:blue", "o")):
        y = np.array([abs(getattr(r, f"{fw}_dev_pct")) for r in rows])
        axes[0].plot(J, y, marker=marker, color=colour,
                     label=f"{flywheel_label(fw)}: largest step deviation")
        bad = [r.J_DE for r in rows if getattr(r, f"{fw}_class") == "unstable"]
        axes[0].plot(bad, [0.0] * len(bad), ls="none", marker="x", ms=10, color=colour,
                     label=f"{FLYWHEEL_SHORT[fw]} unstable")
    for c in ISO_CLASSES:
        axes[0].axhline(c.dip_pct, color="grey", lw=0.6, ls=":")
        axes[0].text(J.max(), c.dip_pct, f" {c.name} dip", fontsize=7, va="bottom", ha="right")
    axes[0].set_xlabel(r"engine inertia $J_{DE}$ [kg m$^2$]")
    axes[0].set_ylabel("largest deviation on any Fig. 9 step [% of rated]")
    axes[0].legend(fontsize=7)
    axes[0].grid(True, alpha=0.3)
    axes[0].set_title("genset preset: deviation against engine inertia", fontsize=10)
    red = np.array([r.dip_reduction_pct for r in rows])
    axes[1].plot(J, red, marker="o", color="tab:green")
    for r, y in zip(rows, red, strict=True):
        axes[1].annotate(f"{r.fif_class}->{r.vif_class}", (r.J_DE, y if math.isfinite(y) else 0.0),
                         fontsize=7, rotation=60,
                         color="tab:green" if r.vif_stricter else "black",
                         fontweight="bold" if r.vif_stricter else "normal")
        if r.vif_stricter:
            axes[1].axvspan(r.J_DE / 1.08, r.J_DE * 1.08, color="tab:green", alpha=0.15)
    for ax in axes:
        ax.set_xscale("log")
        ticks = [t for t in (1, 2, 5, 10, 20, 50, 100) if J.min() <= t <= 1.5 * J.max()]
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    axes[1].set_xlabel(r"engine inertia $J_{DE}$ [kg m$^2$]")
    axes[1].set_ylabel("first dip (0->280 N m at 3 s): VIF reduction [%]")
    axes[1].grid(True, alpha=0.3)
    axes[1].set_title("VIF against FIF (labels: ISO class FIF->VIF; shaded: VIF stricter)",
                      fontsize=9)
    return save(fig, out, "report_when_J_DE.png")


def design_space(space: DesignSpace, out: Path) -> str:
    """The design space as two maps, hatched where the VIF meets a stricter class.

    Left, the best spring for each engine and slider mass; right, every spring stiffness with
    steel sliders.
    """
    fig, axes = axes_grid(n=2, ncols=2, w=6.0, h=4.6)
    norm = matplotlib.colors.TwoSlopeNorm(vcenter=0.0, vmin=-50.0, vmax=50.0)
    steel = space.steel
    # Best over the spring stiffness; a failed VIF run does not count as the best.
    red = np.where(np.isfinite(space.reduction_pct), space.reduction_pct, -np.inf)
    best = red.max(axis=2)
    best = np.where(np.isfinite(best), best, np.nan)
    any_stricter = space.vif_stricter.any(axis=2)
    panels = (
        (axes[0], best, any_stricter, space.mass_kg, "slider mass $m_s$ [kg]",
         "best spring for each engine and slider mass"),
        (axes[1], space.reduction_pct[:, steel, :], space.vif_stricter[:, steel, :],
         space.kappa, "spring stiffness $k_s$ [N/m] (steel slider)",
         f"steel sliders ($m_s$ = {space.mass_kg[steel]:.2g} kg)"),
    )
    for ax, data, stricter, x, xlabel, title in panels:
        im = ax.pcolormesh(x, space.J_DE, data, cmap="RdYlGn", norm=norm, shading="nearest")
        if stricter.any():
            ax.contourf(x, space.J_DE, stricter.astype(float), levels=[0.5, 1.5], colors="none",
                        hatches=["//"])
        ax.set_yscale("log")
        lo, hi = space.J_DE.min(), space.J_DE.max()
        ticks = [t for t in (1.5, 2, 3, 4, 5, 6, 8, 10) if lo <= t <= hi]
        ax.set_yticks(ticks, [f"{t:g}" for t in ticks])
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel(xlabel)
        ax.set_ylabel(r"engine inertia $J_{DE}$ [kg m$^2$]")
        ax.set_title(title, fontsize=9)
        fig.colorbar(im, ax=ax, label="VIF reduction of the largest step deviation [%]")
    fig.suptitle(f"genset preset, {space.n_designs} VIF designs against the FIF of the same engine "
                 "and flywheel mass (hatched: the VIF meets a stricter ISO class)", fontsize=9)
    return save(fig, out, "report_design_space.png")
