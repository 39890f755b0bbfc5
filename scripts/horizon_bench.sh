#!/usr/bin/env bash
# Time and peak memory against the horizon and the window (docs/BENCHMARKS.md "Long
# horizons"): robustness of a trace, check of a plan, synth under --timeout, for two
# builds measured in the same run.
# Usage: scripts/horizon_bench.sh BEFORE_BIN AFTER_BIN [T=10] [OUT=/tmp/stackstl-horizon-bench]
# Prints a Markdown table. A run is stopped after 6*T seconds (`killed`).
set -euo pipefail
BEFORE=$1; AFTER=$2; T=${3:-10}; OUT=${4:-/tmp/stackstl-horizon-bench}
mkdir -p "$OUT"
problem() { # N SPEC
  cat <<TOML
name = "long-1d"
horizon = $1

[system]
state = ["x"]
leader_inputs = ["uL"]
follower_inputs = ["uF"]
A = [[1]]
B_leader = [[1]]
B_follower = [[1]]
initial = [0]

[bounds]
state = { x = [-100, 100] }
leader = { uL = [-1, 1] }
follower = { uF = [-1, 1] }

[leader]
spec = "$2"

[follower]
spec = "G[1,1] x >= -100"
TOML
}
measure() { # BIN ARGS... -> "time s, peak MB (exit)"
  local f="$OUT/time.txt" rc
  set +e
  /usr/bin/time -f "%e %M" -o "$f" timeout $((6 * T)) "$@" > /dev/null 2>&1
  rc=$?
  set -e
  read -r secs kb < <(tail -1 "$f")
  if [ "$rc" = 124 ]; then echo "killed at ${secs} s, $((kb / 1024)) MB"; else echo "${secs} s, $((kb / 1024)) MB (exit $rc)"; fi
}
echo "| command | N | window w | before | after |"
echo "|---|---|---|---|---|"
for n in 100 1000 10000; do
  for w in 10 $((n / 2)); do
    spec="G[0,$((n - w))] F[0,$w] x >= -10"
    p="$OUT/long_${n}_$w.toml"; problem "$n" "$spec" > "$p"
    python3 -c "
import random; random.seed(1); x=0; print('x')
for t in range($n + 1): print(x); x = max(-100, min(100, x + random.choice((-1, 0, 1))))" > "$OUT/trace_$n.csv"
    python3 -c "import json; json.dump({'leader': [['0']] * $n}, open('$OUT/plan_$n.json', 'w'))"
    for cmd in robustness check synth; do
      case $cmd in
        robustness) args=(robustness "$p" --trace "$OUT/trace_$n.csv") ;;
        check) args=(check "$p" "$OUT/plan_$n.json" --timeout "$T") ;;
        synth) [ "$w" = 10 ] || continue; args=(synth "$p" --timeout "$T" -q) ;;
      esac
      b=$(measure "$BEFORE" "${args[@]}"); a=$(measure "$AFTER" "${args[@]}")
      label="\`$cmd\`"; [ "$cmd" = robustness ] || label="\`$cmd --timeout $T\`"
      echo "| $label | $n | $w | $b | $a |"
    done
  done
done
