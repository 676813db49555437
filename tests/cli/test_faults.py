"""Faults, as a user meets them: Ctrl-C, SIGTERM and a killed worker, on real subprocesses.

Each test starts ``python -m vif_mujoco`` in its own session (so the signal of "Ctrl-C", sent
to the process group, reaches only it), in a temporary directory, waits until some runs are
on disk (the journal), then signals. A process of the run is any process of that session,
found in /proc (workers, forkserver and resource tracker included); zombies are dead.
"""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vif_mujoco import cli
from vif_mujoco.studies import sweep

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(),
                                reason="needs Linux /proc to find the run's processes")

# Eight MuJoCo runs of 6 s (one at a time, so that each finishes on its own) on two workers:
# each takes about a tenth of a second, so there is time to signal between the first row and
# the last, and the whole sweep stays short.
GRID = ["--param", "springs.k_s=50000:62000:4", "--backend", "mujoco", "--set",
        "sim.duration=6", "--no-progress"]
N_RUNS = 8
SAMPLES = 601  # 6 s recorded every 10 ms
#: How long a test waits for runs to appear or processes to end before failing [s].
PATIENCE_S = 60.0
#: CPU time [s] after which a command is past its imports (about 0.5 s) and simulating.
SIMULATING_CPU_S = 1.5
#: SIGTERM must end every process of the run within this [s] (the pool gives each worker 1 s
#: before SIGKILL; the rest is the interpreter exiting).
STOP_WITHIN_S = 5.0


def _session(sid: int) -> dict[int, tuple[int, str]]:
    """Live processes of session ``sid``: pid -> (parent pid, command line)."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = Path(f"/proc/{d}/stat").read_text()
            cmd = Path(f"/proc/{d}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:
            continue
        state, ppid, _, session = stat[stat.rindex(")") + 2:].split()[:4]
        if int(session) == sid and state != "Z":
            out[int(d)] = (int(ppid), cmd)
    return out


def _start(cwd: Path, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "vif_mujoco", *args], cwd=cwd,
                            start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _rows_on_disk(out: Path) -> int:
    journal = out / sweep.JOURNAL
    return max(0, len(journal.read_text().splitlines()) - 1) if journal.exists() else 0


def _wait_for_rows(proc: subprocess.Popen, out: Path, n: int, journal: str = sweep.JOURNAL):
    deadline = time.monotonic() + PATIENCE_S
    path = out / journal
    while time.monotonic() < deadline:
        if path.exists() and len(path.read_text().splitlines()) - 1 >= n:
            return
        if proc.poll() is not None:
            pytest.fail(f"finished before {n} runs were on disk: {proc.communicate()}")
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"fewer than {n} runs on disk after {PATIENCE_S} s")


def _wait_for_cpu(proc: subprocess.Popen, seconds: float) -> None:
    """Wait until ``proc`` has used ``seconds`` of CPU time (its own, not its children's)."""
    tick = os.sysconf("SC_CLK_TCK")
    deadline = time.monotonic() + PATIENCE_S
    while time.monotonic() < deadline and proc.poll() is None:
        fields = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
        if (int(fields[11]) + int(fields[12])) / tick >= seconds:
            return
        time.sleep(0.05)
    pytest.fail(f"the process did not use {seconds} s of CPU: {proc.communicate()}")


def _workers(sid: int) -> list[int]:
    """The pool's workers: children of the forkserver (itself a child of the main process)."""
    procs = _session(sid)
    servers = [p for p, (ppid, cmd) in procs.items() if ppid == sid and "forkserver" in cmd]
    return [p for p, (ppid, _) in procs.items() if ppid in servers]


def _forkservers(sid: int) -> list[int]:
    """The live forkservers of session ``sid``."""
    return [p for p, (_, cmd) in _session(sid).items() if "forkserver" in cmd]


def _wait_until_gone(sid: int) -> None:
    """Wait until no process of session ``sid`` is left (at most :data:`STOP_WITHIN_S`)."""
    deadline = time.monotonic() + STOP_WITHIN_S
    while _session(sid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _session(sid), _session(sid)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> bytes:
    """sweep.csv of the grid run without any fault (in this process, one worker)."""
    out = tmp_path_factory.mktemp("reference") / "sweep"
    assert cli.main(["sweep", *GRID, "--workers", "1", "--out", str(out)]) == 0
    return (out / "sweep.csv").read_bytes()


def test_ctrl_c_keeps_finished_runs_and_resume_gives_the_uninterrupted_csv(tmp_path,
                                                                           reference):
    out = tmp_path / "sweep"
    args = ["sweep", *GRID, "--workers", "2", "--timeseries", "--out", str(out)]
    proc = _start(tmp_path, *args)
    _wait_for_rows(proc, out, 2)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole process group
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and "--resume" in err, err
    # What finished is in sweep.csv, readable, and no file is half-written under its name.
    kept = sweep.read_csv(out / "sweep.csv")
    assert 2 <= len(kept) < N_RUNS and {r["status"] for r in kept} == {"ok"}
    series = sorted((out / "timeseries").glob("*.csv"))
    assert len(series) >= len(kept)
    for f in series:
        with open(f, newline="") as fh:
            assert len(list(csv.reader(fh))) == 1 + SAMPLES
    assert not [p.name for p in out.rglob(".*")]  # no temporary file left
    # Resuming runs only the missing runs and gives the uninterrupted sweep's table.
    done = subprocess.run([sys.executable, "-m", "vif_mujoco", *args, "--resume"], cwd=tmp_path,
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert f"{N_RUNS - len(kept)} in" in done.stdout and f"({len(kept)} done before)" in \
        done.stdout
    assert (out / "sweep.csv").read_bytes() == reference
    assert len(list((out / "timeseries").glob("*.csv"))) == N_RUNS


def test_sigint_to_the_main_process_alone_stops_at_once(tmp_path):
    out = tmp_path / "sweep"
    proc = _start(tmp_path, "sweep", *GRID, "--workers", "2", "--out", str(out))
    _wait_for_rows(proc, out, 1)
    os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 130, err
    assert _rows_on_disk(out) < N_RUNS  # it did not run the rest of the grid first
    assert len(sweep.read_csv(out / "sweep.csv")) == _rows_on_disk(out)


def test_sigterm_leaves_no_process_of_the_run_alive(tmp_path):
    out = tmp_path / "sweep"
    proc = _start(tmp_path, "sweep", *GRID, "--workers", "2", "--out", str(out))
    _wait_for_rows(proc, out, 1)
    with open(out / "sweep.csv", newline="") as f:  # readable while the sweep runs
        assert next(csv.reader(f))[:3] == ["index", "engine", "flywheel"]
    children = set(_session(proc.pid)) - {proc.pid}
    assert len(_workers(proc.pid)) == 2 and len(children) >= 3  # + forkserver, tracker
    os.kill(proc.pid, signal.SIGTERM)  # to the main process only, as a supervisor does
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 143, err
    assert "SIGTERM" in err and "Traceback" not in err
    _wait_until_gone(proc.pid)


def test_a_killed_worker_costs_only_its_runs_which_are_run_again(tmp_path, reference):
    out = tmp_path / "sweep"
    proc = _start(tmp_path, "sweep", *GRID, "--workers", "2", "--out", str(out))
    _wait_for_rows(proc, out, 1)
    victim = _workers(proc.pid)[0]
    os.kill(victim, signal.SIGKILL)
    stdout, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 0, err
    assert f"worker process {victim} died (killed by SIGKILL)" in err
    assert f"{N_RUNS} ok" in stdout
    assert (out / "sweep.csv").read_bytes() == reference


@pytest.mark.parametrize("bad", [["--param", "springs.nope=1:2:2"], ["--nope"]],
                         ids=["a parameter", "an option"])
def test_bad_input_leaves_no_process_behind_though_the_forkserver_started_early(tmp_path, bad):
    # A study on the default pool starts its forkserver before reading its arguments: one it
    # then refuses (exit 2) must end it too, not leave it to finish its imports.
    from vif_mujoco.runs.parallel import default_workers

    if default_workers() <= 1:
        pytest.skip("one core: no pool, no early start")
    proc = _start(tmp_path, "sweep", *bad, "--out", "s")
    proc.wait(timeout=PATIENCE_S)
    left = _forkservers(proc.pid)  # at once: a forkserver left to itself is still importing
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 2 and "nope" in err, err
    assert left == []
    _wait_until_gone(proc.pid)  # the resource tracker exits by itself, when it sees EOF


def test_sigterm_before_the_pool_leaves_no_forkserver_importing(tmp_path):
    # Stopped while the command still imports (the forkserver started early, no pool yet):
    # the forkserver ends with the command, not after its own imports.
    from vif_mujoco.runs.parallel import default_workers

    if default_workers() <= 1:
        pytest.skip("one core: no pool, no early start")
    proc = _start(tmp_path, "sweep", *GRID, "--out", "s")
    # Past the early start, not a CPU time: without bytecode caches (a fresh venv under
    # PYTHONDONTWRITEBYTECODE) Python's own start can take longer than the command's imports.
    deadline = time.monotonic() + PATIENCE_S
    while not _forkservers(proc.pid) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    assert _forkservers(proc.pid), "no forkserver started early"
    os.kill(proc.pid, signal.SIGTERM)
    proc.wait(timeout=PATIENCE_S)
    left = _forkservers(proc.pid)
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 143 and "SIGTERM" in err, err
    assert left == []
    _wait_until_gone(proc.pid)


def test_ctrl_c_during_simulate_writes_nothing(tmp_path):
    out = tmp_path / "run"
    proc = _start(tmp_path, "simulate", "--backend", "ode", "--set", "sim.duration=60",
                  "--out", str(out))
    _wait_for_cpu(proc, SIMULATING_CPU_S)  # past the imports, into the simulation
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 130
    assert err.strip() == "vif-mujoco: interrupted by SIGINT; no results were written"
    assert not out.exists()


def test_ctrl_c_during_a_render_reports_itself_and_leaves_no_file(tmp_path):
    # ffmpeg is in the process group too: its failure must not be what is reported.
    out = tmp_path / "v" / "x.mp4"
    proc = _start(tmp_path, "render", "--duration", "30", "--width", "160", "--height", "120",
                  "--out", str(out))
    _wait_for_cpu(proc, SIMULATING_CPU_S)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == ("vif-mujoco: interrupted by SIGINT; no results were "
                                            "written")
    assert "Traceback" not in err and not out.parent.exists()


def test_interrupted_report_resumes_to_the_uninterrupted_report(tmp_path, quick_report):
    fresh, _ = quick_report  # the same report, run without interruption
    out = tmp_path / "resumed"
    args = ["report", "--quick", "--no-progress", "--workers", "2"]
    proc = _start(tmp_path, *args, "--out", str(out))
    _wait_for_rows(proc, out, 1, journal="runs.journal.jsonl")
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 130 and "--resume" in err, err
    assert not (out / "REPORT.md").exists() and (out / "runs.csv").exists()
    assert cli.main([*args, "--resume", "--out", str(out)]) == 0
    # The plotted runs' series came back from disk bit for bit: the claims are the same.
    for name in ("runs.csv", "claims.json"):
        assert (out / name).read_bytes() == (fresh / name).read_bytes(), name


# A one-design exploration on MuJoCo (nine runs: the design and its two fixed flywheels in
# three scenarios), 3 s each so that it stays short and still runs long enough to interrupt.
EXPLORE = ["explore", "--lift-off", "0", "--full-out", "1.15", "--material", "steel",
           "--backend", "mujoco", "--set", "sim.duration=3", "--no-progress"]


def test_interrupted_exploration_resumes_to_the_uninterrupted_table(tmp_path):
    fresh = tmp_path / "fresh"
    assert cli.main([*EXPLORE, "--workers", "1", "--out", str(fresh)]) == 0
    out = tmp_path / "resumed"
    proc = _start(tmp_path, *EXPLORE, "--workers", "2", "--out", str(out))
    _wait_for_rows(proc, out, 1, journal="explore.journal.jsonl")
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=PATIENCE_S)
    assert proc.returncode == 130 and "--resume" in err, err
    assert "Traceback" not in err and not (out / "design.csv").exists()
    assert cli.main([*EXPLORE, "--workers", "2", "--resume", "--out", str(out)]) == 0
    for name in ("design.csv", "baselines.csv"):
        assert (out / name).read_bytes() == (fresh / name).read_bytes(), name
