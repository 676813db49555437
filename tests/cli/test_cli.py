"""The command line: simulate writes its files; bad input exits 2 with one message."""

import json
import subprocess
import sys

import pytest

from vif_mujoco.backends.results import CSV_COLUMNS
from vif_mujoco.cli import main

SHORT = ["--set", "sim.duration=0.2", "--set", "governor.sample_period=0.001"]
# A tiny engine with a huge speed feedback: it runs away within a second.
RUNAWAY = ["--set", "engine.J_DE=0.001", "--set", "engine.c=1000",
           "--set", "sim.duration=1", "--set", "governor.sample_period=0.001"]


def test_simulate_writes_csv_and_summary(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["simulate", "--backend", "ode", "--flywheel", "vif", "--out", str(out), *SHORT]
    assert main(argv) == 0
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header == ",".join(CSV_COLUMNS)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["phases"][0]["T_load_Nm"] == 0.0
    assert set(summary) >= {"phases", "J_vif_kgm2_range", "r1_m_range", "F_spring_N_range"}
    assert "rad/s" in capsys.readouterr().out


def test_config_file_then_set_override(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("[springs]\nk_s = 50000\n[sim]\nduration = 0.1\n")
    out = tmp_path / "run"
    rc = main(["simulate", "--backend", "ode", "--out", str(out), "--config", str(cfg),
               "--set", "governor.sample_period=0.001", "--set", "springs.k_s=52000"])
    assert rc == 0
    lines = (out / "timeseries.csv").read_text().splitlines()
    assert float(lines[-1].split(",")[0]) == pytest.approx(0.1)


BAD = [
    (["--set", "springs.stiffness=1"], "springs.stiffness"),
    (["--set", "spring.k_s=1"], "spring"),
    (["--set", "springs.k_s=stiff"], "springs.k_s"),
    (["--set", "throttle.m_tvs=-0.5"], "throttle.m_tvs"),
    (["--set", "springs.k_s=0"], "springs.k_s"),
    (["--set", "flywheel.l_s=0"], "flywheel.l_s"),
    (["--set", "flywheel.r_iro=0.17"], "r_min"),
    (["--set", "springs.k_s=nan"], "springs.k_s"),
    (["--set", "engine.J_DE=inf"], "engine.J_DE"),
    (["--set", "load.times=[0, 5, 3]", "--set", "load.torques=[0, 1, 2]"], "load.times[2]"),
    (["--config", "does-not-exist.toml"], "does-not-exist.toml"),
    (["--set", "k_s=1"], "k_s"),
]


@pytest.mark.parametrize(("args", "field"), BAD)
def test_bad_input_exits_2_naming_the_field(tmp_path, capsys, args, field):
    out = tmp_path / "never"
    rc = main(["simulate", "--backend", "ode", "--out", str(out)] + args)
    err = capsys.readouterr().err
    assert rc == 2
    assert field in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_bad_config_file_contents(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[load]\ntimes = [0, 2, 1]\ntorques = [0, 1, 2]\n")
    assert main(["simulate", "--backend", "ode", "--out", str(tmp_path / "o"),
                 "--config", str(cfg)]) == 2
    assert "load.times[2]" in capsys.readouterr().err


def test_module_entry_point_exits_2_without_traceback(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "vif_mujoco", "simulate", "--backend", "ode",
         "--out", str(tmp_path / "o"), "--set", "friction.C_F=-1"],
        capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert "friction.C_F" in proc.stderr and "Traceback" not in proc.stderr


def test_every_option_of_every_command_has_help():
    from vif_mujoco.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert {"simulate", "fig9", "render", "figures", "sweep", "report"} <= set(sub.choices)
    for name, sp in sub.choices.items():
        undocumented = [a.dest for a in sp._actions
                        if a.option_strings and a.dest != "help" and not a.help]
        assert not undocumented, (name, undocumented)


def test_a_command_parses_as_in_the_full_parser_and_the_help_lists_every_command():
    from vif_mujoco.cli import COMMANDS, build_parser

    argv = ["sweep", "--param", "springs.k_s=40000:80000:3", "--out", "x", "--workers", "1"]
    assert vars(build_parser("sweep").parse_args(argv)) == vars(build_parser().parse_args(argv))
    sub = next(a for a in build_parser("sweep")._actions if a.dest == "command")
    assert set(sub.choices) == set(COMMANDS)
    full = next(a for a in build_parser()._actions if a.dest == "command")
    assert ([c.help for c in sub._choices_actions] == [c.help for c in full._choices_actions])


def test_the_commands_that_start_their_workers_early_are_those_on_a_process_pool():
    from vif_mujoco.cli import POOL_COMMANDS, build_parser, starts_workers_early

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    on_a_pool = {name for name, sp in sub.choices.items()
                 if any("--executor" in a.option_strings for a in sp._actions)}
    assert set(POOL_COMMANDS) == on_a_pool
    # Where the options may choose another pool (or none), the parsed arguments decide.
    for argv in (["simulate"], ["sweep", "--workers", "1"], ["sweep", "--executor=dask"],
                 ["report", "--help"]):
        assert not starts_workers_early(argv)
    from vif_mujoco.runs.parallel import default_workers

    assert starts_workers_early(["report", "--out", "r"]) == (default_workers() > 1)


def test_the_command_line_starts_its_forkserver_before_numpy_and_mujoco():
    # The early start is early only if the command line (and the package root, whose public
    # names are imported on first use) gets there without the heavy imports.
    from vif_mujoco.runs.parallel import default_workers

    if default_workers() <= 1:
        pytest.skip("one core: no pool, no early start")
    code = ("import sys\nimport vif_mujoco.runs.parallel as P\nseen = []\n"
            "P.start_forkserver = lambda: seen.append(sorted(\n"
            "    m for m in ('numpy', 'mujoco', 'numba') if m in sys.modules))\n"
            "from vif_mujoco.cli import main\n"
            "status = main(['sweep', '--param', 'springs.nope=1:2:2', '--out', 'x'])\n"
            "from vif_mujoco import Params\nprint(status, seen[0], Params.__module__)")
    out = _printed_by(code).split()
    assert out == ["2", "[]", "vif_mujoco.model.params"]  # the first start: the early one


def test_a_command_does_not_import_the_studies_of_the_others():
    # optimize's and family's options come from their study (matplotlib, SciPy, pymoo): a
    # sweep's start must not pay for them.
    code = ("import sys\nfrom vif_mujoco.cli import build_parser\n"
            "build_parser('sweep').parse_args(['sweep', '--param', 'springs.k_s=1:2:2', "
            "'--out', 'x'])\n"
            "print(sorted(m for m in ('matplotlib', 'scipy', 'pymoo', "
            "'vif_mujoco.studies.optimize.study') if m in sys.modules))")
    assert _printed_by(code).strip() == "[]"


def _printed_by(code: str) -> str:
    """What ``code`` prints, run in a fresh interpreter (its imports are its own)."""
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout


def test_config_and_set_are_judged_together(tmp_path):
    # A 4 ms timestep from the file and a 4 ms delay from --set are valid together, though the
    # file alone (with the default 2 ms delay) would not be.
    cfg = tmp_path / "c.toml"
    cfg.write_text("[sim]\ntimestep = 0.004\nduration = 0.04\nrecord_period = 0.004\n")
    rc = main(["simulate", "--backend", "ode", "--out", str(tmp_path / "o"), "--config",
               str(cfg), "--set", "governor.delay=0.004"])
    assert rc == 0


def test_diverging_vif_run_exits_1_instead_of_writing_nonsense(tmp_path, capsys):
    # Finite but absurd (the sliders fly far past the outer ring): a diverged run all the same.
    out = tmp_path / "o"
    rc = main(["simulate", "--backend", "ode", "--flywheel", "vif", "--out", str(out),
               *RUNAWAY])
    assert rc == 1
    assert "diverged" in capsys.readouterr().err
    assert not out.exists()


def test_unstable_run_exits_1_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "o"
    rc = main(["simulate", "--backend", "ode", "--flywheel", "fif", "--out", str(out),
               *RUNAWAY])
    assert rc == 1
    assert "went unstable at t =" in capsys.readouterr().err
    assert not out.exists()


def test_unknown_engine_preset_exits_2(tmp_path, capsys):
    assert main(["simulate", "--backend", "ode", "--out", str(tmp_path / "o"),
                 "--engine", "warp-drive"]) == 2
    assert "--engine" in capsys.readouterr().err


def test_params_command_writes_a_config_that_reads_back(tmp_path):
    from vif_mujoco.model.params import load_toml
    from vif_mujoco.model.presets import preset_params

    out = tmp_path / "genset.toml"
    assert main(["params", "--engine", "genset", "--set", "springs.k_s=60000",
                 "--out", str(out)]) == 0
    assert load_toml(out) == preset_params("genset").replace(**{"springs.k_s": 60000})


# --- output paths: checked before any simulation, for every command ----------------------------

DIR_COMMANDS = {
    "simulate": ["simulate", "--backend", "ode", "--set", "sim.duration=0.1"],
    "fig9": ["fig9", "--no-video", "--backend", "ode", "--set", "sim.duration=0.1"],
    "figures": ["figures", "--only", "fig9", "--backend", "ode", "--set", "sim.duration=0.1"],
    "sweep": ["sweep", "--param", "springs.k_s=50000,60000", "--set", "sim.duration=0.1"],
    "report": ["report", "--quick"],
    "explore": ["explore", "--lift-off", "0", "--full-out", "1.15", "--material", "steel"],
    "optimize": ["optimize", "--lift-off", "0", "--full-out", "1.3", "--material", "aluminium",
                 "--pop-size", "2", "--budget", "3"],
    "family": ["family", "--presets", "genset-44kw", "--pop-size", "2", "--budget", "98"],
}
FILE_COMMANDS = {
    "params": (["params"], ".toml"),
    "render": (["render", "--duration", "0.1"], ".mp4"),
}


def _bad_paths(tmp_path, suffix):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir").mkdir()
    yield "", "empty"
    yield str(tmp_path / "afile" / f"sub{suffix}"), "is a file"
    yield f"/proc/vif-nope{suffix}", "cannot write"
    yield (str(tmp_path / "adir") if suffix else str(tmp_path / "afile")), (
        "a directory" if suffix else "not a directory")


def _refuses(tmp_path, capsys, monkeypatch, argv, words):
    from vif_mujoco.model.governor import Governor

    def no_simulation(*_a, **_k):
        raise AssertionError("a simulation started before the output path was checked")

    monkeypatch.setattr(Governor, "__init__", no_simulation)
    before = sorted(tmp_path.rglob("*"))
    try:
        status = main(argv)
    except SystemExit as exc:
        status = exc.code
    err = capsys.readouterr().err
    assert status == 2, err
    assert words in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert sorted(tmp_path.rglob("*")) == before  # nothing written


@pytest.mark.parametrize("name", sorted(DIR_COMMANDS))
def test_bad_output_directories_exit_2_before_any_simulation(tmp_path, capsys, monkeypatch,
                                                             name):
    for path, words in _bad_paths(tmp_path, ""):
        _refuses(tmp_path, capsys, monkeypatch, [*DIR_COMMANDS[name], "--out", path], words)


@pytest.mark.parametrize("name", sorted(FILE_COMMANDS))
def test_bad_output_files_exit_2_before_any_simulation(tmp_path, capsys, monkeypatch, name):
    argv, suffix = FILE_COMMANDS[name]
    for path, words in _bad_paths(tmp_path, suffix):
        _refuses(tmp_path, capsys, monkeypatch, [*argv, "--out", path], words)


def test_a_directory_where_simulate_writes_a_file_is_refused(tmp_path, capsys, monkeypatch):
    (tmp_path / "run" / "summary.json").mkdir(parents=True)
    _refuses(tmp_path, capsys, monkeypatch, [*DIR_COMMANDS["simulate"], "--out",
                                             str(tmp_path / "run")], "is a directory")


@pytest.mark.parametrize("workers", ["0", "1000"])
def test_a_bad_option_is_one_line_naming_it(workers):
    proc = subprocess.run([sys.executable, "-m", "vif_mujoco", "sweep", "--workers", workers,
                           "--out", "x"], capture_output=True, text=True, check=False)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "--workers" in proc.stderr


def test_a_failed_run_raised_as_a_plain_vif_error_is_one_line_and_exit_1(
        tmp_path, capsys, monkeypatch):
    # A failure the runner raises as a plain VifError (status "error") is still one line.
    from vif_mujoco.errors import VifError

    def broken(*_a, **_k):
        raise VifError("fig9, VIF: something broke")

    monkeypatch.setattr("vif_mujoco.studies.figures.simulate_jobs", broken)
    assert main(["figures", "--only", "fig9", "--out", str(tmp_path / "f")]) == 1
    err = capsys.readouterr().err
    assert err.strip() == "vif-mujoco: error: fig9, VIF: something broke"
