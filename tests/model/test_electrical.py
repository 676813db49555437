"""The electrical side (model/genset/electrical.py) against closed forms and an independent solve.

Per unit on the alternator's rating. The network is checked against numpy's solve of the dq
equations written out again here; the load kinds against ``P = V^2 R/|Z|^2``; the AVR's steady
state and its roll-off against the reference they must hold; the q-axis damper against its
time constant.
"""

import math

import numpy as np
import pytest

from vif_mujoco import ParamError, Params
from vif_mujoco.model.genset import electrical as el

SET = Params().replace(**{
    "alternator.S_rated_kVA": 230.0, "alternator.P_rated_kW": 184.0, "load.kind": "impedance",
    "engine.T_rated": 1200.0, "avr.knee_Hz": 47.0, "avr.slope": 2.0})
C = el.constants(SET)
TS = 1e-3
#: Round-off of the network's few operations, relative.
NET_RTOL = 1e-12
#: The AVR's integral reaches the reference to this [pu] after 20 s (its slowest closed-loop
#: mode decays in well under a second for the default gains).
AVR_TOL_PU = 1e-6


def _solve(psi_d, psi_q, w, R, X, x_q2):
    """The dq equations of the module docstring, solved as a 2x2 linear system."""
    a = SET.alternator
    r = R + a.r_a
    A = np.array([[r, -(w * X + w * x_q2)], [w * X + w * a.x_d_t, r]])
    i_d, i_q = np.linalg.solve(A, [w * psi_q, w * psi_d])
    v = complex(R * i_d - w * X * i_q, w * X * i_d + R * i_q)
    return abs(v), i_d, i_q, r * (i_d**2 + i_q**2), R * (i_d**2 + i_q**2)


@pytest.mark.parametrize("w", [1.0, 0.8, 0.3])
@pytest.mark.parametrize(("R", "X"), [(1.25, 0.0), (1.0, 0.75), (40.0, 30.0)])
@pytest.mark.parametrize("psi_q", [0.0, 0.1])
def test_the_network_is_the_dq_equations_solved(w, R, X, psi_q):
    got = el.network(C, 1.05, psi_q, w, R, X, C[el.E_XQS])
    np.testing.assert_allclose(got, _solve(1.05, psi_q, w, R, X, C[el.E_XQS]), rtol=NET_RTOL)


def test_an_open_circuit_carries_nothing_and_shows_the_emf():
    v, i_d, i_q, p_gap, p = el.network(C, 1.1, 0.0, 0.9, math.inf, 0.0, C[el.E_XQS])
    assert v == pytest.approx(0.99) and i_d == i_q == p_gap == p == 0.0


@pytest.mark.parametrize("pf", [1.0, 0.8])
@pytest.mark.parametrize("share", [0.5, 1.0])
def test_an_impedance_load_draws_its_share_of_rated_power_at_rated_voltage(pf, share):
    c = el.constants(SET.replace(**{"load.power_factor": pf}))
    R, X = el.load_impedance(c, share, v_prev=0.3)  # an impedance ignores the voltage it saw
    z2 = R * R + X * X
    assert R / math.sqrt(z2) == pytest.approx(pf, rel=1e-12)
    # P = V^2 R / |Z|^2 at V = 1: share * P_rated / S_rated.
    assert R / z2 == pytest.approx(share * 184.0 / 230.0, rel=1e-12)


def test_an_impedance_loads_torque_falls_as_the_voltage_squared():
    # At a fixed speed the network is linear in the EMF: the torque P_gap S/omega + T_loss
    # scales with V^2 (the loss torque apart).
    c = el.constants(SET.replace(**{"alternator.P_loss_kW": 3.0}))
    R, X = el.load_impedance(c, 1.0, 1.0)
    omega = 0.95 * SET.engine.omega_ref
    torques, volts = [], []
    for psi in (1.0, 0.8, 0.5):
        s = [psi, 0.0, 0.0, 0.0, 1.0, 0.0]
        torques.append(el.sample(c, s, 1.0, omega, TS))
        volts.append(el.network(c, psi, 0.0, 0.95, R, X, c[el.E_XQS])[0])
    loss = 3000.0 / SET.engine.omega_ref
    gaps = np.array(torques) - loss
    np.testing.assert_allclose(gaps / np.array(volts) ** 2, gaps[0] / volts[0] ** 2, rtol=1e-12)


def test_a_constant_power_load_holds_its_power_down_to_0_7_pu():
    c = el.constants(SET.replace(**{"load.kind": "power"}))
    for v in (1.0, 0.85, 0.7, 0.5):
        R, X = el.load_impedance(c, 1.0, v)
        drawn = v * v * R / (R * R + X * X)
        expected = 184.0 / 230.0 * (1.0 if v >= el.POWER_LOAD_V_MIN else (v / 0.7) ** 2)
        assert drawn == pytest.approx(expected, rel=1e-12), v


def test_the_steady_state_is_at_the_reference_and_stays_there():
    s = [0.0] * el.N_ESTATE
    el.initial_state(C, 0.8, 1.0, s)
    assert s[el.S_V] == pytest.approx(1.0, rel=NET_RTOL)
    start = list(s)
    for _ in range(1000):
        el.sample(C, s, 0.8, SET.engine.omega_ref, TS)
    np.testing.assert_allclose(s[:el.N_DYN], start[:el.N_DYN], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("w", [1.0, 0.9, 0.8])
def test_the_avr_regulates_to_its_rolled_off_reference_in_the_steady_state(w):
    # Knee 47 Hz, slope 2 (twice volts per hertz): at 45 Hz the reference is
    # 1 - 2 (47 - 45)/50 = 0.92; at 40 Hz 0.72; above the knee 1.
    expected = 1.0 - 2.0 * max(0.0, 47.0 - 50.0 * w) / 50.0
    assert el.voltage_reference(C, w) == pytest.approx(expected, rel=1e-12)
    s = [0.0] * el.N_ESTATE
    el.initial_state(C, 0.0, 1.0, s)
    for _ in range(20_000):
        el.sample(C, s, 0.6, w * SET.engine.omega_ref, TS)
    el.sample(C, s, 0.6, w * SET.engine.omega_ref, TS)
    assert s[el.S_V] == pytest.approx(expected, abs=AVR_TOL_PU)
    # ... and the field in equilibrium: E = psi_d + (x_d - x'_d) i_d.
    R, X = el.load_impedance(C, 0.6, s[el.S_V])
    i_d = el.network(C, s[el.S_PSI], s[el.S_PSIQ], w, R, X, C[el.E_XQS])[1]
    a = SET.alternator
    assert s[el.S_EFD] == pytest.approx(s[el.S_PSI] + (a.x_d - a.x_d_t) * i_d, rel=1e-6)


def test_the_q_axis_damper_holds_its_flux_then_settles_with_its_time_constant():
    # A load switched on at no load: psi_q starts at 0 (no q current before) and tends to
    # (x_q - x''_q) i_q. With the field's flux held (T'do made huge) and the speed held, the
    # gap closes exponentially, at least as fast as exp(-t/T''qo) (i_q falls as psi_q grows,
    # which only quickens it).
    c = list(C)
    c[el.E_KI], c[el.E_KP], c[el.E_TD0] = 1e-9, 0.0, 1e9
    s = [0.0] * el.N_ESTATE
    el.initial_state(c, 0.0, 1.0, s)
    psi_q = []
    for _ in range(1000):
        el.sample(c, s, 1.0, SET.engine.omega_ref, TS)
        psi_q.append(s[el.S_PSIQ])
    T = SET.alternator.T_q0_s
    # The first step moves psi_q by Ts/T''qo of its target (x_q - x''_q) i_q.
    R, X = el.load_impedance(c, 1.0, 1.0)
    i_q0 = el.network(c, 1.0, 0.0, 1.0, R, X, c[el.E_XQS])[2]
    target = (SET.alternator.x_q - SET.alternator.x_q_s) * i_q0
    assert psi_q[0] == pytest.approx(target * TS / T, rel=0.05)
    # After 5 T''qo the damper has settled to within exp(-5) = 0.7 % of where it goes.
    i = int(5 * T / TS)
    assert abs(psi_q[i] - psi_q[-1]) < math.exp(-5) * abs(psi_q[-1])


def test_the_damper_keeps_the_first_voltage_below_the_emf():
    # Behind X''q a resistive load's voltage dips at once; the one-axis model (no damper)
    # would put it above the EMF (the q axis at x_q at once).
    R, X = el.load_impedance(C, 1.0, 1.0)
    with_damper = el.network(C, 1.0, 0.0, 1.0, R, X, C[el.E_XQS])[0]
    one_axis = el.network(C, 1.0, 0.0, 1.0, R, X, C[el.E_XQ])[0]
    assert with_damper < 1.0 < one_axis


def test_an_electrical_load_without_an_alternator_is_refused():
    with pytest.raises(ParamError, match="needs an alternator"):
        Params().replace(**{"load.kind": "power"})
    with pytest.raises(ParamError, match="load.power_factor"):
        SET.replace(**{"load.power_factor": 1.2})
    with pytest.raises(ParamError, match="x_q_s"):
        SET.replace(**{"alternator.x_q_s": 0.9})
