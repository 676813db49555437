"""The governor shared by every simulator: discrete PID, transport delay, engine torque (Eq. 12).

The controller runs at ``Params.sample_period`` with a zero-order hold: at each sample it reads
the shaft speed and the throttle-spindle position, and outputs the engine torque of Eq. 12 and
the (delayed) actuator command ``u`` of Eq. 11. Both are then held constant until the next
sample, so two simulators given the same states get the same control sequence and can be
compared exactly.

The arithmetic is written once for scalars and numpy arrays alike: :meth:`Governor.stack` builds
one governor whose coefficients are arrays of shape ``(n,)``, stepping ``n`` simulations at once.

The engine physics beyond the paper's Eq. 12, all sampled with the controller and off by
default, are applied here for every backend (:attr:`Governor.extended`): the full-load limit
(``engine.T_max`` and the full-load curve), no combustion below the firing speed
(``engine.omega_fire``), an integrator that does not wind up while the torque or the spindle
is saturated, the combustion dead time (``engine.T_d``, a delay line of whole samples) and the
starter (``starter.*``). The functions below are plain arithmetic so that the compiled backend
compiles these same functions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .coerce import whole_ratio
from .params import Params
from .schedule import Schedule


def eq12_torque(d, c, a, omega_ref, x0, omega_rad_s, x_tvs_m):
    """Engine torque of Eq. 12, ``d - c*(omega_ref - omega) - a*(x0 - x_tvs)`` [N m].

    Args:
        d: torque at rated speed and throttle [N m].
        c: coefficient on the speed error [N m s/rad].
        a: coefficient on the throttle error [N m/m].
        omega_ref: rated speed [rad/s].
        x0: rated throttle position [m].
        omega_rad_s: shaft speed [rad/s].
        x_tvs_m: throttle-spindle position [m].

    Floats or numpy arrays of one shape.
    """
    return d - c * (omega_ref - omega_rad_s) - a * (x0 - x_tvs_m)


def pid_update(e, e_prev, integral, Kp, Ki, Kd, Ts, u_bias, gate=1.0):
    """One sample of the PID on the speed error: ``(u, integral)`` after the sample.

    ``integral += e*Ts``; ``u = u_bias + Kp*e + Ki*integral + Kd*(e - e_prev)/Ts`` (derivative by
    backward difference, no filter). Floats or numpy arrays of one shape; plain arithmetic, so
    the compiled backend compiles this same function.

    Args:
        e: speed error ``omega_ref - omega`` at this sample [rad/s].
        e_prev: the error at the previous sample [rad/s].
        integral: the error's integral up to the previous sample [rad].
        Kp: proportional gain [u per rad/s].
        Ki: integral gain [u per rad].
        Kd: derivative gain [u per rad/s^2].
        Ts: sample period [s].
        u_bias: the output at zero error [-].
        gate: 1 integrates, 0 holds the integral (anti-windup); ``x*1.0`` is ``x`` exactly,
            so the default leaves the arithmetic as it was.
    """
    integral = integral + e * Ts * gate
    return u_bias + Kp * e + Ki * integral + Kd * (e - e_prev) / Ts, integral


def interp_held(x: float, xp, fp) -> float:
    """``np.interp(x, xp, fp)`` for one ``x``, to the bit.

    Linear between the points of the increasing ``xp``, held beyond its ends. Written out
    because numba's ``np.interp`` costs about 200 ns a call in the compiled kernel (the
    general array case), this about 10; the formula and its special cases are numpy's.
    """
    n = len(xp)
    if x >= xp[n - 1]:
        return fp[n - 1]
    if x < xp[0]:
        return fp[0]
    j = 0
    while xp[j + 1] <= x:
        j += 1
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    return slope * (x - xp[j]) + fp[j]


def next_slot(head: int, n: int) -> int:
    """The slot after ``head`` in a ring of ``n`` (``(head + 1) % n`` without a division)."""
    return head + 1 if head + 1 < n else 0


def full_load(omega_rad_s: float, T_max: float, curve_omega, curve_torque) -> float:
    """The engine's full-load torque at speed ``omega`` [N m].

    The smaller of ``T_max`` and the full-load curve (linear between its points, held beyond
    the ends; ignored if empty); ``inf`` if there is neither.
    """
    if len(curve_omega) == 0:
        return T_max
    return min(T_max, interp_held(omega_rad_s, curve_omega, curve_torque))


def combustion_sample(e, e_prev, integral, omega, x, Kp, Ki, Kd, Ts, u_bias, d, c, a, w_ref,
                      x0, omega_fire, T_lim, x_min, x_max):
    """One controller sample with the engine's limits: ``(u, integral, T_combustion)``.

    Eq. 12's torque is cut to ``T_lim`` (full load) and to nothing below the firing speed; the
    PID's integral is held while a saturation works against the error (the torque at full load
    or the spindle on its upper stop with the speed below rated, the spindle on its lower stop
    with the speed above), so that it does not wind up.

    Args:
        e: speed error ``omega_ref - omega`` [rad/s].
        e_prev: the previous sample's error [rad/s].
        integral: the error's integral so far [rad].
        omega: shaft speed [rad/s].
        x: spindle position [m].
        Kp: proportional gain [u per rad/s].
        Ki: integral gain [u per rad].
        Kd: derivative gain [u per rad/s^2].
        Ts: sample period [s].
        u_bias: the output at zero error [-].
        d: Eq. 12's torque at rated speed and throttle [N m].
        c: Eq. 12's speed coefficient [N m s/rad].
        a: Eq. 12's throttle coefficient [N m/m].
        w_ref: rated speed [rad/s].
        x0: rated throttle position [m].
        omega_fire: firing speed [rad/s].
        T_lim: full-load torque at this speed [N m].
        x_min: the spindle's lower stop [m].
        x_max: the spindle's upper stop [m].
    """
    T_eq = eq12_torque(d, c, a, w_ref, x0, omega, x)
    high = T_eq > T_lim or x >= x_max
    low = x <= x_min
    gate = 0.0 if (high and e > 0.0) or (low and e < 0.0) else 1.0
    u, integral = pid_update(e, e_prev, integral, Kp, Ki, Kd, Ts, u_bias, gate)
    T_comb = 0.0 if omega < omega_fire else min(T_eq, T_lim)
    return u, integral, T_comb


def starter_torque(omega: float, T_stall: float, omega_free: float) -> float:
    """The engaged starter's torque at speed ``omega`` [N m] (the caller cuts it out).

    ``T_stall*(1 - omega/omega_free)``, never negative.
    """
    return T_stall * max(0.0, 1.0 - omega / omega_free)


#: The functions the compiled backend compiles, callees before callers.
def kernel_functions() -> tuple:
    """The governor's functions the compiled backend compiles, callees before callers."""
    return (eq12_torque, pid_update, next_slot, interp_held, full_load, combustion_sample,
            starter_torque, speed_reference, smoke_limit, boost_step, controller_sample,
            stalled, controller_state)


#: The extended controller's coefficients (:func:`coefficients`), by index.
COEFFS = ("Kp", "Ki", "Kd", "u_bias", "omega_ref", "d", "c", "a", "x0", "extended",
          "omega_fire", "x_min", "x_max", "T_max", "n_curve", "n_dead", "T_start", "T_stall",
          "omega_free", "omega_cutout", "n_delay", "boost_decay", "na_share", "ramp_s",
          "omega_idle", "idle_s", "start_fuel", "boost_0")
(G_KP, G_KI, G_KD, G_UBIAS, G_WREF, G_D, G_C, G_A, G_X0, G_EXT, G_WFIRE, G_XMIN, G_XMAX,
 G_TMAX, G_NCURVE, G_NDEAD, G_TSTART, G_TSTALL, G_WFREE, G_WCUT, G_NDELAY, G_BDECAY, G_NA,
 G_RAMP, G_WIDLE, G_IDLE, G_SFUEL, G_B0) = range(len(COEFFS))
#: The extended controller's state (:func:`controller_sample` updates it), by index: the last
#: error, the integral, the heads of the two delay lines, whether the starter is engaged and
#: its torque, the sample of crank disconnect (:data:`LONG_AGO` for a run that starts running)
#: and the speed the ramp starts from, the boost, whether the engine has fired, the speed
#: reference of the last sample.
GSTATE = ("e_prev", "integral", "head", "t_head", "engaged", "T_starter", "k_run", "w_start",
          "boost", "fired", "omega_set")
(GS_EPREV, GS_INT, GS_HEAD, GS_THEAD, GS_ENG, GS_TST, GS_KRUN, GS_WSTART, GS_BOOST, GS_FIRED,
 GS_WSET) = range(len(GSTATE))
#: The crank-disconnect sample of a run that starts running: its start sequence long over.
LONG_AGO = -1e15


def speed_reference(g, gs, k: int, Ts: float) -> float:
    """The governor's speed reference at sample ``k`` [rad/s]: the controller's start ramp.

    Rated speed without a ramp; with one (``controller.ramp_s``), the ramp's start speed until
    crank disconnect, held for ``idle_s`` after it, then linear to rated over ``ramp_s``.
    """
    w_ref = g[G_WREF]
    if g[G_RAMP] <= 0.0 and g[G_IDLE] <= 0.0:
        return w_ref
    w0 = gs[GS_WSTART]
    if gs[GS_ENG] != 0.0:  # still cranking
        return w0
    t = (k - gs[GS_KRUN]) * Ts - g[G_IDLE]
    if t <= 0.0:
        return w0
    if t >= g[G_RAMP]:
        return w_ref
    return w0 + (w_ref - w0) * t / g[G_RAMP]


def smoke_limit(T_full: float, boost: float, na_share: float) -> float:
    """The smoke limiter's torque at boost ``boost`` [pu]: ``T_full (na + (1 - na) b)`` [N m]."""
    return T_full * (na_share + (1.0 - na_share) * boost)


def boost_step(boost: float, T: float, T_full: float, decay: float) -> float:
    """The boost after one sample [pu].

    First order towards ``T/T_full`` (0 to 1), exact for a torque held over the sample
    (``decay = exp(-Ts/tau)``).
    """
    target = min(max(T / T_full, 0.0), 1.0) if T_full > 0.0 else 0.0
    return target + (boost - target) * decay


def controller_sample(g, gs, line, dead, curve_w, curve_T, k: int, omega: float, x: float,
                      Ts: float) -> tuple[float, float]:
    """One sample of the controller with the engine physics on: ``(T_shaft, u)`` to hold.

    The speed reference (:func:`speed_reference`), Eq. 12 under the full-load curve, the smoke
    limiter on the boost and the start-fuel limit before crank disconnect
    (:func:`combustion_sample`), the actuator's transport delay and the combustion dead time
    (the delay lines ``line`` and ``dead``), the boost driven by the delivered torque, the
    starter and crank disconnect. The one definition of it: :class:`Governor` runs it for the
    MuJoCo and ode backends, the compiled kernel compiles it.

    Args:
        g: the coefficients of :func:`coefficients`.
        gs: the state, :data:`GSTATE` (updated in place).
        line: the actuator's delay line, ``n_delay`` values (at least one).
        dead: the dead time's delay line, ``n_dead`` values (at least one).
        curve_w: the full-load curve's speeds [rad/s].
        curve_T: its torques [N m].
        k: the sample's index.
        omega: shaft speed [rad/s].
        x: spindle position [m].
        Ts: sample period [s].
    """
    w_set = speed_reference(g, gs, k, Ts)
    e = w_set - omega
    T_full = full_load(omega, g[G_TMAX], curve_w, curve_T)
    T_lim = T_full
    if g[G_BDECAY] > 0.0:
        T_lim = min(T_lim, smoke_limit(T_full, gs[GS_BOOST], g[G_NA]))
    if g[G_SFUEL] < 1.0 and gs[GS_ENG] != 0.0:
        T_lim = min(T_lim, g[G_SFUEL] * T_full)
    u, integral, T = combustion_sample(
        e, gs[GS_EPREV], gs[GS_INT], omega, x, g[G_KP], g[G_KI], g[G_KD], Ts, g[G_UBIAS],
        g[G_D], g[G_C], g[G_A], g[G_WREF], g[G_X0], g[G_WFIRE], T_lim, g[G_XMIN], g[G_XMAX])
    gs[GS_EPREV], gs[GS_INT] = e, integral
    n_delay, n_dead = int(g[G_NDELAY]), int(g[G_NDEAD])
    if n_delay > 0:
        h = int(gs[GS_HEAD])
        u, line[h] = line[h], u
        gs[GS_HEAD] = next_slot(h, n_delay)
    if n_dead > 0:
        h = int(gs[GS_THEAD])
        T, dead[h] = dead[h], T
        gs[GS_THEAD] = next_slot(h, n_dead)
    if g[G_BDECAY] > 0.0:
        gs[GS_BOOST] = boost_step(gs[GS_BOOST], T, T_full, g[G_BDECAY])
    if gs[GS_ENG] != 0.0 and omega > g[G_WCUT]:
        # Crank disconnect: the idle and the ramp start here.
        gs[GS_ENG] = 0.0
        gs[GS_KRUN] = float(k)
        gs[GS_WSTART] = g[G_WIDLE] if g[G_WIDLE] > 0.0 else omega
    gs[GS_TST] = starter_torque(omega, g[G_TSTALL], g[G_WFREE]) if gs[GS_ENG] != 0.0 else 0.0
    if omega >= g[G_WFIRE] and g[G_WFIRE] > 0.0:
        gs[GS_FIRED] = 1.0
    gs[GS_WSET] = w_set
    return T, u


def stalled(g, gs, omega: float, T_load: float) -> bool:
    """Whether the engine has stalled.

    It had fired, and under load its speed fell below the firing speed (only for an engine
    with one, ``engine.omega_fire > 0``).
    """
    return gs[GS_FIRED] != 0.0 and omega < g[G_WFIRE] and T_load > 0.0


def coefficients(p: Params) -> list[float]:
    """The extended controller's coefficients for one design, indexed by ``G_*`` (SI units)."""
    g, e, t, st, c = p.governor, p.engine, p.throttle, p.starter, p.controller
    sched = Schedule.of(p)
    values = {"Kp": g.Kp, "Ki": g.Ki, "Kd": g.Kd, "u_bias": hold_command(p),
              "omega_ref": e.omega_ref, "d": e.d, "c": e.c, "a": e.a, "x0": e.x0,
              "extended": float(uses_engine_limits(p)), "omega_fire": e.omega_fire,
              "x_min": t.x_min, "x_max": t.x_max, "T_max": e.T_max,
              "n_curve": float(len(e.T_max_omega)), "n_dead": float(whole_ratio(e.T_d, sched.Ts)),
              "T_start": start_torque(p), "T_stall": st.T_stall, "omega_free": st.omega_free,
              "omega_cutout": st.omega_cutout, "n_delay": float(sched.n_delay),
              "boost_decay": math.exp(-sched.Ts / p.turbo.tau_s) if p.turbo.fitted else 0.0,
              "na_share": p.turbo.na_share, "ramp_s": c.ramp_s, "omega_idle": c.omega_idle,
              "idle_s": c.idle_s, "start_fuel": c.start_fuel, "boost_0": start_boost(p)}
    return [float(values[name]) for name in COEFFS]


def controller_state(g, omega0: float, gs) -> None:
    """Write into ``gs`` the extended controller's start state: steady control at ``omega0``."""
    for i in range(len(gs)):
        gs[i] = 0.0
    gs[GS_EPREV] = g[G_WREF] - omega0
    # The starter is engaged from a start below crank disconnect (a run that starts above it
    # never cranks); the reference is held at the ramp's start speed while it cranks.
    cranking = g[G_TSTALL] > 0.0 and omega0 <= g[G_WCUT]
    gs[GS_ENG] = 1.0 if cranking else 0.0
    gs[GS_KRUN] = -1.0 if cranking else LONG_AGO
    gs[GS_WSTART] = g[G_WIDLE] if g[G_WIDLE] > 0.0 else (g[G_WCUT] if cranking else omega0)
    gs[GS_BOOST] = g[G_B0]
    gs[GS_FIRED] = 1.0 if (omega0 >= g[G_WFIRE] and g[G_WFIRE] > 0.0) else 0.0
    gs[GS_WSET] = g[G_WREF]


def start_boost(p: Params) -> float:
    """The boost at the start state [pu]: steady at the start torque (0 without a turbo)."""
    if not p.turbo.fitted:
        return 0.0
    e = p.engine
    T_full = full_load(p.omega0, e.T_max, e.T_max_omega, e.T_max_curve)
    return min(max(start_torque(p) / T_full, 0.0), 1.0) if T_full > 0 else 0.0


def start_torque(p: Params) -> float:
    """The combustion torque the engine delivers at the start state [N m].

    What the governor's torque delay line holds and the torque lag delivers before ``t = 0``:
    the engine running steadily at its initial speed and throttle (the lag's state is then
    ``engine.lag_state`` of it, the lagged share).
    """
    e = p.engine
    if p.omega0 < e.omega_fire:
        return 0.0
    T_lim = full_load(p.omega0, e.T_max, e.T_max_omega, e.T_max_curve)
    return min(engine_torque(p, p.omega0, p.x_tvs0), T_lim)


def uses_engine_limits(p: Params) -> bool:
    """Whether any sampled engine physics beyond Eq. 12 is on (see the module docstring)."""
    e = p.engine
    return (e.saturates or e.omega_fire > 0 or e.T_d > 0 or p.starter.fitted
            or p.throttle.limited or p.turbo.fitted or p.controller.sequenced)


def engine_torque(p: Params, omega_rad_s, x_tvs_m):
    """Engine torque of Eq. 12 for the engine of ``p`` [N m] (see :func:`eq12_torque`)."""
    e = p.engine
    return eq12_torque(e.d, e.c, e.a, e.omega_ref, e.x0, omega_rad_s, x_tvs_m)


def hold_command(p: Params) -> float:
    """Controller output that holds the spindle at its rated position ``x0`` (Eq. 11 at rest)."""
    t = p.throttle
    return t.K_stvs * p.engine.x0 / (t.k_G * t.R_a) if p.governor.hold_rated_throttle else 0.0


class Governor:
    """Discrete-time PID on ``e = omega_ref - omega`` with delay, plus the Eq. 12 torque map.

    Attributes:
        Ts: sample period [s].
        n_delay: transport delay in samples (``delay / Ts``).
        extended: whether the engine's limits, dead time, starter, turbo or start sequence are
            on (:func:`uses_engine_limits`); then the governor is scalar only and each sample is
            :func:`controller_sample`.
        T_starter: the starter's torque held from the last sample [N m] (0 without one).
        boost: the boost after the last sample [pu] (0 without a turbo).
        omega_set: the speed reference of the last sample [rad/s].
    """

    _COEFFS = ("Kp", "Ki", "Kd", "u_bias", "omega_ref", "d", "c", "a", "x0")

    def __init__(self, p: Params):
        g, e = p.governor, p.engine
        sched = Schedule.of(p)
        self.Ts, self.n_delay = sched.Ts, sched.n_delay
        self.Kp, self.Ki, self.Kd = g.Kp, g.Ki, g.Kd
        self.u_bias = hold_command(p)
        self.omega_ref, self.d, self.c, self.a, self.x0 = e.omega_ref, e.d, e.c, e.a, e.x0
        self.extended = uses_engine_limits(p)
        self.T_starter = self.boost = 0.0
        self.omega_set = e.omega_ref
        self._k = 0
        if self.extended:
            self._g = coefficients(p)
            self._curve = (e.T_max_omega, e.T_max_curve)
            self._n_dead = whole_ratio(e.T_d, self.Ts)
        self.reset(p.omega0)

    @classmethod
    def stack(cls, params: Sequence[Params]) -> Governor:
        """One governor for ``len(params)`` simulations; coefficients become arrays ``(n,)``.

        All must share the sample period and delay (they are stepped together).
        """
        govs = [cls(p) for p in params]
        first = govs[0]
        if any(g.Ts != first.Ts or g.n_delay != first.n_delay for g in govs):
            raise ValueError("stacked governors must share sample period and delay")
        if any(g.extended for g in govs):
            raise ValueError("the engine's limits, dead time and starter are scalar only")
        out = cls.__new__(cls)
        out.Ts, out.n_delay = first.Ts, first.n_delay
        out.extended, out.T_starter, out.boost = False, 0.0, 0.0
        for name in cls._COEFFS:
            setattr(out, name, np.array([getattr(g, name) for g in govs]))
        out.omega_set = out.omega_ref
        out.reset(np.array([p.omega0 for p in params]))
        return out

    def reset(self, omega0) -> None:
        """Start from steady control at speed ``omega0`` [rad/s]: zero integral, no kick."""
        e0 = self.omega_ref - omega0
        self._e_prev = e0
        self._integral = 0.0 * e0
        u0 = self.u_bias + self.Kp * e0
        # The delay line holds what the controller sent before t = 0: its steady output.
        self._line = [u0] * self.n_delay
        self._head = 0
        self._k = 0
        if self.extended:
            # Likewise the engine's torque before t = 0; the starter engages at rest.
            self._state = [0.0] * len(GSTATE)
            controller_state(self._g, omega0, self._state)
            self._line = [u0] * max(self.n_delay, 1)
            self._torques = [self._g[G_TSTART]] * max(self._n_dead, 1)
            self.T_starter = 0.0
            self.boost = self._state[GS_BOOST]
            self.omega_set = self.omega_ref

    def step(self, omega_rad_s, x_tvs_m):
        """One controller sample.

        Args:
            omega_rad_s: shaft speed at this sample [rad/s], float or ``(n,)``.
            x_tvs_m: throttle-spindle position at this sample [m], float or ``(n,)``.

        Returns:
            ``(T_de, u)``: engine torque to hold on the shaft [N m] and the actuator command to
            hold, delayed by ``n_delay`` samples [-].
        """
        if self.extended:
            return self._step_extended(float(omega_rad_s), float(x_tvs_m))
        e = self.omega_ref - omega_rad_s
        u, self._integral = pid_update(e, self._e_prev, self._integral, self.Kp, self.Ki,
                                       self.Kd, self.Ts, self.u_bias)
        self._e_prev = e
        if self.n_delay:
            line, head = self._line, self._head
            u, line[head] = line[head], u
            self._head = (head + 1) % self.n_delay
        return eq12_torque(self.d, self.c, self.a, self.omega_ref, self.x0, omega_rad_s,
                           x_tvs_m), u

    def _step_extended(self, omega: float, x: float) -> tuple[float, float]:
        gs = self._state
        T, u = controller_sample(self._g, gs, self._line, self._torques, *self._curve,
                                 self._k, omega, x, self.Ts)
        self._k += 1
        self.T_starter, self.boost, self.omega_set = gs[GS_TST], gs[GS_BOOST], gs[GS_WSET]
        return T, u

    @property
    def integral(self):
        """The PID's integral of the speed error so far [rad]."""
        return self._state[GS_INT] if self.extended else self._integral

    def stalled(self, omega_rad_s: float, T_load_Nm: float) -> bool:
        """Whether the engine has stalled at this sample (:func:`stalled`)."""
        return self.extended and stalled(self._g, self._state, omega_rad_s, T_load_Nm)
