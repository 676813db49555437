"""The generating set's electrical side: alternator, AVR and load, sampled with the governor.

The alternator (:class:`~vif_mujoco.model.genset.sections.Alternator`) has a direct axis with
the field's transient flux ``psi_d`` (T'do, behind X'd) and a quadrature axis with its
damper's flux ``psi_q`` (T''qo, behind X''q); stator transients are neglected, per unit on
the machine's rating. The rotor turns at ``omega`` (the shaft's, or the generator's behind a
flexible coupling): with ``w = omega/omega_ref`` the EMFs are ``e'_q = w psi_d`` and
``e''_d = w psi_q`` and every reactance is ``w`` times its rated value. Its load is a series
resistance and inductance ``R + j w X`` fixed by the load's kind
(:class:`~vif_mujoco.model.sections.Load`): for the rated-load share ``s`` at power factor
``pf``, ``|Z| = V^2 pf / (s P_rated)`` with ``V`` rated (``"impedance"``) or the previous
sample's voltage, at least 0.7 pu (``"power"``). The network is linear in the EMFs (generator
convention, ``i_d`` positive demagnetising)::

    v_d = e''_d + w x''_q i_q - r_a i_d = R i_d - w X i_q
    v_q = e'_q  - w x'_d  i_d - r_a i_q = w X i_d + R i_q
    r = R + r_a,  D = r^2 + (w X + w x''_q)(w X + w x'_d)
    i_d = (r e''_d + (w X + w x''_q) e'_q) / D,   i_q = (r e'_q - (w X + w x'_d) e''_d) / D
    V = |Z| sqrt(i_d^2 + i_q^2)

and the fluxes, the AVR's integral ``z`` and the exciter ``E`` follow::

    T'do psi_d' = E - psi_d - (x_d - x'_d) i_d,      T''qo psi_q' = -psi_q + (x_q - x''_q) i_q
    e = V_ref(f) - V,   u = clip(Kp e + Ki z, E_min, E_top),   z' = e (held while u is clipped
    and e pushes further),   T_e E' = u - E,

``V_ref = V_set - slope (f_knee - f)/f_rated`` below the under-frequency roll-off's knee,
``E_top = E_max`` (``E_max max(V, 0.1)`` for a self-excited AVR). In the steady state the
damper carries no current and the q axis is ``x_q``'s (``T''qo = 0`` keeps it there: the
one-axis model). The shaft carries the air-gap power ``(R + r_a) I^2 S_rated`` over the
speed plus the no-load losses ``P_loss/omega_ref``.

Over a governor sample the speed and the load's impedance are held and the four states are
integrated by one classical RK4 step (their time constants are tens of samples or more): the
same arithmetic on every backend, these plain functions being compiled by the compiled
backend too. Derivations and sources: ``docs/modelling.md`` ("The generating set").
"""

from __future__ import annotations

import math

from ..params import Params

#: Indices into the constants of :func:`constants`.
(E_ON, E_KIND, E_TANPHI, E_SHARE_BASE, E_S_W, E_XD, E_XDT, E_XQ, E_TD0, E_RA, E_TLOSS,
 E_WREF, E_TRATED, E_KP, E_KI, E_TE, E_EMAX, E_EMIN, E_SELF, E_VSET, E_KNEE, E_SLOPE,
 E_FRATED, E_XQS, E_TQ0) = range(25)
N_ECONST = 25
#: Indices into the electrical state: the field's and the q-axis damper's flux linkages
#: [pu], the AVR's integral [pu s], the field voltage [pu]; then what the last sample
#: computed: the terminal voltage [pu], the electrical power delivered [W].
S_PSI, S_PSIQ, S_Z, S_EFD, S_V, S_PE = range(6)
N_ESTATE = 6
#: The states integrated over a sample (the others are its outputs).
N_DYN = 4
#: The load kinds' codes (:data:`vif_mujoco.model.sections.LOAD_KINDS`).
KIND_CODES = {"torque": 0.0, "impedance": 1.0, "power": 2.0}
#: Below this voltage a constant-power load draws no more current [pu] (it behaves as an
#: impedance there): the usual convention of power-system simulators for such loads
#: (PSS/E's PQBRAK default, 0.7 pu).
POWER_LOAD_V_MIN = 0.7
#: The self-excited AVR's ceiling never falls below this share of ``E_max`` (the residual
#: field that lets the machine build up its voltage).
RESIDUAL = 0.1


def electrical(p: Params) -> bool:
    """Whether the run has the electrical model (an alternator and an electrical load)."""
    return p.alternator.fitted and p.load.kind != "torque"


def constants(p: Params) -> list[float]:
    """The electrical model's constants for one design, indexed by ``E_*`` (zeros if off)."""
    c = [0.0] * N_ECONST
    if not electrical(p):
        return c
    a, v, e, ld = p.alternator, p.avr, p.engine, p.load
    c[E_ON] = 1.0
    c[E_KIND] = KIND_CODES[ld.kind]
    c[E_TANPHI] = math.sqrt(1.0 - ld.power_factor**2) / ld.power_factor
    S = 1e3 * a.S_rated_kVA
    c[E_S_W] = S
    # A load share of 1 (torques = T_rated) is P_rated: in pu of S, P_rated/S.
    c[E_SHARE_BASE] = 1e3 * a.P_rated_kW / S
    c[E_XD], c[E_XDT], c[E_XQ], c[E_TD0], c[E_RA] = a.x_d, a.x_d_t, a.x_q, a.T_d0_t, a.r_a
    # Without a damper (T''qo = 0) the q axis is x_q at once: the one-axis model.
    c[E_XQS], c[E_TQ0] = (a.x_q_s, a.T_q0_s) if a.T_q0_s > 0 else (a.x_q, 0.0)
    c[E_TLOSS] = 1e3 * a.P_loss_kW / e.omega_ref
    c[E_WREF], c[E_TRATED] = e.omega_ref, e.T_rated
    c[E_KP], c[E_KI], c[E_TE] = v.Kp, v.Ki, v.T_e
    c[E_EMAX], c[E_EMIN] = v.E_max, v.E_min
    c[E_SELF] = 1.0 if v.self_excited else 0.0
    c[E_VSET], c[E_KNEE], c[E_SLOPE] = v.V_set_pu, v.knee_Hz, v.slope
    c[E_FRATED] = a.f_rated_Hz
    return c


def voltage_reference(c, w: float) -> float:
    """The AVR's voltage reference at the per-unit speed ``w`` [pu].

    The setpoint, less the under-frequency roll-off below the knee; never below 0.
    """
    f = w * c[E_FRATED]
    v = c[E_VSET]
    if c[E_KNEE] > 0.0 and f < c[E_KNEE]:
        v -= c[E_SLOPE] * (c[E_KNEE] - f) / c[E_FRATED]
    return max(v, 0.0)


def load_impedance(c, share: float, v_prev: float) -> tuple[float, float]:
    """The load's resistance and reactance at rated frequency ``(R, X)`` [pu].

    For the rated-load share ``share`` (0: an open circuit, ``R = inf``) and, for a constant
    power load, the voltage ``v_prev`` it saw at the last sample [pu].
    """
    s_pu = share * c[E_SHARE_BASE]
    if s_pu <= 0.0:
        return math.inf, 0.0
    # |Z| from the apparent power at the voltage the load sees: rated (impedance) or the last
    # sample's (power), |Z| = V^2 / S; then R = |Z| pf, X = |Z| sin(phi).
    v = 1.0 if c[E_KIND] == 1.0 else max(v_prev, POWER_LOAD_V_MIN)
    cos_phi = 1.0 / math.sqrt(1.0 + c[E_TANPHI] * c[E_TANPHI])
    z = v * v * cos_phi / s_pu
    return z * cos_phi, z * cos_phi * c[E_TANPHI]


def network(c, psi_d: float, psi_q: float, w: float, R: float, X: float,
            x_qe: float) -> tuple[float, float, float, float, float]:
    """The machine and its load at the fluxes ``psi_d``, ``psi_q`` and speed ``w`` [pu].

    Returns ``(V, i_d, i_q, P_gap, P)``: the terminal voltage, the currents (``i_d`` positive
    demagnetising), the air-gap power ``(R + r_a) I^2`` and the load's ``R I^2``, all [pu].
    ``x_qe`` is the q axis's reactance behind ``psi_q``: X''q, or X_q for the steady state
    (then ``psi_q = 0``). An open circuit (``R = inf``) carries no current.
    """
    e_q, e_d = w * psi_d, w * psi_q
    if math.isinf(R):
        return math.sqrt(e_q * e_q + e_d * e_d), 0.0, 0.0, 0.0, 0.0
    r = R + c[E_RA]
    xl = w * X
    a_q, a_d = xl + w * x_qe, xl + w * c[E_XDT]
    D = r * r + a_q * a_d
    i_d = (r * e_d + a_q * e_q) / D
    i_q = (r * e_q - a_d * e_d) / D
    i2 = i_d * i_d + i_q * i_q
    return math.sqrt((R * R + xl * xl) * i2), i_d, i_q, r * i2, R * i2


def _rates(c, s, w: float, R: float, X: float, v_ref: float) -> tuple:
    """The derivatives of ``(psi_d, psi_q, z, E)`` at the state ``s`` (its first four values).

    A tuple, so that the compiled kernel keeps the stages in registers.
    """
    v, i_d, i_q, _, _ = network(c, s[S_PSI], s[S_PSIQ], w, R, X, c[E_XQS])
    top = c[E_EMAX] * max(v, RESIDUAL) if c[E_SELF] != 0.0 else c[E_EMAX]
    err = v_ref - v
    u = c[E_KP] * err + c[E_KI] * s[S_Z]
    held = (u >= top and err > 0.0) or (u <= c[E_EMIN] and err < 0.0)
    u = min(max(u, c[E_EMIN]), top)
    return ((s[S_EFD] - s[S_PSI] - (c[E_XD] - c[E_XDT]) * i_d) / c[E_TD0],
            (-s[S_PSIQ] + (c[E_XQ] - c[E_XQS]) * i_q) / c[E_TQ0] if c[E_TQ0] > 0.0 else 0.0,
            0.0 if held else err,
            (u - s[S_EFD]) / c[E_TE])


def _stage(s, k, f: float) -> tuple:
    """``s + f k`` over the four dynamic states (``s``'s first four values)."""
    return (s[0] + f * k[0], s[1] + f * k[1], s[2] + f * k[2], s[3] + f * k[3])


def initial_state(c, share: float, w: float, s) -> None:
    """Write into ``s`` the steady state at the rated-load share ``share`` and speed ``w``.

    The terminal voltage at the AVR's reference, the fluxes and the exciter in equilibrium (the
    integral holding the field voltage); at rest (``w = 0``) the no-load excitation.
    """
    v_ref = voltage_reference(c, w) if w > 0.0 else c[E_VSET]
    R, X = load_impedance(c, share, v_ref)
    # In the steady state the q axis is x_q's, with no flux behind X''q: linear in psi_d,
    # so scale a unit flux to the reference.
    psi_d, i_d, i_q = c[E_VSET], 0.0, 0.0
    if w > 0.0:
        v1, i_d1, i_q1, _, _ = network(c, 1.0, 0.0, w, R, X, c[E_XQ])
        psi_d = v_ref / v1 if v1 > 0.0 else 0.0
        i_d, i_q = i_d1 * psi_d, i_q1 * psi_d
    efd = psi_d + (c[E_XD] - c[E_XDT]) * i_d
    s[S_PSI], s[S_PSIQ] = psi_d, (c[E_XQ] - c[E_XQS]) * i_q
    s[S_Z], s[S_EFD] = efd / c[E_KI], efd
    v, _, _, _, p_load = network(c, s[S_PSI], s[S_PSIQ], w, R, X, c[E_XQS])
    s[S_V], s[S_PE] = v, p_load * c[E_S_W]


def sample(c, s, share: float, omega: float, Ts: float) -> float:
    """One governor sample of the electrical side: the shaft's load torque [N m], held.

    Computes the terminal voltage and the power delivered at the sample (stored in ``s`` for
    the record), the load torque ``P_gap S/omega + P_loss/omega_ref``, then advances
    ``(psi_d, psi_q, z, E)`` over ``Ts`` by one RK4 step with the speed and the load's
    impedance held.

    Args:
        c: the constants of :func:`constants`.
        s: the state, :data:`N_ESTATE` values (updated in place).
        share: the load's rated share at this sample, ``T_profile / T_rated`` [-].
        omega: the alternator rotor's speed [rad/s].
        Ts: the sample period [s].
    """
    w = max(omega, 0.0) / c[E_WREF]
    R, X = load_impedance(c, share, s[S_V])
    v, _, _, p_gap, p_load = network(c, s[S_PSI], s[S_PSIQ], w, R, X, c[E_XQS])
    s[S_V], s[S_PE] = v, p_load * c[E_S_W]
    torque = c[E_TLOSS] + (p_gap * c[E_S_W] / omega if omega > 0.0 else 0.0)
    v_ref = voltage_reference(c, w)
    y = (s[0], s[1], s[2], s[3])
    k1 = _rates(c, y, w, R, X, v_ref)
    k2 = _rates(c, _stage(y, k1, 0.5 * Ts), w, R, X, v_ref)
    k3 = _rates(c, _stage(y, k2, 0.5 * Ts), w, R, X, v_ref)
    k4 = _rates(c, _stage(y, k3, Ts), w, R, X, v_ref)
    f = Ts / 6.0
    for j in range(N_DYN):
        s[j] = y[j] + f * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return torque


def share_of(c, T_profile: float) -> float:
    """The rated-load share the profile's value ``T_profile`` [N m] stands for."""
    return T_profile / c[E_TRATED]


#: The functions the compiled backend compiles, callees before callers.
KERNELS = (voltage_reference, load_impedance, network, _rates, _stage, initial_state, sample,
           share_of)


class Electrical:
    """The electrical side of one run, sampled with the governor (MuJoCo and ode backends).

    Attributes:
        V_pu: terminal voltage at the last sample [pu].
        P_kW: electrical power delivered at the last sample [kW].
    """

    def __init__(self, p: Params):
        self._c = constants(p)
        self._s = [0.0] * N_ESTATE
        self.V_pu = self.P_kW = 0.0

    def reset(self, omega: float, T_profile: float) -> None:
        """Start in the steady state at speed ``omega`` [rad/s] and load ``T_profile`` [N m]."""
        c = self._c
        initial_state(c, share_of(c, T_profile), omega / c[E_WREF], self._s)
        self.V_pu, self.P_kW = self._s[S_V], 1e-3 * self._s[S_PE]

    def sample(self, T_profile: float, omega: float, Ts: float) -> float:
        """The shaft's load torque to hold [N m] at load ``T_profile`` [N m], speed ``omega``.

        One :func:`sample` of ``Ts`` [s] at the rotor's speed ``omega`` [rad/s].
        """
        c, s = self._c, self._s
        T = sample(c, s, share_of(c, T_profile), omega, Ts)
        self.V_pu, self.P_kW = s[S_V], 1e-3 * s[S_PE]
        return T
