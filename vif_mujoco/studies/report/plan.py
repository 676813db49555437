"""The report's runs: which simulations it needs, tagged, and the value lists it used."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ...model.params import to_dict
from ...model.presets import preset_params
from ...runs.plan import Plan
from ...runs.runner import Job
from ..design import ExplorationPlan
from ..figures import sweep_values
from . import genset, validated

ENGINES = ("paper", "genset", "genset-light")
J_DE_VALUES = (1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0, 5.0, 10.0, 20.0, 40.0, 71.8)
QUICK_J_DE_VALUES = (1.5, 2.0, 71.8)
# The design space around the light engine's stability limit (about 1.8 kg m^2 on genset),
# where the VIF can matter: engine inertia x slider mass (every part's density scaled, steel 1
# ... tungsten 2.46) x spring stiffness, dense enough to see the regions (10 260 VIF designs,
# each against the FIF of the same engine and flywheel mass).
DESIGN_J_DE = tuple(np.geomspace(1.5, 6.0, 20).tolist())
DESIGN_MASS = tuple(np.linspace(0.25, 2.5, 19).tolist())  # includes steel, 1.0
DESIGN_KAPPA = tuple(np.linspace(40000.0, 80000.0, 27).tolist())
QUICK_DESIGN = ((1.5, 2.0, 3.0), (0.25, 1.0, 2.5), (40000.0, 57996.0, 80000.0))
QUICK_S = 6.0  # --quick: 0-3 s no load, 3-6 s the first 280 N m step
# Recorded every 2 ms: the light engines' governor mode near 11 Hz has ~40 samples a cycle,
# so dips and rises are not missed between samples (the default 10 ms gives ~9).
RECORD_PERIOD_S = 0.002
# The design grid's kind: nearly all of the report's runs. The others run first, and their
# figures are drawn while the grid runs (ReportPlan.part).
GRID_KIND = "design"
# Kinds of run whose time series the report plots or reads; the others keep only metrics.
SERIES_KINDS = ("fig9", "C_F", "C_F_genset", "k_s", "R_sfrtn", genset.KIND, genset.PROFILE_KIND)


def _ends(values: Sequence, quick: bool) -> tuple:
    """All values, or in quick mode only the first and the last."""
    return (values[0], values[-1]) if quick else tuple(values)


@dataclass(frozen=True)
class ReportPlan(Plan):
    """All runs of the report, a tag per run, and the values each part of it swept.

    Attributes:
        jobs: the runs.
        tags: per run, what it is, e.g. ``("fig9", "paper", "vif")`` or ``("ks", J, k, "fif")``.
        quick: shortened runs and thinned sweeps.
        c_f, k_s, r_sfrtn: the paper preset's Figs. 10-12 values [N m s/rad, N/m, N s/m].
        j_de: engine inertias of the J_DE study [kg m^2].
        design_j_de: engine inertias of the design space [kg m^2].
        design_mass: slider-mass scales of the design space (1: steel) [-].
        design_kappa: spring stiffness of the design space for a steel slider, ``k_s`` divided
            by the mass scale, so that the sliders leave the outer stop at the same speed
            whatever their mass [N/m].
        genset_design: the genset-44kw design exploration embedded in the jobs.
        load_profile: the measured load profile the genset also ran under (None: none).
    """

    jobs: list[Job]
    tags: list[tuple]
    quick: bool
    c_f: tuple[float, ...]
    k_s: tuple[float, ...]
    r_sfrtn: tuple[float, ...]
    j_de: tuple[float, ...]
    design_j_de: tuple[float, ...]
    design_mass: tuple[float, ...]
    design_kappa: tuple[float, ...]
    genset_design: ExplorationPlan | None = None
    load_profile: str | None = None

    def part(self, *, grid: bool) -> Plan:
        """The design grid's runs (``grid``) or all the others, with their tags, in order."""
        keep = [(j, t) for j, t in zip(self.jobs, self.tags, strict=True)
                if (t[0] == GRID_KIND) == grid]
        return Plan([j for j, _ in keep], [t for _, t in keep])


def _values(**kw) -> tuple[tuple[str, Any], ...]:
    return tuple((k.replace("__", "."), v) for k, v in kw.items())


def build_plan(quick: bool = False, load_profile: str | Path | None = None) -> ReportPlan:
    """The report's runs (the same list every time for the same arguments).

    Args:
        quick: shortened runs and thinned sweeps.
        load_profile: a measured load profile (CSV) to run the genset under too.

    Raises:
        ParamError: for a malformed load profile.
    """
    bases = {}
    for name in ENGINES:
        p = preset_params(name).replace(**{"sim.record_period": RECORD_PERIOD_S})
        if quick:
            p = p.replace(**{"sim.duration": QUICK_S})
        bases[name] = to_dict(p)
    jobs: list[Job] = []
    tags: list[tuple] = []

    def add(tag, engine, flywheel, values=()):
        # A value whose pad mode is too stiff for the MuJoCo timestep (R_sfrtn = 3230 N s/m)
        # runs with a finer one, the governor's sample period kept (same controller).
        jobs.append(Job(len(jobs), flywheel, bases[engine], tuple(values), engine=engine,
                        name=" ".join(str(t) for t in tag), refine_timestep=True))
        tags.append(tag)

    c_f = _ends(sweep_values("fig10"), quick)
    k_s = _ends(sweep_values("fig11"), quick)
    r_sfrtn = _ends(sweep_values("fig12"), quick)
    j_de = QUICK_J_DE_VALUES if quick else J_DE_VALUES
    design_j_de, design_mass, design_kappa = (QUICK_DESIGN if quick else
                                              (DESIGN_J_DE, DESIGN_MASS, DESIGN_KAPPA))
    for e in ENGINES:
        for fw in ("vif", "fif"):
            add(("fig9", e, fw), e, fw)
    for v in c_f:
        add(("C_F", v), "paper", "vif", _values(friction__C_F=v))
    for v in c_f:  # the same on an engine that carries its load
        add(("C_F_genset", v), "genset", "vif", _values(friction__C_F=v))
    for v in k_s:
        add(("k_s", v), "paper", "vif", _values(springs__k_s=v))
    for v in r_sfrtn:
        add(("R_sfrtn", v), "paper", "vif", _values(friction__R_sfrtn=v))
    for J in j_de:
        for fw in ("vif", "fif"):
            add(("J_DE", J, fw), "genset", fw, _values(engine__J_DE=J))
    steel = preset_params("genset")

    def scaled(J, s, kappa=None):
        # Every part's density scales (so J_vif_min with it) and k_s too: the sliders leave the
        # outer stop at the same speed, only their mass changes. The stop pads (a numerical
        # device, not the paper's) scale too, so their penetration and natural frequency stay
        # those of the steel slider: unscaled, a quarter of the mass puts the pad mode beyond
        # the RK4 limit at 1 ms.
        kappa = steel.springs.k_s if kappa is None else kappa
        return _values(engine__J_DE=J, flywheel__rho=steel.flywheel.rho * s,
                       flywheel__J_vif_min=steel.flywheel.J_vif_min * s,
                       springs__k_s=kappa * s, stops__K_pad=steel.stops.K_pad * s,
                       stops__R_pad=steel.stops.R_pad * s)

    for J in design_j_de:
        for s in design_mass:
            # The FIF's sliders are fixed: its springs do nothing, one FIF per (J_DE, mass).
            add((GRID_KIND, J, s, "fif"), "genset", "fif", scaled(J, s))
            for kappa in design_kappa:
                add((GRID_KIND, J, s, kappa, "vif"), "genset", "vif", scaled(J, s, kappa))
    g_design = genset.add_runs(jobs, tags, quick=quick, load_profile=load_profile)
    validated.add_runs(jobs, tags, quick=quick)
    return ReportPlan(jobs, tags, quick, c_f, k_s, r_sfrtn, j_de, design_j_de, design_mass,
                      design_kappa, g_design,
                      None if load_profile is None else str(load_profile))
