"""The MuJoCo backend: the compiled model stepped headless, driven by the shared governor.

The loop is the analytic reference's (:func:`vif_mujoco.backends.ode.simulate_ode`), sample for
sample:
at each governor sample ``k`` (time ``k*Ts``) the governor reads the shaft speed and the
throttle position, the sample is recorded every ``record_period``, and the engine torque, the
actuator command and the load torque are held in ``data.ctrl`` while MuJoCo integrates
``Ts = substeps * timestep`` with RK4. Only the multibody model computes the dynamics: inertia
from the bodies, springs from the tendons, stops from the joint limits.

The engine physics beyond the paper (:mod:`vif_mujoco.backends.plant` defines it) is in the
model too: preload, spindle stops, torque lag, starter and the generator's coupling are
elements of it (:func:`~vif_mujoco.backends.mjcf.build_spec`); the sampled parts (full load,
firing speed, dead time, the starter's torque) are the shared governor's. Only the
firing-order pulses ``sum_k (A_k + g_k T_mean) cos(k theta + phi_k)``, a torque that depends
on the shaft angle continuously, are not a MuJoCo element: :class:`MujocoSim` adds them to
``qfrc_passive`` in a passive-force callback (``mjcb_passive``), which MuJoCo calls at every
one of RK4's four stages, so they are integrated to fourth order like every other force
(held once per step they would be first order). The callback is process-global: it is
installed only while :meth:`MujocoSim.advance` runs, and acts only on that simulation's data;
simulations stepped at once in several threads each get their own (:class:`ThreadHook`).
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable, Iterator

import mujoco

from ..errors import ParamError
from ..model import loads
from ..model.genset.electrical import Electrical, electrical
from ..model.governor import Governor
from ..model.params import Params, check_params
from ..model.schedule import Schedule
from ..model.start import initial_state
from . import plant
from .mjcf import (
    DIRECT,
    GENERATOR,
    STARTER,
    actuator_ids,
    build_model,
    joint_ids,
    lag_address,
    physics_model,
    set_initial_state,
)
from .results import Recorder, Result, extra_columns, fail_unstable


class ThreadHook:
    """One of MuJoCo's process-global callbacks, shared by the threads that step simulations.

    MuJoCo has one warning hook (``mju_user_warning``) and one passive-force callback
    (``mjcb_passive``) per process. Simulations stepped at once in several threads (a Dask
    worker's threads, a caller's own) would overwrite each other's and could leave a stale one
    installed. While one thread uses it, its callable is installed as it is (nothing changes
    for a single simulation); while several do, a dispatcher hands each call to the callable
    of the thread making it (MuJoCo calls it on the stepping thread), and on other threads to
    the one found before (or nothing). That one is restored when the last user is done.

    Args:
        get: MuJoCo's getter of the callback.
        put: its setter.
    """

    def __init__(self, get: Callable, put: Callable):
        self._get, self._put = get, put
        self._lock = threading.Lock()
        self._users = 0
        self._previous: Callable | None = None
        self._local = threading.local()

    def _dispatch(self, *args):
        fn = getattr(self._local, "fn", None) or self._previous
        return None if fn is None else fn(*args)

    @contextlib.contextmanager
    def use(self, fn: Callable) -> Iterator[None]:
        """Have ``fn`` called for this thread's simulations while the block runs."""
        outer = getattr(self._local, "fn", None)
        self._local.fn = fn
        with self._lock:
            if self._users == 0:
                self._previous = self._get()
                self._put(fn)
            else:
                self._put(self._dispatch)
            self._users += 1
        try:
            yield
        finally:
            self._local.fn = outer
            with self._lock:
                self._users -= 1
                if self._users == 0:
                    self._put(self._previous)
                    self._previous = None


#: MuJoCo's warning hook and passive-force callback, per stepping thread.
WARNING_HOOK = ThreadHook(mujoco.get_mju_user_warning, mujoco.set_mju_user_warning)
PASSIVE_HOOK = ThreadHook(mujoco.get_mjcb_passive, mujoco.set_mjcb_passive)


class MujocoSim:
    """One scenario on the MuJoCo model, advanced in governor samples.

    Attributes:
        params: the parameters.
        flywheel: ``"vif"`` or ``"fif"``.
        model: the compiled ``mujoco.MjModel``: by default the physics-only model
            (:func:`~vif_mujoco.backends.mjcf.physics_model`, the fast one to step); with
            ``visual=True`` the full model, with its geoms, to show in a viewer.
        data: its ``mujoco.MjData`` (the live state, e.g. for rendering).
        governor: the shared :class:`~vif_mujoco.model.governor.Governor`.
        recorder: the :class:`~vif_mujoco.backends.results.Recorder` of the run.
        substeps: MuJoCo steps per governor sample.
        n_samples: total governor samples, ``duration/Ts + 1`` (the last one only records).
        k: governor samples done.
        extended_loop: whether the run's samples carry the engine physics' inputs and
            records (a lag, a starter, a flexible coupling or pulses on).
    """

    def __init__(self, params: Params | None = None, *, flywheel: str = "vif",
                 visual: bool = False):
        start = time.perf_counter()
        p = check_params(params)
        self.params, self.flywheel = p, flywheel
        self.model = (build_model if visual else physics_model)(p, flywheel=flywheel)
        self.data = mujoco.MjData(self.model)
        self.governor = Governor(p)
        sched = Schedule.of(p)
        self.Ts, self.substeps, self.every = sched.Ts, sched.substeps, sched.every
        self.n_samples = sched.n_samples
        self._extra = extra_columns(p)
        self._n_records = sched.n_records
        self._profile = sched.load_steps(p)

        ids = joint_ids(self.model)
        self._iw = ids["shaft"][1]
        self._ix = ids["throttle"][0]
        if flywheel == "vif":
            self._ir1, self._ir2 = ids["slider_1"][0], ids["slider_2"][0]
            self._r_fixed = None
        else:
            self._r_fixed = p.flywheel.r_max
        act = actuator_ids(self.model)
        self._u_de = act["engine_torque"]
        self._u_load = act["load_torque"]
        self._u_tvs = act["throttle_actuator"]
        # The engine physics that needs more of the loop than the paper's (extended_loop):
        # a lag (the shaft torque is the activation, plus the direct share's motor if only
        # part of the torque is lagged), a starter, the generator, the pulses.
        self._lag = lag_address(self.model)
        self._u_dir = act.get(DIRECT)
        self._beta = p.engine.lag_share
        self._u_st = act.get(STARTER)
        self._iq = ids["shaft"][0]
        self._ig = ids[GENERATOR][1] if GENERATOR in ids else None
        e = p.engine
        self._orders = tuple(zip(e.orders, e.order_torques, e.order_phases,
                                 e.order_gains or (0.0,) * len(e.orders), strict=True))
        self._consts = plant.constants(p, flywheel) if self._orders else None
        self.extended_loop = bool(self._extra) or self._lag is not None or self.governor.extended
        self.electrical = Electrical(p) if electrical(p) else None
        self.stalled_at_s = math.nan
        # The lag's time constant while the torque builds up and while it falls: the held
        # command stays on one side of the lag's state over a sample, so switching the
        # actuator's time constant at the samples is exact.
        self._tau = (e.tau_T, e.tau_T_fall)
        self.restart()
        self._wall = time.perf_counter() - start

    def restart(self) -> None:
        """Go back to t = 0: the initial state, the load profile, an empty recorder.

        What the constructor does after compiling the model; a live viewer calls it when the
        user resets the data (MuJoCo's Reset), so the run starts over on the same model and
        data.
        """
        d = self.data
        mujoco.mj_resetData(self.model, d)
        y0 = initial_state(self.params, self.flywheel)
        set_initial_state(self.model, d.qpos, d.qvel, y0, self.flywheel, d.act)
        self.governor.reset(y0[1])
        if self.electrical is not None:
            self.electrical.reset(y0[-1] if self._ig is not None else y0[1],
                                  self._profile.at(0))
        self.recorder = Recorder(self._n_records, self._extra)
        self._load = self._profile
        self.stalled_at_s = math.nan
        self.k = 0
        mujoco.mj_forward(self.model, d)

    def set_load(self, torque: float | None) -> None:
        """Hold the load torque at ``torque`` [N m] from the next sample on (a live load).

        The recorded ``T_load_Nm`` is the torque applied. ``None`` goes back to the profile
        ``params.load`` from the next sample on. ``result().params`` keeps the profile: its
        per-phase summary does not describe a live load.

        Raises:
            ParamError: for a non-finite torque.
        """
        if torque is None:
            self._load = self._profile
            return
        torque = float(torque)
        if not math.isfinite(torque):
            raise ParamError(f"load torque {torque} N m: must be finite")
        self._load = loads.HeldFrom(self._profile, self.k, torque)

    @property
    def t(self) -> float:
        """Current simulated time [s], MuJoCo's accumulated ``data.time``.

        A sum of timesteps, so it drifts below ``k*Ts`` by round-off (2.99999999999978 after
        3000 steps of 1 ms): use :attr:`t_sample` to look anything up by time.
        """
        return self.data.time

    @property
    def _k_state(self) -> int:
        # The sample the state in ``data`` is at: k, except after the scenario's last sample,
        # which only records (no step follows it).
        return min(self.k, self.n_samples - 1)

    @property
    def t_sample(self) -> float:
        """Time of the state in ``data`` as the sample index gives it, ``k*Ts`` [s]."""
        return self._k_state * self.Ts

    @property
    def T_load_now(self) -> float:
        """Load torque [N m] applied from :attr:`t_sample` on: the sample's, held for ``Ts``."""
        return self._load.at(self._k_state)

    @property
    def done(self) -> bool:
        """True once every sample has run, or the engine stalled."""
        return self.k >= self.n_samples

    def advance(self, n_samples: int) -> None:
        """Run up to ``n_samples`` governor samples (fewer at the end of the scenario).

        Each sample: governor step on the current speed and throttle position, record (every
        ``record_period``), hold the controls and take ``substeps`` MuJoCo steps; the last
        sample of the scenario only records. With the engine physics on, the held controls
        also carry the starter's torque and the command's split between the lag
        (``lag_share T_cmd``) and the direct motor (the rest), the lag's time constant is
        chosen for the sample, the shaft torque recorded is the lag's state (plus the direct
        share), and the pulse callback is installed around the steps (the previous one
        restored afterwards).

        Raises:
            SimulationError: if MuJoCo reports a non-finite or huge (> 1e10) position,
                velocity, acceleration or control; the message gives the time, the state and
                MuJoCo's warning.
        """
        start = time.perf_counter()
        k0 = self.k
        k1 = min(k0 + max(int(n_samples), 0), self.n_samples)
        m, d = self.model, self.data
        qpos, qvel, ctrl, act = d.qpos, d.qvel, d.ctrl, d.act
        iw, ix, lag = self._iw, self._ix, self._lag
        u_de, u_load, u_tvs, u_st = self._u_de, self._u_load, self._u_tvs, self._u_st
        u_dir, beta = self._u_dir, self._beta
        step, nstep = mujoco.mj_step, self.substeps
        gov = self.governor
        gov_step = gov.step
        record = self._recorder_of_samples()
        load = self._load
        T_load, k_next = load.at(k0), load.next_start(k0)
        every, last, Ts = self.every, self.n_samples - 1, self.Ts
        # What only the engine physics needs, tested once a sample (the paper's loop skips it).
        extended = self.extended_loop
        elec, ig = self.electrical, self._ig
        dynprm = m.actuator_dynprm
        tau_up, tau_down = self._tau
        # MuJoCo's instability warnings (mj_checkPos/Vel/Acc, ctrl) become a SimulationError;
        # captured here instead of printed and appended to MUJOCO_LOG.TXT in the cwd.
        warned: list[str] = []
        hooks = contextlib.ExitStack()
        try:
            hooks.enter_context(WARNING_HOOK.use(warned.append))
            if self._orders:
                hooks.enter_context(PASSIVE_HOOK.use(self._pulse_callback()))
            for k in range(k0, k1):
                if k >= k_next:
                    T_load, k_next = load.at(k), load.next_start(k)
                omega = qvel.item(iw)
                x = qpos.item(ix)
                T_de, u = gov_step(omega, x)
                T_held = T_load
                if extended and elec is not None:
                    T_held = elec.sample(T_load, omega if ig is None else qvel.item(ig), Ts)
                if k % every == 0:
                    record(k, omega, x, T_de, T_held)
                if extended and gov.stalled(omega, T_load):
                    self.stalled_at_s = k * Ts
                    k1 = self.n_samples
                    break
                if k == last:
                    break
                ctrl[u_load] = T_held
                ctrl[u_tvs] = u
                if extended:
                    # The lag's input and the direct share: plant.lag_input and
                    # shaft_torque's arithmetic (the whole command into the lag without a
                    # direct motor).
                    if u_dir is not None:
                        ctrl[u_dir] = (1.0 - beta) * T_de
                        T_de = beta * T_de
                    if lag is not None:
                        dynprm[u_de, 0] = tau_up if T_de >= act.item(lag) else tau_down
                    if u_st is not None:
                        ctrl[u_st] = gov.T_starter
                ctrl[u_de] = T_de
                step(m, d, nstep)
                if warned:
                    self.k = k + 1
                    self._fail(warned[0])
            self.k = k1
        finally:
            hooks.close()
            self._wall += time.perf_counter() - start

    def _recorder_of_samples(self):
        """The callable that records sample ``k``: ``record(k, omega, x, T_cmd, T_load)``.

        It reads the slider radii (or the fixed radius of the FIF) from the data and records
        the shaft torque: the command, or with a lag the lag's state (plus the direct share's
        ``(1 - beta) T_cmd``), and with the engine physics the extra columns.
        """
        qpos, qvel, act = self.data.qpos, self.data.qvel, self.data.act
        record, Ts = self.recorder.record, self.Ts
        fixed = self._r_fixed
        ir1, ir2 = (0, 0) if fixed is not None else (self._ir1, self._ir2)
        if not self.extended_loop:
            if fixed is not None:
                return lambda k, w, x, T, T_load: record(k * Ts, w, fixed, fixed, x, T, T_load)
            return lambda k, w, x, T, T_load: record(k * Ts, w, qpos.item(ir1), qpos.item(ir2),
                                                     x, T, T_load)
        gov, lag, u_dir, beta = self.governor, self._lag, self._u_dir, self._beta
        iq, ig, consts, extra = self._iq, self._ig, self._consts, self._extra
        elec = self.electrical

        def record_extended(k, omega, x, T_de, T_load):
            if lag is None:
                T_shaft = T_de
            elif u_dir is None:
                T_shaft = act.item(lag)
            else:
                T_shaft = (1.0 - beta) * T_de + act.item(lag)
            values = {
                "omega_gen_rad_s": None if ig is None else qvel.item(ig),
                "T_starter_Nm": gov.T_starter,
                "T_pulse_Nm": None if consts is None
                else plant.order_torque(consts, qpos.item(iq), T_shaft),
                "V_pu": None if elec is None else elec.V_pu,
                "P_elec_kW": None if elec is None else elec.P_kW,
                "boost_pu": gov.boost,
                "omega_set_rad_s": gov.omega_set,
            }
            r1, r2 = (fixed, fixed) if fixed is not None else (qpos.item(ir1), qpos.item(ir2))
            record(k * Ts, omega, r1, r2, x, T_shaft, T_load, *(values[name] for name in extra))

        return record_extended

    def _pulse_callback(self):
        """The ``mjcb_passive`` callable adding the firing-order pulses to the shaft.

        At each call (every RK4 stage) it reads the stage's shaft angle and mean engine torque
        (the lag's activation plus the direct share's held command, or the held engine
        command) and adds
        ``sum_k (A_k + g_k T_mean) cos(k theta + phi_k)`` to ``qfrc_passive`` of the shaft:
        :func:`vif_mujoco.backends.plant.order_torque`'s sum in its direct form (one cosine an
        order), equal to round-off to the recurrence the analytic backends take for half
        orders, and several times cheaper in Python per call than that recurrence. Any
        other simulation's data stepped meanwhile is left alone.
        """
        data = self.data
        qpos, ctrl, act, qfrc = data.qpos, data.ctrl, data.act, data.qfrc_passive
        iq, iv, lag, u_de, u_dir = self._iq, self._iw, self._lag, self._u_de, self._u_dir
        orders = self._orders
        cos = math.cos

        def passive(m, d):
            if d is not data:
                return
            theta = qpos.item(iq)
            if lag is None:
                T_mean = ctrl.item(u_de)
            elif u_dir is None:
                T_mean = act.item(lag)
            else:
                T_mean = ctrl.item(u_dir) + act.item(lag)
            out = 0.0
            for k, A, phi, g in orders:
                out += (A + g * T_mean) * cos(k * theta + phi)
            qfrc[iv] += out

        return passive

    def _fail(self, warning: str) -> None:
        d = self.data
        state = {"omega_rad_s": d.qvel.item(self._iw), "x_tvs_m": d.qpos.item(self._ix)}
        if self._r_fixed is None:
            state["r1_m"] = d.qpos.item(self._ir1)
            state["r2_m"] = d.qpos.item(self._ir2)
        fail_unstable("mujoco", d.time, state, f"MuJoCo: {warning}")

    def result(self) -> Result:
        """The recorded samples so far as a :class:`~vif_mujoco.backends.results.Result`."""
        return self.recorder.result(self.params, self.flywheel, "mujoco", self._wall,
                                    stalled_at_s=self.stalled_at_s)

    def run(self) -> Result:
        """Advance to the end of the scenario and return the result."""
        self.advance(self.n_samples - self.k)
        return self.result()


def simulate_mujoco(params: Params | None = None, *, flywheel: str = "vif") -> Result:
    """Run one scenario on the MuJoCo model with the shared governor.

    Args:
        params: parameters (default: the paper preset).
        flywheel: ``"vif"`` or ``"fif"``.

    Returns:
        The recorded :class:`~vif_mujoco.backends.results.Result` (samples every
        ``sim.record_period``, the same columns as the analytic backend).

    Raises:
        SimulationError: if the state becomes non-finite.
    """
    return MujocoSim(params, flywheel=flywheel).run()
