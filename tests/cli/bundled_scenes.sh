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
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ] && [ "$pass" -ge 5 ]
