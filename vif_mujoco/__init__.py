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

__all__ = ["Params", "ParamError", "Result", "SimulationError", "build_model", "load_toml",
           "simulate"]
__version__ = "0.1.0"


def __getattr__(name: str):
    """``vif_mujoco.build_model`` (issue 3), imported on first use so the package loads fast."""
    if name == "build_model":
        from .model import build_model

        return build_model
    raise AttributeError(f"module 'vif_mujoco' has no attribute {name!r}")
