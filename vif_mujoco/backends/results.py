"""Simulation results: time series, CSV output and the per-phase summary, for every backend."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SimulationError
from ..model import inertia, loads, springs
from ..model.params import Params

CSV_COLUMNS = (
    "time_s", "omega_rad_s", "r1_m", "r2_m", "x_tvs_m",
    "T_de_Nm", "T_load_Nm", "J_vif_kgm2", "F_spring_N",
)


@dataclass
class Result:
    """Time series of one run, all arrays of shape ``(n_samples,)``.

    Attributes:
        params: the parameters of the run.
        flywheel: ``"vif"`` or ``"fif"``.
        backend: ``"mujoco"``, ``"ode"`` or ``"compiled"``.
        time_s: sample times [s].
        omega_rad_s: shaft speed [rad/s].
        r1_m, r2_m: slider-centre radii [m].
        x_tvs_m: throttle-spindle displacement [m].
        T_de_Nm: mean engine torque the shaft receives at this sample [N m]: Eq. 12's, after
            the full-load limit, the dead time and the lag where those are on.
        T_load_Nm: load torque held from this sample [N m].
        J_vif_kgm2: flywheel inertia (Eq. 14) [kg m^2].
        F_spring_N: force in one spring of slider 1, tension positive [N].
        wall_time_s: wall-clock time of the run [s].
        extra: the columns of the engine physics that is on, by name (see
            :func:`extra_columns`), after the paper model's in the CSV.
        stalled_at_s: when the engine stalled (its speed fell below the firing speed under
            load) and the run stopped [s]; ``nan`` if it did not.
    """

    params: Params
    flywheel: str
    backend: str
    time_s: np.ndarray
    omega_rad_s: np.ndarray
    r1_m: np.ndarray
    r2_m: np.ndarray
    x_tvs_m: np.ndarray
    T_de_Nm: np.ndarray
    T_load_Nm: np.ndarray
    J_vif_kgm2: np.ndarray
    F_spring_N: np.ndarray
    wall_time_s: float = 0.0
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    stalled_at_s: float = math.nan

    @property
    def stalled(self) -> bool:
        """Whether the engine stalled (the run stopped there)."""
        return math.isfinite(self.stalled_at_s)

    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns by name: :data:`CSV_COLUMNS`, then the :attr:`extra` ones."""
        return {**{c: getattr(self, c) for c in CSV_COLUMNS}, **self.extra}

    def to_csv(self, path: str | Path) -> None:
        """Write the time series, the columns of :meth:`columns` in that order.

        Atomically: a reader never sees a half-written file under ``path``.
        """
        from ..errors import OutputError
        from ..outputs import as_path, atomic_path

        with atomic_path(as_path(path, "path", error=OutputError)) as tmp:
            self._savetxt(tmp)

    def _savetxt(self, path: Path) -> None:
        cols = self.columns()
        data = np.column_stack(list(cols.values()))
        np.savetxt(path, data, delimiter=",", header=",".join(cols), comments="", fmt="%.10g")

    def summary(self) -> dict[str, Any]:
        """Per load phase: min, max and final speed; ranges of J_vif, r1 and spring force.

        A phase's ``T_load_Nm`` is its torque; for a linear profile, whose phases run from
        jump to jump, the torque it starts with, and ``T_load_end_Nm`` the torque it ends with.
        """
        t = self.time_s
        load = self.params.load
        out_phases = []
        for t0, t1, torque in loads.phases(load, float(t[-1])):
            w = self.omega_rad_s[loads.phase_mask(t, t0, t1)]
            if w.size == 0:  # a phase shorter than the record period has no sample
                continue
            phase = {"t_start_s": t0, "t_end_s": t1, "T_load_Nm": torque}
            if load.interpolation != "step":
                phase["T_load_end_Nm"] = loads.torque_before(load, t1)
            out_phases.append({
                **phase,
                "omega_min_rad_s": float(w.min()), "omega_max_rad_s": float(w.max()),
                "omega_final_rad_s": float(w[-1]),
            })
        def rng(a):
            return [float(np.min(a)), float(np.max(a))]
        stall = {"stalled_at_s": self.stalled_at_s} if self.stalled else {}
        return {
            "flywheel": self.flywheel,
            "backend": self.backend,
            **stall,
            "duration_s": float(t[-1]),
            "wall_time_s": self.wall_time_s,
            "phases": out_phases,
            "J_vif_kgm2_range": rng(self.J_vif_kgm2),
            "r1_m_range": rng(self.r1_m),
            "F_spring_N_range": rng(self.F_spring_N),
        }

    def write(self, out_dir: str | Path, more: dict[str, Any] | None = None) -> None:
        """Write ``timeseries.csv`` and ``summary.json`` into ``out_dir``, both or neither.

        Args:
            out_dir: the folder.
            more: further entries for ``summary.json`` (e.g. a study's metrics).
        """
        from ..errors import OutputError
        from ..outputs import Staging, as_path

        with Staging(as_path(out_dir, "out_dir", error=OutputError)) as st:
            self.stage(st, more=more)

    def stage(self, st, prefix: str = "", more: dict[str, Any] | None = None) -> None:
        """Stage ``timeseries.csv`` and ``summary.json``, published with the staging's files.

        Args:
            st: the :class:`~vif_mujoco.outputs.Staging`.
            prefix: their directory below the staging's, e.g. ``"fig9/vif/"``.
            more: further entries for ``summary.json``.
        """
        summary = json.dumps({**self.summary(), **(more or {})}, indent=2) + "\n"
        self._savetxt(st.path(f"{prefix}timeseries.csv"))
        st.write_text(f"{prefix}summary.json", summary)


#: Columns recorded only where the engine physics that makes them is on.
EXTRA_COLUMNS = {
    "omega_gen_rad_s": "generator speed behind a flexible coupling [rad/s]",
    "T_starter_Nm": "starter torque held from this sample [N m]",
    "T_pulse_Nm": "firing-order pulse torque at this sample's shaft angle [N m]",
    "V_pu": "alternator terminal voltage [pu of rated]",
    "P_elec_kW": "electrical power delivered to the load [kW]",
    "boost_pu": "turbocharger boost after this sample [pu of its full-load value]",
    "omega_set_rad_s": "the governor's speed reference at this sample [rad/s]",
}


def extra_columns(p: Params) -> tuple[str, ...]:
    """The :data:`EXTRA_COLUMNS` a run of ``p`` records, in order (none for the paper)."""
    out = []
    if p.driveline.flexible:
        out.append("omega_gen_rad_s")
    if p.starter.fitted:
        out.append("T_starter_Nm")
    if p.engine.orders:
        out.append("T_pulse_Nm")
    if p.alternator.fitted and p.load.kind != "torque":
        out += ["V_pu", "P_elec_kW"]
    if p.turbo.fitted:
        out.append("boost_pu")
    if p.controller.sequenced:
        out.append("omega_set_rad_s")
    return tuple(out)


class Recorder:
    """Preallocated storage for the raw samples; derived columns are computed at the end.

    Args:
        n: number of samples to record.
        extra: names of the extra columns recorded after the :data:`RAW` ones
            (:func:`extra_columns`).
    """

    #: The raw columns, in the order of :meth:`record`.
    RAW = ("time_s", "omega_rad_s", "r1_m", "r2_m", "x_tvs_m", "T_de_Nm", "T_load_Nm")

    def __init__(self, n: int, extra: tuple[str, ...] = ()):
        self.n = n
        self.i = 0
        self.extra = tuple(extra)
        self.data = np.empty((n, len(self.RAW) + len(self.extra)))

    @classmethod
    def from_arrays(cls, data: np.ndarray, extra: tuple[str, ...] = ()) -> Recorder:
        """A full recorder holding ``data``, ``(n, 7 + len(extra))``, columns as recorded."""
        rec = cls.__new__(cls)
        # Column-major: each of the Result's columns is then a contiguous array (the compiled
        # backend hands its record's rows transposed: column-major already, not copied).
        rec.data = np.asfortranarray(data, dtype=float)
        rec.extra = tuple(extra)
        rec.n = rec.i = len(rec.data)
        return rec

    def record(self, t, omega, r1, r2, x_tvs, T_de, T_load, *extra) -> None:
        """Store one sample [s, rad/s, m, m, m, N m, N m], then the extra columns."""
        self.data[self.i] = (t, omega, r1, r2, x_tvs, T_de, T_load, *extra)
        self.i += 1

    def result(self, p: Params, flywheel: str, backend: str, wall_time_s: float = 0.0,
               stalled_at_s: float = math.nan) -> Result:
        """Build the :class:`Result`, after checking every sample is finite and in range.

        A run that stalled (``stalled_at_s``) holds the samples recorded up to the stall.
        """
        d = self.data[: self.i]
        check_finite(d[:, 0], d[:, 1:5], backend)
        t, w, r1, r2, x, T_de, T_load = d[:, :len(self.RAW)].T
        check_in_range(p, t, w, r1, r2, backend)
        extra = {name: d[:, len(self.RAW) + j] for j, name in enumerate(self.extra)}
        return Result(
            params=p, flywheel=flywheel, backend=backend, time_s=t, omega_rad_s=w,
            r1_m=r1, r2_m=r2, x_tvs_m=x, T_de_Nm=T_de, T_load_Nm=T_load,
            J_vif_kgm2=inertia.J_vif(p.flywheel, r1, r2),
            F_spring_N=springs.spring_force(p, r1), wall_time_s=wall_time_s, extra=extra,
            stalled_at_s=stalled_at_s,
        )


RECORDED_STATES = ("omega_rad_s", "r1_m", "r2_m", "x_tvs_m")


def check_finite(t, states, backend: str) -> None:
    """Raise :class:`SimulationError` at the first non-finite state.

    Args:
        t: sample times ``(n,)`` [s].
        states: ``(n, 4)`` array of omega, r1, r2, x_tvs.
        backend: name for the message.
    """
    bad = ~np.isfinite(states)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise unstable_error(backend, float(t[i]), {RECORDED_STATES[j]: float(states[i, j])})


# A finite run is still a diverged one when the speed leaves [0, RUNAWAY * max(omega_ref,
# omega0)] (an engine running backwards or at several times its rated speed) or a slider leaves
# its stops by more than RANGE_SLACK of its travel (the pads hold it within a fraction of a
# millimetre in any run that is being integrated correctly).
RUNAWAY = 2.0
RANGE_SLACK = 0.1


def check_in_range(p: Params, t, omega, r1, r2, backend: str) -> None:
    """Raise :class:`SimulationError` at the first sample outside the model's range.

    Args:
        p: the run's parameters.
        t: sample times ``(n,)`` [s].
        omega: shaft speed ``(n,)`` [rad/s].
        r1: slider 1 radius ``(n,)`` [m].
        r2: slider 2 radius ``(n,)`` [m].
        backend: name for the message.
    """
    fw = p.flywheel
    w_max = RUNAWAY * max(p.engine.omega_ref, p.omega0)
    slack = RANGE_SLACK * (fw.r_max - fw.r_min)
    r_lo, r_hi = np.minimum(r1, r2), np.maximum(r1, r2)
    bad = np.flatnonzero((omega < 0) | (omega > w_max) | (r_lo < fw.r_min - slack)
                        | (r_hi > fw.r_max + slack))
    if bad.size:
        i = int(bad[0])
        raise SimulationError(
            f"{backend} simulation diverged: at t = {t[i]:.6g} s omega = {omega[i]:.6g} rad/s "
            f"(allowed 0-{w_max:g}), r1 = {r1[i]:.6g} m, r2 = {r2[i]:.6g} m (stops "
            f"{fw.r_min:g}-{fw.r_max:g} m)"
        )


def unstable_error(backend: str, t: float, state: dict[str, float] | None = None,
                   reason: str = "") -> SimulationError:
    """The error of a run that went unstable at time ``t`` [s], naming its non-finite states.

    Args:
        backend: name for the message.
        t: simulated time at which the failure was seen [s].
        state: state variable name -> value at ``t``; the non-finite ones are named.
        reason: what else was seen (the integrator's or MuJoCo's message), if no state is bad.
    """
    bad = [f"{k} = {v}" for k, v in (state or {}).items() if not math.isfinite(v)]
    what = ", ".join(bad[:3]) if bad else reason or "integration failed"
    return SimulationError(f"{backend} simulation went unstable at t = {t:.6g} s: {what}")


def fail_unstable(backend: str, t: float, state: dict[str, float], reason: str = "") -> None:
    """Raise :func:`unstable_error`."""
    raise unstable_error(backend, t, state, reason)
