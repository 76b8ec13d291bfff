#!/usr/bin/env bash
# The strategy comparison of docs/tuning.md §8.13: tunes the default SFC and PD problems of the
# paper's arm with each strategy document of fixtures/tuning/strategies (default: ga, de,
# shade, shade-p20, cmaes, lshade) at the default budget (-x1) and at 4x (-x4), over seeds 1-5
# (--kinds, --mults, --seeds choose fewer or others), and
# prints the median (min-max) of the final cost (provenance.cost of the tuned controller), the
# cost of every seed and the wall time of the five runs.
#
#   tests/strategies/measure.sh [--bin PATH] [--out DIR] [--threads N] [--kinds "sfc pd"]
#       [--mults "1 4"] [--seeds "1 2 3 4 5"] [DOC...]
set -uo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
bin="$root/target/release/sfc-tune"
out="$root/target/strategies"
threads=1
algs="ga de shade shade-p20 cmaes lshade"
kinds="sfc pd"
mults="1 4"
seeds="1 2 3 4 5"
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    --kinds) kinds="$2"; shift 2 ;;
    --mults) mults="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    -*) echo "usage: $0 [--bin PATH] [--out DIR] [--threads N] [--kinds K] [--mults M] [--seeds S] [DOC...]" >&2; exit 2 ;;
    *) break ;;
  esac
done
[ $# -gt 0 ] && algs="$*"
docs="$root/fixtures/tuning/strategies"
mkdir -p "$out"
for kind in $kinds; do
  for m in $mults; do
    for alg in $algs; do
      t0=$(date +%s.%N)
      costs=()
      for seed in $seeds; do
        d="$out/$kind-$alg-x$m-s$seed"
        rm -rf "$d"
        "$bin" tune --quiet --controller "$kind" --tuning "$docs/$alg-x$m.json" --seed "$seed" \
          --threads "$threads" --out "$d" >"$d.log" 2>&1 || { echo "failed: $d" >&2; continue; }
        f="$d/$kind-ff.json"
        costs+=("$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["provenance"]["cost"])' "$f")")
      done
      t1=$(date +%s.%N)
      python3 - "$kind" "$m" "$alg" "$(echo "$t1 - $t0" | bc)" "${costs[@]}" <<'PY'
import statistics, sys
kind, m, alg, secs, *c = sys.argv[1:]
s = [float(x) for x in c]
c = sorted(s)
med = statistics.median(c)
print(f"{kind} x{m} {alg:9s} median {med:.4f} ({c[0]:.4f}-{c[-1]:.4f}, worst +{100 * (c[-1] / med - 1):.2f} %)  "
      f"seeds {' '.join(f'{x:.4f}' for x in s)}  wall {float(secs):.0f} s")
PY
    done
  done
done
