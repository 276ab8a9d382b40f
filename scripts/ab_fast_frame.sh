#!/usr/bin/env bash
# A/B timing of two builds of `examples/fast_frame` on this noisy machine: runs OLD and NEW in
# REPS pairs (15 frames each; which one runs first alternates from pair to pair) and prints each
# one's median and fastest run, the median of the per-pair ratios OLD / NEW and the ratio of the
# fastest runs (> 1: NEW is faster).
# Extra arguments go to the example after the frame count, e.g. `phong`, `flat reused`,
# `phong fresh peer`; RAYON_NUM_THREADS=1 in the environment times one thread.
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
for i in $(seq "$reps"); do
  # Which binary runs first alternates from pair to pair: timing one binary twice in each of 15
  # pairs, the first run was the faster by a median 1.2% (2026-12-21), a bias that a fixed
  # order puts wholly on one side.
  if [ $((i % 2)) -eq 1 ]; then
    a=$("$old" 15 "$@" | awk '{print $1}')
    b=$("$new" 15 "$@" | awk '{print $1}')
  else
    b=$("$new" 15 "$@" | awk '{print $1}')
    a=$("$old" 15 "$@" | awk '{print $1}')
  fi
  echo "$a $b"
done | python3 -c '
import statistics as s, sys
r = [tuple(map(float, l.split())) for l in sys.stdin]
a, b = [x for x, _ in r], [y for _, y in r]
print("old %.2f ms (fastest %.2f), new %.2f ms (fastest %.2f), median ratio old/new %.3f, fastest %.3f" % (
    s.median(a), min(a), s.median(b), min(b), s.median(x / y for x, y in r), min(a) / min(b)))'
