"""The compiled backend against MuJoCo (same scheme) and the adaptive reference (same equations)."""

import json

import numpy as np
import pytest
from references import SAME_RK4_LIGHT_OMEGA_RAD_S, SAME_RK4_RADIUS_M

from vif_mujoco import Params, SimulationError, VerificationError, cli, simulate
from vif_mujoco.backends import AGREE_OMEGA_RAD_S, compare, compiled
from vif_mujoco.runs import verify
from vif_mujoco.runs.runner import Job
from vif_mujoco.studies import sweep

# The compiled kernel and MuJoCo integrate the same equations with the same RK4 step and the
# same control sequence (references.SAME_RK4_*): measured at most 1.3e-6 rad/s (genset-light)
# and 7.5e-9 m.

# The presets of tests/references.py, whose MuJoCo and ode runs the MuJoCo backend's tests
# share (each run once per session).
NAMES = ("paper", "genset", "genset-light", "both_stops")
CASES = [(name, fw) for name in NAMES for fw in ("vif", "fif")]


@pytest.fixture(scope="module")
def compiled_runs(reference_runs):
    """Every preset and flywheel in one compiled batch per flywheel."""
    out = {}
    params = [reference_runs.params[name] for name in NAMES]
    for fw in ("vif", "fif"):
        for name, res in zip(NAMES, compiled.run_compiled(params, flywheel=fw), strict=True):
            out[name, fw] = res
    return out


@pytest.mark.parametrize(("name", "flywheel"), CASES)
def test_compiled_matches_mujoco_sample_for_sample(compiled_runs, reference_runs, name,
                                                    flywheel):
    d = compare(compiled_runs[name, flywheel], reference_runs.result(name, flywheel, "mujoco"))
    assert d.within(SAME_RK4_LIGHT_OMEGA_RAD_S, SAME_RK4_RADIUS_M)


@pytest.mark.parametrize(("name", "flywheel"), CASES)
def test_compiled_matches_the_adaptive_reference_on_every_preset(compiled_runs, reference_runs,
                                                                 name, flywheel):
    # The two analytic backends share one right-hand side: they may differ only by RK4's
    # truncation error at the fixed step, bounded by the cross-check tolerances.
    assert compare(compiled_runs[name, flywheel],
                   reference_runs.result(name, flywheel, "ode")).within()


def test_compiled_records_the_same_columns_and_inputs_as_mujoco(compiled_runs, reference_runs):
    c, m = compiled_runs["both_stops", "vif"], reference_runs.result("both_stops", "vif", "mujoco")
    np.testing.assert_array_equal(c.T_load_Nm, m.T_load_Nm)
    np.testing.assert_allclose(c.T_de_Nm, m.T_de_Nm, atol=1e-3)
    assert c.backend == "compiled" and c.columns().keys() == m.columns().keys()


def test_a_diverging_design_fails_alone_in_its_batch(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    ok = Params().replace(**{"sim.duration": 3.5})
    bad = ok.replace(**{"engine.J_DE": 1e-3, "engine.c": 1e3})
    together = compiled.run_compiled([ok, bad, ok.replace(**{"springs.k_s": 50000.0})],
                                     flywheel="vif")
    assert isinstance(together[1], SimulationError)
    assert "compiled simulation" in str(together[1])
    alone = [compiled.simulate_compiled(ok), compiled.simulate_compiled(
        ok.replace(**{"springs.k_s": 50000.0}))]
    for a, b in zip([together[0], together[2]], alone, strict=True):
        np.testing.assert_array_equal(a.omega_rad_s, b.omega_rad_s)
        np.testing.assert_array_equal(a.r1_m, b.r1_m)


def test_results_do_not_depend_on_the_thread_count():
    ps = [Params().replace(**{"sim.duration": 3.5, "springs.k_s": k})
          for k in (45000.0, 55000.0, 65000.0)]
    one = compiled.run_compiled(ps, flywheel="vif", threads=1)
    two = compiled.run_compiled(ps, flywheel="vif", threads=2)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a.omega_rad_s, b.omega_rad_s)


def test_simulate_dispatches_to_the_compiled_backend():
    res = simulate(Params().replace(**{"sim.duration": 1.0}), flywheel="fif", backend="compiled")
    assert res.backend == "compiled" and res.time_s[-1] == 1.0


SWEEP = ["sweep", "--param", "springs.k_s=50000,62000", "--flywheel", "vif,fif",
         "--set", "sim.duration=3.5", "--no-progress", "--workers", "1"]


def test_a_compiled_sweep_verifies_itself_against_mujoco(tmp_path):
    assert cli.main([*SWEEP, "--out", str(tmp_path)]) == 0
    v = json.loads((tmp_path / "verify.json").read_text())
    assert v["passed"] and len(v["designs"]) >= 2
    assert v["omega_max_diff_rad_s"] < SAME_RK4_LIGHT_OMEGA_RAD_S
    rows = sweep.read_csv(tmp_path / "sweep.csv")
    assert {r["status"] for r in rows} == {"ok"} and len(rows) == 4


def test_verification_fails_the_sweep_when_the_compiled_results_are_wrong(
        tmp_path, monkeypatch, capsys):
    real = compiled.run_compiled

    def off_by_a_little(params, *, flywheel="vif", threads=None):
        out = real(params, flywheel=flywheel, threads=threads)
        for r in out:
            r.omega_rad_s = r.omega_rad_s + 2 * AGREE_OMEGA_RAD_S  # a wrong kernel
        return out

    monkeypatch.setattr(compiled, "run_compiled", off_by_a_little)
    assert cli.main([*SWEEP, "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "disagrees with MuJoCo" in err
    assert (tmp_path / "sweep.csv").exists() and (tmp_path / "verify.json").exists()
    job = Job.of(0, Params().replace(**{"sim.duration": 1.0}), "fif", name="the wrong one")
    with pytest.raises(VerificationError, match="the wrong one"):
        verify.raise_if_failed(verify.verify([(job, "spread")], workers=1))


def test_verify_zero_warns_and_bad_counts_exit_2(tmp_path, capsys):
    assert cli.main([*SWEEP, "--out", str(tmp_path / "a"), "--verify", "0"]) == 0
    assert "not checked against MuJoCo" in capsys.readouterr().err
    assert not (tmp_path / "a" / "verify.json").exists()
    with pytest.raises(SystemExit) as exc:
        cli.main([*SWEEP, "--out", str(tmp_path / "b"), "--verify", "-1"])
    assert exc.value.code == 2
    assert "--verify" in capsys.readouterr().err


def _same(a, b) -> bool:
    return all(np.array_equal(getattr(a, c), getattr(b, c))
               for c in ("time_s", "omega_rad_s", "r1_m", "r2_m", "x_tvs_m", "T_de_Nm"))


def test_a_design_repeated_in_a_batch_is_integrated_once_with_its_own_result():
    a, b = Params(), Params().replace(**{"springs.k_s": 70000.0})
    inputs = (np.array([[1.0, 2.0], [1.0, 2.0], [1.0, 3.0]]), np.array([5, 5, 5]))
    first, which = compiled.distinct(inputs)
    assert first.tolist() == [0, 2] and which.tolist() == [0, 0, 1]
    alone = [compiled.run_compiled([p], flywheel="vif", threads=1)[0] for p in (a, b)]
    together = compiled.run_compiled([a, b, a], flywheel="vif", threads=1)
    assert _same(together[0], alone[0]) and _same(together[1], alone[1])
    assert _same(together[2], alone[0])
    # Each run keeps its own arrays and parameters.
    assert together[2].omega_rad_s is not together[0].omega_rad_s
    assert together[1].params.springs.k_s == 70000.0


def test_a_fif_does_not_depend_on_what_only_the_sliders_read():
    # A FIF's sliders are fixed: the constants only their equations read (zeroed for the FIF's
    # kernel, so that a sweep of the springs is one FIF design) change nothing of its run, and
    # the adaptive reference, which keeps them, agrees.
    values = {"springs.k_s": 90000.0, "springs.F_pre": 50.0, "friction.R_sfrtn": 900.0,
              "stops.K_pad": 2e7, "sim.gravity": 9.81}
    short = Params().replace(**{"sim.duration": 3.5})
    base = compiled.run_compiled([short], flywheel="fif", threads=1)[0]
    for key, v in values.items():
        other = compiled.run_compiled([short.replace(**{key: v})], flywheel="fif",
                                      threads=1)[0]
        assert _same(other, base), key
    changed = short.replace(**values)
    assert compare(compiled.run_compiled([changed], flywheel="fif", threads=1)[0],
                   simulate(changed, flywheel="fif", backend="ode")).within()
