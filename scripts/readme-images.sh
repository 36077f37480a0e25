#!/usr/bin/env bash
# Regenerates the pictures in docs/images that the README shows (8-bit PNG, via oiiotool).
# Usage: scripts/readme-images.sh   (after building into build/)
set -euo pipefail
cd "$(dirname "$0")/.."
a=build/cli/asperity
img=docs/images
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
small() { oiiotool "$1" -d uint8 -o "$2"; }  # 16-bit linear PNG -> 8-bit for the web

for s in figure1-circle-distances blend-degree-study figure3-sphere-tracing figure2-gasket figure4-leaf-stem; do
  $a plot scenes/$s.toml -o "$tmp/$s.png" && small "$tmp/$s.png" "$img/$s-plot.png"
done
# Figure 4's blow-up: the blend where the leaf meets the stem.
$a plot scenes/figure4-leaf-stem.toml --field blended --region -0.15 -0.15 0.15 0.15 --size 300 300 -o "$tmp/f4z.png" &&
  small "$tmp/f4z.png" "$img/figure4-blend-blowup.png"
$a plot scenes/figure5-ramiform.toml --size 200 276 -o "$tmp/f5.png" && small "$tmp/f5.png" "$img/figure5-ramiform-slice.png"

$a render scenes/hypertexture-sphere.toml --size 384 384 -q -o "$tmp/ht.png"
$a render scenes/figure5-ramiform.toml --field smooth --size 384 384 -q -o "$tmp/f5s.png"
$a render scenes/figure5-ramiform.toml --size 384 384 -q -o "$tmp/f5b.png"
oiiotool "$tmp/ht.png" "$tmp/f5s.png" "$tmp/f5b.png" --mosaic 3x1 -d uint8 -o "$img/renders-hypertexture-figure5.png"
for k in 0 1 2 3; do
  $a render scenes/figure6-fir-branch.toml --set octaves=$k --size 256 256 -q -o "$tmp/f6-$k.png"
done
oiiotool "$tmp"/f6-0.png "$tmp"/f6-1.png "$tmp"/f6-2.png "$tmp"/f6-3.png --mosaic 4x1 -d uint8 \
  -o "$img/renders-figure6.png"
# Where blends add material (the ball on the slab by the three blends), and Figure 6's grain:
# the paper's two barks and junction_bark's one, each with the cross-hatch measure's map.
$a info scenes/blend-fillets.toml --blends --blend-grid 192 --blend-images "$tmp" > /dev/null
small "$tmp/blend-fillets-blends-heat.png" "$img/blend-fillets-heat.png"
for s in figure6-fir-branch figure6-following-grain; do
  $a render scenes/$s.toml --spp 4 -q -o "$tmp/$s.png"
  oiiotool "$tmp/$s.png" --pattern constant:color=1,1,1,1 512x512 4 --over --ch R,G,B \
    --cut 400x400+60+60 --resize 320x320 -o "$tmp/$s-top.png"
  $a info scenes/$s.toml --blends --blend-images "$tmp" > /dev/null
  oiiotool "$tmp/$s-blend1-hatch.png" --cut 240x240+120+110 --resize 320x320 -o "$tmp/$s-map.png"
done
oiiotool "$tmp"/figure6-fir-branch-top.png "$tmp"/figure6-following-grain-top.png \
  "$tmp"/figure6-fir-branch-map.png "$tmp"/figure6-following-grain-map.png --mosaic:pad=4 2x2 \
  -d uint8 -o "$img/figure6-following-grain.png"
for p in 1 2 4 8; do
  $a render scenes/blend-degree-study.toml --set p=$p --size 240 192 -q -o "$tmp/blend-$p.png"
done
oiiotool "$tmp"/blend-1.png "$tmp"/blend-2.png "$tmp"/blend-4.png "$tmp"/blend-8.png --mosaic 4x1 -d uint8 \
  -o "$img/renders-blend-degree-study.png"
for s in figure4-leaf-stem sierpinski-tetrahedron menger-sponge; do
  $a render scenes/$s.toml --size 256 256 -q -o "$tmp/$s.png"
done
oiiotool "$tmp/figure4-leaf-stem.png" "$tmp/sierpinski-tetrahedron.png" "$tmp/menger-sponge.png" --mosaic 3x1 -d uint8 \
  -o "$img/renders-linear-fractals.png"
ls -l "$img"

# The harness report (run scripts/demo.sh first): its top, the summary and the first scenes.
if [ -f report/index.html ]; then
  scripts/screenshot-report.sh report/index.html "$tmp/report.png" 1280 1500
  oiiotool "$tmp/report.png" --resize 1024x0 -o "$img/harness-report.png"
fi
