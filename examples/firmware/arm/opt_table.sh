#!/usr/bin/env bash
# The opt-level table of docs/firmware.md: builds the 8-state test at each
# opt-level (overriding the release profile's) and prints instructions per step, estimated
# cycles, the library's flash (as linked, and without the state-feedback functions), the
# stack of arso_step and arso_init, and whether arso_step can reach a panic. Not part of
# `make test` (about a minute and a half per level on 2 cores): `make firmware-arm-table`.
#
# Usage: opt_table.sh PYTHON [LEVEL ...]   (default levels: 1 2 3 s z)
set -euo pipefail
PYTHON=${1:?usage: opt_table.sh PYTHON [LEVEL ...]}
shift
LEVELS=${*:-1 2 3 s z}
HERE=$(cd "$(dirname "$0")" && pwd)
OUT=$(dirname "$HERE")/target/arm
mkdir -p "$OUT"
echo "| opt-level | instructions per step | estimated cycles | library flash (B) | estimator alone (B) | arso_step / arso_init stack (B) | panic path from arso_step |"
echo "|---|---|---|---|---|---|---|"
for level in $LEVELS; do
    log=$OUT/opt-$level.log
    CARGO_PROFILE_RELEASE_OPT_LEVEL=$level ARSO_ARM_REPORT_PANICS=1 ARSO_ARM_PROFILES=release \
        bash "$HERE/run.sh" "$PYTHON" 8 > "$log" 2>&1 || { echo "opt-level $level failed, see $log" >&2; exit 1; }
    instructions=$(sed -n 's/^instructions per step (execution trace[^:]*: //p' "$log")
    cycles=$(sed -n 's/^estimated cycles per step[^:]*: //p' "$log")
    flash=$(sed -n 's/^estimator: flash \([0-9]*\) B.*/\1/p' "$log")
    alone=$(sed -n 's/^estimator alone ([^)]*): flash \([0-9]*\) B.*/\1/p' "$log")
    stack=$(sed -n 's/^stack of arso_step: \([0-9]*\) bytes/\1/p' "$log")
    init_stack=$(sed -n 's/^stack of arso_init[^:]*: \([0-9]*\) bytes/\1/p' "$log")
    panics=$(grep -c '^FAIL: arso_step can reach' "$log" || true)
    if [ "$panics" = 0 ]; then
        panics="none"
    else
        panics="yes: $(sed -n 's/^FAIL: arso_step can reach \([^ ]*\): .*/\1/p' "$log" | tr '\n' ' ')"
    fi
    echo "| $level | $instructions | $cycles | $flash | $alone | $stack / $init_stack | $panics |"
done
