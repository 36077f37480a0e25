#!/usr/bin/env bash
# The catalogue of bad and hostile scene files (tests/bad-scenes/NAME.toml, with NAME.expect
# holding "LINE:COLUMN message-fragment"), plus generated ones too big to keep as files. Each
# must end in exit status 2 with its message at file:line:column, within 30 s and 4 GiB of
# address space (not under AddressSanitizer, which maps terabytes of shadow memory up front),
# and leave no output behind.
set -u
asperity=$1
catalogue=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0
fail=0
memory_limit="ulimit -v 4194304;"
[ -n "${ASAN_OPTIONS:-}" ] && memory_limit=""

check() {  # scene, "LINE:COL", fragment
  local scene=$1 where=$2 fragment=$3
  local name
  name=$(basename "$scene" .toml)
  timeout 30 bash -c "$memory_limit"' exec "$@"' _ "$asperity" render "$scene" --size 16 16 -q -o "$work/out.exr" \
    >"$work/stdout" 2>"$work/stderr"
  local got=$?
  if [ "$got" -ne 2 ]; then
    echo "FAIL $name: exit status $got (want 2; 124 is the time limit)"; head -c 2000 "$work/stderr"; fail=$((fail + 1))
  elif ! grep -qF -- "$scene:$where" "$work/stderr" || ! grep -qF -- "error" "$work/stderr" ||
       { [ -n "$fragment" ] && ! grep -qF -- "$fragment" "$work/stderr"; }; then
    echo "FAIL $name: want '$scene:$where ... $fragment', got:"; head -c 2000 "$work/stderr"; fail=$((fail + 1))
  elif ls "$work"/out* >/dev/null 2>&1; then
    echo "FAIL $name: left output behind"; fail=$((fail + 1))
  else
    pass=$((pass + 1))
  fi
  rm -f "$work"/out*
}

for scene in "$catalogue"/*.toml; do
  read -r where fragment <"${scene%.toml}.expect"
  check "$scene" "$where" "$fragment"
done

# Generated: too big for the repository.
python3 - "$work" <<'PY'
import sys
w = sys.argv[1]
open(f"{w}/deep-expression.toml", "w").write('[fields]\nsurface = "' + "(" * 1000000 + "x" + ")" * 1000000 + '"\n')
open(f"{w}/deep-toml-arrays.toml", "w").write("[fields]\nsurface = \"x\"\n[plot]\nrays = " + "[" * 1000000 + "]" * 1000000 + "\n")
open(f"{w}/huge-string.toml", "w").write('title = "' + "a" * (100 << 20) + '"\n[fields]\nsurface = "x"\n')
rows = ",\n".join(f"[0.01, 0, {i * 1e-4:g}, 0, 0.01, 0]" for i in range(10000))
open(f"{w}/ten-thousand-maps.toml", "w").write("[ifs.a]\nmaps = [" + rows + "]\n[fields]\nsurface = \"ifs_distance(a)\"\n")
PY
check "$work/deep-expression.toml" "2:" "nested deeper"
check "$work/deep-toml-arrays.toml" "4:" ""
check "$work/huge-string.toml" "1:1" "larger than"
check "$work/ten-thousand-maps.toml" "2:8" "has 10000 maps; at most 1024"

# Output names come from the scene file's name with anything but letters, digits, '-' and
# '_' replaced: a hostile name cannot put files outside the output folder.
mkdir -p "$work/in" "$work/exports"
printf '[fields]\nsurface = "sphere(radius = 1)"\n' >"$work/in/..;\$(touch pwned)&.toml"
touch "$work/stamp"
sleep 0.01
if "$asperity" export pov "$work/in/..;\$(touch pwned)&.toml" -o "$work/exports" >/dev/null 2>&1 &&
   [ "$(find "$work" -newer "$work/stamp" -type f | grep -v "^$work/exports/" | wc -l)" -eq 0 ] &&
   [ ! -e pwned ] && [ ! -e "$work/pwned" ] && ls "$work/exports" | grep -q 'touch_pwned__\.pov$'; then
  pass=$((pass + 1))
else
  echo "FAIL hostile_file_name:"; find "$work" -type f; fail=$((fail + 1))
fi

echo "$pass passed, $fail failed"
# The catalogue's 74 files, the 4 generated scenes and the hostile file name.
[ "$fail" -eq 0 ] && [ "$pass" -ge 79 ]
