"""simulate, sfc_map and check give the CLI's numbers bit for bit."""

import json

import numpy as np
import pytest

import sfc_tune as st
from conftest import FIXTURES, cli, cli_json


@pytest.mark.parametrize("name", ["sfc-ff.json", "pd-ff-ga.json"])
def test_simulate_equals_the_cli(name, tmp_path):
    path = FIXTURES / "paper" / name
    out = st.simulate(st.Controller.load(path))
    want = cli_json("simulate", "--controller", path, "--json", "-")
    assert out["metrics"] == want
    csv = tmp_path / "run.csv"
    cli("simulate", "--controller", path, "--csv", csv)
    rows = np.array(
        [[float(x) for x in line.split(",")] for line in csv.read_text().splitlines()[1:]]
    )
    deg = 180.0 / np.pi
    assert np.array_equal(rows[:, 0], out["t"])
    for j in range(2):
        assert np.array_equal(rows[:, 1 + 4 * j], out["q_desired"][:, j] * deg)
        assert np.array_equal(rows[:, 2 + 4 * j], out["q"][:, j] * deg)
        assert np.array_equal(rows[:, 4 + 4 * j], out["tau"][:, j])


def test_simulate_on_another_scenario_and_a_joint_mismatch():
    puma = st.Scenario.load(FIXTURES / "puma560" / "scenario.json")
    with pytest.raises(st.DocumentError, match="joints"):
        st.simulate(st.Controller.load(FIXTURES / "paper" / "sfc-ff.json"), puma)


def test_the_sfc_map_is_the_clis_eval(paper_sfc):
    rng = np.random.default_rng(7)
    e = rng.uniform(-300, 300, size=(5, 40))
    ed = rng.uniform(-3000, 3000, size=(5, 40))
    c = st.Controller.load(paper_sfc)
    got = st.sfc_map(c, 2, e, ed)
    assert got.shape == (5, 40)
    lines = "".join(f"{float(a)!r} {float(b)!r}\n" for a, b in zip(e.ravel(), ed.ravel()))
    want = np.array([float(x) for x in cli("eval", "--controller", paper_sfc, "--joint", "2", stdin=lines).stdout.split()])
    assert np.array_equal(got.ravel(), want)
    # Broadcasting: a scalar velocity error against a row of position errors.
    assert np.array_equal(st.sfc_map(c, 2, e[0], 0.0), st.sfc_map(c, 2, e[0], np.zeros(40)))
    with pytest.raises(ValueError, match="joint 3 does not exist"):
        st.sfc_map(c, 3, 0.0, 0.0)
    with pytest.raises(ValueError, match="sfc_ff"):
        st.sfc_map(st.Controller.load(FIXTURES / "paper" / "pd-ff-ga.json"), 1, 0.0, 0.0)


def test_check_is_the_clis_report(paper_sfc, tmp_path):
    out = tmp_path / "c.json"
    p = cli("check", paper_sfc, "--uncertainty", "0.1", "--json", out, check=False)
    want = json.loads(out.read_text())
    got = st.check(paper_sfc, uncertainty=0.1)
    assert got == want
    assert got["exit_code"] == p.returncode
    with pytest.raises(ValueError, match="uncertainty"):
        st.check(paper_sfc, uncertainty=1.5)
