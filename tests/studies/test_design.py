"""Design exploration: spring designs against the spring module's closed forms, the Pareto
front on known sets, and the evaluation of outcomes with known metrics."""

import math

import numpy as np
import pytest

from vif_mujoco.backends import mjcf
from vif_mujoco.errors import ParamError
from vif_mujoco.model import inertia, springs
from vif_mujoco.model.presets import preset_params
from vif_mujoco.runs.runner import Outcome
from vif_mujoco.studies import design

# Two closed forms of the same equilibrium (springs.r_eq, springs.lift_off_speed) against the
# design formulas: they differ by round-off only.
CLOSED_FORM_RTOL = 1e-9

P = preset_params("genset-44kw")
W = P.engine.omega_ref


@pytest.mark.parametrize("lo, out", [(0.0, 1.1), (0.8, 0.95), (0.95, 1.0)])
@pytest.mark.parametrize("rho_s", [2700.0, 17500.0])
def test_spring_design_lifts_off_and_reaches_the_outer_ring_where_asked(lo, out, rho_s):
    q = P.replace(**{"flywheel.rho_s": rho_s})
    k, F = design.spring_design(q, lo * W, out * W)
    d = q.replace(**{"springs.k_s": k, "springs.F_pre": F})
    assert springs.lift_off_speed(d) == pytest.approx(lo * W, rel=CLOSED_FORM_RTOL, abs=1e-9)
    fw = d.flywheel
    # Just below full-out the sliders are short of the outer ring; at it they touch it.
    assert springs.r_eq(d, out * W * (1 - 1e-6)) < fw.r_max
    assert springs.r_eq(d, out * W) == pytest.approx(fw.r_max, rel=CLOSED_FORM_RTOL)
    # Between the two speeds the sliders are free, and move outwards with the speed.
    mid = np.linspace(max(lo, 0.01) * W, out * W, 50)[1:-1]
    r = springs.r_eq(d, mid)
    assert np.all(np.diff(r) > 0) and np.all(r > fw.r_min) and np.all(r < fw.r_max)


def test_spring_design_refuses_a_lift_off_at_or_above_full_out():
    with pytest.raises(ParamError, match="lift-off speed"):
        design.spring_design(P, W, W)


@pytest.mark.parametrize("field, value, match", [
    ("lift_off", (-0.1,), r"design\.lift_off\[0\]"),
    ("full_out", (0.0,), r"design\.full_out\[0\]"),
    ("rho_s", (math.nan,), r"design\.rho_s\[0\]"),
    ("spring_limit_N", -1.0, r"design\.spring_limit_N"),
    ("full_out", (), r"design\.full_out"),
])
def test_bad_grids_are_refused_naming_the_field(field, value, match):
    with pytest.raises(ParamError, match=match):
        design.DesignGrid(**{field: value})


def test_a_grid_with_no_lift_off_below_full_out_is_refused():
    with pytest.raises(ParamError, match="no design"):
        design.DesignGrid(lift_off=(1.0,), full_out=(0.9,))


def test_designs_are_every_pair_with_lift_off_below_full_out():
    grid = design.DesignGrid(lift_off=(0.0, 0.9, 1.0), full_out=(0.95, 1.1), rho_s=(7850.0,))
    ds = design.designs(P, grid)
    assert [(d.lift_off, d.full_out) for d in ds] == [(0.0, 0.95), (0.0, 1.1), (0.9, 0.95),
                                                       (0.9, 1.1), (1.0, 1.1)]
    assert [d.index for d in ds] == list(range(5))
    assert all(d.m_s_kg == pytest.approx(inertia.slider_mass(P.flywheel)) for d in ds)


def test_scaled_pads_keep_the_pad_mode_of_the_presets_slider():
    m0 = inertia.slider_mass(P.flywheel)
    # The preset's own slider: its pads to the bit.
    assert design.scaled_pads(P, m0) == (("stops.K_pad", P.stops.K_pad),
                                         ("stops.R_pad", P.stops.R_pad))
    for rho in design.MATERIALS.values():
        q = P.replace(**{"flywheel.rho_s": rho})
        m = inertia.slider_mass(q.flywheel)
        d = q.with_values(design.scaled_pads(P, m))
        # Natural frequency sqrt(K/m) and damping ratio R/(2 sqrt(K m)) of the pad: the preset's.
        assert math.sqrt(d.stops.K_pad / m) == pytest.approx(math.sqrt(P.stops.K_pad / m0),
                                                              rel=CLOSED_FORM_RTOL)
        assert (d.stops.R_pad / (2 * math.sqrt(d.stops.K_pad * m))
                == pytest.approx(P.stops.R_pad / (2 * math.sqrt(P.stops.K_pad * m0)),
                                 rel=CLOSED_FORM_RTOL))
        # ... so no explored material needs a finer step than the preset's.
        assert mjcf.with_stable_timestep(d).sim.timestep == P.sim.timestep


def test_every_design_carries_its_scaled_pads():
    grid = design.DesignGrid()
    for d in design.designs(P, grid):
        assert dict(d.values)["stops.K_pad"] == dict(design.scaled_pads(P, d.m_s_kg))[
            "stops.K_pad"]
        assert dict(d.values)["stops.R_pad"] == pytest.approx(P.stops.R_pad * d.m_s_kg
                                                              / inertia.slider_mass(P.flywheel),
                                                              rel=CLOSED_FORM_RTOL)


def test_pareto_front_of_a_known_set():
    pts = np.array([[1.0, 5.0], [2.0, 2.0], [5.0, 1.0], [3.0, 3.0], [2.0, 2.0], [1.0, np.nan],
                    [6.0, 6.0], [1.0, math.inf]])
    front = design.pareto_mask(pts)
    # [3,3] and [6,6] are dominated by [2,2]; the two [2,2] do not dominate each other; a nan
    # row is never on the front; [1, inf] is dominated by [1, 5].
    assert front.tolist() == [True, True, True, False, True, False, False, False]


def test_mass_matched_fif_has_the_inertia_of_a_rim_of_the_vif_mass():
    J_DE = design.mass_matched_J_DE(P)
    fw = P.flywheel
    rim = inertia.rim_inertia(fw, inertia.vif_mass(fw))
    assert J_DE + inertia.J_vif_max(fw) == pytest.approx(P.engine.J_DE + rim, rel=1e-12)


def test_helical_spring_capacity_is_the_wahl_corrected_torsion_formula():
    # d = 12 mm, D = 60 mm: C = 5, K_w = 19/16 + 0.123; F = tau pi d^3 / (8 D K_w).
    K_w = 19 / 16 + 0.615 / 5
    hand = 600e6 * math.pi * 0.012**3 / (8 * 0.060 * K_w)
    assert design.helical_spring_capacity(0.012, 0.060, 600e6) == pytest.approx(hand, rel=1e-12)
    assert design.DEFAULT_SPRING_LIMIT_N == pytest.approx(hand, rel=1e-12)
    # A thicker wire carries more: the force grows nearly with d^3 at a fixed coil.
    assert design.helical_spring_capacity(0.014, 0.060, 600e6) > 1.5 * hand


def _metrics(dip=10.0, rec=2.0, irr=0.01, start=1.5, impacts=0.0, force=100.0):
    steps = {}
    for i, (before, after, r, dev) in enumerate([(0, 150, rec, -dip), (150, 0, 0.5 * rec, 4.0)],
                                                1):
        steps.update({f"step{i}_T_before_Nm": before, f"step{i}_T_after_Nm": after,
                      f"step{i}_recovery_s": r, f"step{i}_dev_pct": dev})
    return {**steps, "dip_max_pct": dip, "irregularity": irr, "irregularity_gen": irr / 2,
            "startup_reach_s": start, "starter_energy_J": 1000.0, "iso_class": "G2",
            "stop_impacts": impacts, "F_spring_max_N": force}


def test_evaluate_reads_objectives_and_constraints_from_the_metrics():
    grid = design.DesignGrid(lift_off=(0.0,), full_out=(0.9, 1.1, 1.3, 1.5),
                             rho_s=(7850.0,), spring_limit_N=1000.0)
    pl = design.plan(grid=grid)
    by_design = {0: _metrics(dip=8.0, irr=0.02),          # on the front (best dip)
                 1: _metrics(dip=9.0, irr=0.01),          # on the front (best irregularity)
                 2: _metrics(dip=7.0, impacts=2.0),       # best dip, but hits the stops
                 3: _metrics(dip=9.5, irr=0.03, force=2000.0)}  # too much spring force
    outcomes = []
    for job, tag in zip(pl.jobs, pl.tags, strict=True):
        scenario, kind, key = tag
        m = by_design[key] if kind == "vif" else _metrics(dip=12.0, irr=0.015)
        outcomes.append(Outcome(job.index, "ok", "", m))
    ex = design.evaluate(pl, outcomes)
    rows = {r["index"]: r for r in ex.rows}
    assert rows[0]["dip_pct"] == 8.0 and rows[0]["fif_dip_pct"] == 12.0
    assert rows[0]["recovery_s"] == 2.0  # the longest of the steps' recoveries
    assert rows[0]["rise_pct"] == 4.0
    # stop_impacts add over the two operating scenarios (acceptance, irregularity).
    assert rows[2]["stop_impacts"] == 4.0
    assert [rows[i]["feasible"] for i in range(4)] == [True, True, False, False]
    assert [rows[i]["pareto"] for i in range(4)] == [True, True, False, False]
    assert ex.best("dip_pct")["index"] == 0
    assert ex.best("irregularity")["index"] == 1


def test_a_failed_run_makes_its_design_infeasible_and_says_why():
    grid = design.DesignGrid(lift_off=(0.0,), full_out=(1.1,), rho_s=(7850.0,))
    pl = design.plan(grid=grid)
    outcomes = [Outcome(j.index, "unstable", "diverged") if t == ("startup", "vif", 0)
                else Outcome(j.index, "ok", "", _metrics()) for j, t in zip(pl.jobs, pl.tags,
                                                                             strict=True)]
    (row,) = design.evaluate(pl, outcomes).rows
    assert row["failed"] == "unstable" and not row["feasible"] and not row["pareto"]
    assert math.isnan(row["startup_s"])
