"""The analytic right-hand side: each engine-physics term against its formula, the paper's
arithmetic untouched with every feature off."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from vif_mujoco import Params
from vif_mujoco.backends import plant
from vif_mujoco.model import inertia, springs
from vif_mujoco.model.start import initial_state

# Every term below is the same arithmetic written twice; only the order of operations differs.
ROUNDOFF = 1e-12

P = Params()
FULL = P.replace(**{
    "engine.orders": [2.0, 4.0], "engine.order_torques": [300.0, 100.0],
    "engine.order_phases": [0.3, -1.0], "engine.order_gains": [0.5, 0.0],
    "engine.tau_T": 0.05, "driveline.J_gen": 0.4, "driveline.k_c": 2e4, "driveline.c_c": 5.0,
    "springs.F_pre": 500.0, "throttle.x_min": 0.0, "throttle.x_max": 0.01, "sim.timestep": 5e-4})


def _dy(p, y, T_de=20.0, u=5.0, T_load=30.0, T_st=0.0, flywheel="vif"):
    c = plant.constants(p, flywheel)
    out = [0.0] * plant.n_states(c)
    plant.derivatives(c, list(y), T_de, u, T_load, T_st, out)
    return c, out


def test_extra_states_only_where_a_lag_or_a_coupling_needs_them():
    assert plant.n_states(plant.constants(P)) == P.n_states == 8
    assert plant.n_states(plant.constants(FULL)) == FULL.n_states == 11
    assert P.replace(**{"engine.orders": [2.0], "engine.order_torques": [1.0],
                        "engine.order_phases": [0.0]}).n_states == 8


def test_order_pulses_are_the_sum_of_cosines_with_the_torque_gain():
    c = plant.constants(FULL)
    th, T_mean = 0.7, 120.0
    expected = ((300.0 + 0.5 * T_mean) * math.cos(2 * th + 0.3)
                + 100.0 * math.cos(4 * th - 1.0))
    assert plant.order_torque(c, th, T_mean) == pytest.approx(expected, abs=ROUNDOFF)


def test_lag_coupling_and_load_on_the_generator():
    y = initial_state(FULL, "vif")
    y[8], y[9], y[10] = 50.0, -0.01, y[1] - 2.0
    c, dy = _dy(FULL, y, T_de=80.0, T_load=30.0)
    assert dy[8] == pytest.approx((80.0 - 50.0) / 0.05)
    T_c = 2e4 * (y[0] - y[9]) + 5.0 * (y[1] - y[10])
    assert dy[9] == y[10] and dy[10] == pytest.approx((T_c - 30.0) / 0.4)
    J = c[plant.C_J0] + c[plant.C_M] * (y[2] ** 2 + y[4] ** 2)
    torque = 50.0 + plant.order_torque(c, y[0], 50.0) - P.friction.C_F * y[1] - T_c
    assert dy[1] == pytest.approx(torque / J)  # the sliders rest: no momentum exchange


def test_a_rigid_generator_is_lumped_on_the_shaft():
    p = P.replace(**{"driveline.J_gen": 0.4})
    assert (plant.constants(p)[plant.C_J0] - plant.constants(P)[plant.C_J0]
            == pytest.approx(0.4, abs=ROUNDOFF))
    assert p.n_states == 8


def test_preload_pulls_with_its_tension_on_the_inner_ring():
    p = P.replace(**{"springs.F_pre": 500.0})
    c = plant.constants(p)
    fw, m = p.flywheel, inertia.slider_mass(p.flywheel)
    L0 = springs.natural_length(p)
    a = plant.slider_accel(c, 0.0, fw.r_min + 1e-6, 0.0, 0.0)
    pull = 2 * (500.0 + p.springs.k_s * (math.hypot(p.R_i, fw.r_min + 1e-6) - L0)) * \
        (fw.r_min + 1e-6) / math.hypot(p.R_i, fw.r_min + 1e-6)
    assert a == pytest.approx(-pull / m, rel=1e-9)
    assert springs.spring_force(p, fw.r_min) == pytest.approx(500.0)


def test_preloaded_sliders_stay_on_the_inner_ring_below_lift_off():
    p = P.replace(**{"springs.F_pre": 500.0})
    fw, m = p.flywheel, inertia.slider_mass(p.flywheel)
    w_lift = springs.lift_off_speed(p)
    assert w_lift == pytest.approx(math.sqrt(2 * 500.0 / (m * springs.natural_length(p))))
    assert springs.r_eq(p, 0.99 * w_lift) == fw.r_min
    w = 1.5 * w_lift
    r = brentq(lambda r: m * w * w * r - springs.radial_force(p, r), fw.r_min + 1e-12, fw.r_max)
    assert springs.r_eq(p, w) == pytest.approx(r, rel=1e-9)


def test_the_spindle_stops_push_back_with_the_pad_law():
    y = initial_state(FULL, "vif")
    y[6], y[7] = 0.0105, 0.02  # 0.5 mm past x_max, moving out
    _, dy = _dy(FULL, y, u=0.0)
    t = FULL.throttle
    force = -(t.K_stop * 0.0005 + t.R_stop * 0.02) - t.R_tvs * 0.02 - t.K_stvs * 0.0105
    assert dy[7] == pytest.approx(force / t.m_tvs)


def test_with_everything_off_the_paper_arithmetic_is_unchanged():
    # The same derivative the paper model had: Eq. 8 and Eq. 11 by hand.
    y = np.array([0.2, 140.0, 0.15, 0.01, 0.16, -0.02, 0.004, 0.001])
    c, dy = _dy(P, y)
    J = c[plant.C_J0] + c[plant.C_M] * (y[2] ** 2 + y[4] ** 2)
    torque = 20.0 - 30.0 - P.friction.C_F * y[1] - 2 * c[plant.C_M] * (
        y[2] * y[3] + y[4] * y[5]) * y[1]
    assert dy[1] == pytest.approx(torque / J, rel=ROUNDOFF)
    t = P.throttle
    assert dy[7] == pytest.approx((t.k_G * t.R_a * 5.0 - t.R_tvs * y[7] - t.K_stvs * y[6])
                                  / t.m_tvs, rel=ROUNDOFF)


def test_a_partial_lag_feeds_its_share_and_passes_the_rest_at_once():
    # beta = 0.29: the shaft gets (1 - beta) T_cmd + L, the lag beta T_cmd, rising with tau_T
    # (0.05 s) while beta T_cmd >= L, falling with tau_T_down (0.01 s) below.
    p = FULL.replace(**{"engine.lag_share": 0.29, "engine.tau_T_down": 0.01})
    y = initial_state(p, "vif")
    y[8], y[9], y[10] = 50.0, -0.01, y[1] - 2.0
    for T_de, tau in ((80.0, 0.01), (300.0, 0.05)):
        c, dy = _dy(p, y, T_de=T_de, T_load=30.0)
        assert dy[8] == pytest.approx((0.29 * T_de - 50.0) / tau, rel=ROUNDOFF)
        T_shaft = 0.71 * T_de + 50.0
        assert plant.shaft_torque(c, y, T_de) == pytest.approx(T_shaft, rel=ROUNDOFF)
        T_c = 2e4 * (y[0] - y[9]) + 5.0 * (y[1] - y[10])
        J = c[plant.C_J0] + c[plant.C_M] * (y[2] ** 2 + y[4] ** 2)
        torque = T_shaft + plant.order_torque(c, y[0], T_shaft) - P.friction.C_F * y[1] - T_c
        assert dy[1] == pytest.approx(torque / J, rel=ROUNDOFF)
    # The whole torque lagged: the state alone, the command into the lag unscaled.
    c = plant.constants(FULL)
    assert plant.shaft_torque(c, y, 80.0) == 50.0 and plant.lag_input(c, 80.0) == 80.0
