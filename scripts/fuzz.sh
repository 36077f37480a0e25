#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, into build-fuzz/) and runs each for a
# while, starting from the corpus in fuzz/corpus/<target>/ (new inputs go to a scratch
# folder, or for a long run to build-fuzz/corpus-<target>/, kept so that the next long run
# goes on from it; the repository's corpus is only read). A crash, a hang (over 10 s for one input),
# a sanitizer report or running out of memory stops that target and fails the script; its
# input is kept in build-fuzz/artifacts/.
#   scripts/fuzz.sh [--runs N | --long-runs N | --seconds S] [--jobs J] [TARGET ...]   (targets: scene rifs eval)
# --jobs J (long runs) runs J fuzzers side by side on the target (one a core), sharing its
# corpus folder, each with its own log (build-fuzz/<target>-<k>.log) and stopping at its own
# first finding; the executions they ran are summed. (libFuzzer's fork mode, which goes on
# after a finding, ran half as many inputs a second here: each job re-reads its seeds.)
# CI runs 1500 inputs a target from a fixed seed, so that its result is reproducible; a
# longer run: scripts/fuzz.sh --seconds 1800
set -euo pipefail
cd "$(dirname "$0")/.."
limit=(-runs=1500 -seed=1)
timeout=10
long=0
case "${1:-}" in
  --runs) limit=(-runs="$2" -seed=1); shift 2 ;;
  # Long runs without LeakSanitizer's scan after new inputs (20x faster; the sanitizer test
  # pass checks leaks).
  # A long run shares the machine (it is meant to run niced beside other work), so an input
  # counts as a hang only after 60 s of wall time (libFuzzer's timeout is wall time).
  --seconds) limit=(-max_total_time="$2" -detect_leaks=0); timeout=60; long=1; shift 2 ;;
  # The same, counted in executions (the 10-million-execution runs of docs/reliability.md).
  --long-runs) limit=(-runs="$2" -detect_leaks=0); timeout=60; long=1; shift 2 ;;
esac
jobs=1
if [ "${1:-}" = --jobs ]; then jobs="$2"; shift 2; fi
[ "$jobs" = 1 ] || [ $long = 1 ] || { echo "fuzz.sh: --jobs needs --long-runs or --seconds" >&2; exit 2; }
# ASan keeps every distinct allocation stack it sees; with its default 30 frames the eval
# target's recursive graph builder makes new ones without end (its memory grew 5 KB an input
# and would pass the 4 GB limit near 800 000 inputs). Four frames still show where a bad block
# came from, and an artifact re-run gives the full stacks.
[ $long = 1 ] && export ASAN_OPTIONS="malloc_context_size=4${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene rifs eval)
CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DASPERITY_FUZZ=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build-fuzz
mkdir -p build-fuzz/artifacts
status=0
for t in "${targets[@]}"; do
  if [ $long = 1 ]; then scratch="build-fuzz/corpus-$t"; mkdir -p "$scratch"; else scratch=$(mktemp -d); fi
  dict=()
  [ -f "fuzz/$t.dict" ] && dict=(-dict="fuzz/$t.dict")
  at_a_time=""; [ "$jobs" = 1 ] || at_a_time=", $jobs at a time"
  echo "fuzz: $t (${limit[*]}$at_a_time)"
  logs=() pids=()
  for k in $(seq 1 "$jobs"); do
    log="build-fuzz/$t.log"; [ "$jobs" = 1 ] || log="build-fuzz/$t-$k.log"
    # Each worker its own seed (libFuzzer's default, from the clock and pid) unless CI's fixed one.
    build-fuzz/fuzz/${t}_fuzzer "${dict[@]}" "${limit[@]}" -timeout=$timeout -rss_limit_mb=4096 \
      -max_len=4096 -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$t-" "$scratch" "fuzz/corpus/$t" \
      > "$log" 2>&1 &
    logs+=("$log") pids+=($!)
  done
  total=0
  for k in "${!pids[@]}"; do
    if ! wait "${pids[$k]}"; then echo "fuzz: $t FAILED (${logs[$k]}):"; tail -40 "${logs[$k]}"; status=1; fi
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "${logs[$k]}")
    total=$((total + ${runs:-0}))
    grep -E '^stat::number_of_executed_units|^stat::peak_rss_mb' "${logs[$k]}" | sed "s|^|fuzz: $t ${logs[$k]} |"
  done
  [ "$jobs" = 1 ] || echo "fuzz: $t $total inputs in all"
  [ $long = 1 ] || rm -rf "$scratch"
done
exit $status
