"""The VIF's design space: every freedom of its geometry, material, springs and hub.

A design is a vector of :data:`VARIABLES` (in that order); :meth:`DesignSpace.values` maps it to
the parameter overrides of a run (``flywheel.*``, ``springs.*``, ``engine.J_DE``) through the
existing fields of :class:`~vif_mujoco.model.params.Params`, and :meth:`DesignSpace.derived`
gives what a design is (inertia range, ``k_s``, ``F_pre``, masses). The variables:

- ``material``: the slider material, an index into :data:`~vif_mujoco.studies.design.MATERIALS`
  (a continuous value floored: aluminium, steel, tungsten alloy), hence with the slider's size
  its mass;
- ``d_so_m``, ``l_s_m``: the slider's outer diameter and length [m] (its bore stays the rod's);
- ``R_oro_m``, ``t_ring_m``, ``r_iro_m``, ``b_m``: the outer radius, the outer ring's radial
  thickness, the inner ring's outer radius and the width [m]. With ``l_s`` they set the radial
  travel ``r_min = r_iro + l_s/2``, ``r_max = R_oro - t_ring - l_s/2``; the inner ring keeps
  the preset's ratio of its radii and the rods span the rings as in the preset;
- ``J_vif_min_kg_m2``: the VIF's inertia with its sliders in [kg m^2], which sizes its face
  covers (:func:`vif_mujoco.model.inertia.J_fc`), and ``J_hub_kg_m2``: the fixed hub's inertia
  on the engine side [kg m^2] (``engine.J_DE = J_engine + J_hub``): together the split of the
  set's flywheel inertia between what is fixed and what the sliders vary;
- ``anchor``: the springs' anchor radius as a fraction of the outer ring's inner radius
  (``springs.R_i = anchor R_ori``);
- ``lift_off``, ``full_out``: lift-off and full-out speeds as fractions of rated, from which
  :func:`vif_mujoco.studies.design.spring_design` gives ``k_s`` and ``F_pre``.

:meth:`DesignSpace.from_explore` puts an exploration's design into the space: the same
parameters and so the same runs (``explore``'s designs are the special case of the preset's
geometry and hub).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...errors import ParamError
from ...model import inertia
from ...model.params import Params
from ..design import MATERIALS, Design, scaled_pads, spring_design

#: The design variables, in the vector's order, with their units.
VARIABLES = {
    "material": "-", "d_so_m": "m", "l_s_m": "m", "R_oro_m": "m", "t_ring_m": "m",
    "r_iro_m": "m", "b_m": "m", "J_vif_min_kg_m2": "kg m^2", "J_hub_kg_m2": "kg m^2",
    "anchor": "-", "lift_off": "-", "full_out": "-",
}
#: The engine's own rotating inertia without any flywheel [kg m^2], per preset, where the
#: preset's ``engine.J_DE`` holds a fixed hub besides: the "rotating parts" of each preset's
#: ``engine.J_DE`` comment (docs/genset-sources.md, "The family of sets"). SOURCED from the
#: Perkins data sheets: genset-44kw 0.132 (1104D-44TG1), genset-2806c-e18tag3 2.31,
#: genset-4012-46tag3a 9.73, genset-4016tag2a 11.15. ASSUMPTION as the preset states it:
#: genset-c220 0.30 (the 1006TAG's 0.2996), and DERIVED from the family's scaling rule
#: (:mod:`vif_mujoco.model.genset.scaling`) split as a sourced sibling's: genset-404d-22tg
#: 0.06177, genset-4008tag2a 5.344. Elsewhere the preset's ``J_DE`` is taken as the engine's
#: own (no hub).
ENGINE_OWN_J = {"genset-44kw": 0.132, "genset-404d-22tg": 0.06177, "genset-c220": 0.30,
                "genset-2806c-e18tag3": 2.31, "genset-4008tag2a": 5.344,
                "genset-4012-46tag3a": 9.73, "genset-4016tag2a": 11.15}
#: Default bounds as factors of the preset's value (lower, upper), our assumption: half to one
#: and a half times the preset's sizes, so that the search spans designs around the paper's
#: without leaving what its model describes (thin rings, short sliders).
SIZE_FACTORS = (0.5, 1.5)
#: Default bounds of the speeds (fractions of rated): they hold explore's grid (0-0.95 and
#: 0.9-1.5) and some way beyond.
SPEED_BOUNDS = {"lift_off": (0.0, 1.2), "full_out": (0.5, 1.8)}
#: Default bounds of the anchor fraction: anchors from half the ring's inner radius to on it.
ANCHOR_BOUNDS = (0.5, 1.0)


@dataclass(frozen=True)
class DesignSpace:
    """The design space over a base parameter set (the acceptance scenario's, say).

    Attributes:
        base: parameters the designs vary (their flywheel, springs and engine inertia).
        J_engine_kg_m2: the engine's own inertia without flywheel or hub [kg m^2].
        bounds: per variable of :data:`VARIABLES`, ``(lower, upper)``.
        materials: slider densities by name [kg/m^3] (``material`` indexes them in order).
    """

    base: Params
    J_engine_kg_m2: float
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    materials: dict[str, float] = field(default_factory=lambda: dict(MATERIALS))

    def __post_init__(self):
        if not isinstance(self.base, Params):
            raise ParamError(f"base={self.base!r}: must be a vif_mujoco.Params")
        if not (math.isfinite(self.J_engine_kg_m2) and
                0 < self.J_engine_kg_m2 <= self.base.engine.J_DE):
            raise ParamError(f"space.J_engine_kg_m2 = {self.J_engine_kg_m2}: must be > 0 and at "
                             f"most engine.J_DE = {self.base.engine.J_DE}")
        bounds = {**default_bounds(self.base, self.J_engine_kg_m2, len(self.materials)),
                  **dict(self.bounds)}
        unknown = [k for k in bounds if k not in VARIABLES]
        if unknown:
            raise ParamError(f"space.bounds: unknown variable {unknown[0]!r}; known: "
                             f"{', '.join(VARIABLES)}")
        for k, (lo, hi) in bounds.items():
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParamError(f"space.bounds[{k!r}] = ({lo}, {hi}): need finite lower < upper")
        object.__setattr__(self, "bounds", {k: tuple(map(float, bounds[k])) for k in VARIABLES})

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds, in the order of :data:`VARIABLES`."""
        return np.array([self.bounds[k][0] for k in VARIABLES])

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds, in the order of :data:`VARIABLES`."""
        return np.array([self.bounds[k][1] for k in VARIABLES])

    def named(self, x) -> dict[str, float]:
        """The vector ``x`` by variable name."""
        x = np.asarray(x, dtype=float)
        if x.shape != (len(VARIABLES),):
            raise ParamError(f"design vector of shape {x.shape}: expected ({len(VARIABLES)},)")
        return dict(zip(VARIABLES, (float(v) for v in x), strict=True))

    def density(self, material: float) -> float:
        """The slider density of a ``material`` value [kg/m^3] (floored index, clipped)."""
        names = list(self.materials)
        i = min(max(int(math.floor(material)), 0), len(names) - 1)
        return self.materials[names[i]]

    def geometry(self, x) -> tuple[tuple[str, float], ...]:
        """The flywheel and hub overrides of ``x`` (no springs: they depend on the sliders)."""
        v = self.named(x)
        fw0, p0 = self.base.flywheel, self.base
        R_ori = v["R_oro_m"] - v["t_ring_m"]
        # The rods span the rings as in the preset: their length changes with the gap.
        span = (R_ori - v["r_iro_m"]) - (fw0.R_ori - fw0.r_iro)
        hub0 = p0.engine.J_DE - self.J_engine_kg_m2
        # The housing is judged as a constraint (its violation graded, constraints.housing),
        # not refused by the flywheel's own check: the design's R_housing is cleared.
        return (("flywheel.R_housing", 0.0), ("flywheel.rho_s", self.density(v["material"])),
                ("flywheel.d_so", v["d_so_m"]), ("flywheel.l_s", v["l_s_m"]),
                ("flywheel.R_oro", v["R_oro_m"]), ("flywheel.R_ori", R_ori),
                ("flywheel.r_iro", v["r_iro_m"]),
                ("flywheel.r_iri", fw0.r_iri * (v["r_iro_m"] / fw0.r_iro)),
                ("flywheel.b", v["b_m"]), ("flywheel.l_mr", fw0.l_mr + span),
                ("flywheel.l_sr", fw0.l_sr + span),
                ("flywheel.J_vif_min", v["J_vif_min_kg_m2"]),
                # J_DE + (hub - hub0): the preset's J_DE to the bit where the hub is the preset's.
                ("engine.J_DE", p0.engine.J_DE + (v["J_hub_kg_m2"] - hub0)),
                ("springs.R_i", v["anchor"] * R_ori))

    def values(self, x) -> tuple[tuple[str, float], ...]:
        """Every parameter override of design ``x``: geometry, hub, springs and stop pads.

        The pads are :func:`~vif_mujoco.studies.design.scaled_pads`, as in ``explore``.

        Raises:
            ParamError: if ``x`` is no valid VIF (rings out of order, no face cover, a lift-off
                speed at or above the full-out speed).
        """
        geo = self.geometry(x)
        q = self.base.with_values(geo)
        inertia.J_fc(q.flywheel)  # a face cover it cannot have: ParamError
        v = self.named(x)
        w = q.engine.omega_ref
        k_s, F_pre = spring_design(q, v["lift_off"] * w, v["full_out"] * w)
        return (*geo, ("springs.k_s", k_s), ("springs.F_pre", F_pre),
                *scaled_pads(self.base, inertia.slider_mass(q.flywheel)))

    def params(self, x, base: Params | None = None) -> Params:
        """Parameters of design ``x`` on ``base`` (default the space's base)."""
        return (base or self.base).with_values(self.values(x))

    def derived(self, p: Params) -> dict[str, float]:
        """What a design's parameters ``p`` are: inertias, springs and masses.

        ``J_min``, ``J_max``: the shaft's engine-side inertia (engine, hub and VIF) with the
        sliders in and out [kg m^2].
        """
        fw = p.flywheel
        hub = p.engine.J_DE - self.J_engine_kg_m2
        m_vif = inertia.vif_mass(fw)
        m_hub = hub_mass(p, hub)
        return {
            "rho_s": fw.slider_density, "m_s_kg": inertia.slider_mass(fw),
            "r_min_m": fw.r_min, "r_max_m": fw.r_max,
            "J_vif_max_kg_m2": inertia.J_vif_max(fw),
            "J_min_kg_m2": p.engine.J_DE + float(inertia.J_vif(fw, fw.r_min, fw.r_min)),
            "J_max_kg_m2": p.engine.J_DE + inertia.J_vif_max(fw),
            "k_s_N_m": p.springs.k_s, "F_pre_N": p.springs.F_pre, "R_i_m": p.R_i,
            "vif_mass_kg": m_vif, "hub_mass_kg": m_hub, "mass_kg": m_vif + m_hub,
        }

    def from_explore(self, d: Design) -> np.ndarray:
        """The vector of an exploration's design on the space's base (its geometry and hub).

        Raises:
            ParamError: if the design's slider density is not one of the space's materials.
        """
        names = [k for k, rho in self.materials.items() if rho == d.rho_s]
        if not names:
            raise ParamError(f"design {d.index}: slider density {d.rho_s} kg/m^3 is none of "
                             f"the space's materials ({', '.join(self.materials)})")
        fw, p = self.base.flywheel, self.base
        v = {"material": float(list(self.materials).index(names[0])), "d_so_m": fw.d_so,
             "l_s_m": fw.l_s, "R_oro_m": fw.R_oro, "t_ring_m": fw.R_oro - fw.R_ori,
             "r_iro_m": fw.r_iro, "b_m": fw.b, "J_vif_min_kg_m2": fw.J_vif_min,
             "J_hub_kg_m2": p.engine.J_DE - self.J_engine_kg_m2, "anchor": p.R_i / fw.R_ori,
             "lift_off": d.lift_off, "full_out": d.full_out}
        return np.array([v[k] for k in VARIABLES])

    def clip(self, x) -> np.ndarray:
        """``x`` within the bounds."""
        return np.clip(np.asarray(x, dtype=float), self.lower, self.upper)


def hub_mass(p: Params, J_hub: float) -> float:
    """Mass of the fixed hub of inertia ``J_hub`` [kg m^2] [kg].

    Our assumption: a plain steel rim of the VIF's outer radius and width
    (:func:`vif_mujoco.model.inertia.rim_mass`), the lightest hub that fits beside it.
    ``inf`` if no such rim reaches ``J_hub`` (the hub does not fit); 0 for no hub.
    """
    if J_hub <= 0:
        return 0.0
    try:
        return inertia.rim_mass(p.flywheel, J_hub)
    except ParamError:
        return math.inf


def default_bounds(p: Params, J_engine: float, n_materials: int) -> dict:
    """The default bounds around ``p``'s flywheel (:data:`SIZE_FACTORS`, :data:`SPEED_BOUNDS`)."""
    fw = p.flywheel
    lo, hi = SIZE_FACTORS

    def around(v: float) -> tuple[float, float]:
        return lo * v, hi * v

    hub0 = p.engine.J_DE - J_engine
    J_max0 = inertia.J_vif_max(fw)
    return {
        "material": (0.0, float(n_materials)), "d_so_m": around(fw.d_so),
        "l_s_m": around(fw.l_s), "R_oro_m": around(fw.R_oro),
        "t_ring_m": around(fw.R_oro - fw.R_ori), "r_iro_m": around(fw.r_iro),
        "b_m": around(fw.b), "J_vif_min_kg_m2": around(fw.J_vif_min),
        "J_hub_kg_m2": (0.0, hi * max(hub0, J_max0)), "anchor": ANCHOR_BOUNDS,
        **SPEED_BOUNDS,
    }


def space_for(engine: str, base: Params, *, bounds: dict | None = None,
              J_engine_kg_m2: float | None = None) -> DesignSpace:
    """The design space of an engine preset on ``base`` (:data:`ENGINE_OWN_J` by default)."""
    J = J_engine_kg_m2 if J_engine_kg_m2 is not None else ENGINE_OWN_J.get(engine,
                                                                           base.engine.J_DE)
    return DesignSpace(base, J, dict(bounds or {}))
