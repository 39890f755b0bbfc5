#!/usr/bin/env bash
# The closed loop against the open-loop guarantee (docs/BENCHMARKS.md "The closed loop"):
# every problem and follower policy, one `stackstl mpc` run each, per-commitment --timeout T.
# Usage: scripts/mpc_bench.sh [T=10] [OUT=/tmp/stackstl-mpc-bench]   (from the checkout)
# Prints a Markdown table: open-loop guarantee (step 0's certified worst case), the lowest and
# the last certified margin along the run, the played leader robustness, the gain (played −
# guaranteed), how many steps kept the previous tail, the wall time.
set -euo pipefail
T=${1:-10}
OUT=${2:-/tmp/stackstl-mpc-bench}
BIN=${STACKSTL:-${CARGO_TARGET_DIR:-target}/release/stackstl}
mkdir -p "$OUT"
# the scaling problems are templates ({N}): one concrete horizon each
for f in pursuit_1d pursuit_di; do
  sed 's/{N}/10/g; s/^horizon = .*/horizon = 10/' problems/scaling/$f.toml > "$OUT/${f}_n10.toml"
done
# problem|solution|policies
cases=(
  "problems/paper/double_integrator.toml|auto|worst random adversarial"
  "problems/paper/double_integrator.toml|cooperative|worst"
  "problems/paper/double_integrator_when_played.toml|cooperative|worst random adversarial"
  "problems/paper/multi_agent.toml|auto|worst"
  "$OUT/pursuit_1d_n10.toml|auto|worst random adversarial"
  "$OUT/pursuit_di_n10.toml|auto|worst random adversarial"
  "problems/scaling/double_integrator_h50.toml|auto|worst"
)
echo "| problem | solution | policy | open-loop guarantee | lowest / last certified margin | played ρ(φL) | gain | tails kept | time |"
echo "|---|---|---|---|---|---|---|---|---|"
for c in "${cases[@]}"; do
  IFS='|' read -r prob sol pols <<< "$c"
  for pol in $pols; do
    name=$(basename "$prob" .toml)-$sol-$pol
    extra=(); [ "$pol" = random ] && extra=(--seed 1)
    start=$(date +%s.%N)
    set +e
    "$BIN" mpc "$prob" --solution "$sol" --follower-policy "$pol" "${extra[@]}" --timeout "$T" \
      --out "$OUT/$name" -q --json > "$OUT/$name.json" 2> "$OUT/$name.err"
    rc=$?
    set -e
    end=$(date +%s.%N)
    python3 - "$OUT/$name.json" "$prob" "$sol" "$pol" "$rc" "$start" "$end" <<'PY'
import json, sys
from fractions import Fraction as F
path, prob, sol, pol, rc, t0, t1 = sys.argv[1:]
try:
    d = json.load(open(path))
except Exception:
    print(f"| {prob} | {sol} | {pol} | (no run: exit {rc}) | | | | | |"); sys.exit()
ms = [F(s["margin"]) for s in d["steps"] if s["margin"] is not None]
f = lambda x: f"{float(x):.4f}"
ol = F(d["open_loop_margin"]) if d["open_loop_margin"] else None
pl = d["played"]["leader_robustness"] if d["played"] else None
gain = f"{float(F(pl) - ol):+.4f}" if pl not in (None, "inf", "-inf") and ol is not None else "–"
kept = sum(1 for s in d["steps"] if s["warm_start"] and s["warm_start"]["kept"])
stop = "" if d["stop"]["status"] == "completed" else f" ({d['stop']['status']} at step {d['stop']['step']})"
name = prob.split("/")[-1]
print(f"| {name} | {sol} | {pol} | {f(ol) if ol is not None else '–'} | "
      f"{f(min(ms)) if ms else '–'} / {f(ms[-1]) if ms else '–'} | {f(F(pl)) if pl not in (None,'inf','-inf') else pl}{stop} | "
      f"{gain} | {kept}/{len(d['steps']) - 1} | {float(t1) - float(t0):.0f} s |")
PY
  done
done
