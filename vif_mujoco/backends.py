"""Which simulator runs a scenario: ``simulate(params, flywheel, backend)``."""

from __future__ import annotations

from .params import Params
from .results import Result

FLYWHEELS = ("vif", "fif")
BACKENDS = ("mujoco", "ode")
DEFAULT_BACKEND = "mujoco"


def simulate(params: Params | None = None, flywheel: str = "vif",
             backend: str = DEFAULT_BACKEND) -> Result:
    """Simulate one scenario.

    Args:
        params: parameters (default: the paper preset).
        flywheel: ``"vif"`` (variable inertia) or ``"fif"`` (sliders fixed at r_max).
        backend: ``"mujoco"`` (the multibody model) or ``"ode"`` (the analytic reference).

    Returns:
        The :class:`~vif_mujoco.results.Result`.
    """
    params = params or Params()
    if flywheel not in FLYWHEELS:
        raise ValueError(f"flywheel = {flywheel!r}: must be one of {FLYWHEELS}")
    if backend == "ode":
        from .ode import simulate_ode
        return simulate_ode(params, flywheel)
    if backend == "mujoco":
        from .sim import simulate_mujoco
        return simulate_mujoco(params, flywheel)
    raise ValueError(f"backend = {backend!r}: must be one of {BACKENDS}")
