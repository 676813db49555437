"""What every backend shares: memory that does not grow with the number of integration steps,
and the one comparison of two runs."""

import gc
import tracemalloc

import numpy as np
import pytest

from vif_mujoco.backends import compare, simulate
from vif_mujoco.backends.batch import simulate_batch
from vif_mujoco.backends.results import Result
from vif_mujoco.model.governor import Governor
from vif_mujoco.model.params import Params

#: The runs compared: the same recorded samples, 10x the governor samples [s].
SHORT_S, LONG_S = 0.5, 5.0
#: Growth allowed in the memory a run holds at its last sample, from the short run to the long
#: one, per governor sample the long one has more [bytes]: half of one float a sample. A
#: per-sample load array, what this guards against, is 8 bytes a sample (15-290 kB here
#: before it was removed) and fails by a factor 2; what libraries cache varies by up to 8 kB
#: from run to run (one CI run: 5.5 against the usual 10-12.7 kB for a short ODE run), which
#: the allowance (18 kB) passes.
GROWTH_PER_SAMPLE_B = 4


def _params(duration: float, profile: str = "step") -> Params:
    # Three recorded samples and two load phases (or a ramp up and a ramp down) whatever the
    # duration: only the integration steps grow.
    if profile == "ramp":
        load = {"load.times": [0.0, duration / 2, duration], "load.torques": [0.0, 100.0, 50.0],
                "load.interpolation": "linear"}
    else:
        load = {"load.times": [0.0, duration / 2], "load.torques": [0.0, 100.0]}
    return Params().replace(**{"sim.duration": duration, "sim.record_period": duration / 2},
                            **load)


def _held_at_last_sample(monkeypatch, run, n_samples: int) -> int:
    """Bytes allocated during the run and still alive at its last governor sample."""
    step = Governor.step
    held = []

    def counting_step(self, omega, x):
        self._calls = getattr(self, "_calls", 0) + 1
        if self._calls == n_samples:
            gc.collect()  # garbage (solve_ivp's cycles) is not memory the run holds
            held.append(tracemalloc.get_traced_memory()[0])
        return step(self, omega, x)

    run()  # once before: first-use caches are not the run's
    monkeypatch.setattr(Governor, "step", counting_step)
    tracemalloc.start(1)
    try:
        run()
    finally:
        tracemalloc.stop()
        monkeypatch.setattr(Governor, "step", step)
    assert len(held) == 1
    return held[0]


# The ramp's memory is LoadSteps' (shared by MuJoCo and the ODE) and the batch's own arrays.
@pytest.mark.parametrize(("backend", "profile"), [
    ("mujoco", "step"), ("ode", "step"), ("batch", "step"), ("mujoco", "ramp"), ("batch", "ramp"),
])
def test_memory_does_not_grow_with_the_number_of_steps(backend, profile, monkeypatch):
    def held(duration):
        p = _params(duration, profile)
        run = ((lambda: simulate_batch([p, p], flywheel="vif")) if backend == "batch"
               else (lambda: simulate(p, flywheel="vif", backend=backend)))
        # The least of three: libraries' caches (MuJoCo's spec wrappers, numpy's reductions)
        # add a few kB to one run or another, never less than what the run itself holds.
        return min(_held_at_last_sample(monkeypatch, run,
                                        round(duration / p.sample_period) + 1)
                   for _ in range(3))

    more = round((LONG_S - SHORT_S) / Params().sample_period)
    assert held(LONG_S) - held(SHORT_S) < GROWTH_PER_SAMPLE_B * more


def _result(t, w, r, **extra):
    z = np.zeros(len(t))
    return Result(time_s=np.asarray(t, float), omega_rad_s=np.asarray(w, float),
                  r1_m=np.asarray(r, float), r2_m=np.asarray(r, float), T_de_Nm=z,
                  T_load_Nm=z, J_vif_kgm2=z, F_spring_N=z, x_tvs_m=z, params=None,
                  flywheel="vif", backend="compiled",
                  extra={k: np.asarray(v, float) for k, v in extra.items()})


def test_compare_is_the_largest_sample_difference_and_inf_on_other_samples():
    a = _result([0, 1, 2], [1.0, 2.0, 3.0], [0.1, 0.1, 0.1])
    b = _result([0, 1, 2], [1.0, 2.5, 3.0], [0.1, 0.1, 0.13])
    assert compare(a, b) == pytest.approx((0.5, 0.03, 0.0))
    assert compare(a, b, samples=1) == (0.0, 0.0, 0.0)
    assert not compare(a, b).within() and compare(a, b).within(omega_rad_s=1, radius_m=0.1)
    assert compare(a, _result([0, 1, 3], [1.0, 2.0, 3.0], [0.1, 0.1, 0.1])) == (
        np.inf, np.inf, np.inf)
    g = _result([0, 1, 2], [1.0, 2.0, 3.0], [0.1, 0.1, 0.1], omega_gen_rad_s=[1, 1, 1])
    h = _result([0, 1, 2], [1.0, 2.0, 3.0], [0.1, 0.1, 0.1], omega_gen_rad_s=[1, 1, 3])
    assert compare(g, h).omega_gen_rad_s == 2.0 and compare(g, h).within()
