#!/usr/bin/env bash
# Instructions per sample of the Python batch `LinearObserver.run(..., out=...)` (the 8-state
# observer of benches/compare_peers.py): a cost figure that a loaded machine does not
# inflate, beside the timings of compare_peers.py.
#
# Builds the extension with the `profiling` profile (the release code with its symbols kept;
# the shipped build strips them), runs one batch of N samples under
# `valgrind --tool=callgrind --toggle-collect=<the batch loop>`, and reports the instructions
# counted inside the loop (everything it calls included) divided by N. Only the loop is
# counted, inside one process: start-up, numpy's import, the design and the argument checks
# are not, so the figure is the same on every re-run. User-space instructions only.
#
# Usage: benches/batch_instructions.sh [N] [DTYPE]   (defaults 100000 float64; .venv built)
set -euo pipefail

cd "$(dirname "$0")/.."
n=${1:-100000}
dtype=${2:-float64}
if ! [[ "$n" =~ ^[1-9][0-9]*$ && "$dtype" =~ ^float(32|64)$ ]]; then
    echo "usage: $0 [N] [float64|float32] with an integer N >= 1" >&2
    exit 2
fi
command -v valgrind >/dev/null || { echo "valgrind not found (apt-get install valgrind)" >&2; exit 1; }
py=${PYTHON:-$PWD/.venv/bin/python}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The extension with symbols, in a copy of the package that shadows the installed one.
PYO3_PYTHON="$py" cargo rustc --quiet --profile profiling --features python --lib --crate-type cdylib
mkdir -p "$work/pkg"
cp -r python/arso "$work/pkg/"
cp target/profiling/libarso.so "$work/pkg/arso/_core.abi3.so"

cat > "$work/run.py" <<'EOF'
import sys

import numpy as np

import arso
from arso.kalman_design import kalman_encoder
from arso.paper import paper_chain

n, dtype = int(sys.argv[1]), sys.argv[2]
assert arso.__file__.startswith(sys.argv[3]), arso.__file__
design = kalman_encoder(paper_chain(), 1e-3, form="predictor")
b = design.gamma0[:, 2:3]
obs = arso.LinearObserver(
    design.phi, b, np.zeros_like(b), design.c, np.zeros((1, 1)), design.k, form="predictor", dtype=dtype
)
rng = np.random.default_rng(0)
u = (0.3 * rng.standard_normal((n, 1))).astype(dtype)
y = (1e-3 * rng.standard_normal(n)).astype(dtype)
obs.run(u, y, out=np.empty((n, design.phi.shape[0]), dtype=dtype))
EOF

# The batch loop is `arso::python::observer::observe_rows` (one call per chunk between two
# signal checks); only what runs inside it is counted.
PYTHONPATH="$work/pkg" valgrind --tool=callgrind --toggle-collect='*observe_rows*' \
    --callgrind-out-file="$work/cg.out" "$py" "$work/run.py" "$n" "$dtype" "$work/pkg" \
    >"$work/stdout" 2>"$work/stderr" || { cat "$work/stderr" >&2; exit 1; }
count=$(awk '$1 == "summary:" { print $2 }' "$work/cg.out")
[[ -n "$count" && "$count" -gt 0 ]] || { echo "no instructions counted in observe_rows" >&2; exit 1; }
awk -v i="$count" -v n="$n" -v t="$dtype" 'BEGIN {
    printf "LinearObserver.run(out=), 8 states, %s: %.1f instructions per sample (%d in the batch loop over %d samples)\n", t, i / n, i, n
}'
