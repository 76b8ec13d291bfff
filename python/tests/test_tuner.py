"""The Tuner as ask/tell: driven from Python it writes the controller and history that
`sfc-tune tune` writes, byte for byte; its checkpoint bytes resume in Python and in the CLI."""

import numpy as np
import pytest

import sfc_tune as st
from conftest import FIXTURES, cli

ARGS = dict(population=12, generations=4, seed=3)


def cli_tune(tmp_path, kind, extra=()):
    out = tmp_path / f"cli-{kind}"
    cli("tune", "--controller", kind, "--population", ARGS["population"], "--generations",
        ARGS["generations"], "--seed", ARGS["seed"], "--quiet", "--out", out, *extra)
    return out


@pytest.mark.parametrize("kind", ["sfc", "pd"])
def test_a_python_driven_run_is_the_clis_run(tmp_path, kind):
    out = cli_tune(tmp_path, kind)
    p = st.Problem(controller=kind, **ARGS)
    t = st.Tuner(p)
    asks = 0
    while (g := t.ask()) is not None:
        assert g.shape[1] == p.dim
        assert np.all(g >= p.lower) and np.all(g <= p.upper)
        t.tell(p.evaluate(g))
        asks += 1
    assert t.done and asks == ARGS["generations"] + 1
    stem = "sfc-ff" if kind == "sfc" else "pd-ff"
    assert t.result().to_json() == (out / f"{stem}.json").read_text()
    assert t.history_csv() == (out / f"history-{kind}.csv").read_text()


def test_run_and_checkpoint_bytes_resume_in_python_and_in_the_cli(tmp_path):
    whole = st.Tuner(st.Problem(controller="pd", **ARGS))
    whole.run(threads=2)
    p = st.Problem(controller="pd", **ARGS)
    first = st.Tuner(p)
    while (g := first.ask()) is not None:
        first.tell(p.evaluate(g, threads=1))
        if first.generation == 2:
            break
    ck = first.checkpoint()
    second = st.Tuner.resume(p, ck)
    second.run()
    assert second.result().to_json() == whole.result().to_json()
    # The CLI continues the same bytes to the same controller.
    f = tmp_path / "ck.json"
    f.write_bytes(ck)
    out = cli_tune(tmp_path, "pd", ["--resume", f])
    assert (out / "pd-ff.json").read_text() == whole.result().to_json()


def test_ask_tell_protocol_errors():
    p = st.Problem(controller="pd", **ARGS)
    t = st.Tuner(p)
    with pytest.raises(RuntimeError):
        t.tell([1.0] * 12)
    g = t.ask()
    assert np.array_equal(t.ask(), g), "asking again gives the same genomes"
    with pytest.raises(RuntimeError, match="costs"):
        t.tell([1.0] * 3)
    with pytest.raises(RuntimeError):
        t.result()
    assert t.best() is None and t.checkpoint() is None
    other = st.Problem(controller="pd", population=12, generations=4, seed=4)
    t.tell(p.evaluate(g))
    with pytest.raises(st.DocumentError, match="different setup"):
        st.Tuner.resume(other, t.checkpoint())
