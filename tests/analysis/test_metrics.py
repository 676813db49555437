"""Transient metrics on synthetic speed traces whose answers are known in closed form."""

import math

import numpy as np
import pytest

from vif_mujoco.analysis import metrics, steps
from vif_mujoco.backends.results import Result
from vif_mujoco.model.params import Params

DT = 1e-3  # sample period of the synthetic traces [s]
# Metrics are read off samples: a time is known to one sample period, and the mean and
# extreme of a piecewise-linear trace to round-off.
TIME_TOL = 1.5 * DT
SPEED_TOL = 1e-9
W_REF = 150.0


def make_result(t, omega, load, J=None, x=None, interpolation="step"):
    p = Params().replace(**{"load.times": list(load[0]), "load.torques": list(load[1]),
                            "load.interpolation": interpolation})
    n = len(t)
    J = np.full(n, 0.5) if J is None else J
    x = np.full(n, 5e-3) if x is None else x
    z = np.zeros(n)
    return Result(params=p, flywheel="vif", backend="synthetic", time_s=t, omega_rad_s=omega,
                  r1_m=z + 0.1, r2_m=z + 0.1, x_tvs_m=x, T_de_Nm=z, T_load_Nm=z,
                  J_vif_kgm2=J, F_spring_N=z)


def dip_trace(depth, w_ss, t_fall=0.2, t_rise=1.0, t_step=3.0, t_end=6.0, rise=False):
    """150 rad/s until t_step, a linear dip of `depth` over t_fall, a linear recovery to w_ss
    over t_rise, then constant (a rise instead of a dip with rise=True)."""
    t = np.round(np.arange(0.0, t_end + DT / 2, DT), 9)
    sign = 1.0 if rise else -1.0
    w_peak = W_REF + sign * depth
    w = np.interp(t, [0, t_step, t_step + t_fall, t_step + t_fall + t_rise, t_end],
                  [W_REF, W_REF, w_peak, w_ss, w_ss])
    return t, w


def entry_time(depth, w_ss, half_band, t_fall=0.2, t_rise=1.0, rise=False):
    """Closed-form time from the step to the band entry on the recovery ramp."""
    w_peak = W_REF + (depth if rise else -depth)
    return t_fall + t_rise * (1 - half_band / abs(w_ss - w_peak))


def test_dip_depth_recovery_and_steady_speed_on_load_increase():
    depth, w_ss = 12.0, 147.0
    t, w = dip_trace(depth, w_ss)
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (0, 280))), band_pct=2.0)
    assert s.kind == "increase" and s.t_step_s == 3.0
    assert s.omega_pre_rad_s == pytest.approx(W_REF, abs=SPEED_TOL)
    assert s.omega_ss_rad_s == pytest.approx(w_ss, abs=SPEED_TOL)
    assert s.drift_rad_s2 == pytest.approx(0.0, abs=1e-6)
    assert s.dev_rad_s == pytest.approx(-depth, abs=SPEED_TOL)
    assert s.dev_pct == pytest.approx(-100 * depth / W_REF, abs=1e-9)
    assert s.t_extreme_s == pytest.approx(0.2, abs=TIME_TOL)
    assert s.ss_change_pct == pytest.approx(-2.0, abs=1e-9)
    half = 0.01 * W_REF
    assert s.recovery_s == pytest.approx(entry_time(depth, w_ss, half), abs=TIME_TOL)


def test_rise_on_load_decrease():
    depth, w_ss = 9.0, 151.0
    t, w = dip_trace(depth, w_ss, rise=True)
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (280, 70))), band_pct=1.0)
    assert s.kind == "decrease"
    assert s.dev_rad_s == pytest.approx(depth, abs=SPEED_TOL)
    half = 0.005 * W_REF
    assert s.recovery_s == pytest.approx(entry_time(depth, w_ss, half, rise=True), abs=TIME_TOL)


def test_a_linear_profile_has_its_steps_at_its_jumps_only():
    # Ramp up to 100 N m, held, a jump to 280 N m at 3 s, a ramp down to 70 N m over 4-5 s:
    # one step, measured on the speed trace as for a step profile; the phases end at the
    # torque their ramps end with (100 and 70 N m), which the droop is read against.
    depth, w_ss = 12.0, 147.0
    t, w = dip_trace(depth, w_ss)
    load = ((0.0, 1.0, 3.0, 3.0, 4.0, 5.0), (0.0, 100.0, 100.0, 280.0, 280.0, 70.0))
    res = make_result(t, w, load, interpolation="linear")
    (s,) = metrics.step_metrics(res, band_pct=2.0)
    assert (s.t_step_s, s.t_end_s, s.T_before_Nm, s.T_after_Nm) == (3.0, 6.0, 100.0, 280.0)
    assert s.dev_rad_s == pytest.approx(-depth, abs=SPEED_TOL)
    assert s.recovery_s == pytest.approx(entry_time(depth, w_ss, 0.01 * W_REF), abs=TIME_TOL)
    row = metrics.run_metrics(res)
    w_ref = res.params.engine.omega_ref
    assert row["droop_pct"] == pytest.approx(100 * (w_ss - W_REF) / w_ref, abs=1e-9)


def test_speed_that_never_leaves_the_band_recovers_at_once():
    t, w = dip_trace(0.5, W_REF)
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (0, 70))), band_pct=2.0)
    assert s.recovery_s == 0.0
    assert s.iso_class == "G3"


def test_a_drifting_speed_has_not_recovered_and_meets_no_class():
    t = np.round(np.arange(0.0, 6.0 + DT / 2, DT), 9)
    w = np.where(t < 3.0, W_REF, W_REF - 2.0 * (t - 3.0))  # falls 2 rad/s every second
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (0, 280))))
    assert s.drift_rad_s2 == pytest.approx(-2.0, rel=1e-6)
    assert math.isnan(s.recovery_s)
    assert s.iso_class == "none"


def test_tail_of_an_exponential_recovery_counts_as_steady():
    # Droop-governor response: w = 150 - 4*(1 - exp(-t/tau)), tau = 1.25 s, 3 s long.
    tau, droop = 1.25, 4.0
    t = np.round(np.arange(0.0, 6.0 + DT / 2, DT), 9)
    w = np.where(t < 3.0, W_REF, W_REF - droop * (1 - np.exp(-(t - 3.0) / tau)))
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (0, 280))), band_pct=2.0)
    # Entry into +-1.5 rad/s around the final-second mean, solved in closed form.
    tw = np.linspace(2.0, 3.0, 1001)
    w_ss = np.mean(W_REF - droop * (1 - np.exp(-tw / tau)))
    t_entry = -tau * math.log((W_REF - 1.5 - w_ss) / -droop + 1)
    assert s.recovery_s == pytest.approx(t_entry, abs=TIME_TOL)
    # Still falling: the last sample lies below the final-second mean by this much.
    w_end = W_REF - droop * (1 - math.exp(-3.0 / tau))
    assert s.overshoot_rad_s == pytest.approx(w_ss - w_end, abs=1e-6)
    assert s.iso_class == "G3"


def test_overshoot_beyond_the_new_steady_speed():
    t, w = dip_trace(6.0, 146.0)  # dips to 144, settles at 146: 2 rad/s beyond steady
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (0, 280))))
    assert s.overshoot_rad_s == pytest.approx(2.0, abs=SPEED_TOL)


def test_speed_moving_against_the_step_gives_zero_deviation():
    # A load increase after which the speed only rises: no dip, the deviation is 0.
    t, w = dip_trace(3.0, W_REF, rise=True)
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (0, 280))))
    assert s.dev_rad_s == 0.0
    assert s.dev_abs_max_rad_s == pytest.approx(3.0, abs=SPEED_TOL)


@pytest.mark.parametrize("dip_pct, t_rise, expected", [
    (5.0, 1.0, "G3"),    # within every dip limit, recovers in ~1.1 s
    (8.0, 1.0, "G2"),    # over G3's 7 %
    (12.0, 1.0, "G1"),   # over G2's 10 %
    (20.0, 1.0, "none"),  # over G1's 15 %
    (5.0, 4.0, "G2"),    # recovers in 3.4 s: over G3's 3 s, within G2's 5 s
    (5.0, 7.0, "G1"),    # 5.8 s into G2's +-1 % band; 4.75 s into G1's wider +-1.75 %
])
def test_iso_class_of_a_load_increase(dip_pct, t_rise, expected):
    t, w = dip_trace(dip_pct * W_REF / 100, W_REF, t_rise=t_rise, t_end=14.0)
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (0, 280))))
    assert s.iso_class == expected


def test_iso_rise_limits_on_load_decrease():
    t, w = dip_trace(11.0 * W_REF / 100, W_REF, rise=True)  # 11 % rise: G2 (12 %), not G3
    (s,) = metrics.step_metrics(make_result(t, w, ((0, 3), (280, 0))))
    assert s.iso_class == "G2"


def test_slider_energy_throttle_travel_and_ise():
    t = np.round(np.arange(0.0, 6.0 + DT / 2, DT), 9)
    w = np.where(t < 3.0, W_REF, W_REF - 2.0)  # constant error of 2 rad/s after the step
    # Inertia falls by 0.04 kg m^2 between 3.5 and 4.5 s (sliders moving in, giving energy).
    J = np.interp(t, [0, 3.5, 4.5, 6], [0.55, 0.55, 0.51, 0.51])
    # Spindle up 2 mm then down 0.5 mm: travel 2.5 mm.
    x = np.interp(t, [0, 3.0, 4.0, 5.0, 6], [5e-3, 5e-3, 7e-3, 6.5e-3, 6.5e-3])
    res = make_result(t, w, ((0, 3), (0, 280)), J=J, x=x)
    (s,) = metrics.step_metrics(res)
    assert s.slider_energy_J == pytest.approx((W_REF - 2.0) ** 2 * 0.04, rel=1e-9)
    assert s.slider_energy_peak_J == pytest.approx(s.slider_energy_J, rel=1e-12)
    assert s.throttle_travel_m == pytest.approx(2.5e-3, rel=1e-9)
    # The phase starts at 150 (error 0) and jumps to an error of 2 within one sample.
    assert s.ise_rad2_s == pytest.approx(4.0 * 3.0, abs=4.0 * DT)


def test_run_metrics_flatten_every_step_and_the_worst_class():
    load = ((0, 3, 6), (0, 280, 70))
    t = np.round(np.arange(0.0, 9.0 + DT / 2, DT), 9)
    w = np.interp(t, [0, 3, 3.2, 4.2, 6, 6.2, 7.2, 9],
                  [150, 150, 138, 147, 147, 159, 149, 149])  # 8 % dip, then an 8 % rise
    row = metrics.run_metrics(make_result(t, w, load))
    assert row["step1_iso_class"] == "G2" and row["step2_iso_class"] == "G3"
    assert row["iso_class"] == "G2"
    assert row["step1_dev_rad_s"] == pytest.approx(-12.0, abs=SPEED_TOL)
    assert row["step2_omega_pre_rad_s"] == pytest.approx(147.0, abs=SPEED_TOL)
    assert row["step2_dev_rad_s"] == pytest.approx(12.0, abs=SPEED_TOL)
    assert row["dip_max_pct"] == pytest.approx(8.0, abs=1e-9)
    assert row["omega_noload_rad_s"] == pytest.approx(150.0, abs=SPEED_TOL)
    assert row["droop_pct"] == pytest.approx(100 * 3 / 150, abs=1e-9)


def test_repeated_torque_is_not_a_step():
    t, w = dip_trace(3.0, W_REF, t_end=9.0)
    steps = metrics.step_metrics(make_result(t, w, ((0, 3, 6), (0, 280, 280))))
    assert [s.t_step_s for s in steps] == [3.0]


def test_integral_squared_error_of_a_ramp():
    # Error growing linearly, a*t over [0, T]: the integral is a^2 T^3 / 3. The trapezoid rule
    # over-estimates a convex integrand by T h^2 max|f''| / 12 = T h^2 a^2 / 6.
    a, T = 2.0, 3.0
    t = np.round(np.arange(0.0, T + DT / 2, DT), 9)
    ise = metrics.integral_squared_error(t, W_REF - a * t, W_REF)
    assert ise == pytest.approx(a**2 * T**3 / 3, abs=T * DT**2 * a**2 / 6 * (1 + 1e-6))
    assert ise > a**2 * T**3 / 3


def test_run_ise_is_the_sum_of_its_phases():
    # The phases tile the run at sample times, so the trapezoid sums add up exactly; the first
    # phase runs at the reference speed (error 0).
    load = ((0, 3, 6), (0, 280, 70))
    t = np.round(np.arange(0.0, 9.0 + DT / 2, DT), 9)
    w = np.interp(t, [0, 3, 3.2, 4.2, 6, 6.2, 7.2, 9],
                  [150, 150, 138, 147, 147, 159, 149, 149])
    row = metrics.run_metrics(make_result(t, w, load))
    assert row["step1_ise_rad2_s"] > 0 and row["step2_ise_rad2_s"] > 0
    assert row["ise_rad2_s"] == pytest.approx(row["step1_ise_rad2_s"] + row["step2_ise_rad2_s"],
                                              rel=1e-12)


def test_startup_metrics_of_a_ramp_with_an_overshoot_and_a_starter():
    # From rest: speed up linearly to 1.05 rated at 1.05 s, down linearly to rated at 2 s, then
    # rated; the starter gives 100 N m until 0.5 s, the engine 50 N m throughout.
    t = np.round(np.arange(0.0, 4.0 + DT / 2, DT), 9)
    w = np.interp(t, [0.0, 1.05, 2.0, 4.0], [0.0, 1.05 * W_REF, W_REF, W_REF])
    res = make_result(t, w, ([0.0], [0.0]))
    res.T_de_Nm[:] = 50.0
    T_st = np.where(t < 0.5, 100.0, 0.0)
    res.extra["T_starter_Nm"] = T_st
    m = metrics.startup_metrics(res)  # +-1 % band
    assert m["startup_reach_s"] == pytest.approx(0.99, abs=TIME_TOL)
    # Out of the band until the fall passes 1.01 rated: 1.05 + 0.95 * 0.04 / 0.05 s.
    assert m["startup_settle_s"] == pytest.approx(1.05 + 0.95 * 0.8, abs=TIME_TOL)
    assert m["startup_overshoot_pct"] == pytest.approx(5.0, abs=1e-9)
    assert m["starter_engaged_s"] == pytest.approx(0.5, abs=TIME_TOL)
    # int_0^0.5 100 * W_REF t dt, to one sample's trapezoid across the cut-out.
    assert m["starter_energy_J"] == pytest.approx(100 * W_REF * 0.5**2 / 2,
                                                  abs=100 * W_REF * 0.5 * DT)
    assert m["peak_shaft_torque_Nm"] == pytest.approx(150.0)


def test_a_start_that_never_settles_has_no_settling_time():
    t = np.round(np.arange(0.0, 2.0 + DT / 2, DT), 9)
    w = np.interp(t, [0.0, 2.0], [0.0, 0.9 * W_REF])
    m = metrics.startup_metrics(make_result(t, w, ([0.0], [0.0])))
    assert math.isnan(m["startup_reach_s"]) and math.isnan(m["startup_settle_s"])
    assert m["starter_engaged_s"] == 0.0 and m["starter_energy_J"] == 0.0


def _equal_rows(a: dict, b: dict) -> bool:
    def same(x, y):
        return x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x)
                          and math.isnan(y))

    return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)


def test_runs_computed_together_give_each_run_alone_bit_for_bit():
    # A sweep's metrics are computed for a chunk of runs at once; each row must be what the
    # run alone gives, whoever shares its batch (different loads and speeds form groups).
    rng = np.random.default_rng(7)
    results = []
    for i in range(7):
        depth, w_ss = 2.0 + rng.random(), 149.0 + rng.random()
        t, w = dip_trace(depth, w_ss, t_rise=0.5 + rng.random(), rise=i % 3 == 0)
        load = ((0, 3), (280, 0)) if i % 3 == 0 else ((0, 3), (0, 280))
        J = 0.5 + 0.01 * np.cumsum(rng.standard_normal(len(t))) ** 2
        results.append(make_result(t, w + 1e-3 * rng.standard_normal(len(t)), load, J=J))
    together = metrics.run_metrics_many(results)
    for r, row in zip(results, together, strict=True):
        assert _equal_rows(row, metrics.run_metrics(r))
    assert _equal_rows(metrics.run_metrics_many(results[::-1])[0], together[-1])


def _recovery_by_definition(t, absdev, t_step, half):
    """The last sample outside the band, read off sample by sample (the definition)."""
    outside = [i for i, d in enumerate(absdev) if d > half]
    if not outside:
        return 0.0
    return math.nan if outside[-1] == len(t) - 1 else t[outside[-1] + 1] - t_step


def test_recovery_times_of_many_runs_and_bands_follow_the_definition():
    rng = np.random.default_rng(3)
    t = np.arange(50) * 0.01 + 3.0
    absdev = np.abs(rng.standard_normal((6, 50))) * np.linspace(2.0, 0.1, 50)
    absdev[2, -1] = 5.0  # ends outside every band
    absdev[3] = 0.0  # never leaves
    absdev[4, 10] = math.nan  # a nan sample is never outside
    bands = [0.2, 0.5, 1.0]
    got = steps._recoveries(t, absdev, 3.0, np.full(6, 150.0), np.zeros(6), bands, 1.0)
    for r in range(6):
        for b, half in enumerate(bands):
            want = _recovery_by_definition(t, absdev[r], 3.0, half)
            assert got[r, b] == want or (math.isnan(want) and math.isnan(got[r, b]))
    unsteady = steps._recoveries(t, absdev, 3.0, np.array([150.0, math.nan, *[150.0] * 4]),
                                   np.array([10.0, 0, 0, 0, 0, 0]), bands, 1.0)
    assert np.isnan(unsteady[:2]).all()
