"""vif-mujoco: a diesel engine with the variable-inertia flywheel of Mahto & Mahato, in MuJoCo.

The package is in layers, one folder each (a top-level module for the first two); each builds
only on the layers before it in this line (``tests/test_package.py`` holds every import, deferred
ones included, to it):

    errors <- outputs <- model <- backends <- analysis <- runs <- media <- studies <- cli

:mod:`~vif_mujoco.errors` (the exception family), :mod:`~vif_mujoco.outputs` (output paths
checked first, files written atomically), :mod:`vif_mujoco.model` (the modelled system:
parameters, presets, inertia, springs, loads, governor), :mod:`vif_mujoco.backends` (the
simulators: MuJoCo, batched MuJoCo, the analytic reference, the compiled analytic model),
:mod:`vif_mujoco.analysis` (what a run or the model means: metrics, cyclic irregularity, the
governor loop, the Campbell diagram), :mod:`vif_mujoco.runs` (many runs: runner, worker pool,
journal, verification, progress), :mod:`vif_mujoco.media` (videos, stills, the live viewer),
:mod:`vif_mujoco.studies` (the main job, figures, sweeps, the design exploration, the report)
and :mod:`vif_mujoco.cli` (the command line). The names below are the public API; only the
command line imports them from here.
"""

import os as _os
import sys as _sys


def _started_as_command() -> bool:
    """Whether this process is the command line (``vif-mujoco`` or ``python -m vif_mujoco``)."""
    argv = list(getattr(_sys, "orig_argv", ()))
    as_module = any(a == "-m" and argv[i + 1:i + 2] == ["vif_mujoco"] or a == "-mvif_mujoco"
                    for i, a in enumerate(argv))
    return as_module or _os.path.basename(_sys.argv[0] if _sys.argv else "") == "vif-mujoco"


def _stop_at_start(signum, frame):  # pragma: no cover - runs in the command's own process
    """SIGINT or SIGTERM before the command line has its own handlers: exit, one line."""
    import signal

    try:  # the module may be half imported: this runs between any two bytecodes
        wrote = _sys.modules[f"{__name__}.outputs"].published_count() > 0
    except Exception:  # noqa: BLE001 - not imported yet (nothing written), or half imported
        wrote = False
    tail = " after writing its results" if wrote else "; no results were written"
    _os.write(2, f"vif-mujoco: interrupted by {signal.Signals(signum).name}{tail}\n".encode())
    _os._exit(128 + signum)


# A Ctrl-C while the command starts (its imports take a few tenths of a second) would print a
# KeyboardInterrupt traceback: until the command line sets its own handlers, the command
# stops at once with one line. Only for the command itself: importing the package as a
# library leaves the signals alone.
if _started_as_command():
    import signal as _signal

    for _s in (_signal.SIGINT, _signal.SIGTERM):
        _signal.signal(_s, _stop_at_start)

# The one thing done at import: MuJoCo fixes its OpenGL backend when it is first imported, and
# on a Linux machine without a display its default (GLFW) cannot render, so EGL (off-screen) is
# made the default there, before any module of this package imports mujoco. A MUJOCO_GL the
# caller set is kept.
if _sys.platform.startswith("linux") and not _os.environ.get("DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")

from .errors import ParamError, SimulationError, VerificationError, VifError  # noqa: E402

__all__ = ["Params", "ParamError", "Result", "SimulationError", "VerificationError", "VifError",
           "build_model", "ensure_ffmpeg",
           "engine_presets", "load_toml", "preset_params", "read_video", "simulate"]
__version__ = "0.1.0"

#: The public names imported on first use, by module: importing the package stays cheap, so
#: that the command line starts its workers' forkserver before numpy's and MuJoCo's imports.
_LAZY = {"simulate": "backends", "Result": "backends.results", "Params": "model.params",
         "load_toml": "model.params", "engine_presets": "model.presets",
         "preset_params": "model.presets", "build_model": "backends.mjcf",
         # mediapy with an ffmpeg (a fresh venv has none)
         "ensure_ffmpeg": "media.render_options", "read_video": "media.render_options"}


def __getattr__(name: str):
    """The public names of :data:`_LAZY`, imported on first use, not at import."""
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value  # found directly from now on
        return value
    raise AttributeError(f"module 'vif_mujoco' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The package's names, the public ones not imported yet among them."""
    return sorted({*globals(), *__all__})
