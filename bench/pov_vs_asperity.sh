#!/usr/bin/env bash
# POV-Ray (on the exact exported functions) against asperity's sphere and POV-compatible
# tracers, every bundled scene at 256², one after another on this machine. Run from the
# repository root after building: bench/pov_vs_asperity.sh [size]
set -u
cd "$(dirname "$0")/.."
size=${1:-256}
a=$PWD/build/harness/asperity
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
printf "%-26s %10s %10s %12s %12s\n" scene pov_trace_s pov_cpu_s asp_sphere_s asp_pov_s
for s in "$OLDPWD"/scenes/*.toml "$OLDPWD"/scenes/analytic/*.toml; do
  n=$(basename "$s" .toml)
  $a export pov $s -o . --size $size $size --mode shaded --render 2> pov.log || { echo "$n: not exported"; continue; }
  pt=$(grep -oP 'trace \K[\d.]+' pov.log); pc=$(grep -oP ', \K[\d.]+(?= CPU-s)' pov.log)
  at=$($a render $s --size $size $size -q -o $n.exr 2>&1 | grep -oP ', \K[\d.]+(?= s on)')
  ap=$($a render $s --size $size $size --tracer pov -q -o $n-pov.exr 2>&1 | grep -oP ', \K[\d.]+(?= s on)')
  printf "%-26s %10s %10s %12s %12s\n" $n $pt $pc $at $ap
done
