"""vif-mujoco: a diesel engine with the variable-inertia flywheel of Mahto & Mahato, in MuJoCo."""

from .backends import simulate
from .params import ParamError, Params, load_toml
from .results import Result, SimulationError

__all__ = ["Params", "ParamError", "Result", "SimulationError", "load_toml", "simulate"]
__version__ = "0.1.0"
