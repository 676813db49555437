"""Compiling the compiled backend's kernel: two tiers, an on-disk cache, one compile at a time.

The kernel (:mod:`vif_mujoco.backends.compiled`) is fastest with its RK4 step's call tree
inlined at numba's IR level, but that takes about half a minute to compile; with the calls
left as calls it compiles in under ten seconds and a thread runs about 0.7 times as fast
(benchmarks/README.md, "Compile time against run time"). So there are two tiers:

- ``quick``: the calls left as calls, one thread (``prange`` as ``range``); compiled in the
  foreground when nothing better is cached.
- ``fast``: the hot calls inlined, designs in parallel on numba's threads; compiled in a
  background process the first time the quick tier is used (at low priority, under a lock,
  so one at a time), cached on disk, and taken by every process from then on; a running
  process switches to it when it appears.

Each tier is a distinct copy of the kernel's entry function, so each has its own cache entry.
A process registers the kernel's helper functions for one tier only (numba's registration is
global): the fast tier's when its cache is ready at the start, else the quick tier's.

The cache lives in :func:`cache_dir`. One process compiles a tier while the others wait on the
folder's lock and then load it. A cache that cannot be loaded (a damaged or truncated file) is
removed and the tier compiled again, with one warning. Where no cache can be written the
quick tier is compiled in memory and no background compile is started.

``VIF_MUJOCO_KERNEL`` chooses: ``auto`` (the default, as above), ``quick`` (never the fast
tier, no background process) or ``fast`` (the fast tier, compiled in the foreground if it is
not cached: for benchmarks).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import subprocess
import sys
import tempfile
import traceback
import types
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numba
from numba.extending import register_jitable

try:
    import fcntl
except ImportError:  # not on Windows: no lock, each process compiles for itself
    fcntl = None

from ..errors import KernelError, ParamError
from ..model.coerce import check_choice
from ..outputs import shorten

#: Environment variable naming the folder for the compiled kernel's cache.
CACHE_ENV = "VIF_MUJOCO_CACHE"
#: Environment variable choosing the tier: ``auto``, ``quick`` or ``fast``.
TIER_ENV = "VIF_MUJOCO_KERNEL"
TIER_CHOICES = ("auto", "quick", "fast")
TIERS = ("quick", "fast")
#: About how long each tier takes to compile on a quiet 2-core machine [s] (measured:
#: benchmarks/README.md), for the one line that announces a compile.
COMPILE_S = {"quick": 8, "fast": 31}


@dataclass(frozen=True)
class KernelSpec:
    """What to compile.

    Attributes:
        entry: the kernel's entry function (plain Python, ``numba.prange`` over designs).
        helpers: every function it calls, callees before callers.
        hot: those the fast tier inlines at numba's IR level (the rest stay calls).
        signature: the entry's argument types.
        sources: the modules whose source the compiled code comes from (the cache's key).
        warm: ``module:function`` a background process calls to compile the fast tier.
    """

    entry: Callable
    helpers: Sequence[Callable]
    hot: Sequence[Callable]
    signature: Callable[[], tuple]
    sources: Sequence[types.ModuleType]
    warm: str


def tier_choice() -> str:
    """The tier ``VIF_MUJOCO_KERNEL`` asks for (``auto`` if unset).

    Raises:
        ParamError: for a value other than ``auto``, ``quick`` or ``fast``.
    """
    return check_choice(TIER_ENV, os.environ.get(TIER_ENV, "auto") or "auto", TIER_CHOICES)


def cache_dir(spec: KernelSpec) -> Path | None:
    """Where the kernel is cached, or None if no folder there can be written.

    ``$VIF_MUJOCO_CACHE``, else ``$XDG_CACHE_HOME/vif-mujoco`` (``~/.cache/vif-mujoco``), in
    a subfolder named for a hash of the sources the kernel is compiled from and of numba's
    version, so that a changed model never loads a stale kernel.
    """
    base = os.environ.get(CACHE_ENV) or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
        "vif-mujoco")
    digest = hashlib.sha256(numba.__version__.encode())
    for mod in spec.sources:
        digest.update(Path(mod.__file__).read_bytes())
    folder = Path(base) / f"numba-{digest.hexdigest()[:16]}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder):
            pass
    except OSError:
        return None
    return folder


def _marker(folder: Path, tier: str) -> Path:
    return folder / f"{tier}.ready"


def cached(spec: KernelSpec, tier: str) -> bool:
    """Whether ``tier`` has been compiled into the cache (a process loads it in under 1 s)."""
    folder = cache_dir(spec)
    return folder is not None and _marker(folder, tier).exists()


def ready_compiler() -> None:
    """Set numba's compiler up (its typing and target contexts) for this process.

    What loading or compiling a kernel does first, about 0.2 s; the workers' forkserver does
    it once for all of them (:mod:`vif_mujoco.runs.preload`). It starts no thread (numba's
    threads start with a parallel kernel's load), so a process forked afterwards is safe.
    """
    from numba.core.registry import cpu_target

    cpu_target.target_context.refresh()
    cpu_target.typing_context.refresh()


def status(spec: KernelSpec) -> tuple[str, float, Path | None]:
    """What the next process's first compiled run does: ``(action, seconds, cache folder)``.

    ``action`` is ``"load"`` (a tier is cached) or ``"compile"`` (the tier it will compile,
    about ``seconds`` long); the command line announces a compile with it.
    """
    folder = cache_dir(spec)
    choice = tier_choice()
    wanted = ("fast",) if choice == "fast" else ("quick",) if choice == "quick" else TIERS
    if folder is not None and any(_marker(folder, t).exists() for t in wanted):
        return "load", 0.0, folder
    tier = "fast" if choice == "fast" else "quick"
    return "compile", float(COMPILE_S[tier]), folder


@contextlib.contextmanager
def _lock(folder: Path | None, name: str, blocking: bool = True):
    """Hold lock ``name`` of the cache folder (yields False if not blocking and it is taken)."""
    if folder is None or fcntl is None:
        yield True
        return
    with open(folder / f"{name}.lock", "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


#: The tier each kernel's helpers are registered for in this process, by entry function
#: (numba's registry of jitable functions is global: one tier a process).
_REGISTERED: dict[Callable, str] = {}


def _register(spec: KernelSpec, tier: str) -> None:
    done = _REGISTERED.get(spec.entry)
    if done == tier:
        return
    if done is not None:
        raise RuntimeError(f"the kernel's helpers are registered for the {done} tier; this "
                           f"process cannot compile the {tier} tier")
    hot = set(spec.hot) if tier == "fast" else set()
    for fn in spec.helpers:
        if fn in hot:
            register_jitable(inline="always")(fn)
        else:
            register_jitable(error_model="numpy")(fn)
    _REGISTERED[spec.entry] = tier


def _entry(spec: KernelSpec, tier: str) -> Callable:
    """The tier's own copy of the entry function (its own name: its own cache entry)."""
    fn = spec.entry
    name = f"{fn.__name__}_{tier}"
    copy = types.FunctionType(fn.__code__, fn.__globals__, name, fn.__defaults__,
                              fn.__closure__)
    copy.__qualname__ = name
    copy.__module__ = fn.__module__
    return copy


def _dispatcher(spec: KernelSpec, tier: str, folder: Path | None):
    # The quick tier is serial: numba's parallel pipeline costs it about 2 s of its compile,
    # and the studies run it in worker processes of one thread each anyway.
    return numba.njit(_entry(spec, tier), parallel=tier == "fast", cache=folder is not None,
                      nogil=True, error_model="numpy")


def _discard(folder: Path, tier: str, name: str) -> None:
    """Remove the tier's cache files and marker (a damaged cache)."""
    for path in folder.rglob(f"*{name}_{tier}-*"):
        with contextlib.suppress(OSError):
            path.unlink()
    with contextlib.suppress(OSError):
        _marker(folder, tier).unlink()


def _mark(folder: Path, tier: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{tier}.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(numba.__version__ + "\n")
    os.replace(tmp, _marker(folder, tier))


def _load(kernel, sig: tuple) -> str:
    """Load the dispatcher's cached machine code for ``sig``: ``hit``, ``miss`` or ``damaged``.

    What ``Dispatcher.compile`` does first, apart so that a cache that fails to load is told
    from a compile that fails (numba raises the unpickling error of a damaged file as it is).
    """
    try:
        cres = kernel._cache.load_overload(sig, kernel.targetctx)
    except Exception:  # noqa: BLE001 - any error reading or unpickling the cache's files
        return "damaged"
    if cres is None:
        return "miss"
    kernel.targetctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
    kernel.add_overload(cres)
    return "hit"


def compile_tier(spec: KernelSpec, tier: str, folder: Path | None):
    """The tier's kernel, loaded from the cache or compiled (and cached), under its lock.

    A cache entry that fails to load is removed, with one warning on stderr, and the tier
    compiled again.
    """
    _register(spec, tier)
    if folder is not None:
        numba.config.CACHE_DIR = str(folder)
    sig = tuple(spec.signature())
    with _lock(folder, f"compile-{tier}"), warnings.catch_warnings():
        # Numba's internal "pedantic check" on the inlined code, at compile time only; the
        # kernel's results are checked against MuJoCo's in the tests and every sweep.
        warnings.simplefilter("ignore", numba.core.errors.NumbaIRAssumptionWarning)
        kernel = _dispatcher(spec, tier, folder)
        loaded = _load(kernel, sig) if folder is not None else "miss"
        if loaded == "damaged":
            _warn_damaged(folder, "compiling the kernel again")
            _discard(folder, tier, spec.entry.__name__)
            kernel = _dispatcher(spec, tier, folder)
        if loaded != "hit":
            kernel.compile(sig)
        if folder is not None:
            _mark(folder, tier)
    return kernel


def _warn_damaged(folder: Path, then: str) -> None:
    print(f"vif-mujoco: warning: the compiled kernel's cache in {folder} could not be loaded "
          f"(a damaged file); removed it, {then}", file=sys.stderr, flush=True)


def load_cached(spec: KernelSpec, tier: str, folder: Path):
    """The tier's kernel if its cache loads, else None; never compiles.

    A damaged entry is removed, with one warning. A process may run machine code another
    process compiled whatever tier it registered its helpers for, but must not compile a tier
    unless registered for it.
    """
    numba.config.CACHE_DIR = str(folder)
    kernel = _dispatcher(spec, tier, folder)
    with _lock(folder, f"compile-{tier}"):
        loaded = _load(kernel, tuple(spec.signature()))
        if loaded == "damaged":
            _warn_damaged(folder, f"using the {TIERS[0]} kernel meanwhile")
            _discard(folder, tier, spec.entry.__name__)
    if loaded != "hit":
        return None
    kernel.disable_compile()
    return kernel


def start_background(spec: KernelSpec, folder: Path) -> None:
    """Compile the fast tier into the cache in a background process, if none is at it."""
    with _lock(folder, "warm", blocking=False) as free:
        if not free or _marker(folder, "fast").exists():
            return
    module, function = spec.warm.split(":")
    code = f"import {module} as m; m.{function}()"
    # The child imports what this process imports: the same path, the same cache folder.
    path = os.pathsep.join(p for p in sys.path if p)
    env = {**os.environ, CACHE_ENV: str(folder.parent), TIER_ENV: "fast", "PYTHONPATH": path}
    with contextlib.suppress(OSError):
        subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True,
                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, cwd=folder)


def warm(spec: KernelSpec) -> None:
    """The background process: compile the fast tier into the cache (one at a time)."""
    with contextlib.suppress(OSError, AttributeError):
        os.nice(10)
    folder = cache_dir(spec)
    if folder is None:
        return
    with _lock(folder, "warm", blocking=False) as free:
        if free and not _marker(folder, "fast").exists():
            compile_tier(spec, "fast", folder)


class Kernel:
    """The process's kernel: the best tier there is, switching to the fast one when it appears.

    Call :meth:`get` before each batch.
    """

    def __init__(self, spec: KernelSpec):
        self.spec = spec
        self._kernel = None
        self._tier: str | None = None
        self._folder: Path | None = None

    @property
    def tier(self) -> str | None:
        """The tier in use (None before the first :meth:`get`)."""
        return self._tier

    def get(self):
        """The kernel to run now.

        Raises:
            KernelError: if it can be neither loaded nor compiled (a failure of this
                machine's set-up, never a run's: the caller stops rather than record it).
            ParamError: for a bad ``VIF_MUJOCO_KERNEL``.
        """
        if self._kernel is None:
            try:
                self._start()
            except (ParamError, KernelError):
                raise
            except Exception as exc:  # noqa: BLE001 - numba's, LLVM's or the cache's failure
                why = traceback.format_exception_only(type(exc), exc)[-1].strip()
                raise KernelError(f"the compiled backend's kernel could not be built here "
                                  f"({shorten(why)}); use another backend, or see "
                                  f"{CACHE_ENV} and {TIER_ENV}") from exc
        elif (self._tier == "quick" and self._folder is not None and tier_choice() == "auto"
              and _marker(self._folder, "fast").exists()):
            fast = None
            with contextlib.suppress(OSError):  # keep the quick tier if the cache fails now
                fast = load_cached(self.spec, "fast", self._folder)
            if fast is not None:
                self._kernel, self._tier = fast, "fast"
        return self._kernel

    def _start(self) -> None:
        choice = tier_choice()
        folder = self._folder = cache_dir(self.spec)
        if choice == "auto" and folder is not None and _marker(folder, "fast").exists():
            fast = load_cached(self.spec, "fast", folder)
            if fast is not None:
                self._kernel, self._tier = fast, "fast"
                return
        tier = "fast" if choice == "fast" else "quick"
        try:
            kernel = compile_tier(self.spec, tier, folder)
        except OSError as exc:  # the cache folder itself (its lock, a file in the way)
            if folder is None:
                raise
            print(f"vif-mujoco: warning: the compiled kernel's cache in {folder} cannot be "
                  f"used ({exc.strerror or exc}); compiling the kernel in memory",
                  file=sys.stderr, flush=True)
            folder = self._folder = None
            kernel = compile_tier(self.spec, tier, None)
        self._kernel, self._tier = kernel, tier
        if tier == "quick" and choice == "auto" and folder is not None:
            start_background(self.spec, folder)
