#!/usr/bin/env bash
# Opens a harness report in headless Chromium and saves a screenshot of it; fails when the
# page logs anything to its console or refers to an image that is not there.
#   scripts/screenshot-report.sh report/index.html report.png [WIDTH HEIGHT]
set -euo pipefail
page=$1
shot=$2
width=${3:-1280}
height=${4:-1600}
[ -f "$page" ] || { echo "screenshot-report: no such page: $page" >&2; exit 2; }
dir=$(cd "$(dirname "$page")" && pwd)

# Every image the page shows must exist (Chromium does not log a missing <img> here).
missing=0
while IFS= read -r src; do
  if [ ! -f "$dir/$src" ]; then echo "screenshot-report: $page shows $src, which does not exist" >&2; missing=1; fi
done < <(grep -o 'src="[^"]*"' "$page" | sed 's/^src="//; s/"$//')
[ "$missing" -eq 0 ] || exit 1

profile=$(mktemp -d)
log=$(mktemp)
trap 'rm -rf "$profile" "$log"' EXIT
tmp_shot="$(dirname "$shot")/.$(basename "$shot").tmp.png"
# --no-sandbox: CI runs as root, where Chromium's sandbox refuses to start.
chromium --headless=new --no-sandbox --disable-gpu --hide-scrollbars --user-data-dir="$profile" \
  --window-size="$width,$height" --enable-logging=stderr --v=0 \
  --screenshot="$tmp_shot" "file://$dir/$(basename "$page")" >"$log" 2>&1 || {
  echo "screenshot-report: chromium failed:" >&2; tail -5 "$log" >&2; exit 1; }
if grep -q 'CONSOLE' "$log"; then
  echo "screenshot-report: the page logged to its console:" >&2
  grep 'CONSOLE' "$log" >&2
  rm -f "$tmp_shot"
  exit 1
fi
[ -s "$tmp_shot" ] || { echo "screenshot-report: no screenshot written" >&2; exit 1; }
mv "$tmp_shot" "$shot"
echo "screenshot-report: $shot"
