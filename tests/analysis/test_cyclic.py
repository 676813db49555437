"""Cyclic metrics on synthetic traces with closed-form answers, and on a run against theory."""

import math

import numpy as np
import pytest

from vif_mujoco.analysis import cyclic, metrics
from vif_mujoco.backends import simulate
from vif_mujoco.backends.results import Result
from vif_mujoco.model import inertia
from vif_mujoco.model.params import Params
from vif_mujoco.model.presets import resolve

DT = 1e-3  # sample period of the synthetic traces [s]
W = 157.08  # mean speed [rad/s]
P = cyclic.CYCLE_ANGLE_RAD / W  # one engine cycle at the mean speed [s]
# A speed W + A sin(2 pi n t/P) advances exactly 4 pi in every interval of length P, so its
# cycle mean is W exactly; what is left is the trapezoid angle's error, O((2 pi n DT/P)^2 A)
# relative to A, and np.interp's on the window's ends, the same order: 1e-3 of A is ample.
CYCLE_MEAN_TOL = 1e-3
# The sampled peak-to-peak of a sinusoid of frequency f falls short of the true one by at most
# 1 - cos(pi f DT) of it (a sample within half a period of each extreme).


def sampled_pp_tol(f_hz):
    return 1.0 - math.cos(math.pi * f_hz * DT)


def ripple(t, amp, n_per_cycle=2):
    """A ripple of amplitude ``amp`` [rad/s], ``n_per_cycle`` periods per engine cycle."""
    return amp * np.sin(2 * math.pi * n_per_cycle * t / P)


def pulsed(**kw):
    """Parameters with firing pulses on (their values do not matter to the metrics)."""
    return Params().replace(**{"engine.orders": [2.0], "engine.order_torques": [100.0],
                               "engine.order_phases": [0.0], **kw})


def make_result(p, t, omega, r=None, extra=None):
    n = len(t)
    z = np.zeros(n)
    r = np.full(n, 0.15) if r is None else r
    return Result(params=p, flywheel="vif", backend="synthetic", time_s=t, omega_rad_s=omega,
                  r1_m=r, r2_m=np.full(n, 0.15), x_tvs_m=z + 5e-3, T_de_Nm=z, T_load_Nm=z,
                  J_vif_kgm2=z + 0.5, F_spring_N=z, extra=extra or {})


def test_cycle_mean_speed_removes_a_ripple_periodic_in_the_cycle():
    t = np.arange(0.0, 2.0, DT)
    amp = 2.0
    mean = cyclic.cycle_mean_speed(t, W + ripple(t, amp, 2) + ripple(t, 0.5 * amp, 6))
    inner = (t > P) & (t < t[-1] - P)  # away from the ends, where the window is cut
    assert np.max(np.abs(mean[inner] - W)) < CYCLE_MEAN_TOL * amp


def test_cycle_mean_speed_of_a_constant_is_the_constant_up_to_the_ends():
    t = np.arange(0.0, 0.5, DT)
    assert np.allclose(cyclic.cycle_mean_speed(t, np.full_like(t, W)), W, rtol=1e-12)


def test_cycle_mean_speed_does_not_reach_across_a_break():
    # The speed jumps at a load step: with the step as a break, the means on either side are
    # each side's own speed; without it, the samples near the step mix the two.
    t = np.round(np.arange(0.0, 1.0, DT), 9)
    w = np.where(t <= 0.5, W, W + 5.0)
    cut = cyclic.cycle_mean_speed(t, w, breaks=[0.5])
    assert np.allclose(cut[t <= 0.5], W, rtol=1e-12)
    assert np.allclose(cut[t > 0.5], W + 5.0, rtol=1e-12)
    mixed = cyclic.cycle_mean_speed(t, w)
    assert abs(mixed[np.searchsorted(t, 0.5)] - W) > 1.0


def test_cycle_mean_speed_refuses_a_shaft_that_stops():
    t = np.arange(0.0, 0.5, DT)
    with pytest.raises(ValueError, match="turning forward"):
        cyclic.cycle_mean_speed(t, np.where(t < 0.1, 0.0, W))


@pytest.mark.parametrize("n_per_cycle", [2, 4])
def test_irregularity_of_a_sinusoidal_ripple_is_twice_its_amplitude_over_the_mean(n_per_cycle):
    t = np.arange(0.0, 1.0, DT)
    amp = 1.2
    irr = cyclic.cyclic_irregularity(t, W + ripple(t, amp, n_per_cycle), t_start=0.0,
                                     t_end=1.0)
    expected = 2 * amp / W
    tol = sampled_pp_tol(n_per_cycle / P) + CYCLE_MEAN_TOL
    assert irr.n_cycles == math.floor(1.0 / P - 1e-9) or irr.n_cycles == math.floor(1.0 / P)
    assert expected * (1 - tol) <= irr.mean <= expected * (1 + CYCLE_MEAN_TOL)
    assert irr.max >= irr.mean


def test_generator_irregularity_is_measured_on_the_shafts_cycles():
    t = np.arange(0.0, 1.0, DT)
    shaft = W + ripple(t, 2.0)
    gen = W + ripple(t, 0.5)  # the coupling's filtering, as a smaller ripple
    res = make_result(pulsed(), t, shaft, extra={"omega_gen_rad_s": gen})
    row = cyclic.cyclic_metrics(res, window_s=0.9)
    assert row["irregularity_gen"] == pytest.approx(row["irregularity"] / 4, rel=0.02)
    assert row["irregularity_cycles"] >= 9


# Every cycle at once against a cycle at a time: sums in another order, so round-off apart.
BATCHED_RTOL = 1e-12


def test_irregularity_of_every_cycle_at_once_is_that_of_each_cycle_alone():
    t = np.arange(0.0, 2.0, DT)
    w = W + ripple(t, 1.5, 2) + ripple(t, 0.4, 6) + 0.8 * t  # a ripple on a rising speed
    irr = cyclic.cyclic_irregularity(t, w, t_start=0.3, t_end=2.0)
    m = (t >= 0.3) & (t <= 2.0)
    tw, ww = t[m], w[m]
    th = cyclic.shaft_angle(t, w)[m]
    cycle = np.floor((th - th[0]) / cyclic.CYCLE_ANGLE_RAD).astype(int)
    values = []
    for i in range(int(cycle[-1])):
        tc, wc = tw[cycle == i], ww[cycle == i]
        mean = np.trapezoid(wc, tc) / (tc[-1] - tc[0])
        values.append((wc.max() - wc.min()) / mean)
    assert irr.n_cycles == len(values) >= 20
    assert irr.mean == pytest.approx(np.mean(values), rel=BATCHED_RTOL)
    assert irr.max == pytest.approx(np.max(values), rel=BATCHED_RTOL)


def test_irregularity_is_nan_on_a_record_too_coarse_for_the_ripple():
    t = np.arange(0.0, 1.0, 0.01)  # 10 ms: 8 samples per engine cycle
    irr = cyclic.cyclic_irregularity(t, W + ripple(t, 1.0), t_start=0.0, t_end=1.0)
    assert math.isnan(irr.mean) and irr.n_cycles == 0


def test_stop_impacts_count_contacts_begun_not_samples_in_contact():
    p = Params()
    fw = p.flywheel
    mid = 0.5 * (fw.r_min + fw.r_max)
    # Resting on the inner stop at the start (not an impact), then two hits on the outer stop
    # (one of several samples) and one back on the inner stop.
    r = np.array([fw.r_min - 1e-4, mid, fw.r_max + 1e-4, fw.r_max + 2e-4, mid,
                  fw.r_max + 1e-5, mid, fw.r_min - 1e-5, mid])
    assert cyclic.stop_impacts(p, r) == 3


def test_steps_are_judged_on_the_cycle_mean_speed_with_pulses_on():
    # A dip of 8 rad/s and back under a ripple of 1.2 % of rated: beyond the +-1 % band at
    # every ripple peak, so the raw speed never "recovers"; the cycle mean does.
    t = np.round(np.arange(0.0, 6.0 + DT / 2, DT), 9)
    t_step, depth, t_fall, t_rise = 3.0, 8.0, 0.2, 1.0
    smooth = np.interp(t, [0, t_step, t_step + t_fall, t_step + t_fall + t_rise, 6.0],
                       [W, W, W - depth, W, W])
    amp = 0.012 * W
    load = {"load.times": [0.0, t_step], "load.torques": [0.0, 100.0], "engine.omega_ref": W}
    raw = make_result(Params().replace(**load), t, smooth + ripple(t, amp))
    judged = make_result(pulsed(**load), t, smooth + ripple(t, amp))
    (s_raw,) = metrics.step_metrics(raw)
    (s,) = metrics.step_metrics(judged)
    # Raw: out of the band until the last cycle (or for good).
    assert math.isnan(s_raw.recovery_s) or s_raw.recovery_s > 6.0 - t_step - P
    # Averaging a V over one cycle lifts its bottom by at most (s1 + s2) P/8 (slopes s1, s2).
    lift = (depth / t_fall + depth / t_rise) * P / 8
    assert -depth <= s.dev_rad_s <= -depth + lift
    # The smooth trace is within +-1 % of rated from where its rise reaches W - 0.01 W.
    t_in = t_step + t_fall + t_rise * (1 - 0.01 * W / depth)
    assert s.recovery_s == pytest.approx(t_in - t_step, abs=P)


def test_run_metrics_report_irregularity_and_stop_impacts_with_pulses_on():
    t = np.arange(0.0, 3.0, DT)
    res = make_result(pulsed(**{"load.times": [0.0], "load.torques": [0.0]}), t,
                      W + ripple(t, 1.0))
    row = metrics.run_metrics(res)
    assert row["irregularity"] == pytest.approx(2.0 / W, rel=sampled_pp_tol(2 / P) + 1e-3)
    assert row["stop_impacts"] == 0
    assert "irregularity" not in metrics.run_metrics(
        make_result(Params().replace(**{"load.times": [0.0], "load.torques": [0.0]}), t,
                    np.full_like(t, W)))


def test_irregularity_of_a_rigid_genset_run_matches_the_rigid_rotor_formula():
    # The 44 kW set at rated load with one order and a rigid driveline: the speed ripple of a
    # rigid rotor under T_k cos(k theta) is delta = 2 T_k/(J k omega^2) (small delta). The
    # governor, far slower than 50 Hz, barely answers, and the second-order terms are of
    # order delta (1.5 %); with the sampling's 1.2 %, 5 % is the tolerance.
    p = resolve("genset-44kw", scenario="irregularity").replace(**{
        "driveline.k_c": 0.0, "engine.orders": [2.0], "engine.order_torques": [300.0],
        "engine.order_phases": [0.0], "engine.order_gains": [0.5]})
    res = simulate(p, flywheel="fif", backend="compiled")
    row = metrics.run_metrics(res)
    e = p.engine
    T_mean = e.T_rated + p.friction.C_F * e.omega_ref
    amp = 300.0 + 0.5 * T_mean
    J = e.J_DE + inertia.J_vif_max(p.flywheel) + p.driveline.J_gen
    expected = 2 * amp / (J * 2 * e.omega_ref**2)
    assert row["irregularity"] == pytest.approx(expected, rel=0.05)
