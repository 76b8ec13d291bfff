"""A robust tune evaluated as Ray tasks on a local cluster (a head node and one worker node,
started by `ray start` as separate processes on the loopback interface) writes the controller and history of a local
`sfc-tune tune` with the same inputs, byte for byte.

Needs Ray; without it the test is skipped, unless SFC_TUNE_REQUIRE_RAY=1 (CI sets it), which
makes a missing Ray a failure."""

import os
import socket
import subprocess
import sys

import pytest

from conftest import FIXTURES, cli

# Ray 2.61 starts clusters with token authentication unless told otherwise, and refuses to
# start without a token (`ray get-auth-token --generate`). This test's cluster is two local
# processes on 127.0.0.1 that live for the test, so it runs without authentication (the
# `ray start` processes and this driver inherit the setting), unless the caller chose a mode.
os.environ.setdefault("RAY_AUTH_MODE", "disabled")

try:
    import ray
except ImportError:
    if os.environ.get("SFC_TUNE_REQUIRE_RAY") == "1":
        raise
    pytest.skip("*** SKIPPED ***: Ray is not installed", allow_module_level=True)

import sfc_tune.ray as sr

RIG = FIXTURES / "paper-rig"
ARGS = dict(population=8, generations=3, seed=5)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster():
    """A head node and one worker node, each a `ray start` on 127.0.0.1, stopped after."""
    ray_cli = os.path.join(os.path.dirname(sys.executable), "ray")
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    port = free_port()
    address = f"127.0.0.1:{port}"
    head = [ray_cli, "start", "--head", "--node-ip-address=127.0.0.1", f"--port={port}",
            "--num-cpus=1", "--include-dashboard=false", "--disable-usage-stats"]
    worker = [ray_cli, "start", f"--address={address}", "--node-ip-address=127.0.0.1",
              "--num-cpus=1"]
    try:
        for cmd in (head, worker):
            subprocess.run(cmd, check=True, env=env, capture_output=True, timeout=120)
        ray.init(address=address)
        yield address
    finally:
        ray.shutdown()
        subprocess.run([ray_cli, "stop", "--force"], env=env, capture_output=True, timeout=120)


def test_a_robust_tune_on_ray_is_the_local_tune(cluster, tmp_path):
    scenario, tuning = RIG / "scenario.json", RIG / "tuning-robust.json"
    out = tmp_path / "local"
    cli("tune", "--scenario", scenario, "--tuning", tuning, "--controller", "pd",
        "--population", ARGS["population"], "--generations", ARGS["generations"],
        "--seed", ARGS["seed"], "--quiet", "--out", out)
    spec = sr.ProblemSpec.from_files(str(scenario), str(tuning), controller="pd", **ARGS)
    nodes = {n["NodeID"] for n in ray.nodes() if n["Alive"]}
    assert len(nodes) == 2, "a head node and a worker node"
    got = sr.tune(spec, chunk=3)
    assert got.controller_json == (out / "pd-ff.json").read_text()
    assert got.history_csv == (out / "history-pd.csv").read_text()
    assert got.evaluations == ARGS["population"] * (ARGS["generations"] + 1) - 2 * ARGS["generations"]
    # Chunks of 3: the initial 8 genomes in 3 tasks, each generation's 6 (8 less 2 elites) in 2.
    assert got.tasks == 3 + 2 * ARGS["generations"]


def test_chunks_of_any_size_give_the_same_costs(cluster):
    spec = sr.ProblemSpec.from_files(controller="sfc")
    p = spec.build()
    import numpy as np

    rng = np.random.default_rng(2)
    g = p.lower + (p.upper - p.lower) * rng.uniform(size=(21, p.dim))
    want = p.evaluate(g)
    for chunk in (1, 8, 64):
        assert np.array_equal(sr.evaluate(spec, g, chunk=chunk), want)
    with pytest.raises(ValueError, match="chunk"):
        sr.evaluate(spec, g, chunk=0)
