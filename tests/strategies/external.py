#!/usr/bin/env python3
"""Outside baselines of docs/tuning.md §8.13: scipy's differential_evolution and pycma's CMA-ES
on the default SFC and PD problems of the paper's arm, each run driven through ONE long-lived
`sfc-tune evaluate` process (one generation written as JSON lines and a blank line, then as many
answers read), so the cost is bit for bit the one `tune` minimises.

Budgets in evaluations: the default GA's (SFC 3,840 = 40 + 100 x 38, PD 1,940 = 40 + 50 x 38;
fixtures/tuning/default.json, and the last row of a default tune's history CSV) and 4x. A run
never evaluates more than its budget: a generation that would exceed it is cut (only its first
genomes are evaluated, the rest get +inf and the run stops). The result of a run is the lowest
cost it evaluated (what `tune` reports as provenance.cost).

  target/venv-strategies/bin/python tests/strategies/external.py [--bin PATH] [--threads N]
      [--kinds sfc,pd] [--mults 1,4] [--algs scipy-de,pycma] [--seeds 1,2,3,4,5] [--json FILE]

Settings (stated in §8.13):
- scipy-de: differential_evolution, library defaults (best1bin, mutation (0.5, 1) dithered,
  recombination 0.7, Latin hypercube init) except popsize = 40 / dim (a population of 40 as
  the GA's), tol = atol = 0 (no convergence stop: the whole budget is used), polish = False (the
  L-BFGS-B polish would spend evaluations outside the budget), vectorized = True with
  updating = 'deferred' (one generation = one batch), rng = the seed.
- pycma: cma.CMAEvolutionStrategy in the box normalised to [0, 1]^n (so sigma0 is a fraction
  of every bound's width, as the project's CMA-ES), x0 = the centre, sigma0 = 0.3, popsize = 40,
  bounds [0, 1] (pycma's BoundTransform, so every asked genome is inside), seed = the seed; if
  pycma's own termination fires before the budget, a restart with the same settings and seed +
  1000 k continues (counted in the output).
"""

import argparse
import json
import math
import statistics
import subprocess
import sys
import time

BUDGETS = {"sfc": 3840, "pd": 1940}
POPULATION = 40


class Evaluate:
    """One `sfc-tune evaluate` process; `costs(genomes)` sends one batch and reads its answers."""

    def __init__(self, binary, kind, threads, metrics=False, extra=()):
        cmd = [binary, "evaluate", "--controller", kind, "--threads", str(threads), *extra]
        desc = json.loads(subprocess.run(cmd + ["--describe"], check=True, capture_output=True,
                                         text=True).stdout)
        if metrics:
            cmd.append("--metrics")
        self.lower = desc["lower"]
        self.upper = desc["upper"]
        self.dim = desc["dimension"]
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                     bufsize=1)
        self.count = 0

    def clip(self, g):
        return [min(max(float(v), lo), hi) for v, lo, hi in zip(g, self.lower, self.upper)]

    def answers(self, genomes):
        """The answer objects of one batch, in order."""
        if not genomes:
            return []
        lines = "".join(json.dumps(list(g)) + "\n" for g in genomes) + "\n"
        self.proc.stdin.write(lines)
        self.proc.stdin.flush()
        out = []
        for i in range(len(genomes)):
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError(f"sfc-tune evaluate ended early (exit {self.proc.wait()})")
            a = json.loads(line)
            if a["index"] != self.count + i:
                raise RuntimeError(f"answer index {a['index']}, expected {self.count + i}")
            out.append(a)
        self.count += len(genomes)
        return out

    def costs(self, genomes):
        return [a["cost"] for a in self.answers(genomes)]

    def close(self):
        self.proc.stdin.close()
        rc = self.proc.wait()
        if rc != 0:
            raise RuntimeError(f"sfc-tune evaluate exit {rc}")


class Budget(Exception):
    pass


class Tracker:
    """Counts evaluations against the budget and keeps the best cost."""

    def __init__(self, ev, budget):
        self.ev, self.budget, self.best, self.used = ev, budget, math.inf, 0

    def costs(self, genomes):
        room = self.budget - self.used
        if room <= 0:
            raise Budget()
        take = [self.ev.clip(g) for g in genomes[:room]]
        c = self.ev.costs(take)
        self.used += len(take)
        self.best = min([self.best, *c])
        return c + [math.inf] * (len(genomes) - len(take))


def run_scipy_de(ev, budget, seed):
    import numpy as np
    from scipy.optimize import differential_evolution

    tr = Tracker(ev, budget)
    popsize = POPULATION // ev.dim
    assert popsize * ev.dim == POPULATION

    def f(x):  # x: (dim, S)
        c = tr.costs([list(col) for col in x.T])
        if tr.used >= budget:
            # Stop after this generation: the callback sees the flag.
            tr.done = True
        return np.array(c)

    tr.done = False

    def cb(*_args, **_kw):
        return tr.done

    try:
        differential_evolution(f, list(zip(ev.lower, ev.upper)), popsize=popsize,
                               maxiter=10**6, tol=0.0, atol=0.0, polish=False, vectorized=True,
                               updating="deferred", rng=np.random.default_rng(seed), callback=cb)
    except Budget:
        pass
    return tr.best, tr.used, {}


def run_pycma(ev, budget, seed):
    import cma

    tr = Tracker(ev, budget)
    lo, hi, n = ev.lower, ev.upper, ev.dim
    restarts = 0
    while tr.used < budget:
        es = cma.CMAEvolutionStrategy([0.5] * n, 0.3, {
            "popsize": POPULATION, "bounds": [0.0, 1.0], "seed": seed + 1000 * restarts,
            "verbose": -9, "maxfevals": math.inf})
        while not es.stop() and tr.used < budget:
            xs = es.ask()
            genomes = [[l + x * (h - l) for x, l, h in zip(xi, lo, hi)] for xi in xs]
            c = tr.costs(genomes)
            if tr.used >= budget and len([v for v in c if v != math.inf]) < len(c):
                break  # a cut generation: not told
            es.tell(xs, [min(v, 1e300) for v in c])
        if tr.used < budget:
            restarts += 1
    return tr.best, tr.used, {"restarts": restarts}


ALGS = {"scipy-de": run_scipy_de, "pycma": run_pycma}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin", default="target/release/sfc-tune")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--kinds", default="sfc,pd")
    ap.add_argument("--mults", default="1,4")
    ap.add_argument("--algs", default="scipy-de,pycma")
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--json", help="write every run's result to this file")
    a = ap.parse_args()
    import cma
    import numpy
    import scipy
    print(f"# numpy {numpy.__version__}, scipy {scipy.__version__}, cma {cma.__version__}")
    runs = []
    for kind in a.kinds.split(","):
        for m in [int(x) for x in a.mults.split(",")]:
            budget = BUDGETS[kind] * m
            for alg in a.algs.split(","):
                t0 = time.time()
                costs = []
                for seed in [int(x) for x in a.seeds.split(",")]:
                    ev = Evaluate(a.bin, kind, a.threads)
                    best, used, info = ALGS[alg](ev, budget, seed)
                    ev.close()
                    if used != budget:
                        print(f"warning: {kind} {alg} seed {seed} used {used} of {budget}",
                              file=sys.stderr)
                    costs.append(best)
                    runs.append({"kind": kind, "mult": m, "budget": budget, "alg": alg,
                                 "seed": seed, "cost": best, "evaluations": used, **info})
                c = sorted(costs)
                print(f"{kind} x{m} {alg:9s} median {statistics.median(c):.4f} "
                      f"({c[0]:.4f}-{c[-1]:.4f})  seeds {' '.join(f'{x:.4f}' for x in costs)}  "
                      f"wall {time.time() - t0:.0f} s", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(runs, fh, indent=1)


if __name__ == "__main__":
    main()
