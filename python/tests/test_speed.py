"""Problem.evaluate on a population of 64 paper-arm SFC candidates runs at no less than 90 %
of the CLI tuner's evaluations per second (`sfc-tune tune` prints them), both on all cores,
medians of 5 interleaved repeats of about 1,500 evaluations each (docs/python.md §12.5). SFC_TUNE_SPEED_RATIO overrides the bar
(e.g. on a loaded machine); CI keeps 0.9."""

import os
import re
import statistics
import time

import numpy as np

import sfc_tune as st
from conftest import cli

BAR = float(os.environ.get("SFC_TUNE_SPEED_RATIO", "0.9"))


def cli_rate(tmp_path, k):
    # Population 64 (the GA's elitism keeps 2): 62 evaluations per generation.
    p = cli("tune", "--controller", "sfc", "--population", "64", "--generations", "24",
            "--out", tmp_path / f"o{k}", "--force")
    m = re.search(r"([0-9.]+) evaluations/s", p.stderr)
    assert m, p.stderr
    return float(m.group(1))


def py_rate(p, g):
    t = time.perf_counter()
    for _ in range(24):
        p.evaluate(g)
    return 24 * len(g) / (time.perf_counter() - t)


def test_python_evaluate_keeps_up_with_the_cli_tuner(tmp_path):
    p = st.Problem(controller="sfc")
    rng = np.random.default_rng(11)
    g = p.lower + (p.upper - p.lower) * rng.uniform(size=(64, p.dim))
    p.evaluate(g)  # warm up
    cli_rates, py_rates = [], []
    for k in range(5):
        cli_rates.append(cli_rate(tmp_path, k))
        py_rates.append(py_rate(p, g))
    ratio = statistics.median(py_rates) / statistics.median(cli_rates)
    print(f"python {statistics.median(py_rates):.0f}/s, cli {statistics.median(cli_rates):.0f}/s, ratio {ratio:.3f}")
    assert ratio >= BAR, f"python {py_rates} vs cli {cli_rates} evaluations/s: ratio {ratio:.3f}"
