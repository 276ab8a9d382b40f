#!/usr/bin/env bash
# A/B timing of two builds of `examples/fast_frame` on this noisy machine: runs OLD and NEW
# alternately REPS times (15 frames each) and prints each one's median and the median of the
# per-pair ratios OLD / NEW (> 1: NEW is faster). Extra arguments go to the example after the
# frame count, e.g. `phong`, `flat reused`, `phong fresh peer`.
#
#   cargo build --release --example fast_frame && cp target/release/examples/fast_frame /tmp/new
#   scripts/ab_fast_frame.sh /tmp/old /tmp/new 5 phong
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 OLD_BINARY NEW_BINARY REPS [fast_frame args...]" >&2
  exit 2
fi
old=$1 new=$2 reps=$3
shift 3
for _ in $(seq "$reps"); do
  a=$("$old" 15 "$@" | awk '{print $1}')
  b=$("$new" 15 "$@" | awk '{print $1}')
  echo "$a $b"
done | python3 -c '
import statistics as s, sys
r = [tuple(map(float, l.split())) for l in sys.stdin]
print("old %.2f ms, new %.2f ms, median ratio old/new %.3f" % (
    s.median(a for a, _ in r), s.median(b for _, b in r), s.median(a / b for a, b in r)))'
