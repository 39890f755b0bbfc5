#!/usr/bin/env bash
# Fuzz campaign (docs/RELIABILITY.md): each target in turn, one job at a time, for
# SECS seconds, with explicit per-input time and memory limits. Logs in $LOGS.
#   fuzz/campaign.sh [SECS] [target ...]
set -u
cd "$(dirname "$0")"
SECS=${1:-660}
shift || true
TARGETS=${*:-formula problem plan_trace verify}
# build.rs adds an rpath to the crate's own binaries only, not to these
export LD_LIBRARY_PATH="$PWD/../.deps/z3/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
LOGS=${LOGS:-/var/tmp/stackstl-fuzz-logs}
mkdir -p "$LOGS"
for t in $TARGETS; do
  mkdir -p corpus/$t artifacts/$t
  # verify: Z3 answers in milliseconds, but give each input room for several queries
  case $t in verify) TO=20 ;; *) TO=5 ;; esac
  RUSTC_BOOTSTRAP=1 cargo fuzz run -O $t corpus/$t seeds/$t -- \
    -max_total_time=$SECS -timeout=$TO -rss_limit_mb=2048 -print_final_stats=1 \
    >"$LOGS/$t.log" 2>&1
  echo "$t: exit $?" >>"$LOGS/summary.txt"
done
