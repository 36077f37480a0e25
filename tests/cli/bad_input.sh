#!/usr/bin/env bash
# Bad input: exit status 2, a file:line:column message, and no output file left behind; then
# compare's exit statuses and the progress line.   bad_input.sh ASPERITY SOURCE_DIR
set -u
asperity=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
pass=0

expect() {  # name, expected status, message pattern, command...
  local name=$1 status=$2 pattern=$3
  shift 3
  "$@" >"$work/stdout" 2>"$work/stderr"
  local got=$?
  if [ "$got" -ne "$status" ] || ! grep -qE -- "$pattern" "$work/stderr"; then
    echo "FAIL $name: status $got (want $status), stderr:"; sed 's/^/  /' "$work/stderr"; fail=$((fail + 1))
  elif ls "$work"/out* >/dev/null 2>&1; then
    echo "FAIL $name: left output behind: $(ls "$work"/out*)"; fail=$((fail + 1))
  else
    pass=$((pass + 1))
  fi
  rm -f "$work"/out*
}

printf '[fields]\nsurface = "sphere(radius = -2)"\n' >"$work/neg.toml"
printf '[fields\n' >"$work/syntax.toml"
printf '[fields]\nsurface = "x"\n[plot]\nfields = ["nope"]\n' >"$work/plotfield.toml"
printf '[fields]\nsurface = "sphere(radius = 1)"\n' >"$work/good.toml"
printf '[params]\nradius = { value = 1, min = 0.2, max = 1.8 }\n[fields]\nsurface = "sphere(radius = radius)"\n' >"$work/params.toml"

expect negative_radius 2 "neg.toml:2:28: error: sphere: radius must be > 0" "$asperity" plot "$work/neg.toml" -o "$work/out.png"
expect toml_syntax 2 "syntax.toml:1:8: error" "$asperity" info "$work/syntax.toml"
expect plot_field 2 "plotfield.toml:4:11: error: no field named 'nope'" "$asperity" plot "$work/plotfield.toml" -o "$work/out.png"
expect missing_file 2 "cannot open the scene file" "$asperity" info "$work/missing.toml"
expect set_unknown 2 "params.toml:1:1: error: no parameter 'radus' to set.*|did you mean 'radius'" "$asperity" plot "$work/params.toml" --set radus=1 -o "$work/out.png"
expect set_range 2 "params.toml:2:1: error: parameter 'radius' set to 3, outside its range \[0.2, 1.8\]" "$asperity" render "$work/params.toml" --set radius=3 -o "$work/out.exr"
expect set_malformed 2 "--set: 'radius' is not name=value" "$asperity" info "$work/params.toml" --set radius
expect set_not_a_number 2 "--set: 'big' \(for radius\) is not a finite number" "$asperity" --set radius=big info "$work/params.toml"
expect bad_flag 2 "" "$asperity" plot "$work/neg.toml" --frobnicate
expect bad_size 2 "--size" "$asperity" plot "$work/good.toml" --size 0 10 -o "$work/out.png"
expect unknown_field 2 "no field named .nope." "$asperity" plot "$work/good.toml" --field nope -o "$work/out.png"
expect render_bad_tracer 2 "unknown tracer 'magic'" "$asperity" render "$work/good.toml" --tracer magic -o "$work/out.exr"
expect render_bad_spp 2 "--spp must be a square" "$asperity" render "$work/good.toml" --spp 3 -o "$work/out.exr"
expect render_bad_aov 2 "unknown AOV" "$asperity" render "$work/good.toml" --aov colour -o "$work/out.exr"
# The fractal cost limit is a setting: lowered far enough, the sponge cannot be evaluated
# (a run-time failure, status 1, that names the setting).
expect fractal_cells_limit 1 "more than 50 cells .*--fractal-cells" "$asperity" --fractal-cells 50 info "$(dirname "$0")/../../scenes/menger-sponge.toml"
expect bad_threads 2 "--threads" "$asperity" --threads 0 info "$work/good.toml"
# Meshes: an unknown format, a cell over the grid limit, a missing folder; nothing written.
expect mesh_format 2 "out.xyz: unknown mesh format .*\.ply, \.obj, \.stl, \.glb, \.3mf" "$asperity" export mesh "$work/good.toml" -o "$work/out.xyz" -q
expect mesh_cell_limit 2 "good.toml: cell size .* cells, over the limit" "$asperity" export mesh "$work/good.toml" -o "$work/out.ply" --cell 0.00001 -q
expect mesh_no_folder 2 "the folder .*/nowhere does not exist" "$asperity" export mesh "$work/good.toml" -o "$work/nowhere/out.ply" -q
expect mesh_bad_cell 2 "--cell" "$asperity" export mesh "$work/good.toml" -o "$work/out.ply" --cell -1
expect mesh_cell_and_error 2 "--cell excludes --max-error" "$asperity" export mesh "$work/good.toml" -o "$work/out.ply" --cell 0.1 --max-error 0.05
# Output paths that cannot be used: said before rendering, naming the path given (never a
# temporary), and nothing written.
mkdir -p "$work/folder.exr"
expect output_is_folder 2 "folder.exr: is a folder" "$asperity" render "$work/good.toml" -o "$work/folder.exr"
rmdir "$work/folder.exr"
expect output_no_format 2 "out_image: unknown image format" "$asperity" render "$work/good.toml" -o "$work/out_image"
expect output_folder_missing 2 "the folder .*/nonexist/dir does not exist" "$asperity" render "$work/good.toml" -o "$work/nonexist/dir/x.exr"
echo old >"$work/target.txt"
ln -s "$work/target.txt" "$work/link.exr"
expect output_is_symlink 2 "link.exr: is a symbolic link" "$asperity" render "$work/good.toml" -o "$work/link.exr"
rm -f "$work/link.exr"
[ "$(cat "$work/target.txt")" = old ] || { echo "FAIL output_is_symlink: the link's target changed"; fail=$((fail + 1)); }
# Unwritable even for root: /proc takes no new files. A run-time failure (1), naming the path.
expect output_unwritable 1 "^asperity: error: /proc/out.exr: " "$asperity" render "$work/good.toml" --size 8 8 -q -o /proc/out.exr
grep -q "tmp" "$work/stderr" && { echo "FAIL output_unwritable names a temporary: $(cat "$work/stderr")"; fail=$((fail + 1)); }
expect bad_format 2 "unknown image format" "$asperity" plot "$work/good.toml" -o "$work/out.jpg"

# A good render writes the EXR with every AOV and reports its summary.
if "$asperity" render "$work/good.toml" --size 32 24 -q -o "$work/good.exr" 2>"$work/stderr" &&
   grep -q "render: .*32x24, sphere tracer" "$work/stderr" && [ -s "$work/good.exr" ]; then
  pass=$((pass + 1))
else
  echo "FAIL good_render:"; cat "$work/stderr"; fail=$((fail + 1))
fi

# compare: idiff's statuses: 0 agree, 1 warning, 2 failure, 3 sizes differ, 4 unreadable file.
"$asperity" render "$work/good.toml" --size 32 24 -q -o "$work/a.exr" 2>/dev/null
printf '[fields]\nsurface = "sphere(radius = 1.3)"\n' >"$work/big.toml"
"$asperity" render "$work/big.toml" --size 32 24 -q -o "$work/b.exr" 2>/dev/null
"$asperity" render "$work/good.toml" --size 16 16 -q -o "$work/c.exr" 2>/dev/null
check_status() {  # name, wanted status, command...
  local name=$1 want=$2
  shift 2
  "$@" >"$work/stdout" 2>"$work/stderr"
  local got=$?
  if [ "$got" -eq "$want" ]; then pass=$((pass + 1)); else echo "FAIL $name: status $got, want $want"; cat "$work/stderr"; fail=$((fail + 1)); fi
}
check_status compare_same 0 "$asperity" compare "$work/a.exr" "$work/a.exr"
check_status compare_different 2 "$asperity" compare "$work/a.exr" "$work/b.exr" -o "$work/diff.png"
check_status compare_warning 1 "$asperity" compare "$work/a.exr" "$work/b.exr" --failthresh 1.01
check_status compare_sizes 3 "$asperity" compare "$work/a.exr" "$work/c.exr"
check_status compare_missing 4 "$asperity" compare "$work/a.exr" "$work/nope.exr"
check_status compare_bad_option 2 "$asperity" compare "$work/a.exr" "$work/a.exr" --failthresh x
check_status version 0 "$asperity" --version
grep -qx "asperity [0-9]*\.[0-9]*\.[0-9]*" "$work/stdout" || { echo "FAIL version: $(cat "$work/stdout")"; fail=$((fail + 1)); }

# Progress: on a terminal a line rewritten with \r; in a log plain lines, at most one every
# 10 s (a 200x240 fractal render once wrote ~400 \r updates into a log). The render takes
# about 2 s on one thread here (2026-12-21; at 100² it took 4 s before the leaf's frontier was
# listed, 0.2 s after), so the terminal shows an update or two.
slow=(--threads 1 render "$source_dir/scenes/figure4-leaf-stem.toml" --size 400 400)
started=$(date +%s)
"$asperity" "${slow[@]}" -o "$work/slow.exr" 2>"$work/log"
elapsed=$(($(date +%s) - started))
progress_lines=$(grep -c "% of .* tiles" "$work/log")
# One line at 1 s, then one every 10 s (under the sanitizers the render takes ~25 s).
if grep -q $'\r' "$work/log" || [ "$progress_lines" -gt $((1 + elapsed / 10)) ]; then
  echo "FAIL progress_in_log: $progress_lines progress lines:"; cat -A "$work/log" | head -5; fail=$((fail + 1))
else pass=$((pass + 1)); fi
script -qec "$(printf '%q ' "$asperity" "${slow[@]}" -o "$work/slow.exr")" /dev/null >"$work/tty" 2>&1
if grep -q $'\rrender: .*% of .* tiles' "$work/tty"; then pass=$((pass + 1)); else
  echo "FAIL progress_on_terminal:"; cat -A "$work/tty" | head -5; fail=$((fail + 1)); fi

echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
