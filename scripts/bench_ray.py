"""Ray scaling of sfc_tune.ray on this machine (docs/python.md §12.5): a robust PD tune of the
paper's arm on its rig (16 plant variants, population 40, 5 generations) evaluated locally on
1 thread and as Ray tasks on a local cluster with 1 and 2 worker processes (a head node with
no CPUs for tasks plus worker nodes of one CPU each, all on 127.0.0.1), and the overhead of
one task. Prints a Markdown table. Usage: python scripts/bench_ray.py [--repeats 3]"""

import argparse
import os
import pathlib
import socket
import statistics
import subprocess
import sys
import time

import numpy as np
import ray

import sfc_tune as st
import sfc_tune.ray as sr

ROOT = pathlib.Path(__file__).resolve().parents[1]
RIG = ROOT / "fixtures" / "paper-rig"
RAY = os.path.join(os.path.dirname(sys.executable), "ray")
ENV = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")


def start(workers: int) -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    run = lambda *a: subprocess.run([RAY, "start", *a], check=True, env=ENV, capture_output=True)
    run("--head", "--node-ip-address=127.0.0.1", f"--port={port}", "--num-cpus=0",
        "--include-dashboard=false", "--disable-usage-stats")
    for _ in range(workers):
        run(f"--address=127.0.0.1:{port}", "--node-ip-address=127.0.0.1", "--num-cpus=1")
    ray.init(address=f"127.0.0.1:{port}", logging_level="ERROR")
    return f"127.0.0.1:{port}"


def stop():
    ray.shutdown()
    subprocess.run([RAY, "stop", "--force"], env=ENV, capture_output=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    spec = sr.ProblemSpec.from_files(str(RIG / "scenario.json"), str(RIG / "tuning-robust.json"),
                                      controller="pd", population=40, generations=5, seed=1)
    p = spec.build()
    local = []
    for _ in range(a.repeats):
        t = st.Tuner(p)
        t0 = time.perf_counter()
        t.run(threads=1)
        local.append(time.perf_counter() - t0)
    want = t.result().to_json()
    evals = t.evaluations
    rows = [("local, 1 thread", statistics.median(local), None)]
    one = sr.ProblemSpec.from_files(controller="pd")
    g = np.tile(one.build().lower, (64, 1))
    overhead = None
    for workers in (1, 2):
        start(workers)
        try:
            sr.tune(spec, chunk=8)  # warm the workers (imports, problem parsing)
            times = []
            for _ in range(a.repeats):
                out = sr.tune(spec, chunk=8)
                assert out.controller_json == want, "Ray must give the local result"
                times.append(out.wall_s)
            rows.append((f"Ray, {workers} worker process{'es' if workers > 1 else ''}",
                         statistics.median(times), out.tasks))
            if workers == 1:
                sr.evaluate(one, g, chunk=1)
                t_ray = []
                for _ in range(a.repeats):
                    t0 = time.perf_counter()
                    sr.evaluate(one, g, chunk=1)
                    t_ray.append(time.perf_counter() - t0)
                q = one.build()
                t0 = time.perf_counter()
                q.evaluate(g, threads=1)
                t_loc = time.perf_counter() - t0
                overhead = (statistics.median(t_ray) - t_loc) / len(g)
        finally:
            stop()
    base = rows[0][1]
    print(f"robust PD tune: {evals} evaluations x 16 plant variants, chunk 8 genomes")
    print("| run | wall s (median of %d) | speed-up | tasks |" % a.repeats)
    print("|---|---|---|---|")
    for name, w, tasks in rows:
        print(f"| {name} | {w:.2f} | {base / w:.2f} | {tasks if tasks is not None else '-'} |")
    print(f"overhead per task (1 genome, 1 worker): {overhead * 1e3:.2f} ms")
    print(f"one evaluation (16 variants, 1 thread): {base / evals * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
