"""Where every run starts: the initial state, every sentinel of the parameters resolved.

Apart from :mod:`.params` because it needs the springs' equilibrium and the governor's start
torque, which are built on the parameters.
"""

from __future__ import annotations

import numpy as np

from .governor import start_torque
from .params import N_BASE_STATES, Params
from .springs import r_eq


def start_radius(p: Params) -> float:
    """Initial VIF slider radius [m]: ``sim.r0``, or the equilibrium at :attr:`Params.omega0`."""
    return p.sim.r0 or float(r_eq(p, p.omega0))


def initial_state(p: Params, flywheel: str = "vif") -> np.ndarray:
    """The start state every backend begins from, in the layout of :data:`~.params.STATE`.

    Every sentinel is resolved here (``sim.omega0 = -1``: rated speed; ``sim.r0 = 0``: the
    sliders' equilibrium at that speed; ``sim.x_tvs0 = -1``: the rated throttle); the FIF's
    sliders sit at ``r_max``.

    Args:
        p: the parameters.
        flywheel: ``"vif"`` or ``"fif"``.

    Returns:
        ``(n_states,)`` array ``[theta, omega, r1, v1, r2, v2, x_tvs, v_tvs]`` [rad, rad/s,
        m, m/s, m, m/s, m, m/s], then ``[L, theta_gen, omega_gen]`` [N m, rad, rad/s]
        if :attr:`Params.n_states` says so: the engine delivering the governor's steady torque
        (``L``, the lagged part of it, ``engine.lag_share`` times it), the coupling twisted by
        the first load, the generator at the shaft's speed.
    """
    r0 = p.flywheel.r_max if flywheel == "fif" else start_radius(p)
    y = [0.0, p.omega0, r0, 0.0, r0, 0.0, p.x_tvs0, 0.0]
    if p.n_states > N_BASE_STATES:
        d = p.driveline
        twist = -p.load.torques[0] / d.k_c if d.flexible else 0.0
        y += [p.engine.lag_state(start_torque(p)), twist, p.omega0]
    return np.array(y)
