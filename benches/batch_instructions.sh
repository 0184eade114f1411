#!/usr/bin/env bash
# Instructions per sample of the Python batch `LinearObserver.run(..., out=...)` (the 8-state
# observer of benches/compare_peers.py): a cost figure that a loaded machine does not
# inflate, beside the timings of compare_peers.py.
#
# Runs the batch under `valgrind --tool=callgrind` for N1 and N2 samples and reports
#     (I(N2) - I(N1)) / (N2 - N1)
# from callgrind's `summary:` line, so start-up, numpy's import and the design cancel. Counts
# user-space instructions only: the kernel's work (zeroing the fresh pages of a new output,
# which `out=` with a reused array avoids) is not in them.
#
# Usage: benches/batch_instructions.sh [N1] [N2]   (defaults 10000 110000; .venv built)
set -euo pipefail

cd "$(dirname "$0")/.."
n1=${1:-10000}
n2=${2:-110000}
if ! [[ "$n1" =~ ^[0-9]+$ && "$n2" =~ ^[0-9]+$ ]] || (( n2 <= n1 )); then
    echo "usage: $0 [N1] [N2] with integers N2 > N1 >= 0" >&2
    exit 2
fi
command -v valgrind >/dev/null || { echo "valgrind not found (apt-get install valgrind)" >&2; exit 1; }
py=${PYTHON:-.venv/bin/python}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cat > "$work/run.py" <<'EOF'
import sys

import numpy as np

import arso
from arso.kalman_design import kalman_encoder
from arso.paper import paper_chain

n = int(sys.argv[1])
design = kalman_encoder(paper_chain(), 1e-3, form="predictor")
b = design.gamma0[:, 2:3]
obs = arso.LinearObserver(design.phi, b, np.zeros_like(b), design.c, np.zeros((1, 1)), design.k, form="predictor")
# Zeros come from calloc, so nothing outside `run` costs instructions per sample; the step's
# instruction count does not depend on the values.
u, y = np.zeros((n, 1)), np.zeros(n)
obs.run(u, y, out=np.empty((n, design.phi.shape[0])))
EOF

instructions() {
    valgrind --tool=callgrind --callgrind-out-file="$work/cg.$1" "$py" "$work/run.py" "$1" >/dev/null 2>&1
    awk '/^summary:/ { print $2 }' "$work/cg.$1"
}

i1=$(instructions "$n1")
i2=$(instructions "$n2")
echo "LinearObserver.run(out=), 8 states, float64: $(( (i2 - i1) / (n2 - n1) )) instructions per sample ($n1 -> $n2 samples)"
