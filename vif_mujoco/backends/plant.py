"""The analytic model's right-hand side, written once for both analytic backends.

Eqs. 8-12 as a first-order system with the governor's inputs held between samples:

- Eq. 8 as ``d(J omega)/dt = T_DE - T_load - C_F omega`` with ``J = J_DE + J_vif(r1, r2)``;
- Eqs. 9-10, ``m_s r'' = m_s omega^2 r - F_radial(r) - R_sfrtn r' + F_pad``;
- padded stops at ``r_min`` and ``r_max``: ``F_pad = max(0, K_pad p + R_pad p')`` pushing out of
  the stop, ``p`` the penetration (the same law as the MuJoCo model's limits);
- gravity ``g`` (default 0) in the flywheel plane along world -y, slider 1 at angle theta and
  slider 2 at theta + pi;
- Eq. 11, the throttle spindle.

For the FIF the sliders are held at ``r_max``: their derivatives are zero.

The engine physics beyond the paper, each off by default (and then the arithmetic is the
paper model's, bit for bit): the springs' preload (``F_pre``, added to each spring's tension),
the spindle's stops (the pad law with ``K_stop``, ``R_stop``), the starter's torque (an input
held like the engine's), the firing-order pulses ``sum_k (A_k + g_k T_mean) cos(k theta +
phi_k)`` on the engine shaft, the first-order lag of the share ``beta`` (``lag_share``) of the
delivered torque (state ``L``: the shaft receives ``T_shaft = (1 - beta) T_cmd + L``,
``L' = (beta T_cmd - L)/tau``, ``tau`` = ``tau_T`` while it builds up and ``tau_T_down``
while it falls; with ``beta = 1`` the whole torque, ``T_shaft = L``) and the generator behind
a torsional coupling (states ``theta_gen``, ``omega_gen``; the load acts on the generator).

The functions are plain Python on floats and sequences, so the adaptive reference
(:mod:`vif_mujoco.backends.ode`) calls them as they are, and the compiled backend
(:mod:`vif_mujoco.backends.compiled`) compiles the very same functions with numba (nothing
here imports numba). They take the model's constants as one flat sequence built by
:func:`constants`, indexed by the ``C_*`` names, so that a compiled batch can hold one row of
constants per design.
"""

from __future__ import annotations

import math

from ..errors import ParamError
from ..model import inertia
from ..model.params import N_BASE_STATES, STATE, Params
from ..model.springs import natural_length

#: Indices into the constants of :func:`constants`.
(C_VIF, C_M, C_J0, C_CF, C_RS, C_K2, C_RI2, C_L0, C_RMIN, C_RMAX, C_KPAD, C_RPAD, C_G,
 C_MTVS, C_KTVS, C_RTVS, C_GAIN,
 C_EXT, C_FPRE2, C_XMIN, C_XMAX, C_KSTOP, C_RSTOP, C_TAU, C_TAUD, C_BETA, C_KC, C_CC, C_JGEN,
 C_BASE, C_INVM, C_INVMT, C_NORD, C_ORD) = range(34)
#: The constants only the sliders' equations read (:func:`rates` reads them only where
#: ``C_VIF`` is set): a FIF's sliders are fixed, and these have no effect on its run.
SLIDER_ONLY = (C_RS, C_K2, C_RI2, C_L0, C_RMIN, C_RMAX, C_KPAD, C_RPAD, C_G, C_INVM, C_FPRE2)
#: Engine orders a design may have; order ``i`` takes the :data:`ORDER_SLOTS` constants from
#: ``C_ORD + ORDER_SLOTS*i``: the order ``k``, the amplitude at zero mean torque, the phase,
#: the gain on the torque, and the phase's cosine and sine.
MAX_ORDERS = 8
ORDER_SLOTS = 6
#: Orders up to this are summed by recurrence on their base order (``C_BASE``).
MAX_RECURRENCE_ORDER = 24.0
#: Number of constants.
N_CONST = C_ORD + ORDER_SLOTS * MAX_ORDERS
#: Number of states of the full layout (:data:`vif_mujoco.model.params.STATE`).
N_STATE = len(STATE)


def constants(p: Params, flywheel: str = "vif") -> list[float]:
    """The right-hand side's constants for one design, SI units, indexed by ``C_*``.

    Raises:
        ParamError: for more engine orders than :data:`MAX_ORDERS`.
    """
    fw, t, e, dl = p.flywheel, p.throttle, p.engine, p.driveline
    c = [0.0] * N_CONST
    c[C_VIF] = 1.0 if flywheel == "vif" else 0.0
    c[C_M] = inertia.slider_mass(fw)
    c[C_J0] = p.engine.J_DE + inertia.J_fxd(fw) + 2 * inertia.slider_own_inertia(fw)
    if dl.J_gen > 0 and not dl.flexible:
        c[C_J0] += dl.J_gen  # a rigid coupling: the generator turns with the shaft
    c[C_CF] = p.friction.C_F
    c[C_RS] = p.friction.R_sfrtn
    c[C_K2] = 2.0 * p.springs.k_s
    c[C_RI2] = p.R_i**2
    c[C_L0] = natural_length(p)
    c[C_RMIN], c[C_RMAX] = fw.r_min, fw.r_max
    c[C_KPAD], c[C_RPAD] = p.stops.K_pad, p.stops.R_pad
    c[C_G] = p.sim.gravity
    c[C_MTVS], c[C_KTVS], c[C_RTVS], c[C_GAIN] = t.m_tvs, t.K_stvs, t.R_tvs, t.k_G * t.R_a
    # Reciprocals of the masses: a multiplication in every stage instead of a division.
    c[C_INVM], c[C_INVMT] = 1.0 / c[C_M], 1.0 / t.m_tvs
    c[C_FPRE2] = 2.0 * p.springs.F_pre
    c[C_XMIN], c[C_XMAX], c[C_KSTOP], c[C_RSTOP] = t.x_min, t.x_max, t.K_stop, t.R_stop
    c[C_TAU], c[C_TAUD], c[C_BETA] = e.tau_T, e.tau_T_fall, e.lag_share
    if dl.flexible:
        c[C_KC], c[C_CC], c[C_JGEN] = dl.k_c, dl.c_c, dl.J_gen
    if len(e.orders) > MAX_ORDERS:
        raise ParamError(f"engine.orders: {len(e.orders)} orders, at most {MAX_ORDERS}")
    c[C_NORD] = float(len(e.orders))
    gains = e.order_gains or (0.0,) * len(e.orders)
    for i, (k, A, phi, gain) in enumerate(zip(e.orders, e.order_torques, e.order_phases, gains,
                                              strict=True)):
        j = C_ORD + ORDER_SLOTS * i
        c[j: j + ORDER_SLOTS] = (k, A, phi, gain, math.cos(phi), math.sin(phi))
    c[C_BASE] = base_order(e.orders)
    c[C_EXT] = 1.0 if (e.orders or t.limited or e.tau_T > 0 or dl.flexible) else 0.0
    return c


def n_states(c) -> int:
    """How many states a design with constants ``c`` integrates."""
    return N_STATE if c[C_TAU] > 0.0 or c[C_KC] > 0.0 else N_BASE_STATES


def pad_force(c, r: float, v: float) -> float:
    """Stop force on a slider at radius ``r`` [m] moving at ``v`` [m/s]; outward positive [N]."""
    return stop_force(r, v, c[C_RMIN], c[C_RMAX], c[C_KPAD], c[C_RPAD])


def stop_force(x: float, v: float, lo: float, hi: float, K: float, R: float) -> float:
    """The pad law of a stop pair at ``lo`` and ``hi``: ``max(0, K p + R p')`` out of the stop.

    Args:
        x: position [m].
        v: speed [m/s].
        lo: lower stop [m].
        hi: upper stop [m].
        K: pad stiffness [N/m].
        R: pad damping [N s/m].

    Returns:
        The force, positive towards ``hi`` [N].
    """
    if x < lo:
        return max(0.0, K * (lo - x) - R * v)
    if x > hi:
        return -max(0.0, K * (x - hi) + R * v)
    return 0.0


def slider_accel(c, omega: float, r: float, v: float, g_radial: float) -> float:
    """Radial acceleration of one slider (Eq. 9) [m/s^2]."""
    L = math.sqrt(c[C_RI2] + r * r)
    f_spring = c[C_K2] * (L - c[C_L0]) * r / L
    if c[C_FPRE2] != 0.0:
        f_spring += c[C_FPRE2] * r / L
    f = (c[C_M] * (omega * omega * r + g_radial) - f_spring - c[C_RS] * v
         + pad_force(c, r, v))
    return f * c[C_INVM]


def base_order(orders) -> float:
    """The largest order of which every one of ``orders`` is a whole multiple, or 0.

    A multiple of 1/2 itself (a four-stroke engine's orders are multiples of 1/2); 0 if some
    order is not a multiple of 1/2 within :data:`MAX_RECURRENCE_ORDER` (then :func:`order_torque`
    takes one cosine an order).
    """
    halves = [round(2.0 * k) for k in orders]
    if not orders or any(h != 2.0 * k or not 0.0 < k <= MAX_RECURRENCE_ORDER
                         for h, k in zip(halves, orders, strict=True)):
        return 0.0
    return 0.5 * math.gcd(*halves)


def order_torque(c, theta: float, T_mean: float) -> float:
    """The firing-order pulses at shaft angle ``theta`` [rad] and mean torque ``T_mean`` [N m].

    ``sum_i (A_i + g_i T_mean) cos(k_i theta + phi_i)``. Where every order is a whole multiple
    ``m_i`` of a base order ``b`` (``C_BASE``, :func:`base_order`), ``cos`` and ``sin`` of
    ``k_i theta`` come from one cosine and one sine of ``b theta`` by the angle-addition
    recurrence, and the phase from its cosine and sine: the same sum to round-off (the
    recurrence's error grows with ``m_i``, the direct form's with ``k_i theta``) at about a
    third of the cost of a cosine an order, in each of the four RK4 stages of every step.
    """
    n = int(c[C_NORD])
    out = 0.0
    b = c[C_BASE]
    if b > 0.0 and n > 0:
        ch, sh = math.cos(b * theta), math.sin(b * theta)
        cm, sm, m = 1.0, 0.0, 0  # cos and sin of m b theta
        for i in range(n):
            j = C_ORD + ORDER_SLOTS * i
            target = int(c[j] / b + 0.5)
            if target < m:  # orders out of order: start again from 0
                cm, sm, m = 1.0, 0.0, 0
            while m < target:
                cm, sm = cm * ch - sm * sh, sm * ch + cm * sh
                m += 1
            out += (c[j + 1] + c[j + 3] * T_mean) * (cm * c[j + 4] - sm * c[j + 5])
        return out
    for i in range(n):
        j = C_ORD + ORDER_SLOTS * i
        out += (c[j + 1] + c[j + 3] * T_mean) * math.cos(c[j] * theta + c[j + 2])
    return out


def rates(c, y, T_de: float, u: float, T_load: float, T_st: float) -> tuple:
    """The time derivative of the state ``y``, for held inputs, as a tuple of 11 floats.

    Args:
        c: the constants of :func:`constants`.
        y: the state, layout :data:`vif_mujoco.model.params.STATE`, :func:`n_states` long
            (or longer: the states beyond are not read).
        T_de: engine torque commanded and held [N m] (with a lag, the lag's input).
        u: actuator command held on the spindle [-].
        T_load: load torque held [N m].
        T_st: starter torque held [N m].

    Returns:
        The derivative in the full layout (:data:`N_STATE` values); those of states a design
        does not integrate are 0. A tuple, not an array, so that the compiled kernel keeps
        the state in registers through its RK4 stages.
    """
    th, w, r1, v1, r2, v2, x, xd = y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7]
    m, g = c[C_M], c[C_G]
    J = c[C_J0] + m * (r1 * r1 + r2 * r2)
    xdd = c[C_GAIN] * u - c[C_RTVS] * xd - c[C_KTVS] * x
    d_lag = d_th_gen = d_w_gen = 0.0
    if c[C_EXT] != 0.0:
        T_eng = shaft_torque(c, y, T_de)
        torque = T_eng + T_st + order_torque(c, th, T_eng) - c[C_CF] * w
        if c[C_KC] > 0.0:
            T_c = c[C_KC] * (th - y[9]) + c[C_CC] * (w - y[10])
            torque -= T_c
            d_th_gen = y[10]
            d_w_gen = (T_c - T_load) / c[C_JGEN]
        else:
            torque -= T_load
        if c[C_TAU] > 0.0:
            # Building up or falling: the held command stays on one side over a sample.
            T_in = lag_input(c, T_de)
            d_lag = (T_in - y[8]) / (c[C_TAU] if T_in >= y[8] else c[C_TAUD])
        xdd += stop_force(x, xd, c[C_XMIN], c[C_XMAX], c[C_KSTOP], c[C_RSTOP])
    else:
        torque = T_de + T_st - T_load - c[C_CF] * w
    if c[C_VIF] != 0.0:
        torque -= 2.0 * m * (r1 * v1 + r2 * v2) * w
        s, co = (math.sin(th), math.cos(th)) if g != 0.0 else (0.0, 0.0)
        # Slider 1 at theta, slider 2 at theta + pi; gravity along world -y.
        torque += -m * g * co * (r1 - r2)
        a1 = slider_accel(c, w, r1, v1, -g * s)
        if g == 0.0 and r2 == r1 and v2 == v1:
            a2 = a1  # without gravity two sliders in one state feel the same force, bit for bit
        else:
            a2 = slider_accel(c, w, r2, v2, g * s)
    else:
        a1 = a2 = 0.0
    return (w, torque / J, v1, a1, v2, a2, xd, xdd * c[C_INVMT], d_lag, d_th_gen, d_w_gen)


def derivatives(c, y, T_de: float, u: float, T_load: float, T_st: float, dy) -> None:
    """Write the time derivative of the state ``y`` into ``dy``, for held inputs.

    :func:`rates`, its first ``len(dy)`` values (``dy``: as long as ``y``, the same layout).
    """
    out = rates(c, y, T_de, u, T_load, T_st)
    for j in range(len(dy)):
        dy[j] = out[j]


def lag_input(c, T_de: float) -> float:
    """What the torque lag is fed with a command ``T_de`` [N m]: its share ``beta T_de``.

    ``T_de`` itself for ``beta = 1``, bit for bit (the whole torque is lagged).
    """
    beta = c[C_BETA]
    return beta * T_de if beta < 1.0 else T_de


def shaft_torque(c, y, T_de: float) -> float:
    """The mean engine torque the shaft receives at state ``y`` [N m] (after the lag).

    With a lag ``(1 - beta) T_de + L`` (``L = y[8]``; for ``beta = 1`` exactly ``L``), else the
    command ``T_de``.
    """
    if c[C_TAU] > 0.0:
        beta = c[C_BETA]
        return (1.0 - beta) * T_de + y[8] if beta < 1.0 else y[8]
    return T_de


#: The functions the compiled backend compiles, callees before callers.
KERNELS = (stop_force, pad_force, slider_accel, order_torque, lag_input, shaft_torque, rates)
