#!/usr/bin/env bash
# Instructions per estimator step, as a firmware-cost figure (`make callgrind`).
#
# Runs examples/step_count.rs (8-state f32 estimator, 3-mass chain full system; `profiling`
# profile: release code plus debug info, so callgrind can annotate it) under
# `valgrind --tool=callgrind` for N1 and N2 steps and reports
#     (I(N2) - I(N1)) / (N2 - N1)
# from the `summary:` line of callgrind's output file, so everything but the steps
# (building the design, the input table, process start-up) cancels. Each counted step also
# includes one indexed load of the next (x_a, i_a) from a cyclic table and the loop itself.
# The figure is in instructions of the host (e.g. x86-64), not of a Cortex-M.
#
# Usage: benches/callgrind.sh [N1] [N2]   (defaults 10000 110000)
set -euo pipefail

cd "$(dirname "$0")/.."
n1=${1:-10000}
n2=${2:-110000}
if ! [[ "$n1" =~ ^[0-9]+$ && "$n2" =~ ^[0-9]+$ ]] || (( n2 <= n1 )); then
    echo "usage: $0 [N1] [N2] with integers N2 > N1 >= 0" >&2
    exit 2
fi
command -v valgrind >/dev/null || { echo "valgrind not found (apt-get install valgrind)" >&2; exit 1; }

cargo build --profile profiling --example step_count
bin=target/profiling/examples/step_count
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

instructions() {
    local steps=$1
    valgrind --tool=callgrind --callgrind-out-file="$work/callgrind.out.$steps" "$bin" "$steps" \
        >"$work/stdout.$steps" 2>"$work/stderr.$steps" || { cat "$work/stderr.$steps" >&2; exit 1; }
    local count
    count=$(awk '$1 == "summary:" { print $2 }' "$work/callgrind.out.$steps")
    [[ -n "$count" ]] || { echo "no summary line in callgrind output" >&2; exit 1; }
    echo "$count"
}

i1=$(instructions "$n1")
i2=$(instructions "$n2")
echo "$(valgrind --version), $(uname -m), profiling profile (release + debug info)"
echo "step_count $n1 steps: $i1 instructions   ($(cat "$work/stdout.$n1"))"
echo "step_count $n2 steps: $i2 instructions   ($(cat "$work/stdout.$n2"))"
awk -v i1="$i1" -v i2="$i2" -v n1="$n1" -v n2="$n2" \
    'BEGIN { printf "instructions per step (8-state f32 estimator): %.1f\n", (i2 - i1) / (n2 - n1) }'
