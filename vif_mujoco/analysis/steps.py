"""The metrics of each load step of a run, and the ISO 8528-5 class each step meets.

A *step* is a phase boundary of the load profile where the torque changes (Fig. 9: 3, 6, 9, 12
and 15 s). For each step the metrics look at the phase that the step opens:

- the pre-step steady speed: mean speed over the last ``window_s`` of the phase before;
- the post-step steady speed: mean speed over the last ``window_s`` of the phase itself, and
  its drift (slope of a least-squares line over the same window);
- the largest deviation from the pre-step speed, in the direction the step pushes (a dip on a
  load increase, a rise on a load decrease), in rad/s and in percent of rated speed;
- the recovery time: from the step until the speed enters, and stays in until the end of the
  phase, the band ``+-band_pct/2`` percent of rated around the post-step steady speed. If the
  speed still moves by more than a fifth of the band's width over the final window (it is
  drifting, not steady), or ends outside the band, the step has not recovered (``nan``);
- the overshoot: how far the speed goes beyond the post-step steady speed in the step's
  direction (the transient part of the deviation, without the governor's steady droop);
- the integral of the squared speed error ``omega_ref - omega`` over the phase;
- the throttle-spindle travel (total variation of ``x_tvs``) over the phase;
- the kinetic energy the sliders give to the shaft, ``-int omega^2 dJ_vif`` (positive: given,
  negative: taken): the work of the reaction torque ``-dJ/dt*omega`` of Eq. 8 on the shaft.

The ISO classes are the table of ``docs/modelling.md`` (dip on load increase, rise on load
decrease, recovery time). The recovery band of each class is ISO 8528-5's related frequency
tolerance band ``alpha_f`` (3.5 %, 2 %, 2 % of rated for G1, G2, G3): not in that table, so it
is a named field of :class:`IsoClass`, and the same ``window_s`` defines "steady".

With firing pulses on (``engine.orders``), the steps are judged on the cycle-mean speed
(:func:`vif_mujoco.analysis.cyclic.cycle_mean_speed`: the speed a frequency meter sees, without
the firing ripple).

All functions work on a :class:`~vif_mujoco.backends.results.Result` as recorded (samples every
``sim.record_period``); metrics are only as fine as that period.

A linear (measured) load profile's steps are its jumps only (two points at one time), and its
phases run from jump to jump (:func:`vif_mujoco.model.loads.phases`), ramps included; a ramp
without a jump is no step. ``T_before_Nm`` is then the torque just before the jump and
``T_after_Nm`` just after it. Where the phase before or after a jump ramps, its "steady"
windows are windows in which the load still moves: the pre- and post-step speeds are means
over the last ``window_s`` of those phases, the recovery band is around the latter, and a
speed that still follows a ramp counts as drifting (not recovered). Read them as the speed's
response to the jump with the ramp in it, not as ISO 8528-5 steps from a steady state.

The steps of many runs that share their sample times and load (a chunk of a study) are
computed together (:class:`RunBatch`): each numpy call on all of them, each run's values
those it has alone (numpy reduces each row of a 2-D array by itself).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..backends.results import Result
from ..model import loads
from . import cyclic
from .iso8528 import (
    ISO_CLASSES,
    REPORTED_CLASS,
    classify,
    classify_voltage,
    worst_class,
)

# Mean and drift of the post-step speed are taken over the last second of a phase: a third
# of Fig. 9's 3 s phases, long enough to average governor ripple, short enough to follow the
# transient's end.
WINDOW_S = 1.0
# A load change smaller than this is not a step [N m] (profiles repeat a torque to mark time).
MIN_STEP_NM = 1e-9
# "Steady" means the speed moves by at most this fraction of the band's full width over the
# final window (our definition: ISO assumes a test long enough to see the steady state, and
# Fig. 9's phases are 3 s). A fifth keeps the steady-speed estimate well inside the band it
# defines, accepts the tail of an exponential recovery, and rejects a speed that runs away.
DRIFT_FRAC = 0.2
#: The ISO classes' names, in :data:`ISO_CLASSES`' order, and where the reported one is.
ISO_NAMES = tuple(c.name for c in ISO_CLASSES)
REPORTED_CLASS_INDEX = ISO_NAMES.index(REPORTED_CLASS.name)


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one load step (see the module docstring for the definitions).

    Attributes:
        index: step number, 1 for the first load change.
        t_step_s: time of the step [s].
        t_end_s: end of the phase the step opens [s].
        T_before_Nm, T_after_Nm: load torque before and after [N m].
        kind: ``"increase"`` or ``"decrease"`` of the load.
        omega_pre_rad_s: pre-step steady speed [rad/s].
        omega_ss_rad_s: post-step steady speed [rad/s].
        drift_rad_s2: slope of the speed over the post-step window [rad/s^2].
        dev_rad_s: largest deviation from the pre-step speed in the step's direction, signed
            (negative: a dip) [rad/s]; 0 if the speed never moves that way.
        dev_pct: ``dev_rad_s`` in percent of rated speed [%].
        dev_abs_max_rad_s: largest absolute deviation from the pre-step speed [rad/s].
        overshoot_rad_s: largest excursion beyond the post-step steady speed in the step's
            direction, >= 0 [rad/s].
        t_extreme_s: time of the largest deviation, from the step [s].
        ss_change_pct: steady-state speed change ``omega_ss - omega_pre`` [% of rated].
        recovery_s: recovery time into the band [s]; ``nan`` if not recovered in the phase.
        band_pct: the band's full width used for ``recovery_s`` [% of rated].
        ise_rad2_s: integral of ``(omega_ref - omega)^2`` over the phase [rad^2/s].
        throttle_travel_m: total spindle travel over the phase [m].
        slider_energy_J: net kinetic energy the sliders give the shaft over the phase [J].
        slider_energy_peak_J: the running total of that energy at its largest magnitude,
            signed [J] (the help at the worst moment of the transient).
        iso_class: strictest ISO 8528-5 class met, ``"G3"``, ``"G2"``, ``"G1"`` or ``"none"``,
            by the frequency and, with an alternator, the voltage.
        voltage: the step's voltage metrics (:class:`VoltageStep`), with an alternator only.
        stalled: whether the engine stalled in this step (the run stopped there).
    """

    index: int
    t_step_s: float
    t_end_s: float
    T_before_Nm: float
    T_after_Nm: float
    kind: str
    omega_pre_rad_s: float
    omega_ss_rad_s: float
    drift_rad_s2: float
    dev_rad_s: float
    dev_pct: float
    dev_abs_max_rad_s: float
    overshoot_rad_s: float
    t_extreme_s: float
    ss_change_pct: float
    recovery_s: float
    band_pct: float
    ise_rad2_s: float
    throttle_travel_m: float
    slider_energy_J: float
    slider_energy_peak_J: float
    iso_class: str
    voltage: VoltageStep | None = None
    stalled: bool = False

    def as_dict(self) -> dict:
        """Plain dict of the fields, the voltage's flattened in (``v_*``, its class)."""
        # The instance's own dict holds the fields in their order (2x faster than fields()).
        out = dict(self.__dict__)
        del out["voltage"], out["stalled"]
        if self.voltage is not None:
            out.update(self.voltage.as_dict())
        if self.stalled:
            out["stalled"] = True
        return out


@dataclass(frozen=True)
class VoltageStep:
    """The terminal voltage's response to one load step.

    The frequency's definitions applied to the voltage, in % of rated voltage.

    Attributes:
        v_pre_pu: pre-step steady voltage [pu].
        v_ss_pu: post-step steady voltage [pu].
        v_dev_pct: largest deviation from the pre-step voltage in the step's direction, signed
            (negative: a dip) [% of rated].
        v_recovery_s: recovery time into :data:`REPORTED_CLASS`'s voltage band around the
            post-step voltage [s]; ``nan`` if not recovered in the phase.
        iso_class_frequency: the strictest class the frequency meets.
        iso_class_voltage: the strictest class the voltage meets.
    """

    v_pre_pu: float
    v_ss_pu: float
    v_dev_pct: float
    v_recovery_s: float
    iso_class_frequency: str
    iso_class_voltage: str

    def as_dict(self) -> dict:
        """Plain dict of the fields."""
        return dict(self.__dict__)


def _window(t: np.ndarray, t_end: float, window_s: float) -> slice:
    """The samples in ``[t_end - window_s, t_end]``."""
    return loads.phase_slice(t, t_end - window_s, t_end)


def steady_speed(t: np.ndarray, omega: np.ndarray, t_end: float,
                 window_s: float = WINDOW_S) -> tuple[float, float]:
    """Mean speed and drift over the window ending at ``t_end``.

    Args:
        t: sample times ``(n,)`` [s].
        omega: speeds ``(n,)`` [rad/s].
        t_end: end of the window [s].
        window_s: window length [s].

    Returns:
        ``(mean [rad/s], slope [rad/s^2])``; ``nan`` if the window has fewer than 2 samples.
    """
    mean, slope = _steady_many(t, np.asarray(omega)[None, :], t_end, window_s)
    return float(mean[0]), float(slope[0])


def _steady_many(t: np.ndarray, w: np.ndarray, t_end: float,
                 window_s: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`steady_speed` of each row of ``w`` ``(runs, n)``: ``(mean, slope)``, ``(runs,)`` each.

    Each row's values are those of the row alone: numpy reduces a row without the others.
    """
    m = _window(t, t_end, window_s)
    tw, ww = t[m], w[:, m]
    if len(tw) < 2:
        return np.full(len(w), math.nan), np.full(len(w), math.nan)
    # The least-squares line's slope in closed form (np.polyfit's, without its solver).
    mean = ww.mean(axis=1)
    x = tw - tw.mean()
    return mean, ((ww - mean[:, None]) * x).sum(axis=1) / np.dot(x, x)


class _Steady:
    """:func:`_steady_many` of some runs, each window computed once (the ends of phases recur)."""

    def __init__(self, t: np.ndarray, w: np.ndarray):
        self.t, self.w = t, w
        self._memo: dict[tuple[float, float], tuple[np.ndarray, np.ndarray]] = {}

    def __call__(self, t_end: float, window_s: float) -> tuple[np.ndarray, np.ndarray]:
        hit = self._memo.get((t_end, window_s))
        if hit is None:
            hit = self._memo[(t_end, window_s)] = _steady_many(self.t, self.w, t_end, window_s)
        return hit


def recovery_time(t: np.ndarray, omega: np.ndarray, t_step: float, omega_ss: float,
                  drift: float, half_band: float, window_s: float = WINDOW_S) -> float:
    """Time from ``t_step`` until ``omega`` enters and stays within ``omega_ss +- half_band``.

    Args:
        t: sample times of the phase ``(n,)``, from ``t_step`` to the phase end [s].
        omega: speeds ``(n,)`` [rad/s].
        t_step: time of the step [s].
        omega_ss: post-step steady speed [rad/s].
        drift: its drift [rad/s^2].
        half_band: half-width of the band [rad/s].
        window_s: length of the window ``drift`` was measured over [s].

    Returns:
        Recovery time [s], 0 if the speed never left the band; ``nan`` if the speed does not
        end in the band or is not steady (moves by more than ``DRIFT_FRAC`` of the band's
        width over the window).
    """
    absdev = np.abs(np.asarray(omega) - omega_ss)[None, :]
    return float(_recoveries(t, absdev, t_step, np.array([omega_ss]), np.array([drift]),
                             [half_band], window_s)[0, 0])


def _recoveries(t: np.ndarray, absdev: np.ndarray, t_step: float, omega_ss: np.ndarray,
                drift: np.ndarray, half_bands: list[float], window_s: float) -> np.ndarray:
    """:func:`recovery_time` of several runs and bands at once: ``(runs, bands)`` [s].

    Args:
        t: the phase's sample times ``(n,)`` [s].
        absdev: ``|omega - omega_ss|`` of each run ``(runs, n)``.
        t_step: time of the step [s].
        omega_ss: each run's post-step steady speed ``(runs,)``.
        drift: each run's drift ``(runs,)``.
        half_bands: the bands' half-widths.
        window_s: length of the window ``drift`` was measured over [s].
    """
    runs, n = absdev.shape
    out = np.full((runs, len(half_bands)), math.nan)
    steady = np.isfinite(omega_ss) & np.isfinite(drift)
    if n:
        # The largest deviation from each sample to the end (a nan sample is never outside):
        # the samples within a band at the end are those before this first exceeds it.
        tail = np.fmax.accumulate(absdev[:, ::-1], axis=1)
    for b, half in enumerate(half_bands):
        ok = steady & ~(np.abs(drift) * window_s > DRIFT_FRAC * 2.0 * half)
        if not n:
            out[ok, b] = 0.0
            continue
        inside = np.count_nonzero(~(tail > half), axis=1)  # trailing samples in the band
        back = t[np.minimum(n - inside, n - 1)] - t_step  # the first of them, from the step
        rec = np.where(inside == n, 0.0, np.where(inside == 0, math.nan, back))
        out[:, b] = np.where(ok, rec, math.nan)
    return out


def slider_energy(t: np.ndarray, omega: np.ndarray, J_vif: np.ndarray) -> np.ndarray:
    """Running total of the energy the sliders give the shaft, ``-int omega^2 dJ`` [J].

    Args:
        t: sample times ``(n,)`` [s] (unused but for the shape check).
        omega: speeds ``(n,)``, or ``(runs, n)`` [rad/s].
        J_vif: flywheel inertia, the shape of ``omega`` [kg m^2].

    Returns:
        The cumulative energy from the first sample, midpoint rule on each interval, the shape
        of ``omega`` [J].
    """
    if len(t) != np.shape(omega)[-1] or np.shape(omega) != np.shape(J_vif):
        raise ValueError("t, omega and J_vif must have the same length")
    w_mid2 = (0.5 * (omega[..., 1:] + omega[..., :-1])) ** 2
    return _cumulative(-w_mid2 * np.diff(J_vif, axis=-1))


def _voltage_steps(t: np.ndarray, v: np.ndarray, steady: _Steady, t_prev0: float, t0: float,
                   t1: float, kind: str, window_s: float):
    """Each run's pre/post steady voltage, deviation [% of rated] and recovery by class.

    Args:
        t: sample times ``(n,)`` [s].
        v: the runs' voltages ``(runs, n)`` [pu].
        steady: their steady values (:class:`_Steady` of ``v``).
        t_prev0: start of the phase before [s].
        t0: the step's time [s].
        t1: end of the phase it opens [s].
        kind: ``"increase"`` or ``"decrease"``.
        window_s: length of the steady windows [s].

    Returns:
        ``(v_pre, v_ss, dev_pct, recovery)``, each ``(runs,)`` but ``recovery``
        ``(runs, classes)`` (in :data:`ISO_CLASSES`' order).

    The voltage answers a load change at the very sample it comes (the network is
    algebraic), so a phase's samples are ``t0 <= t < t1``: the step's sample belongs to the
    phase it opens, the next step's to the next.
    """
    half = 0.5 * float(t[1] - t[0]) if len(t) > 1 else 0.0
    v_pre, _ = steady(t0 - half, min(window_s, t0 - t_prev0) - half)
    t1 -= half
    win = min(window_s, t1 - t0)
    v_ss, drift = steady(t1, win)
    m = loads.phase_slice(t, t0, t1)
    dev = v[:, m] - v_pre[:, None]
    dev_pct = 100.0 * (np.minimum(dev.min(axis=1), 0.0) if kind == "increase"
                       else np.maximum(dev.max(axis=1), 0.0))
    rec = _recoveries(t[m], np.abs(v[:, m] - v_ss[:, None]), t0, v_ss, drift,
                      [0.005 * c.v_band_pct for c in ISO_CLASSES], win)
    return v_pre, v_ss, dev_pct, rec


def judged_speed(result: Result) -> np.ndarray:
    """The speed the load steps are judged on ``(n,)`` [rad/s].

    The shaft speed as recorded for a mean-value engine; with firing pulses its cycle-mean
    (:func:`cyclic.cycle_mean_speed`, no cycle reaching across a load step), unless the
    shaft stops or turns back (a stalled run, judged on the raw speed).
    """
    w = result.omega_rad_s
    if cyclic.has_pulses(result.params) and np.all(w > 0):
        steps = [t0 for t0, _, _ in loads.phases(result.params.load, float(result.time_s[-1]))]
        return cyclic.cycle_mean_speed(result.time_s, w, breaks=steps[1:])
    return w


def step_metrics(result: Result, band_pct: float = 2.0,
                 window_s: float = WINDOW_S) -> list[StepMetrics]:
    """Metrics of every load step of a run.

    Args:
        result: the run.
        band_pct: full width of the recovery band [% of rated speed]; default ISO 8528-5's
            alpha_f for G2 (2 %), i.e. +-1 % of rated.
        window_s: length of the steady-state windows at the ends of phases [s].

    Returns:
        One :class:`StepMetrics` per load change, in time order.
    """
    runs = RunBatch([result])
    return steps_of(runs, band_pct, window_s)[0]


class RunBatch:
    """Runs that share their sample times, load, rated speed and recorded columns, stacked.

    Each array is ``(runs, n)``: the judged speed ``w`` (:func:`judged_speed`), the recorded
    speed, inertia, radius, spring force and spindle position, and the voltage (or None).
    """

    def __init__(self, results: Sequence[Result]):
        self.results = list(results)
        first = self.results[0]
        self.t, self.p = first.time_s, first.params
        self.w_ref = self.p.engine.omega_ref
        judged = [judged_speed(r) for r in self.results]
        self.w = np.stack(judged)
        self.steady = _Steady(self.t, self.w)
        # Each column stacked once (the steps and the whole run's metrics read some of the
        # same); the recorded speed is the judged one without firing pulses.
        self._columns: dict[str, np.ndarray] = {}
        if all(j is r.omega_rad_s for j, r in zip(judged, self.results, strict=True)):
            self._columns["omega_rad_s"] = self.w
        self.v = (np.stack([r.extra["V_pu"] for r in self.results])
                  if "V_pu" in first.extra else None)
        self.phases = loads.phases(self.p.load, float(self.t[-1]))

    def column(self, name: str) -> np.ndarray:
        """A recorded column of every run ``(runs, n)``."""
        if name not in self._columns:
            self._columns[name] = np.stack([getattr(r, name) for r in self.results])
        return self._columns[name]


def float_rows(a: np.ndarray) -> list[list[float]]:
    """The rows of ``a`` ``(runs, k)`` as Python floats, each nan ``math.nan`` itself.

    One nan object, as the metrics of one run always gave: two rows with a nan in the same
    place compare equal (``==`` on containers tries identity first).
    """
    return [[math.nan if v != v else v for v in row] for row in a.tolist()]


def _cumulative(x: np.ndarray) -> np.ndarray:
    """Running totals along the last axis, ``(..., n - 1)`` to ``(..., n)``, from 0."""
    return np.concatenate([np.zeros((*x.shape[:-1], 1)), np.cumsum(x, axis=-1)], axis=-1)


def steps_of(runs: RunBatch, band_pct: float = 2.0,
             window_s: float = WINDOW_S) -> list[list[StepMetrics]]:
    """:func:`step_metrics` of each of ``runs``, computed for all of them at once."""
    p, t, w, w_ref, steady = runs.p, runs.t, runs.w, runs.w_ref, runs.steady
    n = len(w)
    v_steady = _Steady(t, runs.v) if runs.v is not None else None
    # Running totals over the whole run, read at each phase's ends: the trapezoid rule's squared
    # error, the sliders' energy and the spindle's travel.
    dt = np.diff(t)
    err2 = (w_ref - w) ** 2
    ise_cum = _cumulative(0.5 * (err2[:, 1:] + err2[:, :-1]) * dt)
    e_cum = slider_energy(t, w, runs.column("J_vif_kgm2"))
    travel_cum = _cumulative(np.abs(np.diff(runs.column("x_tvs_m"), axis=1)))
    out: list[list[StepMetrics]] = [[] for _ in range(n)]
    each = np.arange(n)
    bands = [0.005 * c.band_pct * w_ref for c in ISO_CLASSES] + [0.005 * band_pct * w_ref]
    phases = runs.phases
    for i in range(1, len(phases)):
        t_prev0 = phases[i - 1][0]
        t0, t1, T_after = phases[i]
        T_before = loads.torque_before(p.load, t0)  # the phase before's torque, or its end
        dT = T_after - T_before
        if abs(dT) < MIN_STEP_NM:
            continue
        up = dT > 0
        kind = "increase" if up else "decrease"
        w_pre, _ = steady(t0, min(window_s, t0 - t_prev0))
        win = min(window_s, t1 - t0)
        w_ss, drift = steady(t1, win)
        m = loads.phase_slice(t, t0, t1)
        tp, wp = t[m], w[:, m]
        dev = wp - w_pre[:, None]
        lo, hi = dev.min(axis=1), dev.max(axis=1)
        k = np.argmin(dev, axis=1) if up else np.argmax(dev, axis=1)
        dev_dir = np.minimum(lo, 0.0) if up else np.maximum(hi, 0.0)
        dev_abs = np.maximum(-lo, hi)
        recs = _recoveries(tp, np.abs(wp - w_ss[:, None]), t0, w_ss, drift, bands, win)
        overshoot = (w_ss - lo - w_pre) if up else (hi + w_pre - w_ss)
        ise = (ise_cum[:, m.stop - 1] - ise_cum[:, m.start]) if tp.size else np.zeros(n)
        e_sl = e_cum[:, m] - e_cum[:, m.start][:, None]
        e_peak = e_sl[each, np.argmax(np.abs(e_sl), axis=1)]
        travel = travel_cum[:, m.stop - 1] - travel_cum[:, m.start]
        dev_pct = 100.0 * dev_dir / w_ref
        cols = [w_pre, w_ss, drift, dev_dir, dev_pct, dev_abs, np.maximum(overshoot, 0.0),
                tp[k] - t0, 100.0 * (w_ss - w_pre) / w_ref, recs[:, -1], ise, travel,
                e_sl[:, -1], e_peak]
        if runs.v is not None:
            v_pre, v_ss, v_dev, v_rec = _voltage_steps(t, runs.v, v_steady, t_prev0, t0, t1,
                                                       kind, window_s)
            cols += [v_pre, v_ss, v_dev, v_rec[:, REPORTED_CLASS_INDEX]]
        values = float_rows(np.column_stack(cols))
        recs_l = recs.tolist()
        v_recs = v_rec.tolist() if runs.v is not None else None
        for r, res in enumerate(runs.results):
            (pre, ss, dr, d, d_pct, d_abs, over, t_ext, ss_pct, rec_s, e2, trav, e_last,
             e_pk, *volt) = values[r]
            stalled = res.stalled and t0 <= res.stalled_at_s <= t1 + 1e-9
            rec = dict(zip(ISO_NAMES, recs_l[r], strict=False))
            f_class = "none" if stalled else classify(kind, d_pct, rec)
            voltage, iso = None, f_class
            if volt:
                by = dict(zip(ISO_NAMES, v_recs[r], strict=True))
                v_class = "none" if stalled else classify_voltage(kind, volt[2], by)
                voltage = VoltageStep(*volt, f_class, v_class)
                iso = worst_class([f_class, v_class])
            steps = out[r]
            steps.append(StepMetrics(
                index=len(steps) + 1, t_step_s=t0, t_end_s=t1, T_before_Nm=T_before,
                T_after_Nm=T_after, kind=kind, omega_pre_rad_s=pre, omega_ss_rad_s=ss,
                drift_rad_s2=dr, dev_rad_s=d, dev_pct=d_pct, dev_abs_max_rad_s=d_abs,
                overshoot_rad_s=over, t_extreme_s=t_ext, ss_change_pct=ss_pct,
                recovery_s=rec_s, band_pct=band_pct, ise_rad2_s=e2, throttle_travel_m=trav,
                slider_energy_J=e_last, slider_energy_peak_J=e_pk, iso_class=iso,
                voltage=voltage, stalled=stalled,
            ))
    return out
