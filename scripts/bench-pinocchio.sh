#!/usr/bin/env bash
# The chain dynamics kernels against Pinocchio on the same models, same machine, one run:
# RNEA, CRBA, Coriolis matrix, ABA and forward dynamics (ours: CRBA + Cholesky; Pinocchio's:
# ABA) on the PUMA 560 (fixtures/puma560, standard DH) and the Franka Panda
# (fixtures/panda, URDF, 7 joints).
#
#   scripts/bench-pinocchio.sh [--rounds R] [--ms T] [--repeat K]
#
# 1. A virtual environment target/bench-venv-pinocchio with pin==4.1.0 (Pinocchio's wheel:
#    its headers, Boost's) and cmeel-eigen==3.4.1 (Eigen's headers; the pin wheel has none).
# 2. The Rust side (crates/robot/examples/kernel_bench.rs, release) writes each model as
#    Pinocchio joints (placements, axes, inertias, armature) with one state and our results
#    there, into target/bench-pinocchio/.
# 3. scripts/pinocchio_bench.cpp is built header-only against those headers with
#    g++ -O3 -march=native -DNDEBUG; it builds the models, checks that Pinocchio's RNEA, CRBA,
#    Coriolis matrix and ABA agree with ours at the state (relative 1e-9), then times them.
# 4. Both timers run K times (default 3) in turn; each prints, per kernel, the median over R
#    rounds (default 101) of the mean ns per call of a batch lasting T ms (default 1: short
#    batches are rarely preempted on a shared machine); the table gives the median over the
#    K runs and ours / Pinocchio's.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
rounds=101
ms=1
repeat=3
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds="$2"; shift 2 ;;
    --ms) ms="$2"; shift 2 ;;
    --repeat) repeat="$2"; shift 2 ;;
    *) echo "usage: $0 [--rounds R] [--ms T] [--repeat K]" >&2; exit 2 ;;
  esac
done
venv=target/bench-venv-pinocchio
out=target/bench-pinocchio
mkdir -p "$out"

if ! [ -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check pin==4.1.0 cmeel-eigen==3.4.1
inc="$(find "$venv" -type d -path '*cmeel.prefix/include' | head -1)"
[ -f "$inc/pinocchio/algorithm/crba.hpp" ] || { echo "no Pinocchio headers under $venv" >&2; exit 1; }
[ -f "$inc/eigen3/Eigen/Core" ] || { echo "no Eigen headers under $inc/eigen3" >&2; exit 1; }

echo "== Rust kernels and model files" >&2
cargo build --release --locked -p robot --example kernel_bench >&2
rust=target/release/examples/kernel_bench
"$rust" --models "$out" --rounds 3 --ms 1 >/dev/null

echo "== Pinocchio benchmark (header-only, g++ -O3 -march=native)" >&2
bin="$out/pinocchio_bench"
if ! [ -x "$bin" ] || [ scripts/pinocchio_bench.cpp -nt "$bin" ]; then
  # The definitions Pinocchio's CMake export gives its users (boost::variant of 25 joints).
  g++ -std=c++17 -O3 -march=native -DNDEBUG \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -I"$inc" -I"$inc/eigen3" scripts/pinocchio_bench.cpp -o "$bin"
fi
"$bin" --rounds 3 --ms 1 "$out/puma560.model" "$out/panda.model" >/dev/null

echo "== timing ($repeat runs of each, in turn)" >&2
: >"$out/times.txt"
for _ in $(seq "$repeat"); do
  "$rust" --rounds "$rounds" --ms "$ms" >>"$out/times.txt"
  "$bin" --rounds "$rounds" --ms "$ms" "$out/puma560.model" "$out/panda.model" \
    2>/dev/null >>"$out/times.txt"
done

flags="$(grep -m1 '^flags' /proc/cpuinfo || true)"
isa=none
for f in avx2 avx512f; do
  case " $flags " in *" $f "*) isa="$f" ;; esac
done
cpu="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
echo "machine: $cpu, $(nproc) cores, widest vector extension: $isa; Pinocchio 4.1.0 (g++ $(g++ -dumpfullversion) -O3 -march=native)"
python3 - "$out/times.txt" <<'EOF'
import statistics, sys
t = {}
for line in open(sys.argv[1]):
    side, model, kernel, ns = line.split()
    t.setdefault((side, model, kernel), []).append(float(ns))
med = {k: statistics.median(v) for k, v in t.items()}
rows = [("rnea", "rnea", "RNEA (inverse dynamics)"),
        ("crba", "crba", "CRBA (mass matrix)"),
        ("coriolis", "coriolis", "Coriolis matrix"),
        ("aba", "aba", "ABA (forward dynamics)"),
        ("fd_crba", "aba", "forward dynamics: ours CRBA + Cholesky, Pinocchio ABA")]
for model, title in (("puma560", "PUMA 560 (6 joints, standard DH)"),
                     ("panda", "Franka Panda (7 joints, URDF)")):
    print(f"\n{title}\n")
    print("| kernel | sfc-tune ns | Pinocchio ns | sfc-tune / Pinocchio |")
    print("| --- | ---: | ---: | ---: |")
    for ours, theirs, name in rows:
        a, b = med[("rust", model, ours)], med[("pinocchio", model, theirs)]
        print(f"| {name} | {a:,.0f} | {b:,.0f} | {a / b:.2f} |")
EOF
