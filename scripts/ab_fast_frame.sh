#!/usr/bin/env bash
# A/B timing of two builds of `examples/fast_frame` on this noisy machine: runs OLD and NEW in
# REPS pairs (15 frames each; which one runs first alternates from pair to pair) and prints each
# one's median and fastest run, the median of the per-pair ratios OLD / NEW and the ratio of the
# fastest runs (> 1: NEW is faster). A run's figure is its median frame where the binary prints
# one (since 2026-12-21: a descheduled frame moves a run's mean, not its median), else its mean.
# Extra arguments go to the example after the frame count, e.g. `phong`, `flat reused`,
# `phong fresh peer`; RAYON_NUM_THREADS=1 in the environment times one thread. AB_OLD_ENV and
# AB_NEW_ENV (space-separated VAR=value words) are set for the OLD and the NEW runs alone: with one
# binary as both, they compare two settings of one build, e.g. the shading loops made for one kind
# of tile against the general loop,
#   AB_OLD_ENV=FAST_FRAME_MIXED_TILES=1 scripts/ab_fast_frame.sh /tmp/b /tmp/b 41 phong reused peer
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
old_env=${AB_OLD_ENV:-}
new_env=${AB_NEW_ENV:-}
# "<mean> ms per frame (mean; median <median> ms, ..." or, from older builds, "<mean> ms per frame (":
# the word after "median" (as scripts/side_by_side.py reads it), else the first.
pick='{ for (i = 1; i < NF; i++) if ($i == "median") { print $(i + 1); exit } print $1 }'
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for i in $(seq "$reps"); do
  # Each pair runs fresh copies of the two binaries, so that no file keeps one placement of its
  # code in physical memory (its page-cache pages) for the whole run. A precaution, not a
  # measured fix: two copies of one binary timed against each other (101 pairs) came out 0.947
  # and 0.973 with each file reused, 0.977 and 1.010 with fresh copies (2026-12-21), which
  # does not separate a file's bias from this machine's noise. The copies take ~0.06 s a pair.
  cp "$old" "$tmp/old.$i"
  cp "$new" "$tmp/new.$i"
  # Which binary runs first alternates from pair to pair: timing one binary twice in each of 15
  # pairs, the first run was the faster by a median 1.2% (2026-12-21), a bias that a fixed
  # order puts wholly on one side.
  # (The settings unquoted on purpose: each VAR=value word is one argument of `env`.)
  if [ $((i % 2)) -eq 1 ]; then
    a=$(env $old_env "$tmp/old.$i" 15 "$@" | awk "$pick")
    b=$(env $new_env "$tmp/new.$i" 15 "$@" | awk "$pick")
  else
    b=$(env $new_env "$tmp/new.$i" 15 "$@" | awk "$pick")
    a=$(env $old_env "$tmp/old.$i" 15 "$@" | awk "$pick")
  fi
  rm -f "$tmp/old.$i" "$tmp/new.$i"
  echo "$a $b"
done | python3 -c '
import statistics as s, sys
r = [tuple(map(float, l.split())) for l in sys.stdin]
a, b = [x for x, _ in r], [y for _, y in r]
print("old %.2f ms (fastest %.2f), new %.2f ms (fastest %.2f), median ratio old/new %.3f, fastest %.3f" % (
    s.median(a), min(a), s.median(b), min(b), s.median(x / y for x, y in r), min(a) / min(b)))'
