"""The discrete governor: delay, hold command, Eq. 12, scalar/array equivalence."""

import numpy as np
import pytest

from vif_mujoco.model.governor import Governor, engine_torque, hold_command
from vif_mujoco.model.params import Params


def test_rated_point_gives_rated_torque_and_holding_command():
    p = Params()
    gov = Governor(p)
    T_de, u = gov.step(p.engine.omega_ref, p.engine.x0)
    assert T_de == pytest.approx(p.engine.d)
    assert u == pytest.approx(hold_command(p))
    # Eq. 11 at rest: the actuator force balances the spindle spring at x0.
    t = p.throttle
    assert t.k_G * t.R_a * u == pytest.approx(t.K_stvs * p.engine.x0)


def test_engine_torque_eq12():
    p = Params()
    assert engine_torque(p, 140.0, 0.004) == pytest.approx(
        15.042 - 2.095 * (150 - 140) - 1245 * (0.005 - 0.004))


def test_command_is_delayed_by_whole_samples():
    p = Params().replace(**{"sim.timestep": 5e-4, "governor.delay": 2e-3})
    gov = Governor(p)
    assert gov.n_delay == 4
    ref = p.engine.omega_ref
    outs = [gov.step(ref - (1.0 if k >= 1 else 0.0), p.engine.x0)[1] for k in range(8)]
    u0 = hold_command(p)
    assert outs[:5] == pytest.approx([u0] * 5)  # the step at sample 1 appears at sample 5
    p_kick = p.governor.Kp * 1.0 + p.governor.Kd * 1.0 / gov.Ts + p.governor.Ki * 1.0 * gov.Ts
    assert outs[5] == pytest.approx(u0 + p_kick)


def test_stacked_governor_matches_scalar_governors():
    ps = [Params().replace(**{"governor.Kp": kp}) for kp in (0.2, 0.8, 3.0)]
    scalar = [Governor(p) for p in ps]
    stacked = Governor.stack(ps)
    rng = np.random.default_rng(0)
    for _ in range(20):
        w = 150 + rng.normal(size=3)
        x = 0.005 + 1e-4 * rng.normal(size=3)
        Ts, us = stacked.step(w, x)
        for i, g in enumerate(scalar):
            T, u = g.step(w[i], x[i])
            assert Ts[i] == T and us[i] == u


def test_interp_held_is_numpys_interp_to_the_bit():
    from vif_mujoco.model.governor import interp_held

    xp = np.array([0.0, 80.0, 100.0, 120.0, 140.0, 160.0, 200.0])
    fp = np.array([100.0, 250.0, 300.0, 330.0, 345.0, 348.0, 300.0])
    rng = np.random.default_rng(0)
    # Inside, beyond both ends and on every node.
    for x in [*rng.uniform(-20.0, 220.0, 2000), *xp, -1e300, 1e300]:
        assert interp_held(x, xp, fp) == np.interp(x, xp, fp), x
    assert interp_held(150.0, tuple(xp), tuple(fp)) == np.interp(150.0, xp, fp)
    assert np.isnan(interp_held(float("nan"), xp, fp))
