"""Piecewise-constant load torque profiles (Fig. 9 by default, others from TOML)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .params import Load, ParamError, load_toml

FIG9 = Load()  # 0 / 280 / 70 / 280 / 70 / 0 N m, 3 s each (Fig. 9a)

PROFILES: dict[str, Load] = {
    "fig9": FIG9,
    "step280": Load(times=(0.0, 3.0), torques=(0.0, 280.0)),
    "none": Load(times=(0.0,), torques=(0.0,)),
}


def torque_at(load: Load, t):
    """Load torque [N m] at time(s) ``t`` [s]; a phase includes its start time."""
    idx = np.searchsorted(np.asarray(load.times), np.asarray(t, dtype=float), side="right") - 1
    out = np.asarray(load.torques)[np.maximum(idx, 0)]
    return float(out) if out.ndim == 0 else out


def phases(load: Load, duration: float) -> list[tuple[float, float, float]]:
    """``(t_start, t_end, torque)`` [s, s, N m] of each phase that starts before ``duration``."""
    out = []
    for i, (t0, tq) in enumerate(zip(load.times, load.torques, strict=True)):
        if t0 >= duration:
            break
        t1 = load.times[i + 1] if i + 1 < len(load.times) else duration
        out.append((t0, min(t1, duration), tq))
    return out


def resolve(spec: str) -> Load:
    """A load profile from a name in :data:`PROFILES` or a TOML file with a ``[load]`` table."""
    if spec in PROFILES:
        return PROFILES[spec]
    path = Path(spec)
    if path.suffix != ".toml":
        raise ParamError(
            f"--load {spec!r}: not a known profile ({', '.join(PROFILES)}) or a .toml file"
        )
    return load_toml(path).load
