#!/usr/bin/env bash
# Shared regions (docs/BENCHMARKS.md "Regions named by regions"): time and peak memory of
# every command on region chains that multiply when written out, two builds one after
# the other in the same run.
#   scripts/dag_bench.sh BEFORE AFTER [LIMIT_S]
# Chains on problems/small/cooperative_1d.toml: R0 = "x >= -5",
# R{i} = "(R{i-1} | x >= i) & R{i-1}" (2^n copies of R0 written out), leader spec
# F[2,2] x >= 1 & G[0,2] R{n}; and n nested `<->`. A run past LIMIT_S (default 20) is
# killed and shown as such.
set -u
before=$1 after=$2 limit=${3:-20}
here=$(cd "$(dirname "$0")/.." && pwd)
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT

chain() { # levels kind -> path
  python3 - "$here/problems/small/cooperative_1d.toml" "$1" "$2" "$OUT/$2_$1.toml" <<'PY'
import sys
src, n, kind, out = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
t = open(src).read()
if kind == "chain":
    reg = '[regions]\nR0 = "x >= -5"\n' + "".join(
        f'R{i} = "(R{i-1} | x >= {i}) & R{i-1}"\n' for i in range(1, n + 1))
    spec = f"F[2,2] x >= 1 & G[0,2] R{n}"
else:
    f = "x >= 1"
    for i in range(n):
        f = f"(x >= {i} <-> ({f}))"
    reg, spec = "", f"F[2,2] x >= 1 & G[0,2] ({f} | x >= -100)"
t = t.replace('spec = "F[2,2] x >= 1"', f'spec = "{spec}"')
if reg:
    t = t.replace("[leader]", reg + "\n[leader]")
open(out, "w").write(t)
PY
  echo "$OUT/$2_$1.toml"
}

echo '{"leader": [[0], [0]]}' > "$OUT/plan.json"
printf 'x\n0\n1\n2\n' > "$OUT/t.csv"

measure() { # bin args... -> "time s, peak MB" or "killed at L s"
  local bin=$1; shift
  local f="$OUT/time"
  /usr/bin/time -f "%e %M" -o "$f" timeout "$limit" "$bin" "$@" > "$OUT/out" 2>&1
  local rc=$?
  read -r s kb < <(tail -1 "$f")
  if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
    echo "killed at ${limit} s, $((kb / 1024)) MB"
  else
    echo "${s} s, $((kb / 1024)) MB, exit $rc"
  fi
}

echo "| problem | command | before | after |"
echo "|---|---|---|---|"
for row in "chain 16" "chain 20" "chain 24" "iff 20" "iff 30"; do
  set -- $row
  p=$(chain "$2" "$1")
  for cmd in "parse" "check PLAN" "synth -q" "synth -q --engine qe" "synth -q --engine milp --max-iters 3" "robustness --trace TRACE --subformulas"; do
    args=()
    for w in $cmd; do
      case $w in
        PLAN) args+=("$OUT/plan.json") ;;
        TRACE) args+=("$OUT/t.csv") ;;
        *) args+=("$w") ;;
      esac
    done
    first=${args[0]}; rest=("${args[@]:1}")
    b=$(measure "$before" "$first" "$p" "${rest[@]}")
    a=$(measure "$after" "$first" "$p" "${rest[@]}")
    echo "| $1 $2 | \`$cmd\` | $b | $a |"
  done
done
