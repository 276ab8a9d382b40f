#!/usr/bin/env bash
# Opens the report page in headless Chromium, takes a screenshot, and checks that every image on it
# decoded. Usage: scripts/check_report_page.sh [REPORT_DIR]  (default: out, after `cargo run --release -- report`)
# Installs Debian's chromium if it is missing (root, apt).
set -euo pipefail
dir="${1:-out}"
page="$(cd "$dir" && pwd)/report.html"
[ -f "$page" ] || { echo "no $page: run 'cargo run --release -- report' first" >&2; exit 2; }
if ! command -v chromium >/dev/null 2>&1; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
fi
flags=(--headless --no-sandbox --disable-gpu --disable-background-networking --disable-component-update
       --disable-sync --no-first-run --user-data-dir="$(mktemp -d)" --virtual-time-budget=5000)
chromium "${flags[@]}" --window-size=1400,1800 --screenshot="$dir/report.png" "file://$page" >/dev/null 2>&1
dom=$(chromium "${flags[@]}" --dump-dom "file://$page" 2>/dev/null)
total=$(grep -o 'data-images-total="[0-9]*"' <<<"$dom" | grep -o '[0-9]*' || true)
loaded=$(grep -o 'data-images-loaded="[0-9]*"' <<<"$dom" | grep -o '[0-9]*' || true)
echo "images loaded: ${loaded:-?} of ${total:-?}; screenshot: $dir/report.png"
[ -n "$total" ] && [ "$total" -gt 0 ] && [ "$loaded" = "$total" ]
