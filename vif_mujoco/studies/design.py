"""Design exploration: which VIF (springs, preload, slider mass) does best, for what, at what cost.

A design is given by where its sliders travel rather than by raw spring numbers: the
**lift-off speed** ``omega_lo``, below which preloaded sliders rest on the inner ring, and the
**full-out speed** ``omega_out``, at which their equilibrium reaches the outer ring; both as
fractions of rated speed, with the slider material's density. From the two equilibria
(``2 T r/L = m_s omega^2 r`` with tension ``T = F_pre + k_s (L - L0)``, :mod:`..model.springs`)

- ``F_pre = m_s omega_lo^2 L0/2`` and
- ``k_s = m_s (omega_out^2 L_max - omega_lo^2 L0) / (2 (L_max - L0))``,

with ``L0``, ``L_max`` the springs' lengths at ``r_min`` and ``r_max``. Any ``omega_lo <
omega_out`` is a stable design (the sliders' stiffness in the rotating frame stays positive);
the closer the two, the more the sliders move for a given speed change.

Every design runs the three genset scenarios of :mod:`vif_mujoco.model.scenarios`
(``acceptance``, ``irregularity``, ``startup``) against two fixed flywheels of its own:
the **FIF of the VIF's maximum inertia** (its sliders held on the outer ring: the same
inertia at rated speed) and the **FIF of the VIF's mass** (a plain steel rim of the VIF's
outer radius, width and mass: :func:`vif_mujoco.model.inertia.rim_inertia`; run as the FIF
with the engine inertia adjusted by the difference). The objectives, all to be made small:

- ``dip_pct``: the deepest speed dip of the load-acceptance steps [% of rated];
- ``recovery_s``: the longest recovery into the +-1 % band [s] (``inf`` if one never recovers);
- ``irregularity``: the shaft's cyclic irregularity at rated load [-];
- ``startup_s``: time from rest to the rated band [s].

and the constraints: no slider impact on a stop in the operating scenarios (acceptance and
irregularity), and each spring's largest force within what a helical spring that fits can
carry (:data:`DEFAULT_SPRING_LIMIT_N`, or the grid's ``spring_limit_N``). The Pareto front is
over the feasible designs and all four objectives.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..analysis.metrics import step_values
from ..errors import ParamError
from ..model import inertia
from ..model.params import Params, to_dict
from ..model.presets import resolve
from ..model.scenarios import missing_for
from ..model.springs import natural_length
from ..runs.plan import Plan, Runs
from ..runs.runner import Job, Outcome

#: The scenarios each design runs.
SCENARIOS = ("acceptance", "irregularity", "startup")
#: The objectives (all minimised) and their units, for tables and axes.
OBJECTIVES = {"dip_pct": "%", "recovery_s": "s", "irregularity": "-", "startup_s": "s"}
#: Slider materials of the default grid [kg/m^3]: aluminium alloy, steel (every other part's
#: material), a tungsten heavy alloy (17-19 g/cm^3; docs/genset-sources.md).
MATERIALS = {"aluminium": 2700.0, "steel": 7850.0, "tungsten alloy": 17500.0}
#: The flywheels every design is compared with (see the module docstring).
BASELINES = ("fif", "fif_mass")


@dataclass(frozen=True)
class DesignGrid:
    """The designs explored: every ``lift_off < full_out`` pair, for each slider density.

    Attributes:
        lift_off: lift-off speeds as fractions of rated speed [-] (0: no preload).
        full_out: full-out speeds as fractions of rated speed [-].
        rho_s: slider densities [kg/m^3].
        spring_limit_N: the largest force allowed in one spring [N]; ``0`` (default):
            :data:`DEFAULT_SPRING_LIMIT_N`.
    """

    lift_off: tuple[float, ...] = (0.0, 0.6, 0.8, 0.9, 0.95)
    full_out: tuple[float, ...] = (0.9, 0.95, 1.0, 1.05, 1.15, 1.3, 1.5)
    rho_s: tuple[float, ...] = tuple(MATERIALS.values())
    spring_limit_N: float = 0.0

    def __post_init__(self):
        for name in ("lift_off", "full_out", "rho_s"):
            values = tuple(float(v) for v in getattr(self, name))
            object.__setattr__(self, name, values)
            if not values:
                raise ParamError(f"design.{name}: give at least one value")
            for i, v in enumerate(values):
                low_ok = v >= 0 if name == "lift_off" else v > 0
                if not (math.isfinite(v) and low_ok):
                    raise ParamError(f"design.{name}[{i}] = {v}: must be a finite number "
                                     + (">= 0" if name == "lift_off" else "> 0"))
        if not (math.isfinite(self.spring_limit_N) and self.spring_limit_N >= 0):
            raise ParamError(f"design.spring_limit_N = {self.spring_limit_N}: must be >= 0")
        if not any(lo < out for lo in self.lift_off for out in self.full_out):
            raise ParamError("design: no lift_off below any full_out, so no design to explore")


@dataclass(frozen=True)
class Design:
    """One VIF design.

    Attributes:
        index: position in the exploration.
        lift_off: lift-off speed / rated speed [-].
        full_out: full-out speed / rated speed [-].
        rho_s: slider density [kg/m^3].
        m_s_kg: slider mass [kg].
        k_s_N_m: spring stiffness [N/m].
        F_pre_N: spring preload [N].
        K_pad_N_m: the stop pads' stiffness (:func:`scaled_pads`) [N/m].
        R_pad_N_s_m: the stop pads' damping [N s/m].
    """

    index: int
    lift_off: float
    full_out: float
    rho_s: float
    m_s_kg: float
    k_s_N_m: float
    F_pre_N: float
    K_pad_N_m: float
    R_pad_N_s_m: float

    @property
    def values(self) -> tuple[tuple[str, float], ...]:
        """The parameter overrides of the design."""
        return (("flywheel.rho_s", self.rho_s), ("springs.k_s", self.k_s_N_m),
                ("springs.F_pre", self.F_pre_N), ("stops.K_pad", self.K_pad_N_m),
                ("stops.R_pad", self.R_pad_N_s_m))


def scaled_pads(p: Params, m_s_kg: float) -> tuple[tuple[str, float], ...]:
    """The stop pads of a design's slider of mass ``m_s_kg`` on the engine and flywheel of ``p``.

    ``p``'s pads scaled by the mass ratio ``m_s / m_s(p)``: the pads are a numerical device
    (soft stops), and so scaled the pad mode of every design has the natural frequency, the
    damping ratio and, under the same acceleration, the penetration of ``p``'s slider. Left
    as they are, a light slider's pads are relatively stiffer and more damped, and their mode
    needs a finer step (:func:`vif_mujoco.backends.mjcf.pad_rate`).

    Returns:
        The overrides ``stops.K_pad`` [N/m] and ``stops.R_pad`` [N s/m]; ``p``'s own values,
        bit for bit, for its own slider mass (the ratio is then exactly 1).
    """
    ratio = m_s_kg / inertia.slider_mass(p.flywheel)
    return (("stops.K_pad", p.stops.K_pad * ratio), ("stops.R_pad", p.stops.R_pad * ratio))


def spring_design(p: Params, omega_lo: float, omega_out: float) -> tuple[float, float]:
    """Spring stiffness and preload for a lift-off and a full-out speed (the module docstring).

    Args:
        p: parameters (the slider mass and the spring geometry).
        omega_lo: lift-off speed [rad/s].
        omega_out: full-out speed [rad/s].

    Returns:
        ``(k_s [N/m], F_pre [N])``.

    Raises:
        ParamError: unless ``0 <= omega_lo < omega_out``.
    """
    if not 0.0 <= omega_lo < omega_out:
        raise ParamError(f"design: lift-off speed {omega_lo:.6g} rad/s must be >= 0 and below "
                         f"the full-out speed {omega_out:.6g} rad/s")
    m = inertia.slider_mass(p.flywheel)
    L0 = natural_length(p)
    L_max = math.hypot(p.R_i, p.flywheel.r_max)
    F_pre = 0.5 * m * omega_lo**2 * L0
    k_s = 0.5 * m * (omega_out**2 * L_max - omega_lo**2 * L0) / (L_max - L0)
    return k_s, F_pre


def helical_spring_capacity(d_wire_m: float, D_coil_m: float, tau_allow_Pa: float) -> float:
    """The largest force a helical spring carries at its allowable shear stress [N].

    ``F = tau pi d^3 / (8 D K_w)`` with Wahl's curvature factor ``K_w = (4C - 1)/(4C - 4) +
    0.615/C`` at spring index ``C = D/d`` (the standard round-wire formula; sources in
    docs/genset-sources.md).

    Args:
        d_wire_m: wire diameter [m].
        D_coil_m: mean coil diameter [m].
        tau_allow_Pa: allowable shear stress [Pa].
    """
    C = D_coil_m / d_wire_m
    wahl = (4.0 * C - 1.0) / (4.0 * C - 4.0) + 0.615 / C
    return tau_allow_Pa * math.pi * d_wire_m**3 / (8.0 * D_coil_m * wahl)


#: The default spring-force limit: a helical spring of 12 mm wire in a 60 mm coil (our
#: assumption: about the largest that fits beside a 90 mm slider in the 100 mm wide flywheel)
#: at 600 MPa allowable shear (our assumption: 40 % of about 1500 MPa tensile strength for
#: oil-tempered spring wire of that size; static allowables run at 40-50 % of it), about 5.2 kN.
DEFAULT_SPRING_LIMIT_N = helical_spring_capacity(0.012, 0.060, 600e6)


def designs(p: Params, grid: DesignGrid) -> list[Design]:
    """Every design of ``grid`` on the engine and flywheel of ``p``, in a fixed order."""
    out = []
    w = p.engine.omega_ref
    for rho in grid.rho_s:
        q = p.replace(**{"flywheel.rho_s": rho})
        m = inertia.slider_mass(q.flywheel)
        (_, K_pad), (_, R_pad) = scaled_pads(p, m)
        for lo in grid.lift_off:
            for full in grid.full_out:
                if lo < full:
                    k, F = spring_design(q, lo * w, full * w)
                    out.append(Design(len(out), lo, full, rho, m, k, F, K_pad, R_pad))
    return out


def flywheel_run(flywheel: str, p: Params) -> tuple[str, tuple[tuple[str, float], ...]]:
    """The backend flywheel and parameter overrides that run one of ``vif`` and :data:`BASELINES`.

    ``fif_mass`` is the FIF with the engine inertia of :func:`mass_matched_J_DE`.
    """
    if flywheel == "fif_mass":
        return "fif", (("engine.J_DE", mass_matched_J_DE(p)),)
    return flywheel, ()


def mass_matched_J_DE(p: Params) -> float:
    """Engine inertia that makes ``p``'s FIF the steel rim of the VIF's mass [kg m^2].

    The FIF runs ``J_DE + J_vif_max``; the rim of the VIF's mass has
    :func:`~vif_mujoco.model.inertia.rim_inertia`, so ``J_DE`` changes by the difference.
    """
    fw = p.flywheel
    return p.engine.J_DE + inertia.rim_inertia(fw, inertia.vif_mass(fw)) - inertia.J_vif_max(fw)


@dataclass(frozen=True)
class ExplorationPlan(Plan):
    """The runs of an exploration, each tagged (:class:`~vif_mujoco.runs.plan.Plan`).

    Attributes:
        jobs: the runs.
        tags: per run ``(scenario, "vif", design index)`` or ``(scenario, baseline, rho_s)``,
            behind the tag prefix the plan was made with.
        engine: engine preset.
        grid: the grid.
        designs: the designs.
        spring_limit_N: the spring-force limit in force [N].
    """

    engine: str
    grid: DesignGrid
    designs: list[Design]
    spring_limit_N: float


def plan(engine: str = "genset-44kw", grid: DesignGrid | None = None, *,
         overrides: Sequence[str] = (), first_index: int = 0,
         tag_prefix: tuple = ()) -> ExplorationPlan:
    """The exploration's runs: each design and each baseline in each scenario.

    Args:
        engine: engine preset.
        grid: the designs (default :class:`DesignGrid`).
        overrides: ``KEY=VALUE`` parameter overrides on every run (``--set``).
        first_index: index of the first job (to embed the plan in a larger study).
        tag_prefix: put in front of every tag (to tell the plan's runs from a study's others).

    Raises:
        ParamError: for a bad preset, override or design.
    """
    grid = grid or DesignGrid()
    p0 = resolve(engine, config=None, overrides=overrides)
    for s in SCENARIOS:  # the user named no scenario: say which of the exploration's needs what
        missing = missing_for(p0, s)
        if missing:
            raise ParamError(f"engine {engine!r} cannot run the design exploration's {s} "
                             f"scenario: needs {' and '.join(missing)} (the engine cannot "
                             "start itself from rest otherwise)")
    bases = {s: resolve(engine, config=None, overrides=overrides, scenario=s) for s in SCENARIOS}
    ds = designs(bases["acceptance"], grid)
    jobs: list[Job] = []
    tags: list[tuple] = []

    def add(tag, flywheel, base: Params, values):
        tag = (*tag_prefix, *tag)
        jobs.append(Job(first_index + len(jobs), flywheel, to_dict(base), tuple(values),
                        engine=engine, name=" ".join(str(t) for t in tag)))
        tags.append(tag)

    for s, base in bases.items():
        for rho in grid.rho_s:
            q = base.replace(**{"flywheel.rho_s": rho})
            for b in BASELINES:
                fw, values = flywheel_run(b, q)
                add((s, b, rho), fw, q, values)
        for d in ds:
            add((s, "vif", d.index), "vif", base, d.values)
    limit = grid.spring_limit_N or DEFAULT_SPRING_LIMIT_N
    return ExplorationPlan(jobs, tags, engine=engine, grid=grid, designs=ds,
                           spring_limit_N=limit)


def _step_values(m: dict, key: str, increase: bool) -> list[float]:
    ups = [a > b for a, b in zip(step_values(m, "T_after_Nm"), step_values(m, "T_before_Nm"),
                                 strict=True)]
    return [v for v, up in zip(step_values(m, key), ups, strict=True) if up == increase]


def change_pct(vif: float, fif: float) -> float:
    """The VIF's change of an objective against the FIF's [%]; negative: the VIF is better."""
    if not (math.isfinite(vif) and math.isfinite(fif)) or fif == 0:
        return math.nan
    return 100.0 * (vif - fif) / abs(fif)


def objectives(acc: dict, irr: dict, start: dict) -> dict[str, float]:
    """The objectives of one flywheel from its three scenarios' metrics (``nan`` if failed)."""
    rec = _step_values(acc, "recovery_s", True) + _step_values(acc, "recovery_s", False)
    return {
        "dip_pct": acc.get("dip_max_pct", math.nan),
        "recovery_s": (max((math.inf if math.isnan(r) else r) for r in rec) if rec
                       else math.nan),
        "irregularity": irr.get("irregularity", math.nan),
        "startup_s": start.get("startup_reach_s", math.nan),
    }


@dataclass
class Exploration:
    """What an exploration found.

    Attributes:
        plan: the plan it ran.
        rows: one dict per design: its :class:`Design` fields, the objectives (``VIF``),
            those of its two baselines (``fif_*``, ``fif_mass_*``), the constraint values
            (``stop_impacts``, ``F_spring_max_N``), ``feasible``, ``failed`` (a run that did
            not finish: its status) and ``pareto``; also the generator's irregularity, the
            rise on rejection, the starter energy and the ISO class of the acceptance run.
        baselines: per ``(baseline, rho_s)``, the objectives of that fixed flywheel.
    """

    plan: ExplorationPlan
    rows: list[dict] = field(default_factory=list)
    baselines: dict[tuple, dict[str, float]] = field(default_factory=dict)

    def feasible(self) -> list[dict]:
        """The rows of the feasible designs."""
        return [r for r in self.rows if r["feasible"]]

    def pareto(self) -> list[dict]:
        """The rows on the Pareto front."""
        return [r for r in self.rows if r["pareto"]]

    def best(self, objective: str) -> dict | None:
        """The feasible design best in ``objective`` (None if none is feasible)."""
        rows = [r for r in self.feasible() if math.isfinite(r[objective])]
        return min(rows, key=lambda r: r[objective]) if rows else None


def pareto_mask(points: np.ndarray) -> np.ndarray:
    """Which rows of ``points`` ``(n, m)`` no other row dominates (all objectives minimised).

    A row dominates another if it is no worse in every objective and better in one; rows with
    a ``nan`` are never on the front.
    """
    pts = np.asarray(points, dtype=float)
    ok = ~np.isnan(pts).any(axis=1)
    front = ok.copy()
    for i in np.flatnonzero(ok):
        others = pts[ok]
        dominated = np.all(others <= pts[i], axis=1) & np.any(others < pts[i], axis=1)
        front[i] = not dominated.any()
    return front


def evaluate(pl: ExplorationPlan, outcomes: Sequence[Outcome]) -> Exploration:
    """The :class:`Exploration` of a finished plan (outcomes in the plan's job order)."""
    runs = Runs(pl, outcomes)
    prefix = pl.tags[0][:len(pl.tags[0]) - 3]  # the tag prefix

    def metrics(*tag) -> dict:
        return runs.metrics(*prefix, *tag)

    def status(*tag) -> str:
        return runs.failure(*prefix, *tag)

    ex = Exploration(pl)
    for b in BASELINES:
        for rho in pl.grid.rho_s:
            ex.baselines[(b, rho)] = objectives(*(metrics(s, b, rho) for s in SCENARIOS))
    for d in pl.designs:
        ms = [metrics(s, "vif", d.index) for s in SCENARIOS]
        failed = next((status(s, "vif", d.index) for s in SCENARIOS
                       if status(s, "vif", d.index)), "")
        obj = objectives(*ms)
        impacts = sum(m.get("stop_impacts", 0.0) for m in ms[:2])
        force = max((m.get("F_spring_max_N", math.nan) for m in ms), default=math.nan)
        row = {**{k: getattr(d, k) for k in d.__dataclass_fields__}, **obj}
        for b in BASELINES:
            row.update({f"{b}_{k}": v for k, v in ex.baselines[(b, d.rho_s)].items()})
        rises = _step_values(ms[0], "dev_pct", False)
        row.update({
            "irregularity_gen": ms[1].get("irregularity_gen", math.nan),
            "rise_pct": max(rises) if rises else math.nan,
            "starter_energy_J": ms[2].get("starter_energy_J", math.nan),
            "iso_class": ms[0].get("iso_class", "none"),
            "stop_impacts": impacts, "F_spring_max_N": force, "failed": failed,
        })
        row["feasible"] = (not failed and impacts == 0 and force <= pl.spring_limit_N
                           and all(math.isfinite(obj[k]) for k in OBJECTIVES
                                   if k != "recovery_s"))
        ex.rows.append(row)
    feas = [r for r in ex.rows if r["feasible"]]
    mask = pareto_mask(np.array([[r[k] for k in OBJECTIVES] for r in feas])) if feas else []
    for r in ex.rows:
        r["pareto"] = False
    for r, on in zip(feas, mask, strict=True):
        r["pareto"] = bool(on)
    return ex
