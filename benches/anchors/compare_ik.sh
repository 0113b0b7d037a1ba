#!/usr/bin/env bash
# Side-by-side IK comparison in one run: TRAC-IK and IKFast (Python anchors from
# ../shared/anchors), our benchmark, and our `ik` binary checked from outside.
# Set-up once (a folder git ignores): python3 -m venv .venv && .venv/bin/pip install numpy scipy pin pytracik pr2-ikfast
set -euo pipefail
cd "$(dirname "$0")/../.."
N=${1:-2000}
REF=${PICKPLACE_REFERENCE:-../shared/reference}
URDF=$REF/pr2_description/urdf/pr2.urdf
PY=${PYTHON:-.venv/bin/python}
cargo build --release --example ik --example ik_benchmark >/dev/null
echo "== anchors (same machine, same run)"
$PY ../shared/anchors/ik_tracik.py "$URDF" "$N"
$PY ../shared/anchors/ik_ikfast.py "$URDF" "$N" || echo "(IKFast anchor unavailable)"
echo "== pickplace"
target/release/examples/ik_benchmark "$N" 1
$PY benches/anchors/ik_outside_check.py "$URDF" target/release/examples/ik "$N"
