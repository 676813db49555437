"""The compiled kernel at the command level (issue 23): a damaged cache is compiled again with
one warning, and a kernel that cannot be built stops the command; it is never a run's error.

The cache tests run the real kernel's quick tier in a private cache (``VIF_MUJOCO_CACHE`` in a
temporary folder, ``VIF_MUJOCO_KERNEL=quick``: no background compile), each command a
subprocess, as a user meets it.
"""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys

import kernel_toy
import pytest

from vif_mujoco.backends import compiled, kernel
from vif_mujoco.cli import main
from vif_mujoco.runs import runner

SHORT = ["--set", "sim.duration=0.5"]
GRID = ["sweep", "--param", "springs.k_s=50000:62000:3", "--backend", "compiled",
        "--verify", "0", "--no-progress", *SHORT]
#: A compile of the quick tier is about 8 s on a quiet machine; a loaded one takes longer.
PATIENCE_S = 600


def _cli(cwd, env, *args):
    return subprocess.run([sys.executable, "-m", "vif_mujoco", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=PATIENCE_S, check=False)


def _damage(cache, how: str) -> int:
    files = [p for p in cache.rglob("*") if p.suffix in (".nbi", ".nbc")]
    for p in files:
        data = p.read_bytes()
        p.write_bytes(data[:len(data) // 3] if how == "truncated" else b"\x80not a pickle")
    return len(files)


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _seed(cache) -> None:
    """Copy this user's compiled quick tier into the private cache, if there is one (a
    compile saved); the copy is what a first run would have written."""
    folder = compiled.cache_dir()
    if folder is None or not (folder / "quick.ready").exists():
        return
    dest = cache / folder.name
    dest.mkdir(parents=True)
    for f in folder.rglob("*"):
        if f.is_file() and ("_quick-" in f.name or f.name == "quick.ready"):
            target = dest / f.relative_to(folder)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, target)


def test_a_damaged_cache_is_compiled_again_with_one_warning_on_every_command(tmp_path):
    cache = tmp_path / "cache"
    _seed(cache)
    env = {**os.environ, kernel.CACHE_ENV: str(cache), kernel.TIER_ENV: "quick"}
    first = _cli(tmp_path, env, "simulate", "--backend", "compiled", "--out", "a", *SHORT)
    assert first.returncode == 0, first.stderr
    assert "could not be loaded" not in first.stderr
    assert _damage(cache, "garbage") >= 2  # index and data
    again = _cli(tmp_path, env, "simulate", "--backend", "compiled", "--out", "b", *SHORT)
    assert again.returncode == 0, again.stderr
    warned = [ln for ln in again.stderr.splitlines() if "could not be loaded" in ln]
    assert len(warned) == 1 and "Traceback" not in again.stderr, again.stderr
    assert (tmp_path / "b" / "timeseries.csv").read_bytes() == \
        (tmp_path / "a" / "timeseries.csv").read_bytes()
    # A sweep on two workers: one compiles again, the other loads what it wrote; every row ok.
    assert _damage(cache, "truncated") >= 2
    swept = _cli(tmp_path, env, *GRID, "--workers", "2", "--out", "s")
    assert swept.returncode == 0, swept.stderr
    assert "Traceback" not in swept.stderr
    assert sum("could not be loaded" in ln for ln in swept.stderr.splitlines()) == 1
    rows = _rows(tmp_path / "s" / "sweep.csv")
    assert len(rows) == 6 and {r["status"] for r in rows} == {"ok"}


def _broken(*_a, **_k):
    raise RuntimeError("LLVM ERROR: out of memory (a test)")


def _errors(capsys) -> list[str]:
    """stderr's lines but the warning that --verify 0 checks nothing."""
    return [ln for ln in capsys.readouterr().err.strip().splitlines()
            if "--verify 0" not in ln]


@pytest.mark.parametrize("where", ["here", "workers"])
def test_a_kernel_that_cannot_be_built_stops_the_command_and_is_no_runs_error(
        tmp_path, capsys, monkeypatch, where):
    monkeypatch.setattr(compiled, "kernel_status", lambda: ("load", 0.0, None))
    if where == "here":  # this process builds the kernel (one worker, or a single run)
        fresh = kernel.Kernel(compiled.SPEC)
        monkeypatch.setattr(fresh, "_start", _broken)
        monkeypatch.setattr(compiled, "KERNEL", fresh)
        workers = "1"
        assert main(["simulate", "--backend", "compiled", "--out", str(tmp_path / "one"),
                     *SHORT]) == 1
        err = _errors(capsys)
        assert len(err) == 1 and "kernel could not be built" in err[0], err
        assert "LLVM ERROR" in err[0] and not (tmp_path / "one").exists()
    else:  # the pool's workers fail to build it
        monkeypatch.setattr(runner, "run_chunk", kernel_toy.broken_chunk)
        workers = "2"
    out = tmp_path / "sweep"
    assert main([*GRID, "--workers", workers, "--out", str(out)]) == 1
    err = _errors(capsys)
    assert len(err) == 1 and "kernel could not be built" in err[0], err
    # No row records the kernel's failure as a run's error: the table holds no run at all.
    assert _rows(out / "sweep.csv") == []
    explored = tmp_path / "explore"
    assert main(["explore", "--lift-off", "0", "--full-out", "1.15", "--material", "steel",
                 "--verify", "0", "--no-progress", "--workers", workers, "--out",
                 str(explored)]) == 1
    err = _errors(capsys)
    assert len(err) == 1 and "kernel could not be built" in err[0], err
    assert not (explored / "design.csv").exists()  # not "0 feasible"
