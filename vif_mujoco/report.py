"""The study report: the paper's claims against this model, presets, VIF vs FIF, when it helps.

``vif-mujoco report --out DIR [--quick]`` runs every simulation it needs as one sweep
(:func:`vif_mujoco.sweep.run_sweep`, batched MuJoCo on all cores by default) and writes
``DIR/REPORT.md`` with its figures (``DIR/report_*.png``) and the numbers behind the claims
(``DIR/claims.json``). Every number in the report is computed in that run; nothing is typed in
but the paper's own values, which are quoted as such. ``--quick`` shortens the runs to 6 s
(the first load step only) and thins the sweeps, for tests.
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only, never a window

import matplotlib.patches  # noqa: E402
import matplotlib.ticker  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from . import inertia, loads, metrics, springs, sweep  # noqa: E402
from .cliargs import positive_int, preset_params  # noqa: E402
from .model import with_stable_timestep  # noqa: E402
from .params import Params, from_dict, to_dict  # noqa: E402
from .results import Result  # noqa: E402

ENGINES = ("paper", "genset", "genset-light")
# The paper's numbers are read off its plots or given to two digits: a value of ours within
# this relative distance of the paper's agrees.
REL_AGREE = 0.05
# An effect smaller than this fraction of rated speed (or, for radii, than SMALL_R_M) is
# "unchanged / negligible", as the paper uses the words.
SMALL_SPEED_FRAC = 0.005
SMALL_R_M = 1e-3
# The paper gives no range for R_sfrtn (Fig. 12): a decade either side of Table 2's 323 N s/m,
# slider time constants m_s/R_sfrtn from 41 ms (nearly free) to 0.4 ms (heavily damped).
R_SFRTN_VALUES = (32.3, 323.0, 3230.0)
C_F_VALUES = (0.01, 0.1, 0.2, 0.3)  # Fig. 10's range
K_S_VALUES = (50000.0, 54000.0, 58000.0, 62000.0)  # Fig. 11's range
J_DE_VALUES = (1.0, 1.25, 1.5, 1.75, 2.0, 2.5, 3.0, 5.0, 10.0, 20.0, 40.0, 71.8)
# Maps around the light engine's stability limit, where the VIF can matter.
MAP_J_DE = (1.5, 1.75, 2.0, 2.5)
MASS_SCALES = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5)  # steel 1 ... tungsten 2.46
MAP_K_S = (40000.0, 50000.0, 57996.0, 62000.0, 70000.0, 80000.0)
QUICK_S = 6.0  # --quick: 0-3 s no load, 3-6 s the first 280 N m step
# Recorded every 2 ms: the light engines' governor mode near 11 Hz has ~40 samples a cycle,
# so dips and rises are not missed between samples (the default 10 ms gives ~9).
RECORD_PERIOD_S = 0.002
# Runs whose time series the report plots or reads; the others keep only their metrics.
SERIES_TAGS = ("fig9", "C_F", "k_s", "R_sfrtn")

DPI = 100
CLASS_RANK = {"unstable": -1, **metrics.ISO_RANK}


# --- the plan: every run the report needs, tagged --------------------------------------------

@dataclass(frozen=True)
class Plan:
    """All runs of the report and a tag per run, e.g. ``("fig9", "paper", "vif")``."""

    runs: list[sweep.RunSpec]
    tags: list[tuple]
    quick: bool


def _values(**kw) -> tuple[tuple[str, Any], ...]:
    return tuple((k.replace("__", "."), v) for k, v in kw.items())


def plan(quick: bool = False) -> Plan:
    """Build the report's runs (the same list every time for the same ``quick``)."""
    bases = {}
    for name in ENGINES:
        p = preset_params(name).replace(**{"sim.record_period": RECORD_PERIOD_S})
        if quick:
            p = p.replace(**{"sim.duration": QUICK_S})
        bases[name] = to_dict(p)
    runs: list[sweep.RunSpec] = []
    tags: list[tuple] = []

    def add(tag, engine, flywheel, values=()):
        values = tuple(values)
        if flywheel == "vif":
            # A value whose pad mode is too stiff for the MuJoCo timestep (R_sfrtn = 3230 N s/m)
            # runs with a finer one, the governor's sample period kept (same controller).
            p = from_dict(bases[engine]).replace(**dict(values))
            q = with_stable_timestep(p)
            if q is not p:
                values += (("sim.timestep", q.sim.timestep),
                           ("governor.sample_period", q.governor.sample_period))
        runs.append(sweep.RunSpec(len(runs), engine, flywheel, values, bases[engine]))
        tags.append(tag)

    thin = (lambda v: (v[0], v[-1])) if quick else (lambda v: v)
    for e in ENGINES:
        for fw in ("vif", "fif"):
            add(("fig9", e, fw), e, fw)
    for v in thin(C_F_VALUES):
        add(("C_F", v), "paper", "vif", _values(friction__C_F=v))
    for v in thin(K_S_VALUES):
        add(("k_s", v), "paper", "vif", _values(springs__k_s=v))
    for v in thin(R_SFRTN_VALUES):
        add(("R_sfrtn", v), "paper", "vif", _values(friction__R_sfrtn=v))
    for J in ((1.5, 2.0, 71.8) if quick else J_DE_VALUES):
        for fw in ("vif", "fif"):
            add(("J_DE", J, fw), "genset", fw, _values(engine__J_DE=J))
    steel = preset_params("genset")
    for J in thin(MAP_J_DE):
        for s in thin(MASS_SCALES):
            for fw in ("vif", "fif"):
                # Every part's density scales (so J_vif_min with it) and k_s too: the sliders
                # leave the outer stop at the same speed, only their mass changes. The stop
                # pads (a numerical device, not the paper's) scale too, so their penetration
                # and natural frequency stay those of the steel slider: unscaled, a quarter of
                # the mass puts the pad mode beyond model.PAD_STABILITY at 1 ms.
                add(("mass", J, s, fw), "genset", fw, _values(
                    engine__J_DE=J, flywheel__rho=steel.flywheel.rho * s,
                    flywheel__J_vif_min=steel.flywheel.J_vif_min * s,
                    springs__k_s=steel.springs.k_s * s,
                    stops__K_pad=steel.stops.K_pad * s, stops__R_pad=steel.stops.R_pad * s))
        for k in thin(MAP_K_S):
            for fw in ("vif", "fif"):
                add(("ks", J, k, fw), "genset", fw, _values(engine__J_DE=J, springs__k_s=k))
    return Plan(runs, tags, quick)


class Done:
    """Outcomes of a plan, looked up by tag."""

    def __init__(self, pl: Plan, outcomes: list[sweep.Outcome]):
        self.by_tag = dict(zip(pl.tags, outcomes, strict=True))
        self.runs = dict(zip(pl.tags, pl.runs, strict=True))

    def ok(self, *tag) -> bool:
        """Whether a run succeeded."""
        return self.by_tag[tag].status == "ok"

    def m(self, *tag) -> dict:
        """Metrics of a run (empty if it failed)."""
        return self.by_tag[tag].metrics

    def r(self, *tag) -> Result:
        """The Result of a run (KeyError with its error if it failed)."""
        res = self.by_tag[tag].result
        if res is None:
            raise KeyError(f"run {tag} has no result: {self.by_tag[tag].error}")
        return res

    def status(self, *tag) -> str:
        """ISO class of a run's whole profile, or its failure status."""
        o = self.by_tag[tag]
        return o.status if o.status != "ok" else o.metrics["iso_class"]


# --- numbers -----------------------------------------------------------------------------------

def window(res: Result, t0: float, t1: float) -> np.ndarray:
    """Mask of samples with ``t0 <= t <= t1``."""
    return loads.phase_mask(res.time_s, t0, t1)


def rel(ours: float, theirs: float) -> float:
    """Relative difference of ours from theirs."""
    return (ours - theirs) / theirs


def f(v: float, nd: int = 3) -> str:
    """A number for the report, ``nd`` significant digits; ``-`` for nan."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{nd}g}"


def claims(d: Done, quick: bool) -> list[dict]:
    """The paper's claims, each with our number(s) and a verdict, on the paper preset."""
    p = preset_params("paper")
    fw = p.flywheel
    vif, fif = d.r("fig9", "paper", "vif"), d.r("fig9", "paper", "fif")
    w_ref = p.engine.omega_ref
    t_end = float(vif.time_s[-1])
    out = []

    def claim(key, text, paper, ours, verdict, numbers):
        out.append({"key": key, "claim": text, "paper": paper, "ours": ours,
                    "verdict": verdict, "numbers": numbers})

    J_min, J_max = inertia.J_vif(fw, fw.r_min, fw.r_min), inertia.J_vif_max(fw)
    jr = [float(vif.J_vif_kgm2.min()), float(vif.J_vif_kgm2.max())]
    claim("J_vif_range", "J_vif varies from 0.48 to 0.57 kg m^2 (Fig. 9f; 0.48-0.58 in the "
          "conclusions)", "0.48-0.57 kg m^2",
          f"J_vif(r_min) = {f(J_min)}, J_vif(r_max) = {f(J_max)} kg m^2; in the Fig. 9 run "
          f"{f(jr[0], 4)}-{f(jr[1], 4)}",
          ("agrees: the maximum is " if abs(rel(J_max, 0.57)) <= REL_AGREE else
           "does not agree: the maximum is ") + f"{100 * rel(J_max, 0.57):+.1f} % from 0.57; "
          "the minimum 0.48 is an input (the face covers are sized to it); in the Fig. 9 run "
          "the speed never falls low enough for the sliders to reach r_min",
          {"J_vif_min_kgm2": J_min, "J_vif_max_kgm2": J_max, "run_J_vif_min_kgm2": jr[0],
           "run_J_vif_max_kgm2": jr[1]})
    for w, r_paper in ((23.0, 0.04), (144.0, 0.17)):
        r = float(springs.r_eq(p, w))
        claim(f"x_s_at_{w:g}", f"slider at {r_paper} m at {w:g} rad/s (Fig. 9d)", f"{r_paper} m",
              f"r_eq({w:g} rad/s) = {f(r, 4)} m",
              ("agrees" if abs(rel(r, r_paper)) <= REL_AGREE else "does not agree")
              + f" ({100 * rel(r, r_paper):+.1f} %)", {"r_eq_m": r, "omega_rad_s": w})
    F_run = float(vif.F_spring_N.max())
    F_stop = float(springs.spring_force(p, fw.r_max))
    F_rad = float(springs.radial_force(p, fw.r_max))
    claim("F_spring_max", "spring force varies from 0 to about 4930 N (Fig. 9e)", "0-4930 N",
          f"largest in the Fig. 9 run {f(F_run, 4)} N per spring; at most {f(F_stop, 4)} N (slider "
          f"on the outer stop); the two springs' radial pull there {f(F_rad, 4)} N",
          ("agrees" if abs(rel(F_run, 4930)) <= REL_AGREE else "does not agree")
          + f": {100 * rel(F_run, 4930):+.0f} % from 4930 N; no slider position in this "
          "geometry gives one spring 4930 N", {"F_run_max_N": F_run, "F_stop_N": F_stop,
                                              "F_radial_stop_N": F_rad})
    nl = window(vif, 0.0, min(3.0, t_end))
    w_v, w_f = float(vif.omega_rad_s[nl].mean()), float(fif.omega_rad_s[nl].mean())
    claim("noload_speed", "no-load speed 144 rad/s with the VIF, 148 with the FIF (Fig. 9b, 0-3 "
          "s)", "144 / 148 rad/s", f"VIF {f(w_v, 5)}, FIF {f(w_f, 5)} rad/s (mean over 0-3 s)",
          ("agrees" if abs(rel(w_v, 144)) <= 0.01 and abs(rel(w_f, 148)) <= 0.01 else
           "not reproduced") + f": VIF - FIF = {w_v - w_f:+.3g} rad/s (paper -4); at rated "
          "speed the sliders rest on the outer stop, so the VIF is the FIF",
          {"omega_vif_rad_s": w_v, "omega_fif_rad_s": w_f})
    ld = window(vif, 3.0, t_end)
    span_v = float(np.ptp(vif.omega_rad_s[ld]))
    span_f = float(np.ptp(fif.omega_rad_s[ld]))
    dev_v = max(abs(float(v)) for k, v in d.m("fig9", "paper", "vif").items()
                if k.endswith("_dev_rad_s"))
    dev_f = max(abs(float(v)) for k, v in d.m("fig9", "paper", "fif").items()
                if k.endswith("_dev_rad_s"))
    red = 100 * (span_f - span_v) / span_f
    claim("speed_variation", "speed variation under the load steps is reduced with the VIF "
          "(Fig. 9b, 3-18 s)", "reduced", f"speed range over 3-{t_end:g} s: VIF {f(span_v, 4)}, "
          f"FIF {f(span_f, 4)} rad/s ({red:+.2f} %); largest step deviation VIF "
          f"{f(dev_v, 4)}, FIF {f(dev_f, 4)} rad/s",
          ("reduced, but negligibly" if 0 < red < 1 else "reduced" if red >= 1 else
           "not reduced") + f" ({red:.2f} % of the range; J_DE is "
          f"{p.engine.J_DE / J_max:.0f} times the flywheel)",
          {"span_vif_rad_s": span_v, "span_fif_rad_s": span_f, "reduction_pct": red})
    Tv, Tf = float(vif.T_de_Nm[nl].mean()), float(fif.T_de_Nm[nl].mean())
    claim("T_DE_noload", "engine torque higher with the VIF at no load (Fig. 9c)", "higher",
          f"mean T_DE over 0-3 s: VIF {f(Tv, 6)}, FIF {f(Tf, 6)} N m",
          ("higher" if Tv - Tf > 0.01 else "not reproduced") + f" (VIF - FIF = {Tv - Tf:+.2g}"
          " N m)", {"T_vif_Nm": Tv, "T_fif_Nm": Tf})

    def effect(tagname, values):
        rs = [d.r(tagname, v) for v in values]
        return rs, [float(r.omega_rad_s.mean()) for r in rs], [float(r.T_de_Nm.mean())
                                                                for r in rs]

    cv = C_F_VALUES if not quick else (C_F_VALUES[0], C_F_VALUES[-1])
    rs, wm, tm = effect("C_F", cv)
    rm = [float(r.r1_m.mean()) for r in rs]
    jv = [float(np.ptp(r.J_vif_kgm2)) for r in rs]
    lo, hi = f"C_F = {cv[0]:g}", f"{cv[-1]:g} N m s/rad"

    def direction(a, b, want):  # want: +1 rises, -1 falls
        s = np.sign(b - a)
        return "agrees" if s == want else ("opposite" if s == -want else "no change")

    claim("C_F_speed", "larger C_F lowers the speed (Fig. 10a)", "falls",
          f"mean speed {f(wm[0], 5)} -> {f(wm[-1], 5)} rad/s for {lo} -> {hi}",
          direction(wm[0], wm[-1], -1), {"values": list(cv), "omega_mean_rad_s": wm})
    claim("C_F_T_DE", "larger C_F raises the engine torque (Fig. 10b)", "rises",
          f"mean T_DE {f(tm[0], 4)} -> {f(tm[-1], 4)} N m", direction(tm[0], tm[-1], +1),
          {"values": list(cv), "T_mean_Nm": tm})
    claim("C_F_x_s", "larger C_F lowers the slider displacement (Fig. 10c)", "falls",
          f"mean r1 {f(rm[0], 4)} -> {f(rm[-1], 4)} m", direction(rm[0], rm[-1], -1),
          {"values": list(cv), "r1_mean_m": rm})
    claim("C_F_J", "larger C_F narrows the inertia variation (Fig. 10d)", "narrows",
          f"J_vif range {f(jv[0], 3)} -> {f(jv[-1], 3)} kg m^2", direction(jv[0], jv[-1], -1),
          {"values": list(cv), "J_span_kgm2": jv})

    kv = K_S_VALUES if not quick else (K_S_VALUES[0], K_S_VALUES[-1])
    rs, wm, tm = effect("k_s", kv)
    dw = max(wm) - min(wm)
    dT = max(tm) - min(tm)
    rk = [float(r.r1_m.mean()) for r in rs]
    jk = [float(r.J_vif_kgm2.mean()) for r in rs]
    claim("k_s_speed", "k_s does not change speed and engine torque (Fig. 11a, b)", "unchanged",
          f"over k_s = {kv[0]:g}-{kv[-1]:g} N/m the mean speed moves {f(dw, 3)} rad/s, the mean "
          f"T_DE {f(dT, 3)} N m", "agrees" if dw < SMALL_SPEED_FRAC * w_ref else
          "does not agree", {"values": list(kv), "omega_mean_rad_s": wm, "T_mean_Nm": tm})
    claim("k_s_x_s", "k_s changes slider displacement and inertia (Fig. 11c, d)", "changes",
          f"mean r1 {f(rk[0], 4)} -> {f(rk[-1], 4)} m, mean J_vif {f(jk[0], 4)} -> "
          f"{f(jk[-1], 4)} kg m^2", "agrees" if abs(rk[-1] - rk[0]) > SMALL_R_M else
          "does not agree", {"values": list(kv), "r1_mean_m": rk, "J_mean_kgm2": jk})

    rv = R_SFRTN_VALUES if not quick else (R_SFRTN_VALUES[0], R_SFRTN_VALUES[-1])
    rs, wm, tm = effect("R_sfrtn", rv)
    base = rs[0]
    dr = max(float(np.abs(r.r1_m - base.r1_m).max()) for r in rs)
    dJ = max(float(np.abs(r.J_vif_kgm2 - base.J_vif_kgm2).max()) for r in rs)
    dw2 = max(float(np.abs(r.omega_rad_s - base.omega_rad_s).max()) for r in rs)
    fine = "".join(f"; R_sfrtn = {v:g} N s/m ran at a {r.params.sim.timestep * 1e3:g} ms MuJoCo "
                   "timestep (its damped pad mode is too fast for the default)"
                   for v, r in zip(rv, rs, strict=True) if r.params.sim.timestep < p.sim.timestep)
    claim("R_sfrtn", "R_sfrtn has almost no effect on slider displacement, inertia, speed and "
          "torque (Fig. 12)", "negligible", f"over R_sfrtn = {rv[0]:g}-{rv[-1]:g} N s/m: largest "
          f"differences r1 {f(dr * 1e3, 3)} mm, J_vif {f(dJ, 3)} kg m^2, speed {f(dw2, 3)} rad/s"
          + fine,
          "agrees" if dr < SMALL_R_M and dw2 < SMALL_SPEED_FRAC * w_ref else "does not agree",
          {"values": list(rv), "dr_max_m": dr, "dJ_max_kgm2": dJ, "domega_max_rad_s": dw2})
    return out


# --- markdown pieces ----------------------------------------------------------------------------

def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def step_table(d: Done, engine: str) -> str:
    """VIF against FIF on every load step of one preset."""
    mv, mf = d.m("fig9", engine, "vif"), d.m("fig9", engine, "fif")
    if not mv or not mf:
        return (f"(a run failed: VIF {d.by_tag[('fig9', engine, 'vif')].error or 'ok'}; FIF "
                f"{d.by_tag[('fig9', engine, 'fif')].error or 'ok'})")
    rows = []
    i = 1
    while f"step{i}_t_step_s" in mv:
        s = f"step{i}_"
        dv, df = mv[s + "dev_rad_s"], mf[s + "dev_rad_s"]
        red = 100 * (abs(df) - abs(dv)) / abs(df) if df else math.nan
        rows.append([f"{mv[s + 't_step_s']:g}", f"{mv[s + 'T_before_Nm']:g} -> "
                     f"{mv[s + 'T_after_Nm']:g}",
                     f"{f(df, 4)} ({f(mf[s + 'dev_pct'], 3)} %)",
                     f"{f(dv, 4)} ({f(mv[s + 'dev_pct'], 3)} %)",
                     f"{red:+.2f}" if math.isfinite(red) else "-",
                     f"{f(mf[s + 'overshoot_rad_s'], 3)} / {f(mv[s + 'overshoot_rad_s'], 3)}",
                     f"{f(mf[s + 'recovery_s'], 3)} / {f(mv[s + 'recovery_s'], 3)}",
                     f"{f(mf[s + 'omega_ss_rad_s'], 5)} / {f(mv[s + 'omega_ss_rad_s'], 5)}",
                     f"{f(mv[s + 'slider_energy_peak_J'], 3)}",
                     f"{mf[s + 'iso_class']} / {mv[s + 'iso_class']}"])
        i += 1
    return table(["step at [s]", "load [N m]", "FIF deviation [rad/s]", "VIF deviation [rad/s]",
                  "VIF reduction [%]", "overshoot FIF / VIF [rad/s]", "recovery FIF / VIF [s]",
                  "steady speed FIF / VIF [rad/s]", "slider energy to shaft [J]",
                  "ISO FIF / VIF"], rows)


def preset_comment(name: str) -> str:
    """The derivation comment at the head of a preset's TOML file, as a Markdown quote."""
    text = (resources.files("vif_mujoco") / "presets" / f"{name}.toml").read_text()
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(("> " + line[2:]).rstrip())
    return "\n".join(lines)


def preset_numbers(name: str, d: Done) -> list[str]:
    """Computed facts about an engine preset: changes from Table 2, gains, poles."""
    p = preset_params(name)
    paper = to_dict(Params())
    mine = to_dict(p)
    changes = [f"`{s}.{k}` {paper[s][k]} -> {v}" for s, sec in mine.items()
               for k, v in sec.items() if paper[s][k] != v]
    t, e, g = p.throttle, p.engine, p.governor
    static = g.Kp * t.k_G * t.R_a / t.K_stvs * e.a
    damping = static - e.c + p.friction.C_F
    ev = metrics.closed_loop_eigenvalues(p)
    rho = float(np.abs(ev).max())
    if damping > 0:
        droop = (f"so 280 N m costs {f(280 / damping, 3)} rad/s "
                 f"({f(28000 / damping / e.omega_ref, 3)} % of rated) of steady droop (the PID's "
                 "Ki is too small to remove it in 18 s)")
    else:
        droop = "negative: the engine's torque rises faster with speed than anything pulls it " \
                "back, and there is no steady state under load"
    mode = math.log(rho) / p.sample_period
    s_all = np.log(ev.astype(complex)) / p.sample_period
    osc = [z for z in s_all if z.imag > 1e-6 and abs(z) < 0.5 * math.pi / p.sample_period]
    lines = [
        f"- changes from Table 2: {', '.join(changes) if changes else 'none'}",
        f"- governor static gain Kp k_G R_a a / K_stvs = {f(static, 4)} N m s/rad; with the "
        f"engine's own slope (c = {e.c:g}) and the friction the loop's static stiffness is "
        f"{f(damping, 4)} N m s/rad, {droop}",
        f"- FIF closed loop about the rated point (exact sampled linear model): spectral radius "
        f"{rho:.9f} per {p.sample_period * 1e3:g} ms sample, i.e. "
        f"{'stable' if rho < 1 else 'unstable'}, slowest mode {mode:+.4g} 1/s "
        f"(time constant {f(abs(1 / mode), 3)} s)",
    ]
    if osc:
        z = max(osc, key=lambda z: z.real)
        lines.append(f"- least-damped oscillation of that loop: {f(z.imag / (2 * math.pi), 3)} Hz, "
                     f"damping ratio {f(-z.real / abs(z), 2)}")
    if rho < 1:
        lim = metrics.stability_limit_J_DE(p, hi=max(e.J_DE, 71.8))
        lines.append(f"- the same loop stays stable for J_DE down to {f(lim, 3)} kg m^2 "
                     "(with these fixed governor gains)")
    return lines


# --- figures ---------------------------------------------------------------------------------

def _fig(w=6.4, h=4.0, n=1, ncols=1):
    fig = Figure(figsize=(w * ncols, h * math.ceil(n / ncols)), dpi=DPI)
    axes = fig.subplots(math.ceil(n / ncols), ncols, squeeze=False).ravel()
    return fig, axes


def fig_speed(d: Done, out: Path) -> str:
    """Speed against time, VIF and FIF, one panel per engine preset; returns the file name."""
    fig, axes = _fig(n=len(ENGINES), ncols=len(ENGINES), w=5.0)
    for ax, e in zip(axes, ENGINES, strict=True):
        for fw, col in (("fif", "tab:red"), ("vif", "tab:blue")):
            if d.by_tag[("fig9", e, fw)].result is not None:
                r = d.r("fig9", e, fw)
                ax.plot(r.time_s, r.omega_rad_s, color=col, lw=1.2, label=fw.upper(),
                        ls="-" if fw == "vif" else "--")
        ax.set_title(f"engine preset '{e}'", fontsize=10)
        ax.set_xlabel("time $t$ [s]")
        ax.set_ylabel(r"shaft speed $\omega_f$ [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 9 load profile: speed, VIF against FIF")
    fig.tight_layout()
    name = "report_fig9_speed.png"
    fig.savefig(out / name)
    return name


def fig_claims(d: Done, quick: bool, out: Path) -> str:
    """Effects of C_F, k_s and R_sfrtn on the paper preset (Figs. 10-12 in brief)."""
    fig, axes = _fig(n=3, ncols=3, w=5.0)
    sets = (("C_F", C_F_VALUES, "omega_rad_s", r"shaft speed $\omega_f$ [rad/s]",
             r"$C_F$ = {} N m s/rad"),
            ("k_s", K_S_VALUES, "r1_m", r"slider radius $r_1$ [m]", r"$k_s$ = {:g} N/m"),
            ("R_sfrtn", R_SFRTN_VALUES, "r1_m", r"slider radius $r_1$ [m]",
             r"$R_{{sfrtn}}$ = {:g} N s/m"))
    for ax, (tag, values, col, ylabel, lab) in zip(axes, sets, strict=True):
        vals = (values[0], values[-1]) if quick else values
        for i, v in enumerate(vals):
            r = d.r(tag, v)
            ax.plot(r.time_s, getattr(r, col), lw=1.0, color=matplotlib.colormaps["viridis"](
                0.9 * i / max(len(vals) - 1, 1)), label=lab.format(v))
        ax.set_xlabel("time $t$ [s]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_title(f"paper preset, VIF: effect of {tag}", fontsize=10)
    fig.tight_layout()
    name = "report_claims_parameters.png"
    fig.savefig(out / name)
    return name


def jde_rows(d: Done, Js) -> list[dict]:
    """Per J_DE: classes, first dip and largest deviation of VIF and FIF, the reduction."""
    rows = []
    for J in Js:
        row = {"J_DE": J}
        for fw in ("vif", "fif"):
            m = d.m("J_DE", J, fw)
            row[fw] = d.status("J_DE", J, fw)
            row[fw + "_dip"] = m.get("step1_dev_pct", math.nan) if m else math.nan
            row[fw + "_dev"] = m.get("dev_max_pct", math.nan) if m else math.nan
        row["red"] = (100 * (abs(row["fif_dip"]) - abs(row["vif_dip"])) / abs(row["fif_dip"])
                      if math.isfinite(row["fif_dip"]) and row["fif_dip"] else math.nan)
        rows.append(row)
    return rows


def fig_jde(rows: list[dict], out: Path) -> str:
    """Deviation and VIF reduction against J_DE, ISO classes marked."""
    fig, axes = _fig(n=2, ncols=2, w=5.6)
    J = np.array([r["J_DE"] for r in rows])
    for fw, col, mk in (("fif", "tab:red", "s"), ("vif", "tab:blue", "o")):
        y = np.array([abs(r[fw + "_dev"]) for r in rows])
        axes[0].plot(J, y, marker=mk, color=col, label=f"{fw.upper()}: largest step deviation")
        bad = [j for j, r in zip(J, rows, strict=True) if r[fw] == "unstable"]
        axes[0].plot(bad, [0.0] * len(bad), ls="none", marker="x", ms=10, color=col,
                     label=f"{fw.upper()} unstable")
    for c in metrics.ISO_CLASSES:
        axes[0].axhline(c.dip_pct, color="grey", lw=0.6, ls=":")
        axes[0].text(J.max(), c.dip_pct, f" {c.name} dip", fontsize=7, va="bottom", ha="right")
    axes[0].set_xlabel(r"engine inertia $J_{DE}$ [kg m$^2$]")
    axes[0].set_ylabel("largest deviation on any Fig. 9 step [% of rated]")
    axes[0].legend(fontsize=7)
    axes[0].grid(True, alpha=0.3)
    axes[0].set_title("genset preset: deviation against engine inertia", fontsize=10)
    red = np.array([r["red"] for r in rows])
    axes[1].plot(J, red, marker="o", color="tab:green")
    for j, r, y in zip(J, rows, red, strict=True):
        better = CLASS_RANK[r["vif"]] > CLASS_RANK[r["fif"]]
        label = f"{r['fif']}->{r['vif']}"
        yy = y if math.isfinite(y) else 0.0
        axes[1].annotate(label, (j, yy), fontsize=7, rotation=60,
                         color="tab:green" if better else "black",
                         fontweight="bold" if better else "normal")
        if better:
            axes[1].axvspan(j / 1.08, j * 1.08, color="tab:green", alpha=0.15)
    for ax in axes:
        ax.set_xscale("log")
        ticks = [t for t in (1, 2, 5, 10, 20, 50, 100) if J.min() <= t <= 1.5 * J.max()]
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    axes[1].set_xlabel(r"engine inertia $J_{DE}$ [kg m$^2$]")
    axes[1].set_ylabel("first dip (0->280 N m at 3 s): VIF reduction [%]")
    axes[1].grid(True, alpha=0.3)
    axes[1].set_title("VIF against FIF (labels: ISO class FIF->VIF; shaded: VIF stricter)",
                      fontsize=9)
    fig.tight_layout()
    name = "report_when_J_DE.png"
    fig.savefig(out / name)
    return name


def map_rows(d: Done, kind: str, Js, xs) -> list[list[dict]]:
    """Grid (J_DE rows, x columns) of classes and largest-deviation reduction."""
    grid = []
    for J in Js:
        line = []
        for x in xs:
            c = {"J_DE": J, "x": x}
            for fw in ("vif", "fif"):
                c[fw] = d.status(kind, J, x, fw)
                m = d.m(kind, J, x, fw)
                c[fw + "_dev"] = m.get("dev_max_pct", math.nan) if m else math.nan
            c["red"] = (100 * (c["fif_dev"] - c["vif_dev"]) / c["fif_dev"]
                        if math.isfinite(c["fif_dev"]) and math.isfinite(c["vif_dev"])
                        else math.nan)
            line.append(c)
        grid.append(line)
    return grid


def fig_map(grid: list[list[dict]], xlabel: str, xfmt, title: str, name: str,
            out: Path) -> str:
    """Heat map of a grid from :func:`map_rows`, boxes where the VIF is stricter."""
    fig, axes = _fig(w=7.0, h=4.2)
    ax = axes[0]
    data = np.array([[c["red"] for c in line] for line in grid])
    im = ax.imshow(np.nan_to_num(data, nan=0.0), cmap="RdYlGn", vmin=-50, vmax=50,
                   aspect="auto", origin="lower")
    for i, line in enumerate(grid):
        for j, c in enumerate(line):
            better = CLASS_RANK[c["vif"]] > CLASS_RANK[c["fif"]]
            txt = f"{c['fif']}\n->{c['vif']}"
            if math.isfinite(c["red"]):
                txt += f"\n{c['red']:+.0f}%"
            ax.text(j, i, txt, ha="center", va="center", fontsize=6.5,
                    fontweight="bold" if better else "normal")
            if better:
                ax.add_patch(matplotlib.patches.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False,
                                                          ec="black", lw=2))
    ax.set_xticks(range(len(grid[0])), [xfmt(c["x"]) for c in grid[0]])
    ax.set_yticks(range(len(grid)), [f"{line[0]['J_DE']:g}" for line in grid])
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"engine inertia $J_{DE}$ [kg m$^2$]")
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, label="reduction of the largest step deviation by the VIF [%]")
    fig.tight_layout()
    fig.savefig(out / name)
    return name


# --- the report --------------------------------------------------------------------------------

def write_report(out: Path, d: Done, pl: Plan, wall: float, backend: str) -> dict:
    """Write REPORT.md, figures and claims.json; return the claims."""
    quick = pl.quick
    cl = claims(d, quick)
    figs = {"speed": fig_speed(d, out), "claims": fig_claims(d, quick, out)}
    Js = (1.5, 2.0, 71.8) if quick else J_DE_VALUES
    jrows = jde_rows(d, Js)
    figs["jde"] = fig_jde(jrows, out)
    mJ = (MAP_J_DE[0], MAP_J_DE[-1]) if quick else MAP_J_DE
    ms = (MASS_SCALES[0], MASS_SCALES[-1]) if quick else MASS_SCALES
    ks = (MAP_K_S[0], MAP_K_S[-1]) if quick else MAP_K_S
    m_s0 = inertia.slider_mass(preset_params("genset").flywheel)
    mass_grid = map_rows(d, "mass", mJ, ms)
    ks_grid = map_rows(d, "ks", mJ, ks)
    figs["mass"] = fig_map(mass_grid, "slider mass $m_s$ [kg] (all parts' density, $k_s$ and "
                           "the pads scaled with it)", lambda s: f"{m_s0 * s:.2g}",
                           "genset preset: VIF against FIF by slider mass and engine inertia\n"
                           "(cells: ISO class FIF->VIF, boxed: VIF stricter)",
                           "report_when_slider_mass.png", out)
    figs["ks"] = fig_map(ks_grid, "spring stiffness $k_s$ [N/m]", lambda k: f"{k:g}",
                         "genset preset: VIF against FIF by spring stiffness and engine inertia\n"
                         "(cells: ISO class FIF->VIF, boxed: VIF stricter)",
                         "report_when_k_s.png", out)
    p0 = preset_params("genset")
    w_leave = {k: float(math.sqrt(springs.radial_force(p0.replace(**{"springs.k_s": k}),
                                                       p0.flywheel.r_max)
                                  / (inertia.slider_mass(p0.flywheel) * p0.flywheel.r_max)))
               for k in ks}

    n_fail = sum(o.status != "ok" for o in d.by_tag.values())
    L: list[str] = []
    add = L.append
    ts = preset_params("paper").sim.timestep
    add("# When does a variable-inertia flywheel help? Study report")
    add("")
    add(f"Generated by `vif-mujoco report{' --quick' if quick else ''}` on "
        f"{datetime.datetime.now().isoformat(timespec='seconds')}: {len(pl.runs)} simulations "
        f"({n_fail} failed, recorded as such) on the `{backend}` backend, MuJoCo timestep "
        f"{ts * 1e3:g} ms, governor every {preset_params('paper').sample_period * 1e3:g} ms, in "
        f"{wall:.1f} s. Every number below was computed in this run; the paper's values are "
        "quoted from the paper."
        + (f" **Quick mode**: runs of {QUICK_S:g} s (only the first load step) and thinned "
           "sweeps: numbers are not those of the full report." if quick else ""))
    add("")
    add("Metrics (per load step, `vif_mujoco.metrics`): deviation = largest departure from the "
        "pre-step steady speed in the step's direction (% of rated 150 rad/s); recovery = time "
        "until the speed enters and stays in +-1 % of rated around the post-step steady speed "
        "(mean of the phase's last second); ISO 8528-5 class by dip/rise and recovery limits "
        "(G3 strictest: 7 %/10 %/3 s, G2 10 %/12 %/5 s, G1 15 %/18 %/10 s), `unstable` when the "
        "run diverged.")
    add("")
    add("## 1. The paper's claims against this model (paper preset, Table 2 as published)")
    add("")
    add(table(["claim", "paper", "this model", "verdict"],
              [[c["claim"], c["paper"], c["ours"], c["verdict"]] for c in cl]))
    add("")
    add(f"![speed]({figs['speed']})")
    add("")
    add(f"![parameters]({figs['claims']})")
    add("")
    add("## 2. What the paper's engine does")
    add("")
    pv = d.m("fig9", "paper", "fif")
    rp = d.r("fig9", "paper", "fif")
    add(f"- Engine torque over the Fig. 9 run: {f(float(rp.T_de_Nm.min()), 4)} to "
        f"{f(float(rp.T_de_Nm.max()), 4)} N m, against loads up to 280 N m: the engine cannot "
        f"carry the load, and the speed falls from 150 to {f(float(rp.omega_rad_s[-1]), 4)} rad/s "
        f"(FIF) by {rp.time_s[-1]:g} s; ISO class of the whole profile: {pv['iso_class']}.")
    for line in preset_numbers("paper", d):
        add(line)
    add("")
    add("## 3. Engine presets of our own")
    add("")
    for name in ENGINES[1:]:
        add(f"### `--engine {name}`")
        add("")
        add(preset_comment(name))
        add("")
        add("Computed in this run:")
        add("")
        for line in preset_numbers(name, d):
            add(line)
        m = d.m("fig9", name, "fif")
        if m:
            add(f"- FIF on the Fig. 9 profile: whole-profile ISO class {m['iso_class']}, "
                f"largest step deviation {f(m['dev_max_pct'], 3)} % of rated, droop "
                f"{f(m['droop_pct'], 3)} %")
        add("")
    add("## 4. VIF against FIF on every Fig. 9 load step")
    add("")
    add("Deviation negative: a dip. Reduction: how much smaller the VIF's deviation is than the "
        "FIF's. Slider energy: the largest running total of kinetic energy the sliders gave the "
        "shaft during the step (negative: took).")
    add("")
    for e in ENGINES:
        add(f"### `{e}`")
        add("")
        add(step_table(d, e))
        add("")
    add("## 5. When the VIF helps")
    add("")
    add("### 5.1 Engine inertia J_DE (genset preset, governor unchanged)")
    add("")
    add(table(["J_DE [kg m^2]", "FIF first dip [%]", "VIF first dip [%]", "VIF reduction [%]",
               "largest deviation FIF / VIF [%]", "ISO FIF", "ISO VIF"],
              [[f"{r['J_DE']:g}", f(r["fif_dip"], 3), f(r["vif_dip"], 3), f(r["red"], 3),
                f"{f(r['fif_dev'], 3)} / {f(r['vif_dev'], 3)}",
                r["fif"], ("**" + r["vif"] + "**") if CLASS_RANK[r["vif"]] >
                CLASS_RANK[r["fif"]] else r["vif"]] for r in jrows]))
    add("")
    add(f"![J_DE]({figs['jde']})")
    add("")
    add("### 5.2 Slider mass")
    add("")
    add("Every part's density is scaled (so the flywheel's minimum inertia scales with it) and "
        "k_s with it, so that the sliders leave the outer stop at the same speed: only the "
        "mass moving in and out changes (the stop pads' K_pad and R_pad scale too, keeping "
        "their penetration and the step the integrator needs; the FIF, the same flywheel with "
        "its sliders fixed, "
        "gets the same extra fixed inertia, so the comparison at each cell stays fair). "
        "Cells: ISO class FIF -> VIF and the reduction of the "
        "largest step deviation; boxed where the VIF meets a stricter class.")
    add("")
    add(f"![mass]({figs['mass']})")
    add("")
    add("### 5.3 Spring stiffness")
    add("")
    add("k_s sets the speed below which the sliders leave the outer stop: "
        + ", ".join(f"{k:g} N/m: {w:.1f} rad/s" for k, w in w_leave.items())
        + ". Above 150 rad/s the sliders float at rated speed and move on every speed change.")
    add("")
    add(f"![k_s]({figs['ks']})")
    add("")
    add("## 6. Conclusions")
    add("")
    for line in conclusions(d, cl, jrows, mass_grid, ks_grid):
        add(f"- {line}")
    add("")
    add("## Reproduce")
    add("")
    add(f"`vif-mujoco report --out DIR{' --quick' if quick else ''}`; any single run with "
        "`vif-mujoco simulate --engine NAME --backend mujoco --out DIR` and any grid with "
        "`vif-mujoco sweep`.")
    (out / "REPORT.md").write_text("\n".join(L) + "\n")
    (out / "claims.json").write_text(json.dumps(cl, indent=2) + "\n")
    return {"claims": cl, "figures": figs}


def conclusions(d: Done, cl: list[dict], jrows, mass_grid, ks_grid) -> list[str]:
    """Plain conclusions, each built from numbers of this run."""
    c = {x["key"]: x for x in cl}
    out = []
    sv = c["speed_variation"]["numbers"]
    out.append(f"On the paper's own engine the VIF and the FIF are practically the same: the "
               f"speed range under the load steps differs by {sv['reduction_pct']:.2f} %, and the "
               "no-load speeds are equal (the paper's 144 against 148 rad/s is not reproduced). "
               "The engine of Table 2 cannot carry the Fig. 9 load and its operating point is "
               "unstable, so its curves say little about flywheels.")
    agree = [x["key"] for x in cl if x["verdict"].startswith("agrees")]
    disagree = [x["key"] for x in cl if not x["verdict"].startswith("agrees")]
    out.append(f"Of the paper's {len(cl)} checked claims, {len(agree)} agree with this model "
               f"({', '.join(agree)}) and {len(disagree)} do not ({', '.join(disagree)}).")
    heavy = [r for r in jrows if r["J_DE"] >= 10]
    if heavy:
        worst = max(abs(r["red"]) for r in heavy if math.isfinite(r["red"])) if any(
            math.isfinite(r["red"]) for r in heavy) else math.nan
        out.append(f"With an engine that carries the load (genset), the VIF changes the first "
                   f"dip by at most {f(worst, 2)} % for J_DE >= 10 kg m^2: the sliders' "
                   "inertia change is too small against the engine's, and the ISO class is the "
                   "same.")
    better = [r["J_DE"] for r in jrows if CLASS_RANK[r["vif"]] > CLASS_RANK[r["fif"]]]
    only = [r["J_DE"] for r in jrows if r["fif"] == "unstable" and r["vif"] != "unstable"]
    if better:
        out.append(f"The VIF helps near the governor's stability limit on a light engine: at "
                   f"J_DE = {', '.join(f'{j:g}' for j in better)} kg m^2 it meets a stricter ISO "
                   "class than the FIF"
                   + (f"; at J_DE = {', '.join(f'{j:g}' for j in only)} kg m^2 the FIF engine "
                      "diverges and the VIF engine stays bounded" if only else "")
                   + ". Its sliders then act as extra inertia and, through the sliding "
                   "friction, as damping on the speed oscillation.")
    else:
        out.append("In no J_DE tested does the VIF meet a stricter ISO class than the FIF.")
    for name, grid in (("slider mass", mass_grid), ("spring stiffness", ks_grid)):
        cells = [cc for line in grid for cc in line]
        n_better = sum(CLASS_RANK[cc["vif"]] > CLASS_RANK[cc["fif"]] for cc in cells)
        reds = [cc["red"] for cc in cells if math.isfinite(cc["red"])]
        out.append(f"Over the {name} map ({len(cells)} designs near the stability limit) the VIF "
                   f"meets a stricter class in {n_better}; the largest-deviation reduction "
                   f"ranges {f(min(reds), 2) if reds else '-'} to "
                   f"{f(max(reds), 2) if reds else '-'} %.")
    out.append("A well-governed engine gains nothing measurable from the VIF; a VIF is worth "
               "considering only where the flywheel is a large part of the rotating inertia and "
               "the governor is at the edge of stability, and there a larger fixed inertia or "
               "a retuned governor is the simpler remedy.")
    return out


def make_report(out: str | Path, quick: bool = False, backend: str = "batch",
                workers: int | None = None, executor=None, progress: bool = True) -> dict:
    """Run the report's simulations and write ``out/REPORT.md`` and figures."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    pl = plan(quick)
    start = time.perf_counter()
    outcomes: list[sweep.Outcome | None] = [None] * len(pl.runs)
    for keep in (True, False):
        idx = [i for i, t in enumerate(pl.tags) if (t[0] in SERIES_TAGS) == keep]
        got = sweep.run_sweep([pl.runs[i] for i in idx], backend=backend, workers=workers,
                              executor=executor, keep_results=keep, progress=progress)
        for i, o in zip(idx, got, strict=True):
            outcomes[i] = o
    d = Done(pl, outcomes)
    sweep.write_csv(out / "runs.csv", pl.runs, outcomes)
    res = write_report(out, d, pl, time.perf_counter() - start, backend)
    res["wall_time_s"] = time.perf_counter() - start
    return res


def _main(args: argparse.Namespace) -> int:
    kw = dict(quick=args.quick, backend=args.backend, workers=args.workers,
              progress=not args.no_progress)
    start = time.perf_counter()
    if args.executor == "dask":
        with sweep.DaskExecutor(args.scheduler, args.workers or sweep.default_workers()) as ex:
            res = make_report(args.out, executor=ex, **kw)
    else:
        res = make_report(args.out, **kw)
    print(f"wrote {Path(args.out) / 'REPORT.md'} ({len(res['claims'])} claims, "
          f"{len(res['figures'])} figures) in {time.perf_counter() - start:.1f} s")
    return 0


def register(subparsers) -> None:
    """Add the ``report`` subcommand."""
    sp = subparsers.add_parser(
        "report", help="study report: paper's claims, presets, VIF vs FIF, when the VIF helps",
        description="Run the study's simulations (one parallel sweep) and write DIR/REPORT.md "
                    "with its figures, DIR/claims.json and DIR/runs.csv.")
    sp.add_argument("--out", required=True, metavar="DIR", help="output directory")
    sp.add_argument("--quick", action="store_true",
                    help=f"runs of {QUICK_S:g} s and thinned sweeps (for tests; a few seconds)")
    sp.add_argument("--backend", choices=sweep.BACKENDS, default="batch",
                    help="simulator (default batch: MuJoCo, many runs stepped together)")
    sp.add_argument("--workers", type=positive_int, default=None, metavar="N",
                    help="parallel workers (default: all cores)")
    sp.add_argument("--executor", choices=sweep.EXECUTORS, default="process",
                    help="process: a process pool here (default); dask: a Dask cluster")
    sp.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address")
    sp.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    sp.set_defaults(func=_main)
