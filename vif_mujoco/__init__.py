"""vif-mujoco: a diesel engine with the variable-inertia flywheel of Mahto & Mahato, in MuJoCo."""

import os as _os
import sys as _sys

# Headless Linux: off-screen rendering through EGL. MuJoCo picks its GL backend when it is first
# imported, which may be by the simulator before vif_mujoco.render is, so it is set here.
if _sys.platform.startswith("linux") and not _os.environ.get("DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")

from .backends import simulate
from .params import ParamError, Params, load_toml
from .results import Result, SimulationError

__all__ = ["Params", "ParamError", "Result", "SimulationError", "load_toml", "simulate"]
__version__ = "0.1.0"
