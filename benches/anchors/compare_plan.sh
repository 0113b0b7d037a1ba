#!/usr/bin/env bash
# Side-by-side planning comparison in one run: our RRT-Connect and the rrt crate
# (plan_benchmark), OMPL RRT-Connect with Coal mesh checks on the same problems, and the
# reference-mesh re-check of our paths.
# Set-up once (a folder git ignores): python3 -m venv .venv && .venv/bin/pip install numpy scipy pin ompl
set -euo pipefail
cd "$(dirname "$0")/../.."
N=${1:-100}
export PICKPLACE_REFERENCE=${PICKPLACE_REFERENCE:-$(cd .. && pwd)/shared/reference}
PY=${PYTHON:-.venv/bin/python}
OUT=$(mktemp -d)
cargo build --release --example plan_benchmark >/dev/null
target/release/examples/plan_benchmark "$N" --paths "$OUT/paths.json"
$PY benches/anchors/ompl_rrtc.py "$OUT/paths.json" 2>/dev/null | tail -1
$PY benches/anchors/plan_mesh_check.py "$OUT/paths.json" 2>/dev/null | tail -1
