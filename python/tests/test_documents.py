"""Documents load and validate as the CLI's do: same values, same error messages."""

import json

import pytest

import sfc_tune as st
from conftest import FIXTURES, cli


def test_controller_scenario_and_tuning_round_trip(paper_sfc, tmp_path):
    c = st.Controller.load(paper_sfc)
    assert c.kind == "sfc_ff" and c.joints == 2
    assert json.loads(c.to_json()) == json.loads(paper_sfc.read_text())
    again = st.Controller.parse(c.to_json(), "again")
    assert again.to_json() == c.to_json()

    s = st.Scenario.load(FIXTURES / "paper" / "scenario.json")
    embedded = st.Scenario.load()
    assert s.digest == embedded.digest, "the embedded scenario is fixtures/paper/scenario.json"
    assert s.dof == 2 and embedded.source == "<embedded paper scenario>"
    assert st.Scenario.parse(s.to_json(), "x").digest == s.digest

    t = st.Tuning.load()
    assert t.digest == st.Tuning.load(FIXTURES / "tuning" / "default.json").digest
    # The serialised document spells out the defaults: it parses back to itself.
    assert st.Tuning.parse(t.to_json(), "y").to_json() == t.to_json()


@pytest.mark.parametrize(
    "edit",
    [
        lambda d: d.update(format="sfc-tune/controller@9"),
        lambda d: d["joints"][1]["position_error_supports_deg"].__setitem__(1, 0.1),
        lambda d: d.update(unknown_field=1),
        lambda d: d["joints"].pop(),
    ],
)
def test_a_bad_controller_raises_the_clis_message(paper_sfc, tmp_path, edit):
    d = json.loads(paper_sfc.read_text())
    edit(d)
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(d, indent=2))
    p = cli("simulate", "--controller", f, check=False)
    if p.returncode == 0:
        pytest.skip("this edit is valid for the CLI too")
    assert p.returncode == 2
    with pytest.raises(st.DocumentError) as e:
        c = st.Controller.load(f)
        st.simulate(c)
    msg = p.stderr.strip().removeprefix("sfc-tune: error: ")
    assert str(e.value) == msg


def test_a_bad_scenario_and_tuning_document_raise_with_the_field(tmp_path):
    d = json.loads((FIXTURES / "paper" / "scenario.json").read_text())
    d["sample_period_s"] = -1.0
    f = tmp_path / "s.json"
    f.write_text(json.dumps(d))
    p = cli("simulate", "--controller", FIXTURES / "paper" / "sfc-ff.json", "--scenario", f, check=False)
    assert p.returncode == 2
    with pytest.raises(st.DocumentError) as e:
        st.Scenario.load(f)
    assert str(e.value) == p.stderr.strip().removeprefix("sfc-tune: error: ")

    with pytest.raises(st.DocumentError, match="format"):
        st.Tuning.parse('{"format": "sfc-tune/tuning@0"}', "t.json")
    with pytest.raises(st.DocumentError, match="cannot read"):
        st.Scenario.load(tmp_path / "missing.json")
