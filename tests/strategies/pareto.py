#!/usr/bin/env python3
"""The Pareto measurement of docs/tuning.md §8.17: `sfc-tune tune --objectives` (NSGA-II in
Rust) against pymoo's NSGA-II at the same budget, on the same problem, by hypervolume.

Problem: the SFC+ff problem of the paper's arm on its rig (fixtures/paper-rig/scenario.json,
fixtures/paper-rig/tuning-nominal.json: the default cost plus a torque-increment weight of 10
per joint), objectives rms_error, rms_torque, torque_increment (the cost terms with the
document's weights). Budget: population 40, 100 generations = 4,040 evaluations each.

pymoo drives ONE `sfc-tune evaluate --metrics` process per run (one generation as JSON lines
and a blank line, then as many answers); the objectives are the answers' `terms` (a diverged
run: `diverged_cost` in every objective, as `tune` scores it). pymoo's NSGA2 with its
defaults (SBX eta 15, prob 0.9; polynomial mutation eta 20; duplicate elimination), pop 40.

sfc-tune runs twice per seed (the same search): its default front, the external archive of
every distinct non-dominated design evaluated (`--front archive`), and the final population's
non-dominated members alone (`--front population`), as NSGA-II returns them. For pymoo, both
too: its result (the final population's non-dominated members) and the same archive kept
here, the distinct non-dominated rows of every evaluation it asked for.

Hypervolume: every front (sfc-tune's and pymoo's, all seeds) is normalised by the minimum
and maximum of each objective over the union of all the fronts' points, f' = (f - min) /
(max - min), and measured against the reference point (1.1, 1.1, 1.1) with pymoo's exact HV.

  target/venv-strategies/bin/python tests/strategies/pareto.py [--bin PATH] [--seeds 1,2,3]
      [--threads N] [--out DIR] [--generations 100]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from external import Evaluate  # noqa: E402

SCENARIO = "fixtures/paper-rig/scenario.json"
TUNING = "fixtures/paper-rig/tuning-nominal.json"
NAMES = ["rms_error", "rms_torque", "torque_increment"]
POP = 40


def read_front_csv(path):
    with open(path) as fh:
        head = fh.readline().strip().split(",")
        cols = [head.index(n) for n in NAMES]
        return [[float(line.split(",")[c]) for c in cols] for line in fh if line.strip()]


def run_ours(binary, seed, threads, out, generations, front):
    d = os.path.join(out, f"ours-{front}-s{seed}")
    t0 = time.time()
    subprocess.run([binary, "tune", "--quiet", "--force", "--controller", "sfc", "--scenario", SCENARIO,
                    "--tuning", TUNING, "--objectives", ",".join(NAMES), "--seed", str(seed),
                    "--population", str(POP), "--generations", str(generations), "--threads",
                    str(threads), "--front", front, "--out", d], check=True, stdout=subprocess.DEVNULL)
    return read_front_csv(os.path.join(d, "front-sfc.csv")), time.time() - t0


def run_pymoo(binary, seed, threads, generations):
    import numpy as np
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    seen = []
    ev = Evaluate(binary, "sfc", threads, metrics=True,
                  extra=("--scenario", SCENARIO, "--tuning", TUNING))
    desc = json.loads(subprocess.run([binary, "evaluate", "--controller", "sfc", "--scenario", SCENARIO,
                                      "--tuning", TUNING, "--describe"], check=True,
                                     capture_output=True, text=True).stdout)
    div = desc["diverged_cost"]

    class P(Problem):
        def __init__(self):
            super().__init__(n_var=ev.dim, n_obj=len(NAMES), xl=np.array(ev.lower),
                             xu=np.array(ev.upper))

        def _evaluate(self, x, out, *a, **k):
            rows = []
            for ans in ev.answers([ev.clip(g) for g in x]):
                t = ans.get("terms") or {}
                if ans.get("terms") is None or t.get("diverged"):
                    rows.append([div] * len(NAMES))
                else:
                    rows.append([t.get(n, 0.0) for n in NAMES])
            seen.extend(rows)
            out["F"] = np.array(rows)

    t0 = time.time()
    res = minimize(P(), NSGA2(pop_size=POP), ("n_gen", generations + 1), seed=seed, verbose=False)
    ev.close()
    used = ev.count
    F = res.F if res.F.ndim == 2 else res.F.reshape(1, -1)
    return [list(map(float, r)) for r in F], archive(seen), used, time.time() - t0


def archive(rows):
    """The distinct non-dominated rows of `rows` (the first of equal rows), vectorised."""
    import numpy as np
    F = np.array(rows, dtype=float)
    keep = []
    for i, p in enumerate(F):
        dom = np.all(F <= p, axis=1) & np.any(F < p, axis=1)
        same = np.all(F[:i] == p, axis=1)
        if not dom.any() and not same.any():
            keep.append([float(x) for x in p])
    return keep


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default="target/release/sfc-tune")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--generations", type=int, default=100)
    ap.add_argument("--out", default="target/pareto")
    a = ap.parse_args()
    import numpy as np
    import pymoo
    from pymoo.indicators.hv import HV
    print(f"# numpy {np.__version__}, pymoo {pymoo.__version__}; budget {POP * (a.generations + 1)} evaluations")
    os.makedirs(a.out, exist_ok=True)
    fronts = {}
    for seed in [int(s) for s in a.seeds.split(",")]:
        for front in ("archive", "population"):
            f, secs = run_ours(a.bin, seed, a.threads, a.out, a.generations, front)
            fronts[(f"sfc-tune-{front}", seed)] = f
            print(f"sfc-tune --front {front} seed {seed}: {len(f)} members, {secs:.0f} s", flush=True)
        f, arch, used, secs = run_pymoo(a.bin, seed, a.threads, a.generations)
        fronts[("pymoo", seed)] = archive(f)
        fronts[("pymoo-archive", seed)] = arch
        print(f"pymoo    seed {seed}: {len(fronts[('pymoo', seed)])} members, {used} evaluations, {secs:.0f} s",
              flush=True)
    allp = np.array([p for f in fronts.values() for p in f])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    hv = HV(ref_point=np.full(len(NAMES), 1.1))
    result = {"names": NAMES, "min": lo.tolist(), "max": hi.tolist(), "reference": [1.1] * len(NAMES),
              "runs": []}
    per = {"sfc-tune-archive": [], "sfc-tune-population": [], "pymoo": [], "pymoo-archive": []}
    for (tool, seed), f in sorted(fronts.items()):
        v = float(hv((np.array(f) - lo) / span))
        per[tool].append(v)
        result["runs"].append({"tool": tool, "seed": seed, "members": len(f), "hypervolume": v})
        print(f"{tool:19s} seed {seed}: hypervolume {v:.4f} ({len(f)} members)")
    print(f"normalisation: min {lo.tolist()} max {hi.tolist()}, reference (1.1, 1.1, 1.1)")
    for tool, v in per.items():
        s = sorted(v)
        print(f"{tool:19s} hypervolume median {statistics.median(s):.4f} ({s[0]:.4f}-{s[-1]:.4f})")
    with open(os.path.join(a.out, "pareto.json"), "w") as fh:
        json.dump(result, fh, indent=1)


if __name__ == "__main__":
    main()
