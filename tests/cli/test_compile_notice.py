"""Every command that compiles the compiled backend's kernel says so, once, when it starts
(issue 20): one line on stderr naming the compile, about how long, and where the cache goes.

The first test compiles the real kernel's quick tier into an empty private cache
(``VIF_MUJOCO_CACHE``), as a user's first run does, then runs again on the warm cache; the
second runs each command in-process with the kernel's status set to "compile" (the kernel
itself then comes from this user's cache as usual).
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from vif_mujoco.backends import compiled, kernel
from vif_mujoco.cli import main

#: A compile of the quick tier is about 8 s on a quiet machine; a loaded one takes minutes.
PATIENCE_S = 600
SHORT = ["--set", "sim.duration=0.3"]
NOTICE = "compiling the compiled backend's kernel once"


def _notices(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if NOTICE in ln]


def test_an_empty_cache_announces_the_compile_once_and_a_warm_one_does_not(tmp_path):
    cache = tmp_path / "cache"
    env = {**os.environ, kernel.CACHE_ENV: str(cache), kernel.TIER_ENV: "quick"}

    def simulate(out):
        return subprocess.run([sys.executable, "-m", "vif_mujoco", "simulate", "--backend",
                               "compiled", "--out", out, *SHORT], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=PATIENCE_S, check=False)

    first = simulate("a")
    assert first.returncode == 0, first.stderr
    lines = _notices(first.stderr)
    assert len(lines) == 1, first.stderr
    # How long, and where the cache goes (the private folder, not the user's).
    assert f"about {kernel.COMPILE_S['quick']} s" in lines[0] and str(cache) in lines[0]
    again = simulate("b")
    assert again.returncode == 0, again.stderr
    assert _notices(again.stderr) == [], again.stderr


class _StoppedError(Exception):
    """Raised by a stubbed study in place of its runs: the notice comes before them."""


def _stub(*_a, **_k):
    raise _StoppedError


COMMANDS = {
    "simulate": ["simulate", "--backend", "compiled", *SHORT],
    "fig9": ["fig9", "--backend", "compiled", "--no-video", "--no-figures", *SHORT],
    "figures": ["figures", "--backend", "compiled", "--only", "fig10", "--count", "2",
                "--workers", "1", "--no-progress", *SHORT],
    "sweep": ["sweep", "--param", "springs.k_s=50000:62000:2", "--verify", "0", "--workers",
              "1", "--no-progress", *SHORT],
    "explore": ["explore", "--lift-off", "0", "--full-out", "1.15", "--material", "steel",
                "--verify", "0", "--workers", "1", "--no-progress"],
    "report": ["report", "--quick", "--verify", "0", "--workers", "1", "--no-progress"],
    "calibrate": ["calibrate", "--engine", "genset-c220", "--scenario", "full-load",
                  "--free", "governor.Kp=0.2:2", "--target", "frequency_dip_pct=20"],
    "optimize": ["optimize", "--verify", "0", "--workers", "1", "--no-progress"],
}


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_that_compiles_announces_it_once(tmp_path, capsys, monkeypatch, command):
    monkeypatch.setattr(compiled, "kernel_status", lambda: ("compile", 7.0, tmp_path / "k"))
    if command == "report":  # the report's runs are minutes: stopped after the notice
        monkeypatch.setattr("vif_mujoco.studies.report.make_report", _stub)
    if command == "calibrate":
        monkeypatch.setattr("vif_mujoco.studies.calibrate.calibrate", _stub)
    if command == "optimize":  # its search is minutes: stopped after the notice
        monkeypatch.setattr("vif_mujoco.studies.optimize.study.optimize", _stub)
    try:
        status = main([*COMMANDS[command], "--out", str(tmp_path / "out")])
    except _StoppedError:
        status = 0
    err = capsys.readouterr().err
    assert status == 0, err
    lines = _notices(err)
    assert len(lines) == 1 and str(tmp_path / "k") in lines[0], err


@pytest.mark.parametrize("argv", [["simulate", "--backend", "mujoco", *SHORT],
                                  ["figures", "--backend", "compiled", "--only", "campbell"]])
def test_a_command_that_compiles_nothing_announces_nothing(tmp_path, capsys, monkeypatch, argv):
    monkeypatch.setattr(compiled, "kernel_status", lambda: ("compile", 7.0, tmp_path / "k"))
    assert main([*argv, "--out", str(tmp_path / "out")]) == 0
    assert _notices(capsys.readouterr().err) == []
