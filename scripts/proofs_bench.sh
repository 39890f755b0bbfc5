#!/usr/bin/env bash
# Proofs against plans (docs/BENCHMARKS.md "Proofs"): for two builds measured in the same
# run, each row's default `synth` (one run; its --timeout below), with what its
# certificate proves: the certified margin, the proven margin bound, the proven cost
# bound and the gap, and the time.
# Usage: scripts/proofs_bench.sh BEFORE_BIN AFTER_BIN [OUT=/tmp/stackstl-proofs-bench]
# Prints a Markdown table, one line per row and build. ONLY=REGEX runs the rows whose name
# matches (e.g. ONLY='case 1|pursuit').
set -euo pipefail
BEFORE=$1; AFTER=$2; OUT=${3:-/tmp/stackstl-proofs-bench}
mkdir -p "$OUT"
here=$(cd "$(dirname "$0")/.." && pwd)
. "$here/scripts/common.sh"
rows=(
  "case 1 cooperative (always)|$here/problems/paper/double_integrator.toml|cooperative|300"
  "case 1 cooperative (when-played)|$here/problems/paper/double_integrator_when_played.toml|cooperative|300"
  "pursuit_di N = 25|$(family 25)|auto|60"
  "pursuit_di N = 50|$(family 50)|auto|60"
  "h50 cooperative|$here/problems/scaling/double_integrator_h50.toml|cooperative|120"
  "h100 cooperative|$here/problems/scaling/double_integrator_h100.toml|cooperative|300"
  "multi-agent antagonistic|$here/problems/paper/multi_agent.toml|antagonistic|120"
)
echo "| row | build | verdict | certified margin | margin bound | cost | cost bound | gap | iterations | time |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for row in "${rows[@]}"; do
  IFS='|' read -r name file solution t <<< "$row"
  [[ -n "${ONLY:-}" && ! "$name" =~ $ONLY ]] && continue
  for b in before after; do
    bin=$BEFORE; [ $b = after ] && bin=$AFTER
    cert="$OUT/$b-$(echo "$name" | tr -c 'a-z0-9' '_').json"
    start=$(date +%s.%N)
    set +e
    "$bin" synth "$file" --solution "$solution" --timeout "$t" -o "$cert" > /dev/null 2>&1
    set -e
    secs=$(echo "$(date +%s.%N) - $start" | bc)
    python3 - "$cert" "$name" "$b" "$secs" <<'PY'
import json, sys
from fractions import Fraction
cert, name, build, secs = sys.argv[1:]
try:
    c = json.load(open(cert))
except Exception:
    print(f"| {name} | {build} | (no certificate) | | | | | | | {float(secs):.1f} s |"); sys.exit()
def q(s):
    return None if s is None else Fraction(s)
def txt(f):
    if f is None:
        return "–"
    return str(f) if f.denominator <= 1000 else f"{float(f):.6f}"
w = c.get("worst_case") or {}
rob, cost = q(w.get("leader_robustness")), q(w.get("cost"))
mb, cb = q(c.get("margin_bound")), q(c.get("cost_bound"))
mark = lambda ok: " **proven optimal**" if ok else ""
gap = "–" if cb is None or cost is None else ("0" if cost == cb else f"{float(cost - cb):.2e}")
its = c.get("stats", {}).get("iterations", "–")
print(f"| {name} | {build} | {c['verdict']} | {txt(rob)} | {txt(mb)}{mark(c.get('margin_optimal'))} "
      f"| {txt(cost)} | {txt(cb)}{mark(c.get('optimal'))} | {gap} | {its} | {float(secs):.1f} s |")
PY
  done
done
