"""The governor loop as a sampled linear system: stability, margins, and a PID tuning.

The FIF engine linearised about its rated operating point, exactly as the simulators run it:
between samples the shaft (Eq. 8), the throttle spindle (Eq. 11) and, where there is one, the
torque lag integrate with the engine torque (Eq. 12, evaluated at the sample) and the delayed
PID output held (with a lag on part of the torque, ``engine.lag_share = beta < 1``, the share
``1 - beta`` of the held torque acts on the shaft at once and the lag is fed ``beta`` of it);
at each sample the PID updates its integral and previous error, and the command and the
torque move down their delay lines (the governor's ``delay``, the engine's dead time
``T_d``). A rigid generator adds its inertia; the load does not enter stability.
The sliders are held at ``r_max`` (the FIF), the full-load limit and the stops are not active
(small signals about the rated point).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..model import inertia
from ..model.coerce import whole_ratio
from ..model.params import Params, check_params

#: The margins are searched up to these: a gain factor (beyond it the gain margin is ``inf``)
#: and an extra transport delay [s] (a loop still stable with it has at least this margin).
MAX_GAIN_MARGIN = 1e3
MAX_DELAY_MARGIN_S = 0.5


def one_blas_thread(fn):
    """Run ``fn`` with the BLAS library held to one thread.

    The loop's matrices are small (tens to a few hundred states, the delay margin's search
    the largest) and are solved one after another: OpenBLAS's threads only cost here, 12x the
    CPU time of one thread for ``summarize`` on genset-44kw, and far more wall time on a
    machine whose cores are busy (benchmarks/README.md, "Commands end to end").
    """
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from threadpoolctl import threadpool_limits

        with threadpool_limits(1, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper


def closed_loop_matrix(p: Params, *, gain: float = 1.0, extra_delay: int = 0) -> np.ndarray:
    """The one-sample map of the linear closed loop (see the module docstring).

    Args:
        p: parameters.
        gain: factor on the PID's three gains (1: as set), for the gain margin.
        extra_delay: samples of transport delay added to the governor's, for the delay margin.

    Returns:
        ``F`` ``(m, m)``: state ``[domega, dx, dv, (dL), I, e_prev, u-line, T-line]``
        (``dL``, the torque lag's state, only with ``engine.tau_T > 0``).
    """
    from scipy.linalg import expm

    e, t, g = p.engine, p.throttle, p.governor
    Ts = p.sample_period
    n_u = whole_ratio(g.delay, Ts) + extra_delay
    n_T = whole_ratio(e.T_d, Ts)
    J = e.J_DE + inertia.J_vif_max(p.flywheel) + p.driveline.J_gen
    # Small signals about the rated point: the build-up lag (the slower one, the worst case).
    lag = e.tau_T > 0
    nz = 4 if lag else 3
    # Continuous plant z = [domega, dx, dv, (L)] with inputs [T_cmd, u_delayed]; the shaft
    # receives (1 - beta) T_cmd + L, L' = (beta T_cmd - L)/tau_T (beta = 1: L alone).
    Ac = np.zeros((nz, nz))
    Bc = np.zeros((nz, 2))
    Ac[0, 0] = -p.friction.C_F / J
    Ac[1, 2] = 1.0
    Ac[2, 1], Ac[2, 2] = -t.K_stvs / t.m_tvs, -t.R_tvs / t.m_tvs
    Bc[2, 1] = t.k_G * t.R_a / t.m_tvs
    if lag:
        beta = e.lag_share
        Ac[0, 3] = 1.0 / J
        Ac[3, 3] = -1.0 / e.tau_T
        Bc[3, 0] = beta / e.tau_T
        Bc[0, 0] = (1.0 - beta) / J
    else:
        Bc[0, 0] = 1.0 / J
    M = expm(np.block([[Ac, Bc], [np.zeros((2, nz + 2))]]) * Ts)
    Phi, Gam = M[:nz, :nz], M[:nz, nz:]
    i_I, i_ep, i_u, i_T = nz, nz + 1, nz + 2, nz + 2 + n_u
    m = i_T + n_T
    row = {name: np.zeros(m) for name in ("e", "I", "ep", "T")}
    row["e"][0] = -1.0
    row["I"][i_I] = 1.0
    row["I"] += Ts * row["e"]
    row["ep"][i_ep] = 1.0
    u_row = gain * (g.Kp * row["e"] + g.Ki * row["I"] + g.Kd * (row["e"] - row["ep"]) / Ts)
    row["T"][0], row["T"][1] = e.c, e.a
    ud_row = u_row if n_u == 0 else np.eye(m)[i_u + n_u - 1]
    Td_row = row["T"] if n_T == 0 else np.eye(m)[i_T + n_T - 1]
    F = np.zeros((m, m))
    F[:nz, :nz] = Phi
    F[:nz, :] += np.outer(Gam[:, 0], Td_row) + np.outer(Gam[:, 1], ud_row)
    F[i_I] = row["I"]
    F[i_ep] = row["e"]
    for start, n, first in ((i_u, n_u, u_row), (i_T, n_T, row["T"])):
        if n:
            F[start] = first
            for i in range(1, n):
                F[start + i, start + i - 1] = 1.0
    return F


def closed_loop_eigenvalues(p: Params, **kw) -> np.ndarray:
    """Eigenvalues of :func:`closed_loop_matrix`; stable if all lie inside the unit circle."""
    return np.linalg.eigvals(closed_loop_matrix(p, **kw))


def spectral_radius(p: Params, **kw) -> float:
    """Largest eigenvalue magnitude of the loop's one-sample map."""
    return float(np.abs(closed_loop_eigenvalues(p, **kw)).max())


@one_blas_thread
def stability_limit_J_DE(p: Params, lo: float = 1e-3, hi: float | None = None) -> float:
    """Smallest engine inertia J_DE whose FIF loop is stable.

    Bisection between ``lo`` and ``hi`` [kg m^2] (default ``p.engine.J_DE``); ``nan`` if ``hi``
    itself is unstable, ``lo`` if everything down to ``lo`` is stable.
    """
    hi = p.engine.J_DE if hi is None else hi

    def stable(J):
        return spectral_radius(p.replace(**{"engine.J_DE": J})) < 1.0

    if not stable(hi):
        return math.nan
    if stable(lo):
        return lo
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if stable(mid) else (mid, hi)
    return hi


@dataclass(frozen=True)
class LoopSummary:
    """The governor loop's dynamics and margins at the rated point.

    Attributes:
        spectral_radius: largest eigenvalue magnitude per sample [-] (< 1: stable).
        slowest_rate_1_s: decay rate of the slowest mode [1/s] (negative: growing).
        damping: damping ratio of the least-damped oscillating mode [-] (nan if none), of
            :func:`oscillating_modes`.
        frequency_hz: that mode's frequency [Hz].
        gain_margin: factor on the PID gains that makes the loop unstable [-] (inf if none up to
            :data:`MAX_GAIN_MARGIN`).
        delay_margin_s: extra transport delay the loop stands before it goes unstable [s]
            (:data:`MAX_DELAY_MARGIN_S` if it stands that much).
    """

    spectral_radius: float
    slowest_rate_1_s: float
    damping: float
    frequency_hz: float
    gain_margin: float
    delay_margin_s: float


def oscillating_modes(p: Params, ev: np.ndarray) -> list[complex]:
    """The loop's oscillating modes ``s`` [1/s] whose damping the governor is judged by.

    From the eigenvalues ``ev`` of :func:`closed_loop_matrix`: those with ``Im s > 0`` below
    half the Nyquist frequency, except modes that decay faster than the loop's transport delay
    (``governor.delay + engine.T_d``) lets the governor act on them (``-Re s`` above its
    inverse). Those are the delay lines' own modes, ``1/(delay + T_d)`` apart in frequency:
    Eq. 12's speed term fed back through the dead time, which a direct share of the torque
    (``engine.lag_share < 1``) leaves unfiltered. On genset-44kw with ``lag_share`` 0.29 they
    decay at 410-460 1/s (the governor's modes at 1-10 1/s) with damping ratios down to 0.34,
    whatever the gains; counting them would make any damping floor above that unreachable.
    """
    Ts = p.sample_period
    transport = p.governor.delay + p.engine.T_d
    fastest = 1.0 / transport if transport > 0 else math.inf
    s = np.log(ev[np.abs(ev) > 0].astype(complex)) / Ts  # a pure delay's eigenvalues are 0
    return [z for z in s if z.imag > 1e-6 and abs(z) < 0.5 * math.pi / Ts
            and -z.real <= fastest]


@one_blas_thread
def summarize(p: Params) -> LoopSummary:
    """The loop's :class:`LoopSummary` (eigenvalues, gain and delay margins)."""
    p = check_params(p, "p")
    Ts = p.sample_period
    ev = closed_loop_eigenvalues(p)
    rho = float(np.abs(ev).max())
    osc = oscillating_modes(p, ev)
    worst = min(osc, key=lambda z: -z.real / abs(z)) if osc else None
    stable = rho < 1.0
    gain = math.inf
    if stable:
        lo, hi = 1.0, MAX_GAIN_MARGIN
        if spectral_radius(p, gain=hi) >= 1.0:
            for _ in range(50):
                mid = math.sqrt(lo * hi)
                lo, hi = (mid, hi) if spectral_radius(p, gain=mid) < 1.0 else (lo, mid)
            gain = lo
    delay = 0
    if stable:
        delay = _delay_margin(p, round(MAX_DELAY_MARGIN_S / Ts))
    return LoopSummary(rho, -math.log(rho) / Ts,
                       -worst.real / abs(worst) if worst is not None else math.nan,
                       worst.imag / (2 * math.pi) if worst is not None else math.nan,
                       gain if stable else math.nan, delay * Ts if stable else math.nan)


def _delay_margin(p: Params, cap: int) -> int:
    """The largest extra delay [samples] up to ``cap`` before the first that destabilises.

    Doubled from one sample until the loop goes unstable, then bisected: each extra sample is
    a state more, so the probes stay near the margin's size instead of starting at ``cap``
    (genset-44kw: 241 samples of 500, 2.2x less work than bisecting from the cap).
    """
    lo, hi = 0, 1
    while hi < cap and spectral_radius(p, extra_delay=hi) < 1.0:
        lo, hi = hi, 2 * hi
    if hi >= cap:
        if spectral_radius(p, extra_delay=cap) < 1.0:
            return cap
        hi = cap
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if spectral_radius(p, extra_delay=mid) < 1.0 else (lo, mid)
    return lo


@one_blas_thread
def least_damping(p: Params) -> float:
    """Damping ratio of the loop's least-damped oscillating mode (1 if none oscillates).

    Over :func:`oscillating_modes`.
    """
    osc = oscillating_modes(p, closed_loop_eigenvalues(p))
    return min((-z.real / abs(z) for z in osc), default=1.0)


@one_blas_thread
def tune_pid(p: Params, *, min_damping: float = 0.5, derivative: bool = True,
             start: tuple[float, ...] = (1.0, 1.0, 0.01)) -> dict[str, float]:
    """PID gains for the FIF loop of ``p``: the fastest decay with every mode damped enough.

    Minimises the loop's spectral radius (the slowest mode's decay) over ``Kp``, ``Ki`` and,
    with ``derivative``, ``Kd`` (searched in their logarithms, Nelder-Mead from ``start``),
    with the least-damped oscillating mode's damping ratio kept at ``min_damping`` or more.
    Without ``derivative`` the governor is a PI (``Kd = 0``): the unfiltered derivative of a
    speed with firing pulses on it would put the pulses on the actuator. Deterministic for
    given parameters; the margins that result are :func:`summarize`'s.

    Returns:
        ``{"Kp": ..., "Ki": ..., "Kd": ...}`` [u per rad/s, u per rad, u per rad/s^2].
    """
    from scipy.optimize import minimize

    def with_gains(x):
        Kp, Ki, Kd = (*np.exp(x), 0.0) if not derivative else np.exp(x)
        return p.replace(**{"governor.Kp": Kp, "governor.Ki": Ki, "governor.Kd": Kd})

    def cost(x):
        q = with_gains(x)
        shortfall = max(0.0, min_damping - least_damping(q))
        return spectral_radius(q) + 10.0 * shortfall

    x0 = np.log(start[:3] if derivative else start[:2])
    best = minimize(cost, x0, method="Nelder-Mead",
                    options={"xatol": 1e-4, "fatol": 1e-9, "maxiter": 4000})
    gains = [float(v) for v in np.exp(best.x)] + ([] if derivative else [0.0])
    return dict(zip(("Kp", "Ki", "Kd"), gains, strict=True))


def steady_torque(p: Params, omega_rad_s: float, integral: float = 0.0) -> float:
    """The engine's mean torque at speed ``omega`` with the spindle at rest where the PID holds it.

    Eq. 11 at rest puts the spindle at ``x = k_G R_a u / K_stvs`` (within its stops), with the
    PID's output ``u = u_bias + Kp e + Ki I`` at the speed error ``e = omega_ref - omega``
    (no derivative at a steady speed); Eq. 12 then gives the torque, cut to full load. It is
    the most the engine delivers at that speed for the integral ``I`` its governor has built.

    Args:
        p: parameters.
        omega_rad_s: shaft speed [rad/s].
        integral: the PID's integral of the speed error so far [rad].

    Returns:
        The torque [N m].
    """
    from ..model.governor import eq12_torque, full_load, hold_command

    e, t, g = p.engine, p.throttle, p.governor
    err = e.omega_ref - omega_rad_s
    u = hold_command(p) + g.Kp * err + g.Ki * integral
    x = min(max(t.k_G * t.R_a * u / t.K_stvs, t.x_min), t.x_max)
    T = eq12_torque(e.d, e.c, e.a, e.omega_ref, e.x0, omega_rad_s, x)
    return float(min(T, full_load(omega_rad_s, e.T_max, e.T_max_omega, e.T_max_curve)))


#: Speeds at which :func:`load_capacity` evaluates the engine, from the lowest to rated speed
#: (the steady torque is linear between the stops' and full load's corners).
CAPACITY_POINTS = 201
#: The lowest speed :func:`load_capacity` looks at, as a fraction of rated (or the run's lowest
#: if lower). Our assumption: an engine that holds a load only below half its rated speed does
#: not carry it in any sense a generating set needs.
CAPACITY_LOWEST = 0.5


def load_capacity(result) -> dict:
    """Whether the engine of a run can carry the run's largest load, from its parameters.

    The engine's steady torque (:func:`steady_torque`) at every speed from
    :data:`CAPACITY_LOWEST` of rated (or the run's lowest speed, if lower) to rated, with the
    largest integral of the speed error the run built, against the run's largest load torque.

    Args:
        result: a :class:`~vif_mujoco.backends.results.Result`.

    Returns:
        ``carries`` (bool), ``load_max_Nm``, ``engine_max_Nm`` (the most the engine gives at
        any of those speeds) and ``at_omega_rad_s`` (where), ``speeds_from_rad_s`` (the lowest
        of those speeds), ``T_rated_point_Nm`` (Eq. 12's
        ``d``, at rated speed and throttle), ``engine_at_min_Nm`` (at the run's lowest speed),
        ``omega_start_rad_s``, ``omega_min_rad_s``, ``omega_final_rad_s``, ``T_de_max_Nm``
        (the most the run's engine gave), ``torque_per_rad_s`` (how much the steady torque
        rises per rad/s the speed falls, from its two ends; negative: it falls).
    """
    p = result.params
    t, w = np.asarray(result.time_s), np.asarray(result.omega_rad_s)
    w_ref = p.engine.omega_ref
    err = w_ref - w
    # The PID's integral as the run built it (trapezoids), its largest value.
    integral = float(np.max(np.concatenate([[0.0], np.cumsum(
        0.5 * (err[1:] + err[:-1]) * np.diff(t))]))) if len(t) > 1 else 0.0
    w_min = float(min(np.min(w), CAPACITY_LOWEST * w_ref))
    speeds = np.linspace(w_min, w_ref, CAPACITY_POINTS)
    torques = np.array([steady_torque(p, s, integral) for s in speeds])
    best = int(np.argmax(torques))
    load_max = float(np.max(result.T_load_Nm))
    span = w_ref - w_min
    return {
        "carries": bool(load_max <= torques[best]),
        "load_max_Nm": load_max,
        "engine_max_Nm": float(torques[best]),
        "at_omega_rad_s": float(speeds[best]),
        "speeds_from_rad_s": w_min,
        "T_rated_point_Nm": float(p.engine.d),
        "engine_at_min_Nm": steady_torque(p, float(np.min(w)), integral),
        "torque_per_rad_s": float((torques[0] - torques[-1]) / span) if span > 0 else 0.0,
        "omega_start_rad_s": float(w[0]),
        "omega_min_rad_s": float(np.min(w)),
        "omega_final_rad_s": float(w[-1]),
        "T_de_max_Nm": float(np.max(result.T_de_Nm)),
    }
