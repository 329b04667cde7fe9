#!/bin/bash
# Runs every fuzz target (fuzz/fuzz_targets) for SECONDS each, two at a time, with the committed
# seeds (fuzz/seeds/TARGET) and a working corpus in fuzz/corpus/TARGET (git-ignored).
#   scripts/fuzz.sh [SECONDS=60] [TARGET ...]
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`). Findings land in
# fuzz/artifacts/TARGET/; each becomes a regression test with its input under testdata/fuzz/.
# Prints one line per target: seconds run, executions, and whether it found anything.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs=${1:-60}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(cargo +nightly fuzz list)
fi
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
export POINTWEAVE_FUZZ_DIR=$scratch
cargo +nightly fuzz build -O >/dev/null 2>&1
run() {
  local t=$1
  mkdir -p "corpus/$t" "artifacts/$t"
  local log=$scratch/$t.log
  if cargo +nightly fuzz run -O "$t" "corpus/$t" "seeds/$t" -- -max_total_time="$secs" -rss_limit_mb=4096 \
      -timeout=20 >"$log" 2>&1; then
    status=clean
  else
    status="FOUND (see fuzz/artifacts/$t)"
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || true)
  [ -n "$execs" ] || execs=$(grep -oE '#[0-9]+' "$log" | tail -1 | tr -d '#')
  echo "$t: ${secs}s, ${execs:-?} executions, $status"
}
i=0
for t in "${targets[@]}"; do
  run "$t" &
  i=$((i + 1))
  if [ $((i % 2)) -eq 0 ]; then wait; fi
done
wait
