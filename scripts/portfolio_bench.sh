#!/usr/bin/env bash
# The qe portfolio per problem (docs/BENCHMARKS.md "The qe portfolio"): `synth --engine qe`
# with each solver alone and all of them raced, one run each, the same --timeout; what the
# certificate holds (verdict, margin bracket), the time, and how many queries each solver
# answered first.
# Usage: scripts/portfolio_bench.sh BIN [T=60] [OUT=/tmp/stackstl-portfolio-bench]
set -euo pipefail
BIN=$1; T=${2:-60}; OUT=${3:-/tmp/stackstl-portfolio-bench}
mkdir -p "$OUT"
here=$(cd "$(dirname "$0")/.." && pwd)
. "$here/scripts/common.sh"
rows=(
  "cooperative_1d|$here/problems/small/cooperative_1d.toml|auto"
  "chase_2d|$here/problems/small/chase_2d.toml|auto"
  "auto_antagonistic_hidden|$here/problems/small/auto_antagonistic_hidden.toml|auto"
  "antagonistic_paths_1d|$here/problems/tiny/antagonistic_paths_1d.toml|auto"
  "pursuit_di N = 8|$(family 8)|cooperative"
  "pursuit_di N = 16|$(family 16)|cooperative"
  "case 1 antagonistic|$here/problems/paper/double_integrator.toml|antagonistic"
  "case 1 cooperative|$here/problems/paper/double_integrator.toml|cooperative"
)
echo "| problem | solution | portfolio | verdict | margin bracket | queries answered first | time |"
echo "|---|---|---|---|---|---|---|"
for row in "${rows[@]}"; do
  IFS='|' read -r name file solution <<< "$row"
  for pf in z3 cvc5 yices all; do
    cert="$OUT/$(echo "$name-$pf" | tr -c 'a-z0-9' '_').json"
    start=$(date +%s.%N)
    set +e
    "$BIN" synth "$file" --engine qe --solution "$solution" --portfolio "$pf" --timeout "$T" -o "$cert" > /dev/null 2>&1
    set -e
    secs=$(echo "$(date +%s.%N) - $start" | bc)
    python3 - "$cert" "$name" "$solution" "$pf" "$secs" <<'PY'
import json, sys
from collections import Counter
cert, name, solution, pf, secs = sys.argv[1:]
try:
    c = json.load(open(cert))
except Exception:
    print(f"| {name} | {solution} | {pf} | (no certificate) | | | {float(secs):.1f} s |"); sys.exit()
b = c.get("margin_bracket")
bracket = "–" if not b else (b["lo"] if b.get("hi") == b["lo"] else f"[{b['lo']}, {b.get('hi') or '?'})")
qs = c.get("bisection", [])
first = Counter(q.get("solver") or ("z3" if pf == "z3" and q["answer"] != "unknown" else "none") for q in qs)
words = ", ".join(f"{k} {v}" for k, v in sorted(first.items()))
print(f"| {name} | {solution} | {pf} | {c['verdict']} | {bracket} | {words} | {float(secs):.1f} s |")
PY
  done
done
