#!/bin/bash
# stlpy's benchmarks: stackstl's engines against stlpy's MILP encoding on HiGHS
# (scipy.optimize.milp), one run each, on this machine (docs/BENCHMARKS.md "stlpy's
# benchmarks"). Usage: scripts/stlpy_bench.sh [PYTHON] [TIMEOUT_S]  (PYTHON: a Python with
# stlpy and scipy; default /var/tmp/stlpy-venv/bin/python). Prints one markdown row per
# problem and engine: wall time (whole process), verdict, worst-case robustness.
set -u
PY=${1:-/var/tmp/stlpy-venv/bin/python}
LIMIT=${2:-120}
BIN=${STACKSTL:-${CARGO_TARGET_DIR:-target}/release/stackstl}
echo "| problem | engine | wall s | answer | robustness |"
echo "|---|---|---|---|---|"
row() { echo "| $1 | $2 | $3 | $4 | $5 |"; }
for spec in "reach_avoid_t10:reach_avoid --T 10" "narrow_passage_t15:narrow_passage --T 15" \
            "either_or_t13_d2:either_or --T 13 --dwell 2" "multitarget_t10:multitarget --T 10" \
            "door_puzzle_t10_p1:door_puzzle --T 10 --pairs 1" "narrow_passage_t25:narrow_passage --T 25" \
            "either_or_t20_d5:either_or --T 20 --dwell 5" "multitarget_t25:multitarget --T 25" \
            "door_puzzle_t25_p2:door_puzzle --T 25 --pairs 2"; do
  f=${spec%%:*}; args=${spec#*:}
  engines="cegis milp"
  case $f in *t10*|*t13*|*t15*) engines="cegis milp qe";; esac
  for e in $engines; do
    cert=$(mktemp --suffix .json)
    s=$(date +%s.%N)
    timeout $((LIMIT + 30)) "$BIN" synth "problems/stlpy/$f.toml" --engine "$e" --least-violating -q --timeout "$LIMIT" -o "$cert" >/dev/null 2>&1
    t=$(echo "$(date +%s.%N) - $s" | bc)
    ans=$(python3 -c "
import json,sys
try: c=json.load(open('$cert'))
except Exception: print('none|-'); sys.exit()
lv=c.get('least_violating') or {}
w=c.get('worst_case') or lv.get('worst_case')
opt=c.get('optimal') if c.get('worst_case') else lv.get('optimal')
v=c['verdict'] + (' (least-violating)' if lv else '') + (', optimal' if opt else '')
print(v + '|' + (w['leader_robustness'] if w else '-'))")
    row "$f" "stackstl $e" "$(printf %.2f "$t")" "${ans%%|*}" "${ans#*|}"
    rm -f "$cert"
  done
  s=$(date +%s.%N)
  out=$("$PY" scripts/stlpy_convert.py highs $args --time-limit "$LIMIT" 2>/dev/null | tail -1)
  t=$(echo "$(date +%s.%N) - $s" | bc)
  ans=$(echo "$out" | python3 -c "
import json,sys
d=json.loads(sys.stdin.read() or '{}')
st={0:'optimal',1:'limit reached',2:'infeasible'}.get(d.get('status'),'error')
print(st + ' (solve ' + str(d.get('solve_s')) + ' s, ' + str(d.get('binaries')) + ' binaries)|' + str(d.get('rho')))")
  row "$f" "stlpy MILP, HiGHS" "$(printf %.2f "$t")" "${ans%%|*}" "${ans#*|}"
done
