#!/usr/bin/env bash
# Run every fuzz target for a bounded time (issue 6, item 1).
#
#   fuzz/run.sh [SECONDS] [TARGET...]     default: 60 s each, all targets
#
# Works on the stable toolchain: `-s none` turns off the address sanitizer (which
# needs nightly's -Zsanitizer; the crate is safe Rust, so libFuzzer's coverage
# guidance is what matters), `-a` keeps debug assertions and overflow checks on.
# Each run stops at the first failing input (saved under fuzz/artifacts/<target>/)
# and the script exits non-zero; a clean run prints libFuzzer's `Done N runs` line.
set -euo pipefail
cd "$(dirname "$0")"
seconds="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    mapfile -t targets < <(cargo fuzz list)
fi
status=0
for target in "${targets[@]}"; do
    echo "== $target: ${seconds} s"
    mkdir -p "corpus/$target"
    # -timeout: an input running past 10 s counts as a hang; -rss_limit_mb: a
    # runaway allocation counts as a finding rather than taking the machine down.
    if ! cargo fuzz run -O -a -s none "$target" "corpus/$target" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 2>&1 | tee "/tmp/fuzz-$target.log" | grep -E "^(Done|==|#[0-9]+ *DONE|stat::number_of_executed_units|SUMMARY|thread|panicked|Failing input)" ; then
        :
    fi
    if ! grep -q "^Done" "/tmp/fuzz-$target.log"; then
        echo "!! $target: finding, see /tmp/fuzz-$target.log and fuzz/artifacts/$target/"
        status=1
    fi
done
exit $status
