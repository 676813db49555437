"""The compiled backend's kernel management: tiers, the cache, its lock, a damaged cache.

On a toy kernel (tests/kernel_toy.py, two helpers, compiled in about a second), each test in
a cache folder of its own; the last test runs the real kernel's quick tier in memory.
"""

import os
import subprocess
import sys
import threading
import time

import kernel_toy
import numpy as np
import pytest

from vif_mujoco import ParamError, Params
from vif_mujoco.backends import compiled, kernel

TOY_IN = np.array([0.5, 1.0, 3.0])
TOY_OUT = 2.0 * TOY_IN + 1.0  # hot(x) = leaf(x) + 1 = 2x + 1
#: How long a background compile of the toy's fast tier may take [s] (about 1 s measured).
BACKGROUND_S = 60.0


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """A fresh cache base folder for the test; the toy's tier registration is forgotten."""
    monkeypatch.setenv(kernel.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setenv(kernel.TIER_ENV, "quick")
    monkeypatch.delitem(kernel._REGISTERED, kernel_toy.entry, raising=False)
    return tmp_path / "cache"


def _run(k):
    out = np.zeros_like(TOY_IN)
    k(TOY_IN, out)
    return out


def test_a_tier_is_compiled_once_into_the_cache_and_loaded_after(cache):
    folder = kernel.cache_dir(kernel_toy.SPEC)
    assert folder.parent == cache and kernel.status(kernel_toy.SPEC)[0] == "compile"
    first = kernel.compile_tier(kernel_toy.SPEC, "quick", folder)
    np.testing.assert_array_equal(_run(first), TOY_OUT)
    assert kernel.cached(kernel_toy.SPEC, "quick")
    assert kernel.status(kernel_toy.SPEC)[0] == "load"
    again = kernel.compile_tier(kernel_toy.SPEC, "quick", folder)
    assert sum(again._cache_misses.values()) == 0  # loaded by kernel._load, never compiled
    assert len(again.overloads) == 1
    np.testing.assert_array_equal(_run(again), TOY_OUT)


@pytest.mark.parametrize("damage", ["truncated", "garbage"])
@pytest.mark.parametrize("which", [".nbi", ".nbc"])
def test_a_damaged_cache_is_removed_and_compiled_again_with_one_warning(cache, capsys,
                                                                        damage, which):
    folder = kernel.cache_dir(kernel_toy.SPEC)
    kernel.compile_tier(kernel_toy.SPEC, "quick", folder)
    files = [p for p in folder.rglob(f"*entry_quick-*{which}")]
    assert files
    for p in files:
        data = p.read_bytes()
        p.write_bytes(data[:len(data) // 3] if damage == "truncated" else b"\x80not a pickle")
    k = kernel.compile_tier(kernel_toy.SPEC, "quick", folder)
    np.testing.assert_array_equal(_run(k), TOY_OUT)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "could not be loaded" in err[0] and str(folder) in err[0]
    # The entry was written again: the next process loads it without a word.
    kernel.compile_tier(kernel_toy.SPEC, "quick", folder)
    assert capsys.readouterr().err == ""


def test_an_unwritable_cache_compiles_in_memory_and_starts_nothing(monkeypatch):
    monkeypatch.setenv(kernel.CACHE_ENV, "/proc/no-cache-here")
    monkeypatch.setenv(kernel.TIER_ENV, "auto")
    monkeypatch.delitem(kernel._REGISTERED, kernel_toy.entry, raising=False)
    started = []
    monkeypatch.setattr(kernel, "start_background", lambda *a: started.append(a))
    k = kernel.Kernel(kernel_toy.SPEC)
    np.testing.assert_array_equal(_run(k.get()), TOY_OUT)
    assert k.tier == "quick" and not started
    assert kernel.status(kernel_toy.SPEC) == ("compile", kernel.COMPILE_S["quick"], None)


def test_the_quick_tier_starts_the_fast_one_in_the_background_and_switches_to_it(cache,
                                                                               monkeypatch):
    monkeypatch.setenv(kernel.TIER_ENV, "auto")
    k = kernel.Kernel(kernel_toy.SPEC)
    np.testing.assert_array_equal(_run(k.get()), TOY_OUT)
    assert k.tier == "quick"
    deadline = time.monotonic() + BACKGROUND_S
    while not kernel.cached(kernel_toy.SPEC, "fast") and time.monotonic() < deadline:
        time.sleep(0.2)
    assert kernel.cached(kernel_toy.SPEC, "fast"), "the background compile did not finish"
    np.testing.assert_array_equal(_run(k.get()), TOY_OUT)
    assert k.tier == "fast"
    # A new process takes the fast tier from the start.
    monkeypatch.delitem(kernel._REGISTERED, kernel_toy.entry)
    fresh = kernel.Kernel(kernel_toy.SPEC)
    np.testing.assert_array_equal(_run(fresh.get()), TOY_OUT)
    assert fresh.tier == "fast"


def test_a_process_compiles_only_the_tier_it_registered_for(cache):
    folder = kernel.cache_dir(kernel_toy.SPEC)
    kernel.compile_tier(kernel_toy.SPEC, "quick", folder)
    with pytest.raises(RuntimeError, match="registered for the quick tier"):
        kernel.compile_tier(kernel_toy.SPEC, "fast", folder)
    assert kernel.load_cached(kernel_toy.SPEC, "fast", folder) is None  # nothing cached


def test_one_process_holds_the_compile_lock_at_a_time(tmp_path):
    held, released = threading.Event(), threading.Event()

    def holder():
        with kernel._lock(tmp_path, "compile-quick"):
            held.set()
            released.wait(10)

    t = threading.Thread(target=holder)
    t.start()
    held.wait(10)
    with kernel._lock(tmp_path, "compile-quick", blocking=False) as free:
        assert not free
    released.set()
    t.join()
    with kernel._lock(tmp_path, "compile-quick", blocking=False) as free:
        assert free


def test_a_bad_tier_choice_is_a_param_error(monkeypatch):
    monkeypatch.setenv(kernel.TIER_ENV, "turbo")
    with pytest.raises(ParamError, match="VIF_MUJOCO_KERNEL='turbo'"):
        kernel.tier_choice()


def test_the_real_kernels_quick_tier_in_memory_gives_the_cached_kernels_results(tmp_path):
    # The compiled backend's own kernel, compiled in memory (no cache can be written) as the
    # quick tier, against this process's kernel (whichever tier it has): the same arithmetic.
    p = Params().replace(**{"sim.duration": 0.5})
    here = compiled.simulate_compiled(p, flywheel="vif").omega_rad_s
    env = {**os.environ, kernel.CACHE_ENV: "/proc/no-cache-here", kernel.TIER_ENV: "auto"}
    code = ("import numpy as np\n"
            "from vif_mujoco.backends import compiled\n"
            "assert compiled.cache_dir() is None\n"
            "from vif_mujoco import Params\n"
            "r = compiled.simulate_compiled(Params().replace(**{'sim.duration': 0.5}),\n"
            "                               flywheel='vif')\n"
            "assert compiled.KERNEL.tier == 'quick'\n"
            "np.save('omega.npy', r.omega_rad_s)")
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    np.testing.assert_allclose(np.load(tmp_path / "omega.npy"), here, rtol=1e-12)


def test_a_cache_folder_that_cannot_be_used_compiles_in_memory_with_one_warning(cache, capsys):
    # A file in the way of the compile lock (a folder where the lock file goes): the kernel
    # is still built, in memory, with one warning; nothing is started in the background.
    folder = kernel.cache_dir(kernel_toy.SPEC)
    (folder / "compile-quick.lock").mkdir()
    k = kernel.Kernel(kernel_toy.SPEC)
    np.testing.assert_array_equal(_run(k.get()), TOY_OUT)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot be used" in err[0] and "in memory" in err[0], err


def test_a_kernel_that_cannot_be_built_is_a_kernel_error(cache, monkeypatch):
    from vif_mujoco.errors import KernelError

    def broken(*_a):
        raise RuntimeError("LLVM ERROR: out of memory")

    monkeypatch.setattr(kernel, "compile_tier", broken)
    with pytest.raises(KernelError, match="could not be built here .*LLVM ERROR"):
        kernel.Kernel(kernel_toy.SPEC).get()
