"""An outside optimiser drives the bindings' fitness: pycma (CMA-ES, population 40, in the
box normalised to [0, 1], as tests/strategies/external.py runs it through `sfc-tune
evaluate`) on the default PD problem of the paper's arm at the default PD budget (1,940
evaluations) reaches the cost docs/python.md §12.3 states: at most 27.52, the GA's
(fixtures/tuning/ga.json, the former default) median at that budget over 5 seeds (docs/tuning.md §8.13), measured by other runs."""

import numpy as np
import pytest

import sfc_tune as st

cma = pytest.importorskip("cma")

BUDGET = 1940
STATED = 27.52


def test_pycma_through_evaluate_reaches_the_stated_cost():
    p = st.Problem(controller="pd")
    lo, hi = p.lower, p.upper
    es = cma.CMAEvolutionStrategy(
        [0.5] * p.dim, 0.3, {"popsize": 40, "bounds": [0.0, 1.0], "seed": 1, "verbose": -9}
    )
    used, best = 0, np.inf
    while not es.stop() and used + 40 <= BUDGET:
        xs = es.ask()
        costs = p.evaluate(lo + np.array(xs) * (hi - lo))
        used += len(xs)
        best = min(best, float(costs.min()))
        es.tell(xs, costs.tolist())
    assert used <= BUDGET
    assert best <= STATED, f"pycma reached {best} in {used} evaluations"
    # The best genome's controller scores the same through score().
    x = es.result.xbest
    g = lo + np.asarray(x) * (hi - lo)
    assert st.score(p, g)["terms"]["total"] == pytest.approx(float(p.evaluate(g[None, :])[0]), rel=1e-12)
