#!/usr/bin/env bash
# Output battery: runs the release binary through every subcommand, the error paths, the
# default tune, the PUMA tune, check --json, every export and report, and digests what each
# command prints (stdout, stderr, exit code) and every file it writes. Refactors must leave
# every digest unchanged; a change in behaviour updates tests/battery/expected.sha256 in the
# same commit, with the reason in its message.
#
#   tests/battery/run.sh [--bin PATH] [--update]
#
# Exit 0 when every digest matches (or with --update, after rewriting the expected file),
# 1 when one differs (the differing commands are listed), 2 on bad usage.
set -uo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
bin="$root/target/release/sfc-tune"
update=0
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin="$2"; shift 2 ;;
    --update) update=1; shift ;;
    *) echo "usage: $0 [--bin PATH] [--update]" >&2; exit 2 ;;
  esac
done
[ -x "$bin" ] || { echo "battery: no binary at $bin (cargo build --release first)" >&2; exit 2; }
expected="$root/tests/battery/expected.sha256"
cd "$root" || exit 2
# Relative output paths, so that paths printed by a command are the same on every machine.
work="target/battery"
rm -rf "$work"
mkdir -p "$work"
got="$work/digests.sha256"
: >"$got"
P=fixtures/paper
U=fixtures/puma560

# run NAME [--stdin FILE] -- ARGS...: runs the binary in $work/NAME's output folder context
# (outputs go under $work/NAME), then digests stdout, stderr, the exit code and the files.
run() {
  local name="$1"; shift
  local stdin=/dev/null
  if [ "$1" = "--stdin" ]; then stdin="$2"; shift 2; fi
  [ "$1" = "--" ] && shift
  local out="$work/$name"
  mkdir -p "$out"
  local args=()
  for a in "$@"; do args+=("${a//@OUT@/$out}"); done
  "$bin" "${args[@]}" <"$stdin" >"$out.stdout" 2>"$out.stderr"
  echo "$?" >"$out.rc"
  local d
  d="$( (cd "$work" && sha256sum "$name.stdout" "$name.stderr" "$name.rc" \
        && find "$name" -type f | LC_ALL=C sort | xargs -r sha256sum) | sha256sum | cut -c1-64)"
  echo "$d  $name" >>"$got"
}

printf '0 0\n10 -50\n200 1000\n-3.5 12\n' >"$work/eval-points.txt"
printf 'not numbers\n' >"$work/eval-bad.txt"
printf '[1, 0.5, 2, 1.5]\n{"id": "b", "genome": [5, 3, 4, 2]}\n\n[0.1, 0.2, 0.3, 0.4]\n' >"$work/genomes-pd.txt"
printf '{"format": "sfc-tune/controller@1", "kind": "sfc_ff"' >"$work/truncated.json"
sed "0,/53.77/s//5.1/" "$P/sfc-ff.json" >"$work/bad-field.json"

# simulate
run simulate-sfc -- simulate --controller $P/sfc-ff.json
run simulate-pd-no-coulomb -- simulate --controller $P/pd-ff-ga.json --scenario $P/scenario-no-coulomb.json
run simulate-json-csv -- simulate --controller $P/sfc-ff.json --csv @OUT@/run.csv --json @OUT@/metrics.json
run simulate-json-stdout -- simulate --controller $P/pd-ff-retuned.json --json -
run simulate-plot -- simulate --controller $P/sfc-ff.json --plot @OUT@/figs
run simulate-puma -- simulate --controller $U/sfc-ff.json --scenario $U/scenario.json
run simulate-paper-dh -- simulate --controller $P/sfc-ff.json --scenario fixtures/paper-dh/scenario.json
# compare
run compare-paper -- compare $P/sfc-ff.json $P/pd-ff-ga.json $P/pd-ff-retuned.json
run compare-json-plot -- compare $P/sfc-ff.json $P/pd-ff-ga.json --json @OUT@/cmp.json --plot @OUT@/figs
run compare-puma -- compare $U/sfc-ff.json $U/pd-ff.json --scenario $U/scenario.json
run compare-paper-rig -- compare $P/sfc-ff.json $P/pd-ff-ga.json $P/pd-ff-retuned.json --scenario fixtures/paper-rig/scenario.json
run simulate-paper-rig-json -- simulate --controller $P/sfc-ff.json --scenario fixtures/paper-rig/scenario.json --json -
run robustness-paper-rig -- robustness --controller $P/sfc-ff.json --controller $P/pd-ff-ga.json --scenario fixtures/paper-rig/scenario.json --tuning fixtures/paper-rig/tuning-robust.json --variants 8 --seed 1000 --json @OUT@/rob.json --plot @OUT@/figs
# eval
run eval-j1 --stdin "$work/eval-points.txt" -- eval --controller $P/sfc-ff.json --joint 1
run eval-j2 --stdin "$work/eval-points.txt" -- eval --controller $P/sfc-ff.json --joint 2
run eval-bad-input --stdin "$work/eval-bad.txt" -- eval --controller $P/sfc-ff.json --joint 1
run eval-bad-joint --stdin "$work/eval-points.txt" -- eval --controller $P/sfc-ff.json --joint 3

# evaluate (the tuner's fitness of genomes)
run evaluate-describe-sfc -- evaluate --describe
run evaluate-pd --stdin "$work/genomes-pd.txt" -- evaluate --controller pd --metrics
run evaluate-pd-decode --stdin "$work/genomes-pd.txt" -- evaluate --controller pd --decode
# check
run check-sfc -- check $P/sfc-ff.json
run check-sfc-uncertainty-json -- check $P/sfc-ff.json --uncertainty 0.1 --json @OUT@/check.json
run check-require-certificate -- check $P/sfc-ff.json --require-certificate
run check-pd -- check $P/pd-ff-ga.json
run check-puma-json -- check $U/sfc-ff.json --scenario $U/scenario.json --uncertainty 0.1 --json -
# dynamics
run dynamics-puma -- dynamics --scenario $U/scenario.json --q "0 0 -1.5708 0 0 0" --qd 0,0,0,0,0,0
run dynamics-paper-json -- dynamics --q "0.3 -0.7" --qd "1 -2" --qdd "0.5 0.1" --json -
run dynamics-bad-length -- dynamics --q "0 0 0" --qd 0,0
# export
run export-fll -- export --controller $P/sfc-ff.json --format fll --out @OUT@/exported
run export-fis -- export --controller $P/sfc-ff.json --format fis --joint 1 --out @OUT@/joint1.fis
run export-c -- export --controller $P/sfc-ff.json --format c --scenario $P/scenario.json --out @OUT@/csrc
run export-c-maps -- export --controller $P/sfc-ff.json --format c --out @OUT@/csrc
run export-pd-refused -- export --controller $P/pd-ff-ga.json --format fll --out @OUT@/x
# plot, report
run plot-j1 -- plot --controller $P/sfc-ff.json --joint 1 --out @OUT@/figs
run report-paper -- report --controller $P/sfc-ff.json $P/pd-ff-ga.json --out @OUT@/report.html
run report-puma -- report --controller $U/sfc-ff.json $U/pd-ff.json --scenario $U/scenario.json --out @OUT@/report.html
# schema
for k in controller scenario tuning problem metrics comparison check dynamics robustness checkpoint pareto-checkpoint; do
  run "schema-$k" -- schema "$k"
done
# tune
run init-puma -- init --scenario $U/scenario.json --out @OUT@/tuning.json
run simulate-ur5-json -- simulate --scenario fixtures/ur5/scenario.json --controller fixtures/ur5/sfc-ff.json --json @OUT@/metrics.json
run dynamics-panda -- dynamics --scenario fixtures/panda/scenario.json --q 0.1,0.2,0.3,-1.5,0.4,1.6,0.5 --qd 0.1,0.1,0.1,0.1,0.1,0.1,0.1 --json -
run tune-default -- tune --quiet --out @OUT@/out
run tune-sfc-small -- tune --quiet --controller sfc --population 16 --generations 5 --seed 7 --threads 1 --out @OUT@/out
run tune-pd-checkpoint -- tune --quiet --controller pd --population 12 --generations 6 --checkpoint @OUT@/ckpt.json --checkpoint-every 2 --out @OUT@/out
run tune-puma -- tune --quiet --scenario $U/scenario.json --tuning $U/tuning.json --out @OUT@/out
run tune-joint2 -- tune --quiet --controller sfc --joint 2 --base $P/sfc-ff.json --population 12 --generations 4 --out @OUT@/out
run tune-pareto -- tune --quiet --controller both --objectives rms_error,rms_torque,saturation --population 8 --generations 3 --checkpoint @OUT@/ckpt.json --out @OUT@/out
run tune-pareto-population -- tune --quiet --controller pd --objectives rms_error,rms_torque --front population --population 8 --generations 3 --out @OUT@/out
run tune-pareto-robust -- tune --quiet --controller pd --scenario fixtures/paper-rig/scenario.json --tuning fixtures/paper-rig/tuning-robust.json --objectives rms_error,robust --population 8 --generations 2 --out @OUT@/out
# error paths
run err-missing-file -- simulate --controller no-such-file.json
run err-truncated -- simulate --controller "$work/truncated.json"
run err-bad-field -- check "$work/bad-field.json"
run err-bad-flag -- simulate --no-such-flag
run err-no-subcommand --
run err-bad-population -- tune --quiet --population 1 --out @OUT@/out

n=$(wc -l <"$got")
if [ "$update" = 1 ]; then
  cp "$got" "$expected"
  echo "battery: wrote $n digests to tests/battery/expected.sha256"
  exit 0
fi
if cmp -s "$got" "$expected"; then
  echo "battery: $n commands, every output byte-identical to tests/battery/expected.sha256"
  echo "$n passed, 0 failed"
  exit 0
fi
echo "battery: outputs differ from tests/battery/expected.sha256:" >&2
diff "$expected" "$got" >&2
bad=$(diff "$expected" "$got" | grep -c '^>')
echo "$((n - bad)) passed, $bad failed"
exit 1
