#!/usr/bin/env bash
# Builds the `fuzz` preset (clang, libFuzzer + ASan + UBSan) and runs each fuzz target of fuzz/ for
# a bounded time, starting from the seeds in tests/data (the malformed corpus and the good files).
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     default: 60 s each, all four targets
#
# Prints the executions and crashes of each target; exits 1 when a target found a crash, a leak, a
# timeout (an input that takes over 10 s) or an out-of-memory (over 4 GiB), whose input is then in
# build/fuzz/artifacts/ (reproduce: build/fuzz/fuzz/<target> <file>). New inputs that reach new
# code accumulate in build/fuzz/corpus/<target>, so a later run continues where this one stopped.
#
# FUZZ_SEED=N fixes libFuzzer's random seed (default: a new one each run). CI sets it, so that a
# fresh clone replays the same inputs in the same order and a submission does not pass or fail by
# chance; the exploring is done by runs without it, whose finds go into tests/data/malformed.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
if ((${#targets[@]} == 0)); then targets=(fuzz_obj fuzz_gltf fuzz_scene_json fuzz_image); fi

declare -A seeds=(
  [fuzz_obj]="tests/data/malformed/obj"
  [fuzz_gltf]="tests/data/malformed/gltf tests/data/json"
  [fuzz_scene_json]="tests/data/malformed/json tests/data/reliability"
  [fuzz_image]="tests/data/malformed/image"
)

cmake --preset fuzz >/dev/null
cmake --build --preset fuzz

out=build/fuzz
mkdir -p "$out/artifacts" "$out/logs"
failed=0
total_runs=0
for t in "${targets[@]}"; do
  if [[ -z "${seeds[$t]:-}" ]]; then
    echo "fuzz.sh: unknown target $t (known: ${!seeds[*]})" >&2
    exit 2
  fi
  corpus="$out/corpus/$t"
  mkdir -p "$corpus"
  log="$out/logs/$t.log"
  before=$(find "$out/artifacts" -name "$t-*" | wc -l)
  # -close_fd_mask=2: the readers' warnings go nowhere; libFuzzer's and the sanitizers' reports
  # still reach the log. -timeout: an input that takes 10 s is a hang. -rss_limit_mb and
  # -malloc_limit_mb: 4 GiB, so that only a runaway allocation counts (a 64 KiB glTF may declare a
  # buffer of some hundred MB, and ASan keeps freed memory in quarantine).
  set +e
  start=$SECONDS
  "$out/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -malloc_limit_mb=4096 \
    -max_len=65536 -seed="${FUZZ_SEED:-0}" -close_fd_mask=2 -print_final_stats=1 -artifact_prefix="$out/artifacts/$t-" \
    "$corpus" ${seeds[$t]} >"$log" 2>&1  # (the seed folders are split on purpose)
  rc=$?
  elapsed=$((SECONDS - start))
  set -e
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  runs=${runs:-0}
  total_runs=$((total_runs + runs))
  crashes=$(($(find "$out/artifacts" -name "$t-*" | wc -l) - before))
  size=$(find "$corpus" -type f | wc -l)
  echo "fuzz.sh: $t: $runs executions in ${elapsed} s, corpus $size inputs, $crashes crashes (exit $rc; log $log)"
  if ((rc != 0 || crashes > 0)); then
    failed=1
    grep -E "^(==[0-9]+==ERROR|SUMMARY|artifact_prefix)" "$log" | head -5 >&2 || true
  fi
done
echo "fuzz.sh: ${#targets[@]} targets, $total_runs executions in all"
exit "$failed"
