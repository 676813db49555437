"""Transient metrics of a run, flat for a table: its steps', its whole run's, its start's.

The metrics of each load step, their definitions and the ISO 8528-5 class each step meets are
:mod:`vif_mujoco.analysis.steps`' (its names are this module's too). With firing pulses on
(``engine.orders``), :func:`run_metrics` adds the cyclic irregularity of the run's end
(:mod:`vif_mujoco.analysis.cyclic`); after a start from rest, :func:`startup_metrics`.

:func:`run_metrics_many` gives the rows of many runs, those that share their sample times and
load computed together: each row is what :func:`run_metrics` gives the run alone.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from ..backends.results import Result
from ..model import loads
from ..model.scenarios import IRREGULARITY_WINDOW_S, starts_from_rest
from . import cyclic
from .iso8528 import (  # noqa: F401 - the classes are part of the metrics' interface
    ISO_CLASSES,
    ISO_RANK,
    REPORTED_CLASS,
    IsoClass,
    classify,
    classify_voltage,
    worst_class,
)
from .steps import (  # noqa: F401 - the steps' metrics are part of the metrics' interface
    DRIFT_FRAC,
    MIN_STEP_NM,
    WINDOW_S,
    RunBatch,
    StepMetrics,
    VoltageStep,
    float_rows,
    judged_speed,
    recovery_time,
    slider_energy,
    steady_speed,
    step_metrics,
    steps_of,
)

#: Most samples of all runs computed together by :func:`run_metrics_many` (so its arrays,
#: ``(runs, samples)``, are about 1 MB: larger ones leave the cache and run slower a sample).
BATCH_SAMPLES = 131_072


def integral_squared_error(t: np.ndarray, omega: np.ndarray, omega_ref: float):
    """``int (omega_ref - omega)^2 dt`` by the trapezoid rule [rad^2/s].

    Args:
        t: sample times ``(n,)`` [s].
        omega: speeds ``(n,)``, or ``(runs, n)`` for several runs at once [rad/s].
        omega_ref: reference speed [rad/s].

    Returns:
        A float, or one per run ``(runs,)``.
    """
    err2 = (omega_ref - omega) ** 2
    out = np.sum(0.5 * (err2[..., 1:] + err2[..., :-1]) * np.diff(t), axis=-1)
    return float(out) if np.ndim(out) == 0 else out


def iso_steps(result: Result, steps: list[StepMetrics] | None = None) -> list[dict]:
    """The ISO 8528-5 table of a run's load steps, one dict per step (``summary["steps"]``).

    Keys: ``from_pct`` and ``to_pct`` (the load before and after, % of rated:
    ``engine.T_rated``), ``frequency_deviation_pct`` (signed, from the pre-step frequency, %
    of rated), ``speed_extreme_rad_s`` (the speed at that deviation), ``frequency_recovery_s``
    and, with an alternator, ``voltage_deviation_pct`` and
    ``voltage_recovery_s`` (in :data:`REPORTED_CLASS`'s bands; ``None`` where not recovered in
    the step or not modelled), ``iso_class_frequency``, ``iso_class_voltage`` and
    ``iso_class`` (the strictest class met by both; a stalled step meets none), ``t_step_s``,
    and ``stalled`` where the engine stalled in the step.
    """
    rated = result.params.engine.T_rated

    def num(x: float):
        # Times are differences of sample times: rounded off their last digits' noise.
        return round(float(x), 9) if math.isfinite(x) else None

    out = []
    for s in step_metrics(result) if steps is None else steps:
        v = s.voltage
        row = {"t_step_s": s.t_step_s, "from_pct": 100.0 * s.T_before_Nm / rated,
               "to_pct": 100.0 * s.T_after_Nm / rated,
               "frequency_deviation_pct": num(s.dev_pct),
               "speed_extreme_rad_s": num(s.omega_pre_rad_s + s.dev_rad_s),
               "frequency_recovery_s": num(s.recovery_s),
               "voltage_deviation_pct": None if v is None else num(v.v_dev_pct),
               "voltage_recovery_s": None if v is None else num(v.v_recovery_s),
               "iso_class_frequency": s.iso_class if v is None else v.iso_class_frequency,
               "iso_class_voltage": None if v is None else v.iso_class_voltage,
               "iso_class": s.iso_class}
        if s.stalled:
            row["stalled"] = True
        out.append(row)
    return out


def step_values(row: dict, key: str) -> list:
    """``row[f"step{i}_{key}"]`` for every step ``i`` of a :func:`run_metrics` row, in order."""
    out, i = [], 1
    while f"step{i}_{key}" in row:
        out.append(row[f"step{i}_{key}"])
        i += 1
    return out


def run_metrics(result: Result, band_pct: float = 2.0,
                window_s: float = WINDOW_S) -> dict[str, float | str]:
    """Flat dict of a run's metrics, for one row of a sweep table.

    Keys: ``step{i}_{field}`` for every step and numeric :class:`StepMetrics` field (and
    ``step{i}_iso_class``); then over the whole run ``iso_class`` (the worst step's class),
    ``dev_max_pct`` (the largest step deviation, absolute), ``dip_max_pct`` (largest dip on a
    load increase), ``omega_noload_rad_s`` (steady speed at the end of the first phase),
    ``droop_pct`` (steady speed at the lowest load minus at the highest, % of rated, from the
    phase ends), ``J_vif_min_kgm2``, ``J_vif_max_kgm2``, ``r1_min_m``, ``r1_max_m``,
    ``F_spring_max_N``, ``omega_min_rad_s``, ``omega_max_rad_s`` (the recorded speed, ripple
    included), ``ise_rad2_s`` (whole run), ``stop_impacts`` (contacts begun by either slider
    with either stop, :func:`cyclic.stop_impacts`). With firing pulses, also the keys of
    :func:`cyclic.cyclic_metrics` over the run's last ``IRREGULARITY_WINDOW_S`` (or the whole
    run if shorter); after a start from rest, those of :func:`startup_metrics`.
    """
    return run_metrics_many([result], band_pct, window_s)[0]


def run_metrics_many(results: Sequence[Result], band_pct: float = 2.0,
                     window_s: float = WINDOW_S) -> list[dict[str, float | str]]:
    """:func:`run_metrics` of each result, in order.

    Runs with the same sample times, load and rated speed (a sweep's, a chunk of a study's)
    are computed together, each numpy call on all of them: the same values as one by one,
    at a fraction of the Python's cost.
    """
    groups: dict[tuple, list[int]] = {}
    for i, r in enumerate(results):
        key = (r.time_s.tobytes(), r.params.load, r.params.engine.omega_ref,
               "V_pu" in r.extra)
        groups.setdefault(key, []).append(i)
    rows: list[dict] = [{} for _ in results]
    for same in groups.values():
        # A batch's arrays stay in the cache: about a megabyte each.
        size = max(1, BATCH_SAMPLES // len(results[same[0]].time_s))
        for at in range(0, len(same), size):
            idx = same[at: at + size]
            runs = RunBatch([results[i] for i in idx])
            for i, row in zip(idx, _rows(runs, band_pct, window_s), strict=True):
                rows[i] = row
    return rows


@functools.cache
def _step_key(index: int, name: str) -> str:
    """A step's column in a :func:`run_metrics` row: ``step{index}_{name}``."""
    return f"step{index}_{name}"


def _rows(runs: RunBatch, band_pct: float, window_s: float) -> list[dict[str, float | str]]:
    """The :func:`run_metrics` rows of ``runs``."""
    t, steady, w_ref = runs.t, runs.steady, runs.w_ref
    steps = steps_of(runs, band_pct, window_s)
    load = runs.p.load
    ends = [(loads.torque_before(load, t1), steady(t1, min(window_s, t1 - t0))[0].tolist())
            for t0, t1, _ in runs.phases]
    lo = min(ends, key=lambda e: e[0])[1]
    hi = max(ends, key=lambda e: e[0])[1]
    J, r1, r2 = runs.column("J_vif_kgm2"), runs.column("r1_m"), runs.column("r2_m")
    omega, force = runs.column("omega_rad_s"), runs.column("F_spring_N")
    stops = np.array([(r.params.flywheel.r_min, r.params.flywheel.r_max)
                      for r in runs.results])
    r_min, r_max = stops[:, :1], stops[:, 1:]
    whole = float_rows(np.column_stack([
        J.min(axis=1), J.max(axis=1), r1.min(axis=1), r1.max(axis=1), force.max(axis=1),
        omega.min(axis=1), omega.max(axis=1), integral_squared_error(t, omega, w_ref),
        cyclic.impacts(r1, r_min, r_max) + cyclic.impacts(r2, r_min, r_max)]))
    skip = ("index", "kind", "band_pct")
    out = []
    for r, result in enumerate(runs.results):
        row: dict[str, float | str] = {}
        for s in steps[r]:
            for k, v in s.as_dict().items():
                if k not in skip:
                    row[_step_key(s.index, k)] = v
        if result.stalled:
            row["stalled_at_s"] = result.stalled_at_s
        dips = [-s.dev_pct for s in steps[r] if s.kind == "increase"]
        if any(s.voltage is not None for s in steps[r]):
            row["v_dip_max_pct"] = max((-s.voltage.v_dev_pct for s in steps[r]
                                        if s.kind == "increase"), default=math.nan)
        J_min, J_max, r1_min, r1_max, f_max, w_min, w_max, ise, impacts = whole[r]
        row.update({
            "iso_class": worst_class([s.iso_class for s in steps[r]]),
            "dev_max_pct": max((abs(s.dev_pct) for s in steps[r]), default=math.nan),
            "dip_max_pct": max(dips, default=math.nan),
            "omega_noload_rad_s": ends[0][1][r],
            "droop_pct": 100.0 * (lo[r] - hi[r]) / w_ref,
            "J_vif_min_kgm2": J_min,
            "J_vif_max_kgm2": J_max,
            "r1_min_m": r1_min,
            "r1_max_m": r1_max,
            "F_spring_max_N": f_max,
            "omega_min_rad_s": w_min,
            "omega_max_rad_s": w_max,
            "ise_rad2_s": ise,
            "stop_impacts": impacts,
        })
        if cyclic.has_pulses(result.params):
            row.update(cyclic.cyclic_metrics(result, min(IRREGULARITY_WINDOW_S,
                                                         float(t[-1] - t[0]))))
        if starts_from_rest(result.params):
            row.update(startup_metrics(result, band_pct))
        out.append(row)
    return out


def startup_metrics(result: Result, band_pct: float = 2.0) -> dict[str, float]:
    """What a start from rest achieved (the ``startup`` scenario), from the recorded samples.

    Args:
        result: a run that starts with the shaft at rest.
        band_pct: full width of the rated band [% of rated speed] (default +-1 %).

    Returns:
        ``startup_reach_s``: first time the speed reaches the band's lower edge [s];
        ``startup_settle_s``: time from which the speed stays in the band to the end [s] (nan if
        it never settles); ``ready_to_load_s``: time from which the frequency and, with an
        alternator, the voltage are at least ``controller.ready_pct`` of rated and stay so, the
        genset controller's "available" (a transfer switch's 90 % pickups, docs/
        genset-sources.md) [s] (nan if never); ``startup_overshoot_pct``: largest speed above
        rated [% of rated]; ``starter_engaged_s``: how long the starter cranked [s];
        ``starter_energy_J``: the work the starter did, ``int T_starter omega dt`` [J];
        ``peak_shaft_torque_Nm``: the largest torque engine and starter put on the shaft,
        pulses included [N m]. Integrals and extremes are over the recorded samples, so as fine
        as ``sim.record_period``.
    """
    t, w = result.time_s, result.omega_rad_s
    p = result.params
    w_ref = p.engine.omega_ref
    half = 0.005 * band_pct * w_ref
    reach = np.flatnonzero(w >= w_ref - half)
    settle = _stays_from(t, np.abs(w - w_ref) <= half)
    ok = w >= 0.01 * p.controller.ready_pct * w_ref
    if "V_pu" in result.extra:
        ok &= result.extra["V_pu"] >= 0.01 * p.controller.ready_pct
    T_st = result.extra.get("T_starter_Nm", np.zeros_like(t))
    engaged = np.flatnonzero(T_st > 0)
    p_st = T_st * w
    torque = result.T_de_Nm + T_st + result.extra.get("T_pulse_Nm", 0.0)
    return {
        "startup_reach_s": float(t[reach[0]]) if reach.size else math.nan,
        "startup_settle_s": settle,
        "ready_to_load_s": _stays_from(t, ok),
        "startup_overshoot_pct": float(100.0 * max(0.0, w.max() - w_ref) / w_ref),
        "starter_engaged_s": float(t[engaged[-1] + 1] - t[0]) if engaged.size and
        engaged[-1] + 1 < len(t) else (float(t[-1]) if engaged.size else 0.0),
        "starter_energy_J": float(np.sum(0.5 * (p_st[1:] + p_st[:-1]) * np.diff(t))),
        "peak_shaft_torque_Nm": float(np.max(np.abs(torque))),
    }


def _stays_from(t: np.ndarray, inside: np.ndarray) -> float:
    """The time from which ``inside`` holds to the end [s]: 0 if always, nan if not at the end."""
    outside = np.flatnonzero(~inside)
    if outside.size == 0:
        return 0.0
    if outside[-1] == len(t) - 1:
        return math.nan
    return float(t[outside[-1] + 1])
