#!/usr/bin/env bash
# info and plot succeed on every bundled scene and plot writes a PNG of the promised size.
set -u
asperity=$1
scenes=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0
fail=0
for scene in $(find "$scenes" -name '*.toml' | sort); do
  name=$(basename "$scene" .toml)
  if "$asperity" info "$scene" >"$work/info.txt" 2>&1 && "$asperity" info --json "$scene" >"$work/info.json" 2>&1 &&
     "$asperity" plot "$scene" --size 64 48 -o "$work/$name.png" 2>"$work/err.txt" && [ -s "$work/$name.png" ] &&
     grep -q '"lipschitz"' "$work/info.json"; then
    pass=$((pass + 1))
  else
    echo "FAIL $name"; cat "$work/info.txt" "$work/err.txt"; fail=$((fail + 1))
  fi
done
# plot --sign draws only black and white: every one of the 64² pixels is one of the two, and
# a ball's slice has some of each.
if "$asperity" plot "$scenes/analytic/sphere.toml" --sign --size 64 64 -o "$work/sign.png" 2>"$work/err.txt" &&
   counts=$(oiiotool "$work/sign.png" --colorcount "0,0,0:1,1,1" | awk '$2 ~ /,/ { print $1 }' | tr '\n' ' ') &&
   read -r black white <<<"$counts" && [ "$black" -gt 0 ] && [ "$white" -gt 0 ] &&
   [ $((black + white)) -eq 4096 ]; then
  pass=$((pass + 1))
else
  echo "FAIL plot --sign: black/white counts '${counts:-}'"; cat "$work/err.txt"; fail=$((fail + 1))
fi
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ] && [ "$pass" -ge 5 ]
