#!/usr/bin/env bash
# Every shipped problem under two builds (docs/BENCHMARKS.md "Proofs as fast as plans"):
# the default `synth` with --timeout T, one run each, the builds one after the other;
# prints a line per problem where the verdict, the certified cost or the claims differ,
# and a closing count.
# Usage: scripts/shipped_compare.sh BEFORE_BIN AFTER_BIN [T=60] [OUT=/tmp/stackstl-shipped]
# (ENGINE=milp or ENGINE=qe: that engine's `synth` instead of the default's)
set -uo pipefail
BEFORE=$1; AFTER=$2; T=${3:-60}; OUT=${4:-/tmp/stackstl-shipped}
mkdir -p "$OUT"
here=$(cd "$(dirname "$0")/.." && pwd)
n=0; differ=0
for f in "$here"/problems/small/*.toml "$here"/problems/tiny/*.toml "$here"/problems/paper/*.toml \
         "$here"/problems/plain/*.toml "$here"/problems/scaling/double_integrator_h*.toml; do
  grep -q '{[A-Za-z_]*}' "$f" && continue   # a family or a sweep template: not a problem on its own
  name=$(basename "$f" .toml)
  for b in before after; do
    bin=$BEFORE; [ $b = after ] && bin=$AFTER
    "$bin" synth "$f" --timeout "$T" ${ENGINE:+--engine "$ENGINE"} --json -q > "$OUT/$name-$b.json" 2>/dev/null
  done
  n=$((n + 1))
  line=$(python3 - "$OUT/$name-before.json" "$OUT/$name-after.json" "$name" <<'PY'
import json, sys
from fractions import Fraction
def load(p):
    try:
        return json.load(open(p))
    except Exception:
        return {}
b, a, name = load(sys.argv[1]), load(sys.argv[2]), sys.argv[3]
def cost(c):
    w = c.get("worst_case") or {}
    return Fraction(w["cost"]) if w.get("cost") else None
keys = [("verdict", lambda c: c.get("verdict")), ("cost", cost),
        ("optimal", lambda c: c.get("optimal")), ("cost_bound", lambda c: c.get("cost_bound"))]
diffs = [f"{k}: {f(b)} -> {f(a)}" for k, f in keys if f(b) != f(a)]
if diffs:
    cb, ca = cost(b), cost(a)
    worse = cb is not None and (ca is None or ca > cb)
    print(f"{name}: {'WORSE ' if worse else ''}{'; '.join(diffs)}")
PY
)
  if [ -n "$line" ]; then echo "$line"; differ=$((differ + 1)); fi
done
echo "$n problems, $differ differ"
