"""Compile time against run time of the compiled backend's two kernel tiers.

    python benchmarks/bench_kernel.py [--designs N] [--threads T]

For each tier (``quick``: the calls left as calls, one thread whatever ``--threads``;
``fast``: the RK4 step inlined at numba's IR level, on ``--threads``), in a fresh process
with an empty cache of its own: the time to compile (the first ``run_compiled`` call, minus
the same call once compiled), the time a later process takes to load it from the cache, and
the runs per second on ``--designs`` Fig. 9 designs (18 s each, 1 ms RK4; a k_s sweep) in one
batch. Each tier is forced with ``VIF_MUJOCO_KERNEL`` so
that no background compile runs meanwhile. Results of the tiers are compared (they are the
same arithmetic).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = """
import json, sys, time
import numpy as np
from vif_mujoco import Params
from vif_mujoco.backends import compiled
designs, threads = int(sys.argv[1]), int(sys.argv[2])
ps = [Params().replace(**{"springs.k_s": 40000.0 + 40.0 * i}) for i in range(designs)]
small = [Params().replace(**{"sim.duration": 0.01})]
t = time.perf_counter(); compiled.run_compiled(small, flywheel="vif", threads=threads)
first = time.perf_counter() - t
t = time.perf_counter(); compiled.run_compiled(small, flywheel="vif", threads=threads)
again = time.perf_counter() - t
t = time.perf_counter(); out = compiled.run_compiled(ps, flywheel="vif", threads=threads)
run = time.perf_counter() - t
np.save(sys.argv[3], np.array([r.omega_rad_s for r in out]))
print(json.dumps({"first_s": first, "again_s": again, "run_s": run,
                  "tier": compiled.KERNEL.tier}))
"""


def _child(tier: str, cache: str, designs: int, threads: int, out: str) -> dict:
    env = {**os.environ, "VIF_MUJOCO_CACHE": cache, "VIF_MUJOCO_KERNEL": tier}
    done = subprocess.run([sys.executable, "-c", CHILD, str(designs), str(threads), out],
                          env=env, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    import numpy as np

    rows, results = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for tier in ("quick", "fast"):
            cache = os.path.join(tmp, tier)
            out = os.path.join(tmp, f"{tier}.npy")
            cold = _child(tier, cache, args.designs, args.threads, out)
            warm = _child(tier, cache, args.designs, args.threads, out)
            assert cold["tier"] == warm["tier"] == tier
            rows[tier] = {"compile_s": cold["first_s"] - cold["again_s"],
                          "load_s": warm["first_s"] - warm["again_s"],
                          "runs_per_s": args.designs / warm["run_s"]}
            results[tier] = np.load(out)
    print(f"compiled backend, {args.designs} Fig. 9 designs (18 s, 1 ms RK4), "
          f"{args.threads} threads, empty cache per tier")
    print(f"  {'tier':6s} {'compile [s]':>12s} {'load [s]':>9s} {'runs/s':>8s}")
    for tier, r in rows.items():
        print(f"  {tier:6s} {r['compile_s']:12.1f} {r['load_s']:9.2f} {r['runs_per_s']:8.0f}")
    q, f = rows["quick"], rows["fast"]
    # Runs after which compiling the fast tier first would have been quicker overall.
    sq, sf = q["runs_per_s"], f["runs_per_s"]
    pays = (f"the fast tier pays for its compile after "
            f"{(f['compile_s'] - q['compile_s']) * sq * sf / (sf - sq):.0f} runs" if sf > sq else
            "the fast tier was not faster here (a loaded machine?): it never pays")
    print(f"  fast/quick: compile x{f['compile_s'] / q['compile_s']:.1f}, speed x{sf / sq:.2f}; "
          f"{pays}")
    diff = float(np.max(np.abs(results["quick"] - results["fast"])))
    print(f"  largest speed difference between the tiers: {diff:.3g} rad/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
