"""The sampled linear governor loop against the simulators: stability limits and margins."""

import math

import numpy as np
import pytest
from references import GENSET_44KW_BEFORE

from vif_mujoco import Params
from vif_mujoco.analysis import control
from vif_mujoco.backends.batch import simulate_batch
from vif_mujoco.backends.compiled import run_compiled
from vif_mujoco.model.presets import preset_params, resolve

W_REF = 150.0


def _diverges(res) -> bool:
    return isinstance(res, Exception) or np.abs(res.omega_rad_s - W_REF).max() > W_REF


def _settles(res) -> bool:
    return not isinstance(res, Exception) and np.abs(res.omega_rad_s - W_REF).max() < 0.1 * W_REF


def test_linear_stability_limit_matches_simulated_divergence(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs the diverging run's warnings to ./MUJOCO_LOG.TXT
    # Cross-check: the sampled linear FIF loop's J_DE limit against MuJoCo runs either side.
    p = preset_params("genset").replace(**{"sim.duration": 10.0})
    limit = control.stability_limit_J_DE(p)
    assert 0.5 < limit < 5.0
    below, above = (p.replace(**{"engine.J_DE": f * limit}) for f in (0.8, 1.25))
    out_below, out_above = simulate_batch([below, above], flywheel="fif")
    assert _diverges(out_below) and _settles(out_above)
    # The paper's engine is unstable at its own inertia: no limit exists.
    assert math.isnan(control.stability_limit_J_DE(Params()))
    assert control.spectral_radius(Params()) > 1.0


def test_dead_time_and_lag_enter_the_linear_loop_as_simulated():
    # A loop made unstable by a dead time and a torque lag, and stable without them: both the
    # linear model and the compiled simulation must say so.
    p = preset_params("genset").replace(**{"engine.J_DE": 4.0, "sim.duration": 8.0})
    slow = p.replace(**{"engine.T_d": 0.02, "engine.tau_T": 0.05})
    assert control.spectral_radius(p) < 1.0 < control.spectral_radius(slow)
    fine, bad = run_compiled([p, slow], flywheel="fif")
    assert _settles(fine) and _diverges(bad)


def _grows(res) -> bool:
    """Whether the speed's oscillation after a small load step grows (or the run diverged)."""
    if isinstance(res, Exception):
        return True
    t, w = res.time_s, res.omega_rad_s

    def swing(t0, t1):
        m = (t >= t0) & (t <= t1)
        return np.ptp(w[m])

    return swing(6.0, 8.0) > swing(1.0, 3.0)


@pytest.mark.parametrize("name", ["genset-c220", "genset-light", "genset-4008tag2a"])
def test_delay_margin_is_the_first_destabilising_delay(name):
    # Cross-check of the doubling-then-bisection search against a scan of every extra delay.
    p = preset_params(name)
    s = control.summarize(p)
    Ts = p.sample_period
    margin = round(s.delay_margin_s / Ts)
    stable = [control.spectral_radius(p, extra_delay=d) < 1.0 for d in range(margin + 2)]
    assert all(stable[:margin + 1]) and not stable[margin + 1]


def test_margins_bracket_the_simulated_edge():
    # Just either side of each margin the growth is slow: compare the oscillation's swing early
    # and late after a small load step instead of waiting for a divergence.
    p = preset_params("genset").replace(**{"engine.J_DE": 4.0, "sim.duration": 8.0,
                                           "load.times": [0.0, 0.5], "load.torques": [0.0, 20.0]})
    s = control.summarize(p)
    assert s.spectral_radius < 1.0 and 1.0 < s.gain_margin < 1e3 and s.delay_margin_s > 0
    Ts = p.sample_period
    inside = p.replace(**{"governor.delay": p.governor.delay + s.delay_margin_s})
    outside = p.replace(**{"governor.delay": p.governor.delay + s.delay_margin_s + Ts})
    scaled = {k: 1.1 * getattr(p.governor, k) * s.gain_margin for k in ("Kp", "Ki", "Kd")}
    too_much = p.replace(**{f"governor.{k}": v for k, v in scaled.items()})
    just_under = {k: 0.9 * getattr(p.governor, k) * s.gain_margin for k in ("Kp", "Ki", "Kd")}
    enough = p.replace(**{f"governor.{k}": v for k, v in just_under.items()})
    a, b, c, d = run_compiled([inside, outside, too_much, enough], flywheel="fif")
    assert not _grows(a) and _grows(b) and _grows(c) and not _grows(d)


# --- a lag on part of the torque (engine.lag_share) --------------------------------------------

# genset-44kw (as it was before the generating set's model: references.GENSET_44KW_BEFORE, the
# lag this test is about) made linear about its rated point: no firing pulses, a rigid coupling, no
# starter, one time constant both ways (the linear model takes the build-up lag), no load. It
# starts D rad/s above rated with everything in the steady state of that speed
# (model.start.initial_state): the lag at its share of Eq. 12's torque, the delay lines full, the
# integral zero. The linear model's state then is domega = D, dL = beta c D, e_prev = -D, the
# u-line -Kp D, the T-line c D, and F^k of it is the speed at sample k.
SMALL = {"engine.orders": [], "engine.order_torques": [], "engine.order_phases": [],
         "engine.order_gains": [], "driveline.k_c": 0.0, "driveline.c_c": 0.0,
         "starter.T_stall": 0.0, "engine.tau_T_down": -1.0, "load.times": [0.0],
         "load.torques": [0.0], "sim.record_period": 1e-3, "sim.duration": 8.0}
D = 0.05
# No limit, stop or threshold is reached (the spindle moves about 0.03 mm of its 0.2 mm to the
# lower stop), so the loop is linear and the sampled model exact (expm of the held inputs): what
# remains is the compiled backend's RK4 error at 0.5 ms on modes of at most ~30 rad/s,
# (lambda h)^5/120 per step, and round-off. Measured 1.3e-11 rad/s (2.5e-11 of D); 1e-8 of D.
LINEAR_RTOL = 1e-8


# The PI tuned for one 0.2 s lag on the paper's spindle (this preset's first form): slow enough
# that the loop is stable with either lag.
SLOW_PI = {"governor.Kp": 0.1147, "governor.Ki": 0.1076,
           "throttle.K_stvs": 344.0, "throttle.R_tvs": 10.22, "throttle.k_G": 0.15}


def _small_signal(beta: float, tau: float, **kw):
    base = resolve("genset-44kw", overrides=GENSET_44KW_BEFORE)
    return base.replace(**SMALL, **{"engine.lag_share": beta, "engine.tau_T": tau,
                                    "sim.omega0": base.engine.omega_ref + D}, **kw)


@pytest.mark.parametrize("beta, tau, gains", [(0.29, 0.7, {}), (1.0, 0.2, SLOW_PI)])
def test_the_linear_loop_is_the_simulated_small_signal_response(beta, tau, gains):
    p = _small_signal(beta, tau, **gains)
    e, g = p.engine, p.governor
    F = control.closed_loop_matrix(p)
    n_u, n_T = round(g.delay / p.sample_period), round(e.T_d / p.sample_period)
    assert F.shape == (6 + n_u + n_T,) * 2
    z = np.zeros(F.shape[0])
    z[0], z[3], z[5] = D, beta * e.c * D, -D
    z[6:6 + n_u], z[6 + n_u:] = -g.Kp * D, e.c * D
    (res,) = run_compiled([p], flywheel="fif")
    assert res.x_tvs_m.min() > p.throttle.x_min
    linear = np.empty(len(res.time_s))
    for k in range(len(linear)):
        linear[k] = z[0]
        z = F @ z
    assert np.max(np.abs(res.omega_rad_s - e.omega_ref - linear)) < LINEAR_RTOL * D
    assert abs(linear[-1]) < 0.01 * D  # decayed: the comparison covers the whole response


def test_lagging_only_the_turbo_share_costs_the_loop_less_than_one_lag():
    # The same lost torque-time after a step (0.29 x 0.7 s = 0.2 s: the preset's derivation)
    # with much less phase lag at the governor's frequencies: larger gain and delay margins
    # than the one lag of 0.2 s, and both far above the whole torque lagged by 0.7 s.
    # One set of gains for all three, slow enough that each loop is stable.
    split, single, slow = (control.summarize(_small_signal(b, t, **SLOW_PI))
                           for b, t in ((0.29, 0.7), (1.0, 0.2), (1.0, 0.7)))
    assert split.gain_margin > 1.3 * single.gain_margin > 2 * slow.gain_margin
    assert split.delay_margin_s > 1.3 * single.delay_margin_s > 2 * slow.delay_margin_s
    assert 0 < split.spectral_radius < 1.0



def test_the_dead_time_modes_a_direct_share_leaves_do_not_bind_the_tuning():
    # With 71 % of the torque direct, Eq. 12's speed term through the 20 ms dead time rings at
    # multiples of ~50 Hz, decaying within a few ms whatever the gains (damping ratio down to
    # 0.34): not governor modes. The damping floor is on the others, and tune_pid meets it.
    p = resolve("genset-44kw", overrides=GENSET_44KW_BEFORE)
    Ts, transport = p.sample_period, p.governor.delay + p.engine.T_d
    ev = control.closed_loop_eigenvalues(p).astype(complex)
    s = np.log(ev[np.abs(ev) > 0]) / Ts
    fast = [z for z in s if z.imag > 1e-6 and -z.real > 1.0 / transport]
    assert len(fast) >= 3 and min(-z.real / abs(z) for z in fast) < 0.35
    kept = control.oscillating_modes(p, ev)
    assert kept and all(-z.real <= 1.0 / transport for z in kept)
    gains = control.tune_pid(p, min_damping=0.35, derivative=False, start=(0.1147, 0.1076))
    tuned = p.replace(**{f"governor.{k}": v for k, v in gains.items()})
    assert control.least_damping(tuned) >= 0.35 - 1e-4
    assert control.spectral_radius(tuned) < control.spectral_radius(p) < 1.0


#: The steady torque is Eq. 12's arithmetic on the parameters: equal to round-off [N m].
STEADY_ATOL_NM = 1e-9


def test_steady_torque_is_eq12_with_the_spindle_where_the_pid_holds_it():
    p = Params()
    e, t, g = p.engine, p.throttle, p.governor
    # At rated speed and no integral the bias holds the spindle at x0: Eq. 12 gives d.
    assert control.steady_torque(p, e.omega_ref) == pytest.approx(e.d, abs=STEADY_ATOL_NM)
    # Per rad/s below rated: -c from Eq. 12's speed term, + a k_G R_a Kp / K_stvs from the
    # proportional action opening the throttle.
    slope = -e.c + e.a * t.k_G * t.R_a * g.Kp / t.K_stvs
    got = control.steady_torque(p, e.omega_ref - 10.0) - control.steady_torque(p, e.omega_ref)
    assert got == pytest.approx(10.0 * slope, abs=STEADY_ATOL_NM)
    assert slope < 0  # the paper's engine loses torque as it slows
    # An integral of I rad adds a k_G R_a Ki I / K_stvs.
    more = control.steady_torque(p, e.omega_ref, 100.0) - e.d
    assert more == pytest.approx(e.a * t.k_G * t.R_a * g.Ki * 100.0 / t.K_stvs,
                                 abs=STEADY_ATOL_NM)
    # The spindle's upper stop and full load cut it.
    capped = p.replace(**{"throttle.x_max": e.x0, "engine.T_max": 10.0})
    assert control.steady_torque(capped, e.omega_ref - 10.0) <= 10.0


def test_load_capacity_tells_the_paper_engine_from_a_genset():
    paper = run_compiled([Params()], flywheel="vif")[0]
    cap = control.load_capacity(paper)
    assert not cap["carries"]
    assert cap["load_max_Nm"] == max(Params().load.torques)
    # The most the engine gives is at rated speed: d, plus what the run's integral adds.
    assert cap["at_omega_rad_s"] == W_REF and cap["engine_max_Nm"] >= Params().engine.d
    # The run's own engine torque stays within what the steady model allows (it lags it).
    assert cap["T_de_max_Nm"] <= cap["engine_max_Nm"]
    assert cap["omega_final_rad_s"] < cap["omega_start_rad_s"] - 10.0
    genset = run_compiled([resolve("genset-44kw")], flywheel="vif")[0]
    assert control.load_capacity(genset)["carries"]
