"""The study report: writes its Markdown and figures; every claim has a number of that run."""

import json
import re

import numpy as np
import pytest
from scipy.optimize import brentq

from vif_mujoco.backends.mujoco_sim import simulate_mujoco
from vif_mujoco.model import inertia, springs
from vif_mujoco.model.presets import preset_params
from vif_mujoco.studies import report, sweep
from vif_mujoco.studies.report import plan

# Claims the report must check, by key (the list).
REQUIRED = {"J_vif_range", "x_s_at_23", "x_s_at_144", "F_spring_max", "noload_speed",
            "speed_variation", "C_F_speed", "C_F_T_DE", "C_F_x_s", "C_F_J", "k_s_speed",
            "k_s_x_s", "R_sfrtn", "recovery_time", "smaller_lighter", "J_vif_over_load",
            "k_s_significant"}
NUMBER = re.compile(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?")
# Independent recomputations agree to round-off; the report prints 4-5 digits.
REL_TOL = 1e-9


def test_report_writes_markdown_figures_and_claims(quick_report):
    out, res = quick_report
    text = (out / "REPORT.md").read_text()
    for section in ("## 1. The paper's claims", "## 4. VIF against FIF on every Fig. 9 load step",
                    "## 5. When the VIF helps", "## 6. A real genset",
                    "## 7. Does a VIF help on a set that reproduces its test?",
                    "## 8. Conclusions"):
        assert section in text
    for engine in plan.ENGINES:
        assert f"### `{engine}`" in text
    assert len(res.figures) == 10
    for name in res.figures.values():
        png = out / name
        assert png.stat().st_size > 20_000, name  # a real plot, not an empty canvas
        assert f"]({name})" in text
    assert (out / "runs.csv").exists()


def test_every_paper_claim_has_a_number_from_this_run_and_a_verdict(quick_report):
    out, res = quick_report
    text = (out / "REPORT.md").read_text()
    claims = json.loads((out / "claims.json").read_text())
    assert REQUIRED <= {c["key"] for c in claims}
    for c in claims:
        assert NUMBER.search(c["ours"]), c["key"]
        assert c["verdict"] and c["numbers"], c["key"]
        assert c["ours"] in text and c["verdict"] in text
        assert all(np.all(np.isfinite(v)) for v in c["numbers"].values()), c["key"]


def test_claim_numbers_match_independent_computations(quick_report):
    _, res = quick_report
    c = {x.key: x.numbers for x in res.claims}
    p = preset_params("paper")
    fw = p.flywheel
    # J_vif(r_max) by hand: J_vif_min plus the sliders' parallel-axis gain from r_min to r_max.
    m_s = inertia.slider_mass(fw)
    J_max = fw.J_vif_min + 2 * m_s * (fw.r_max**2 - fw.r_min**2)
    assert c["J_vif_range"]["J_vif_max_kgm2"] == pytest.approx(J_max, rel=REL_TOL)
    # Equilibrium radius by root-finding the radial force balance (not the closed form).
    for w in (23.0, 144.0):
        r = brentq(lambda r, w=w: m_s * w**2 * r - springs.radial_force(p, r),
                   fw.r_min + 1e-9, fw.r_max)
        assert c[f"x_s_at_{w:g}"]["r_eq_m"] == pytest.approx(r, rel=1e-9)
    # Fig. 9e's 4930 N as the two springs' radial pull, by hand (tension times r/L, twice), and
    # the speed whose equilibrium that radius is, through the closed-form r_eq.
    f = c["F_spring_max"]
    r = f["r_at_4930_N_m"]
    L, L0 = np.hypot(p.R_i, r), np.hypot(p.R_i, fw.r_min)
    assert 2 * p.springs.k_s * (L - L0) * r / L == pytest.approx(4930.0, rel=REL_TOL)
    assert springs.r_eq(p, f["omega_eq_at_4930_N_rad_s"]) == pytest.approx(r, rel=1e-9)
    # The steel rim of the VIF's maximum inertia, by hand: an annulus of the VIF's outer radius
    # and width, J = rho pi b (R^4 - R_i^4)/2.
    k = fw.rho * np.pi * fw.b
    R_in = (fw.R_oro**4 - 2 * J_max / k) ** 0.25
    m = c["smaller_lighter"]
    assert m["rim_same_J_kg"] == pytest.approx(k * (fw.R_oro**2 - R_in**2), rel=REL_TOL)
    assert m["ring_limit_kg"] == pytest.approx(J_max / fw.R_oro**2, rel=REL_TOL)
    # The no-load speeds: a fresh single-run MuJoCo simulation with the report's settings.
    q = p.replace(**{"sim.duration": 3.0, "sim.record_period": plan.RECORD_PERIOD_S})
    for fw_name in ("vif", "fif"):
        res_fw = simulate_mujoco(q, flywheel=fw_name)
        mean = float(res_fw.omega_rad_s.mean())
        assert c["noload_speed"][f"omega_{fw_name}_rad_s"] == pytest.approx(mean, rel=REL_TOL)


def test_report_cli_quick(tmp_path, monkeypatch):
    from vif_mujoco import cli

    monkeypatch.chdir(tmp_path)

    assert cli.main(["report", "--quick", "--out", str(tmp_path), "--no-progress",
                     "--workers", "1"]) == 0
    assert (tmp_path / "REPORT.md").exists()


def test_report_refuses_a_directory_in_use_unless_told(tmp_path, capsys):
    from vif_mujoco import cli

    (tmp_path / "notes.txt").write_text("mine")
    assert cli.main(["report", "--quick", "--out", str(tmp_path)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    (tmp_path / "runs.csv").write_text("an older report's")
    assert cli.main(["report", "--quick", "--out", str(tmp_path)]) == 2
    assert "--resume" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "runs.csv"]


def test_the_design_grid_and_the_other_runs_split_the_plan():
    # The other runs go first (their figures are drawn while the grid runs): together the two
    # parts are every run once, and the grid holds the design kind only.
    p = plan.build_plan(quick=True)
    grid, first = p.part(grid=True), p.part(grid=False)
    assert {t[0] for t in grid.tags} == {plan.GRID_KIND}
    assert plan.GRID_KIND not in {t[0] for t in first.tags}
    assert sorted(j.index for j in grid.jobs + first.jobs) == [j.index for j in p.jobs]
    assert all(p.tags[j.index] == t for j, t in zip(first.jobs, first.tags, strict=True))


def test_lost_runs_fail_the_report_but_keep_the_others(tmp_path, monkeypatch):
    from vif_mujoco.errors import LostRunsError
    from vif_mujoco.runs.runner import Outcome

    def run_jobs(jobs, *, on_outcomes, **_kw):  # every run but the first lost, at once
        outs = [Outcome(j.index, "ok" if j.index == 0 else "lost", "" if j.index == 0
                        else "worker process 1 died (killed by SIGKILL) (2 times)")
                for j in jobs]
        on_outcomes(outs)
        return outs

    monkeypatch.setattr("vif_mujoco.studies.report.run_jobs", run_jobs)
    with pytest.raises(LostRunsError, match="resume=True"):
        report.make_report(tmp_path, quick=True, progress=False)
    assert not (tmp_path / "REPORT.md").exists()
    statuses = [r["status"] for r in sweep.read_csv(tmp_path / "runs.csv")]
    assert statuses[0] == "ok" and set(statuses[1:]) == {"lost"}


def test_without_a_family_study_the_report_says_in_one_line_how_to_add_that_section(
        quick_report):
    from vif_mujoco.studies.report.family import HEADING, NO_FAMILY

    out, _ = quick_report
    text = (out / "REPORT.md").read_text()
    assert text.endswith(NO_FAMILY) and text.count(HEADING) == 1
