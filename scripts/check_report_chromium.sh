#!/usr/bin/env bash
# Opens the HTML reports of `grade batch` (and of `grade image --html`) in headless Chromium and
# checks that every <img> of every page loaded (complete, naturalWidth > 0); screenshots the
# class index and one student's page for a person to look at.
#
#   scripts/check_report_chromium.sh [OUT_DIR]
#
# Without OUT_DIR it grades the fixture class (fixtures/class) into a temporary folder first.
# Needs chromium (Debian: `apt-get update && apt-get install -y chromium`) and a release build
# (built here if missing). Exit 0 when every image of every page loaded, 1 otherwise, 2 when
# chromium or the reports are missing. Screenshots are left in OUT_DIR/screenshots/.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
chromium="$(command -v chromium || command -v chromium-browser || true)"
if [[ -z "$chromium" ]]; then
    echo "error: chromium not found (apt-get install -y chromium)" >&2
    exit 2
fi
bin="$root/target/release/phong-oracle"
if [[ ! -x "$bin" ]]; then
    (cd "$root" && cargo build --release --quiet)
fi

out="${1:-}"
if [[ -z "$out" ]]; then
    out="$(mktemp -d)/class"
    "$bin" grade batch "$root/fixtures/class/assignment.toml" "$root/fixtures/class/submissions" --out "$out" >/dev/null
    # A single-submission report too (images embedded as data URIs).
    "$bin" grade image --scene "$root/fixtures/class/scenes/sphere_floor.toml" \
        "$root/fixtures/class/submissions/bob/sphere.png" --html "$out/single.html" >/dev/null || true
fi
if [[ ! -f "$out/index.html" ]]; then
    echo "error: $out/index.html not found" >&2
    exit 2
fi

flags=(--headless --no-sandbox --disable-gpu --disable-background-networking
       --disable-component-update --disable-sync --no-first-run
       --allow-file-access-from-files)

# A checker page: every report in an iframe (iframes delay the load event), then one line per
# image. File access between frames needs --allow-file-access-from-files.
pages=(index.html)
for p in "$out"/*/report.html; do pages+=("${p#"$out"/}"); done
[[ -f "$out/single.html" ]] && pages+=(single.html)
checker="$out/.check_images.html"
{
    echo '<!doctype html><html><body>'
    for p in "${pages[@]}"; do echo "<iframe src=\"$p\" width=\"800\" height=\"600\"></iframe>"; done
    cat <<'EOF'
<pre id="result"></pre>
<script>
window.addEventListener('load', () => {
  const lines = [];
  for (const f of document.querySelectorAll('iframe')) {
    let doc;
    try { doc = f.contentDocument; } catch (e) { lines.push('NOACCESS ' + f.getAttribute('src')); continue; }
    if (!doc) { lines.push('NOACCESS ' + f.getAttribute('src')); continue; }
    const imgs = Array.from(doc.images);
    lines.push('PAGE ' + f.getAttribute('src') + ' ' + imgs.length);
    for (const i of imgs) {
      const ok = i.complete && i.naturalWidth > 0;
      const src = i.getAttribute('src');
      lines.push((ok ? 'OK ' : 'BROKEN ') + f.getAttribute('src') + ' ' + (src.startsWith('data:') ? 'data-uri' : src) + ' ' + i.naturalWidth + 'x' + i.naturalHeight);
    }
  }
  document.getElementById('result').textContent = lines.join('\n');
});
</script></body></html>
EOF
} > "$checker"

profile="$(mktemp -d)"
dom="$("$chromium" "${flags[@]}" --user-data-dir="$profile" --virtual-time-budget=10000 --dump-dom "file://$checker" 2>/dev/null)"
rm -rf "$profile"
result="$(printf '%s\n' "$dom" | sed -n '/<pre id="result">/,/<\/pre>/p' | sed 's/<[^>]*>//g')"

shots="$out/screenshots"
mkdir -p "$shots"
for page in index.html bob/report.html; do
    profile="$(mktemp -d)"
    name="$(echo "$page" | tr '/' '_' | sed 's/\.html$//')"
    "$chromium" "${flags[@]}" --user-data-dir="$profile" --hide-scrollbars --virtual-time-budget=5000 \
        --screenshot="$shots/$name.png" --window-size=1400,2000 "file://$out/$page" >/dev/null 2>&1 || true
    rm -rf "$profile"
done

pages_seen="$(printf '%s\n' "$result" | grep -c '^PAGE ' || true)"
ok="$(printf '%s\n' "$result" | grep -c '^OK ' || true)"
bad="$(printf '%s\n' "$result" | grep -E '^(BROKEN|NOACCESS) ' || true)"
printf '%s\n' "$result" | grep '^PAGE ' | sed 's/^/  /'
echo "pages: $pages_seen of ${#pages[@]}; images loaded: $ok"
echo "screenshots: $shots"
if [[ -n "$bad" || "$pages_seen" -ne "${#pages[@]}" || "$ok" -eq 0 ]]; then
    echo "FAIL"
    printf '%s\n' "$bad"
    exit 1
fi
echo "PASS: every image of every page loaded"
