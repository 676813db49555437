"""Metrics of the speed within an engine cycle: cyclic irregularity, cycle-mean speed, stop impacts.

With firing pulses on (``engine.orders``) the shaft speed ripples at the firing frequency
(50 Hz for a four-cylinder four-stroke at 1500 rpm). Two things follow:

- the **cyclic irregularity** ``(omega_max - omega_min)/omega_mean`` within each engine cycle is
  a metric of its own, the figure engine data sheets quote and ISO 8528-5 has a clause for;
  behind a flexible coupling the generator's is smaller (the coupling filters the pulses);
- the load-step metrics (dip, recovery into a band of +-1 % of rated) are about the *mean*
  speed: the set's frequency as a frequency meter sees it, not the ripple's peaks. They are
  taken on the **cycle-mean speed**, the time average of the speed over one engine cycle
  centred on each sample, which is the cycle's angle over its duration and removes every
  engine order exactly (each is periodic in the cycle's angle).

An engine cycle is two crank revolutions (:data:`CYCLE_ANGLE_RAD`): every engine in scope is a
four-stroke. All functions work on recorded samples, so they are only as fine as
``sim.record_period``: the ripple's extremes are sampled, not interpolated (at 1 ms and 50 Hz
the sampled peak-to-peak of a pure order 2 is within ``1 - cos(pi f dt)``, 1.2 %, of the true
one), and a contact with a stop shorter than a record period may be missed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..backends.results import Result
from ..model.loads import TIME_SLACK_S
from ..model.params import Params

#: One engine cycle of a four-stroke: two crank revolutions [rad].
CYCLE_ANGLE_RAD = 4.0 * math.pi
#: Fewest recorded samples per engine cycle for the irregularity to be measured: 40 gives at
#: least 20 per period of order 2 (the firing order of a four-cylinder), where the sampled
#: peak-to-peak is within 1.2 % of the true one; coarser records give ``nan``.
MIN_SAMPLES_PER_CYCLE = 40


def has_pulses(p: Params) -> bool:
    """Whether the engine of ``p`` makes firing pulses (``engine.orders`` non-empty)."""
    return bool(p.engine.orders)


def shaft_angle(t: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Shaft angle from the first sample, the trapezoid integral of the speed ``(n,)`` [rad].

    Args:
        t: sample times ``(n,)`` [s].
        omega: shaft speeds ``(n,)`` [rad/s].
    """
    return np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))])


def cycle_mean_speed(t: np.ndarray, omega: np.ndarray, cycle_rad: float = CYCLE_ANGLE_RAD,
                     breaks: Sequence[float] = ()) -> np.ndarray:
    """The time-average speed over one engine cycle centred on each sample ``(n,)`` [rad/s].

    For the sample at shaft angle ``theta`` the window runs from where the shaft was at
    ``theta - cycle/2`` to where it will be at ``theta + cycle/2`` (times interpolated
    linearly between samples), and the mean speed is the window's angle over its duration.
    Near the ends of the trace, and at each time of ``breaks``, the window is cut: a mean
    before a load step does not see the step (a sample at a break time goes with the samples
    before it, the state that the earlier load produced).

    Args:
        t: sample times ``(n,)`` [s], increasing.
        omega: shaft speeds ``(n,)`` [rad/s], all > 0 (the shaft turns forward throughout).
        cycle_rad: the cycle's angle [rad].
        breaks: times [s] no window reaches across (load steps).

    Raises:
        ValueError: if the shaft does not turn forward throughout (the angle must increase).
    """
    if not np.all(omega > 0):
        raise ValueError("cycle_mean_speed needs a shaft turning forward throughout (omega > 0)")
    out = np.asarray(omega, dtype=float).copy()
    cuts = np.searchsorted(t, np.asarray(breaks, dtype=float) + TIME_SLACK_S, side="left")
    edges = [0, *sorted({int(c) for c in cuts if 0 < c < len(t)}), len(t)]
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        ts, ws = t[a:b], omega[a:b]
        if len(ts) < 2:
            continue
        theta = shaft_angle(ts, ws)
        lo = np.maximum(theta - 0.5 * cycle_rad, 0.0)
        hi = np.minimum(theta + 0.5 * cycle_rad, theta[-1])
        out[a:b] = (hi - lo) / (np.interp(hi, theta, ts) - np.interp(lo, theta, ts))
    return out


@dataclass(frozen=True)
class Irregularity:
    """Cyclic irregularity over the complete engine cycles of a window.

    Attributes:
        mean: mean over the cycles of ``(omega_max - omega_min)/omega_mean`` [-].
        max: the largest cycle's value [-].
        n_cycles: number of complete cycles measured.
    """

    mean: float
    max: float
    n_cycles: int


def cyclic_irregularity(t: np.ndarray, omega: np.ndarray, *, t_start: float, t_end: float,
                        theta: np.ndarray | None = None,
                        cycle_rad: float = CYCLE_ANGLE_RAD) -> Irregularity:
    """``(omega_max - omega_min)/omega_mean`` per engine cycle in ``[t_start, t_end]``.

    The cycles are consecutive windows of ``cycle_rad`` of shaft angle from the first sample at
    or after ``t_start``; ``omega_mean`` is each cycle's time average (trapezoid rule).

    Args:
        t: sample times ``(n,)`` [s].
        omega: the speed to measure ``(n,)`` [rad/s] (the shaft's, or the generator's).
        t_start: start of the window [s].
        t_end: end of the window [s].
        theta: the angle that counts the cycles ``(n,)`` [rad]; default the integral of
            ``omega`` (pass the shaft's angle to measure the generator on the shaft's cycles).
        cycle_rad: the cycle's angle [rad].

    Returns:
        The :class:`Irregularity`; ``nan`` values and 0 cycles if the window holds no complete
        cycle or fewer than :data:`MIN_SAMPLES_PER_CYCLE` samples per cycle.
    """
    m = (t >= t_start) & (t <= t_end)
    tw, ww = t[m], omega[m]
    th = (shaft_angle(t, omega) if theta is None else theta)[m]
    none = Irregularity(math.nan, math.nan, 0)
    if len(tw) < 2:
        return none
    cycle = np.floor((th - th[0]) / cycle_rad).astype(int)
    n = int(cycle[-1])  # cycles 0 .. n-1 are complete (cycle n is cut by the window's end)
    if n > 0 and np.all(np.diff(cycle) >= 0):
        return _irregularity_of_runs(tw, ww, cycle, n)
    values = []  # a shaft that turns back: a cycle's samples need not be one run of them
    for i in range(n):
        sel = cycle == i
        if np.count_nonzero(sel) < MIN_SAMPLES_PER_CYCLE:
            return none
        tc, wc = tw[sel], ww[sel]
        mean = np.sum(0.5 * (wc[1:] + wc[:-1]) * np.diff(tc)) / (tc[-1] - tc[0])
        values.append((wc.max() - wc.min()) / mean)
    if not values:
        return none
    return Irregularity(float(np.mean(values)), float(np.max(values)), len(values))


def _irregularity_of_runs(tw: np.ndarray, ww: np.ndarray, cycle: np.ndarray,
                          n: int) -> Irregularity:
    """:func:`cyclic_irregularity` where each cycle's samples are one run (``cycle`` sorted).

    Every cycle at once: the same values as a cycle at a time, to round-off.
    """
    starts = np.searchsorted(cycle, np.arange(n), side="left")
    ends = np.searchsorted(cycle, np.arange(n), side="right")
    if np.any(ends - starts < MIN_SAMPLES_PER_CYCLE):
        return Irregularity(math.nan, math.nan, 0)
    # A cycle's time average: its trapezoid intervals (between its own samples) over its span.
    area = np.concatenate([[0.0], np.cumsum(0.5 * (ww[1:] + ww[:-1]) * np.diff(tw))])
    mean = (area[ends - 1] - area[starts]) / (tw[ends - 1] - tw[starts])
    w = ww[:ends[-1]]
    values = (np.maximum.reduceat(w, starts) - np.minimum.reduceat(w, starts)) / mean
    return Irregularity(float(np.mean(values)), float(np.max(values)), n)


def stop_impacts(p: Params, r: np.ndarray) -> int:
    """How many times a slider at radii ``r`` ``(n,)`` [m] comes into contact with a stop.

    A contact is the pad being penetrated: ``r < flywheel.r_min`` or ``r > flywheel.r_max``.
    Counted are the samples at which a contact begins (a slider that starts a run resting on a
    stop has not hit it). Contacts shorter than the record period may be missed.
    """
    return int(impacts(r, p.flywheel.r_min, p.flywheel.r_max))


def impacts(r: np.ndarray, r_min, r_max) -> np.ndarray:
    """:func:`stop_impacts` along the last axis of ``r`` (one count per run for ``(runs, n)``).

    Args:
        r: radii [m], ``(n,)`` or ``(runs, n)``.
        r_min: the inner stop [m], a number or ``(runs, 1)``.
        r_max: the outer stop [m], a number or ``(runs, 1)``.
    """
    touching = (r < r_min) | (r > r_max)
    return np.count_nonzero(touching[..., 1:] & ~touching[..., :-1], axis=-1)


def cyclic_metrics(result: Result, window_s: float) -> dict[str, float]:
    """Cyclic irregularity over the last ``window_s`` of a run, shaft and generator.

    Keys: ``irregularity`` and ``irregularity_max`` (the shaft, mean and worst cycle),
    ``irregularity_gen`` and ``irregularity_gen_max`` (the generator behind a flexible coupling,
    on the shaft's cycles; the shaft's values on a rigid driveline), ``irregularity_cycles``.
    ``nan`` where the record is too coarse (:data:`MIN_SAMPLES_PER_CYCLE`).
    """
    t, w = result.time_s, result.omega_rad_s
    t0 = float(t[-1]) - window_s
    theta = shaft_angle(t, w)
    shaft = cyclic_irregularity(t, w, t_start=t0, t_end=float(t[-1]), theta=theta)
    w_gen = result.extra.get("omega_gen_rad_s")
    gen = shaft if w_gen is None else cyclic_irregularity(t, w_gen, t_start=t0,
                                                          t_end=float(t[-1]), theta=theta)
    return {"irregularity": shaft.mean, "irregularity_max": shaft.max,
            "irregularity_gen": gen.mean, "irregularity_gen_max": gen.max,
            "irregularity_cycles": float(shaft.n_cycles)}
