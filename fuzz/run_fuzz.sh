#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build for SECONDS each, JOBS targets at a time, starting
# from the committed seeds (fuzz/corpus) and the generated image seeds in
# $FUZZ_GENERATED_SEEDS (written by fuzz_make_image_seeds; new corpus entries go to a scratch
# folder, the seeds stay as they are). Prints one line per target: seconds, executions, corpus size, crashes; exits 1 when any
# target crashed (the crashing input is kept in LOG_DIR).
#   fuzz/run_fuzz.sh BUILD_FUZZ_DIR [SECONDS=5] [JOBS=1] [LOG_DIR=<tmp>] [TARGET...]
set -euo pipefail
bin_dir=${1:?usage: run_fuzz.sh BUILD_FUZZ_DIR [SECONDS] [JOBS] [LOG_DIR] [TARGET...]}
seconds=${2:-5}
jobs=${3:-1}
log_dir=${4:-$(mktemp -d /tmp/starcal-fuzz.XXXXXX)}
shift $(( $# < 4 ? $# : 4 ))
seeds=$(cd "$(dirname "$0")" && pwd)/corpus
generated=${FUZZ_GENERATED_SEEDS:-$bin_dir/generated-seeds}
mkdir -p "$log_dir" "$generated"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for d in "$seeds"/*/ "$generated"/*/; do [ -d "$d" ] && targets+=("$(basename "$d")"); done
  mapfile -t targets < <(printf '%s\n' "${targets[@]}" | sort -u)
fi

run_one() {
  local t=$1 work="$log_dir/corpus-$1"
  mkdir -p "$work"
  local dirs=()
  for d in "$seeds/$t" "$generated/$t"; do [ -d "$d" ] && dirs+=("$d"); done
  local start=$SECONDS rc=0
  "$bin_dir/$t" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$log_dir/$t-" "$work" "${dirs[@]}" > "$log_dir/$t.log" 2>&1 || rc=$?
  local execs corpus crashes
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log_dir/$t.log" | grep -o '[0-9]*$' || echo '?')
  corpus=$(ls "$work" | wc -l)
  crashes=$(ls "$log_dir" | grep -c "^$t-\(crash\|leak\|timeout\|oom\)" || true)
  printf '%-24s %6d s  %12s execs  %6d new corpus files  %d crashes  rc=%d\n' \
      "$t" $((SECONDS - start)) "$execs" "$corpus" "$crashes" "$rc"
  [ "$rc" -eq 0 ]
}
export -f run_one
export bin_dir seconds log_dir seeds generated
printf '%s\n' "${targets[@]}" | xargs -P "$jobs" -I{} bash -c 'run_one {}' || { echo "fuzz: failures, see $log_dir"; exit 1; }
echo "fuzz: logs in $log_dir"
