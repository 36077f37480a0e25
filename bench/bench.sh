#!/usr/bin/env bash
# The cross-renderer benchmark: in one run on this machine, every benchmark scene at N² in
# normal mode with asperity's tracers and with POV-Ray (the exact exported functions, and for
# the hypertextures POV-Ray's own isosurface with its built-in noise as a speed reference),
# and the hypertexture exported to a VDB at 1/512 of its bounds. Prints a table of wall time,
# CPU time, field evaluations per pixel and coverage agreement with the reference image
# (asperity's per-ray double-precision sphere tracer), with the ratio to POV-Ray's time.
# asperity's tracers run three times each (medians); the reference and POV-Ray once.
#   bench/bench.sh [-s N] [-o DIR] [-P] [scene.toml ...] (after building into build/)
#   bench/bench.sh -v [-s N] [-o DIR] [scene.toml]      volumes instead (below)
#   bench/bench.sh -m MODELS [-s N] [-o DIR]            Fidget's models instead (below)
# Default N = 512; DIR keeps the images and bench/results.md-style table (default: a
# temporary folder, removed). Slow: POV-Ray takes minutes on the exact noise, and on the
# linear fractals (scenes with an ifs_distance) so long that it renders them at N/2 and its
# times are scaled by the pixel count (×4, said in the table). -P skips POV-Ray (to time
# another build's asperity alone). A fractal scene's line also gives asperity's time per
# field evaluation (render CPU s ÷ evaluations), and the sponge's level-set export at
# bounds/256 is timed.
# With -v: the scene's medium (default: the 4-octave hypertexture's soft shell) at N² in the
# three renderers in one run — asperity's volume render (median of 3), POV-Ray's media (a df3
# of 256 samples, 32 media samples, all cores), Blender's Principled Volume (voxel = bounds /
# 256, 64 samples) — with each one's time and its colour PSNR against asperity's.
# With -m: MODELS is a folder holding prospero.vm and bear.vm (mkeeter/fidget's models/, not
# bundled), each read through import_vm: its load (asperity info, which also bounds it), a
# 1024² plot of Prospero's z = 0 slice and its sign image (whole processes, and in process
# from eval_bench), and the bear head (its field divides by a plane through the bounds,
# 0.1/x: no global Lipschitz bound) at N² with its default tracer, the march (tile-culled with
# region pruning, per ray without), and at up to 128² with the segment tracer (local bounds),
# each with region pruning and without.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
asp=${ASPERITY:-$root/build/cli/asperity}  # ASPERITY: another build's binary
size=512 keep="" volume="" models="" no_pov=""
while [ $# -gt 0 ]; do
  case "$1" in
    -s) size=$2; shift 2 ;;
    -v) volume=1; shift ;;
    -m) models=$(cd "$2" && pwd); shift 2 ;;
    -o) keep=$2; shift 2 ;;
    -P) no_pov=1; shift ;;
    -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
    *) break ;;
  esac
done
scenes=("$@")
[ ${#scenes[@]} -gt 0 ] || scenes=("$root/scenes/hypertexture-sphere.toml" "$root/bench/scenes/hypertexture8.toml"
  "$root/scenes/figure5-ramiform.toml" "$root/scenes/figure6-fir-branch.toml" "$root/scenes/menger-sponge.toml"
  "$root/scenes/sierpinski-tetrahedron.toml" "$root/scenes/figure4-leaf-stem.toml")
[ -x "$asp" ] || { echo "bench: build first (cmake --build build)" >&2; exit 2; }
if [ -n "$keep" ]; then mkdir -p "$keep"; work=$(cd "$keep" && pwd); else work=$(mktemp -d); trap 'rm -rf "$work"' EXIT; fi
pixels=$((size * size))
rows=$work/rows.tsv
: > "$rows"

# timed NAME CMD...: runs CMD, records wall and CPU seconds (user + system) of the process.
timed() {
  local log=$work/$1.log; shift
  /usr/bin/time -f '%e %U %S' -o "$work/time" "$@" > "$log" 2>&1 || { echo "bench: failed: $*" >&2; tail -5 "$log" >&2; return 1; }
  read -r wall user sys < "$work/time"
  cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')
}
# median3 NAME CMD...: timed three times; wall, cpu and render seconds (from asperity's own
# line) are each the median of the three.
median3() {
  local name=$1; shift
  local walls=() cpus=() renders=()
  for k in 1 2 3; do
    timed "$name" "$@"
    walls+=("$wall"); cpus+=("$cpu"); renders+=("$(grep -oP ', \K[\d.]+(?= s on)' "$work/$name.log" || echo -)")
  done
  med() { printf '%s\n' "$@" | sort -g | sed -n 2p; }
  wall=$(med "${walls[@]}"); cpu=$(med "${cpus[@]}"); render_s=$(med "${renders[@]}")
}
# agreement REF IMG: the share of pixels whose coverage agrees (asperity compare, which
# exits 1 when the images differ beyond its thresholds: here only the numbers matter).
agreement() {
  { "$asp" compare "$1" "$2" 2>/dev/null || true; } | awk '/^coverage/ { for (i = 1; i <= NF; ++i) if ($(i+1) == "of") { d = $i; n = $(i+2) } }
    END { if (n) printf "%.4f %%", 100 * (1 - d / n); else print "-" }'
}
row() { printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$@" >> "$rows"; }

# Fidget's models (-m): each a scene of one import_vm field.
if [ -n "$models" ]; then
  model_scene() {  # model_scene NAME BOUNDS_MIN BOUNDS_MAX: a scene of MODELS/NAME.vm
    cat > "$work/$1.toml" <<SCENE
[fields]
surface = "import_vm('$models/$1.vm')"
[plot]
min = [-1, -1]
max = [1, 1]
[camera]
eye = [0, 0, 3]
look_at = [0, 0, 0]
fov = 40
[bounds]
min = $2
max = $3
SCENE
  }
  for m in prospero bear; do
    [ -f "$models/$m.vm" ] || { echo "bench: $models/$m.vm not found: skipped" >&2; continue; }
    echo "bench: $m.vm" >&2
    if [ $m = prospero ]; then model_scene $m "[-1, -1, -0.01]" "[1, 1, 0.01]"; else model_scene $m "[-1, -1, -1]" "[1, 1, 1]"; fi
    median3 "$m-load" "$asp" info "$work/$m.toml"
    row "$m.vm" "load and bound (asperity info; median of 3)" "$wall" "$cpu" "-" "-" "-"
    if [ $m = prospero ]; then
      median3 "$m-plot" "$asp" plot "$work/$m.toml" --size 1024 1024 -o "$work/$m.png"
      row "$m.vm" "1024² plot of z = 0 (median of 3)" "$wall" "$cpu" "-" "-" "-"
      median3 "$m-sign" "$asp" plot "$work/$m.toml" --sign --size 1024 1024 -o "$work/$m-sign.png"
      row "$m.vm" "1024² sign image, plot --sign (median of 3)" "$wall" "$cpu" "-" "-" "-"
      # In process, without start-up and image writing: the challenge's own measure.
      bench=$(dirname "$asp")/../bench/eval_bench
      if [ -x "$bench" ]; then
        ASPERITY_MODELS=$models "$bench" --benchmark_filter=Prospero --benchmark_repetitions=3 \
          --benchmark_report_aggregates_only=true --benchmark_format=json 2>/dev/null >"$work/prospero.json"
        for b in BM_ProsperoLoad BM_ProsperoSign/1024/real_time; do
          ms=$(python3 -c 'import json, sys
for r in json.load(open(sys.argv[1]))["benchmarks"]:
    if r["name"] == sys.argv[2] + "_median": print("%.1f" % r["real_time"])' "$work/prospero.json" "$b")
          case $b in
            BM_ProsperoLoad) what="read through import_vm and compiled, in process" ;;
            *) what="1024² sign image, in process on every core (lattice_inside)" ;;
          esac
          row "$m.vm" "$what (eval_bench, median of 3)" "$ms ms" "-" "-" "-" "-"
        done
      fi
    else
      # The default tracer (march: no global bound) at N², then the segment tracer at no more
      # than 128² (it takes ~10 s there).
      small=$((size < 128 ? size : 128))
      for run in "march $size" "march $size --no-pruning" "segment $small" "segment $small --no-pruning"; do
        set -- $run
        t=$1 n=$2 pruning=${3:-} label=$1
        [ "$t" = march ] && label="march (the default)"
        median3 "$m-$t$pruning" "$asp" render "$work/$m.toml" --size $n $n --tracer $t $pruning -q -o "$work/$m-$t.exr"
        row "$m.vm" "${n}² render, $label tracer${pruning:+, $pruning} (median of 3)" "$wall" "$cpu" \
          "$(grep -o '[0-9.]* evaluations/pixel' "$work/$m-$t$pruning.log" | cut -d' ' -f1)" "-" "$render_s"
      done
    fi
  done
  echo
  echo "asperity bench, Fidget's models; $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%d)"
  echo
  echo "| model | what | wall s | CPU s | evaluations/pixel | | render s |"
  echo "|---|---|---|---|---|---|---|"
  awk -F'\t' '{ printf "| %s | %s | %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5, $6, $7 }' "$rows"
  exit 0
fi

# The volume comparison (-v): one scene's medium in the three renderers, the same image.
if [ -n "$volume" ]; then
  s=${scenes[0]:-$root/scenes/hypertexture-sphere.toml}
  n=$(basename "$s" .toml)
  psnr() {  # PSNR (R G B, peak 1) of image $1 against asperity's
    oiiotool "$work/$n-asperity.exr" -ch R,G,B "$1" -ch R,G,B --diff 2>&1 |
      awk '/RMS error/ { printf "%.1f dB", -20 * log($4) / log(10) }'
  }
  echo "bench: $n (volume)" >&2
  median3 "$n-asperity" "$asp" render "$s" --volume --size $size $size -q -o "$work/$n-asperity.exr"
  line=$(grep -o '[0-9.]* evaluations/pixel' "$work/$n-asperity.log" | cut -d' ' -f1)
  row "asperity volume render (median of 3)" "$wall" "$cpu" "$render_s" "$line evaluations/pixel"
  mkdir -p "$work/pov"
  timed "$n-pov" "$asp" export pov "$s" -o "$work/pov" --mode volume --sampled 256 --media-samples 32 \
    --size $size $size --render --pov-threads "$(nproc)" --stats "$work/pov.json"
  trace=$(grep -oP '"trace_seconds":\s*\K[\d.]+' "$work/pov.json")
  row "POV-Ray media (df3 of 256, 32 samples; export included)" "$wall" "$cpu" "$trace" "$(psnr "$work/pov/$n.png")"
  timed "$n-vdb" "$asp" export vdb "$s" -o "$work/vdb" --voxel "$("$asp" info "$s" --json | python3 -c \
    'import json, sys; b = json.load(sys.stdin)["bounds"]; print(max(h - l for l, h in zip(b["min"], b["max"])) / 256)')"
  vdb_wall=$wall
  timed "$n-blender" "$asp" export blender "$s" -o "$work/blender" --blender-mode volume --samples 64 \
    --size $size $size --vdb "$work/vdb/$n.vdb" --render --stats "$work/blender.json"
  row "Blender Principled Volume (64 samples; VDB export $vdb_wall s not included)" "$wall" "$cpu" "-" \
    "$(psnr "$work/blender/$n-blender-volume.exr")"
  echo
  echo "asperity bench, $n's medium at ${size}²; $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%d)"
  echo
  echo "| renderer | wall s | CPU s | render/trace s | against asperity |"
  echo "|---|---|---|---|---|"
  awk -F'\t' '{ printf "| %s | %s | %s | %s | %s |\n", $1, $2, $3, $4, $5 }' "$rows"
  exit 0
fi

for s in "${scenes[@]}"; do
  n=$(basename "$s" .toml)
  echo "bench: $n" >&2
  # The reference: per-ray sphere tracing in double (validated against exact intersections
  # and a 1e-4 march by tests/render/tracer_test).
  timed "$n-ref" "$asp" render "$s" --size $size $size --aov normal --no-packets -q -o "$work/$n-ref.exr"
  line=$(grep -o '[0-9.]* evaluations/pixel' "$work/$n-ref.log" | cut -d' ' -f1)
  row "$n" "asperity sphere, per ray (reference)" "$wall" "$cpu" "$line" "100 %" "$(grep -oP ', \K[\d.]+(?= s on)' "$work/$n-ref.log")"
  tracers=(sphere segment pov)
  # The hierarchy tracer takes only a surface ifs_distance(...) − c (an 8×8 try says).
  "$asp" render "$s" --size 8 8 --tracer hierarchy -q -o "$work/$n-try.exr" > /dev/null 2>&1 && tracers+=(hierarchy)
  fractal=""; grep -q 'ifs_distance' "$s" && fractal=1
  for t in "${tracers[@]}"; do
    median3 "$n-$t" "$asp" render "$s" --size $size $size --aov normal --tracer $t -q -o "$work/$n-$t.exr"
    label="asperity $t"; [ $t = sphere ] && label="asperity sphere, packets (default)"
    per_eval=""
    if [ -n "$fractal" ] && [ $t = sphere ]; then
      evals=$(grep -o '[0-9.]* evaluations/pixel' "$work/$n-$t.log" | cut -d' ' -f1)
      threads=$(grep -oP 's on \K\d+(?= threads)' "$work/$n-$t.log")
      per_eval=$(awk -v r="$render_s" -v e="$evals" -v p=$pixels -v t="$threads" 'BEGIN { printf ", %.2f µs CPU per evaluation", 1e6 * r * t / (e * p) }')
    fi
    row "$n" "$label$per_eval" "$wall" "$cpu" "$(grep -o '[0-9.]* evaluations/pixel' "$work/$n-$t.log" | cut -d' ' -f1)" \
      "$(agreement "$work/$n-ref.exr" "$work/$n-$t.exr")" "$render_s"
  done
  [ -n "$no_pov" ] && continue
  # POV-Ray on the exact functions (a field without a function form is not exported); the
  # linear fractals at half the size, their times ×4.
  pov_size=$size scale=1
  if [ -n "$fractal" ]; then pov_size=$((size / 2)) scale=4; fi
  mkdir -p "$work/pov-$n"
  if "$asp" export pov "$s" -o "$work/pov-$n" --mode normal --size $pov_size $pov_size > "$work/$n-export.log" 2>&1; then
    pov=$work/pov-$n/$n.pov
    for variant in exact builtin; do
      src=$pov
      if [ $variant = builtin ]; then
        grep -q 'asp_noise(' "$pov" || continue
        # POV-Ray's own noise in place of the exported one: a different function of about
        # the same range, for speed only.
        src=$work/pov-$n/$n-builtin.pov
        # (the bozo pattern is POV-Ray's Perlin noise in [0, 1]; Debian's povray has no
        # functions.inc for f_noise3d).
        sed -e 's|^#declare asp_f0 = function(x, y, z) { asp_noise(x, y, z, 0, 0, 0) }|#declare asp_bozo = function { pattern { bozo } }\n#declare asp_f0 = function(x, y, z) { ((2*asp_bozo(x, y, z)) - 1) }|' "$pov" > "$src"
      fi
      timed "$n-pov-$variant" povray "+I$src" "+O$work/$n-pov-$variant.png" +W$pov_size +H$pov_size -D -A +FN16 File_Gamma=1.0 +UA
      trace=$(grep -aoP 'Trace Time:.*\(\s*\K[\d.]+(?= seconds\))' "$work/$n-pov-$variant.log" | head -1)
      calls=$(grep -aoP 'Function VM calls:\s*\K\d+' "$work/$n-pov-$variant.log" || true)
      evals=-; [ -n "$calls" ] && evals=$(awk -v c="$calls" -v p=$((pov_size * pov_size)) 'BEGIN { printf "%.1f", c / p }')
      agree="(other noise)"
      if [ $variant = exact ]; then
        agree=$(agreement "$work/$n-ref.exr" "$work/$n-pov-$variant.png")
        [ $scale = 1 ] || agree="(at ${pov_size}²)"
      fi
      label="POV-Ray, $variant"
      if [ $scale != 1 ]; then
        label="$label (at ${pov_size}², times ×$scale)"
        wall=$(awk -v w="$wall" -v k=$scale 'BEGIN { printf "%.1f", w * k }')
        cpu=$(awk -v w="$cpu" -v k=$scale 'BEGIN { printf "%.1f", w * k }')
        [ -n "$trace" ] && trace=$(awk -v w="$trace" -v k=$scale 'BEGIN { printf "%.1f", w * k }')
      fi
      row "$n" "$label" "$wall" "$cpu" "$evals" "$agree" "${trace:--}"
    done
  else
    row "$n" "POV-Ray" "-" "-" "-" "not exported: $(head -1 "$work/$n-export.log" | sed 's/^asperity: error: [^:]*: //' | cut -c1-70)" "-"
  fi
done

# The volume export: the 4-octave hypertexture at voxel = bounds / 512.
ht=$root/scenes/hypertexture-sphere.toml
timed vdb "$asp" export vdb "$ht" -o "$work" --voxel 0.00625 --stats "$work/vdb.json"
vdb_line=$(grep -o 'export: .*' "$work/vdb.log")
vdb_times="wall $wall s, CPU $cpu s"
# The sponge's level set at bounds/256 (its scene's soft shell density included).
sponge=$root/scenes/menger-sponge.toml
voxel=$("$asp" info "$sponge" --json | python3 -c \
  'import json, sys; b = json.load(sys.stdin)["bounds"]; print(max(h - l for l, h in zip(b["min"], b["max"])) / 256)')
timed sponge-vdb "$asp" export vdb "$sponge" -o "$work" --voxel "$voxel"
sponge_line=$(grep -o 'export: .*' "$work/sponge-vdb.log")

echo
echo "asperity bench, ${size}², normal mode; $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'); $(date -u +%Y-%m-%d)"
echo
echo "| scene | renderer | wall s | CPU s | evaluations/pixel | coverage agreement | render/trace s | POV-Ray exact ÷ this |"
echo "|---|---|---|---|---|---|---|---|"
awk -F'\t' '
  { scene[NR] = $1; line[NR] = $0; if ($2 ~ /^POV-Ray, exact/) pov[$1] = $7 }
  END {
    for (i = 1; i <= NR; ++i) {
      split(line[i], f, "\t")
      ratio = "-"
      if ((f[1] in pov) && f[7] + 0 > 0) ratio = sprintf("%.0f×", pov[f[1]] / f[7])
      printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", f[1], f[2], f[3], f[4], f[5], f[6], f[7], ratio
    }
  }' "$rows"
echo
echo "VDB: $vdb_line ($vdb_times)"
echo "VDB, the sponge at bounds/256: $sponge_line (wall $wall s, CPU $cpu s)"
echo "The ratio compares asperity's render time (or POV-Ray's trace time) with POV-Ray's trace"
echo "time on the exact export; wall and CPU are whole processes, start-up and file output included."
