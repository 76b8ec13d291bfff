#!/usr/bin/env python3
"""Does the continuous saturation measure search better? (docs/tuning.md §8.8.1)

Tunes the default SFC+ff and PD+ff problems (embedded paper scenario,
fixtures/tuning/default.json) with `cost.saturation_measure` = "count" (today's),
"excess_rms" at the default weight s = 100, and "excess_rms" with s = 1, seeds 1-5, at the default budget and at 4x the generations, and scores every
written controller under the ORIGINAL count-based cost: `sfc-tune simulate --json` gives the
metrics, J is summed here from the tuning document's weights and the scenario's limits
(J = sum_i a rms_e + b rms_e_ss + c rms_tau / L + s saturated_fraction + p peak term). For
the count runs the sum is checked against the cost the tuner recorded (provenance `cost`).
Prints a Markdown table: median and [min, max] over the seeds. Standard library only.

Usage: python3 scripts/saturation_measure.py [--bin target/release/sfc-tune] [--out DIR]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
LIMITS = [150.0, 15.0]  # the embedded paper scenario's torque limits, N m
SEEDS = [1, 2, 3, 4, 5]


# (label, measure, saturation weight s per joint; None: the default document's 100).
SETUPS = [
    ("count", "count", None),
    ("excess_rms", "excess_rms", None),
    ("excess_rms, s = 1", "excess_rms", 1.0),
]


def tuning_doc(measure, weight, scale):
    """The default tuning document with the measure (and weight) set and the generation
    limits x scale."""
    d = json.load(open(os.path.join(ROOT, "fixtures/tuning/default.json")))
    if measure != "count":
        d["cost"]["saturation_measure"] = measure
    if weight is not None:
        d["cost"]["saturation_weight"] = [weight, weight]
    for kind in ("sfc", "pd"):
        d[kind]["termination"]["max_generations"] *= scale
    return d


def count_cost(cost, joints):
    """J under the count measure of the cost weights `cost` for metrics `joints`."""
    j = 0.0
    for i, m in enumerate(joints):
        lim = LIMITS[i]
        j += cost["rms_error_weight"][i] * m["rms_error_deg"]
        j += cost["rms_error_ss_weight"][i] * m["rms_error_ss_deg"]
        j += cost["rms_torque_weight"][i] * m["rms_torque"] / lim
        j += cost["saturation_weight"][i] * m["saturated_fraction"]
        j += cost["peak_torque_weight"][i] * max(
            0.0, m["max_abs_torque"] / lim - cost["peak_torque_ratio"]
        )
    return j


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release/sfc-tune"))
    ap.add_argument("--out", default="/tmp/saturation-measure")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    base = json.load(open(os.path.join(ROOT, "fixtures/tuning/default.json")))["cost"]
    rows = {}
    for scale in (1, 4):
        for n, (label, measure, weight) in enumerate(SETUPS):
            path = os.path.join(a.out, f"tuning-{n}-x{scale}.json")
            json.dump(tuning_doc(measure, weight, scale), open(path, "w"), indent=2)
            for seed in SEEDS:
                out = os.path.join(a.out, f"{n}-x{scale}-s{seed}")
                subprocess.run(
                    [a.bin, "tune", "--tuning", path, "--seed", str(seed), "--out", out],
                    check=True,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
                for kind, file in (("SFC+ff", "sfc-ff.json"), ("PD+ff", "pd-ff.json")):
                    ctl = os.path.join(out, file)
                    r = subprocess.run(
                        [a.bin, "simulate", "--controller", ctl, "--json", "-"],
                        check=True,
                        capture_output=True,
                        text=True,
                    )
                    j = count_cost(base, json.loads(r.stdout)["joints"])
                    recorded = json.load(open(ctl))["provenance"]["cost"]
                    if label == "count" and abs(j - recorded) > 1e-9 * abs(recorded):
                        sys.exit(f"{ctl}: summed J {j} != recorded {recorded}")
                    rows.setdefault((kind, scale, label), []).append(j)
    print("| problem | budget | measure tuned with | median J (count) | [min, max] | per seed 1-5 |")
    print("|---|---|---|---|---|---|")
    for kind in ("SFC+ff", "PD+ff"):
        for scale in (1, 4):
            for label, _, _ in SETUPS:
                v = rows[(kind, scale, label)]
                seeds = ", ".join(f"{x:.4f}" for x in v)
                print(
                    f"| {kind} | x{scale} | {label} | {statistics.median(v):.4f} "
                    f"| [{min(v):.4f}, {max(v):.4f}] | {seeds} |"
                )


if __name__ == "__main__":
    main()
