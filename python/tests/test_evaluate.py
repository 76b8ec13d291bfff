"""Problem.evaluate is the tuner's fitness: equal to `sfc-tune evaluate` bit for bit, for
any thread count; bad genomes raise naming the row and gene."""

import json

import numpy as np
import pytest

import sfc_tune as st
from conftest import cli


def spread(p: st.Problem, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return p.lower + (p.upper - p.lower) * rng.uniform(size=(n, p.dim))


@pytest.mark.parametrize("kind", ["sfc", "pd"])
def test_costs_equal_the_cli_evaluate(kind):
    p = st.Problem(controller=kind)
    g = spread(p, 19, 3)
    got = p.evaluate(g)
    lines = "".join(json.dumps(list(map(float, row))) + "\n" for row in g)
    want = [json.loads(l)["cost"] for l in cli("evaluate", "--controller", kind, stdin=lines).stdout.splitlines()]
    assert got.tolist() == want
    assert np.array_equal(p.evaluate(g, threads=1), got)
    d = st.describe(p)
    assert d["dimension"] == p.dim and d["lower"] == p.lower.tolist()
    assert d["run_digest"] == p.run_digest


def test_score_and_decode_match_the_clis():
    p = st.Problem(controller="pd")
    g = spread(p, 1, 5)[0]
    line = json.dumps(list(map(float, g))) + "\n"
    want = json.loads(cli("evaluate", "--controller", "pd", "--metrics", stdin=line).stdout)
    s = st.score(p, g)
    assert s["terms"] == want["terms"] and s["metrics"] == want["metrics"]
    dec = json.loads(cli("evaluate", "--controller", "pd", "--decode", stdin=line).stdout)
    assert json.loads(p.decode(g).to_json()) == dec["controller"]


def test_bad_genomes_raise_naming_row_and_gene():
    p = st.Problem(controller="pd")
    g = spread(p, 3, 1)
    g[2, 1] = p.upper[1] + 1.0
    with pytest.raises(ValueError, match=r"genomes\[2\]: genome gene 1 = "):
        p.evaluate(g)
    with pytest.raises(ValueError, match="columns"):
        p.evaluate(np.zeros((0, p.dim + 1)))
    with pytest.raises(ValueError, match="threads"):
        p.evaluate(g[:1], threads=0)
    with pytest.raises(ValueError, match="controller"):
        st.Problem(controller="lqr")


def test_a_problem_document_is_the_clis(tmp_path):
    doc = tmp_path / "problem.json"
    doc.write_text(json.dumps({"format": "sfc-tune/problem@1", "controller": "pd"}))
    p = st.Problem.load(doc)
    assert p.run_digest == st.Problem(controller="pd").run_digest
    doc.write_text(json.dumps({"format": "sfc-tune/problem@1", "controller": "pd", "extra": 1}))
    with pytest.raises(st.DocumentError, match="extra"):
        st.Problem.load(doc)
