#!/usr/bin/env bash
# What `check` costs beside the renderer it runs: 1,000 cases of the default profile at 64 x 64
# with the project's own fast path as the external renderer, the time per case split into
# generation, the reference, the renderer's process and the comparison, and the renderer's bare
# process start-up (`phong-oracle --version`) for scale.
#
#   scripts/bench_check.sh [CASES] [BINARY]      (defaults: 1000, target/release/phong-oracle)
set -euo pipefail
cd "$(dirname "$0")/.."
cases=${1:-1000}
bin=${2:-target/release/phong-oracle}
[ -x "$bin" ] || cargo build --release
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cat > "$work/p64.toml" <<'PROFILE'
description = "the standard profile at 64 x 64"
width = [64, 64]
height = [64, 64]
objects = [1, 4]
max_triangles = 48
hard_cases = []
PROFILE
"$bin" check --cases "$cases" --profile "$work/p64.toml" --jobs "$(nproc)" --out "$work/out" \
    --renderer "$bin render {scene} -o {out} --renderer fast" --json > "$work/report.json" || true
python3 - "$work/report.json" "$bin" <<'PY'
import json, subprocess, sys, time
r = json.load(open(sys.argv[1]))
t = r["time_per_case_ms"]
runs = 50
start = time.perf_counter()
for _ in range(runs):
    subprocess.run([sys.argv[2], "--version"], stdout=subprocess.DEVNULL, check=True)
startup = (time.perf_counter() - start) / runs * 1e3
oracle = t["generate"] + t["reference"] + t["compare"]
print(f"cases {r['cases']}, passed {r['passed']}, wall {r['wall_seconds']:.1f} s on {r['jobs']} jobs")
print("per case (ms): generate {generate:.2f}, reference {reference:.2f}, renderer {renderer:.2f}, compare {compare:.2f}".format(**t))
print(f"oracle's share {oracle:.2f} ms per case; renderer process start-up alone {startup:.2f} ms")
PY
