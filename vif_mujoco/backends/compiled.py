"""The compiled backend: the analytic model, fixed-step RK4, many designs at once on all cores.

The right-hand side is :mod:`vif_mujoco.backends.plant`'s, the governor's arithmetic is
:func:`vif_mujoco.model.governor.pid_update` and :func:`~vif_mujoco.model.governor.eq12_torque`:
the same Python functions the other backends run, compiled here with numba (``numba.njit``)
into one kernel that steps every design of a batch in parallel (``numba.prange``). The loop is
:class:`~vif_mujoco.backends.mujoco_sim.MujocoSim`'s sample for sample: at governor sample ``k``
the controller reads the speed and the throttle position, the sample is recorded every
``record_period``, and the held inputs are integrated over ``substeps`` classical RK4 steps of
``sim.timestep`` (MuJoCo's integrator, on the same equations). Designs do not interact, so a
design's result does not depend on which others share its batch or on the thread count.

The kernel is compiled in two tiers (:mod:`vif_mujoco.backends.kernel`): a quick one on one
thread in a few seconds the first time, and the fast one (faster, on every thread) in a
background process, cached on disk (:func:`cache_dir`) for every later process, which loads
it in well under a second. Where no cache can be written the quick tier is compiled in memory
each time. Both tiers give the same results (bit for bit in benchmarks/bench_kernel.py).
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numba
import numpy as np

from ..errors import SimulationError
from ..model import governor as gov_math
from ..model.coerce import check_choice
from ..model.genset import electrical
from ..model.params import STATE, Params, check_params, check_params_list
from ..model.schedule import Schedule
from ..model.start import initial_state
from . import kernel, plant
from .results import EXTRA_COLUMNS, Recorder, Result, extra_columns, unstable_error

#: Environment variable naming the folder for the compiled kernel's cache.
CACHE_ENV = kernel.CACHE_ENV
#: Columns the kernel records: the Recorder's, then every extra one (each run keeps its own).
REC_COLUMNS = (*Recorder.RAW, *EXTRA_COLUMNS)
#: A sample index no run reaches (the kernel's integer for a phase that starts at inf).
NEVER = 2**62
#: Outcome codes of the kernel, per design: ran to the end, went non-finite, stalled.
OK, NONFINITE, STALLED = 0, 1, 2


# --- the kernel (plain Python, compiled by _kernels) ------------------------------------------

def _shifted(y, k, f):
    """``y + f k`` for two states of the full layout (tuples of :data:`plant.N_STATE`)."""
    return (y[0] + f * k[0], y[1] + f * k[1], y[2] + f * k[2], y[3] + f * k[3],
            y[4] + f * k[4], y[5] + f * k[5], y[6] + f * k[6], y[7] + f * k[7],
            y[8] + f * k[8], y[9] + f * k[9], y[10] + f * k[10])


def _rk4_step(c, y, T_de, u, T_load, T_st, h):
    """One classical RK4 step of ``h`` [s] from the state ``y`` (a tuple), inputs held.

    States a design does not integrate have zero derivatives and stay as they are.
    """
    k1 = plant.rates(c, y, T_de, u, T_load, T_st)
    k2 = plant.rates(c, _shifted(y, k1, 0.5 * h), T_de, u, T_load, T_st)
    k3 = plant.rates(c, _shifted(y, k2, 0.5 * h), T_de, u, T_load, T_st)
    k4 = plant.rates(c, _shifted(y, k3, h), T_de, u, T_load, T_st)
    f = h / 6.0
    return (y[0] + f * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            y[1] + f * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            y[2] + f * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2]),
            y[3] + f * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3]),
            y[4] + f * (k1[4] + 2.0 * k2[4] + 2.0 * k3[4] + k4[4]),
            y[5] + f * (k1[5] + 2.0 * k2[5] + 2.0 * k3[5] + k4[5]),
            y[6] + f * (k1[6] + 2.0 * k2[6] + 2.0 * k3[6] + k4[6]),
            y[7] + f * (k1[7] + 2.0 * k2[7] + 2.0 * k3[7] + k4[7]),
            y[8] + f * (k1[8] + 2.0 * k2[8] + 2.0 * k3[8] + k4[8]),
            y[9] + f * (k1[9] + 2.0 * k2[9] + 2.0 * k3[9] + k4[9]),
            y[10] + f * (k1[10] + 2.0 * k2[10] + 2.0 * k3[10] + k4[10]))


def _store(y, s) -> None:
    """Write the state tuple ``s`` into the array ``y``."""
    for j in range(len(s)):
        y[j] = s[j]


def _run_one(c, g, ec, curve_w, curve_T, y, load_k, load_T, load_s, load_t, n_load, Ts, h,
             substeps, n_steps, every, rec):
    """One design from its start state ``y`` (overwritten); returns ``(code, sample)``.

    The load is :class:`~vif_mujoco.model.loads.LoadSteps`' segments: first samples
    ``load_k``, torques ``load_T`` at the start times ``load_t`` and slopes ``load_s``; a
    ramp's torque is evaluated at each sample, a step's only where a segment starts. With the
    engine physics on, each sample is :func:`~vif_mujoco.model.governor.controller_sample`;
    with the electrical model, the load torque is
    :func:`~vif_mujoco.model.genset.electrical.sample`'s.
    """
    # The state lives in a tuple (registers) between samples; ``y`` gets it back at the end.
    s = (y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7], y[8], y[9], y[10])
    extended = g[gov_math.G_EXT] != 0.0
    Kp, Ki, Kd, u_bias = (g[gov_math.G_KP], g[gov_math.G_KI], g[gov_math.G_KD],
                          g[gov_math.G_UBIAS])
    w_ref, d, cc, a, x0 = (g[gov_math.G_WREF], g[gov_math.G_D], g[gov_math.G_C],
                           g[gov_math.G_A], g[gov_math.G_X0])
    n_delay, n_dead = int(g[gov_math.G_NDELAY]), int(g[gov_math.G_NDEAD])
    n_curve = int(g[gov_math.G_NCURVE])
    full_w, full_T = curve_w[:n_curve], curve_T[:n_curve]  # views made once, not per sample
    # Steady control at the start speed: zero integral, the delay lines full of their output.
    e_prev = w_ref - y[1]
    integral = 0.0 * e_prev
    line = np.full(max(n_delay, 1), u_bias + Kp * e_prev)
    torques = np.full(max(n_dead, 1), g[gov_math.G_TSTART])
    gs = np.zeros(len(gov_math.GSTATE))
    gov_math.controller_state(g, y[1], gs)
    head = 0
    phase = 0
    T_prof = load_T[0]
    electric = ec[electrical.E_ON] != 0.0
    es = np.zeros(electrical.N_ESTATE)
    if electric:
        w_e = y[-1] if c[plant.C_KC] > 0.0 else y[1]
        electrical.initial_state(ec, electrical.share_of(ec, T_prof), w_e / w_ref, es)
    j = 0
    due = 0  # samples until the next record
    for k in range(n_steps + 1):
        while phase + 1 < n_load and k >= load_k[phase + 1]:
            phase += 1
            T_prof = load_T[phase]
        if load_s[phase] != 0.0:
            T_prof = load_T[phase] + load_s[phase] * (k * Ts - load_t[phase])
        # One test for all states: a sum of finite states is finite (those a design does
        # not integrate stay 0); a nan or inf anywhere makes it nan or inf.
        if not math.isfinite(s[0] + s[1] + s[2] + s[3] + s[4] + s[5] + s[6] + s[7] + s[8]
                             + s[9] + s[10]):
            _store(y, s)
            return NONFINITE, k
        omega, x = s[1], s[6]
        if extended:
            T_de, u = gov_math.controller_sample(g, gs, line, torques, full_w, full_T, k,
                                                 omega, x, Ts)
        else:
            e = w_ref - omega
            u, integral = gov_math.pid_update(e, e_prev, integral, Kp, Ki, Kd, Ts, u_bias)
            T_de = gov_math.eq12_torque(d, cc, a, w_ref, x0, omega, x)
            e_prev = e
            if n_delay > 0:
                u, line[head] = line[head], u
                head = gov_math.next_slot(head, n_delay)
        T_st = gs[gov_math.GS_TST]
        T_load = T_prof
        if electric:
            w_e = s[-1] if c[plant.C_KC] > 0.0 else omega
            T_load = electrical.sample(ec, es, electrical.share_of(ec, T_prof), w_e, Ts)
        if due == 0:
            due = every
            T_shaft = plant.shaft_torque(c, s, T_de)
            rec[0, j], rec[1, j], rec[2, j], rec[3, j] = k * Ts, omega, s[2], s[4]
            rec[4, j], rec[5, j], rec[6, j] = x, T_shaft, T_load
            rec[7, j], rec[8, j], rec[9, j] = s[-1], T_st, plant.order_torque(c, s[0], T_shaft)
            rec[10, j], rec[11, j] = es[electrical.S_V], 1e-3 * es[electrical.S_PE]
            rec[12, j], rec[13, j] = gs[gov_math.GS_BOOST], gs[gov_math.GS_WSET]
            j += 1
        due -= 1
        if extended and gov_math.stalled(g, gs, omega, T_prof):
            _store(y, s)
            return STALLED, k
        if k == n_steps:
            break
        for _ in range(substeps):
            s = _rk4_step(c, s, T_de, u, T_load, T_st, h)
    _store(y, s)
    return OK, n_steps


def _run_all(consts, govs, econsts, curve_w, curve_T, states, load_k, load_T, load_s, load_t,
             n_load, Ts, h, substeps, n_steps, every, rec, codes, fail_k):
    for i in numba.prange(consts.shape[0]):
        code, k = _run_one(consts[i], govs[i], econsts[i], curve_w[i], curve_T[i], states[i],
                           load_k[i], load_T[i], load_s[i], load_t[i], n_load[i], Ts, h,
                           substeps, n_steps, every, rec[i])
        codes[i] = code
        fail_k[i] = k


def _signature() -> tuple:
    """The kernel's argument types, in :func:`_run_all`'s order (C-contiguous arrays).

    The kernel is compiled for these up front, so that a process compiles (or loads) it once
    and no call compiles another specialisation.
    """
    f2, f3 = numba.float64[:, ::1], numba.float64[:, :, ::1]
    i1, i2 = numba.int64[::1], numba.int64[:, ::1]
    f, i = numba.float64, numba.int64
    return (f2, f2, f2, f2, f2, f2, i2, f2, f2, f2, i1, f, f, i, i, i, f3, i1, i1)


#: What :mod:`vif_mujoco.backends.kernel` compiles. The fast tier inlines the RK4 step (the
#: right-hand side four times) and the PID into the sample loop: on one thread about 1.4
#: times the quick tier's speed (benchmarks/README.md); inlining more made it slower.
SPEC = kernel.KernelSpec(
    entry=_run_all,
    helpers=(*plant.KERNELS, *gov_math.kernel_functions(), *electrical.KERNELS, _shifted,
             _rk4_step, _store, _run_one),
    hot=(plant.rates, gov_math.pid_update, gov_math.eq12_torque, _shifted, _rk4_step),
    signature=_signature,
    sources=(plant, gov_math, electrical, sys.modules[__name__]),
    warm=f"{__name__}:warm",
)
#: This process's kernel (compiled or loaded on first use).
KERNEL = kernel.Kernel(SPEC)


def cache_dir() -> Path | None:
    """Where the compiled kernel is cached (:func:`vif_mujoco.backends.kernel.cache_dir`)."""
    return kernel.cache_dir(SPEC)


def kernel_status() -> tuple[str, float, Path | None]:
    """What the first compiled run of a process does (:func:`vif_mujoco.backends.kernel.status`)."""
    return kernel.status(SPEC)


def warm() -> None:
    """Compile the fast tier into the cache (what the background process runs)."""
    kernel.warm(SPEC)


# --- the Python side ---------------------------------------------------------------------------

def simulate_compiled(params: Params | None = None, *, flywheel: str = "vif") -> Result:
    """Run one scenario on the compiled backend.

    Raises:
        SimulationError: if the run goes unstable or diverges.
    """
    res = run_compiled([check_params(params)], flywheel=flywheel)[0]
    if isinstance(res, BaseException):
        raise res
    return res


def run_compiled(params: Sequence[Params], *, flywheel: str = "vif",
                 threads: int | None = None) -> list[Result | Exception]:
    """Run one scenario per parameter set on the compiled backend, in parallel.

    Runs whose schedule differs are compiled into separate batches.

    Args:
        params: one parameter set per run.
        flywheel: ``"vif"`` or ``"fif"`` for all of them.
        threads: threads of the kernel (default: all numba may use).

    Returns:
        Per run, in order, its :class:`Result` or the
        :class:`~vif_mujoco.errors.SimulationError` that stopped it.
    """
    params = check_params_list(params)
    check_choice("flywheel", flywheel, ("vif", "fif"))
    out: list[Result | Exception | None] = [None] * len(params)
    groups: dict[Schedule, list[int]] = {}
    for i, p in enumerate(params):
        groups.setdefault(Schedule.of(p), []).append(i)
    for sched, idx in groups.items():
        results = _run_group([params[i] for i in idx], flywheel, sched, threads)
        for i, res in zip(idx, results, strict=True):
            out[i] = res
    return out  # type: ignore[return-value]


def distinct(arrays: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """The distinct designs of a batch: those whose kernel inputs differ in some bit.

    Args:
        arrays: the kernel's per-design inputs, each ``(n, ...)``.

    Returns:
        ``(first, which)``: the index of each distinct design's first occurrence ``(m,)``, in
        order, and for each design the position of its own in ``first`` ``(n,)``. The kernel
        is deterministic and its designs do not interact, so a design's result is that of the
        first design with the same inputs.
    """
    n = len(arrays[0])
    seen: dict[bytes, int] = {}
    first: list[int] = []
    which = np.empty(n, dtype=np.int64)
    for i in range(n):
        key = b"".join(a[i].tobytes() for a in arrays)
        j = seen.get(key)
        if j is None:
            j = seen[key] = len(first)
            first.append(i)
        which[i] = j
    return np.array(first, dtype=np.int64), which


def _run_group(ps: list[Params], flywheel: str, sched: Schedule,
               threads: int | None) -> list[Result | Exception]:
    start = time.perf_counter()
    run_all = KERNEL.get()
    n = len(ps)
    consts = np.array([plant.constants(p, flywheel) for p in ps], dtype=float)
    if flywheel == "fif":
        # Never read for a FIF: zeroed, so that FIF designs differing only there (a sweep of
        # the springs) are one design to the kernel.
        consts[:, plant.SLIDER_ONLY] = 0.0
    govs = np.array([gov_math.coefficients(p) for p in ps], dtype=float)
    econsts = np.array([electrical.constants(p) for p in ps], dtype=float)
    states = np.zeros((n, plant.N_STATE))
    width = max(1, max(len(p.engine.T_max_omega) for p in ps))
    curve_w, curve_T = np.zeros((n, width)), np.zeros((n, width))
    for i, p in enumerate(ps):
        y0 = initial_state(p, flywheel)
        states[i, :len(y0)] = y0
        curve = p.engine.T_max_omega
        curve_w[i, :len(curve)], curve_T[i, :len(curve)] = curve, p.engine.T_max_curve
    steps = [sched.load_steps(p) for p in ps]
    width = max(len(st.starts) for st in steps)
    load_k = np.zeros((n, width), dtype=np.int64)
    load_T, load_s, load_t = np.zeros((n, width)), np.zeros((n, width)), np.zeros((n, width))
    n_load = np.array([len(st.starts) for st in steps], dtype=np.int64)
    for i, st in enumerate(steps):
        # A phase no run reaches starts at inf: after every sample of the kernel's loop.
        load_k[i, :len(st.starts)] = [k if k < NEVER else NEVER for k in st.starts]
        load_T[i, :len(st.torques)] = st.torques
        load_s[i, :len(st.slopes)] = st.slopes
        load_t[i, :len(st.times)] = st.times
    inputs = (consts, govs, econsts, curve_w, curve_T, states, load_k, load_T, load_s, load_t,
              n_load)
    first, which = distinct(inputs)
    if len(first) < n:  # the same design more than once: integrated once
        inputs = tuple(a[first] for a in inputs)
        states = inputs[5]
    m = len(first)
    # A column of a design's record is contiguous: its Result's columns are copied as rows.
    rec = np.zeros((m, len(REC_COLUMNS), sched.n_records))
    codes = np.zeros(m, dtype=np.int64)
    fail_k = np.zeros(m, dtype=np.int64)
    previous = numba.get_num_threads()
    if threads:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        run_all(*inputs, sched.Ts, sched.timestep, sched.substeps, sched.n_steps, sched.every,
                rec, codes, fail_k)
    finally:
        numba.set_num_threads(previous)
    wall = (time.perf_counter() - start) / n
    out: list[Result | Exception] = []
    for p, i in zip(ps, which.tolist(), strict=True):
        if codes[i] == NONFINITE:
            state = dict(zip(STATE[:p.n_states], states[i].tolist(), strict=False))
            out.append(unstable_error("compiled", float(fail_k[i] * sched.Ts), state))
            continue
        extra = extra_columns(p)
        cols = [*range(len(Recorder.RAW)), *(REC_COLUMNS.index(name) for name in extra)]
        # A stalled run keeps the samples recorded up to its stall (that sample included).
        rows, stall = sched.n_records, math.nan
        if codes[i] == STALLED:
            rows, stall = int(fail_k[i]) // sched.every + 1, float(fail_k[i] * sched.Ts)
        try:
            out.append(Recorder.from_arrays(rec[i][cols, :rows].T, extra).result(
                p, flywheel, "compiled", wall, stalled_at_s=stall))
        except SimulationError as exc:
            out.append(exc)
    return out
